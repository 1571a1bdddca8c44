//! Whole-frame benches: every hidden-surface algorithm ([`HsrAlgorithm::ALL`]) through the
//! pipeline with Phong shading and Blinn-Phong lighting, and the `euc` crate as a peer rendering
//! the same triangles with the same camera and a Blinn-Phong fragment shader, in one group so
//! the report reads Prism's time over euc's from one run.
//!
//! Group `frame/<scene>/<width>x<height>`: `prism-<algorithm>` (rayon's global pool),
//! `prism-zbuffer-1thread` (the z-buffer frame on a one-thread pool: euc draws on one thread) and
//! `euc`. Every Prism frame ends with the exact 8-bit sRGB encode; euc's fragment shader clamps
//! and packs its colour. Throughput is pixels. Scenes: the procedural matrix and the real
//! models of `../shared/models` ([`common::REAL_MODELS`], skipped with a message without it).
//! Every scene has exactly one light, and euc's shader sums that same light: the procedural
//! scenes' point light, and for the real models the targets' directional light
//! ([`common::one_directional_light`], which replaces a model's own).
//! Run: `cargo bench --bench frame` (`PRISM_BENCH_FULL=1` for the huge cases).
#![allow(missing_docs)]

mod common;

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use euc::buffer::Buffer2d;
use euc::rasterizer::{BackfaceCullingEnabled, Triangles};
use euc::{Interpolate, Pipeline};
use glam::{Mat4, Vec3};
use prism::pipeline::{self, Frame, FrameConfig, HsrAlgorithm};
use prism::{LightKind, Lights};

/// World position and normal, interpolated by euc.
#[derive(Clone, Copy)]
struct Varyings([f32; 6]);

impl Interpolate for Varyings {
    #[inline(always)]
    fn lerp2(a: Self, b: Self, x: f32, y: f32) -> Self {
        Varyings(std::array::from_fn(|i| a.0[i] * x + b.0[i] * y))
    }
    #[inline(always)]
    fn lerp3(a: Self, b: Self, c: Self, x: f32, y: f32, z: f32) -> Self {
        Varyings(std::array::from_fn(|i| {
            a.0[i] * x + b.0[i] * y + c.0[i] * z
        }))
    }
}

/// The one light of a bench scene, as euc's shader sums it.
#[derive(Clone, Copy)]
enum EucLight {
    /// A point light at this position (no attenuation, as the common scenes' one).
    Point(Vec3),
    /// A directional light: the unit direction towards it.
    Towards(Vec3),
}

impl EucLight {
    /// The scene's light.
    ///
    /// # Panics
    /// Unless the scene has exactly one light, a point or a directional one: a bench scene.
    fn of(lights: &Lights) -> Self {
        assert_eq!(lights.len(), 1, "euc's shader matches one light");
        match lights.kind[0] {
            LightKind::Point => EucLight::Point(lights.position[0]),
            LightKind::Directional => EucLight::Towards(-lights.direction[0]),
            LightKind::Spot => panic!("euc's shader has no spot light"),
        }
    }
}

/// Blinn-Phong with the scene's one light.
struct EucBlinn<'a> {
    view_projection: Mat4,
    positions: &'a [Vec3],
    normals: &'a [Vec3],
    eye: Vec3,
    light: EucLight,
}

impl Pipeline for EucBlinn<'_> {
    type Vertex = u32;
    type VsOut = Varyings;
    type Pixel = u32;

    #[inline(always)]
    fn vert(&self, v: &u32) -> ([f32; 4], Varyings) {
        let p = self.positions[*v as usize];
        let n = self.normals[*v as usize];
        let clip = self.view_projection * p.extend(1.0);
        (clip.to_array(), Varyings([p.x, p.y, p.z, n.x, n.y, n.z]))
    }

    #[inline(always)]
    fn frag(&self, v: &Varyings) -> u32 {
        let p = Vec3::new(v.0[0], v.0[1], v.0[2]);
        let n = Vec3::new(v.0[3], v.0[4], v.0[5]).normalize_or_zero();
        let l = match self.light {
            EucLight::Point(q) => (q - p).normalize_or_zero(),
            EucLight::Towards(l) => l,
        };
        let h = (l + (self.eye - p).normalize_or_zero()).normalize_or_zero();
        let c = Vec3::new(0.1, 0.1, 0.12)
            + Vec3::new(0.7, 0.5, 0.3) * n.dot(l).max(0.0)
            + Vec3::splat(0.5) * n.dot(h).max(0.0).powf(32.0);
        let c = (c.clamp(Vec3::ZERO, Vec3::ONE) * 255.0).as_uvec3();
        c.x << 16 | c.y << 8 | c.z
    }
}

fn frame_benches(c: &mut Criterion) {
    let mut cases = common::procedural_cases();
    cases.extend(common::real_models().into_iter().map(|mut case| {
        common::one_directional_light(&mut case.scene);
        case
    }));
    for case in &cases {
        let scene = &case.scene;
        let indices: Vec<u32> = scene.triangles.vertices.iter().flatten().copied().collect();
        for res in common::resolutions() {
            let camera = common::camera(scene, res);
            let mut group = c.benchmark_group(format!("frame/{}/{}x{}", case.name, res.0, res.1));
            group
                .sample_size(10)
                .warm_up_time(Duration::from_millis(300))
                .measurement_time(Duration::from_secs(1));
            group.throughput(Throughput::Elements(u64::from(res.0) * u64::from(res.1)));
            let mut frame = Frame::new(&camera);
            // Each algorithm's frame as `prism render` makes it: the z-buffer keeps no depths
            // (`FrameConfig::keep_depth` off), the others fill them as part of their work.
            for algorithm in HsrAlgorithm::ALL {
                let config = FrameConfig {
                    hsr: algorithm,
                    ..common::blinn_phong_frame()
                };
                group.bench_function(
                    BenchmarkId::from_parameter(format!("prism-{}", algorithm.name())),
                    |b| {
                        b.iter(|| black_box(pipeline::render(scene, &camera, &config, &mut frame)));
                    },
                );
            }
            // Like for like with euc, which draws on one thread: the z-buffer frame on a pool of one.
            let one = common::pool(1);
            let config = common::blinn_phong_frame();
            group.bench_function(BenchmarkId::from_parameter("prism-zbuffer-1thread"), |b| {
                one.install(|| {
                    b.iter(|| black_box(pipeline::render(scene, &camera, &config, &mut frame)));
                });
            });
            let euc = EucBlinn {
                view_projection: camera.view_projection(),
                positions: &scene.vertices.position,
                normals: &scene.vertices.normal,
                eye: camera.eye(),
                light: EucLight::of(&scene.lights),
            };
            let (w, h) = (res.0 as usize, res.1 as usize);
            let mut color = Buffer2d::new([w, h], 0u32);
            let mut depth = Buffer2d::new([w, h], 1.0f32);
            group.bench_function(BenchmarkId::from_parameter("euc"), |b| {
                b.iter(|| {
                    euc::Target::clear(&mut color, 0);
                    euc::Target::clear(&mut depth, 1.0);
                    euc.draw::<Triangles<_, BackfaceCullingEnabled>, _>(
                        &indices,
                        &mut color,
                        Some(&mut depth),
                    );
                });
            });
            // A sanity line: both renderers should cover about the same pixels (printed when
            // both ran: a filter may have skipped either, leaving its buffer empty).
            let euc_covered = depth.as_ref().iter().filter(|&&d| d < 1.0).count();
            if frame.vis.covered() > 0 && euc_covered > 0 {
                eprintln!(
                    "{}: covered pixels prism {} euc {}",
                    case.name,
                    frame.vis.covered(),
                    euc_covered
                );
            }
            group.finish();
        }
    }
}

criterion_group!(benches, frame_benches);
criterion_main!(benches);
