//! The bulk plane conversions give the same bits on rayon's pool (with the default `rayon`
//! feature, above `PAR_MIN_PIXELS`) as their single-threaded `*_seq` companions, including the
//! ragged last chunk and the tail of the unrolled blocks.

use prism_color::rgb::{self, RgbPlanes};
use prism_color::{CmykConfig, cmyk, hsv};

const W: u32 = 613;
const H: u32 = 211;

fn bytes() -> Vec<u8> {
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    (0..W as usize * H as usize * 3)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 32) as u8
        })
        .collect()
}

/// Linear values over and beyond [0, 1], with NaN and signed zeros sprinkled in.
fn floats(seed: u64) -> RgbPlanes {
    let mut s = seed;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        match s % 97 {
            0 => f32::NAN,
            1 => -0.0,
            2 => 1.0,
            _ => (s >> 40) as f32 / (1u64 << 24) as f32 * 1.2 - 0.1,
        }
    };
    let mut p = RgbPlanes::new(W, H);
    for plane in p.planes_mut() {
        for v in plane.iter_mut() {
            *v = next();
        }
    }
    p
}

fn same(a: &RgbPlanes, b: &RgbPlanes) -> bool {
    a.planes()
        .iter()
        .zip(b.planes())
        .all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
}

#[test]
fn image_is_large_enough_to_go_parallel() {
    assert!((W * H) as usize > prism_color::PAR_MIN_PIXELS);
}

#[test]
fn parallel_equals_sequential_bit_exact() {
    let bytes = bytes();
    let lin = floats(7);
    let n = (W * H) as usize;

    let (mut a, mut b) = (RgbPlanes::new(W, H), RgbPlanes::new(W, H));
    rgb::srgb8_to_linear_planes(&bytes, a.planes_mut());
    rgb::srgb8_to_linear_planes_seq(&bytes, b.planes_mut());
    assert!(same(&a, &b), "srgb8_to_linear_planes");
    for (i, px) in bytes.chunks_exact(3).enumerate().step_by(101) {
        assert_eq!(a.get(i).x, rgb::srgb8_to_linear(px[0]));
        assert_eq!(a.get(i).z, rgb::srgb8_to_linear(px[2]));
    }

    rgb::srgb8_to_unit_planes(&bytes, a.planes_mut());
    rgb::srgb8_to_unit_planes_seq(&bytes, b.planes_mut());
    assert!(same(&a, &b), "srgb8_to_unit_planes");

    let (mut o1, mut o2) = (vec![0u8; n * 3], vec![0u8; n * 3]);
    rgb::linear_planes_to_srgb8(lin.planes(), &mut o1);
    rgb::linear_planes_to_srgb8_seq(lin.planes(), &mut o2);
    assert_eq!(o1, o2, "linear_planes_to_srgb8");
    for i in (0..n).step_by(37) {
        assert_eq!(o1[3 * i + 1], rgb::linear_to_srgb8(lin.g[i]), "pixel {i}");
    }

    rgb::unit_planes_to_srgb8(lin.planes(), &mut o1);
    rgb::unit_planes_to_srgb8_seq(lin.planes(), &mut o2);
    assert_eq!(o1, o2, "unit_planes_to_srgb8");

    rgb::linear_srgb_to_xyz_planes(lin.planes(), a.planes_mut());
    rgb::linear_srgb_to_xyz_planes_seq(lin.planes(), b.planes_mut());
    assert!(same(&a, &b), "linear_srgb_to_xyz_planes");
    rgb::xyz_to_linear_srgb_planes(lin.planes(), a.planes_mut());
    rgb::xyz_to_linear_srgb_planes_seq(lin.planes(), b.planes_mut());
    assert!(same(&a, &b), "xyz_to_linear_srgb_planes");

    let (mut e1, mut e2) = (lin.r.clone(), lin.r.clone());
    rgb::srgb_encode_plane(&mut e1);
    rgb::srgb_encode_plane_seq(&mut e2);
    assert!(e1.iter().zip(&e2).all(|(p, q)| p.to_bits() == q.to_bits()));
    rgb::srgb_decode_plane(&mut e1);
    rgb::srgb_decode_plane_seq(&mut e2);
    assert!(e1.iter().zip(&e2).all(|(p, q)| p.to_bits() == q.to_bits()));

    hsv::srgb8_to_hsv_planes(&bytes, a.planes_mut());
    hsv::srgb8_to_hsv_planes_seq(&bytes, b.planes_mut());
    assert!(same(&a, &b), "srgb8_to_hsv_planes");
    let hsvp = a.clone();
    rgb::srgb8_to_unit_planes(&bytes, b.planes_mut());
    hsv::rgb_to_hsv_planes(b.planes(), a.planes_mut());
    assert!(same(&a, &hsvp), "rgb_to_hsv_planes");
    hsv::hsv_to_rgb_planes(hsvp.planes(), a.planes_mut());
    hsv::hsv_to_rgb_planes_seq(hsvp.planes(), b.planes_mut());
    assert!(same(&a, &b), "hsv_to_rgb_planes");

    let unit = b.clone();
    let cfg = CmykConfig::default();
    let mut c1: Vec<Vec<f32>> = vec![vec![0.0; n]; 4];
    let mut c2: Vec<Vec<f32>> = vec![vec![0.0; n]; 4];
    {
        let [p, q, r, s] = &mut c1[..] else {
            unreachable!()
        };
        cmyk::rgb_to_cmyk_planes(unit.planes(), [p, q, r, s], &cfg);
    }
    {
        let [p, q, r, s] = &mut c2[..] else {
            unreachable!()
        };
        cmyk::rgb_to_cmyk_planes_seq(unit.planes(), [p, q, r, s], &cfg);
    }
    assert_eq!(c1, c2, "rgb_to_cmyk_planes");
    cmyk::rgb_to_cmy_planes(unit.planes(), a.planes_mut());
    cmyk::rgb_to_cmy_planes_seq(unit.planes(), b.planes_mut());
    assert!(same(&a, &b), "rgb_to_cmy_planes");
}

/// The bulk decode (dispatched at run time to an AVX2 clone where the CPU has it) gives, for
/// every pixel, exactly the scalar table value — every one of the 256 codes included, at every
/// position modulo the vector width.
#[test]
fn bulk_decode_equals_scalar_decode() {
    let mut bytes = bytes();
    for (i, b) in bytes.iter_mut().take(3 * 256 * 17).enumerate() {
        *b = ((i / 3 + i % 3 * 85) % 256) as u8;
    }
    let mut p = RgbPlanes::new(W, H);
    rgb::srgb8_to_linear_planes_seq(&bytes, p.planes_mut());
    let [r, g, b] = p.planes();
    for (i, px) in bytes.chunks_exact(3).enumerate() {
        for (plane, &code) in [r, g, b].iter().zip(px) {
            assert_eq!(
                plane[i].to_bits(),
                rgb::srgb8_to_linear(code).to_bits(),
                "pixel {i} code {code}"
            );
        }
    }
}

/// The bulk encode takes a shortcut for blocks of one colour; every pixel still gets the exact
/// scalar code — on flat runs of awkward values (NaN, −0, above 1, a threshold), on runs broken by
/// one sample in one plane, and on the random pixels between them.
#[test]
fn bulk_encode_of_flat_runs_equals_scalar_encode() {
    let mut p = floats(11);
    let n = p.r.len();
    let specials = [
        f32::NAN,
        -0.0,
        0.0,
        1.5,
        0.5,
        rgb::srgb8_to_linear(77),
        1e-7,
    ];
    let mut s = 5u64;
    let mut start = 0;
    while start < n {
        s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        let len = 1 + (s >> 33) as usize % 90;
        let end = (start + len).min(n);
        if !(s >> 20).is_multiple_of(3) {
            let c = [0, 1, 2].map(|k| specials[((s >> (40 + 4 * k)) % 7) as usize]);
            for (plane, v) in p.planes_mut().into_iter().zip(c) {
                plane[start..end].fill(v);
            }
            if (s >> 60).is_multiple_of(2) {
                // One plane breaks the run at one sample.
                p.b[(start + end) / 2] = 0.25;
            }
        }
        start = end;
    }
    let mut out = vec![0u8; 3 * n];
    rgb::linear_planes_to_srgb8_seq(p.planes(), &mut out);
    for i in 0..n {
        let want = [p.r[i], p.g[i], p.b[i]].map(rgb::linear_to_srgb8);
        assert_eq!(out[3 * i..3 * i + 3], want, "pixel {i}");
    }
}

/// The bulk HSV conversions (dispatched at run time to AVX2 clones where the CPU has them) give
/// the scalar functions' bits for every pixel, both ways, NaN and signed zeros included.
#[test]
fn bulk_hsv_equals_scalar_hsv() {
    let src = floats(13);
    let n = src.r.len();
    let mut hsvp = RgbPlanes::new(W, H);
    hsv::rgb_to_hsv_planes_seq(src.planes(), hsvp.planes_mut());
    let bits = |v: glam::Vec3| v.to_array().map(f32::to_bits);
    for i in 0..n {
        assert_eq!(
            bits(hsvp.get(i)),
            bits(hsv::rgb_to_hsv(src.get(i))),
            "rgb → hsv {i}"
        );
    }
    // Hues in [0, 360) as the planes take them (the scalar function wraps a NaN hue to 0, the
    // planes do not), S and V over and beyond [0, 1], NaN included.
    let mut h = floats(17);
    for v in h.r.iter_mut() {
        *v = if v.is_nan() {
            123.0
        } else {
            (v.abs() * 299.0) % 360.0
        };
    }
    let mut back = RgbPlanes::new(W, H);
    hsv::hsv_to_rgb_planes_seq(h.planes(), back.planes_mut());
    for i in 0..n {
        assert_eq!(
            bits(back.get(i)),
            bits(hsv::hsv_to_rgb(h.get(i))),
            "hsv → rgb {i}"
        );
    }
    let bytes = bytes();
    hsv::srgb8_to_hsv_planes_seq(&bytes, hsvp.planes_mut());
    for (i, px) in bytes.chunks_exact(3).enumerate() {
        let unit =
            glam::Vec3::from_array([px[0], px[1], px[2]].map(|c| f32::from(c) * (1.0 / 255.0)));
        assert_eq!(
            bits(hsvp.get(i)),
            bits(hsv::rgb_to_hsv(unit)),
            "srgb8 → hsv {i}"
        );
    }
}
