//! Bulk colour conversion, prism-color against palette 0.7 on the same pixels, single-threaded
//! and with rayon, side by side.
//!
//! Every group converts one seeded 512 × 512 image; throughput is in pixels (`Elements`), so
//! criterion reports Mpix/s. prism-color works on three `f32` planes; palette on its own
//! interleaved colour types, which is how each is meant to be used. Per group:
//! - `prism-seq`: the `*_seq` functions (calling thread only);
//! - `prism-par`: the default functions (rayon's global pool; the image is above
//!   `prism_color::PAR_MIN_PIXELS`);
//! - `palette`: palette's conversion in a plain loop;
//! - `palette-par`: the same loop over chunks of 16 Ki pixels with rayon.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::measurement::WallTime;
use criterion::{
    BenchmarkGroup, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main,
};
use palette::{FromColor, Hsv, LinSrgb, Srgb, Xyz};
use prism_color::hsv;
use prism_color::rgb::{self, RgbPlanes};
use rayon::prelude::*;

const W: u32 = 512;
/// Pixels per rayon work item of the palette-par variants.
const CHUNK: usize = 1 << 14;
const H: u32 = 512;

/// Seeded xorshift bytes: an `W × H` interleaved 8-bit sRGB image.
fn image() -> Vec<u8> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..W as usize * H as usize * 3)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 24) as u8
        })
        .collect()
}

/// A group's two prism rows: `convert(false)` runs the `_seq` conversion, `convert(true)` the
/// default (parallel) one.
fn prism_rows(g: &mut BenchmarkGroup<'_, WallTime>, n: usize, mut convert: impl FnMut(bool)) {
    g.bench_function(BenchmarkId::new("prism-seq", n), |b| {
        b.iter(|| convert(false))
    });
    g.bench_function(BenchmarkId::new("prism-par", n), |b| {
        b.iter(|| convert(true))
    });
}

/// A group's two palette rows: `f` over `input` into `out` in a plain loop, and over chunks of
/// [`CHUNK`] pixels with rayon.
fn palette_rows<I: Copy + Sync, O: Send>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    n: usize,
    input: &[I],
    out: &mut [O],
    f: impl Fn(I) -> O + Sync,
) {
    g.bench_function(BenchmarkId::new("palette", n), |b| {
        b.iter(|| {
            for (o, &p) in out.iter_mut().zip(black_box(input)) {
                *o = f(p);
            }
        });
    });
    g.bench_function(BenchmarkId::new("palette-par", n), |b| {
        b.iter(|| {
            out.par_chunks_mut(CHUNK)
                .zip(black_box(input).par_chunks(CHUNK))
                .for_each(|(o, i)| {
                    for (o, &p) in o.iter_mut().zip(i) {
                        *o = f(p);
                    }
                });
        });
    });
}

fn benches(c: &mut Criterion) {
    let bytes = image();
    let n = (W * H) as usize;
    let pal_in: &[Srgb<u8>] = palette::cast::from_component_slice(&bytes);

    // Inputs prepared once for the later stages.
    let lin = RgbPlanes::from_srgb8(W, H, &bytes);
    let mut xyz = RgbPlanes::new(W, H);
    rgb::linear_srgb_to_xyz_planes(lin.planes(), xyz.planes_mut());
    let mut unit = RgbPlanes::new(W, H);
    rgb::srgb8_to_unit_planes(&bytes, unit.planes_mut());
    let mut hsvp = RgbPlanes::new(W, H);
    hsv::rgb_to_hsv_planes(unit.planes(), hsvp.planes_mut());
    let pal_lin: Vec<LinSrgb<f32>> = pal_in.iter().map(|p| p.into_linear()).collect();
    let pal_xyz: Vec<Xyz> = pal_lin.iter().map(|&l| Xyz::from_color(l)).collect();
    let pal_hsv: Vec<Hsv> = pal_in
        .iter()
        .map(|p| Hsv::from_color(p.into_format::<f32>()))
        .collect();

    let mut out_planes = RgbPlanes::new(W, H);
    let mut tmp_planes = RgbPlanes::new(W, H);
    let mut out_bytes = vec![0u8; n * 3];
    let mut pal_lin_out = vec![LinSrgb::new(0.0f32, 0.0, 0.0); n];
    let mut pal_xyz_out = vec![Xyz::new(0.0f32, 0.0, 0.0); n];
    let mut pal_hsv_out = vec![Hsv::new(0.0f32, 0.0, 0.0); n];
    let mut pal_srgb_out = vec![Srgb::new(0u8, 0, 0); n];

    let mut g = c.benchmark_group("srgb8_to_linear");
    g.throughput(Throughput::Elements(n as u64));
    prism_rows(&mut g, n, |par| {
        if par {
            rgb::srgb8_to_linear_planes(black_box(&bytes), out_planes.planes_mut());
        } else {
            rgb::srgb8_to_linear_planes_seq(black_box(&bytes), out_planes.planes_mut());
        }
    });
    palette_rows(&mut g, n, pal_in, &mut pal_lin_out, |p| p.into_linear());
    g.finish();

    let mut g = c.benchmark_group("linear_to_xyz");
    g.throughput(Throughput::Elements(n as u64));
    prism_rows(&mut g, n, |par| {
        if par {
            rgb::linear_srgb_to_xyz_planes(black_box(&lin).planes(), out_planes.planes_mut());
        } else {
            rgb::linear_srgb_to_xyz_planes_seq(black_box(&lin).planes(), out_planes.planes_mut());
        }
    });
    palette_rows(&mut g, n, &pal_lin, &mut pal_xyz_out, Xyz::from_color);
    g.finish();

    let mut g = c.benchmark_group("srgb8_to_xyz");
    g.throughput(Throughput::Elements(n as u64));
    prism_rows(&mut g, n, |par| {
        if par {
            rgb::srgb8_to_linear_planes(black_box(&bytes), tmp_planes.planes_mut());
            rgb::linear_srgb_to_xyz_planes(tmp_planes.planes(), out_planes.planes_mut());
        } else {
            rgb::srgb8_to_linear_planes_seq(black_box(&bytes), tmp_planes.planes_mut());
            rgb::linear_srgb_to_xyz_planes_seq(tmp_planes.planes(), out_planes.planes_mut());
        }
    });
    palette_rows(&mut g, n, pal_in, &mut pal_xyz_out, |p| {
        Xyz::from_color(p.into_linear::<f32>())
    });
    g.finish();

    let mut g = c.benchmark_group("srgb8_to_hsv");
    g.throughput(Throughput::Elements(n as u64));
    prism_rows(&mut g, n, |par| {
        if par {
            hsv::srgb8_to_hsv_planes(black_box(&bytes), out_planes.planes_mut());
        } else {
            hsv::srgb8_to_hsv_planes_seq(black_box(&bytes), out_planes.planes_mut());
        }
    });
    palette_rows(&mut g, n, pal_in, &mut pal_hsv_out, |p| {
        Hsv::from_color(p.into_format::<f32>())
    });
    g.finish();

    let mut g = c.benchmark_group("xyz_to_srgb8");
    g.throughput(Throughput::Elements(n as u64));
    prism_rows(&mut g, n, |par| {
        if par {
            rgb::xyz_to_linear_srgb_planes(black_box(&xyz).planes(), tmp_planes.planes_mut());
            rgb::linear_planes_to_srgb8(tmp_planes.planes(), &mut out_bytes);
        } else {
            rgb::xyz_to_linear_srgb_planes_seq(black_box(&xyz).planes(), tmp_planes.planes_mut());
            rgb::linear_planes_to_srgb8_seq(tmp_planes.planes(), &mut out_bytes);
        }
    });
    palette_rows(&mut g, n, &pal_xyz, &mut pal_srgb_out, |x| {
        Srgb::from_linear(LinSrgb::<f32>::from_color(x))
    });
    g.finish();

    let mut g = c.benchmark_group("hsv_to_srgb8");
    g.throughput(Throughput::Elements(n as u64));
    prism_rows(&mut g, n, |par| {
        if par {
            hsv::hsv_to_rgb_planes(black_box(&hsvp).planes(), tmp_planes.planes_mut());
            rgb::unit_planes_to_srgb8(tmp_planes.planes(), &mut out_bytes);
        } else {
            hsv::hsv_to_rgb_planes_seq(black_box(&hsvp).planes(), tmp_planes.planes_mut());
            rgb::unit_planes_to_srgb8_seq(tmp_planes.planes(), &mut out_bytes);
        }
    });
    palette_rows(&mut g, n, &pal_hsv, &mut pal_srgb_out, |h| {
        Srgb::<f32>::from_color(h).into_format::<u8>()
    });
    g.finish();
}

criterion_group!(color, benches);
criterion_main!(color);
