//! The speed targets of the project, as one criterion group: FlightHelmet at 1920×1080 with the
//! camera `prism render` fits to it (perspective, 45°, looking from `(0.45, 0.35, 1)`), back faces
//! culled, one directional light (`--light dir:-0.3,-1,-0.5`), per-pixel Blinn-Phong and the sRGB
//! encode — the whole frame, the visibility pass alone (z-buffer and Warnock, depths kept; and
//! the z-buffer as the frame runs it, ids only: `visibility-zbuffer-ids`) and the shading pass
//! alone, each on 2 threads and right after on 1 (the scaling target), and the frame at
//! 3840×2160.
//!
//! `cargo bench --bench targets` (needs `../shared`; skips with a message without it). The same
//! frame from the command line: `prism render FlightHelmet.gltf --size 1920x1080 --lighting blinn
//! --light dir:-0.3,-1,-0.5 --frames 30 --stats`.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

mod common;

use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, black_box, criterion_group, criterion_main};
use prism::FrameSize;
use prism::pipeline::{self, Frame, FrameConfig, HsrAlgorithm};
use prism::shade::Target;
use rayon::ThreadPool;

fn targets(c: &mut Criterion) {
    let Some(case) = common::flight_helmet() else {
        return;
    };
    let mut scene = case.scene;
    common::one_directional_light(&mut scene);
    let bounds = scene.bounds().expect("FlightHelmet has bounds");
    let config = common::blinn_phong_frame();
    for (w, h) in [(1920, 1080), (3840, 2160)] {
        let size = FrameSize::new(w, h).expect("a valid size");
        let camera = common::target_camera(&bounds, size);
        let mut group = c.benchmark_group(format!("targets/FlightHelmet/{w}x{h}"));
        group
            .sample_size(30)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(2));
        let mut frame = Frame::new(&camera);
        // Each measurement on 2 threads and then at once on 1 (`on_pools`).
        let pools = [2, 1].map(|threads| (threads, common::pool(threads)));
        on_pools(&mut group, &pools, "frame", || {
            pipeline::render(&scene, &camera, &config, &mut frame)
        });
        if w == 1920 {
            // The visibility benches time the pass alone on the prepared frame (prepared here,
            // not left by the frame bench, which a filter may skip), filling the whole
            // visibility buffer (depths included, which the frame, like `prism render`, does
            // not keep) — and the z-buffer once more as the frame runs it, ids only (`-ids`).
            pipeline::prepare(&scene, &camera, &config, &mut frame);
            let runs = [
                (HsrAlgorithm::ZBuffer, true, ""),
                (HsrAlgorithm::ZBuffer, false, "-ids"),
                (HsrAlgorithm::Warnock, true, ""),
            ];
            for (hsr, keep_depth, suffix) in runs {
                let config = FrameConfig {
                    hsr,
                    keep_depth,
                    ..config
                };
                let name = format!("visibility-{}{suffix}", hsr.name());
                on_pools(&mut group, &pools, &name, || {
                    pipeline::visibility(&scene, &camera, &config, &mut frame)
                });
            }
            // The z-buffer's visibility again, for the shading bench.
            pipeline::render(&scene, &camera, &config, &mut frame);
            on_pools(&mut group, &pools, "shade", || {
                prism::shade::shade_to(
                    &scene,
                    &frame.screen,
                    &frame.vis,
                    &camera,
                    &config.shade,
                    Target::Srgb8(&mut frame.rgb8),
                )
            });
        }
        group.finish();
    }
}

/// Benches `f` as `{name}/{threads}-threads` on each pool in turn, so that the runs the scaling
/// target compares are seconds apart (this machine's speed drifts over a bench's minutes).
fn on_pools<R: Send>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    pools: &[(usize, ThreadPool)],
    name: &str,
    mut f: impl FnMut() -> R + Send,
) {
    for (threads, pool) in pools {
        group.bench_function(format!("{name}/{threads}-threads"), |b| {
            pool.install(|| b.iter(|| black_box(f())));
        });
    }
}

criterion_group!(benches, targets);
criterion_main!(benches);
