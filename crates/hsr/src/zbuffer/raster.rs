//! Drawing binned triangles into one band: blocks of lane pixels as fixed-size arrays
//! (branch-free, so the compiler vectorises them), with per-lane edge tests for small boxes and
//! exact per-row spans (no edge test at all) for wide ones.
//!
//! The block loops are compiled three times with `multiversion` and picked at run time: for the
//! baseline target with blocks of 4 lanes (one SSE2 or NEON register), for x86-64 with AVX2
//! with blocks of [`LANES`] = 8 (one AVX2 register), and for x86-64 with AVX-512 with blocks of
//! [`LANES_AVX512`] = 16 (one 512-bit register, its compares into mask registers and its selects
//! as masked stores) — for small triangles of two rows or more as 8 columns × 2 rows
//! (`lanes_pairs`). The code is the same safe loop; each pixel's coverage and depth are
//! computed by the same expressions whatever the block shape, so the output is identical.
//!
//! Blocks of 16 were measured against blocks of 8 on an AVX-512 core (Intel Xeon, FlightHelmet,
//! 2 threads): the visibility pass 3 % faster at 1920 × 1080 and 10 % at 3840 × 2160, where
//! triangles are larger; 8-lane blocks compiled for AVX-512 were 10 % *slower* than the AVX2
//! copy, so a band narrower than 16 pixels takes the AVX2 copy's width but not its code.

use prism_core::VisibilityBuffer;

use super::bin::{Chunk, Tri, WideEdges};
use super::{BlockWidth, LANES, LANES_AVX512, ZBufferStats};

/// A rectangle of the frame being drawn: depth and id, row-major, `width` pixels a row. The
/// z-buffer's bands span the whole frame width (`x0` is 0); Warnock's pixel-level windows are
/// drawn into tiles of their own size.
#[derive(Debug)]
pub struct Band<'a> {
    /// Depth per pixel.
    pub depth: &'a mut [f32],
    /// Visible row per pixel.
    pub id: &'a mut [u32],
    /// Pixels per row (the row stride): the frame width for a band.
    pub width: usize,
    /// Frame column of the first pixel of each row (0 for a band).
    pub x0: i32,
    /// First frame row of the band.
    pub y0: i32,
    /// One past the last frame row of the band.
    pub y1: i32,
    /// The inner loops' block width.
    pub blocks: BlockWidth,
    /// Test each small triangle against the depths of its box in the band before drawing it,
    /// and draw it only if it could win a pixel (the z-buffer's *Occlusion test*); off, every
    /// triangle is drawn (every covered pixel centre is then tested, as in the reference scan).
    pub occlusion: bool,
}

/// Per-lane fragment and write counters of one triangle (a lane sees at most a frame's pixels
/// over `L`, which fits `u32`), summed into the `usize` totals when the triangle is done.
#[derive(Clone, Copy, Debug)]
struct Counts<const L: usize> {
    fragments: [u32; L],
    writes: [u32; L],
}

impl<const L: usize> Default for Counts<L> {
    fn default() -> Self {
        Self {
            fragments: [0; L],
            writes: [0; L],
        }
    }
}

impl<const L: usize> Counts<L> {
    /// Adds the lanes' counts of a triangle whose box holds `area` pixels to the totals' lanes
    /// (lane `k` to lane `k`: vector adds, no sum across lanes per triangle).
    #[inline(always)]
    fn add_to(&self, total: &mut Totals, area: i32) {
        const { assert!(L <= TOTAL_LANES) };
        for k in 0..L {
            total.lane_fragments[k] = total.lane_fragments[k].wrapping_add(self.fragments[k]);
            total.lane_writes[k] = total.lane_writes[k].wrapping_add(self.writes[k]);
        }
        // A lane counts at most one pixel per block, and a triangle's blocks are no more than
        // the pixels of its box: the lanes cannot wrap before `pending` reaches `u32::MAX`.
        total.pending += area.max(0) as usize;
        if total.pending > LANE_FLUSH {
            total.flush();
        }
    }
}

/// The most lanes of any block ([`LANES_AVX512`], and the 8 × 2 pair blocks).
const TOTAL_LANES: usize = 16;

/// The bound on the pixels counted into [`Totals`]' lanes before they are summed.
const LANE_FLUSH: usize = (u32::MAX / 2) as usize;

/// Fragment and write totals of a band (or of one triangle drawn into a tile), the triangles
/// the occlusion test rejected ([`occluded`]), and the test's back-off: after
/// [`OCCLUSION_MISSES`] tests in a row that reject nothing, the next [`OCCLUSION_SKIP`] small
/// triangles are drawn untested, so a band of nothing but visible triangles (a convex
/// surface) pays for one test in eight. The state is the band's, updated in the band's
/// triangle order, so the decisions are the same for any thread count.
#[derive(Clone, Copy, Debug)]
struct Totals {
    fragments: usize,
    writes: usize,
    /// Per-lane fragment and write counts of the lane kernels not yet summed into `fragments`
    /// and `writes` ([`Totals::flush`]): summing each triangle's lanes at its end cost the
    /// z-buffer pass 13 % of its samples (FlightHelmet, 1080p, AVX-512).
    lane_fragments: [u32; TOTAL_LANES],
    lane_writes: [u32; TOTAL_LANES],
    /// An upper bound of every lane's count since the last flush.
    pending: usize,
    occluded: usize,
    misses: u32,
    skip: u32,
    /// The frame columns `[left, right)` the boxes of the triangles drawn span (empty while
    /// `left >= right`).
    left: u16,
    right: u16,
}

impl Default for Totals {
    fn default() -> Self {
        Totals {
            fragments: 0,
            writes: 0,
            lane_fragments: [0; TOTAL_LANES],
            lane_writes: [0; TOTAL_LANES],
            pending: 0,
            occluded: 0,
            misses: 0,
            skip: 0,
            left: u16::MAX,
            right: 0,
        }
    }
}

/// Occlusion tests in a row that reject nothing before the test backs off ([`Totals`]).
const OCCLUSION_MISSES: u32 = 8;

/// Small triangles drawn untested when the occlusion test backs off ([`Totals`]).
const OCCLUSION_SKIP: u32 = 56;

impl Totals {
    /// Whether the next small triangle is to be tested (counting down a back-off).
    #[inline(always)]
    fn test_next(&mut self) -> bool {
        if self.skip > 0 {
            self.skip -= 1;
            false
        } else {
            true
        }
    }

    /// Records a test's answer (`hidden`: rejected) and returns it.
    #[inline(always)]
    fn tested(&mut self, hidden: bool) -> bool {
        if hidden {
            self.occluded += 1;
            self.misses = 0;
        } else {
            self.misses += 1;
            if self.misses >= OCCLUSION_MISSES {
                self.misses = 0;
                self.skip = OCCLUSION_SKIP;
            }
        }
        hidden
    }

    /// Sums the lanes into `fragments` and `writes` and clears them.
    #[inline(never)]
    fn flush(&mut self) {
        self.fragments += self
            .lane_fragments
            .iter()
            .map(|&f| f as usize)
            .sum::<usize>();
        self.writes += self.lane_writes.iter().map(|&w| w as usize).sum::<usize>();
        self.lane_fragments = [0; TOTAL_LANES];
        self.lane_writes = [0; TOTAL_LANES];
        self.pending = 0;
    }

    /// Adds the totals to the pass's statistics (the rejected triangles as
    /// [`ZBufferStats::tile_rejects`]).
    fn add_to(&mut self, stats: &mut ZBufferStats) {
        self.flush();
        stats.fragments += self.fragments;
        stats.writes += self.writes;
        stats.tile_rejects += self.occluded;
    }
}

/// Clears `band` and draws every triangle binned to band `index`, chunk after chunk.
pub fn draw_band(index: usize, chunks: &[Chunk], band: &mut Band<'_>, stats: &mut ZBufferStats) {
    VisibilityBuffer::clear_depth(band.depth);
    draw_band_on_far(index, chunks, band, stats);
}

/// [`draw_band`] for a band whose depths are all [`VisibilityBuffer::FAR`] already (its ids
/// are cleared here). Returns the columns of the band, from its first, that the boxes of the
/// triangles drawn span: every depth outside them is still `FAR`, so a depth buffer reused
/// band after band needs only those columns cleared again.
pub fn draw_band_on_far(
    index: usize,
    chunks: &[Chunk],
    band: &mut Band<'_>,
    stats: &mut ZBufferStats,
) -> std::ops::Range<usize> {
    band.id.fill(VisibilityBuffer::NONE);
    let mut total = Totals::default();
    for chunk in chunks {
        let list = chunk.band(index);
        stats.bin_entries += list.len();
        let work = Work {
            tris: &chunk.tris,
            order: Some(list),
            wide: &chunk.wide,
        };
        stats.tile_accepts += draw_list(work, band, &mut total);
    }
    total.add_to(stats);
    // Frame columns to band columns, clamped to the band (an empty span stays empty).
    let column = |x: u16| ((i32::from(x) - band.x0).max(0) as usize).min(band.width);
    let left = column(total.left);
    left..column(total.right).max(left)
}

/// How many band-list entries ahead [`draw_band`] prefetches a triangle's record.
const PREFETCH_AHEAD: usize = 4;

/// Triangles to draw: those of `tris` listed in `order` (in its order), or all of them; `wide`
/// holds the exact edges of the ones drawn span by span ([`Tri::wide`]).
#[derive(Clone, Copy)]
struct Work<'t> {
    tris: &'t [Tri],
    order: Option<&'t [u32]>,
    wide: &'t [WideEdges],
}

/// Draws one triangle into `band` (clipped to it) with the kernels of the z-buffer; returns the
/// fragments (covered pixel centres inside the band) it tested: none where the occlusion test
/// ([`occluded`]) finds the triangle behind every depth of its box.
pub(crate) fn draw_tri(tri: &Tri, wide: &[WideEdges], band: &mut Band<'_>) -> usize {
    draw_counted(
        Work {
            tris: std::slice::from_ref(tri),
            order: None,
            wide,
        },
        band,
    )
}

/// Draws the triangles of `tris` listed in `order`, in that order, into `band` (clipped to it)
/// with the kernels of the z-buffer, each record prefetched a few entries ahead as in a band's
/// list; returns the fragments tested, as [`draw_tri`] one after another would when
/// [`Band::occlusion`] is off (with it on, the list shares one occlusion back-off, so which
/// triangles are tested, and the count, may differ; the picture does not).
pub(crate) fn draw_tris(
    tris: &[Tri],
    order: &[u32],
    wide: &[WideEdges],
    band: &mut Band<'_>,
) -> usize {
    draw_counted(
        Work {
            tris,
            order: Some(order),
            wide,
        },
        band,
    )
}

/// Draws `work` into `band` with totals of its own ([`draw_list`]); returns the fragments tested.
fn draw_counted(work: Work<'_>, band: &mut Band<'_>) -> usize {
    let mut total = Totals::default();
    draw_list(work, band, &mut total);
    total.flush();
    total.fragments
}

/// Draws `work` into `band` with its block width: [`draw_auto`] for [`BlockWidth::Auto`], else
/// [`draw_fixed`]. Returns what [`draw_all`] returns.
#[inline]
fn draw_list(work: Work<'_>, band: &mut Band<'_>, total: &mut Totals) -> usize {
    match band.blocks {
        BlockWidth::Auto => draw_auto(work, band, total),
        _ => draw_fixed(work, band, total),
    }
}

/// [`draw_all`] with the forced block width of `band` ([`BlockWidth`] other than `Auto`),
/// compiled for the baseline target: blocks of 16 (of 8 in bands narrower than 16), and for
/// [`BlockWidth::EightByTwo`] the 8 × 2 pair blocks of small triangles, as the AVX-512 copy.
#[inline(never)]
fn draw_fixed(work: Work<'_>, band: &mut Band<'_>, total: &mut Totals) -> usize {
    let sixteen = band.width >= LANES_AVX512;
    match band.blocks {
        // (`Auto` is drawn by `draw_auto`; here it would get the baseline copy's width.)
        BlockWidth::Auto | BlockWidth::Four => draw_all::<4, false>(work, band, total),
        BlockWidth::Eight => draw_all::<8, false>(work, band, total),
        BlockWidth::Sixteen if sixteen => draw_all::<LANES_AVX512, false>(work, band, total),
        BlockWidth::Sixteen => draw_all::<LANES, false>(work, band, total),
        BlockWidth::EightByTwo if sixteen => draw_all::<LANES_AVX512, true>(work, band, total),
        BlockWidth::EightByTwo => draw_all::<LANES, true>(work, band, total),
    }
}

/// Whether [`lanes_pairs`] can draw `tri` into `band`: a band at least a block wide and two
/// rows high, and a box of two rows or more (a one-row box would waste half of every block).
#[inline]
fn pairs_fit(tri: &Tri, band: &Band<'_>) -> bool {
    band.width >= LANES && band.y1 - band.y0 >= 2 && tri.rect[3] - tri.rect[1] >= 2
}

/// Rows of the box inside the band.
#[inline]
fn rows(tri: &Tri, band: &Band<'_>) -> (i32, i32) {
    (
        i32::from(tri.rect[1]).max(band.y0),
        i32::from(tri.rect[3]).min(band.y1),
    )
}

/// Columns of the box inside the band.
#[inline]
fn columns(tri: &Tri, band: &Band<'_>) -> (i32, i32) {
    (
        i32::from(tri.rect[0]).max(band.x0),
        i32::from(tri.rect[2]).min(band.x0 + band.width as i32),
    )
}

/// Draws `work` into `band` with the kernels of the CPU ([`BlockWidth::Auto`]): the whole loop over the triangles is
/// compiled per target, so the kernels inline into it and its lane constants stay in registers
/// (a per-target kernel called once a triangle from a baseline loop made the visibility pass
/// 6–8 % slower on 2 threads and 7–10 % on one, the frame 4–5 %: FlightHelmet at 1080p, AMD
/// EPYC Zen 3, two binaries alternating). Blocks of [`LANES_AVX512`] with AVX-512 (and 8 × 2
/// for small triangles of two rows or more, [`lanes_pairs`]), of [`LANES`] with AVX2, of 4 on
/// the baseline target. With a list, each triangle's record is prefetched a few entries
/// ahead. Returns the number of wide triangles drawn.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512vl+avx512dq", "x86_64+avx2"))]
fn draw_auto<'a, 't>(work: Work<'t>, band: &mut Band<'a>, total: &mut Totals) -> usize {
    multiversion::target::match_target! {
        "x86_64+avx512f+avx512bw+avx512vl+avx512dq" => {
            if band.width >= LANES_AVX512 {
                draw_all::<LANES_AVX512, true>(work, band, total)
            } else {
                draw_auto_avx2(work, band, total)
            }
        }
        "x86_64+avx2" => draw_all::<LANES, false>(work, band, total),
        _ => draw_all::<4, false>(work, band, total),
    }
}

/// [`draw_auto`] in blocks of [`LANES`] compiled for AVX2: the AVX-512 copy calls it for bands
/// narrower than [`LANES_AVX512`] (8-lane blocks compiled for AVX-512 were slower).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn draw_auto_avx2<'a, 't>(work: Work<'t>, band: &mut Band<'a>, total: &mut Totals) -> usize {
    draw_all::<LANES, false>(work, band, total)
}

/// The loop of [`draw_auto`] with blocks of `L` lanes (and 8 × 2 pair blocks when `PAIRS`).
/// Plain loops, no closures: a closure would be compiled without the caller's target features.
#[inline(always)]
fn draw_all<const L: usize, const PAIRS: bool>(
    work: Work<'_>,
    band: &mut Band<'_>,
    total: &mut Totals,
) -> usize {
    let Work { tris, order, wide } = work;
    let mut accepts = 0usize;
    match order {
        Some(list) => {
            for k in 0..list.len() {
                // The records of a band are scattered over the chunk (and were written by the
                // setup, often on another core), so each is a cache miss: prefetching one a few
                // entries ahead overlaps it with the drawing of this one.
                if let Some(&ahead) = list.get(k + PREFETCH_AHEAD)
                    && let Some(t) = tris.get(ahead as usize)
                {
                    prism_core::prefetch(t);
                }
                let tri = &tris[list[k] as usize];
                accepts += usize::from(draw_one::<L, PAIRS>(tri, wide, band, total));
            }
        }
        None => {
            for tri in tris {
                accepts += usize::from(draw_one::<L, PAIRS>(tri, wide, band, total));
            }
        }
    }
    accepts
}

/// One triangle with the path that fits it, in blocks of `L`; `true` for a wide one (drawn span
/// by span).
#[inline(always)]
fn draw_one<const L: usize, const PAIRS: bool>(
    tri: &Tri,
    wide: &[WideEdges],
    band: &mut Band<'_>,
    total: &mut Totals,
) -> bool {
    total.left = total.left.min(tri.rect[0]);
    total.right = total.right.max(tri.rect[2]);
    if tri.wide != Tri::NONE {
        spans_rows::<L>(tri, &wide[tri.wide as usize], band, total);
        true
    } else {
        // Frames — and tiles — narrower than [`LANES`] are drawn pixel by pixel whatever the
        // block width, so they take one path on every CPU (so do wide triangles, in
        // `spans_rows`). Tiny boxes take the lane blocks: drawing boxes of up to 8 pixels
        // pixel by pixel instead (as before the kernels were inlined per target) made the
        // visibility pass 2–3 % slower at 1080p, level at 4K (FlightHelmet, AVX2, AMD EPYC Zen 3).
        // Bands as narrow take no occlusion test either; with [`Band::occlusion`] the lane
        // kernels first test the box's rows in the band against the depths there
        // ([`occluded`]) and draw only a triangle that could win a pixel.
        let rows = rows(tri, band);
        if band.width < LANES {
            draw_scalar(tri, rows, band, total);
        } else if PAIRS && pairs_fit(tri, band) {
            lanes_pairs(tri, rows, band, total);
        } else {
            lanes_rows::<L>(tri, rows, band, total);
        }
        false
    }
}

/// Whether the triangle lies behind every depth in its box's rows `ya..yb` (within the band):
/// the largest depth there is below a lower bound of every depth the kernels compute in the
/// box, so none of its fragments can pass the depth test ([`resolve`]: a fragment must be
/// nearer, or as near with a lower row) and drawing it would change nothing. The test reads
/// the box's depths in lane blocks, as the kernels do, without edge tests, depth planes or
/// stores. (The back-off in [`Totals`] decides which triangles are tested.)
///
/// The bound: the kernels' depth `(z0 + dzdx·x) + dzdy·y` (offsets from the box origin,
/// exact in `f32`) is within `3u·S` of its exact value, `S = |z0| + |dzdx|·(w − 1) +
/// |dzdy|·(h − 1)` over the `w × h` box and `u = 2⁻²⁴` (four roundings: two products, whose
/// errors add to at most `u·S`, and two sums bounded by `S`; products of an `f32` and a small
/// integer, and sums, are exact where they fall among subnormals); the exact plane's minimum
/// over the box is at a corner. The bound takes [`DEPTH_MARGIN`]`·S` (`8u·S`) off that minimum
/// (computed in `f64`), so it is below every computed depth. Only a
/// positive bound rejects (a non-finite plane's NaN bound, or one at or below 0, none), so
/// lanes outside the box can take 0.0 in the maximum without changing the answer: the result
/// is a function of the box's depths alone, the same for every block width.
#[inline(always)]
#[allow(
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
fn occluded<const L: usize>(tri: &Tri, band: &Band<'_>, (ya, yb): (i32, i32)) -> bool {
    let b = tri.bbox();
    let (w, h) = (f64::from(b.x1 - b.x0 - 1), f64::from(b.y1 - b.y0 - 1));
    let (z0, gx, gy) = (f64::from(tri.z0), f64::from(tri.dzdx), f64::from(tri.dzdy));
    let size = z0.abs() + gx.abs() * w + gy.abs() * h;
    let bound = z0 + (gx * w).min(0.0) + (gy * h).min(0.0) - size * DEPTH_MARGIN;
    let (xa, xb) = columns(tri, band);
    if bound.is_nan() || bound <= 0.0 || xa >= xb || ya >= yb {
        // (An empty box: outside a tile's columns or rows, nothing to draw or reject.)
        return false;
    }
    let (width, bx) = (band.width, band.x0);
    let lane: [i32; L] = std::array::from_fn(|k| k as i32);
    let last_start = bx + (width - L) as i32;
    let mut m = [0f32; L];
    for y in ya..yb {
        let line = (y - band.y0) as usize * width;
        // The kernels' blocks: aligned to multiples of L from the band's first column, the
        // last moved left to stay in the row, lanes outside the box's columns masked.
        let mut nominal = bx + ((xa - bx) & !(L as i32 - 1));
        while nominal < xb {
            let xs = nominal.min(last_start);
            let at = line + (xs - bx) as usize;
            let d: &[f32; L] = (&band.depth[at..at + L]).try_into().expect("L");
            let (first, end) = (nominal.max(xa) - xs, xb - xs);
            for k in 0..L {
                let in_x = -i32::from(lane[k] >= first) & -i32::from(lane[k] < end);
                // d where in the box, else 0.0 (below the positive bound).
                let v = f32::from_bits(d[k].to_bits() & in_x as u32);
                m[k] = if v > m[k] { v } else { m[k] };
            }
            nominal += L as i32;
        }
    }
    let far = m.into_iter().fold(0f32, |a, v| if v > a { v } else { a });
    f64::from(far) < bound
}

/// [`occluded`]'s margin per unit of the plane's magnitude: `8u`, `u = 2⁻²⁴` the unit roundoff
/// of `f32`.
const DEPTH_MARGIN: f64 = 8.0 * (f32::EPSILON as f64 / 2.0);

/// The lane kernels' first step: whether `tri`'s rows `ya..yb` in `band` are skipped, tested
/// by [`occluded`] where [`Band::occlusion`] is on and the band's back-off ([`Totals`]) allows.
#[inline(always)]
fn skip_occluded<const L: usize>(
    tri: &Tri,
    rows: (i32, i32),
    band: &Band<'_>,
    total: &mut Totals,
) -> bool {
    band.occlusion && total.test_next() && total.tested(occluded::<L>(tri, band, rows))
}

/// Each edge's change from a block's first pixel to its lane `k`, for blocks `w` columns wide
/// (lane `k` is column `k % w` of row `k / w`; one row when `w` is `L`).
#[inline(always)]
fn edge_steps<const L: usize>(tri: &Tri, w: usize) -> [[i32; L]; 3] {
    let mut step = [[0i32; L]; 3];
    for (i, s) in step.iter_mut().enumerate() {
        for (k, v) in s.iter_mut().enumerate() {
            *v = tri.a[i]
                .wrapping_mul((k % w) as i32)
                .wrapping_add(tri.b[i].wrapping_mul((k / w) as i32));
        }
    }
    step
}

/// A small triangle: rows `ya..yb` of its box (within the band), in lane blocks of `L` with the
/// three edge tests.
#[inline(always)]
fn lanes_rows<const L: usize>(
    tri: &Tri,
    (ya, yb): (i32, i32),
    band: &mut Band<'_>,
    total: &mut Totals,
) {
    if skip_occluded::<L>(tri, (ya, yb), band, total) {
        return;
    }
    let mut local = Counts::<L>::default();
    let counts = &mut local;
    let (xa, xb) = columns(tri, band);
    let b = tri.bbox();
    let (width, bx) = (band.width, band.x0);
    let last_start = bx + (width - L) as i32;
    let step = edge_steps::<L>(tri, L);
    // The slices held once, so the pointers and lengths stay in registers across the blocks.
    let (depth, id) = (&mut *band.depth, &mut *band.id);
    for y in ya..yb {
        let dy = y - b.y0;
        let erow = [0, 1, 2].map(|i| tri.c[i].wrapping_add(tri.b[i].wrapping_mul(dy)));
        let zy = tri.dzdy * dy as f32;
        let line = (y - band.y0) as usize * width;
        // Blocks are aligned to multiples of L columns from the band's first, so the blocks of
        // neighbouring triangles overlap exactly or not at all (partial overlaps defeat store
        // forwarding).
        let mut nominal = bx + ((xa - bx) & !(L as i32 - 1));
        while nominal < xb {
            // A block at the band's right edge is moved left so it stays in the row; lanes
            // before `nominal` (done by the previous block) or outside the box are masked.
            let xs = nominal.min(last_start);
            let dx = xs - b.x0;
            let e = [0, 1, 2].map(|i| erow[i].wrapping_add(tri.a[i].wrapping_mul(dx)));
            let at = line + (xs - bx) as usize;
            let d: &mut [f32; L] = (&mut depth[at..at + L]).try_into().expect("L");
            let ids: &mut [u32; L] = (&mut id[at..at + L]).try_into().expect("L");
            block::<true, L>(
                d,
                ids,
                &e,
                &step,
                nominal.max(xa) - xs,
                xb - xs,
                dx as f32,
                tri,
                zy,
                counts,
            );
            nominal += L as i32;
        }
    }
    local.add_to(total, tri.area());
}

/// [`lanes_rows`] with blocks of 8 columns × 2 rows (16 lanes: lane `k` is column `k % 8` of
/// row `k / 8`), for bands of at least 2 rows and boxes of at least 2 ([`pairs_fit`]). Small
/// triangles are about as tall as wide, so square-ish blocks waste fewer lanes than one row of
/// 16: FlightHelmet at 1080p needs 222 000 of these blocks against 309 000 of 16 × 1, and the
/// AVX-512 copy of [`draw_auto`], which uses them, made the visibility pass 8–10 % faster on
/// 2 threads and 3–10 % on one (and 18 % at 3840 × 2160). Each pixel gets the same coverage and
/// depth expressions as in [`lanes_rows`] (the lane's row in the edge steps and the depth's
/// `y` term), so the output is identical.
#[inline(always)]
#[allow(
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
fn lanes_pairs(tri: &Tri, (ya, yb): (i32, i32), band: &mut Band<'_>, total: &mut Totals) {
    const W: usize = LANES;
    const L: usize = 2 * LANES;
    if skip_occluded::<W>(tri, (ya, yb), band, total) {
        return;
    }
    let mut local = Counts::<L>::default();
    let counts = &mut local;
    let (xa, xb) = columns(tri, band);
    let b = tri.bbox();
    let (width, bx) = (band.width, band.x0);
    let last_start = bx + (width - W) as i32;
    let step = edge_steps::<L>(tri, W);
    let lane_x: [f32; L] = std::array::from_fn(|k| (k % W) as f32);
    let lane_y: [f32; L] = std::array::from_fn(|k| (k / W) as f32);
    let lane_r: [i32; L] = std::array::from_fn(|k| (k / W) as i32);
    let lane_c: [i32; L] = std::array::from_fn(|k| (k % W) as i32);
    // The slices held once, so the pointers and lengths stay in registers across the blocks.
    let (depth, id) = (&mut *band.depth, &mut *band.id);
    // Pairs of rows aligned to even rows from the band's first; the last pair of a band of odd
    // height is moved up a row (its first row masked: the previous pair did it).
    let mut y = band.y0 + ((ya - band.y0) & !1);
    while y < yb {
        let ys = if y + 1 < band.y1 { y } else { y - 1 };
        let (row_lo, row_hi) = (y.max(ya) - ys, yb.min(y + 2) - ys);
        let dy = ys - b.y0;
        let line = (ys - band.y0) as usize * width;
        let erow = [0, 1, 2].map(|i| tri.c[i].wrapping_add(tri.b[i].wrapping_mul(dy)));
        let mut nominal = bx + ((xa - bx) & !(W as i32 - 1));
        while nominal < xb {
            let xs = nominal.min(last_start);
            let dx = xs - b.x0;
            let e = [0, 1, 2].map(|i| erow[i].wrapping_add(tri.a[i].wrapping_mul(dx)));
            let (first, end) = (nominal.max(xa) - xs, xb - xs);
            let mut inside = [0i32; L];
            for k in 0..L {
                let in_x = -i32::from(lane_c[k] >= first) & -i32::from(lane_c[k] < end);
                let in_y = -i32::from(lane_r[k] >= row_lo) & -i32::from(lane_r[k] < row_hi);
                let ev = (e[0].wrapping_add(step[0][k]))
                    | (e[1].wrapping_add(step[1][k]))
                    | (e[2].wrapping_add(step[2][k]));
                inside[k] = in_x & in_y & !(ev >> 31);
            }
            let at = line + (xs - bx) as usize;
            // The block's two rows: one bounds check each for depth and id.
            let (d0, d1) = depth[at..at + width + W].split_at_mut(width);
            let (i0, i1) = id[at..at + width + W].split_at_mut(width);
            let (d0, d1): (&mut [f32; W], &mut [f32; W]) = (
                (&mut d0[..W]).try_into().expect("W"),
                (&mut d1[..W]).try_into().expect("W"),
            );
            let (i0, i1): (&mut [u32; W], &mut [u32; W]) = (
                (&mut i0[..W]).try_into().expect("W"),
                (&mut i1[..W]).try_into().expect("W"),
            );
            let mut d = [0f32; L];
            let mut ids = [0u32; L];
            d[..W].copy_from_slice(d0);
            d[W..].copy_from_slice(d1);
            ids[..W].copy_from_slice(i0);
            ids[W..].copy_from_slice(i1);
            let (z0, dzdx, dzdy) = (tri.z0, tri.dzdx, tri.dzdy);
            let (fx, fy) = (dx as f32, dy as f32);
            let mut z = [0f32; L];
            for k in 0..L {
                z[k] = (z0 + dzdx * (fx + lane_x[k])) + dzdy * (fy + lane_y[k]);
            }
            resolve(&mut d, &mut ids, &z, &inside, tri.row, counts);
            d0.copy_from_slice(&d[..W]);
            d1.copy_from_slice(&d[W..]);
            i0.copy_from_slice(&ids[..W]);
            i1.copy_from_slice(&ids[W..]);
            nominal += W as i32;
        }
        y += 2;
    }
    local.add_to(total, tri.area());
}

/// One block of `L` pixels: lanes `k` with `first ≤ k < end` are in range, and (with
/// `EDGES`) covered when the three edge values `e + step[k]` are `≥ 0`; then the exact depth and
/// the tie-breaking test with branch-free selects.
#[inline(always)]
#[allow(
    clippy::too_many_arguments,
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
fn block<const EDGES: bool, const L: usize>(
    d: &mut [f32; L],
    ids: &mut [u32; L],
    e: &[i32; 3],
    step: &[[i32; L]; 3],
    first: i32,
    end: i32,
    fx: f32,
    tri: &Tri,
    zy: f32,
    counts: &mut Counts<L>,
) {
    let lane: [i32; L] = std::array::from_fn(|k| k as i32);
    let lane_f: [f32; L] = std::array::from_fn(|k| k as f32);
    // Everything as all-ones / all-zero i32 masks and bitwise selects: the form LLVM turns into
    // SIMD: SSE2 or NEON, or AVX2 (booleans and unsigned compares would stay scalar).
    let (z0, dzdx, row) = (tri.z0, tri.dzdx, tri.row);
    let mut inside = [0i32; L];
    for k in 0..L {
        let in_x = -i32::from(lane[k] >= first) & -i32::from(lane[k] < end);
        inside[k] = if EDGES {
            let ev = (e[0].wrapping_add(step[0][k]))
                | (e[1].wrapping_add(step[1][k]))
                | (e[2].wrapping_add(step[2][k]));
            in_x & !(ev >> 31)
        } else {
            in_x
        };
    }
    // Exactly DepthPlane::at: (z0 + dzdx·(x − x0)) + dzdy·(y − y0); `fx + k` is exact.
    let mut z = [0f32; L];
    for k in 0..L {
        z[k] = (z0 + dzdx * (fx + lane_f[k])) + zy;
    }
    resolve(d, ids, &z, &inside, row, counts);
}

/// The depth test of a block: lanes `inside` (all-ones / all-zero masks) whose depth `z` is
/// closer than the buffer's `d`, or as close with a lower `row` than its id (the tie break),
/// take `z` and `row`, with branch-free selects; the lanes' fragments and writes are counted.
#[inline(always)]
#[allow(
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
fn resolve<const L: usize>(
    d: &mut [f32; L],
    ids: &mut [u32; L],
    z: &[f32; L],
    inside: &[i32; L],
    row: u32,
    counts: &mut Counts<L>,
) {
    // `row < id` unsigned, as a signed compare with the sign bits flipped.
    let rs = (row ^ 0x8000_0000) as i32;
    let mut win = [0i32; L];
    for k in 0..L {
        let lt = -i32::from(z[k] < d[k]);
        let eq = -i32::from(z[k] == d[k]);
        let lower = -i32::from(rs < (ids[k] ^ 0x8000_0000) as i32);
        win[k] = (lt | (eq & lower)) & inside[k];
    }
    for k in 0..L {
        let w = win[k] as u32;
        // Written as an xor blend, not as `(z & w) | (d & !w)`: with AVX2, LLVM turns that
        // select into a masked store (`vmaskmovps`), which is slow on AMD cores and stalls the
        // next block's load of the same pixels; the whole z-buffer pass took 1.2× as long.
        let old = d[k].to_bits();
        d[k] = f32::from_bits(old ^ ((old ^ z[k].to_bits()) & w));
        ids[k] = (row & w) | (ids[k] & !w);
        counts.fragments[k] = counts.fragments[k].wrapping_sub(inside[k] as u32);
        counts.writes[k] = counts.writes[k].wrapping_sub(w);
    }
}

/// The columns `[lo, hi)` of row `y` where all three exact edges are `≥ 0`, within the box.
#[inline]
fn span(w: &WideEdges, y: i32, x0: i32, x1: i32) -> (i32, i32) {
    let (mut lo, mut hi) = (i64::from(x0), i64::from(x1));
    for i in 0..3 {
        let (a, r) = (w.a[i], w.b[i] * i64::from(y) + w.c[i]);
        // a·x + r ≥ 0.
        if a > 0 {
            lo = lo.max(-r.div_euclid(a));
        } else if a < 0 {
            hi = hi.min(r.div_euclid(-a) + 1);
        } else if r < 0 {
            return (x0, x0);
        }
    }
    if lo >= hi {
        (x0, x0)
    } else {
        (lo as i32, hi as i32)
    }
}

/// A wide triangle: per row the exact covered span, in blocks of `L` with no edge test.
#[inline(always)]
fn spans_rows<const L: usize>(tri: &Tri, w: &WideEdges, band: &mut Band<'_>, total: &mut Totals) {
    let mut local = Counts::<L>::default();
    let counts = &mut local;
    let (ya, yb) = rows(tri, band);
    let (xa, xb) = columns(tri, band);
    let b = tri.bbox();
    let (width, bx) = (band.width, band.x0);
    let step = [[0i32; L]; 3];
    let e = [0i32; 3];
    for y in ya..yb {
        let (lo, hi) = span(w, y, xa, xb);
        if lo >= hi {
            continue;
        }
        let dy = y - b.y0;
        let zy = tri.dzdy * dy as f32;
        let line = (y - band.y0) as usize * width;
        if width < LANES {
            for x in lo..hi {
                let i = line + (x - bx) as usize;
                let z = (tri.z0 + tri.dzdx * (x - b.x0) as f32) + zy;
                counts.fragments[0] += 1;
                if VisibilityBuffer::closer(z, tri.row, band.depth[i], band.id[i]) {
                    band.depth[i] = z;
                    band.id[i] = tri.row;
                    counts.writes[0] += 1;
                }
            }
            continue;
        }
        let last_start = bx + (width - L) as i32;
        let (depth, id) = (&mut *band.depth, &mut *band.id);
        let mut nominal = bx + ((lo - bx) & !(L as i32 - 1));
        while nominal < hi {
            let xs = nominal.min(last_start);
            let at = line + (xs - bx) as usize;
            let d: &mut [f32; L] = (&mut depth[at..at + L]).try_into().expect("L");
            let ids: &mut [u32; L] = (&mut id[at..at + L]).try_into().expect("L");
            block::<false, L>(
                d,
                ids,
                &e,
                &step,
                nominal.max(lo) - xs,
                hi - xs,
                (xs - b.x0) as f32,
                tri,
                zy,
                counts,
            );
            nominal += L as i32;
        }
    }
    local.add_to(total, tri.area());
}

/// Bands narrower than [`LANES`]: pixel by pixel.
fn draw_scalar(tri: &Tri, (ya, yb): (i32, i32), band: &mut Band<'_>, total: &mut Totals) {
    let (xa, xb) = columns(tri, band);
    let b = tri.bbox();
    for y in ya..yb {
        let line = (y - band.y0) as usize * band.width;
        for x in xa..xb {
            let (dx, dy) = (x - b.x0, y - b.y0);
            let inside = (0..3).all(|i| {
                tri.c[i]
                    .wrapping_add(tri.a[i].wrapping_mul(dx))
                    .wrapping_add(tri.b[i].wrapping_mul(dy))
                    >= 0
            });
            if inside {
                total.fragments += 1;
                let i = line + (x - band.x0) as usize;
                let z = tri.depth_at(x, y);
                if VisibilityBuffer::closer(z, tri.row, band.depth[i], band.id[i]) {
                    band.depth[i] = z;
                    band.id[i] = tri.row;
                    total.writes += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::zbuffer::bin::{Setup, TINY_BOX, setup_tri};
    use glam::IVec2;
    use prism_core::FrameSize;
    use prism_core::raster::SUBPIXEL_ONE;

    /// The lanes' counts are summed when their bound nears `u32::MAX`, not left to wrap:
    /// triangles whose lanes each count near `u32::MAX / 4` pixels add up exactly.
    #[test]
    fn lane_counts_are_summed_before_they_wrap() {
        let mut total = Totals::default();
        let big = u32::MAX / 4;
        let counts = Counts::<16> {
            fragments: [big; 16],
            writes: [big / 2; 16],
        };
        let area = i32::try_from(big).unwrap();
        for _ in 0..9 {
            counts.add_to(&mut total, area);
        }
        let mut stats = ZBufferStats::default();
        total.add_to(&mut stats);
        assert_eq!(stats.fragments, 9 * 16 * big as usize);
        assert_eq!(stats.writes, 9 * 16 * (big / 2) as usize);
        // A kernel of fewer lanes adds into the first lanes only.
        let mut total = Totals::default();
        Counts::<4> {
            fragments: [1, 2, 3, 4],
            writes: [0, 1, 0, 1],
        }
        .add_to(&mut total, 4);
        let mut stats = ZBufferStats::default();
        total.add_to(&mut stats);
        assert_eq!((stats.fragments, stats.writes), (10, 2));
    }

    /// The occlusion test's back-off: after [`OCCLUSION_MISSES`] tests in a row that reject
    /// nothing, [`OCCLUSION_SKIP`] triangles go untested; a rejection resets the count.
    #[test]
    fn occlusion_backs_off_after_misses() {
        let mut t = Totals::default();
        let mut tests = 0;
        // Nothing hidden: OCCLUSION_MISSES tests in every OCCLUSION_MISSES + OCCLUSION_SKIP.
        for _ in 0..(OCCLUSION_MISSES + OCCLUSION_SKIP) * 10 {
            if t.test_next() {
                tests += 1;
                assert!(!t.tested(false));
            }
        }
        assert_eq!(tests, OCCLUSION_MISSES * 10);
        assert_eq!((t.occluded, t.skip), (0, 0));
        // A rejection in the middle of a run of misses starts the count again.
        for k in 0..2 * OCCLUSION_MISSES - 2 {
            assert!(t.test_next(), "{k}");
            t.tested(k == OCCLUSION_MISSES - 2);
        }
        assert_eq!(t.occluded, 1);
        assert!(t.test_next());
        t.tested(false);
        assert!(!t.test_next(), "backed off");
    }

    /// Drawn into a tile (any origin, width and height, narrower than a block or not), every
    /// triangle writes what it writes into the same pixels of the whole frame, with every block
    /// width and with the occlusion test or without: the tile is the frame's rectangle, bit for
    /// bit. Without the test the fragments are those inside; with it, fewer (it rejects some
    /// triangles) but the same for every block width.
    #[test]
    fn tiles_match_the_frame_for_every_origin_and_block_width() {
        let size = FrameSize::new(97, 61).unwrap();
        let mut seed = 0x9e37_79b9_u32;
        let mut next = |n: i32| {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed % n as u32) as i32
        };
        let mut tris = Vec::new();
        let mut wide = Vec::new();
        for row in 0..400u32 {
            // Small triangles, wide ones (span path) and a few that reach far off the frame.
            let reach = [3, 12, 40, 400][row as usize % 4] * SUBPIXEL_ONE;
            let base = IVec2::new(next(97 * SUBPIXEL_ONE), next(61 * SUBPIXEL_ONE));
            let xy = [0, 1, 2].map(|_| base + IVec2::new(next(reach), next(reach)) - reach / 2);
            let z = [0, 1, 2].map(|_| next(1000) as f32 / 1000.0);
            if let Setup::Tri(mut t, w) = setup_tri::<TINY_BOX>(xy, z, size, row) {
                if let Some(w) = w {
                    t.wide = wide.len() as u32;
                    wide.push(w);
                }
                tris.push(t);
            }
        }
        assert!(wide.len() > 20 && tris.len() > 300);
        let (fw, fh) = (97usize, 61usize);
        let mut all = 0;
        for occlusion in [false, true] {
            let mut tested = Vec::new();
            for blocks in BlockWidth::ALL {
                let (mut depth, mut id) =
                    (vec![1.0f32; fw * fh], vec![VisibilityBuffer::NONE; fw * fh]);
                let mut frame = Band {
                    depth: &mut depth,
                    id: &mut id,
                    width: fw,
                    x0: 0,
                    y0: 0,
                    y1: fh as i32,
                    blocks,
                    occlusion,
                };
                let fragments: usize = tris.iter().map(|t| draw_tri(t, &wide, &mut frame)).sum();
                let written = id.iter().filter(|&&i| i != VisibilityBuffer::NONE).count();
                assert!(written > fw * fh / 2, "{written}");
                // The last four tiles cut the frame in four: their fragments add up to the frame's.
                let mut quarters = 0;
                for (k, (x0, y0, w, h)) in [
                    (0, 0, 97, 61),
                    (3, 5, 30, 17),
                    (29, 1, 7, 9),
                    (50, 40, 47, 21),
                    (90, 0, 7, 61),
                    (13, 13, 8, 8),
                    (2, 20, 9, 11),
                    (40, 3, 15, 20),
                    (60, 30, 16, 16),
                    (20, 44, 17, 12),
                    (61, 7, 1, 1),
                    (0, 0, 50, 30),
                    (50, 0, 47, 30),
                    (0, 30, 50, 31),
                    (50, 30, 47, 31),
                ]
                .into_iter()
                .enumerate()
                {
                    let (mut td, mut ti) =
                        (vec![1.0f32; w * h], vec![VisibilityBuffer::NONE; w * h]);
                    let mut tile = Band {
                        depth: &mut td,
                        id: &mut ti,
                        width: w,
                        x0,
                        y0,
                        y1: y0 + h as i32,
                        blocks,
                        occlusion,
                    };
                    let n: usize = tris.iter().map(|t| draw_tri(t, &wide, &mut tile)).sum();
                    if k >= 11 {
                        quarters += n;
                    }
                    for y in 0..h {
                        for x in 0..w {
                            let f = (y0 as usize + y) * fw + x0 as usize + x;
                            assert_eq!(
                                (ti[y * w + x], td[y * w + x].to_bits()),
                                (id[f], depth[f].to_bits()),
                                "{blocks:?} tile at ({x0}, {y0}) {w}x{h}, pixel ({x}, {y})"
                            );
                        }
                    }
                }
                if !occlusion {
                    assert_eq!(quarters, fragments, "{blocks:?}");
                }
                tested.push(fragments);
            }
            assert!(
                tested.iter().all(|&f| f == tested[0]),
                "{occlusion:?}: {tested:?}"
            );
            if occlusion {
                assert!(tested[0] < all, "{} of {all}", tested[0]);
            } else {
                all = tested[0];
            }
        }
    }
}
