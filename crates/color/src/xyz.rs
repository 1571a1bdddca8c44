//! CIE XYZ, xyY and chromaticity; the spectral locus; dominant wavelength and excitation purity.

use glam::{Vec2, Vec3};

use crate::observer::{CMF_1931_2DEG, CMF_START_NM};

/// D65 white point chromaticity as sRGB, Display P3 and Rec. 2020 use it (rounded to 4 decimals).
pub const D65_XY: Vec2 = Vec2::new(0.3127, 0.3290);

/// Equal-energy white E.
pub const E_XY: Vec2 = Vec2::new(1.0 / 3.0, 1.0 / 3.0);

/// First wavelength of the conventional spectral locus (nm) used by the diagram and
/// [`dominant_wavelength`]; the line of purples joins this end to [`LOCUS_END_NM`].
pub const LOCUS_START_NM: u32 = 380;

/// Last wavelength of the conventional spectral locus (nm).
pub const LOCUS_END_NM: u32 = 780;

/// Chromaticity (x, y) of XYZ: x = X/(X+Y+Z), y = Y/(X+Y+Z). `None` when X+Y+Z is zero (or not
/// finite), where chromaticity is undefined. It does not depend on luminance: `chromaticity(k·XYZ)`
/// equals `chromaticity(XYZ)` for every k > 0.
#[must_use]
pub fn chromaticity(xyz: Vec3) -> Option<Vec2> {
    let sum = xyz.x + xyz.y + xyz.z;
    (sum != 0.0 && sum.is_finite()).then(|| Vec2::new(xyz.x / sum, xyz.y / sum))
}

/// The third chromaticity coordinate z = 1 − x − y.
#[must_use]
pub fn chromaticity_z(xy: Vec2) -> f32 {
    1.0 - xy.x - xy.y
}

/// XYZ → xyY as `Vec3(x, y, Y)`. Black (X+Y+Z = 0) takes the chromaticity of `white` so that
/// xyY → XYZ gives black back.
#[must_use]
pub fn xyz_to_xyy(xyz: Vec3, white: Vec2) -> Vec3 {
    let xy = chromaticity(xyz).unwrap_or(white);
    Vec3::new(xy.x, xy.y, xyz.y)
}

/// xyY (as `Vec3(x, y, Y)`) → XYZ: X = x·Y/y, Z = (1 − x − y)·Y/y. Returns zero when y = 0.
#[must_use]
pub fn xyy_to_xyz(xyy: Vec3) -> Vec3 {
    if xyy.y == 0.0 {
        return Vec3::ZERO;
    }
    let k = xyy.z / xyy.y;
    Vec3::new(xyy.x * k, xyy.z, (1.0 - xyy.x - xyy.y) * k)
}

/// XYZ with Y = 1 of chromaticity `xy` (`None` if y = 0).
#[must_use]
pub fn xy_to_xyz(xy: Vec2) -> Option<Vec3> {
    (xy.y != 0.0).then(|| xyy_to_xyz(Vec3::new(xy.x, xy.y, 1.0)))
}

/// Chromaticity of the spectral colour at a whole wavelength (360–830 nm) from the embedded
/// observer; `None` outside that range.
#[must_use]
pub fn spectral_chromaticity(wavelength_nm: u32) -> Option<Vec2> {
    crate::observer::cmf_1931_at(wavelength_nm).and_then(chromaticity)
}

/// The spectral locus from [`LOCUS_START_NM`] to [`LOCUS_END_NM`] at 1 nm: `(wavelength, xy)`.
#[must_use]
pub fn spectral_locus() -> Vec<(u32, Vec2)> {
    (LOCUS_START_NM..=LOCUS_END_NM)
        .filter_map(|l| {
            let cmf = CMF_1931_2DEG[(l - CMF_START_NM) as usize];
            chromaticity(Vec3::from_array(cmf)).map(|xy| (l, xy))
        })
        .collect()
}

/// Result of [`dominant_wavelength`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DominantWavelength {
    /// The wavelength in nm. For a purple this is the *complementary* wavelength (the spectral
    /// colour on the far side of the white point), and `complementary` is true.
    pub wavelength_nm: f32,
    /// True when the sample lies toward the line of purples, so `wavelength_nm` is complementary.
    pub complementary: bool,
    /// Excitation purity: distance white → sample divided by distance white → boundary (the
    /// spectral locus, or the line of purples for a purple), along the same ray; 0 at white, 1 on
    /// the boundary.
    pub excitation_purity: f32,
}

/// Where a ray from `origin` along `dir` crosses the segment `a`–`b`: `(t, s)` with the crossing
/// at `origin + t·dir` and `a + s·(b − a)`; `None` if parallel or outside the segment.
fn ray_segment(origin: Vec2, dir: Vec2, a: Vec2, b: Vec2) -> Option<(f32, f32)> {
    let e = b - a;
    let denom = dir.perp_dot(e);
    if denom.abs() < 1e-12 {
        return None;
    }
    let w = a - origin;
    let t = w.perp_dot(e) / denom;
    let s = w.perp_dot(dir) / denom;
    (t > 0.0 && (-1e-6..=1.0 + 1e-6).contains(&s)).then_some((t, s.clamp(0.0, 1.0)))
}

/// Nearest crossing of the ray with the spectral locus: `(t, wavelength)`.
fn locus_hit(locus: &[(u32, Vec2)], origin: Vec2, dir: Vec2) -> Option<(f32, f32)> {
    let mut best: Option<(f32, f32)> = None;
    for pair in locus.windows(2) {
        let (l0, a) = pair[0];
        let (_, b) = pair[1];
        if let Some((t, s)) = ray_segment(origin, dir, a, b) {
            let wl = l0 as f32 + s;
            if best.is_none_or(|(bt, _)| t < bt - 1e-7) {
                best = Some((t, wl));
            }
        }
    }
    best
}

/// Dominant wavelength and excitation purity of chromaticity `xy` against the white point
/// `white` (CIE 015): the ray from white through the sample meets the spectral locus at the
/// dominant wavelength. For purples the ray meets the line of purples instead; then the
/// complementary wavelength (where the opposite ray meets the locus) is returned with
/// `complementary = true`, and purity is measured against the line of purples.
///
/// Returns `None` when `xy` is (within 1e-6 of) the white point, or not finite.
#[must_use]
pub fn dominant_wavelength(xy: Vec2, white: Vec2) -> Option<DominantWavelength> {
    let dir = xy - white;
    let dist = dir.length();
    if dist.is_nan() || dist <= 1e-6 || !white.is_finite() {
        return None;
    }
    let locus = spectral_locus();
    let spectral = locus_hit(&locus, white, dir);
    let first = locus[0].1;
    let last = locus[locus.len() - 1].1;
    let purple = ray_segment(white, dir, first, last).map(|(t, _)| t);
    match (spectral, purple) {
        (Some((t, wl)), p) if p.is_none_or(|pt| t <= pt) => Some(DominantWavelength {
            wavelength_nm: wl,
            complementary: false,
            excitation_purity: 1.0 / t,
        }),
        (_, Some(pt)) => {
            let (_, wl) = locus_hit(&locus, white, -dir)?;
            Some(DominantWavelength {
                wavelength_nm: wl,
                complementary: true,
                excitation_purity: 1.0 / pt,
            })
        }
        _ => None,
    }
}
