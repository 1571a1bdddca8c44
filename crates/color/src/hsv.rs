//! HSV, the hexcone model (Smith 1978), over values and planes.
//!
//! HSV is defined on *encoded* RGB in [0, 1] (sRGB code / 255), as image editors use it. Hue is in
//! degrees, red at 0°, green at 120°, blue at 240°, always in [0, 360); saturation and value are
//! fractions. Achromatic colours (R = G = B) have S = 0 and, by convention, H = 0.
//!
//! The plane functions are written without data-dependent branches (selects only) so that the
//! compiler vectorises them.

use glam::Vec3;

#[inline(always)]
fn fmax(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

#[inline(always)]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// Normalises a hue in degrees into [0, 360) (NaN → 0).
#[must_use]
pub fn wrap_hue(degrees: f32) -> f32 {
    let h = degrees.rem_euclid(360.0);
    // rem_euclid of a tiny negative rounds to exactly 360.
    if h >= 360.0 || h.is_nan() { 0.0 } else { h }
}

#[inline(always)]
fn rgb_to_hsv_scalar(r: f32, g: f32, b: f32) -> (f32, f32, f32) {
    let max = fmax(fmax(r, g), b);
    let min = fmin(fmin(r, g), b);
    let c = max - min;
    // A subnormal chroma is grey: its reciprocal would overflow to infinity (a NaN hue).
    let inv_c = if c >= f32::MIN_POSITIVE { 1.0 / c } else { 0.0 };
    let hr = (g - b) * inv_c;
    let hg = (b - r) * inv_c + 2.0;
    let hb = (r - g) * inv_c + 4.0;
    let h = if max == r {
        hr
    } else if max == g {
        hg
    } else {
        hb
    };
    let h = if h < 0.0 { h + 6.0 } else { h };
    let h = h * 60.0;
    let h = if h >= 360.0 { h - 360.0 } else { h };
    let s = if max > 0.0 { c / max } else { 0.0 };
    (h, s, max)
}

#[inline(always)]
fn hsv_to_rgb_scalar(h: f32, s: f32, v: f32) -> (f32, f32, f32) {
    // f(n) = V − V·S·clamp(min(k, 4 − k), 0, 1), k = (n + H/60) mod 6 (n = 5, 3, 1 for R, G, B).
    let h6 = h * (1.0 / 60.0);
    let vs = v * s;
    let f = |n: f32| {
        let k = n + h6;
        let k = if k >= 6.0 { k - 6.0 } else { k };
        let t = fmin(fmin(k, 4.0 - k), 1.0);
        v - vs * fmax(t, 0.0)
    };
    (f(5.0), f(3.0), f(1.0))
}

/// Encoded RGB → HSV as `Vec3(h°, s, v)`.
#[must_use]
pub fn rgb_to_hsv(rgb: Vec3) -> Vec3 {
    let (h, s, v) = rgb_to_hsv_scalar(rgb.x, rgb.y, rgb.z);
    Vec3::new(h, s, v)
}

/// HSV (`Vec3(h°, s, v)`) → encoded RGB. Any hue is accepted (it is wrapped into [0, 360));
/// S and V are used as given (clamp them to [0, 1] for in-gamut results).
#[must_use]
pub fn hsv_to_rgb(hsv: Vec3) -> Vec3 {
    let (r, g, b) = hsv_to_rgb_scalar(wrap_hue(hsv.x), hsv.y, hsv.z);
    Vec3::new(r, g, b)
}

/// [`rgb_to_hsv_planes`] on the calling thread only.
///
/// # Panics
/// If the planes differ in length.
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn rgb_to_hsv_planes_seq(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    let n = src[0].len();
    let [d0, d1, d2] = dst;
    assert!(
        src[1].len() == n && src[2].len() == n && d0.len() == n && d1.len() == n && d2.len() == n,
        "length mismatch"
    );
    let (r, g, b) = (&src[0][..n], &src[1][..n], &src[2][..n]);
    let (hh, ss, vv) = (&mut d0[..n], &mut d1[..n], &mut d2[..n]);
    for i in 0..n {
        let (h, s, v) = rgb_to_hsv_scalar(r[i], g[i], b[i]);
        hh[i] = h;
        ss[i] = s;
        vv[i] = v;
    }
}

/// [`srgb8_to_hsv_planes`] on the calling thread only.
///
/// # Panics
/// If `rgb8.len()` is not a multiple of 3 or a plane's length is not `rgb8.len() / 3`.
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn srgb8_to_hsv_planes_seq(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    const BLOCK: usize = 64;
    const K: f32 = 1.0 / 255.0;
    assert!(
        rgb8.len().is_multiple_of(3),
        "interleaved RGB length must be a multiple of 3"
    );
    let n = rgb8.len() / 3;
    let [hh, ss, vv] = dst;
    assert!(
        hh.len() == n && ss.len() == n && vv.len() == n,
        "length mismatch"
    );
    let blocks = rgb8
        .chunks(3 * BLOCK)
        .zip(hh.chunks_mut(BLOCK))
        .zip(ss.chunks_mut(BLOCK))
        .zip(vv.chunks_mut(BLOCK));
    for (((px, h), s), v) in blocks {
        let mut r = [0.0f32; BLOCK];
        let mut g = [0.0f32; BLOCK];
        let mut b = [0.0f32; BLOCK];
        for (i, p) in px.chunks_exact(3).enumerate() {
            r[i] = f32::from(p[0]) * K;
            g[i] = f32::from(p[1]) * K;
            b[i] = f32::from(p[2]) * K;
        }
        let m = h.len();
        rgb_to_hsv_planes_seq([&r[..m], &g[..m], &b[..m]], [h, s, v]);
    }
}

/// [`hsv_to_rgb_planes`] on the calling thread only.
///
/// # Panics
/// If the planes differ in length.
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn hsv_to_rgb_planes_seq(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    let n = src[0].len();
    let [d0, d1, d2] = dst;
    assert!(
        src[1].len() == n && src[2].len() == n && d0.len() == n && d1.len() == n && d2.len() == n,
        "length mismatch"
    );
    let (hh, ss, vv) = (&src[0][..n], &src[1][..n], &src[2][..n]);
    let (r, g, b) = (&mut d0[..n], &mut d1[..n], &mut d2[..n]);
    for i in 0..n {
        let (x, y, z) = hsv_to_rgb_scalar(hh[i], ss[i], vv[i]);
        r[i] = x;
        g[i] = y;
        b[i] = z;
    }
}

fn check3(n: usize, src: [usize; 3], dst: [usize; 3]) {
    assert!(src.iter().chain(&dst).all(|&l| l == n), "length mismatch");
}

/// Encoded RGB planes → H, S, V planes. With the `rayon` feature (default), images of at least
/// [`PAR_MIN_PIXELS`](crate::PAR_MIN_PIXELS) pixels are converted on rayon's current pool, with
/// output identical to [`rgb_to_hsv_planes_seq`].
///
/// # Panics
/// If the planes differ in length.
pub fn rgb_to_hsv_planes(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    check3(
        src[0].len(),
        src.map(<[f32]>::len),
        [dst[0].len(), dst[1].len(), dst[2].len()],
    );
    crate::bulk::map3(src, dst, rgb_to_hsv_planes_seq);
}

/// Interleaved 8-bit sRGB → H, S, V planes in one pass (blocks of 64 pixels are de-interleaved
/// on the stack, then converted by the same vectorised kernel as [`rgb_to_hsv_planes`]);
/// parallel for large images as [`rgb_to_hsv_planes`].
///
/// # Panics
/// If `rgb8.len()` is not a multiple of 3 or a plane's length is not `rgb8.len() / 3`.
pub fn srgb8_to_hsv_planes(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    assert!(
        rgb8.len().is_multiple_of(3),
        "interleaved RGB length must be a multiple of 3"
    );
    let n = rgb8.len() / 3;
    check3(n, [n; 3], [dst[0].len(), dst[1].len(), dst[2].len()]);
    crate::bulk::bytes_to3(rgb8, dst, srgb8_to_hsv_planes_seq);
}

/// H, S, V planes → encoded RGB planes. Hues must already be in [0, 360) (as
/// [`rgb_to_hsv_planes`] makes them; use [`wrap_hue`] otherwise). Parallel for large images as
/// [`rgb_to_hsv_planes`].
///
/// # Panics
/// If the planes differ in length.
pub fn hsv_to_rgb_planes(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    check3(
        src[0].len(),
        src.map(<[f32]>::len),
        [dst[0].len(), dst[1].len(), dst[2].len()],
    );
    crate::bulk::map3(src, dst, hsv_to_rgb_planes_seq);
}
