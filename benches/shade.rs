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
use prism_core::{
    Attenuation, Camera, Cone, FlapFrame, Flaps, FrameSize, Image, Projection, Scene, SceneBuilder,
    geometry, procedural,
};
use prism_shade::halftone::{self, HalftoneConfig, Inks, Kernel, Method, Spot};
use prism_shade::{Lighting, ShadeConfig, Shading};

fn scene() -> Scene {
    let mut b = SceneBuilder::new();
    let red = b.material(
        Vec3::splat(0.1),
        Vec3::new(0.8, 0.2, 0.1),
        Vec3::splat(0.5),
        30.0,
    );
    let blue = b.material(
        Vec3::splat(0.1),
        Vec3::new(0.1, 0.3, 0.9),
        Vec3::splat(0.9),
        80.0,
    );
    b.add_mesh(
        &procedural::sphere_cloud(60, 2.0, 0.25, 16, 32, 7),
        red,
        false,
    );
    b.add_mesh(&procedural::wavy_field(128, 3.0, 0.1), blue, true);
    let l = b.lights();
    l.ambient = Vec3::splat(0.2);
    l.push_directional(Vec3::new(-0.3, -1.0, -0.5), Vec3::splat(0.7));
    l.push_point(
        Vec3::new(1.0, 1.5, 1.0),
        Vec3::splat(3.0),
        Attenuation::Range(6.0),
    );
    let flaps = Flaps {
        frame: FlapFrame::Light,
        min: Vec3::splat(-0.6),
        max: Vec3::splat(0.6),
        enabled: [true, false, false],
    };
    l.push_spot(
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::NEG_Y,
        Vec3::splat(2.0),
        Attenuation::None,
        4.0,
        Some(Cone {
            inner: 0.3,
            outer: 0.5,
        }),
        Some(flaps),
    );
    b.build().expect("valid scene")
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
