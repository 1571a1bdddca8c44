//! Warnock timing: BVH vs list vs z-buffer, measured alternately in one process (medians).
//!
//! Scenes: a 10k-triangle sphere, the 100k wavy field, sphere clouds of 32k and 100k triangles
//! and FlightHelmet (when ../shared exists), each with a fitted perspective camera and back faces
//! culled. Every repetition runs the z-buffer, Warnock (BVH) and Warnock (list) one after
//! another and checks both Warnock buffers against the z-buffer's.
//!
//! Run: `cargo run --release -p prism-hsr --example warnock_timing -- [filter] [reps]`.
//! `WARNOCK_STATS=1` also prints each variant's statistics; `WARNOCK_ONLY=bvh|list` runs one
//! variant `reps` times without timing (for `perf record` / `perf stat`). `WARNOCK_BUILD=1` also
//! times obvhs builds alone over the selected rows' screen boxes (x, y in pixels, z the depth
//! range), for a few build settings. `WARNOCK_PIXEL_WINDOW=64,256` times both variants with each
//! of the given pixel windows in the same repetitions (one line each). Each line gives the
//! medians and their ratios, then the minima and the BVH/list and BVH/z-buffer ratios of minima
//! (steadier on a loaded machine).

use std::path::Path;
use std::time::Instant;

use glam::Vec3;
use prism_core::procedural::{self, Mesh};
use prism_core::{Camera, FrameSize, Projection, Scene, SceneBuilder, VisibilityBuffer, geometry};
use prism_hsr::backface::{self, BackfaceConfig};
use prism_hsr::warnock::{self, WarnockConfig};
use prism_hsr::zbuffer;

fn build(mesh: &Mesh) -> Scene {
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(mesh, m, false);
    b.build().expect("procedural scenes are valid")
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let filter = args.first().cloned().unwrap_or_default();
    let reps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(7);
    let mut cases: Vec<(String, Scene, (u32, u32))> = vec![
        (
            "sphere-10k".into(),
            build(&procedural::uv_sphere(Vec3::ZERO, 1.0, 51, 100)),
            (1920, 1080),
        ),
        (
            "field-100k".into(),
            build(&procedural::wavy_field(223, 4.0, 0.25)),
            (1920, 1080),
        ),
        (
            "cloud64".into(),
            build(&procedural::sphere_cloud(64, 4.0, 0.7, 9, 32, 0x5eed)),
            (1920, 1080),
        ),
        (
            "cloud196-100k".into(),
            build(&procedural::sphere_cloud(196, 4.0, 0.7, 9, 32, 0x5eed)),
            (1280, 720),
        ),
    ];
    let helmet = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared"))
        .find(|s| s.join("models").is_dir())
        .map(|s| s.join("models/FlightHelmet/glTF/FlightHelmet.gltf"));
    match helmet.map(|p| prism_io::load(&p)) {
        Some(Ok(l)) => cases.push(("FlightHelmet".into(), l.scene, (1920, 1080))),
        Some(Err(e)) => eprintln!("skipping FlightHelmet: {e}"),
        None => eprintln!("skipping FlightHelmet: ../shared not found"),
    }
    for (name, scene, (w, h)) in &cases {
        if !name.contains(filter.as_str()) {
            continue;
        }
        let size = FrameSize::new(*w, *h).expect("valid size");
        let camera = Camera::fit(
            &scene.bounds().expect("not empty"),
            Projection::perspective_default(),
            size,
        );
        let tris = geometry::transform(scene, &camera);
        let sel = backface::select(scene, &camera, &tris, &BackfaceConfig::default()).rows;
        if std::env::var("WARNOCK_BUILD").is_ok() {
            build_times(&tris, &sel, reps);
        }
        let mut vis = VisibilityBuffer::new(size);
        // (label, BVH config, list config) per pixel window asked for.
        let windows: Vec<Option<u32>> = match std::env::var("WARNOCK_PIXEL_WINDOW") {
            Ok(v) => v.split(',').map(|p| p.trim().parse().ok()).collect(),
            Err(_) => vec![None],
        };
        let variants: Vec<(String, WarnockConfig, WarnockConfig)> = windows
            .iter()
            .map(|pw| {
                let (mut bvh, mut list) = (WarnockConfig::default(), WarnockConfig::list());
                if let Some(pw) = *pw {
                    (bvh.pixel_window, list.pixel_window) = (pw, pw);
                }
                let label = pw.map_or(String::new(), |pw| format!(" [pixel_window {pw}]"));
                (label, bvh, list)
            })
            .collect();
        let reference = zbuffer::render(&tris, &sel);
        if let Ok(only) = std::env::var("WARNOCK_ONLY") {
            // Profiling aid: one variant only, no timing.
            let (_, bvh, list) = variants[0];
            let config = if only == "list" { list } else { bvh };
            for _ in 0..reps {
                let _ = warnock::render_into(&tris, &sel, &mut vis, &config);
            }
            continue;
        }
        let mut tz = Vec::new();
        let mut tv = vec![(Vec::new(), Vec::new()); variants.len()];
        let mut sv = vec![(String::new(), String::new()); variants.len()];
        for _ in 0..reps {
            let t = Instant::now();
            let _ = zbuffer::render_into(&tris, &sel, &mut vis);
            tz.push(t.elapsed().as_secs_f64() * 1e3);
            for (k, (_, bvh, list)) in variants.iter().enumerate() {
                let t = Instant::now();
                let s = warnock::render_into(&tris, &sel, &mut vis, bvh);
                tv[k].0.push(t.elapsed().as_secs_f64() * 1e3);
                assert!(vis == reference, "{name}: BVH differs from the z-buffer");
                sv[k].0 = s.json();
                let t = Instant::now();
                let s = warnock::render_into(&tris, &sel, &mut vis, list);
                tv[k].1.push(t.elapsed().as_secs_f64() * 1e3);
                assert!(vis == reference, "{name}: list differs from the z-buffer");
                sv[k].1 = s.json();
            }
        }
        let zmin = tz.iter().copied().fold(f64::INFINITY, f64::min);
        let z = median(&mut tz);
        for (k, (label, _, _)) in variants.iter().enumerate() {
            let (tb, tl) = &mut tv[k];
            let (bmin, lmin) = (
                tb.iter().copied().fold(f64::INFINITY, f64::min),
                tl.iter().copied().fold(f64::INFINITY, f64::min),
            );
            let (b, l) = (median(tb), median(tl));
            println!(
                "{name} {w}x{h} ({} selected){label}: zbuffer {z:.2} ms, warnock {b:.2} ms, warnock-list {l:.2} ms; BVH/list {:.2}, BVH/zbuffer {:.2}, list/zbuffer {:.2} (minima: {zmin:.2}, {bmin:.2}, {lmin:.2} ms; {:.2}, {:.2})",
                sel.len(),
                b / l,
                b / z,
                l / z,
                bmin / lmin,
                bmin / zmin,
            );
            if std::env::var("WARNOCK_STATS").is_ok() {
                println!("  bvh:  {}\n  list: {}", sv[k].0, sv[k].1);
            }
        }
    }
}

/// Median obvhs build times over the rows' screen boxes, for a few settings.
fn build_times(tris: &prism_core::ScreenTriangles, sel: &[u32], reps: usize) {
    use obvhs::BvhBuildParams;
    use obvhs::aabb::Aabb;
    let aabbs: Vec<Aabb> = sel
        .iter()
        .map(|&r| {
            let xy = &tris.xy[r as usize];
            let (mut lo, mut hi) = (xy[0], xy[0]);
            for v in &xy[1..] {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
            let (z0, z1) = tris.depth_range(r as usize);
            Aabb::new(
                glam::Vec3A::new(lo.x as f32 / 256.0, lo.y as f32 / 256.0, z0),
                glam::Vec3A::new(
                    hi.x as f32 / 256.0 + 1.0,
                    hi.y as f32 / 256.0 + 1.0,
                    z1 + 1e-3,
                ),
            )
        })
        .collect();
    let settings = [
        ("fastest", BvhBuildParams::fastest_build()),
        (
            "fastest+leaf4",
            BvhBuildParams {
                max_prims_per_leaf: 4,
                ..BvhBuildParams::fastest_build()
            },
        ),
        ("very_fast", BvhBuildParams::very_fast_build()),
        ("fast", BvhBuildParams::fast_build()),
    ];
    for (name, params) in settings {
        let mut t = Vec::new();
        let mut nodes = 0;
        for _ in 0..reps {
            let start = Instant::now();
            let bvh = obvhs::bvh2::builder::build_bvh2(
                &aabbs,
                params,
                &mut std::time::Duration::default(),
            );
            t.push(start.elapsed().as_secs_f64() * 1e3);
            nodes = bvh.nodes.len();
        }
        println!("  obvhs {name}: {:.2} ms, {nodes} nodes", median(&mut t));
    }
}
