//! Error diffusion: each pixel is set to the nearer of 0 and 1 and its error is pushed onto the
//! unvisited neighbours with a kernel's weights. Serpentine scanning (alternate rows right to left,
//! kernel mirrored) breaks up the directional "worms" of a raster scan. Error that would leave
//! the image is dropped. Inherently sequential within a plane; separations run in parallel.

/// An error-diffusion kernel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Floyd–Steinberg (1976): 4 neighbours, /16.
    #[default]
    FloydSteinberg,
    /// Jarvis, Judice & Ninke (1976): 12 neighbours over two rows, /48.
    JarvisJudiceNinke,
    /// Stucki (1981): 12 neighbours over two rows, /42.
    Stucki,
}

impl Kernel {
    /// The kernel as `(dx, dy, weight)` entries (for a left-to-right row) and the divisor.
    #[must_use]
    pub fn taps(self) -> (&'static [(i32, i32, f32)], f32) {
        const FS: [(i32, i32, f32); 4] = [(1, 0, 7.0), (-1, 1, 3.0), (0, 1, 5.0), (1, 1, 1.0)];
        const JJN: [(i32, i32, f32); 12] = [
            (1, 0, 7.0),
            (2, 0, 5.0),
            (-2, 1, 3.0),
            (-1, 1, 5.0),
            (0, 1, 7.0),
            (1, 1, 5.0),
            (2, 1, 3.0),
            (-2, 2, 1.0),
            (-1, 2, 3.0),
            (0, 2, 5.0),
            (1, 2, 3.0),
            (2, 2, 1.0),
        ];
        const STUCKI: [(i32, i32, f32); 12] = [
            (1, 0, 8.0),
            (2, 0, 4.0),
            (-2, 1, 2.0),
            (-1, 1, 4.0),
            (0, 1, 8.0),
            (1, 1, 4.0),
            (2, 1, 2.0),
            (-2, 2, 1.0),
            (-1, 2, 2.0),
            (0, 2, 4.0),
            (1, 2, 2.0),
            (2, 2, 1.0),
        ];
        match self {
            Kernel::FloydSteinberg => (&FS, 16.0),
            Kernel::JarvisJudiceNinke => (&JJN, 48.0),
            Kernel::Stucki => (&STUCKI, 42.0),
        }
    }
}

/// Error-diffuses a coverage plane (values clamped to [0, 1]) into `dst`: 1 = ink, 0 = paper.
///
/// # Panics
/// If the planes are not `width · height` long.
pub fn diffuse_into(
    coverage: &[f32],
    width: usize,
    height: usize,
    kernel: Kernel,
    serpentine: bool,
    dst: &mut [f32],
) {
    assert!(
        width.checked_mul(height) == Some(coverage.len()) && dst.len() == coverage.len(),
        "plane lengths differ"
    );
    let (taps, divisor) = kernel.taps();
    let taps: Vec<(i32, i32, f32)> = taps
        .iter()
        .map(|&(dx, dy, w)| (dx, dy, w / divisor))
        .collect();
    // `dst` doubles as the working buffer: it holds coverage plus diffused error until a pixel is
    // decided.
    for (d, &c) in dst.iter_mut().zip(coverage) {
        *d = c.clamp(0.0, 1.0);
    }
    // In `i64`: a plane of more than 2³¹ pixels must not wrap the indices.
    let (w, h) = (width as i64, height as i64);
    for y in 0..h {
        let reverse = serpentine && y % 2 == 1;
        for k in 0..w {
            let x = if reverse { w - 1 - k } else { k };
            let i = (y * w + x) as usize;
            let value = dst[i];
            let out = if value >= 0.5 { 1.0 } else { 0.0 };
            dst[i] = out;
            let err = value - out;
            for &(dx, dy, wt) in &taps {
                let (dx, dy) = (i64::from(dx), i64::from(dy));
                let nx = if reverse { x - dx } else { x + dx };
                let ny = y + dy;
                if nx >= 0 && nx < w && ny < h {
                    dst[(ny * w + nx) as usize] += err * wt;
                }
            }
        }
    }
}
