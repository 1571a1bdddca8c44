//! A blue-noise threshold array by Ulichney's void-and-cluster method (1993), generated in code,
//! seeded, and cached.
//!
//! Energy of a binary pattern at a pixel is the sum of a toroidal Gaussian (σ = 1.5) over its
//! "ones"; the *tightest cluster* is the one with the highest energy, the *largest void* the zero
//! with the lowest. Steps:
//! 1. a seeded random pattern of ~10 % ones is relaxed by moving the tightest cluster into the
//!    largest void until that move would put it back (the prototype);
//! 2. ranks below the prototype's count: remove tightest clusters one by one, ranking downwards;
//! 3. ranks above: fill largest voids one by one, ranking upwards. (Ulichney's third phase, which
//!    swaps the roles of ones and zeros past half, picks the same pixel: with a full toroidal
//!    kernel, the zeros' energy is a constant minus the ones' energy.)
//!
//! Ties pick the lowest index, so the array is a pure function of `(side, sigma, seed)`.

use std::sync::OnceLock;

use prism_core::procedural::Rng;

/// Side of the cached array.
pub const SIDE: usize = 64;
/// Seed of the cached array.
pub const SEED: u64 = 0x5eed_b10e;

/// Ranks `0..side²` of a `side × side` void-and-cluster array (row-major). `side` is clamped to
/// `2..=256`; a non-positive or non-finite `sigma` becomes 1.5.
#[must_use]
pub fn void_and_cluster(side: usize, sigma: f32, seed: u64) -> Vec<u32> {
    let n = side.clamp(2, 256);
    let sigma = if sigma > 0.0 && sigma.is_finite() {
        sigma
    } else {
        1.5
    };
    let count = n * n;
    let mut kernel = vec![0f32; count];
    for dy in 0..n {
        for dx in 0..n {
            let tx = dx.min(n - dx) as f32;
            let ty = dy.min(n - dy) as f32;
            kernel[dy * n + dx] = (-(tx * tx + ty * ty) / (2.0 * sigma * sigma)).exp();
        }
    }
    let splat = |energy: &mut [f32], q: usize, sign: f32| {
        let (qx, qy) = (q % n, q / n);
        for y in 0..n {
            let ky = (y + n - qy) % n;
            let row = &kernel[ky * n..][..n];
            let e = &mut energy[y * n..][..n];
            for (x, ev) in e.iter_mut().enumerate() {
                *ev += sign * row[(x + n - qx) % n];
            }
        }
    };
    let cluster = |energy: &[f32], ones: &[bool]| {
        let mut best = usize::MAX;
        for i in 0..count {
            if ones[i] && (best == usize::MAX || energy[i] > energy[best]) {
                best = i;
            }
        }
        best
    };
    let void = |energy: &[f32], ones: &[bool]| {
        let mut best = usize::MAX;
        for i in 0..count {
            if !ones[i] && (best == usize::MAX || energy[i] < energy[best]) {
                best = i;
            }
        }
        best
    };

    // 1. Random initial pattern and relaxation into the prototype.
    let target = (count / 10).max(1);
    let mut ones = vec![false; count];
    let mut energy = vec![0f32; count];
    let mut rng = Rng::new(seed);
    let mut placed = 0;
    while placed < target {
        let i = (rng.next_u64() % count as u64) as usize;
        if !ones[i] {
            ones[i] = true;
            splat(&mut energy, i, 1.0);
            placed += 1;
        }
    }
    for _ in 0..count {
        let c = cluster(&energy, &ones);
        ones[c] = false;
        splat(&mut energy, c, -1.0);
        let v = void(&energy, &ones);
        ones[v] = true;
        splat(&mut energy, v, 1.0);
        if v == c {
            break;
        }
    }

    let mut rank = vec![0u32; count];
    // 2. Ranks below the prototype.
    let (mut ones2, mut energy2) = (ones.clone(), energy.clone());
    for r in (0..target).rev() {
        let c = cluster(&energy2, &ones2);
        ones2[c] = false;
        splat(&mut energy2, c, -1.0);
        rank[c] = r as u32;
    }
    // 3. Ranks from the prototype up.
    for r in target..count {
        let v = void(&energy, &ones);
        ones[v] = true;
        splat(&mut energy, v, 1.0);
        rank[v] = r as u32;
    }
    rank
}

/// The cached `64 × 64` blue-noise threshold array (`(rank + ½)/4096`), generated on first use.
#[must_use]
pub fn thresholds_64() -> &'static [f32] {
    static CACHE: OnceLock<Vec<f32>> = OnceLock::new();
    CACHE.get_or_init(|| super::ordered::thresholds(&void_and_cluster(SIDE, 1.5, SEED)))
}
