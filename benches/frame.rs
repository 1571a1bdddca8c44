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

use common::peer::EucFrame;
use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use prism::pipeline::{self, Frame, FrameConfig, HsrAlgorithm};

fn frame_benches(c: &mut Criterion) {
    let mut cases = common::procedural_cases();
    cases.extend(common::real_models().into_iter().map(|mut case| {
        common::one_directional_light(&mut case.scene);
        case
    }));
    for case in &cases {
        let scene = &case.scene;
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
            let mut euc = EucFrame::new(scene, &camera);
            group.bench_function(BenchmarkId::from_parameter("euc"), |b| {
                b.iter(|| euc.draw());
            });
            // A sanity line: both renderers should cover about the same pixels (printed when
            // both ran: a filter may have skipped either, leaving its buffer empty).
            let euc_covered = euc.covered();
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
