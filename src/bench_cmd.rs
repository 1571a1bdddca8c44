//! `prism bench`: a fixed matrix of every hidden-surface algorithm ([`HsrAlgorithm::ALL`]) and
//! shading mode over procedural scenes of growing triangle count and depth complexity, and over
//! the model files given with `--model`. Writes a Markdown report (`report.md`) with tables and
//! two PNG plots drawn here into an RGB8 buffer (time against triangle count, time against depth
//! complexity; one line per algorithm).
//!
//! Timings are medians of a few frames in this one process, the frames of a scene's runs taken
//! in turn (one frame of each run, then the next round), so a slow spell of a busy machine falls
//! on all of a scene's rows alike and the ratios between them stay meaningful; absolute numbers
//! are not comparable across runs.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use glam::Vec3;
use prism::pipeline::{self, Frame, FrameConfig, HsrAlgorithm};
use prism::shade::{Lighting, ShadeConfig, Shading};
use prism::{Camera, FrameSize, Projection, Scene, procedural};

/// Arguments of `prism bench`.
#[derive(clap::Args, Debug, Clone)]
pub struct BenchArgs {
    /// A smaller matrix and fewer repetitions (seconds instead of minutes).
    #[arg(long)]
    pub quick: bool,
    /// Also print the results as one JSON object on stdout (and write report.json).
    #[arg(long)]
    pub json: bool,
    /// Folder for report.md and the plots.
    #[arg(short = 'o', long = "out", default_value = "prism-bench")]
    pub out: PathBuf,
    /// Also time this model file (glTF, GLB or OBJ) with every algorithm and shading mode, in a
    /// table of real models (repeatable).
    #[arg(long = "model", value_name = "FILE")]
    pub models: Vec<PathBuf>,
}

/// One measured cell of the matrix.
#[derive(Clone, Debug)]
struct Row {
    series: &'static str,
    scene: String,
    triangles: usize,
    depth_complexity: f64,
    algorithm: &'static str,
    shading: &'static str,
    hsr_ms: f64,
    frame_ms: f64,
}

struct BenchScene {
    series: &'static str,
    name: String,
    scene: Scene,
}

fn build(mesh: &procedural::Mesh) -> Scene {
    procedural::lit_mesh_scene(mesh)
}

fn scenes(quick: bool) -> Vec<BenchScene> {
    let mut v = Vec::new();
    // Growing triangle count at depth complexity about 1 (a sphere, back faces culled).
    let stacks: &[u32] = if quick {
        &[8, 24, 64]
    } else {
        &[8, 24, 64, 160, 400]
    };
    for &s in stacks {
        let mesh = procedural::uv_sphere(Vec3::ZERO, 1.0, s + 1, 2 * s);
        v.push(BenchScene {
            series: "triangles",
            name: format!("sphere-{}", mesh.triangle_count()),
            scene: build(&mesh),
        });
    }
    // Growing depth complexity: more spheres of 512 triangles in the same cube.
    let counts: &[u32] = if quick {
        &[4, 32, 128]
    } else {
        &[4, 16, 64, 256, 1024]
    };
    for &c in counts {
        let mesh = procedural::sphere_cloud(c, 4.0, 0.7, 9, 32, 0x5eed);
        v.push(BenchScene {
            series: "depth",
            name: format!("cloud-{c}"),
            scene: build(&mesh),
        });
    }
    v
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Fragments per covered pixel of the z-buffer: the scene's depth complexity in this view.
fn depth_complexity(frame: &Frame) -> f64 {
    let mut vis = prism::VisibilityBuffer::new(frame.vis.size());
    let s = prism::hsr::zbuffer::render_reference(&frame.screen, &frame.selection.rows, &mut vis);
    s.fragments as f64 / vis.covered().max(1) as f64
}

/// Runs `prism bench`.
///
/// # Errors
/// When a `--model` file does not load or has no triangles, or the output folder or a report
/// file cannot be written.
pub fn bench(args: &BenchArgs) -> Result<()> {
    let size = if args.quick {
        FrameSize::new(640, 480)
    } else {
        FrameSize::new(1920, 1080)
    }
    .context("frame size")?;
    let reps = if args.quick { 3 } else { 7 };
    let shadings: [(Shading, &'static str); 3] = [
        (Shading::Flat, "flat"),
        (Shading::Gouraud, "gouraud"),
        (Shading::Phong, "phong"),
    ];
    // Every scene is timed, and a model lit, with the camera fitted to its bounds.
    let fit = |bounds: &_| Camera::fit(bounds, Projection::perspective_default(), size);
    let mut scenes = scenes(args.quick);
    for path in &args.models {
        let mut loaded =
            prism::io::load(path).with_context(|| format!("loading {}", path.display()))?;
        // Checked now, not after minutes of timing the scenes before it.
        let Some(bounds) = loaded.scene.bounds() else {
            anyhow::bail!("{}: the model has no triangles to time", path.display());
        };
        // Lit as `prism render` lights it: a model that brings no lights (FlightHelmet brings
        // none) would be shaded black, with no light to sum.
        prism::lighting::light_scene(&mut loaded.scene, &fit(&bounds), None);
        // Rows are matched by scene name: a repeated name gets a suffix, and a `|` would
        // break the Markdown tables.
        let stem = path
            .file_stem()
            .map_or_else(|| "model".into(), |s| s.to_string_lossy().replace('|', "/"));
        let mut name = stem.clone();
        for k in 2.. {
            if !scenes.iter().any(|s| s.name == name) {
                break;
            }
            name = format!("{stem}-{k}");
        }
        scenes.push(BenchScene {
            series: "models",
            name,
            scene: loaded.scene,
        });
    }
    let total = scenes.len() * HsrAlgorithm::ALL.len() * shadings.len();
    let mut rows = Vec::with_capacity(total);
    let started = Instant::now();
    let mut done = 0;
    for bs in &scenes {
        let bounds = bs.scene.bounds().context("empty bench scene")?;
        let camera = fit(&bounds);
        let mut frame = Frame::new(&camera);
        let runs: Vec<(HsrAlgorithm, &'static str, FrameConfig)> = HsrAlgorithm::ALL
            .iter()
            .flat_map(|&algorithm| {
                shadings.iter().map(move |&(shading, shading_name)| {
                    let config = FrameConfig {
                        hsr: algorithm,
                        shade: ShadeConfig {
                            shading,
                            lighting: Lighting::Blinn,
                            ..ShadeConfig::default()
                        },
                        // Every algorithm fills the whole visibility buffer, depths included,
                        // so the rows compare like with like.
                        keep_depth: true,
                        ..FrameConfig::new()
                    };
                    (algorithm, shading_name, config)
                })
            })
            .collect();
        let progress = |i: usize, algorithm: HsrAlgorithm, shading_name: &str, rep: usize| {
            eprint!(
                "\r[{:>3}/{total}] {:<14} {:<10} {:<8} frame {rep}/{reps} {:>6.1}s ",
                done + i + 1,
                bs.name,
                algorithm.name(),
                shading_name,
                started.elapsed().as_secs_f64()
            );
        };
        // One warm-up frame per run, then the runs' frames taken in turn, `reps` rounds: a slow
        // spell of the machine then falls on every run of the scene alike, not on one.
        let mut triangles = Vec::with_capacity(runs.len());
        for (i, (algorithm, shading_name, config)) in runs.iter().enumerate() {
            progress(i, *algorithm, shading_name, 0);
            triangles.push(pipeline::render(&bs.scene, &camera, config, &mut frame).triangles);
        }
        // Every run shares the geometry and the selection, and the count is order-free.
        let d = depth_complexity(&frame);
        let mut hsr = vec![Vec::with_capacity(reps); runs.len()];
        let mut all = vec![Vec::with_capacity(reps); runs.len()];
        for rep in 1..=reps {
            for (i, (algorithm, shading_name, config)) in runs.iter().enumerate() {
                progress(i, *algorithm, shading_name, rep);
                let s = pipeline::render(&bs.scene, &camera, config, &mut frame);
                hsr[i].push(s.ms.hsr);
                all[i].push(s.ms.frame);
            }
        }
        for (i, (algorithm, shading_name, _)) in runs.iter().enumerate() {
            rows.push(Row {
                series: bs.series,
                scene: bs.name.clone(),
                triangles: triangles[i],
                depth_complexity: d,
                algorithm: algorithm.name(),
                shading: shading_name,
                hsr_ms: median(std::mem::take(&mut hsr[i])),
                frame_ms: median(std::mem::take(&mut all[i])),
            });
        }
        done += runs.len();
    }
    eprintln!(
        "\rdone: {} runs in {:.1}s{:40}",
        rows.len(),
        started.elapsed().as_secs_f64(),
        ""
    );

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let plot_tris = args.out.join("time_vs_triangles.png");
    let plot_depth = args.out.join("time_vs_depth.png");
    plot::write(
        &plot_tris,
        &series_points(&rows, "triangles", |r| r.triangles as f64),
        "triangles",
    )?;
    plot::write(
        &plot_depth,
        &series_points(&rows, "depth", |r| r.depth_complexity),
        "depth complexity (front-face fragments per covered pixel)",
    )?;
    let report = markdown(&rows, size, reps);
    let path = args.out.join("report.md");
    std::fs::write(&path, report).with_context(|| format!("writing {}", path.display()))?;
    if args.json {
        let json = json(&rows, size);
        std::fs::write(args.out.join("report.json"), &json).context("writing report.json")?;
        println!("{json}");
    }
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// Per algorithm: (x, hidden-surface ms) of a series, with Phong shading (the visibility pass
/// does not depend on the shading).
fn series_points(
    rows: &[Row],
    series: &str,
    x: impl Fn(&Row) -> f64,
) -> Vec<(&'static str, Vec<(f64, f64)>)> {
    HsrAlgorithm::ALL
        .iter()
        .map(|a| {
            let pts = rows
                .iter()
                .filter(|r| r.series == series && r.algorithm == a.name() && r.shading == "phong")
                .map(|r| (x(r), r.hsr_ms))
                .collect();
            (a.name(), pts)
        })
        .collect()
}

fn markdown(rows: &[Row], size: FrameSize, reps: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# prism bench\n");
    let _ = writeln!(
        s,
        "Frame {}×{}, median of {reps} frames after one warm-up (a scene's rows measured in turn, \
         a frame of each per round), back faces culled, Blinn-Phong lighting; `hsr` is the \
         visibility pass, `frame` the whole pipeline. Ratios between rows of this one run are \
         meaningful; absolute times depend on the machine's load.\n",
        size.width(),
        size.height()
    );
    let _ = writeln!(s, "## Plots\n");
    let _ = writeln!(
        s,
        "Visibility-pass time (log–log), one line per algorithm. Colours:\n"
    );
    for (i, a) in HsrAlgorithm::ALL.iter().enumerate() {
        let [r, g, b] = plot::color(i);
        let _ = writeln!(
            s,
            "- `{}`: rgb({r}, {g}, {b}) ({})",
            a.name(),
            plot::color_name(i)
        );
    }
    let _ = writeln!(
        s,
        "\n![time against triangle count](time_vs_triangles.png)\n"
    );
    let _ = writeln!(s, "![time against depth complexity](time_vs_depth.png)\n");
    factors(&mut s, rows);
    for (series, title) in [
        ("triangles", "Growing triangle count (one sphere)"),
        ("depth", "Growing depth complexity (sphere clouds)"),
        ("models", "Real models"),
    ] {
        if !rows.iter().any(|r| r.series == series) {
            continue;
        }
        let _ = writeln!(s, "## {title}\n");
        let _ = writeln!(
            s,
            "| scene | triangles | depth complexity | algorithm | shading | hsr ms | frame ms | hsr / zbuffer |"
        );
        let _ = writeln!(s, "|---|---:|---:|---|---|---:|---:|---:|");
        for r in rows.iter().filter(|r| r.series == series) {
            let base = hsr_ms(rows, &r.scene, r.shading, HsrAlgorithm::ALL[0]);
            let _ = writeln!(
                s,
                "| {} | {} | {:.2} | {} | {} | {:.3} | {:.3} | {:.2} |",
                r.scene,
                r.triangles,
                r.depth_complexity,
                r.algorithm,
                r.shading,
                r.hsr_ms,
                r.frame_ms,
                r.hsr_ms / base
            );
        }
        let _ = writeln!(s);
    }
    s
}

/// The visibility pass's time of `algorithm` on `scene` with `shading` (NaN when not measured).
fn hsr_ms(rows: &[Row], scene: &str, shading: &str, algorithm: HsrAlgorithm) -> f64 {
    rows.iter()
        .find(|r| r.scene == scene && r.shading == shading && r.algorithm == algorithm.name())
        .map_or(f64::NAN, |r| r.hsr_ms)
}

/// The summary table: per scene of at least 10 000 triangles, Warnock (BVH) against the
/// z-buffer and against the list variant (the two Warnock targets), Phong rows.
fn factors(s: &mut String, rows: &[Row]) {
    let mut scenes: Vec<(&str, usize)> = Vec::new();
    for r in rows.iter().filter(|r| r.triangles >= 10_000) {
        if !scenes.iter().any(|&(n, _)| n == r.scene) {
            scenes.push((&r.scene, r.triangles));
        }
    }
    if scenes.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "## Warnock's factors (scenes of 10 000 triangles or more)\n"
    );
    let _ = writeln!(
        s,
        "Visibility pass, Phong rows: `warnock` (candidates from the BVH) over the z-buffer, and \
         `warnock-list` (candidates passed down) over `warnock` (above 1: the BVH is faster).\n"
    );
    let _ = writeln!(
        s,
        "| scene | triangles | zbuffer ms | warnock ms | warnock / zbuffer | warnock-list / warnock |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
    for (scene, triangles) in scenes {
        let ms = |a| hsr_ms(rows, scene, "phong", a);
        let (z, w, l) = (
            ms(HsrAlgorithm::ZBuffer),
            ms(HsrAlgorithm::Warnock),
            ms(HsrAlgorithm::WarnockList),
        );
        let _ = writeln!(
            s,
            "| {scene} | {triangles} | {z:.3} | {w:.3} | {:.2} | {:.2} |",
            w / z,
            l / w
        );
    }
    let _ = writeln!(s);
}

fn json(rows: &[Row], size: FrameSize) -> String {
    let mut s = format!(
        "{{\"width\":{},\"height\":{},\"rows\":[",
        size.width(),
        size.height()
    );
    for (i, r) in rows.iter().enumerate() {
        let _ = write!(
            s,
            "{}{{\"series\":\"{}\",\"scene\":\"{}\",\"triangles\":{},\"depth_complexity\":{:.4},\"algorithm\":\"{}\",\"shading\":\"{}\",\"hsr_ms\":{:.4},\"frame_ms\":{:.4}}}",
            if i == 0 { "" } else { "," },
            r.series,
            r.scene,
            r.triangles,
            finite(r.depth_complexity),
            r.algorithm,
            r.shading,
            finite(r.hsr_ms),
            finite(r.frame_ms)
        );
    }
    s.push_str("]}");
    s
}

fn finite(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

mod plot {
    //! Line plots drawn into an RGB8 buffer: white background, axes with tick marks at powers of
    //! ten (log–log), one coloured polyline with square markers per series. No text: the report
    //! names the colours.

    use super::{Path, Result};
    use anyhow::Context;

    const W: usize = 720;
    const H: usize = 450;
    const MARGIN: usize = 50;
    const PALETTE: [[u8; 3]; 8] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [23, 190, 207],
    ];
    const NAMES: [&str; 8] = [
        "blue", "orange", "green", "red", "purple", "brown", "pink", "cyan",
    ];

    pub(super) fn color(i: usize) -> [u8; 3] {
        PALETTE[i % PALETTE.len()]
    }

    pub(super) fn color_name(i: usize) -> &'static str {
        NAMES[i % NAMES.len()]
    }

    struct Canvas {
        data: Vec<u8>,
    }

    impl Canvas {
        fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
            if (0..W as i64).contains(&x) && (0..H as i64).contains(&y) {
                let i = (y as usize * W + x as usize) * 3;
                self.data[i..i + 3].copy_from_slice(&c);
            }
        }

        /// Bresenham, `thick` pixels wide.
        fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3], thick: i64) {
            let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
            let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
            let (mut x, mut y, mut err) = (x0, y0, dx + dy);
            for _ in 0..=(dx - dy) {
                for t in 0..thick {
                    self.put(x + t / 2, y + t - thick / 2, c);
                }
                if x == x1 && y == y1 {
                    break;
                }
                let e2 = 2 * err;
                if e2 >= dy {
                    err += dy;
                    x += sx;
                }
                if e2 <= dx {
                    err += dx;
                    y += sy;
                }
            }
        }

        fn square(&mut self, (x, y): (i64, i64), r: i64, c: [u8; 3]) {
            for yy in y - r..=y + r {
                for xx in x - r..=x + r {
                    self.put(xx, yy, c);
                }
            }
        }
    }

    /// Writes a log–log plot of the series to `path`.
    /// A decade's label: 1, 10, 100, 1k, …, 1M; 0.1, 0.01 below one.
    fn decade(d: i64) -> String {
        match d {
            ..0 => format!("{}", 10f64.powi(d as i32)),
            0..=2 => format!("{}", 10i64.pow(d as u32)),
            3..=5 => format!("{}k", 10i64.pow(d as u32 - 3)),
            _ => format!("{}M", 10i64.pow((d - 6) as u32)),
        }
    }

    /// Writes a log–log plot of the series to `path`, visibility-pass milliseconds against
    /// `x_title`, with labelled decades and a legend.
    pub(super) fn write(
        path: &Path,
        series: &[(&'static str, Vec<(f64, f64)>)],
        x_title: &str,
    ) -> Result<()> {
        let mut cv = Canvas {
            data: vec![255; W * H * 3],
        };
        let pts: Vec<(f64, f64)> = series
            .iter()
            .flat_map(|(_, p)| p.iter().copied())
            .filter(|&(x, y)| x > 0.0 && y > 0.0)
            .collect();
        let range = |f: fn(&(f64, f64)) -> f64| {
            let lo = pts
                .iter()
                .map(f)
                .fold(f64::INFINITY, f64::min)
                .log10()
                .floor();
            let hi = pts
                .iter()
                .map(f)
                .fold(f64::NEG_INFINITY, f64::max)
                .log10()
                .ceil();
            if lo.is_finite() && hi.is_finite() {
                (lo, hi.max(lo + 1.0))
            } else {
                (0.0, 1.0)
            }
        };
        let (xlo, xhi) = range(|p| p.0);
        let (ylo, yhi) = range(|p| p.1);
        let (pw, ph) = ((W - 2 * MARGIN) as f64, (H - 2 * MARGIN) as f64);
        let map = |(x, y): (f64, f64)| {
            let px = MARGIN as f64 + (x.log10() - xlo) / (xhi - xlo) * pw;
            let py = (H - MARGIN) as f64 - (y.log10() - ylo) / (yhi - ylo) * ph;
            (px.round() as i64, py.round() as i64)
        };
        let (left, bottom, right, top) = (
            MARGIN as i64,
            (H - MARGIN) as i64,
            (W - MARGIN) as i64,
            MARGIN as i64,
        );
        let grey = [200, 200, 200];
        let black = [0, 0, 0];
        // Decade grid lines and ticks.
        for d in xlo as i64..=xhi as i64 {
            let (x, _) = map((10f64.powi(d as i32), 10f64.powf(ylo)));
            cv.line((x, top), (x, bottom), grey, 1);
            cv.line((x, bottom), (x, bottom + 6), black, 1);
        }
        for d in ylo as i64..=yhi as i64 {
            let (_, y) = map((10f64.powf(xlo), 10f64.powi(d as i32)));
            cv.line((left, y), (right, y), grey, 1);
            cv.line((left - 6, y), (left, y), black, 1);
        }
        cv.line((left, bottom), (right, bottom), black, 2);
        cv.line((left, bottom), (left, top), black, 2);
        for (i, (_, p)) in series.iter().enumerate() {
            let c = color(i);
            let p: Vec<(i64, i64)> = p
                .iter()
                .copied()
                .filter(|&(x, y)| x > 0.0 && y > 0.0)
                .map(map)
                .collect();
            for w in p.windows(2) {
                cv.line(w[0], w[1], c, 3);
            }
            for &q in &p {
                cv.square(q, 4, c);
            }
            // Legend square per series, top left, in series order.
            cv.square((left + 16, top + 14 + 22 * i as i64), 7, c);
        }
        // Labels: decades, axis titles and the legend's names, in prism-color's font.
        let mut img = prism::color::raster::Rgb8Image {
            width: W as u32,
            height: H as u32,
            data: cv.data,
        };
        let at = |x: i64, y: i64| glam::Vec2::new(x as f32, y as f32);
        for d in xlo as i64..=xhi as i64 {
            let (x, _) = map((10f64.powi(d as i32), 10f64.powf(ylo)));
            img.text(
                &decade(d),
                at(x, bottom + 9),
                glam::Vec2::new(0.5, 0.0),
                16,
                black,
            );
        }
        for d in ylo as i64..=yhi as i64 {
            let (_, y) = map((10f64.powf(xlo), 10f64.powi(d as i32)));
            img.text(
                &decade(d),
                at(left - 9, y),
                glam::Vec2::new(1.0, 0.5),
                16,
                black,
            );
        }
        img.text(
            x_title,
            at((left + right) / 2, H as i64 - 4),
            glam::Vec2::new(0.5, 1.0),
            16,
            black,
        );
        img.text(
            "visibility ms",
            at(left, top - 8),
            glam::Vec2::new(0.0, 1.0),
            16,
            black,
        );
        for (i, (name, _)) in series.iter().enumerate() {
            img.text(
                name,
                at(left + 28, top + 14 + 22 * i as i64),
                glam::Vec2::new(0.0, 0.5),
                16,
                black,
            );
        }
        prism::io::png::write_rgb8(path, W as u32, H as u32, &img.data)
            .with_context(|| format!("writing {}", path.display()))
    }
}
