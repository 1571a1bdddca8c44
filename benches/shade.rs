//! Shading and halftoning throughput over a 1920 × 1080 frame, in pixels per second.
//!
//! Shading: every mode (flat, Gouraud, Phong) × specular law (Phong, Blinn) over the visibility
//! buffer of a seeded procedural scene (a sphere cloud over a wavy field, three lights: directional,
//! point, Warn spot with cone and flaps), sequential and parallel. Encode: the shaded frame to
//! 8-bit sRGB (`linear_planes_to_srgb8`, what prism-io's PNG writer calls), sequential and
//! parallel. Halftoning: every method over the shaded frame (one ink), sequential and parallel
//! where the method is parallel, and AM with CMYK separation.
//!
//! `seq` is `parallel: false` (or the `*_seq` function); `par` is rayon's global pool.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use prism_core::{Camera, FrameSize, Image, Projection, Scene, geometry, procedural};
use prism_shade::halftone::{self, HalftoneConfig, Inks, Kernel, Method, Spot};
use prism_shade::{Lighting, ShadeConfig, Shading};

fn scene() -> Scene {
    procedural::lit_cloud_scene(procedural::CloudDetail::BENCH)
}

fn bench_shade(c: &mut Criterion) {
    let scene = scene();
    let size = FrameSize::new(1920, 1080).expect("size");
    let camera = Camera::fit(
        &scene.bounds().expect("bounds"),
        Projection::perspective_default(),
        size,
    );
    let screen = geometry::transform(&scene, &camera);
    let rows: Vec<u32> = (0..screen.len() as u32).collect();
    let vis = prism_hsr::zbuffer::render(&screen, &rows);
    let mut image = Image::new(size, Vec3::ZERO);
    let mut group = c.benchmark_group("shade");
    group.throughput(Throughput::Elements(size.pixels() as u64));
    group.sample_size(10);
    for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        for lighting in [Lighting::Phong, Lighting::Blinn] {
            for parallel in [false, true] {
                let config = ShadeConfig {
                    shading,
                    lighting,
                    parallel,
                    ..ShadeConfig::default()
                };
                let name = format!("{shading:?}-{lighting:?}").to_lowercase();
                let variant = if parallel { "par" } else { "seq" };
                group.bench_function(BenchmarkId::new(name, variant), |b| {
                    b.iter(|| {
                        prism_shade::shade_into(&scene, &screen, &vis, &camera, &config, &mut image)
                    });
                });
            }
        }
    }
    group.finish();

    // The encode of the last shaded frame (Phong-Blinn).
    let mut out = vec![0u8; size.pixels() * 3];
    let mut group = c.benchmark_group("encode");
    group.throughput(Throughput::Elements(size.pixels() as u64));
    group.sample_size(20);
    let planes = [&image.r[..], &image.g[..], &image.b[..]];
    group.bench_function(BenchmarkId::new("srgb8", "seq"), |b| {
        b.iter(|| prism_color::rgb::linear_planes_to_srgb8_seq(planes, &mut out));
    });
    group.bench_function(BenchmarkId::new("srgb8", "par"), |b| {
        b.iter(|| prism_color::rgb::linear_planes_to_srgb8(planes, &mut out));
    });
    group.finish();
}

fn bench_halftone(c: &mut Criterion) {
    let scene = scene();
    let size = FrameSize::new(1920, 1080).expect("size");
    let camera = Camera::fit(
        &scene.bounds().expect("bounds"),
        Projection::perspective_default(),
        size,
    );
    let screen = geometry::transform(&scene, &camera);
    let rows: Vec<u32> = (0..screen.len() as u32).collect();
    let vis = prism_hsr::zbuffer::render(&screen, &rows);
    let image = prism_shade::shade(
        &scene,
        &screen,
        &vis,
        &camera,
        &ShadeConfig {
            shading: Shading::Phong,
            ..ShadeConfig::default()
        },
    );
    // Warm the cached threshold arrays outside the measurement.
    let _ = halftone::blue_noise::thresholds_64();
    let _ = Spot::Euclidean.texture();
    let methods = [
        (
            "am8",
            Method::Am {
                cell: 8.0,
                spot: Spot::Euclidean,
            },
            true,
        ),
        ("bayer8", Method::Bayer { order: 3 }, true),
        ("bluenoise", Method::BlueNoise, true),
        (
            "floyd-steinberg",
            Method::ErrorDiffusion {
                kernel: Kernel::FloydSteinberg,
                serpentine: true,
            },
            false,
        ),
        (
            "jjn",
            Method::ErrorDiffusion {
                kernel: Kernel::JarvisJudiceNinke,
                serpentine: true,
            },
            false,
        ),
        (
            "stucki",
            Method::ErrorDiffusion {
                kernel: Kernel::Stucki,
                serpentine: true,
            },
            false,
        ),
    ];
    let mut group = c.benchmark_group("halftone");
    for parallel in [false, true] {
        let config = HalftoneConfig {
            inks: Inks::Cmyk,
            parallel,
            ..HalftoneConfig::default()
        };
        let variant = if parallel { "par" } else { "seq" };
        group.throughput(Throughput::Elements(size.pixels() as u64));
        group.sample_size(10);
        group.bench_function(BenchmarkId::new("am8-cmyk", variant), |b| {
            b.iter(|| halftone::halftone(&image, &config))
        });
    }
    group.throughput(Throughput::Elements(size.pixels() as u64));
    group.sample_size(10);
    for (name, method, has_par) in methods {
        let variants: &[bool] = if has_par { &[false, true] } else { &[false] };
        for &parallel in variants {
            let config = HalftoneConfig {
                method,
                parallel,
                ..HalftoneConfig::default()
            };
            let variant = if parallel { "par" } else { "seq" };
            group.bench_function(BenchmarkId::new(name, variant), |b| {
                b.iter(|| halftone::halftone(&image, &config))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_shade, bench_halftone);
criterion_main!(benches);
