//! Sampled spectra, spectrum → XYZ integration, CIE illuminants A and D65, and blackbodies.
//!
//! Integration sums over the embedded 1 nm observer (360–830 nm, Δλ = 1 nm) in `f64`, the way the
//! CIE computes tristimulus values from 1 nm data.

use glam::Vec3;

use crate::observer::{CMF_1931_2DEG, CMF_START_NM, D65_SPD, D65_START_NM};

/// Second radiation constant c2 = h·c/k in m·K (CODATA 2018), used by [`blackbody`].
pub const C2_CODATA: f64 = 1.438_776_877e-2;

/// The value of c2 in m·K with which the CIE defines illuminant A (CIE 015, ISO/CIE 11664-2).
pub const C2_ILLUMINANT_A: f64 = 1.435e-2;

/// Correlated colour temperature of illuminant A in K.
pub const ILLUMINANT_A_KELVIN: f64 = 2848.0;

/// A spectrum sampled at a regular step: `values[i]` is the value at `start_nm + i · step_nm`.
/// Between samples it is linear; outside the samples it is zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Wavelength of the first sample, in nm.
    pub start_nm: f32,
    /// Distance between samples, in nm (positive).
    pub step_nm: f32,
    /// The samples (relative spectral power, reflectance, …).
    pub values: Vec<f32>,
}

impl Spectrum {
    /// A spectrum from samples at `start_nm`, `start_nm + step_nm`, ….
    ///
    /// # Panics
    /// If `step_nm` is not positive and finite.
    #[must_use]
    pub fn new(start_nm: f32, step_nm: f32, values: Vec<f32>) -> Self {
        assert!(
            step_nm > 0.0 && step_nm.is_finite(),
            "spectrum step must be positive"
        );
        Self {
            start_nm,
            step_nm,
            values,
        }
    }

    /// Samples `f(λ)` at every whole nm from `start_nm` to `end_nm` inclusive.
    #[must_use]
    pub fn from_fn(start_nm: u32, end_nm: u32, mut f: impl FnMut(f64) -> f64) -> Self {
        let values = (start_nm..=end_nm)
            .map(|l| f(f64::from(l)) as f32)
            .collect();
        Self::new(start_nm as f32, 1.0, values)
    }

    /// The value at `wavelength_nm` (linear between samples, zero outside).
    #[must_use]
    pub fn value_at(&self, wavelength_nm: f32) -> f32 {
        let t = (wavelength_nm - self.start_nm) / self.step_nm;
        let last = self.values.len().saturating_sub(1);
        if t.is_nan() || t < 0.0 || t > last as f32 || self.values.is_empty() {
            return 0.0;
        }
        let i = (t as usize).min(last.saturating_sub(1));
        if last == 0 {
            return self.values[0];
        }
        let f = t - i as f32;
        self.values[i] + (self.values[i + 1] - self.values[i]) * f
    }

    /// Tristimulus values Σ S(λ)·(x̄, ȳ, z̄)(λ)·Δλ over 360–830 nm at 1 nm (unnormalised).
    #[must_use]
    pub fn to_xyz(&self) -> Vec3 {
        let mut sum = [0.0f64; 3];
        for (i, cmf) in CMF_1931_2DEG.iter().enumerate() {
            let s = f64::from(self.value_at((CMF_START_NM + i as u32) as f32));
            for c in 0..3 {
                sum[c] += s * f64::from(cmf[c]);
            }
        }
        Vec3::new(sum[0] as f32, sum[1] as f32, sum[2] as f32)
    }

    /// Tristimulus values of this spectrum as a light source, scaled so that Y = 1; zero if it
    /// has no luminance.
    #[must_use]
    pub fn to_xyz_normalized(&self) -> Vec3 {
        let xyz = self.to_xyz();
        if xyz.y > 0.0 { xyz / xyz.y } else { Vec3::ZERO }
    }

    /// Tristimulus values of this spectrum as a reflectance under `illuminant`, scaled so that the
    /// perfect reflector (reflectance 1 everywhere) has Y = 1.
    #[must_use]
    pub fn reflectance_to_xyz(&self, illuminant: &Spectrum) -> Vec3 {
        let mut sum = [0.0f64; 3];
        let mut norm = 0.0f64;
        for (i, cmf) in CMF_1931_2DEG.iter().enumerate() {
            let l = (CMF_START_NM + i as u32) as f32;
            let e = f64::from(illuminant.value_at(l));
            let r = f64::from(self.value_at(l));
            for c in 0..3 {
                sum[c] += e * r * f64::from(cmf[c]);
            }
            norm += e * f64::from(cmf[1]);
        }
        if norm > 0.0 {
            Vec3::new(
                (sum[0] / norm) as f32,
                (sum[1] / norm) as f32,
                (sum[2] / norm) as f32,
            )
        } else {
            Vec3::ZERO
        }
    }
}

/// Planck's law relative to 560 nm: 100·(560/λ)⁵·(e^(c2/(560 nm·T)) − 1)/(e^(c2/(λ·T)) − 1),
/// with `c2` in m·K. This is how the CIE tabulates illuminant A (S(560) = 100).
#[must_use]
pub fn planck_relative(wavelength_nm: f64, kelvin: f64, c2: f64) -> f64 {
    let l = wavelength_nm * 1e-9;
    let l560 = 560e-9;
    100.0 * (l560 / l).powi(5) * (c2 / (l560 * kelvin)).exp_m1() / (c2 / (l * kelvin)).exp_m1()
}

/// CIE standard illuminant A: Planck's law at 2848 K with c2 = 1.435e-2 m·K, 300–830 nm at 1 nm,
/// S(560) = 100.
#[must_use]
pub fn illuminant_a() -> Spectrum {
    Spectrum::from_fn(300, 830, |l| {
        planck_relative(l, ILLUMINANT_A_KELVIN, C2_ILLUMINANT_A)
    })
}

/// CIE standard illuminant D65 from the embedded CIE table, 300–830 nm at 1 nm, S(560) = 100.
#[must_use]
pub fn illuminant_d65() -> Spectrum {
    Spectrum::new(D65_START_NM as f32, 1.0, D65_SPD.to_vec())
}

/// A blackbody radiator at `kelvin` (Planck's law with the CODATA c2), 300–830 nm at 1 nm,
/// S(560) = 100. Returns `None` unless `kelvin` is finite and positive.
#[must_use]
pub fn blackbody(kelvin: f64) -> Option<Spectrum> {
    (kelvin.is_finite() && kelvin > 0.0)
        .then(|| Spectrum::from_fn(300, 830, |l| planck_relative(l, kelvin, C2_CODATA)))
}

/// Chromaticity-carrying XYZ (Y = 1) of a blackbody at `kelvin`; `None` unless `kelvin` is finite
/// and positive. Very low temperatures (below about 200 K) have no measurable visible output
/// and return `None` as well.
#[must_use]
pub fn blackbody_xyz(kelvin: f64) -> Option<Vec3> {
    let xyz = blackbody(kelvin)?.to_xyz_normalized();
    (xyz.is_finite() && xyz.y > 0.0).then_some(xyz)
}
