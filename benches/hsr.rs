//! Hidden-surface removal benches: the z-buffer's visibility pass alone, and the geometry stage
//! that feeds it.
//!
//! Group `zbuffer/<scene>/<width>x<height>`, one id per variant, side by side in one run:
//! `reference` (the straightforward scan), `banded-seq` (`parallel: false`: the bands one after
//! another on the calling thread), `banded-1t` (the default on a 1-thread pool: the same) and
//! `banded-2t` (the banded pass on a 2-thread pool). Group `geometry/<scene>/<width>x<height>`: `seq`
//! (`geometry::transform_into`), `par-1t` and `par-2t` (the pipeline's `transform_parallel` on
//! pools of 1 and 2 threads). Throughput is the selected (scene) triangles, so reports read in
//! triangles per second. Scenes: procedural 1k–100k (1M and 4K with
//! `PRISM_BENCH_FULL=1`), depth-complex sphere clouds, and the real models of ../shared/models
//! (Duck to FlightHelmet, see `common::REAL_MODELS`) when it exists.
//!
//! Run: `cargo bench --bench hsr` (a few minutes), `PRISM_BENCH_FULL=1 cargo bench --bench hsr`,
//! or filter: `cargo bench --bench hsr -- FlightHelmet/1920x1080`.

#![allow(missing_docs)]

mod common;

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use prism::VisibilityBuffer;
use prism::hsr::zbuffer::{self, ZBufferConfig};
use prism::pipeline::{self, GeometryScratch};
use prism::{ScreenTriangles, geometry};

fn zbuffer_benches(c: &mut Criterion) {
    let mut cases = common::procedural_cases();
    cases.extend(common::real_models());
    let (one, two) = (common::pool(1), common::pool(2));
    for case in &cases {
        for res in common::resolutions() {
            let camera = common::camera(&case.scene, res);
            let (tris, selection) = common::screen(&case.scene, &camera);
            let mut group = c.benchmark_group(format!("zbuffer/{}/{}x{}", case.name, res.0, res.1));
            group
                .sample_size(10)
                .warm_up_time(Duration::from_millis(300))
                .measurement_time(Duration::from_secs(1));
            group.throughput(Throughput::Elements(selection.len() as u64));
            let mut vis = VisibilityBuffer::new(tris.size);
            // The huge reference scans are slow; only the default matrix runs them everywhere.
            if selection.len() <= 200_000 || common::full() {
                group.bench_function(BenchmarkId::from_parameter("reference"), |b| {
                    b.iter(|| black_box(zbuffer::render_reference(&tris, &selection, &mut vis)));
                });
            }
            let seq = ZBufferConfig {
                parallel: false,
                ..ZBufferConfig::default()
            };
            group.bench_function(BenchmarkId::from_parameter("banded-seq"), |b| {
                b.iter(|| black_box(zbuffer::render_with(&tris, &selection, &mut vis, &seq)));
            });
            for (name, pool) in [("banded-1t", &one), ("banded-2t", &two)] {
                group.bench_function(BenchmarkId::from_parameter(name), |b| {
                    pool.install(|| {
                        b.iter(|| black_box(zbuffer::render_into(&tris, &selection, &mut vis)))
                    });
                });
            }
            group.finish();

            let mut group =
                c.benchmark_group(format!("geometry/{}/{}x{}", case.name, res.0, res.1));
            group
                .sample_size(10)
                .warm_up_time(Duration::from_millis(300))
                .measurement_time(Duration::from_secs(1));
            group.throughput(Throughput::Elements(case.scene.triangles.len() as u64));
            let mut out = ScreenTriangles::default();
            group.bench_function(BenchmarkId::from_parameter("seq"), |b| {
                b.iter(|| black_box(geometry::transform_into(&case.scene, &camera, &mut out)));
            });
            let mut scratch = GeometryScratch::default();
            for (name, pool) in [("par-1t", &one), ("par-2t", &two)] {
                group.bench_function(BenchmarkId::from_parameter(name), |b| {
                    pool.install(|| {
                        b.iter(|| {
                            black_box(pipeline::transform_parallel(
                                &case.scene,
                                &camera,
                                &mut scratch,
                                &mut out,
                            ))
                        })
                    });
                });
            }
            group.finish();
        }
    }
}

criterion_group!(benches, zbuffer_benches);
criterion_main!(benches);
