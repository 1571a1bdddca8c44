//! Shading and encode timings for performance work, min and median of N runs (wall clock; the
//! minimum is the robust figure on a shared machine).
//!
//! `cargo run --release -p prism-shade --example shade_timing -- [bench|helmet] [iters]`
//!
//! - `bench`: the scene of `benches/shade.rs` (sphere cloud over a wavy field, three lights).
//! - `helmet`: FlightHelmet from `../shared/models` with one directional light (issue 6).
//!
//! Prints, per shading mode and specular law, sequential and 2-thread times and their ratio, and
//! the sRGB encode of the frame (`linear_planes_to_srgb8`, sequential and parallel).
#![allow(missing_docs)]

use std::path::Path;
use std::time::Instant;

use glam::Vec3;
use prism_core::{Camera, FrameSize, Image, Projection, Scene, geometry, procedural};
use prism_shade::{Lighting, ShadeConfig, Shading};

fn bench_scene() -> Scene {
    procedural::lit_cloud_scene(procedural::CloudDetail::BENCH)
}

fn helmet() -> Option<Scene> {
    let models = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared").join("models"))
        .find(|m| m.is_dir())?;
    let mut scene = prism_io::load(&models.join("FlightHelmet/glTF/FlightHelmet.gltf"))
        .ok()?
        .scene;
    let mut lights = prism_core::Lights {
        ambient: Vec3::splat(0.1),
        ..Default::default()
    };
    lights.push_directional(Vec3::new(-0.4, -0.8, -0.6), Vec3::ONE);
    scene.lights = lights;
    Some(scene)
}

fn time(iters: usize, mut f: impl FnMut()) -> (f64, f64) {
    f();
    let mut t: Vec<f64> = (0..iters)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

/// Nanoseconds the calling thread has run on a CPU (Linux `schedstat`; 0 elsewhere).
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// Min and median CPU time (all threads of `pool` together) of `f` run in `pool`: unlike the
/// wall clock, it does not count the time other processes hold the CPUs.
fn cpu_time(pool: &rayon::ThreadPool, iters: usize, mut f: impl FnMut() + Send) -> (f64, f64) {
    let busy = || pool.broadcast(|_| thread_cpu_ns()).iter().sum::<u64>();
    pool.install(&mut f);
    let mut t: Vec<f64> = (0..iters)
        .map(|_| {
            let c = busy();
            pool.install(&mut f);
            (busy() - c) as f64 * 1e-6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map_or("bench", String::as_str);
    let iters: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(15);
    let scene = match which {
        "helmet" => match helmet() {
            Some(s) => s,
            None => {
                println!("skipping: FlightHelmet not found");
                return;
            }
        },
        _ => bench_scene(),
    };
    let size = FrameSize::new(1920, 1080).expect("size");
    let camera = Camera::fit(
        &scene.bounds().expect("bounds"),
        Projection::perspective_default(),
        size,
    );
    let screen = geometry::transform(&scene, &camera);
    let rows: Vec<u32> = (0..screen.len() as u32)
        .filter(|&r| {
            let src = screen.source[r as usize].index();
            scene.triangles.double_sided[src] || screen.signed_area2(r as usize) < 0
        })
        .collect();
    let vis = prism_hsr::zbuffer::render(&screen, &rows);
    println!(
        "{which}: {} triangles, {} screen rows, {} covered pixels of {}",
        scene.triangles.len(),
        screen.len(),
        vis.covered(),
        size.pixels()
    );
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let mut image = Image::new(size, Vec3::ZERO);
    let mut other = Image::new(FrameSize::new(16, 16).expect("size"), Vec3::ZERO);
    let (c1, _) = time(iters, || {
        std::mem::swap(&mut image, &mut other);
        image.clear(size, Vec3::splat(0.5));
        std::mem::swap(&mut image, &mut other);
    });
    println!("memory floor: Image::clear of the frame (one thread) {c1:.2} ms");
    for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        for lighting in [Lighting::Phong, Lighting::Blinn] {
            let config = ShadeConfig {
                shading,
                lighting,
                ..ShadeConfig::default()
            };
            let name = format!("{shading:?}-{lighting:?}");
            if args.get(3).is_some_and(|f| !name.contains(f.as_str())) {
                continue;
            }
            let (s1, m1) = one.install(|| {
                time(iters, || {
                    prism_shade::shade_into(&scene, &screen, &vis, &camera, &config, &mut image)
                })
            });
            let (s2, m2) = two.install(|| {
                time(iters, || {
                    prism_shade::shade_into(&scene, &screen, &vis, &camera, &config, &mut image)
                })
            });
            println!(
                "{:<18} 1 thread {s1:7.2} ms (median {m1:7.2})  2 threads {s2:7.2} ms (median {m2:7.2})  speed-up {:.2}×  {:.0} Mpix/s (2 threads)",
                name,
                s1 / s2,
                size.pixels() as f64 / s2 / 1e3
            );
            let (c1, cm1) = cpu_time(&one, iters, || {
                prism_shade::shade_into(&scene, &screen, &vis, &camera, &config, &mut image)
            });
            let (c2, cm2) = cpu_time(&two, iters, || {
                prism_shade::shade_into(&scene, &screen, &vis, &camera, &config, &mut image)
            });
            println!(
                "{:<18} CPU time: 1 thread {c1:7.2} ms (median {cm1:7.2})  2 threads {c2:7.2} ms (median {cm2:7.2}, both threads)",
                name
            );
        }
    }
    let mut out = vec![0u8; size.pixels() * 3];
    let src = [&image.r[..], &image.g[..], &image.b[..]];
    let (e1, _) = time(iters, || {
        prism_color::rgb::linear_planes_to_srgb8_seq(src, &mut out)
    });
    let (e2, _) = two.install(|| {
        time(iters, || {
            prism_color::rgb::linear_planes_to_srgb8(src, &mut out)
        })
    });
    println!(
        "encode             seq {e1:7.2} ms  2 threads {e2:7.2} ms  speed-up {:.2}×",
        e1 / e2
    );
    let config = ShadeConfig {
        shading: Shading::Phong,
        lighting: Lighting::Blinn,
        ..ShadeConfig::default()
    };
    let (f2, fm) = two.install(|| {
        time(iters, || {
            prism_shade::shade_into(&scene, &screen, &vis, &camera, &config, &mut image);
            prism_color::rgb::linear_planes_to_srgb8([&image.r, &image.g, &image.b], &mut out);
        })
    });
    println!("Phong-Blinn + encode, 2 threads: {f2:.2} ms (median {fm:.2})");
}
