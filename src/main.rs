//! The `prism` command: render a scene to a PNG, compare hidden-surface algorithms, and work with
//! colour. Run `prism --help` or `prism render --help`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;
use prism::pipeline::{self, Frame, FrameConfig, FrameStats, HsrAlgorithm};
use prism::{Camera, FrameSize, Projection, Scene};

mod bench_cmd;
mod color_cmd;
mod halftone_cmd;

#[derive(Parser)]
#[command(
    name = "prism",
    version,
    about = "A data-oriented CPU renderer: colour, illumination, shading and hidden-surface removal",
    long_about = "Prism renders triangle scenes on the CPU with the classic algorithms of a graphics \
                  textbook.\n\nStart with `prism render -o prism.png` (the built-in scene), then try \
                  `prism render path/to/model.gltf -o model.png`."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the built-in one, or a glTF 2.0 / OBJ file) to a PNG.
    Render(RenderArgs),
    /// Render with every hidden-surface algorithm and measure how far each agrees with the z-buffer.
    Compare(RenderArgs),
    /// Time every hidden-surface algorithm and shading mode over growing scenes; write a report.
    Bench(bench_cmd::BenchArgs),
    /// Halftone any PNG: clustered dots (AM), Bayer, error diffusion or blue noise; grey or CMYK.
    Halftone(halftone_cmd::HalftoneArgs),
    /// Convert a colour between sRGB, linear RGB, HSV, XYZ, xyY, CMY, CMYK, wavelengths and
    /// blackbody temperatures.
    Color(color_cmd::ColorArgs),
    /// Draw the CIE 1931 chromaticity diagram (the horseshoe) with gamuts and a picture's colours.
    Chromaticity(color_cmd::ChromaticityArgs),
    /// Draw the HSV hexcone model: a hue wheel and a value section.
    Hsv(color_cmd::HsvArgs),
    /// Draw the subtractive CMY model beside the additive RGB one.
    Cmy(color_cmd::CmyArgs),
}

/// Which projection the camera uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ProjectionArg {
    /// Perspective: distant things look smaller.
    Perspective,
    /// Parallel (orthographic): no foreshortening.
    Parallel,
}

/// The hidden-surface algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum HsrArg {
    /// Depth buffer (the reference).
    Zbuffer,
    /// Depth sort: Newell's tests, cycles broken by splitting.
    Painter,
    /// Warnock's area subdivision, candidates from a BVH.
    Warnock,
    /// Warnock's area subdivision, candidate lists passed down.
    WarnockList,
    /// One primary ray per pixel against a world-space BVH.
    Raycast,
    /// Every algorithm, compared with the z-buffer (like `prism compare`).
    All,
}

impl HsrArg {
    fn algorithm(self) -> Option<HsrAlgorithm> {
        Some(match self {
            HsrArg::Zbuffer => HsrAlgorithm::ZBuffer,
            HsrArg::Painter => HsrAlgorithm::Painter,
            HsrArg::Warnock => HsrAlgorithm::Warnock,
            HsrArg::WarnockList => HsrAlgorithm::WarnockList,
            HsrArg::Raycast => HsrAlgorithm::Raycast,
            HsrArg::All => return None,
        })
    }
}

/// An overlay over the picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum OverlayArg {
    /// Warnock's final windows coloured by decision (use with --hsr warnock or warnock-list).
    Windows,
    /// The painter's paint order, blue first to red last, split pieces striped (--hsr painter).
    Order,
    /// Tint what back-face removal dropped.
    Culled,
}

/// The shading algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ShadingArg {
    /// One colour per triangle from its face normal.
    Flat,
    /// Intensity interpolation: the model per vertex, colours interpolated.
    Gouraud,
    /// Normal interpolation: the model per pixel.
    Phong,
}

/// The specular term of the illumination model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum LightingArg {
    /// Phong: Ks·(R·V)ⁿ.
    Phong,
    /// Blinn-Phong: Ks·(N·H)ⁿ.
    Blinn,
}

#[derive(Args)]
struct RenderArgs {
    /// A .gltf, .glb or .obj file; without it, the built-in scene.
    scene: Option<PathBuf>,
    /// Where to write the picture (PNG, sRGB).
    #[arg(short, long, default_value = "prism.png")]
    output: PathBuf,
    /// Frame size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "960x540", value_parser = parse_size)]
    size: (u32, u32),
    /// Hidden-surface algorithm.
    #[arg(long, value_enum, default_value_t = HsrArg::Zbuffer)]
    hsr: HsrArg,
    /// Shading algorithm.
    #[arg(long, value_enum, default_value_t = ShadingArg::Phong)]
    shading: ShadingArg,
    /// Specular term of the illumination model.
    #[arg(long, value_enum, default_value_t = LightingArg::Phong)]
    lighting: LightingArg,
    /// Halftoning of the final picture.
    #[command(flatten)]
    halftone: halftone_cmd::HalftoneOptions,
    /// Camera projection (default: the file's camera, else perspective).
    #[arg(long, value_enum)]
    projection: Option<ProjectionArg>,
    /// Camera position X,Y,Z (replaces the file's camera).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    eye: Option<Vec3>,
    /// Point the camera looks at, X,Y,Z (default: the scene's centre).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    target: Option<Vec3>,
    /// Camera up direction X,Y,Z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,1,0")]
    up: Vec3,
    /// Vertical field of view in degrees (perspective).
    #[arg(long)]
    fov: Option<f32>,
    /// Replace the scene's lights by one directional light travelling along X,Y,Z: `dir:X,Y,Z`.
    #[arg(long, value_parser = parse_light, allow_hyphen_values = true)]
    light: Option<Vec3>,
    /// Exposure in stops: every light, the ambient included, is scaled by 2^EV (negative
    /// darkens). For scenes whose lights are in physical units (glTF's candela and lux) and wash
    /// the picture out.
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_exposure)]
    exposure: f32,
    /// Keep back faces (no culling).
    #[arg(long)]
    no_cull: bool,
    /// Draw an overlay that shows the algorithm at work.
    #[arg(long, value_enum)]
    overlay: Option<OverlayArg>,
    /// Write the visibility buffer: width×height little-endian u32, row-major from the top-left,
    /// the scene triangle id of the visible surface, 4294967295 for background.
    #[arg(long, value_name = "FILE")]
    ids: Option<PathBuf>,
    /// Write the triangle ids as a false-colour PNG.
    #[arg(long, value_name = "FILE")]
    id_image: Option<PathBuf>,
    /// Write the depth buffer as a grey PNG (near is bright).
    #[arg(long, value_name = "FILE")]
    depth: Option<PathBuf>,
    /// Render this many frames and report the median times.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10000))]
    frames: u32,
    /// Print one JSON object of statistics on stdout. Its "ms" are wall times per pass; the
    /// vertex projection runs beside back-face culling, so "geometry" and "backface" overlap
    /// and "frame" is the whole.
    #[arg(long)]
    stats: bool,
}

/// The most stops `--exposure` takes either way (2^±32 is far past any useful picture).
const MAX_EXPOSURE: f32 = 32.0;

fn parse_exposure(s: &str) -> Result<f32, String> {
    let ev: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number of stops, got `{s}`"))?;
    if ev.is_finite() && ev.abs() <= MAX_EXPOSURE {
        Ok(ev)
    } else {
        Err(format!(
            "exposure `{s}` is outside -{MAX_EXPOSURE}..={MAX_EXPOSURE} stops"
        ))
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got `{s}`"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width `{w}` in `{s}`"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height `{h}` in `{s}`"))?;
    Ok((w, h))
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("expected X,Y,Z, got `{s}`"));
    }
    let mut v = [0.0f32; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p
            .trim()
            .parse()
            .map_err(|_| format!("bad number `{p}` in `{s}`"))?;
        if !slot.is_finite() {
            return Err(format!("`{p}` in `{s}` is not a finite number"));
        }
    }
    Ok(Vec3::from(v))
}

fn parse_light(s: &str) -> Result<Vec3, String> {
    let rest = s
        .strip_prefix("dir:")
        .ok_or_else(|| format!("expected dir:X,Y,Z, got `{s}`"))?;
    let d = parse_vec3(rest)?;
    if d.length_squared() == 0.0 {
        return Err("the light direction must not be zero".into());
    }
    Ok(d.normalize())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Render(args) if args.hsr == HsrArg::All => compare(args),
        Command::Render(args) => render(args),
        Command::Compare(args) => compare(args),
        Command::Bench(args) => bench_cmd::bench(args),
        Command::Halftone(args) => halftone_cmd::halftone(args),
        Command::Color(args) => color_cmd::color(args),
        Command::Chromaticity(args) => color_cmd::chromaticity(args),
        Command::Hsv(args) => color_cmd::hsv(args),
        Command::Cmy(args) => color_cmd::cmy(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("prism: {}", one_line(&err));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, leaving out a cause whose text the message already holds.
fn one_line(err: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if !line.contains(&text) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&text);
        }
    }
    line.replace('\n', " ")
}

/// Loads the scene named on the command line, or builds the built-in one.
fn load_scene(path: Option<&Path>) -> Result<Scene> {
    match path {
        None => Ok(prism::builtin::scene()),
        Some(path) => {
            let loaded = prism::io::load(path)?;
            for note in load_notes(&loaded.stats) {
                eprintln!("prism: {}: {note}", path.display());
            }
            Ok(loaded.scene)
        }
    }
}

/// What a loader skipped or repaired that changes the picture, one line each.
fn load_notes(stats: &prism::io::LoadStats) -> Vec<String> {
    let counts = [
        (
            stats.non_finite_dropped,
            ["triangle", "triangles"],
            "dropped: a vertex position is NaN or infinite",
        ),
        (
            stats.lights_skipped,
            ["light", "lights"],
            "skipped: unusable numbers or no direction",
        ),
        (
            stats.material_libraries_unread,
            ["material library", "material libraries"],
            "(mtllib) could not be read: models using their materials are the default grey",
        ),
        (
            stats.material_statements_skipped,
            ["material statement", "material statements"],
            "(newmtl, Ka, Kd, Ks, Ns) could not be read: those values keep their defaults",
        ),
    ];
    let mut notes: Vec<String> = counts
        .iter()
        .filter(|(n, ..)| *n > 0)
        .map(|&(n, [one, many], what)| format!("{n} {} {what}", if n == 1 { one } else { many }))
        .collect();
    if stats.camera_rejected {
        notes.push("the file's camera has unusable numbers: a camera is fitted instead".into());
    }
    notes
}

/// The camera: `--eye` wins, then the file's camera, then one fitted to the scene's bounds.
fn choose_camera(scene: &Scene, args: &RenderArgs, size: FrameSize) -> Camera {
    let fov = args.fov.map(|d| d.clamp(1.0, 170.0).to_radians());
    let bounds = scene.bounds();
    let parallel = args.projection == Some(ProjectionArg::Parallel);
    let fitted = |dir: Vec3| {
        let projection = if parallel {
            Projection::parallel_default()
        } else {
            Projection::Perspective {
                fov_y: fov.unwrap_or(45f32.to_radians()),
                near: 0.1,
                far: 100.0,
            }
        };
        match &bounds {
            Some(b) => Camera::fit_from(b, dir, projection, size),
            None => Camera::look_at(dir * 5.0, Vec3::ZERO, Vec3::Y, projection, size),
        }
    };
    if let Some(eye) = args.eye {
        let center = bounds.map_or(Vec3::ZERO, |b| b.center());
        let radius = bounds.map_or(1.0, |b| b.radius().max(1e-3));
        let target = args.target.unwrap_or(center);
        let distance = (eye - center).length();
        let near = (distance - radius * 1.5)
            .max((distance + radius) * 1e-3)
            .max(1e-3);
        let far = (distance + radius * 1.5).max(near * 2.0);
        let projection = if parallel {
            Projection::Parallel {
                height: 2.1 * radius,
                near: 0.0f32.max(near * 0.5),
                far,
            }
        } else {
            Projection::Perspective {
                fov_y: fov.unwrap_or(45f32.to_radians()),
                near,
                far,
            }
        };
        return Camera::look_at(eye, target, args.up, projection, size);
    }
    match scene.camera {
        Some(camera)
            if args.projection.is_none_or(|p| {
                (p == ProjectionArg::Parallel) == camera.projection.is_parallel()
            }) =>
        {
            let mut camera = camera.with_size(size);
            if let (Some(f), Projection::Perspective { near, far, .. }) = (fov, camera.projection) {
                camera.projection = Projection::Perspective {
                    fov_y: f,
                    near,
                    far,
                };
            }
            camera
        }
        Some(camera) => fitted(-camera.forward()),
        None => fitted(Vec3::new(0.45, 0.35, 1.0)),
    }
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

/// The frame configuration the flags ask for.
fn frame_config(args: &RenderArgs, hsr: HsrAlgorithm) -> FrameConfig {
    let mut config = FrameConfig::with_hsr(hsr);
    config.backface.cull = !args.no_cull;
    config.record_overlay = args.overlay.is_some();
    config.keep_depth = args.depth.is_some();
    // The overlay and the halftone work on the linear image.
    config.linear = args.overlay.is_some() || args.halftone.method.is_some();
    config.shade.shading = match args.shading {
        ShadingArg::Flat => prism::shade::Shading::Flat,
        ShadingArg::Gouraud => prism::shade::Shading::Gouraud,
        ShadingArg::Phong => prism::shade::Shading::Phong,
    };
    config.shade.lighting = match args.lighting {
        LightingArg::Phong => prism::shade::Lighting::Phong,
        LightingArg::Blinn => prism::shade::Lighting::Blinn,
    };
    config
}

/// Loads the scene, picks the camera and lights it: what `render` and `compare` share.
fn setup(args: &RenderArgs) -> Result<(Scene, Camera, f64)> {
    let size = FrameSize::new(args.size.0, args.size.1).context("--size")?;
    let t = Instant::now();
    let mut scene = load_scene(args.scene.as_deref())?;
    let load_ms = t.elapsed().as_secs_f64() * 1e3;
    let camera = choose_camera(&scene, args, size);
    if !camera.is_valid() {
        bail!("the camera is degenerate (check --eye, --target, --up and --fov)");
    }
    prism::lighting::light_scene(&mut scene, &camera, args.light);
    if args.exposure != 0.0 {
        scene.lights.scale(args.exposure.exp2());
    }
    scene.validate().context("scene")?;
    Ok((scene, camera, load_ms))
}

/// `prism compare`: every algorithm against the z-buffer, with mismatches sorted by cause.
fn compare(args: &RenderArgs) -> Result<()> {
    use prism::hsr::agreement;
    let (scene, camera, _) = setup(args)?;
    let mut reference = Frame::new(&camera);
    let zconfig = frame_config(args, HsrAlgorithm::ZBuffer);
    pipeline::prepare(&scene, &camera, &zconfig, &mut reference);
    pipeline::visibility(&scene, &camera, &zconfig, &mut reference);
    let mut rows = Vec::new();
    let mut failed = Vec::new();
    for hsr in HsrAlgorithm::ALL {
        let config = frame_config(args, hsr);
        let mut frame = Frame::new(&camera);
        pipeline::prepare(&scene, &camera, &config, &mut frame);
        let t = Instant::now();
        pipeline::visibility(&scene, &camera, &config, &mut frame);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let a = agreement::compare(&frame.screen, &reference.vis, &frame.vis);
        if let Err(why) = agreement::check_contract(hsr.contract(), &a) {
            failed.push(format!("{}: {why}", hsr.name()));
        }
        rows.push((hsr, a, ms));
    }
    if args.stats {
        let parts: Vec<String> = rows
            .iter()
            .map(|(h, a, ms)| {
                format!(
                    "\"{}\":{{\"ms\":{ms:.3},\"agreement\":{}}}",
                    h.name(),
                    a.json()
                )
            })
            .collect();
        println!("{{{}}}", parts.join(","));
    } else {
        println!(
            "{:<13} {:>9} {:>10} {:>9} {:>13} {:>8} {:>12}",
            "algorithm", "ms", "equal %", "near-tie", "intersection", "edge", "unexplained"
        );
        for (h, a, ms) in &rows {
            println!(
                "{:<13} {:>9.2} {:>10.4} {:>9} {:>13} {:>8} {:>12}",
                h.name(),
                ms,
                a.rate() * 100.0,
                a.near_tie,
                a.intersection,
                a.edge,
                a.unexplained
            );
        }
    }
    if !failed.is_empty() {
        bail!("visibility contract broken: {}", failed.join("; "));
    }
    Ok(())
}

fn render(args: &RenderArgs) -> Result<()> {
    // Check the halftone options before the work, so a bad flag fails at once.
    args.halftone.config()?;
    let (scene, camera, load_ms) = setup(args)?;
    let size = camera.size;

    let config = frame_config(args, args.hsr.algorithm().unwrap_or_default());
    let mut frame = Frame::new(&camera);
    let mut all: Vec<FrameStats> = Vec::with_capacity(args.frames as usize);
    for _ in 0..args.frames {
        all.push(pipeline::render(&scene, &camera, &config, &mut frame));
    }
    if let Some(overlay) = args.overlay {
        let overlay = match overlay {
            OverlayArg::Windows => prism::overlay::Overlay::Windows,
            OverlayArg::Order => prism::overlay::Overlay::Order,
            OverlayArg::Culled => prism::overlay::Overlay::Culled,
        };
        prism::overlay::draw(
            overlay,
            &frame.overlay,
            &frame.screen,
            &frame.vis,
            &mut frame.image,
        );
    }
    let t = Instant::now();
    if args.halftone.method.is_some() || args.overlay.is_some() {
        // The overlay and the halftone change the linear image after the frame's own encode.
        if args.halftone.method.is_some() {
            frame.image = halftone_cmd::apply(&args.halftone, &frame.image)?;
        }
        prism::io::png::write_image(&args.output, &frame.image)?;
    } else {
        prism::io::png::write_rgb8(&args.output, size.width(), size.height(), &frame.rgb8)?;
    }
    let write_ms = t.elapsed().as_secs_f64() * 1e3;
    if let Some(path) = &args.ids {
        prism::io::png::write_ids_raw(path, &frame.vis, &frame.screen.source)?;
    }
    if let Some(path) = &args.id_image {
        prism::io::png::write_ids(path, &frame.vis, &frame.screen.source)?;
    }
    if let Some(path) = &args.depth {
        prism::io::png::write_depth(path, &frame.vis)?;
    }

    let last = all.last().cloned().context("no frame rendered")?;
    let pick = |f: fn(&FrameStats) -> f64| median(&mut all.iter().map(f).collect::<Vec<_>>());
    if args.stats {
        println!(
            "{{\"triangles\":{},\"triangles_front\":{},\"triangles_clipped\":{},\"pixels_covered\":{},\
             \"width\":{},\"height\":{},\"frames\":{},\"hsr\":\"{}\",\
             \"ms\":{{\"load\":{:.3},\"geometry\":{:.3},\"backface\":{:.3},\"hsr\":{:.3},\"shade\":{:.3},\"frame\":{:.3},\"write\":{:.3}}},\
             \"geometry\":{{\"culled_before\":{},\"outside\":{},\"clipped\":{},\"degenerate\":{},\"rows\":{}}},\"backface\":{},\"{}\":{}}}",
            last.triangles,
            last.triangles_front,
            last.triangles_clipped,
            last.pixels_covered,
            size.width(),
            size.height(),
            args.frames,
            config.hsr.name(),
            load_ms,
            pick(|s| s.ms.geometry),
            pick(|s| s.ms.backface),
            pick(|s| s.ms.hsr),
            pick(|s| s.ms.shade),
            pick(|s| s.ms.frame),
            write_ms,
            last.geometry.skipped,
            last.geometry.outside,
            last.geometry.clipped,
            last.geometry.degenerate,
            last.geometry.output,
            last.backface.json(),
            config.hsr.name(),
            last.hsr_json,
        );
    } else {
        eprintln!(
            "prism: wrote {} ({}x{}, {} triangles, {} visible rows, frame {:.1} ms)",
            args.output.display(),
            size.width(),
            size.height(),
            last.triangles,
            last.triangles_clipped,
            pick(|s| s.ms.frame),
        );
    }
    Ok(())
}
