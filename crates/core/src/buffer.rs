//! Frame buffers: the frame size, the visibility buffer every hidden-surface algorithm fills, and
//! the linear-RGB image (three `f32` planes) that shading writes.

use glam::Vec3;

use crate::error::SizeError;

/// A validated frame size: both sides in `1..=MAX_SIDE`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameSize {
    width: u32,
    height: u32,
}

impl FrameSize {
    /// The largest side the raster supports. With 8 sub-pixel bits and a guard band of
    /// [`crate::geometry::GUARD_BAND`] viewports, snapped coordinates stay far inside `i32` and
    /// every edge-function product inside `i64`.
    pub const MAX_SIDE: u32 = 16384;

    /// One pixel: the smallest frame.
    pub const MIN: FrameSize = FrameSize {
        width: 1,
        height: 1,
    };

    /// Bytes of frame buffers per pixel: visibility (id + depth), image (3 × f32), 8-bit output.
    pub const BYTES_PER_PIXEL: u64 = 4 + 4 + 12 + 4;

    /// Checks a size.
    ///
    /// # Errors
    /// [`SizeError::Empty`] for a zero side, [`SizeError::TooLarge`] (with the memory it would
    /// need) above [`FrameSize::MAX_SIDE`].
    pub fn new(width: u32, height: u32) -> Result<Self, SizeError> {
        if width == 0 || height == 0 {
            return Err(SizeError::Empty { width, height });
        }
        if width > Self::MAX_SIDE || height > Self::MAX_SIDE {
            // Saturating: u32::MAX² pixels of 24 bytes overflow even u64.
            let bytes =
                (u64::from(width) * u64::from(height)).saturating_mul(Self::BYTES_PER_PIXEL);
            return Err(SizeError::TooLarge {
                width,
                height,
                bytes,
                max: Self::MAX_SIDE,
            });
        }
        Ok(FrameSize { width, height })
    }

    /// Width in pixels.
    #[must_use]
    pub const fn width(self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub const fn height(self) -> u32 {
        self.height
    }

    /// Number of pixels.
    #[must_use]
    pub const fn pixels(self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Width over height.
    #[must_use]
    pub fn aspect(self) -> f32 {
        self.width as f32 / self.height as f32
    }
}

impl Default for FrameSize {
    fn default() -> Self {
        FrameSize {
            width: 640,
            height: 480,
        }
    }
}

/// Per pixel: the visible `ScreenTriangles` row (or [`VisibilityBuffer::NONE`]) and its depth
/// (unless the pass that filled it kept only the ids: see [`VisibilityBuffer::depth`]).
///
/// Depth starts at 1.0 (the far plane); smaller is nearer; at equal depth the lower row id wins
/// ([`VisibilityBuffer::closer`]), in every algorithm. Pixels are row-major from the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct VisibilityBuffer {
    size: FrameSize,
    /// Visible row per pixel.
    pub id: Vec<u32>,
    /// Depth of the visible surface per pixel; empty when the pass that filled the buffer was
    /// asked to keep only the ids (the z-buffer's `keep_depth` option, for deferred shading).
    pub depth: Vec<f32>,
}

impl VisibilityBuffer {
    /// The id of a pixel that no triangle covers.
    pub const NONE: u32 = u32::MAX;

    /// The depth of a pixel that no triangle covers: the far plane.
    pub const FAR: f32 = 1.0;

    /// A cleared buffer.
    #[must_use]
    pub fn new(size: FrameSize) -> Self {
        VisibilityBuffer {
            size,
            id: vec![Self::NONE; size.pixels()],
            depth: vec![Self::FAR; size.pixels()],
        }
    }

    /// Sets every depth of `depth` (a buffer's or a part of one) to the far plane, 1.0, the way
    /// that writes fastest: the first values one by one, the rest in doubling block copies
    /// (`copy_within`, a `memmove`: its large blocks use the CPU's string stores, which do not
    /// read the cache lines they overwrite, where a fill loop must). Measured with the z-buffer
    /// (FlightHelmet, 1920×1080, Intel Xeon): its banded pass on 2 threads 2–4 % faster than
    /// with `fill(1.0)` and 1–2 % faster than with a `fill` compiled for AVX-512 (alternating
    /// frames), its former one-thread pass, which cleared the whole frame at once, 8 % faster.
    pub fn clear_depth(depth: &mut [f32]) {
        const SEED: usize = 1024;
        let n = depth.len();
        depth[..n.min(SEED)].fill(Self::FAR);
        let mut done = n.min(SEED);
        while done < n {
            let m = done.min(n - done);
            depth.copy_within(..m, done);
            done += m;
        }
    }

    /// Whether the buffer holds a depth per pixel (see [`VisibilityBuffer::depth`]).
    #[must_use]
    pub fn has_depth(&self) -> bool {
        self.depth.len() == self.size.pixels()
    }

    /// Resets every pixel to background at depth 1.0, resizing if needed.
    pub fn clear(&mut self, size: FrameSize) {
        self.size = size;
        self.id.clear();
        self.id.resize(size.pixels(), Self::NONE);
        self.depth.clear();
        self.depth.resize(size.pixels(), Self::FAR);
    }

    /// The frame size.
    #[must_use]
    pub fn size(&self) -> FrameSize {
        self.size
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.size.width()
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.size.height()
    }

    /// The tie-breaking depth test shared by every algorithm: does a fragment (`depth`, `id`) beat
    /// the stored (`cur_depth`, `cur_id`)?
    #[inline]
    #[must_use]
    pub fn closer(depth: f32, id: u32, cur_depth: f32, cur_id: u32) -> bool {
        depth < cur_depth || (depth == cur_depth && id < cur_id)
    }

    /// Writes the fragment at pixel index `i` if it is [`closer`](Self::closer); returns whether it was.
    ///
    /// # Panics
    /// If `i` is out of range, or the buffer keeps no depth ([`VisibilityBuffer::has_depth`]).
    #[inline]
    pub fn test_and_set(&mut self, i: usize, id: u32, depth: f32) -> bool {
        if Self::closer(depth, id, self.depth[i], self.id[i]) {
            self.depth[i] = depth;
            self.id[i] = id;
            true
        } else {
            false
        }
    }

    /// Number of pixels some triangle covers.
    #[must_use]
    pub fn covered(&self) -> usize {
        self.id.iter().filter(|&&id| id != Self::NONE).count()
    }
}

/// A linear-RGB image as three planes (red, green, blue), row-major from the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    size: FrameSize,
    /// Red plane.
    pub r: Vec<f32>,
    /// Green plane.
    pub g: Vec<f32>,
    /// Blue plane.
    pub b: Vec<f32>,
}

impl Image {
    /// An image filled with `background`.
    #[must_use]
    pub fn new(size: FrameSize, background: Vec3) -> Self {
        let n = size.pixels();
        Image {
            size,
            r: vec![background.x; n],
            g: vec![background.y; n],
            b: vec![background.z; n],
        }
    }

    /// Refills with `background`, resizing if needed.
    pub fn clear(&mut self, size: FrameSize, background: Vec3) {
        self.size = size;
        for (plane, v) in [
            (&mut self.r, background.x),
            (&mut self.g, background.y),
            (&mut self.b, background.z),
        ] {
            plane.clear();
            plane.resize(size.pixels(), v);
        }
    }

    /// The frame size.
    #[must_use]
    pub fn size(&self) -> FrameSize {
        self.size
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.size.width()
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.size.height()
    }

    /// The colour at pixel index `i`.
    #[must_use]
    pub fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.r[i], self.g[i], self.b[i])
    }

    /// Sets the colour at pixel index `i`.
    pub fn set(&mut self, i: usize, c: Vec3) {
        self.r[i] = c.x;
        self.g[i] = c.y;
        self.b[i] = c.z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sizes too large are errors that say what they would cost, even where that overflows.
    #[test]
    fn absurd_sizes_are_errors_with_their_cost() {
        for (w, h) in [(u32::MAX, u32::MAX), (1 << 30, 1 << 30), (16385, 1)] {
            match FrameSize::new(w, h) {
                Err(SizeError::TooLarge { bytes, .. }) => {
                    let exact = u128::from(w) * u128::from(h) * 24;
                    assert_eq!(
                        u128::from(bytes),
                        exact.min(u128::from(u64::MAX)),
                        "{w}x{h}"
                    );
                }
                other => panic!("{w}x{h}: {other:?}"),
            }
        }
        assert!(FrameSize::new(FrameSize::MAX_SIDE, FrameSize::MAX_SIDE).is_ok());
    }

    /// Every value set to 1.0, for lengths around the seed and the doubling steps, from
    /// whatever the buffer held.
    #[test]
    fn clear_depth_sets_every_value_to_the_far_plane() {
        for n in [
            0, 1, 7, 1023, 1024, 1025, 2047, 2048, 2049, 3000, 4096, 65_537,
        ] {
            let mut d: Vec<f32> = (0..n).map(|i| -(i as f32) - 0.5).collect();
            VisibilityBuffer::clear_depth(&mut d);
            assert!(d.iter().all(|&v| v.to_bits() == 1.0f32.to_bits()), "{n}");
            // And a part of a buffer only.
            let mut d = vec![0.25f32; n + 10];
            VisibilityBuffer::clear_depth(&mut d[5..n + 5]);
            assert!(d[..5].iter().chain(&d[n + 5..]).all(|&v| v == 0.25), "{n}");
            assert!(d[5..n + 5].iter().all(|&v| v == 1.0), "{n}");
        }
    }
}
