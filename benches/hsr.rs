//! Hidden-surface removal benches: the z-buffer's visibility pass alone.
//!
//! Group `zbuffer/<scene>/<width>x<height>`, one id per variant, side by side in one run:
//! `reference` (the straightforward scan), `tiled-seq` (tiled, no rayon), `tiled-1t` and
//! `tiled-2t` (tiled on rayon pools of 1 and 2 threads). Throughput is the selected triangles, so
//! reports read in triangles per second. Scenes: procedural 1k–100k (1M and 4K with
//! `PRISM_BENCH_FULL=1`), depth-complex sphere clouds, and FlightHelmet when ../shared exists.
//!
//! Run: `cargo bench --bench hsr` (a few minutes), `PRISM_BENCH_FULL=1 cargo bench --bench hsr`,
//! or filter: `cargo bench --bench hsr -- FlightHelmet/1920x1080`.

#![allow(missing_docs)]

mod common;

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use prism::VisibilityBuffer;
use prism::hsr::zbuffer::{self, ZBufferConfig};

fn zbuffer_benches(c: &mut Criterion) {
    let mut cases = common::procedural_cases();
    cases.extend(common::flight_helmet());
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
            let seq = ZBufferConfig { parallel: false };
            group.bench_function(BenchmarkId::from_parameter("tiled-seq"), |b| {
                b.iter(|| black_box(zbuffer::render_with(&tris, &selection, &mut vis, &seq)));
            });
            for (name, pool) in [("tiled-1t", &one), ("tiled-2t", &two)] {
                group.bench_function(BenchmarkId::from_parameter(name), |b| {
                    pool.install(|| {
                        b.iter(|| black_box(zbuffer::render_into(&tris, &selection, &mut vis)))
                    });
                });
            }
            group.finish();
        }
    }
}

criterion_group!(benches, zbuffer_benches);
criterion_main!(benches);
