//! Triangle setup and binning into horizontal bands: deterministic for any thread count.
//!
//! The selection is cut into chunks of [`CHUNK`] rows (a fixed size, so the chunking does not
//! depend on the thread count). Each chunk sets its triangles up once ([`setup`], the exact
//! arithmetic of [`TriangleSetup::from_vertices`](prism_core::raster::TriangleSetup::from_vertices)
//! without what the z-buffer does not need; [`setup_chunk`] does it for [`SETUP_LANES`]
//! triangles at once in vectorised lane loops, with the same results) and sorts them into
//! per-band lists with a counting sort into one flat array (`offsets` per band, compressed-row
//! style). A band reads its triangles chunk after chunk, each chunk's list in order: selection
//! order.

use super::LANES_AVX512;
use prism_core::raster::{PixelRect, SUBPIXEL_BITS, SUBPIXEL_ONE, orient2d};
use prism_core::{FrameSize, ScreenTriangles};
use rayon::prelude::*;

/// Rows of the selection set up and binned by one task.
pub const CHUNK: usize = 2048;

/// Bounding boxes wider than this many pixels are drawn span by span (exact per-row column
/// ranges, no per-pixel edge test) rather than with lane edge tests.
pub const SPAN_MIN_WIDTH: i32 = 24;

/// Boxes of at most this many pixels are tested for coverage pixel by pixel, and dropped when they
/// cover no pixel centre (before their depth plane is set up, in [`setup_tri`]).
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
    /// balance of work across many more than 8 threads. On an AMD EPYC Zen 3 (512 KiB of L2 a
    /// core, which a 1080p band of ids and depths fills), the ids-only pass on FlightHelmet at
    /// 1080p, 2 threads, binaries alternating: bands of 16 rows 1.10×, of 64 rows 0.99×.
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
///
/// A record is 64 bytes, at most two cache lines (not aligned to one: a 64-byte alignment
/// measured level for the z-buffer and for Warnock, whose primitives are these records).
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

/// Sets up `rows` into `chunk` (its triangles and wide edges replaced; no band lists): in
/// blocks of [`SETUP_LANES`] triangles at once, each record exactly the one [`setup`] makes.
pub fn setup_chunk(tris: &ScreenTriangles, rows: &[u32], chunk: &mut Chunk) {
    chunk.tris.clear();
    chunk.wide.clear();
    chunk.tris.reserve(rows.len());
    chunk.set_up = setup_rows(tris, rows, chunk);
}

/// [`setup`] of row `row` of `tris` into `chunk`.
#[inline(always)]
fn setup_row(tris: &ScreenTriangles, row: u32, chunk: &mut Chunk) -> bool {
    let r = row as usize;
    setup(tris.xy[r], tris.z[r], tris.size, row, chunk)
}

/// Triangles set up at once by [`setup_chunk`]: each step of the setup is a loop over this many
/// lanes, which the compiler vectorises as a whole loop. Blocks of 4 (one AVX2 register of
/// `f64`) were left mostly scalar by LLVM; 64 set FlightHelmet's 56 882 screen triangles (1080p)
/// up in 0.59× the time of one at a time, 32 and 128 measured no better (AMD EPYC Zen 3, AVX2).
pub const SETUP_LANES: usize = 64;

/// Blocks whose snapped coordinates all lie within `±LANE_COORD_MAX` are set up in `f64` lanes,
/// where every integer of the setup is then exact: coordinate differences stay within 2^25,
/// the doubled area and the full-scale edge offsets below 2^51, the edge values at the box
/// origin below 2^52, all under the 2^53 that `f64` holds exactly. The geometry stage snaps
/// within `(GUARD_BAND + 1) · MAX_SIDE · SUBPIXEL_ONE < 2^24`; a block with anything beyond (only a
/// hand-made table, within [`COORD_LIMIT`](prism_core::raster::COORD_LIMIT)) is set up one
/// triangle at a time with the `i64` arithmetic of [`setup`].
const LANE_COORD_MAX: i32 = 1 << 24;
const _: () = assert!(
    prism_core::geometry::SNAP_LIMIT <= LANE_COORD_MAX
        && LANE_COORD_MAX < prism_core::raster::COORD_LIMIT
);

/// The loop of [`setup_chunk`], compiled three times with `multiversion` and picked at run time
/// (for the baseline target, for AVX2, where four of a block's `f64` lanes are one register, and
/// for AVX-512, where eight are: the setup's share of a one-thread FlightHelmet frame's samples
/// went from 11.3 % to 10.1 % with it, AMD EPYC Zen 5, 5 runs each; Warnock's table fill, which
/// uses the same block setup, has the same three copies): blocks of [`SETUP_LANES`]
/// rows with [`setup_block`], the remainder with [`setup`]. Returns the number of triangles
/// with area.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512vl+avx512dq", "x86_64+avx2"))]
fn setup_rows(tris: &ScreenTriangles, rows: &[u32], chunk: &mut Chunk) -> usize {
    let mut set_up = 0;
    let mut blocks = rows.chunks_exact(SETUP_LANES);
    for block in &mut blocks {
        let block: &[u32; SETUP_LANES] = block.try_into().expect("SETUP_LANES rows");
        let mut sink = ChunkSink {
            tris,
            chunk: &mut *chunk,
        };
        set_up += setup_block::<SETUP_LANES, TINY_BOX, _>(tris, block, &mut sink);
    }
    for &row in blocks.remainder() {
        set_up += usize::from(setup_row(tris, row, chunk));
    }
    set_up
}

/// [`setup_tri::<TINY>`](setup_tri) for the triangles of `rows` of `tris` at once,
/// each delivered to `sink` in lane order: what [`setup_tri`] makes of it, with the same
/// arithmetic done in lane arrays the compiler vectorises — the integers as exact `f64` (for
/// snapped coordinates within ±2^24, as the geometry stage's are) or `i32`, the depth plane's
/// `f64` expressions in the same order (no fused multiply-add), so a record has the same bits.
/// Wide triangles (edge values beyond `i32`, or boxes wider than [`SPAN_MIN_WIDTH`]) and blocks
/// with coordinates beyond ±2^24 go to [`SetupSink::alone`]. Returns the number of triangles
/// with area. Inlined into its callers, which compile it per target with `multiversion` (the
/// z-buffer's [`setup_chunk`], Warnock's table fill); a `TINY` of at most 16 keeps its coverage
/// test short.
#[inline(always)]
#[allow(
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
pub fn setup_block<const L: usize, const TINY: i32, S: SetupSink>(
    tris: &ScreenTriangles,
    rows: &[u32; L],
    sink: &mut S,
) -> usize {
    let size = tris.size;
    let mut x = [[0i32; L]; 3];
    let mut y = [[0i32; L]; 3];
    let mut z = [[0f64; L]; 3];
    for k in 0..L {
        let r = rows[k] as usize;
        let (p, d) = (tris.xy[r], tris.z[r]);
        for v in 0..3 {
            x[v][k] = p[v].x;
            y[v][k] = p[v].y;
            z[v][k] = f64::from(d[v]);
        }
    }
    let mut far = false;
    for v in 0..3 {
        for k in 0..L {
            far |= x[v][k].unsigned_abs() > LANE_COORD_MAX as u32;
            far |= y[v][k].unsigned_abs() > LANE_COORD_MAX as u32;
        }
    }
    if far {
        let mut set_up = 0;
        for (k, &row) in rows.iter().enumerate() {
            set_up += usize::from(sink.alone(k, row));
        }
        return set_up;
    }
    let f = f64::from;
    // orient2d, exactly, and its sign as ±1 in both forms.
    let mut raw = [0f64; L];
    let mut sign = [0i32; L];
    let mut signf = [0f64; L];
    for k in 0..L {
        let (ax, ay) = (x[0][k], y[0][k]);
        raw[k] = f(x[1][k] - ax) * f(y[2][k] - ay) - f(y[1][k] - ay) * f(x[2][k] - ax);
    }
    for k in 0..L {
        sign[k] = if raw[k] > 0.0 { 1 } else { -1 };
    }
    for k in 0..L {
        signf[k] = f(sign[k]);
    }
    // The box: `first` and `last` of setup_tri (`div_euclid` by 256 is an arithmetic shift).
    let (fw, fh) = (size.width() as i32, size.height() as i32);
    let half = SUBPIXEL_ONE / 2;
    let mut bx = [[0i32; L]; 4];
    for k in 0..L {
        let min_x = x[0][k].min(x[1][k]).min(x[2][k]);
        let min_y = y[0][k].min(y[1][k]).min(y[2][k]);
        bx[0][k] = ((min_x + half - 1) >> SUBPIXEL_BITS).max(0);
        bx[1][k] = ((min_y + half - 1) >> SUBPIXEL_BITS).max(0);
    }
    for k in 0..L {
        let max_x = x[0][k].max(x[1][k]).max(x[2][k]);
        let max_y = y[0][k].max(y[1][k]).max(y[2][k]);
        bx[2][k] = (((max_x - half) >> SUBPIXEL_BITS) + 1).min(fw);
        bx[3][k] = (((max_y - half) >> SUBPIXEL_BITS) + 1).min(fh);
    }
    // The edges (see `edges`): scaled gradients in i32, full-scale offsets and the scaled ones
    // (fill rule folded in, rounded down) in f64.
    let mut sa = [[0i32; L]; 3];
    let mut sb = [[0i32; L]; 3];
    let mut fc = [[0f64; L]; 3];
    let mut sc = [[0f64; L]; 3];
    let halff = f64::from(half);
    let scale = 1.0 / f64::from(SUBPIXEL_ONE);
    for i in 0..3 {
        let (j, l) = ((i + 1) % 3, (i + 2) % 3);
        for k in 0..L {
            let dx = x[l][k] - x[j][k];
            let dy = y[l][k] - y[j][k];
            sa[i][k] = -dy * sign[k];
            sb[i][k] = dx * sign[k];
            fc[i][k] = (f(dx) * (halff - f(y[j][k])) - f(dy) * (halff - f(x[j][k]))) * signf[k];
        }
        for k in 0..L {
            let (a, b) = (sa[i][k], sb[i][k]);
            let bias = i32::from(!(a > 0 || (a == 0 && b > 0)));
            sc[i][k] = ((fc[i][k] - f(bias)) * scale).floor();
        }
    }
    // The depth plane, in the order of setup_tri.
    let mut depth = [[0f32; L]; 3];
    let one = f64::from(SUBPIXEL_ONE);
    for k in 0..L {
        let af = raw[k].abs();
        let (x0, y0) = (f(bx[0][k]), f(bx[1][k]));
        let fa = [0, 1, 2].map(|i| f(sa[i][k]) * one);
        let fb = [0, 1, 2].map(|i| f(sb[i][k]) * one);
        // `+ 0.0`: the numerator is an exact integer, which setup_tri converts from `i64`, so
        // it is never −0.0; here `fa·0 + fb·0 + fc` is −0.0 when all three are (negative
        // gradients, an edge through the origin pixel's centre, and a flipped sign), which would
        // flip the sign of a zero depth.
        let e = [0, 1, 2].map(|i| (fa[i] * x0 + fb[i] * y0 + fc[i][k] + 0.0) / af);
        let (z0, z1, z2) = (z[0][k], z[1][k], z[2][k]);
        let depth0 = e[0] * z0 + e[1] * z1 + e[2] * z2;
        let dzdx = (fa[0] * z0 + fa[1] * z1 + fa[2] * z2) / af;
        let dzdy = (fb[0] * z0 + fb[1] * z1 + fb[2] * z2) / af;
        depth[0][k] = depth0 as f32;
        depth[1][k] = dzdx as f32;
        depth[2][k] = dzdy as f32;
    }
    // The edges at the box origin, and whether every lane value fits i32 (see setup_tri).
    // An integer-valued `f64` below 2^51 in magnitude plus 1.5 · 2^52 holds it, modulo 2^32 in
    // two's complement, in the low bits of its mantissa: the exact `i32` when it fits.
    const TO_INT: f64 = 6_755_399_441_055_744.0;
    let mut c0 = [[0i32; L]; 3];
    let mut narrow = [false; L];
    let (lo_bound, hi_bound) = (f64::from(i32::MIN), f64::from(i32::MAX));
    let margin = LANES_AVX512 as f64;
    for k in 0..L {
        narrow[k] = bx[2][k] - bx[0][k] <= SPAN_MIN_WIDTH;
    }
    for i in 0..3 {
        for k in 0..L {
            let (x0, y0) = (bx[0][k], bx[1][k]);
            let (w, h) = (f(bx[2][k] - x0 - 1), f(bx[3][k] - y0 - 1));
            let (a, b) = (f(sa[i][k]), f(sb[i][k]));
            let c = a * f(x0) + b * f(y0) + sc[i][k];
            let (dx, dy) = (a * w, b * h);
            let lo = c + dx.min(0.0) + dy.min(0.0);
            let hi = c + dx.max(0.0) + dy.max(0.0);
            let m = margin * a.abs();
            narrow[k] &= (lo - m >= lo_bound) & (hi + m <= hi_bound);
            c0[i][k] = (c + TO_INT).to_bits() as i32;
        }
    }
    // Tiny boxes: is any pixel centre covered? Pixel `t` of the box is column `t % width`, row
    // `t / width`; its edge values are exact in i32 where the triangle is narrow (the others
    // are set up by `setup`).
    let mut tiny_empty = [false; L];
    let mut any = [false; L];
    for t in 0..TINY {
        for k in 0..L {
            // (An empty box may have negative sides: they count as 0.)
            let (w, h) = ((bx[2][k] - bx[0][k]).max(0), (bx[3][k] - bx[1][k]).max(0));
            let mut row = 0;
            for m in 1..TINY {
                row += i32::from(t >= m * w);
            }
            let col = t - row * w;
            let mut inside = t < w * h;
            for i in 0..3 {
                let e = c0[i][k]
                    .wrapping_add(sa[i][k].wrapping_mul(col))
                    .wrapping_add(sb[i][k].wrapping_mul(row));
                inside &= e >= 0;
            }
            any[k] |= inside;
        }
    }
    for k in 0..L {
        let (w, h) = ((bx[2][k] - bx[0][k]).max(0), (bx[3][k] - bx[1][k]).max(0));
        tiny_empty[k] = w * h <= TINY && !any[k];
    }
    let mut set_up = 0;
    for k in 0..L {
        let row = rows[k];
        if raw[k] == 0.0 {
            sink.zero_area(k, row);
            continue;
        }
        set_up += 1;
        let rect = [bx[0][k], bx[1][k], bx[2][k], bx[3][k]];
        if rect[2] <= rect[0] || rect[3] <= rect[1] {
            sink.empty(k, row);
            continue;
        }
        if !narrow[k] {
            sink.alone(k, row);
            continue;
        }
        if tiny_empty[k] {
            sink.empty(k, row);
            continue;
        }
        sink.tri(
            k,
            Tri {
                a: [sa[0][k], sa[1][k], sa[2][k]],
                b: [sb[0][k], sb[1][k], sb[2][k]],
                c: [c0[0][k], c0[1][k], c0[2][k]],
                rect: rect.map(|v| v as u16),
                z0: depth[0][k],
                dzdx: depth[1][k],
                dzdy: depth[2][k],
                row,
                wide: Tri::NONE,
            },
        );
    }
    set_up
}

/// Where [`setup_block`] delivers each lane's triangle, in lane order (methods inlined into the
/// block's loop).
pub trait SetupSink {
    /// Lane `k` (row `row`) has zero area ([`Setup::ZeroArea`]).
    fn zero_area(&mut self, k: usize, row: u32);
    /// Lane `k` covers no pixel centre ([`Setup::Empty`]).
    fn empty(&mut self, k: usize, row: u32);
    /// Lane `k` is set up as `tri` ([`Setup::Tri`] with no wide edges).
    fn tri(&mut self, k: usize, tri: Tri);
    /// Lane `k` is left to [`setup_tri`] (a wide triangle, or a block with coordinates beyond
    /// the lanes' exact range); returns whether it has area.
    fn alone(&mut self, k: usize, row: u32) -> bool;
}

/// [`setup_rows`]' sink: a chunk takes what [`setup`] appends.
struct ChunkSink<'a> {
    tris: &'a ScreenTriangles,
    chunk: &'a mut Chunk,
}

impl SetupSink for ChunkSink<'_> {
    #[inline(always)]
    fn zero_area(&mut self, _: usize, _: u32) {}

    #[inline(always)]
    fn empty(&mut self, _: usize, _: u32) {}

    #[inline(always)]
    fn tri(&mut self, _: usize, tri: Tri) {
        self.chunk.tris.push(tri);
    }

    #[inline(always)]
    fn alone(&mut self, _: usize, row: u32) -> bool {
        setup_row(self.tris, row, self.chunk)
    }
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use glam::IVec2;
    use prism_core::TriangleId;
    use prism_core::procedural::Rng;

    #[test]
    fn a_record_is_64_bytes_aligned_to_4() {
        assert_eq!(std::mem::size_of::<Tri>(), 64);
        assert_eq!(std::mem::align_of::<Tri>(), 4);
    }

    /// A table of `n` random triangles in a 301 × 203 frame: tiny, small, wide and huge ones,
    /// zero-area ones, thin slivers along rows and columns (tiny boxes of every shape up to 8
    /// pixels, most covering no pixel centre), an edge through the origin pixel's centre with
    /// zero depths of either sign, and non-finite depths. Coordinates beyond [`LANE_COORD_MAX`]
    /// (the `i64` fallback, up to [`COORD_LIMIT`](prism_core::raster::COORD_LIMIT)) only in
    /// every seventh block of [`SETUP_LANES`] rows, so the other blocks are set up in lanes.
    pub(crate) fn table(n: usize, seed: u64) -> ScreenTriangles {
        let size = FrameSize::new(301, 203).unwrap();
        let mut t = ScreenTriangles {
            size,
            ..ScreenTriangles::default()
        };
        let mut rng = Rng::new(seed);
        let one = SUBPIXEL_ONE as f32;
        for i in 0..n {
            let reach = [0.7, 2.0, 6.0, 30.0, 300.0, 3.0e4][i % 6] * one;
            let centre = rng.vec2(glam::Vec2::splat(-20.0), glam::Vec2::new(321.0, 223.0)) * one;
            let mut xy = [0; 3].map(|_| {
                let p = centre + rng.vec2(glam::Vec2::splat(-reach), glam::Vec2::splat(reach));
                IVec2::new(p.x as i32, p.y as i32)
            });
            let far_block = (i / SETUP_LANES) % 7 == 3;
            match i % 97 {
                // Zero area: collinear, and a repeated vertex.
                0 => {
                    let d = (xy[1] - xy[0]) / 4;
                    (xy[1], xy[2]) = (xy[0] + d, xy[0] + d * 2);
                }
                1 => xy[1] = xy[0],
                // A vertex exactly at the lane limit, and one just past it.
                2 if far_block => xy[0] = IVec2::new(-LANE_COORD_MAX, LANE_COORD_MAX),
                3 if far_block => xy[1].x = LANE_COORD_MAX + 1,
                4 if far_block => xy[2].y = -prism_core::raster::COORD_LIMIT,
                // At the lane limit, and far below and right of the frame inside it.
                2 => xy[0] = IVec2::new(-LANE_COORD_MAX, LANE_COORD_MAX),
                5 if i % 6 < 4 => xy = xy.map(|p| p + IVec2::splat(LANE_COORD_MAX - 100_000)),
                // Edge 1 through the centre of pixel (0, 0), both gradients negative.
                6 | 7 => xy = [(-896, -896), (-896, 1152), (1152, -896)].map(IVec2::from),
                _ => {}
            }
            if i % 5 == 4 {
                // A sliver 1 to 8 pixels long along a row or a column, a sub-pixel thick.
                let len = (1 + i / 5 % 8) as i32 * SUBPIXEL_ONE;
                let a = IVec2::new(centre.x as i32, centre.y as i32);
                let (along, across) = if i % 2 == 0 {
                    (IVec2::new(len, rng.range(-40.0, 40.0) as i32), IVec2::Y)
                } else {
                    (IVec2::new(rng.range(-40.0, 40.0) as i32, len), IVec2::X)
                };
                let thick = 1 + (rng.next_u64() % 24) as i32;
                xy = [a, a + along, a + along + across * thick];
            }
            let mut z = [0; 3].map(|_| rng.range(-0.2, 1.2));
            match i % 89 {
                0 => z[1] = f32::NAN,
                1 => z[0] = f32::INFINITY,
                _ => {}
            }
            match i % 97 {
                6 => z = [0.0, -0.0, -0.0],
                7 => z = [-0.0; 3],
                _ => {}
            }
            t.source.push(TriangleId(i as u32));
            t.xy.push(xy);
            t.z.push(z);
            t.inv_w.push([1.0; 3]);
            t.bary.push([glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z]);
        }
        t
    }

    /// What [`setup_block`] delivered, lane by lane.
    #[derive(Default)]
    struct Record {
        got: Vec<(usize, u32, Option<Tri>, &'static str)>,
    }

    impl SetupSink for Record {
        fn zero_area(&mut self, k: usize, row: u32) {
            self.got.push((k, row, None, "zero"));
        }
        fn empty(&mut self, k: usize, row: u32) {
            self.got.push((k, row, None, "empty"));
        }
        fn tri(&mut self, k: usize, tri: Tri) {
            self.got.push((k, tri.row, Some(tri), "tri"));
        }
        fn alone(&mut self, k: usize, row: u32) -> bool {
            self.got.push((k, row, None, "alone"));
            true
        }
    }

    fn tri_bits(t: &Tri) -> impl PartialEq + std::fmt::Debug {
        (
            t.a,
            t.b,
            t.c,
            t.rect,
            t.row,
            t.wide,
            [t.z0, t.dzdx, t.dzdy].map(f32::to_bits),
        )
    }

    /// [`setup_block`] called directly (the copy compiled for the baseline target), for the
    /// z-buffer's and Warnock's tiny boxes: every lane gets what [`setup_tri`] gives its row —
    /// the same kind, and a record with the same bits — except that wide triangles and blocks
    /// with far coordinates are handed on (`alone`). Most lanes are set up in lanes.
    fn block_matches_setup_tri<const TINY: i32>(t: &ScreenTriangles) -> [usize; 4] {
        let mut counts = [0usize; 4];
        for (b, block) in (0..t.len() as u32)
            .collect::<Vec<_>>()
            .chunks_exact(SETUP_LANES)
            .enumerate()
        {
            let block: &[u32; SETUP_LANES] = block.try_into().unwrap();
            let mut rec = Record::default();
            setup_block::<SETUP_LANES, TINY, _>(t, block, &mut rec);
            assert_eq!(rec.got.len(), SETUP_LANES, "one delivery a lane");
            for (k, &(lane, row, tri, kind)) in rec.got.iter().enumerate() {
                assert_eq!((lane, row), (k, block[k]));
                let r = row as usize;
                let want = setup_tri::<TINY>(t.xy[r], t.z[r], t.size, row);
                match (kind, want) {
                    ("zero", Setup::ZeroArea) => counts[0] += 1,
                    ("empty", Setup::Empty) => counts[1] += 1,
                    ("tri", Setup::Tri(w, None)) => {
                        assert_eq!(tri_bits(&tri.unwrap()), tri_bits(&w), "row {row}");
                        counts[2] += 1;
                    }
                    // Handed on: a wide triangle, or a block with far coordinates.
                    ("alone", Setup::Tri(_, Some(_))) => counts[3] += 1,
                    ("alone", _) => {
                        assert_eq!(b % 7, 3, "row {row}: only far blocks go whole");
                        counts[3] += 1;
                    }
                    (kind, want) => panic!("row {row}: lanes {kind}, setup_tri {want:?}"),
                }
            }
        }
        counts
    }

    #[test]
    fn lanes_match_setup_tri_lane_by_lane() {
        let t = table(64 * 80, 5);
        for counts in [
            block_matches_setup_tri::<TINY_BOX>(&t),
            block_matches_setup_tri::<8>(&t),
        ] {
            // zero area, empty (off the frame or a tiny box that covers no centre), set up in
            // lanes, handed on.
            assert!(counts[0] > 50 && counts[1] > 800, "{counts:?}");
            assert!(counts[2] > 1000 && counts[3] < 2000, "{counts:?}");
        }
    }

    /// [`setup_chunk`] one triangle at a time with [`setup`]: the reference the blocks must
    /// match.
    fn setup_chunk_scalar(tris: &ScreenTriangles, rows: &[u32], chunk: &mut Chunk) {
        chunk.tris.clear();
        chunk.wide.clear();
        chunk.set_up = rows
            .iter()
            .map(|&row| usize::from(setup_row(tris, row, chunk)))
            .sum();
    }

    fn same(a: &Chunk, b: &Chunk) {
        assert_eq!(a.set_up, b.set_up);
        assert_eq!(a.tris.len(), b.tris.len());
        for (x, y) in a.tris.iter().zip(&b.tris) {
            // Bit for bit, NaN depths included.
            let bits = |t: &Tri| [t.z0, t.dzdx, t.dzdy].map(f32::to_bits);
            assert_eq!(bits(x), bits(y), "row {}", x.row);
            let plain = |t: &Tri| (t.a, t.b, t.c, t.rect, t.row, t.wide);
            assert_eq!(plain(x), plain(y), "row {}", x.row);
        }
        assert_eq!(a.wide, b.wide);
    }

    /// The blocks of [`setup_chunk`] make exactly the records [`setup`] makes one at a time,
    /// for every kind of triangle and for selections that are not a whole number of blocks.
    #[test]
    fn lane_blocks_are_the_one_triangle_setup() {
        let t = table(5000, 7);
        let all: Vec<u32> = (0..t.len() as u32).collect();
        let (mut a, mut b) = (Chunk::default(), Chunk::default());
        let mut kinds = [0usize; 3];
        for len in [
            0,
            1,
            SETUP_LANES - 1,
            SETUP_LANES,
            3 * SETUP_LANES + 5,
            CHUNK,
        ] {
            for start in [0, 13, 2900] {
                let rows = &all[start..(start + len).min(all.len())];
                setup_chunk(&t, rows, &mut a);
                setup_chunk_scalar(&t, rows, &mut b);
                same(&a, &b);
                kinds[0] += a.tris.len();
                kinds[1] += a.wide.len();
                kinds[2] += a.set_up - a.tris.len();
            }
        }
        // A shuffled selection (rows out of order, repeated).
        let mut rng = Rng::new(3);
        let shuffled: Vec<u32> = (0..3000)
            .map(|_| (rng.next_u64() % t.len() as u64) as u32)
            .collect();
        setup_chunk(&t, &shuffled, &mut a);
        setup_chunk_scalar(&t, &shuffled, &mut b);
        same(&a, &b);
        // Every outcome is exercised: drawn, drawn span by span, and set up but dropped.
        assert!(kinds.iter().all(|&k| k > 50), "{kinds:?}");
    }
}
