//! Times the depth sort against the z-buffer on a model (default FlightHelmet at 1920×1080,
//! perspective camera fitted to the model, back faces culled), alternating the two in one process
//! and reporting medians and minima; then the object-space back-face pass (single thread and
//! rayon) on a 2M-triangle sphere.
//!
//! `cargo run --release -p prism-hsr --example painter_timing -- [model] [width height] [runs]
//! [tile]`; with `PAINTER_ONLY=n` in the environment only the depth sort runs, `n` times (for
//! profilers).

use std::path::PathBuf;
use std::time::Instant;

use glam::Vec3;
use prism_core::procedural;
use prism_core::{Camera, FrameSize, Projection, SceneBuilder, VisibilityBuffer, geometry};
use prism_hsr::backface::{self, BackfaceConfig};
use prism_hsr::painter::{self, PainterConfig};
use prism_hsr::zbuffer;

/// Sorts `v` and returns its median.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().map_or_else(
        || {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../../shared/models/FlightHelmet/glTF/FlightHelmet.gltf")
        },
        PathBuf::from,
    );
    let w: u32 = args.get(1).map_or(Ok(1920), |s| s.parse())?;
    let h: u32 = args.get(2).map_or(Ok(1080), |s| s.parse())?;
    let runs: usize = args.get(3).map_or(Ok(7), |s| s.parse())?.max(1);
    let scene = prism_io::load(&path)?.scene;
    let size = FrameSize::new(w, h)?;
    let camera = Camera::fit(
        &scene.bounds().ok_or("empty scene")?,
        Projection::perspective_default(),
        size,
    );
    let tris = geometry::transform(&scene, &camera);
    let sel = backface::select(&scene, &camera, &tris, &BackfaceConfig::default());
    println!(
        "{}: {} scene triangles, {} rows, {} selected, {w}x{h}",
        path.display(),
        scene.triangles.vertices.len(),
        tris.len(),
        sel.rows.len()
    );
    let mut config = PainterConfig::default();
    if let Some(t) = args.get(4) {
        config.tile_size = t.parse()?;
    }
    println!("tile size {}", config.tile_size);
    if let Ok(n) = std::env::var("PAINTER_ONLY") {
        let mut vp = VisibilityBuffer::new(size);
        for _ in 0..n.parse::<usize>()? {
            painter::render_into(&tris, &sel.rows, &mut vp, &config);
        }
        return Ok(());
    }
    let mut vz = VisibilityBuffer::new(size);
    let mut vp = VisibilityBuffer::new(size);
    let (mut tz, mut tp) = (Vec::new(), Vec::new());
    let mut stats = None;
    for _ in 0..runs {
        let t = Instant::now();
        zbuffer::render_into(&tris, &sel.rows, &mut vz);
        tz.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        stats = Some(painter::render_into(&tris, &sel.rows, &mut vp, &config));
        tp.push(t.elapsed().as_secs_f64());
    }
    let (mz, mp) = (median(&mut tz), median(&mut tp));
    let stats = stats.ok_or("no runs")?;
    println!(
        "medians: z-buffer {:.2} ms, painter {:.2} ms (ratio {:.2}); minima: {:.2} ms, {:.2} ms",
        mz * 1e3,
        mp * 1e3,
        mp / mz,
        tz[0] * 1e3,
        tp[0] * 1e3
    );
    println!("painter stats {}", stats.json());
    let differing = vz.id.iter().zip(&vp.id).filter(|(a, b)| a != b).count();
    println!("pixels with ids differing from the z-buffer: {differing}");

    // Back faces: object space over the tables of a 2M-triangle sphere.
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(
        &procedural::uv_sphere(Vec3::ZERO, 1.0, 1024, 1024),
        m,
        false,
    );
    let sphere = b.build()?;
    let perspective = Camera::look_at(
        Vec3::new(0.31, 0.42, 0.85).normalize() * 3.0,
        Vec3::ZERO,
        Vec3::Y,
        Projection::perspective_default(),
        size,
    );
    let parallel = Camera::fit(
        &sphere.bounds().ok_or("empty")?,
        Projection::parallel_default(),
        size,
    );
    for (name, cam) in [("perspective", perspective), ("parallel", parallel)] {
        let (mut t1, mut tpar) = (Vec::new(), Vec::new());
        let (mut flags, mut fpar) = (Vec::new(), Vec::new());
        for _ in 0..runs {
            let t = Instant::now();
            backface::classify_scene_into(&sphere, &cam, &mut flags);
            t1.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            backface::classify_scene_par_into(&sphere, &cam, &mut fpar);
            tpar.push(t.elapsed().as_secs_f64());
        }
        let n = flags.len() as f64;
        let (m1, mpar) = (median(&mut t1), median(&mut tpar));
        println!(
            "back faces ({} triangles, {name}): one thread {:.0} M triangles/s (best {:.0}), rayon {:.0}; identical {}",
            flags.len(),
            n / m1 / 1e6,
            n / t1[0] / 1e6,
            n / mpar / 1e6,
            flags == fpar
        );
    }
    Ok(())
}
