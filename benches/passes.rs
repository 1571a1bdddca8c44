//! One group per pass that is not a hidden-surface algorithm: the geometry stage and back-face
//! detection over the tables, in triangles per second; and the hidden-surface algorithms side by
//! side on the same screen table (visibility only), in triangles per second, each on rayon's
//! global pool and on one thread.
//!
//! Scenes: a sphere and a field of 100k triangles and the real models of ../shared/models.
//! `cargo bench --bench passes`; `PRISM_BENCH_FULL=1` adds the 1M-triangle cases.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use prism::hsr::backface::{self, BackfaceConfig, BackfaceMethod};
use prism::pipeline::{self, Frame, FrameConfig, HsrAlgorithm};
use prism::{ScreenTriangles, geometry};

fn cases() -> Vec<common::Case> {
    let mut cases = vec![common::sphere(100_000), common::field(100_000)];
    if common::full() {
        cases.push(common::sphere(1_000_000));
    }
    cases.extend(common::real_models());
    cases
}

fn geometry_and_backface(c: &mut Criterion) {
    for case in cases() {
        let camera = common::camera(&case.scene, (1920, 1080));
        let n = case.scene.triangles.len() as u64;

        let mut group = c.benchmark_group(format!("geometry/{}", case.name));
        group.throughput(Throughput::Elements(n));
        let mut out = ScreenTriangles::default();
        group.bench_function("transform", |b| {
            b.iter(|| geometry::transform_into(&case.scene, &camera, &mut out))
        });
        group.finish();

        let mut group = c.benchmark_group(format!("backface/{}", case.name));
        group.throughput(Throughput::Elements(n));
        let mut flags = Vec::new();
        group.bench_function("object-space-seq", |b| {
            b.iter(|| backface::classify_scene_into(&case.scene, &camera, black_box(&mut flags)))
        });
        group.bench_function("object-space-par", |b| {
            b.iter(|| {
                backface::classify_scene_par_into(&case.scene, &camera, black_box(&mut flags))
            })
        });
        let screen = geometry::transform(&case.scene, &camera);
        for method in [BackfaceMethod::ObjectSpace, BackfaceMethod::ScreenSpace] {
            let config = BackfaceConfig { method, cull: true };
            group.bench_function(BenchmarkId::new("select", format!("{method:?}")), |b| {
                b.iter(|| backface::select(&case.scene, &camera, &screen, &config))
            });
        }
        group.finish();
    }
}

/// Every hidden-surface algorithm on the same prepared frame: `<algorithm>` on rayon's global
/// pool and `<algorithm>-1thread` on a pool of one, side by side.
fn visibility(c: &mut Criterion) {
    let one = common::pool(1);
    for case in cases() {
        let camera = common::camera(&case.scene, (1920, 1080));
        let mut group = c.benchmark_group(format!("visibility/{}/1920x1080", case.name));
        group.sample_size(10);
        for hsr in HsrAlgorithm::ALL {
            let config = FrameConfig::with_hsr(hsr);
            let mut frame = Frame::new(&camera);
            pipeline::prepare(&case.scene, &camera, &config, &mut frame);
            group.throughput(Throughput::Elements(frame.selection.rows.len() as u64));
            group.bench_function(hsr.name(), |b| {
                b.iter(|| pipeline::visibility(&case.scene, &camera, &config, &mut frame))
            });
            group.bench_function(format!("{}-1thread", hsr.name()), |b| {
                one.install(|| {
                    b.iter(|| pipeline::visibility(&case.scene, &camera, &config, &mut frame))
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, geometry_and_backface, visibility);
criterion_main!(benches);
