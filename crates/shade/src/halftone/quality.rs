//! A quality measure for halftones: PSNR after a Gaussian low-pass that stands in for the eye at
//! a viewing distance (σ in pixels; larger σ = further away).

use rayon::prelude::*;

/// Separable Gaussian blur of a `width × height` plane with standard deviation `sigma` pixels
/// (kernel radius `⌈3σ⌉`, edges clamped). `sigma ≤ 0`, not finite, or so small that `2σ²`
/// underflows to zero (the kernel is then a single tap) returns a copy.
///
/// # Panics
/// If `src.len() != width · height`.
#[must_use]
pub fn gaussian_blur(src: &[f32], width: usize, height: usize, sigma: f32) -> Vec<f32> {
    assert_eq!(Some(src.len()), width.checked_mul(height), "plane length");
    if !(sigma.is_finite() && 2.0 * sigma * sigma > 0.0) || src.is_empty() {
        return src.to_vec();
    }
    let radius = (3.0 * sigma).ceil().min(1024.0) as i32;
    let mut k: Vec<f32> = (-radius..=radius)
        .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= sum);
    let (w, h) = (width as i32, height as i32);
    let mut tmp = vec![0f32; src.len()];
    tmp.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
        let row = &src[y * width..][..width];
        for (x, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (j, &kv) in k.iter().enumerate() {
                let sx = (x as i32 + j as i32 - radius).clamp(0, w - 1);
                acc += kv * row[sx as usize];
            }
            *o = acc;
        }
    });
    let mut out = vec![0f32; src.len()];
    out.par_chunks_mut(width).enumerate().for_each(|(y, o)| {
        for (j, &kv) in k.iter().enumerate() {
            let sy = (y as i32 + j as i32 - radius).clamp(0, h - 1) as usize;
            for (ov, &t) in o.iter_mut().zip(&tmp[sy * width..][..width]) {
                *ov += kv * t;
            }
        }
    });
    out
}

/// Peak signal-to-noise ratio in dB for signals in [0, 1]: `10·log₁₀(1 / MSE)`; `f32::INFINITY`
/// for identical planes.
///
/// # Panics
/// If the planes differ in length.
#[must_use]
pub fn psnr(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len(), "plane lengths differ");
    if a.is_empty() {
        return f32::INFINITY;
    }
    let mse: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| f64::from(x - y).powi(2))
        .sum::<f64>()
        / a.len() as f64;
    if mse == 0.0 {
        f32::INFINITY
    } else {
        (10.0 * (1.0 / mse).log10()) as f32
    }
}

/// PSNR between a continuous-tone plane and its halftone, both low-passed with a Gaussian of
/// `sigma` pixels (in whatever space both are given; for Prism's halftones, coverage).
///
/// # Panics
/// If the planes are not `width · height` long.
#[must_use]
pub fn filtered_psnr(
    original: &[f32],
    halftone: &[f32],
    width: usize,
    height: usize,
    sigma: f32,
) -> f32 {
    psnr(
        &gaussian_blur(original, width, height, sigma),
        &gaussian_blur(halftone, width, height, sigma),
    )
}
