//! Ordered dither with a threshold array tiled over the plane: Bayer's recursive dispersed-dot
//! matrices, or any other array (the blue-noise one from [`super::blue_noise`]).

/// Bayer's index matrix of side `2^order` (row-major), built recursively:
/// `M₁ = [[0, 2], [3, 1]]`, `M₂ₙ = [[4Mₙ, 4Mₙ + 2], [4Mₙ + 3, 4Mₙ + 1]]`. Its entries are a
/// permutation of `0..4^order`; `order = 0` gives `[0]`. `order` is clamped to 12 (4096 × 4096).
#[must_use]
pub fn bayer_matrix(order: u32) -> Vec<u32> {
    let order = order.min(12);
    let mut m = vec![0u32];
    let mut n = 1usize;
    for _ in 0..order {
        let n2 = n * 2;
        let mut next = vec![0u32; n2 * n2];
        for y in 0..n2 {
            for x in 0..n2 {
                let base = 4 * m[(y % n) * n + (x % n)];
                let add = match (y / n, x / n) {
                    (0, 0) => 0,
                    (0, _) => 2,
                    (_, 0) => 3,
                    _ => 1,
                };
                next[y * n2 + x] = base + add;
            }
        }
        m = next;
        n = n2;
    }
    m
}

/// Thresholds `(index + ½) / count` of an index matrix: a flat coverage `c` inks
/// `round(c·count)` of every `count` cells, so the mean is within `1/(2·count)` of `c`.
#[must_use]
pub fn thresholds(indices: &[u32]) -> Vec<f32> {
    let count = indices.len().max(1) as f32;
    indices.iter().map(|&i| (i as f32 + 0.5) / count).collect()
}

/// Dithers a coverage plane with the `side × side` threshold array `matrix`, tiled and shifted by
/// `phase` cells: `dst = 1` (ink) where coverage > threshold, else 0.
///
/// # Panics
/// If `matrix.len() != side²`, `side == 0`, or the planes are not `width · height` long.
pub fn dither_into(
    coverage: &[f32],
    width: usize,
    matrix: &[f32],
    side: usize,
    phase: (usize, usize),
    parallel: bool,
    dst: &mut [f32],
) {
    assert!(
        side > 0 && side.checked_mul(side) == Some(matrix.len()),
        "threshold array must be side × side"
    );
    assert_eq!(coverage.len(), dst.len(), "plane lengths differ");
    let width = width.max(1);
    let row = |(y, (src, out)): (usize, (&[f32], &mut [f32]))| {
        let m = &matrix[((y % side + phase.1 % side) % side) * side..][..side];
        // The matrix row rotated by the phase, so each run of `side` pixels compares against it
        // element by element (no modulo per pixel; vectorised).
        let shift = phase.0 % side;
        let rotated: Vec<f32> = m[shift..].iter().chain(&m[..shift]).copied().collect();
        for (src, out) in src.chunks(side).zip(out.chunks_mut(side)) {
            for ((&c, o), &t) in src.iter().zip(out.iter_mut()).zip(&rotated) {
                *o = f32::from(u8::from(c > t));
            }
        }
    };
    super::for_each_row(coverage, dst, width, parallel, row);
}
