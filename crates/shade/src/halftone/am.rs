//! Amplitude-modulated (clustered-dot) screens: dots on a regular, rotated grid whose *size*
//! follows the tone.
//!
//! For each pixel centre the coordinates are rotated by the screen angle and divided by the cell
//! size; the fractional part is the position within the cell. A spot function orders the cell's
//! points from the dot centre outwards; its values are replaced by their *rank* over a fine
//! `256 × 256` sampling of the cell, normalised to `(rank + ½)/N`. So the threshold is uniformly
//! distributed over the cell's area, and a flat coverage `c` inks a share `c` of each cell: the
//! tone response is linear in coverage and the mean is preserved (up to how the pixel grid samples
//! the rotated cell).

use std::sync::OnceLock;

/// The shape a dot grows through.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Spot {
    /// Round dots (distance from the centre) that merge at ~78 % coverage.
    Round,
    /// The Euclidean dot: round in the highlights, a checkerboard at 50 %, round holes in the
    /// shadows.
    #[default]
    Euclidean,
}

/// Samples per cell side of the threshold texture.
pub const TEXTURE_SIDE: usize = 256;

impl Spot {
    /// The spot function at `(x, y) ∈ [−1, 1]²` (cell centre at 0): lower values ink first.
    #[must_use]
    pub fn value(self, x: f32, y: f32) -> f32 {
        match self {
            Spot::Round => x * x + y * y,
            Spot::Euclidean => {
                let (ax, ay) = (x.abs(), y.abs());
                if ax + ay <= 1.0 {
                    x * x + y * y
                } else {
                    2.0 - ((1.0 - ax).powi(2) + (1.0 - ay).powi(2))
                }
            }
        }
    }

    /// The rank-normalised threshold texture of this spot (`TEXTURE_SIDE²`, row-major), cached.
    #[must_use]
    pub fn texture(self) -> &'static [f32] {
        static ROUND: OnceLock<Vec<f32>> = OnceLock::new();
        static EUCLID: OnceLock<Vec<f32>> = OnceLock::new();
        let cell = match self {
            Spot::Round => &ROUND,
            Spot::Euclidean => &EUCLID,
        };
        cell.get_or_init(|| build_texture(self))
    }
}

fn build_texture(spot: Spot) -> Vec<f32> {
    let n = TEXTURE_SIDE;
    let coord = |i: usize| (i as f32 + 0.5) / n as f32 * 2.0 - 1.0;
    let values: Vec<f32> = (0..n * n)
        .map(|i| spot.value(coord(i % n), coord(i / n)))
        .collect();
    let mut order: Vec<u32> = (0..(n * n) as u32).collect();
    // Ties (the spot functions are symmetric) break by index, so the ranks are unique and fixed.
    order.sort_by(|&a, &b| {
        values[a as usize]
            .total_cmp(&values[b as usize])
            .then(a.cmp(&b))
    });
    let mut tex = vec![0f32; n * n];
    let count = (n * n) as f32;
    for (rank, &i) in order.iter().enumerate() {
        tex[i as usize] = (rank as f32 + 0.5) / count;
    }
    tex
}

/// The largest side of an [`aligned_thresholds`] cell (16 M thresholds); larger sides are
/// clamped to it.
pub const MAX_ALIGNED_SIDE: usize = 4096;

/// Thresholds of an axis-aligned `side × side` cell (`side` clamped to
/// `1..=`[`MAX_ALIGNED_SIDE`]): the spot function's ranks at its pixel centres,
/// `(rank + ½)/side²`.
#[must_use]
pub fn aligned_thresholds(spot: Spot, side: usize) -> Vec<f32> {
    let side = side.clamp(1, MAX_ALIGNED_SIDE);
    let coord = |i: usize| (i as f32 + 0.5) / side as f32 * 2.0 - 1.0;
    let values: Vec<f32> = (0..side * side)
        .map(|i| spot.value(coord(i % side), coord(i / side)))
        .collect();
    let mut order: Vec<u32> = (0..(side * side) as u32).collect();
    order.sort_by(|&a, &b| {
        values[a as usize]
            .total_cmp(&values[b as usize])
            .then(a.cmp(&b))
    });
    let mut rank = vec![0u32; side * side];
    for (r, &i) in order.iter().enumerate() {
        rank[i as usize] = r as u32;
    }
    super::ordered::thresholds(&rank)
}

/// Screens a coverage plane with a clustered-dot screen of `cell` pixels (clamped to ≥ 1) at
/// `angle_deg` degrees: `dst = 1` (ink) where coverage > the cell's threshold there.
///
/// # Panics
/// If the planes differ in length.
pub fn screen_into(
    coverage: &[f32],
    width: usize,
    cell: f32,
    angle_deg: f32,
    spot: Spot,
    parallel: bool,
    dst: &mut [f32],
) {
    assert_eq!(coverage.len(), dst.len(), "plane lengths differ");
    let width = width.max(1);
    let cell = if cell.is_finite() { cell.max(1.0) } else { 8.0 };
    let a = if angle_deg.is_finite() {
        angle_deg.to_radians()
    } else {
        0.0
    };
    // A screen at a multiple of 90° with a whole-pixel cell repeats exactly on the pixel grid:
    // rank the spot function at the cell's own pixel centres (an ordered-dither matrix), so the
    // tone is exact to half a level (1/(2·cell²)) instead of depending on where the centres fall.
    let quarter = (angle_deg / 90.0).round();
    if cell.fract() == 0.0 && cell <= 256.0 && (angle_deg / 90.0 - quarter).abs() < 1e-6 {
        let side = cell as usize;
        let matrix = aligned_thresholds(spot, side);
        super::ordered::dither_into(coverage, width, &matrix, side, (0, 0), parallel, dst);
        return;
    }
    let (s, c) = a.sin_cos();
    let (s, c) = (s / cell, c / cell);
    let tex = spot.texture();
    let n = TEXTURE_SIDE;
    let nf = n as f32;
    let row = |(y, (src, out)): (usize, (&[f32], &mut [f32]))| {
        let py = y as f32 + 0.5;
        for (x, (&cov, o)) in src.iter().zip(out.iter_mut()).enumerate() {
            let px = x as f32 + 0.5;
            let u = px * c + py * s;
            let v = py * c - px * s;
            let fu = u - u.floor();
            let fv = v - v.floor();
            let tx = ((fu * nf) as usize).min(n - 1);
            let ty = ((fv * nf) as usize).min(n - 1);
            *o = f32::from(u8::from(cov > tex[ty * n + tx]));
        }
    };
    super::for_each_row(coverage, dst, width, parallel, row);
}
