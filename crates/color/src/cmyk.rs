//! CMY, the subtractive complement of RGB, and CMYK with black generation and under-colour
//! removal, over values and planes.
//!
//! Like HSV, these work on encoded RGB in [0, 1]. CMY = 1 − RGB. For CMYK the grey component
//! G = min(C, M, Y) is what all three inks print together; black generation turns a fraction of it
//! into black ink, K = `black_generation` · G, and under-colour removal takes a fraction of that
//! black back out of each of C, M, Y: C′ = C − `under_color_removal` · K (likewise M′, Y′). With
//! both at 1 (the default) this is the textbook conversion K = min(C, M, Y), C′ = C − K, where at
//! least one of C′, M′, Y′ is zero. [`cmyk_to_rgb`] inverts the conversion for the same
//! configuration (C = C′ + `under_color_removal` · K), so a separation round-trips.

use glam::Vec3;

/// Black generation and under-colour removal for [`rgb_to_cmyk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmykConfig {
    /// Fraction of the grey component min(C, M, Y) printed as black, in [0, 1].
    pub black_generation: f32,
    /// Fraction of the black removed from each of C, M, Y, in [0, 1].
    pub under_color_removal: f32,
}

impl Default for CmykConfig {
    /// Full black generation and full under-colour removal.
    fn default() -> Self {
        Self {
            black_generation: 1.0,
            under_color_removal: 1.0,
        }
    }
}

impl CmykConfig {
    /// The configuration with both fractions clamped to [0, 1] (NaN → 0).
    #[must_use]
    pub fn clamped(self) -> Self {
        // Written as a comparison so that NaN becomes 0.
        let c = |v: f32| if v >= 0.0 { v.min(1.0) } else { 0.0 };
        Self {
            black_generation: c(self.black_generation),
            under_color_removal: c(self.under_color_removal),
        }
    }
}

/// Encoded RGB → CMY (1 − RGB).
#[must_use]
pub fn rgb_to_cmy(rgb: Vec3) -> Vec3 {
    Vec3::ONE - rgb
}

/// CMY → encoded RGB (1 − CMY).
#[must_use]
pub fn cmy_to_rgb(cmy: Vec3) -> Vec3 {
    Vec3::ONE - cmy
}

#[inline(always)]
fn cmyk_scalar(r: f32, g: f32, b: f32, bg: f32, ucr: f32) -> [f32; 4] {
    let (c, m, y) = (1.0 - r, 1.0 - g, 1.0 - b);
    let grey = c.min(m).min(y).max(0.0);
    let k = bg * grey;
    let u = ucr * k;
    [c - u, m - u, y - u, k]
}

/// Encoded RGB → `[C, M, Y, K]` with black generation and under-colour removal from `cfg`
/// (clamped to [0, 1]).
#[must_use]
pub fn rgb_to_cmyk(rgb: Vec3, cfg: &CmykConfig) -> [f32; 4] {
    let cfg = cfg.clamped();
    cmyk_scalar(
        rgb.x,
        rgb.y,
        rgb.z,
        cfg.black_generation,
        cfg.under_color_removal,
    )
}

/// `[C, M, Y, K]` → encoded RGB, the inverse of [`rgb_to_cmyk`] under the same `cfg`.
#[must_use]
pub fn cmyk_to_rgb(cmyk: [f32; 4], cfg: &CmykConfig) -> Vec3 {
    let u = cfg.clamped().under_color_removal * cmyk[3];
    Vec3::new(
        1.0 - (cmyk[0] + u),
        1.0 - (cmyk[1] + u),
        1.0 - (cmyk[2] + u),
    )
}

/// [`rgb_to_cmyk_planes`] on the calling thread only.
///
/// # Panics
/// If the planes differ in length.
pub fn rgb_to_cmyk_planes_seq(src: [&[f32]; 3], dst: [&mut [f32]; 4], cfg: &CmykConfig) {
    let cfg = cfg.clamped();
    let n = src[0].len();
    let [d0, d1, d2, d3] = dst;
    assert!(
        src[1].len() == n
            && src[2].len() == n
            && d0.len() == n
            && d1.len() == n
            && d2.len() == n
            && d3.len() == n,
        "length mismatch"
    );
    let (r, g, b) = (&src[0][..n], &src[1][..n], &src[2][..n]);
    let (c, m, y, k) = (&mut d0[..n], &mut d1[..n], &mut d2[..n], &mut d3[..n]);
    for i in 0..n {
        let v = cmyk_scalar(
            r[i],
            g[i],
            b[i],
            cfg.black_generation,
            cfg.under_color_removal,
        );
        c[i] = v[0];
        m[i] = v[1];
        y[i] = v[2];
        k[i] = v[3];
    }
}

/// [`rgb_to_cmy_planes`] on the calling thread only.
///
/// # Panics
/// If the planes differ in length.
pub fn rgb_to_cmy_planes_seq(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    for (s, d) in src.into_iter().zip(dst) {
        assert!(s.len() == d.len(), "length mismatch");
        for (d, &s) in d.iter_mut().zip(s) {
            *d = 1.0 - s;
        }
    }
}

/// Encoded RGB planes → C, M, Y, K planes (separations), as [`rgb_to_cmyk`]. With the `rayon`
/// feature (default), images of at least [`PAR_MIN_PIXELS`](crate::PAR_MIN_PIXELS) pixels are
/// converted on rayon's current pool, with output identical to [`rgb_to_cmyk_planes_seq`].
///
/// # Panics
/// If the planes differ in length.
pub fn rgb_to_cmyk_planes(src: [&[f32]; 3], dst: [&mut [f32]; 4], cfg: &CmykConfig) {
    let n = src[0].len();
    assert!(
        src.iter().all(|p| p.len() == n) && dst.iter().all(|p| p.len() == n),
        "length mismatch"
    );
    crate::bulk::map3to4(src, dst, |s, d| rgb_to_cmyk_planes_seq(s, d, cfg));
}

/// Encoded RGB planes → C, M, Y planes (1 − each plane); parallel for large images as
/// [`rgb_to_cmyk_planes`].
///
/// # Panics
/// If the planes differ in length.
pub fn rgb_to_cmy_planes(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    let n = src[0].len();
    assert!(
        src.iter().all(|p| p.len() == n) && dst.iter().all(|p| p.len() == n),
        "length mismatch"
    );
    crate::bulk::map3(src, dst, rgb_to_cmy_planes_seq);
}
