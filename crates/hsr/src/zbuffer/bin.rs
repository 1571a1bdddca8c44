//! Triangle setup and binning into horizontal bands: deterministic for any thread count.
//!
//! The selection is cut into chunks of [`CHUNK`] rows (a fixed size, so the chunking does not
//! depend on the thread count). Each chunk sets its triangles up once ([`setup`], the exact
//! arithmetic of [`TriangleSetup::from_vertices`](prism_core::raster::TriangleSetup::from_vertices)
//! without what the z-buffer does not need) and sorts them into per-band lists with a counting
//! sort into one flat array (`offsets` per band, compressed-row style). A band reads its
//! triangles chunk after chunk, each chunk's list in order: selection order.

use super::LANES_AVX512;
use prism_core::raster::{PixelRect, SUBPIXEL_BITS, SUBPIXEL_ONE, orient2d};
use prism_core::{FrameSize, ScreenTriangles};
use rayon::prelude::*;

/// Rows of the selection set up and binned by one task.
pub const CHUNK: usize = 2048;

/// Bounding boxes wider than this many pixels are drawn span by span (exact per-row column
/// ranges, no per-pixel edge test) rather than with lane edge tests.
pub const SPAN_MIN_WIDTH: i32 = 24;

/// Boxes of at most this many pixels are tested for coverage before their depth plane is set up.
pub const TINY_BOX: i32 = 4;

const HALF: i64 = (SUBPIXEL_ONE / 2) as i64;

/// The band layout over a frame: bands of `rows` frame rows (the last may be shorter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bands {
    /// Frame width in pixels.
    pub width: i32,
    /// Frame height in pixels.
    pub height: i32,
    /// Frame rows per band (a power of two).
    pub rows: i32,
    /// `log2(rows)`.
    pub shift: u32,
    /// Number of bands.
    pub count: usize,
}

impl Bands {
    /// Bands of at most 512 KiB of depth and id each, so a band stays in a core's L2 cache while
    /// its triangles are drawn (tuned on a Zen 4 core, 1 MiB of L2): a power of two between 4
    /// and 64 rows (32 at 1920 pixels across). Half that size measured 4–7 % slower on
    /// FlightHelmet at 1080p and 4K, since more triangles straddle two bands and are drawn
    /// twice. Larger bands are fewer (8 at 640 × 480, 34 at 1920 × 1080), which would limit the
    /// balance of work across many more than 8 threads.
    #[must_use]
    pub fn new(size: FrameSize) -> Self {
        let (w, h) = (size.width() as i32, size.height() as i32);
        let fit = (65_536 / w).clamp(4, 64) as u32;
        let shift = fit.ilog2();
        let rows = 1i32 << shift;
        Bands {
            width: w,
            height: h,
            rows,
            shift,
            count: (h as u32).div_ceil(rows as u32) as usize,
        }
    }

    /// The bands that rows `y0..y1` (non-empty, inside the frame) touch.
    #[inline]
    #[must_use]
    pub fn span(&self, y0: i32, y1: i32) -> (usize, usize) {
        (
            (y0 >> self.shift) as usize,
            ((y1 - 1) >> self.shift) as usize + 1,
        )
    }
}

/// What the band loop needs of one triangle: a compact, exact copy of its setup.
///
/// Edge `i` at pixel `(x, y)` of the box is `a[i]·(x − x0) + b[i]·(y − y0) + c[i]`, covered iff all
/// three are `≥ 0`: the shared edge function `E = A·x + B·y + C` with `E ≥ bias`, divided exactly
/// by the sub-pixel scale (`A` and `B` are multiples of it) and moved to the box origin. The `i32`
/// form is only used when every value over the box fits ([`Tri::wide`] is `NONE` then);
/// otherwise the exact `i64` form in [`Chunk::wide`] is used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tri {
    /// x gradients of the three edges.
    pub a: [i32; 3],
    /// y gradients of the three edges.
    pub b: [i32; 3],
    /// Values at the box origin (fill rule folded in).
    pub c: [i32; 3],
    /// Covered pixels are inside this rectangle `[x0, y0, x1, y1]` (clamped to the frame, not
    /// empty; frame sides fit `u16`); its corner `(x0, y0)` is also the depth plane's reference
    /// pixel. See [`Tri::bbox`].
    pub rect: [u16; 4],
    /// Depth at the reference pixel.
    pub z0: f32,
    /// Depth change per column.
    pub dzdx: f32,
    /// Depth change per row.
    pub dzdy: f32,
    /// The `ScreenTriangles` row.
    pub row: u32,
    /// Index into [`Chunk::wide`] when the triangle is drawn span by span, else [`Tri::NONE`].
    pub wide: u32,
}

impl Tri {
    /// No wide form.
    pub const NONE: u32 = u32::MAX;

    /// Pixels in the box.
    #[inline]
    #[must_use]
    pub fn area(&self) -> i32 {
        (i32::from(self.rect[2]) - i32::from(self.rect[0]))
            * (i32::from(self.rect[3]) - i32::from(self.rect[1]))
    }

    /// The box.
    #[inline]
    #[must_use]
    pub fn bbox(&self) -> PixelRect {
        let [x0, y0, x1, y1] = self.rect.map(i32::from);
        PixelRect { x0, y0, x1, y1 }
    }

    /// The depth at pixel `(x, y)`: exactly `DepthPlane::at`.
    #[inline]
    #[must_use]
    pub fn depth_at(&self, x: i32, y: i32) -> f32 {
        let b = self.bbox();
        (self.z0 + self.dzdx * (x - b.x0) as f32) + self.dzdy * (y - b.y0) as f32
    }
}

/// The exact scaled edges of a triangle, in frame coordinates: edge `i` at `(x, y)` is
/// `a[i]·x + b[i]·y + c[i]`, covered iff `≥ 0` for all three.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WideEdges {
    /// x gradients.
    pub a: [i64; 3],
    /// y gradients.
    pub b: [i64; 3],
    /// Offsets (fill rule folded in).
    pub c: [i64; 3],
}

/// One chunk's triangles and their band lists.
#[derive(Clone, Debug, Default)]
pub struct Chunk {
    /// Triangles with area (set up), including those whose box misses the frame.
    pub set_up: usize,
    /// Triangles that touch the frame, in selection order.
    pub tris: Vec<Tri>,
    /// Exact edges of the triangles drawn span by span.
    pub wide: Vec<WideEdges>,
    /// `items[offsets[b]..offsets[b + 1]]` are the indices into `tris` binned to band `b`.
    pub offsets: Vec<u32>,
    /// Band list contents.
    pub items: Vec<u32>,
    /// Scatter cursors (kept for reuse).
    cursor: Vec<u32>,
}

impl Chunk {
    /// Indices into `tris` of the triangles binned to band `b`, in selection order.
    #[inline]
    #[must_use]
    pub fn band(&self, b: usize) -> &[u32] {
        &self.items[self.offsets[b] as usize..self.offsets[b + 1] as usize]
    }
}

/// Sets up one triangle ([`setup_tri`]) and appends it to `chunk` when it may cover a pixel
/// centre. Returns false for zero area (the only triangles the shared setup rejects).
#[inline]
pub fn setup(
    xy: [glam::IVec2; 3],
    z: [f32; 3],
    size: FrameSize,
    row: u32,
    chunk: &mut Chunk,
) -> bool {
    match setup_tri::<TINY_BOX>(xy, z, size, row) {
        Setup::ZeroArea => false,
        Setup::Empty => true,
        Setup::Tri(mut tri, wide) => {
            if let Some(w) = wide {
                tri.wide = chunk.wide.len() as u32;
                chunk.wide.push(w);
            }
            chunk.tris.push(tri);
            true
        }
    }
}

/// What [`setup_tri`] made of a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setup {
    /// Zero area: no triangle (the shared setup rejects it too).
    ZeroArea,
    /// Set up, but it covers no pixel centre: its box misses the frame, or is a tiny box (of
    /// at most `TINY` pixels) with no covered centre.
    Empty,
    /// A triangle to draw; when its edge values do not fit `i32` over the box, also its exact
    /// `i64` edges (and [`Tri::wide`] is to be set to where the caller keeps them).
    Tri(Tri, Option<WideEdges>),
}

/// Sets up one triangle with exactly the arithmetic of `TriangleSetup::from_vertices` (so the
/// depth plane has the same bits).
///
/// Triangles whose box is at most `TINY` pixels are tested pixel by pixel first (exact integer
/// edge tests) and dropped when they cover no pixel centre, before any floating-point work: in
/// dense meshes a large share of the triangles fall between pixel centres. The z-buffer uses
/// [`TINY_BOX`]; Warnock tests larger boxes (a dropped triangle is no candidate anywhere).
#[inline(always)]
#[must_use]
pub fn setup_tri<const TINY: i32>(
    xy: [glam::IVec2; 3],
    z: [f32; 3],
    size: FrameSize,
    row: u32,
) -> Setup {
    let raw = orient2d(xy[0], xy[1], xy[2]);
    if raw == 0 {
        return Setup::ZeroArea;
    }
    let one = SUBPIXEL_ONE;
    let min_x = xy[0].x.min(xy[1].x).min(xy[2].x);
    let max_x = xy[0].x.max(xy[1].x).max(xy[2].x);
    let min_y = xy[0].y.min(xy[1].y).min(xy[2].y);
    let max_y = xy[0].y.max(xy[1].y).max(xy[2].y);
    let first = |m: i32| (m - one / 2 + one - 1).div_euclid(one);
    let last = |m: i32| (m - one / 2).div_euclid(one) + 1;
    let bbox = PixelRect {
        x0: first(min_x).max(0),
        y0: first(min_y).max(0),
        x1: last(max_x).min(size.width() as i32),
        y1: last(max_y).min(size.height() as i32),
    };
    if bbox.is_empty() {
        return Setup::Empty;
    }
    let sign: i64 = if raw > 0 { 1 } else { -1 };
    let area2 = raw * sign;
    let (fa, fb, fc, scaled) = edges(xy, sign);
    let (sa, sb, sc) = (scaled.a, scaled.b, scaled.c);
    let (x0, y0) = (bbox.x0, bbox.y0);
    if bbox.width() * bbox.height() <= TINY && !covers_a_centre(&scaled, &bbox) {
        return Setup::Empty;
    }
    let af = area2 as f64;
    let ev = |i: usize| (fa[i] * i64::from(x0) + fb[i] * i64::from(y0) + fc[i]) as f64 / af;
    let e = [ev(0), ev(1), ev(2)];
    let (z0f, z1f, z2f) = (f64::from(z[0]), f64::from(z[1]), f64::from(z[2]));
    let depth0 = e[0] * z0f + e[1] * z1f + e[2] * z2f;
    let dzdx = (fa[0] as f64 * z0f + fa[1] as f64 * z1f + fa[2] as f64 * z2f) / af;
    let dzdy = (fb[0] as f64 * z0f + fb[1] as f64 * z1f + fb[2] as f64 * z2f) / af;

    let (w, h) = (i64::from(bbox.x1 - x0 - 1), i64::from(bbox.y1 - y0 - 1));
    let mut tri = Tri {
        a: [0; 3],
        b: [0; 3],
        c: [0; 3],
        rect: [bbox.x0, bbox.y0, bbox.x1, bbox.y1].map(|v| v as u16),
        z0: depth0 as f32,
        dzdx: dzdx as f32,
        dzdy: dzdy as f32,
        row,
        wide: Tri::NONE,
    };
    let mut narrow = bbox.x1 - x0 <= SPAN_MIN_WIDTH;
    for i in 0..3 {
        let c = sa[i] * i64::from(x0) + sb[i] * i64::from(y0) + sc[i];
        let (dx, dy) = (sa[i] * w, sb[i] * h);
        let lo = c + dx.min(0) + dy.min(0);
        let hi = c + dx.max(0) + dy.max(0);
        // Lane blocks reach up to `LANES_AVX512 - 1` columns past the box (and may start up to
        // `LANES_AVX512 - 1` before it), the widest blocks. Those lanes are masked, and the lane
        // sums wrap, so their values do not matter; keeping the margin in range anyway means no
        // lane value ever wraps.
        let m = LANES_AVX512 as i64 * sa[i].abs();
        narrow &= lo - m >= i64::from(i32::MIN) && hi + m <= i64::from(i32::MAX);
        tri.a[i] = sa[i] as i32;
        tri.b[i] = sb[i] as i32;
        tri.c[i] = c as i32;
    }
    Setup::Tri(tri, (!narrow).then_some(scaled))
}

/// The shared setup's full-scale edge functions of a triangle whose `orient2d` has sign `sign`
/// (`a`, `b`, `c`: `E = a·x + b·y + c`, positive inside), and their exact scaled form: `a` and
/// `b` divided by `SUBPIXEL_ONE` (they are multiples of it), the offsets with the fill rule
/// folded in, `(c − bias) / SUBPIXEL_ONE` rounded down.
#[inline(always)]
fn edges(xy: [glam::IVec2; 3], sign: i64) -> ([i64; 3], [i64; 3], [i64; 3], WideEdges) {
    let mut sa = [0i64; 3];
    let mut sb = [0i64; 3];
    let mut fc = [0i64; 3];
    let mut sc = [0i64; 3];
    for i in 0..3 {
        let pj = xy[(i + 1) % 3];
        let pk = xy[(i + 2) % 3];
        let dx = i64::from(pk.x) - i64::from(pj.x);
        let dy = i64::from(pk.y) - i64::from(pj.y);
        // The full-scale gradients are these times SUBPIXEL_ONE (same signs): the scaled ones
        // are computed first, so no division is needed to get them back.
        let a = -dy * sign;
        let b = dx * sign;
        let c = (dx * (HALF - i64::from(pj.y)) - dy * (HALF - i64::from(pj.x))) * sign;
        let top_left = a > 0 || (a == 0 && b > 0);
        sa[i] = a;
        sb[i] = b;
        fc[i] = c;
        // `div_euclid` by the (positive, power-of-two) scale: an arithmetic shift.
        sc[i] = (c - i64::from(!top_left)) >> SUBPIXEL_BITS;
    }
    let scaled = WideEdges {
        a: sa,
        b: sb,
        c: sc,
    };
    (
        sa.map(|a| a << SUBPIXEL_BITS),
        sb.map(|b| b << SUBPIXEL_BITS),
        fc,
        scaled,
    )
}

/// Whether the exact scaled edges `w` (frame coordinates) cover the centre of a pixel of `b`:
/// every pixel tested (for tiny boxes).
#[inline(always)]
fn covers_a_centre(w: &WideEdges, b: &PixelRect) -> bool {
    let mut any = false;
    for y in b.y0..b.y1 {
        for x in b.x0..b.x1 {
            let (x, y) = (i64::from(x), i64::from(y));
            any |= (0..3).all(|i| w.a[i] * x + w.b[i] * y + w.c[i] >= 0);
        }
    }
    any
}

/// The exact scaled edges of a triangle with area (the ones [`setup_tri`] returns for a wide
/// triangle), in frame coordinates.
#[must_use]
pub fn wide_edges(xy: [glam::IVec2; 3]) -> WideEdges {
    let sign: i64 = if orient2d(xy[0], xy[1], xy[2]) > 0 {
        1
    } else {
        -1
    };
    edges(xy, sign).3
}

/// Sets up `rows` into `chunk` (its triangles and wide edges replaced; no band lists).
pub fn setup_chunk(tris: &ScreenTriangles, rows: &[u32], chunk: &mut Chunk) {
    chunk.tris.clear();
    chunk.wide.clear();
    chunk.tris.reserve(rows.len());
    let size = tris.size;
    let mut set_up = 0;
    for &row in rows {
        let r = row as usize;
        set_up += usize::from(setup(tris.xy[r], tris.z[r], size, row, chunk));
    }
    chunk.set_up = set_up;
}

fn bin_chunk(tris: &ScreenTriangles, rows: &[u32], bands: &Bands, chunk: &mut Chunk) {
    setup_chunk(tris, rows, chunk);
    // Count: offsets[b + 1] counts band b's entries.
    let offsets = &mut chunk.offsets;
    offsets.clear();
    offsets.resize(bands.count + 1, 0);
    for tri in &chunk.tris {
        let (b0, b1) = bands.span(i32::from(tri.rect[1]), i32::from(tri.rect[3]));
        if b1 == b0 + 1 {
            offsets[b0 + 1] += 1;
        } else {
            for c in &mut offsets[b0 + 1..b1 + 1] {
                *c += 1;
            }
        }
    }
    // Prefix sum, then scatter in order.
    for b in 0..bands.count {
        offsets[b + 1] += offsets[b];
    }
    let total = offsets[bands.count] as usize;
    chunk.items.clear();
    chunk.items.resize(total, 0);
    chunk.cursor.clear();
    chunk.cursor.extend_from_slice(&offsets[..bands.count]);
    for (i, tri) in chunk.tris.iter().enumerate() {
        let (b0, b1) = bands.span(i32::from(tri.rect[1]), i32::from(tri.rect[3]));
        for c in &mut chunk.cursor[b0..b1] {
            chunk.items[*c as usize] = i as u32;
            *c += 1;
        }
    }
}

/// Sets up and bins the selected rows, chunk by chunk (in parallel when asked), into the first
/// `selection.len().div_ceil(CHUNK)` entries of `chunks` (grown when needed; their buffers are
/// reused). Returns that number.
///
/// # Panics
/// If a selected row is out of range.
pub fn bin(
    tris: &ScreenTriangles,
    selection: &[u32],
    bands: &Bands,
    parallel: bool,
    chunks: &mut Vec<Chunk>,
) -> usize {
    let n = selection.len().div_ceil(CHUNK);
    if chunks.len() < n {
        chunks.resize_with(n, Chunk::default);
    }
    let used = &mut chunks[..n];
    if parallel {
        used.par_iter_mut()
            .zip(selection.par_chunks(CHUNK))
            .for_each(|(chunk, rows)| bin_chunk(tris, rows, bands, chunk));
    } else {
        for (chunk, rows) in used.iter_mut().zip(selection.chunks(CHUNK)) {
            bin_chunk(tris, rows, bands, chunk);
        }
    }
    n
}
