//! Depth sort: the painter's algorithm of Newell, Newell and Sancha (1972), with the full set of
//! tests, reordering, cycle detection and splitting.
//!
//! # Space
//! Everything runs in *screen space* `(u, v, z)`: `u, v` are pixel coordinates as `f64` taken from
//! the snapped 24.8 fixed-point vertices, shifted by half a pixel so that the centre of pixel
//! `(x, y)` is exactly `(x, y)`; `z` is the screen depth (0 near, 1 far). After the perspective
//! divide the depth of a triangle is an exact plane `z = a·u + b·v + c` in this space (that is what
//! [`prism_core::raster::DepthPlane`] samples), and the projection is parallel along `z`, so
//! Newell's plane tests run here with "in front" meaning "smaller z" at the same `(u, v)`.
//! Geometry is `f64`.
//!
//! # Order
//! Polygons (initially the selected rows) are sorted by their farthest depth, farthest first (ties:
//! higher row first). The list is a stack of polygons moved to the front on top of the rest: the
//! initial polygons in one sorted array (consumed from a cursor) merged with a heap of the split
//! pieces, all ordered by one integer key (`zmax`'s total order, row, age). For the head `P`
//! and every other remaining polygon `Q` that can touch it (candidates from a grid of screen
//! tiles: each tile lists the polygons whose pixel box meets it, sorted by farthest depth so a
//! scan stops at the first `Q` whose farthest point is nearer than `P`'s nearest), the tests run
//! cheapest first:
//!
//! 1. depth extents disjoint (`P.zmin > Q.zmax`); 2. pixel x extents disjoint; 3. pixel y extents
//!    disjoint; 4. `P` wholly behind `Q`'s plane; 5. `Q` wholly in front of `P`'s plane;
//! 6. the projections do not overlap.
//!
//! Plane tests use [`PainterConfig::plane_epsilon`]: a vertex within it of a plane counts as on
//! it. When every vertex of a polygon is on the other's plane the two are *coplanar* and ordered by
//! row id (the higher row painted first, so the lower row ends on top, the tie rule of
//! [`VisibilityBuffer::closer`]).
//!
//! If one test holds for every `Q`, `P` is painted. Otherwise, for the first failing `Q`, the
//! swapped tests (`Q` behind `P`'s plane, `P` in front of `Q`'s plane) are tried; if one holds, `Q`
//! moves to the front of the list and is marked. A marked polygon that would move again closes a
//! cycle; it is split — by `P`'s plane if it straddles it, else `P` by `Q`'s plane if that
//! straddles, else (a cycle of three or more in which this pair does not straddle) the larger of
//! the two is bisected by a screen line through its centroid. When neither order works (they
//! interpenetrate) one is split by the other's plane, which is the split along their intersection.
//!
//! # Test 6: projection overlap
//! The exact, conservative test on the snapped integer coordinates: a separating-axis test over
//! the six edge lines of the two *original* triangles in `i64`, where touching counts as separated.
//! This is exact for the fill rule because a sample is covered under the top-left rule iff the
//! sample moved by a fixed infinitesimal offset lies in the open interior; two triangles with
//! disjoint interiors therefore never share a pixel centre. When either polygon is a split piece and
//! the originals overlap, an `f64` separating-axis test on the pieces' polygons follows, which only
//! claims separation where both polygons' projections on an edge normal are measured at least
//! 1e-7 pixels apart (an edge is not assumed to support its polygon: a piece's near-duplicate
//! vertices make edges whose direction is rounding noise).
//!
//! # Pieces cover their triangle's pixels exactly once
//! A piece is not re-rasterised from its own (re-snapped) vertices. It is the original row plus a
//! list of half-planes `a·u + b·v + c > 0` (or its complement, `≤ 0` or NaN), one per split it went
//! through; for a plane split the line is `z_P(u, v) − z_Q(u, v) = 0`, the intersection of the two
//! depth planes seen on screen, for a bisection a plain screen line. A pixel belongs to a piece iff
//! the original row's [`TriangleSetup`] covers it and its centre is on the piece's side of each
//! line, evaluated with the same `f64` expression for both sides of a split: the two pieces of a
//! split partition exactly the pixels of their parent, so all pieces of a triangle partition
//! exactly its covered pixel centres. The depth written is the original row's `depth_at`, the
//! z-buffer's depth, and the id written is the original row. The pieces' polygons (`f64`, not
//! snapped) are used only for the geometric tests.
//!
//! # Termination and fallback
//! Every move marks a polygon and a marked polygon is never moved again, only split; splits are
//! bounded by [`PainterConfig::split_budget`] (default `4·n + 1024`) and all work (candidate scans,
//! pair tests and painted pixel boxes) by [`PainterConfig::work_budget`] (default
//! `128·n + 2²²`). When a budget runs out, `budget_exhausted` is set and the remaining polygons are
//! painted in list order *with* a per-pixel depth test ([`VisibilityBuffer::test_and_set`]) against
//! what is already in the buffer: the z-buffer's answer for the rest.
//!
//! Painting otherwise overwrites (no depth test) — except that a fragment must beat the cleared
//! buffer, as in the z-buffer: one whose depth lies beyond the far plane (1.0, which a covered
//! centre near a far-clipped edge can pass once snapping has moved the plane) or is NaN is not
//! painted; the depth column still receives each painted piece's depth so the buffer can be
//! compared with the z-buffer's.
//!
//! # Layout for speed
//! Profiling FlightHelmet (53k front faces at 1920×1080) showed the time in three places: the
//! candidate scan, the plane tests and painting. Hence:
//!
//! - **Tile entries carry what tests 1–3 need** (`TileList`: 16 bytes, `zmax` rounded up to
//!   `f32`, the pixel box as `i16`, the id): the scan reads each tile's list in order, finds the end
//!   of the depth-overlapping prefix by binary search (the list is sorted by `zmax`) and runs tests
//!   2 and 3 branch-free 32 entries at a time into a bit mask; only entries that pass touch the
//!   polygon table (done? exact `zmax`? same row?). The rounded `zmax` only widens the prefix and
//!   the exact value decides, so the candidates are those of exact bounds.
//! - **No stamps for duplicates**: a polygon in several of `P`'s tiles is taken only in the first
//!   tile both share (its box starts in that tile's column and row, or the tile is in `P`'s first
//!   column and row), decided from the inline box.
//! - **Split pieces go into the same sorted lists** (inserted by their bound after the list's
//!   cursor, before which everything is painted) instead of unsorted side lists that every scan
//!   read in full (a third of the scanned entries on FlightHelmet).
//! - Painted polygons among the live entries of a list are compacted away once they are many.
//! - Default tiles of 16 pixels (FlightHelmet scans about two thirds of the entries of 32-pixel
//!   tiles).
//! - `P`'s plane and vertices are hoisted out of the pair loop.
//! - **Painting is deferred**: the sort only records the paint order; afterwards bands of rows are
//!   painted in parallel (rayon), each band painting the pieces that touch it *in paint order*, so
//!   every pixel sees the same writes in the same order whatever the thread count. A row of a piece
//!   is the exact run of covered centres found by stepping the integer edge functions, and only the
//!   piece's pixel box is visited; what a piece needs is copied, in paint order, when it is retired
//!   (one record instead of five scattered columns).

use std::collections::BinaryHeap;

use prism_core::raster::{SUBPIXEL_ONE, TriangleSetup};
use prism_core::{ScreenTriangles, VisibilityBuffer};
use rayon::prelude::*;

/// Options of the depth sort.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PainterConfig {
    /// Most splits before the fallback; `None`: `4·n + 1024` for `n` selected rows.
    pub split_budget: Option<u64>,
    /// Most work units (candidate scans, pair tests, painted pixel-box pixels / 64) before the
    /// fallback; `None`: `128·n + 2²²`.
    pub work_budget: Option<u64>,
    /// Depth distance within which a vertex counts as on a plane.
    pub plane_epsilon: f64,
    /// Side of the candidate tiles in pixels (clamped to `4..=FrameSize::MAX_SIDE`; default 16).
    /// Also the height of the bands painted in parallel (at least 8 rows).
    pub tile_size: u32,
}

impl Default for PainterConfig {
    fn default() -> Self {
        PainterConfig {
            split_budget: None,
            work_budget: None,
            plane_epsilon: 1e-7,
            tile_size: 16,
        }
    }
}

/// How often one of Newell's tests ran and how often it held.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TestCount {
    /// Times run.
    pub run: u64,
    /// Times it held.
    pub passed: u64,
}

impl TestCount {
    #[inline]
    fn record(&mut self, passed: bool) -> bool {
        self.run += 1;
        self.passed += u64::from(passed);
        passed
    }
}

/// What the depth sort did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PainterStats {
    /// Selected rows that cover some pixel centre (the initial polygons).
    pub triangles: usize,
    /// Test 1, depth extents disjoint (counted per scanned tile entry of another polygon, on the
    /// entry's `f32` bound, plus once per tile list ended by it).
    pub depth: TestCount,
    /// Test 2, x extents disjoint (per tile entry that overlaps `P` in depth).
    pub x: TestCount,
    /// Test 3, y extents disjoint (per tile entry that overlaps `P` in depth and x).
    pub y: TestCount,
    /// Test 4, `P` wholly behind `Q`'s plane.
    pub behind_plane: TestCount,
    /// Test 5, `Q` wholly in front of `P`'s plane.
    pub front_plane: TestCount,
    /// Test 6, projections disjoint.
    pub projection: TestCount,
    /// The swapped tests (may `Q` be painted before `P`?).
    pub swapped: TestCount,
    /// Polygons moved to the front of the list.
    pub swaps: u64,
    /// Splits made (plane splits plus bisections).
    pub splits: u64,
    /// Splits by another polygon's plane.
    pub plane_splits: u64,
    /// Splits by a screen line through a polygon's centroid (cycles without a straddling pair).
    pub bisections: u64,
    /// Cycles found (a marked polygon that would move again).
    pub cycles: u64,
    /// Pieces painted (polygons, split or not), including the fallback's.
    pub pieces_painted: u64,
    /// Pixels written.
    pub pixels_written: u64,
    /// Work units spent.
    pub work: u64,
    /// True when a budget ran out and the fallback painted the rest.
    pub budget_exhausted: bool,
    /// Pieces painted by the depth-tested fallback.
    pub fallback_pieces: u64,
}

impl PainterStats {
    /// The statistics as one JSON object.
    #[must_use]
    pub fn json(&self) -> String {
        let t = |name: &str, c: &TestCount| {
            format!("\"{name}_run\":{},\"{name}_passed\":{}", c.run, c.passed)
        };
        format!(
            "{{\"triangles\":{},{},{},{},{},{},{},{},\"swaps\":{},\"splits\":{},\"plane_splits\":{},\"bisections\":{},\"cycles\":{},\"pieces_painted\":{},\"pixels_written\":{},\"work\":{},\"budget_exhausted\":{},\"fallback_pieces\":{}}}",
            self.triangles,
            t("depth", &self.depth),
            t("x", &self.x),
            t("y", &self.y),
            t("behind_plane", &self.behind_plane),
            t("front_plane", &self.front_plane),
            t("projection", &self.projection),
            t("swapped", &self.swapped),
            self.swaps,
            self.splits,
            self.plane_splits,
            self.bisections,
            self.cycles,
            self.pieces_painted,
            self.pixels_written,
            self.work,
            u8::from(self.budget_exhausted),
            self.fallback_pieces
        )
    }
}

/// One painted polygon, in paint order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PaintedPiece {
    /// The original `ScreenTriangles` row (the id it wrote).
    pub row: u32,
    /// True when it is a piece of a split triangle.
    pub split: bool,
    /// True when the fallback painted it with a depth test.
    pub depth_tested: bool,
    /// Pixel centres it covered (whether or not the fallback's depth test let it write them).
    pub pixels: u64,
}

/// The paint order, for overlays.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PainterOutput {
    /// Painted pieces, first painted first.
    pub order: Vec<PaintedPiece>,
}

/// Renders the rows in `selection` of `tris` by depth sort into a new buffer.
#[must_use]
pub fn render(
    tris: &ScreenTriangles,
    selection: &[u32],
    config: &PainterConfig,
) -> (VisibilityBuffer, PainterStats) {
    let mut vis = VisibilityBuffer::new(tris.size);
    let stats = render_into(tris, selection, &mut vis, config);
    (vis, stats)
}

/// Renders the rows in `selection` of `tris` by depth sort into `vis` (cleared first).
///
/// # Panics
/// If a selected row is out of range.
pub fn render_into(
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
    config: &PainterConfig,
) -> PainterStats {
    let mut out = PainterOutput::default();
    render_ordered_into(tris, selection, vis, config, &mut out)
}

/// [`render_into`] that also records the paint order in `out` (cleared first).
///
/// # Panics
/// If a selected row is out of range.
pub fn render_ordered_into(
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
    config: &PainterConfig,
    out: &mut PainterOutput,
) -> PainterStats {
    vis.clear(tris.size);
    out.order.clear();
    let mut s = Sorter::new(tris, selection, config);
    s.run(vis, out);
    s.stats
}

/// `z = a·u + b·v + c`.
#[derive(Clone, Copy, Debug)]
struct Plane {
    a: f64,
    b: f64,
    c: f64,
}

impl Plane {
    #[inline]
    fn at(&self, u: f64, v: f64) -> f64 {
        self.a * u + self.b * v + self.c
    }
}

/// A piece's side of a split line: `a·u + b·v + c > 0` when `positive`, else its complement.
#[derive(Clone, Copy, Debug)]
struct HalfPlane {
    a: f64,
    b: f64,
    c: f64,
    positive: bool,
}

impl HalfPlane {
    #[inline]
    fn value(&self, u: f64, v: f64) -> f64 {
        self.a * u + self.b * v + self.c
    }

    #[inline]
    fn inside(&self, x: i32, y: i32) -> bool {
        (self.value(f64::from(x), f64::from(y)) > 0.0) == self.positive
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Side {
    Behind,
    Front,
    Coplanar,
    Straddle,
}

const MOVED: u8 = 1;
const DONE: u8 = 2;
const PIECE: u8 = 4;
const IN_FRONT: u8 = 8;

/// List key as one integer, larger first: farthest `zmax` first (its `f64` total order), then
/// higher row first, then older polygon (lower id) first.
fn key_of(zmax: f64, row: u32, id: u32) -> u128 {
    let bits = zmax.to_bits();
    let z = if bits >> 63 == 1 {
        !bits
    } else {
        bits | 1 << 63
    };
    (u128::from(z) << 64) | (u128::from(row) << 32) | u128::from(u32::MAX - id)
}

/// The polygon of a [`key_of`] key.
fn key_id(key: u128) -> u32 {
    u32::MAX - key as u32
}

/// What the paint pass needs of one painted polygon.
#[derive(Clone, Copy, Debug)]
struct PaintRecord {
    local: u32,
    row: u32,
    bbox: [i32; 4],
    hrange: (u32, u32),
}

/// One polygon in a tile's list (16 bytes), with what the candidate scan tests inline: no
/// scattered reads until a polygon overlaps `P` in depth and in both pixel extents.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// The farthest depth rounded up to `f32`: a conservative bound for test 1 that keeps the
    /// list order (rounding is monotone).
    zmax: f32,
    id: u32,
    /// The pixel box (within the frame, whose sides are at most `FrameSize::MAX_SIDE`).
    bbox: [i16; 4],
}

/// One tile's list of polygons (16-byte entries read in order by the candidate scan: tests 1–3
/// run on them without scattered reads).
#[derive(Clone, Debug, Default)]
struct TileList {
    e: Vec<Entry>,
}

impl TileList {
    fn len(&self) -> usize {
        self.e.len()
    }

    fn push(&mut self, e: Entry) {
        self.e.push(e);
    }

    /// Inserts `e` into the sorted part of the list from `cursor` on (farthest first, after
    /// entries of equal bound); entries before `cursor` are all painted.
    fn insert_sorted(&mut self, cursor: usize, e: Entry) {
        let at = cursor + self.e[cursor..].partition_point(|x| x.zmax >= e.zmax);
        self.e.insert(at, e);
    }

    /// Keeps the entries whose polygon `keep` accepts, in order.
    fn retain(&mut self, keep: impl Fn(u32) -> bool) {
        self.e.retain(|e| keep(e.id));
    }

    /// Tests 2 and 3 of the (at most 32) entries `start..end` against `P`'s pixel box `pb`
    /// without branches, and the rule that takes a polygon only in the first tile it shares with
    /// `P` (`first`: the least box corner of a polygon first met in this tile, 0 in `P`'s first
    /// tile column or row). Returns the mask of entries that pass (`P` itself included, in its
    /// first tile), and the counts of entries disjoint in x and of those overlapping in x but
    /// disjoint in y.
    #[inline]
    fn scan(&self, start: usize, end: usize, pb: [i16; 4], first: [i16; 2]) -> (u32, [u64; 2]) {
        debug_assert!(end - start <= 32);
        let (mut mask, mut xd, mut yd) = (0u32, 0u32, 0u32);
        for (i, e) in self.e[start..end].iter().enumerate() {
            let [x0, y0, x1, y1] = e.bbox;
            let x_apart = (pb[2] <= x0) | (x1 <= pb[0]);
            let y_apart = (pb[3] <= y0) | (y1 <= pb[1]);
            xd += u32::from(x_apart);
            yd += u32::from(!x_apart & y_apart);
            let hit = !x_apart & !y_apart & (x0 >= first[0]) & (y0 >= first[1]);
            mask |= u32::from(hit) << i;
        }
        (mask, [u64::from(xd), u64::from(yd)])
    }
}

/// `z` rounded up to an `f32` (`f32::MAX` or infinity for huge values, NaN stays NaN).
fn f32_up(z: f64) -> f32 {
    let f = z as f32;
    if f64::from(f) >= z || !f.is_finite() {
        f
    } else if f == 0.0 {
        f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f32::from_bits(f.to_bits() - 1)
    }
}

enum Action {
    Paint,
    Move(u32),
    Split {
        p: u32,
        q: u32,
        cycle: bool,
        side_p: Side,
        side_q: Side,
    },
}

/// The polygon table (structure of arrays) and the list.
struct Sorter<'a> {
    tris: &'a ScreenTriangles,
    eps: f64,
    split_budget: u64,
    work_budget: u64,
    // Per local row (index into `setups`).
    setups: Vec<TriangleSetup>,
    planes: Vec<Plane>,
    rows: Vec<u32>,
    // Per polygon.
    local: Vec<u32>,
    state: Vec<u8>,
    zmin: Vec<f64>,
    zmax: Vec<f64>,
    bbox: Vec<[i32; 4]>,
    vrange: Vec<(u32, u32)>,
    hrange: Vec<(u32, u32)>,
    verts: Vec<[f64; 3]>,
    halves: Vec<HalfPlane>,
    // Tiles.
    tile: i32,
    tiles_x: i32,
    tiles_y: i32,
    tile_main: Vec<TileList>,
    tile_cursor: Vec<usize>,
    // List: the front stack, the initial polygons sorted (consumed from `cursor`) and a heap of
    // the split pieces.
    front: Vec<u32>,
    order: Vec<u128>,
    cursor: usize,
    heap: BinaryHeap<u128>,
    cands: Vec<u32>,
    scratch: Vec<[f64; 3]>,
    painted: Vec<u32>,
    /// What painting needs of each painted polygon, in paint order (read in order by the paint
    /// pass instead of from five scattered columns).
    records: Vec<PaintRecord>,
    stats: PainterStats,
}

fn to_uv(p: glam::IVec2) -> (f64, f64) {
    let one = f64::from(SUBPIXEL_ONE);
    (f64::from(p.x) / one - 0.5, f64::from(p.y) / one - 0.5)
}

impl<'a> Sorter<'a> {
    fn new(tris: &'a ScreenTriangles, selection: &[u32], config: &PainterConfig) -> Self {
        let n = selection.len() as u64;
        let tile = config.tile_size.clamp(4, prism_core::FrameSize::MAX_SIDE) as i32;
        let (w, h) = (tris.size.width() as i32, tris.size.height() as i32);
        let tiles_x = (w + tile - 1) / tile;
        let tiles_y = (h + tile - 1) / tile;
        let ntiles = (tiles_x * tiles_y) as usize;
        let mut s = Sorter {
            tris,
            eps: if config.plane_epsilon.is_finite() {
                config.plane_epsilon.abs()
            } else {
                0.0
            },
            split_budget: config.split_budget.unwrap_or(4 * n + 1024),
            work_budget: config.work_budget.unwrap_or(128 * n + (1 << 22)),
            setups: Vec::with_capacity(selection.len()),
            planes: Vec::with_capacity(selection.len()),
            rows: Vec::with_capacity(selection.len()),
            local: Vec::new(),
            state: Vec::new(),
            zmin: Vec::new(),
            zmax: Vec::new(),
            bbox: Vec::new(),
            vrange: Vec::new(),
            hrange: Vec::new(),
            verts: Vec::new(),
            halves: Vec::new(),
            tile,
            tiles_x,
            tiles_y,
            tile_main: vec![TileList::default(); ntiles],
            tile_cursor: vec![0; ntiles],
            front: Vec::new(),
            order: Vec::new(),
            cursor: 0,
            heap: BinaryHeap::new(),
            cands: Vec::new(),
            scratch: Vec::new(),
            painted: Vec::new(),
            records: Vec::new(),
            stats: PainterStats::default(),
        };
        for &row in selection {
            let Some(setup) = TriangleSetup::new(tris, row as usize) else {
                continue;
            };
            if setup.bbox.is_empty() {
                continue;
            }
            let xy = tris.xy[row as usize];
            let z = tris.z[row as usize].map(f64::from);
            let p = [0, 1, 2].map(|k| {
                let (u, v) = to_uv(xy[k]);
                [u, v, z[k]]
            });
            // The plane through the three vertices; the uv products are exact (multiples of 1/256).
            let (e1, e2) = (sub(p[1], p[0]), sub(p[2], p[0]));
            let nz = e1[0] * e2[1] - e1[1] * e2[0];
            let nx = e1[1] * e2[2] - e1[2] * e2[1];
            let ny = e1[2] * e2[0] - e1[0] * e2[2];
            let a = -nx / nz;
            let b = -ny / nz;
            let plane = Plane {
                a,
                b,
                c: p[0][2] - a * p[0][0] - b * p[0][1],
            };
            let local = s.setups.len() as u32;
            s.setups.push(setup);
            s.planes.push(plane);
            s.rows.push(row);
            let b = setup.bbox;
            let id = s.push_polygon(local, &p, (0, 0), [b.x0, b.y0, b.x1, b.y1], 0);
            debug_assert_eq!(id, local);
        }
        s.stats.triangles = s.setups.len();
        // Initial list and tiles in list order, so every tile's main list is sorted farthest first.
        let mut order: Vec<u128> = (0..s.local.len() as u32).map(|id| s.key(id)).collect();
        order.sort_unstable_by(|a, b| b.cmp(a));
        for &k in &order {
            let e = s.entry(key_id(k));
            s.for_tiles(e.id, |list, _| list.push(e));
        }
        s.order = order;
        s
    }

    fn key(&self, id: u32) -> u128 {
        key_of(self.zmax[id as usize], self.row_of(id), id)
    }

    fn entry(&self, id: u32) -> Entry {
        Entry {
            zmax: f32_up(self.zmax[id as usize]),
            bbox: self.bbox[id as usize].map(|v| v.clamp(0, i32::from(i16::MAX)) as i16),
            id,
        }
    }

    fn row_of(&self, id: u32) -> u32 {
        self.rows[self.local[id as usize] as usize]
    }

    /// Appends a polygon; its z range comes from its vertices, its pixel box is given.
    fn push_polygon(
        &mut self,
        local: u32,
        poly: &[[f64; 3]],
        hrange: (u32, u32),
        bbox: [i32; 4],
        flags: u8,
    ) -> u32 {
        let id = self.local.len() as u32;
        let vstart = self.verts.len() as u32;
        self.verts.extend_from_slice(poly);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in poly {
            lo = lo.min(p[2]);
            hi = hi.max(p[2]);
        }
        self.local.push(local);
        self.state.push(flags);
        self.zmin.push(lo);
        self.zmax.push(hi);
        self.bbox.push(bbox);
        self.vrange.push((vstart, poly.len() as u32));
        self.hrange.push(hrange);
        id
    }

    fn tile_range(&self, id: u32) -> [i32; 4] {
        let [x0, y0, x1, y1] = self.bbox[id as usize];
        let t = self.tile;
        [
            (x0 / t).clamp(0, self.tiles_x - 1),
            (y0 / t).clamp(0, self.tiles_y - 1),
            ((x1 - 1) / t).clamp(0, self.tiles_x - 1),
            ((y1 - 1) / t).clamp(0, self.tiles_y - 1),
        ]
    }

    /// Calls `f` with the list and cursor of every tile `id`'s pixel box meets.
    fn for_tiles(&mut self, id: u32, mut f: impl FnMut(&mut TileList, usize)) {
        let [tx0, ty0, tx1, ty1] = self.tile_range(id);
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                let t = (ty * self.tiles_x + tx) as usize;
                f(&mut self.tile_main[t], self.tile_cursor[t]);
            }
        }
    }

    fn verts_of(&self, id: u32) -> &[[f64; 3]] {
        let (s, n) = self.vrange[id as usize];
        &self.verts[s as usize..(s + n) as usize]
    }

    /// Sorts, then paints.
    fn run(&mut self, vis: &mut VisibilityBuffer, out: &mut PainterOutput) {
        self.sort();
        self.paint_all(vis, out);
    }

    /// Newell's loop: fills `painted` in paint order.
    fn sort(&mut self) {
        loop {
            if self.stats.work > self.work_budget || self.stats.splits >= self.split_budget {
                if self.head().is_some() {
                    self.stats.budget_exhausted = true;
                    self.fallback();
                }
                return;
            }
            let Some(p) = self.head() else { return };
            self.collect(p);
            let action = self.decide(p);
            match action {
                Action::Paint => {
                    self.front.pop();
                    self.paint(p);
                }
                Action::Move(q) => {
                    self.stats.swaps += 1;
                    let st = &mut self.state[q as usize];
                    *st |= MOVED;
                    if *st & IN_FRONT != 0
                        && let Some(i) = self.front.iter().rposition(|&f| f == q)
                    {
                        self.front.remove(i);
                    }
                    self.state[q as usize] |= IN_FRONT;
                    self.front.push(q);
                }
                Action::Split {
                    p,
                    q,
                    cycle,
                    side_p,
                    side_q,
                } => {
                    if cycle {
                        self.stats.cycles += 1;
                    }
                    // side_p: P relative to Q's plane; side_q: Q relative to P's plane.
                    if cycle && side_q == Side::Straddle {
                        self.split_by_plane(q, p);
                    } else if side_p == Side::Straddle {
                        self.split_by_plane(p, q);
                    } else if side_q == Side::Straddle {
                        self.split_by_plane(q, p);
                    } else {
                        let area = |id: u32| {
                            let [x0, y0, x1, y1] = self.bbox[id as usize];
                            i64::from(x1 - x0) * i64::from(y1 - y0)
                        };
                        let victim = if area(q) > area(p) { q } else { p };
                        self.bisect(victim);
                    }
                }
            }
        }
    }

    /// The head of the list (kept on top of the front stack), or `None` when the list is empty.
    fn head(&mut self) -> Option<u32> {
        if let Some(&p) = self.front.last() {
            return Some(p);
        }
        loop {
            let sorted = self.order.get(self.cursor).copied();
            let id = match (sorted, self.heap.peek().copied()) {
                (None, None) => return None,
                (Some(a), Some(b)) if b > a => {
                    self.heap.pop();
                    key_id(b)
                }
                (Some(a), _) => {
                    self.cursor += 1;
                    key_id(a)
                }
                (None, Some(b)) => {
                    self.heap.pop();
                    key_id(b)
                }
            };
            let st = &mut self.state[id as usize];
            if *st & (DONE | IN_FRONT) == 0 {
                *st |= IN_FRONT;
                self.front.push(id);
                return Some(id);
            }
        }
    }

    /// Candidates `Q` for `P`: remaining polygons of other rows in `P`'s tiles whose farthest point
    /// is not nearer than `P`'s nearest (test 1 fails) and whose pixel box meets `P`'s in x and y
    /// (tests 2 and 3 fail), in tile order and list order. Tests 1–3 run here on the inline tile
    /// entries (counted per tile entry); a polygon listed in several of `P`'s tiles is taken only
    /// in the first tile the two share, so no polygon is taken twice and no stamps are needed.
    fn collect(&mut self, p: u32) {
        self.cands.clear();
        let pz = self.zmin[p as usize];
        let prow = self.row_of(p);
        let pb = self.bbox[p as usize].map(|v| v.clamp(0, i32::from(i16::MAX)) as i16);
        let [tx0, ty0, tx1, ty1] = self.tile_range(p);
        let tile = self.tile;
        let state = &self.state;
        let cands = &mut self.cands;
        let (zmax, rows, local) = (&self.zmax, &self.rows, &self.local);
        // An entry that passed the inline tests: a candidate unless done (false), nearer than `P`
        // by its exact `zmax`, or of `P`'s row (pieces of one triangle never overlap).
        let mut take = |q: u32| {
            if q == p {
                return true;
            }
            let qi = q as usize;
            if state[qi] & DONE != 0 {
                return false;
            }
            if zmax[qi] >= pz && rows[local[qi] as usize] != prow {
                cands.push(q);
            }
            true
        };
        // Counts over the scanned entries other than `P`: `other` overlap `P` in depth (by the
        // entry's bound), `xd` of them are disjoint in x, `yd` overlap in x but not in y;
        // `breaks`: lists ended by test 1.
        let (mut other, mut xd, mut yd, mut breaks, mut work) = (0u64, 0, 0, 0, 0);
        let mut own = 0u64;
        for ty in ty0..=ty1 {
            let fy = if ty == ty0 { 0 } else { (ty * tile) as i16 };
            for tx in tx0..=tx1 {
                let first = [if tx == tx0 { 0 } else { (tx * tile) as i16 }, fy];
                // `P` itself is in each of its tiles' lists (not counted as another entry).
                own += 1;
                let t = (ty * self.tiles_x + tx) as usize;
                let main = &mut self.tile_main[t];
                let mut c = self.tile_cursor[t];
                while c < main.len() && state[main.e[c].id as usize] & DONE != 0 {
                    c += 1;
                }
                // The sorted list ends (for `P`) at the first entry nearer than `P`'s nearest point:
                // test 1 holds for it and every later entry.
                let end = c + main.e[c..].partition_point(|e| f64::from(e.zmax) >= pz);
                breaks += u64::from(end < main.len());
                work += (end - c) as u64 + 1;
                other += (end - c) as u64;
                let mut dead = 0usize;
                // Thirty-two entries at a time: the tests as a bit mask, then the few that pass,
                // in order.
                for start in (c..end).step_by(32) {
                    let (mut mask, counts) = main.scan(start, end.min(start + 32), pb, first);
                    xd += counts[0];
                    yd += counts[1];
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        if !take(main.e[start + i].id) {
                            dead += 1;
                        }
                    }
                }
                if dead > 32 && dead * 4 > end - c {
                    // Many painted polygons among the live ones: drop them (order is kept).
                    main.retain(|q| state[q as usize] & DONE == 0);
                    c = 0;
                }
                self.tile_cursor[t] = c;
            }
        }
        self.stats.work += work;
        let other = other.saturating_sub(own);
        for (total, run, passed) in [
            (&mut self.stats.depth, other + breaks, breaks),
            (&mut self.stats.x, other, xd),
            (&mut self.stats.y, other - xd, yd),
        ] {
            total.run += run;
            total.passed += passed;
        }
    }

    fn decide(&mut self, p: u32) -> Action {
        let prow = self.row_of(p);
        let pplane = self.planes[self.local[p as usize] as usize];
        let pverts = self.verts_of(p);
        let eps = self.eps;
        let mut st = self.stats;
        let mut action = Action::Paint;
        for &q in &self.cands {
            st.work += 1;
            let qi = q as usize;
            let qlocal = self.local[qi] as usize;
            let qrow = self.rows[qlocal];
            let side_p = side(pverts, &self.planes[qlocal], eps);
            let coplanar_p = side_p == Side::Coplanar;
            if st
                .behind_plane
                .record(side_p == Side::Behind || (coplanar_p && prow > qrow))
            {
                continue;
            }
            let side_q = side(self.verts_of(q), &pplane, eps);
            let coplanar_q = side_q == Side::Coplanar;
            if st
                .front_plane
                .record(side_q == Side::Front || (coplanar_q && prow > qrow))
            {
                continue;
            }
            if st.projection.record(!self.overlap(p, q)) {
                continue;
            }
            let swapped = side_q == Side::Behind
                || (coplanar_q && qrow > prow)
                || side_p == Side::Front
                || (coplanar_p && qrow > prow);
            st.swapped.record(swapped);
            action = if swapped {
                if self.state[qi] & MOVED != 0 {
                    Action::Split {
                        p,
                        q,
                        cycle: true,
                        side_p,
                        side_q,
                    }
                } else {
                    Action::Move(q)
                }
            } else {
                Action::Split {
                    p,
                    q,
                    cycle: false,
                    side_p,
                    side_q,
                }
            };
            break;
        }
        self.stats = st;
        action
    }

    /// Test 6 negated: may the projections of `p` and `q` share a pixel centre?
    fn overlap(&self, p: u32, q: u32) -> bool {
        let (lp, lq) = (
            self.local[p as usize] as usize,
            self.local[q as usize] as usize,
        );
        let a = self.tris.xy[self.rows[lp] as usize];
        let b = self.tris.xy[self.rows[lq] as usize];
        if !triangles_overlap(a, b) {
            return false;
        }
        let pieces = (self.state[p as usize] | self.state[q as usize]) & PIECE != 0;
        !(pieces && polygons_separated(self.verts_of(p), self.verts_of(q)))
    }

    /// Splits `victim` by `by`'s plane along the line where their depth planes meet.
    fn split_by_plane(&mut self, victim: u32, by: u32) {
        let pv = self.planes[self.local[victim as usize] as usize];
        let pb = self.planes[self.local[by as usize] as usize];
        let line = HalfPlane {
            a: pv.a - pb.a,
            b: pv.b - pb.b,
            c: pv.c - pb.c,
            positive: true,
        };
        self.stats.plane_splits += 1;
        self.split(victim, line);
    }

    /// Splits `victim` in two by a screen line through its centroid across its longer extent.
    fn bisect(&mut self, victim: u32) {
        let vs = self.verts_of(victim);
        let n = vs.len() as f64;
        let (mut cu, mut cv) = (0.0, 0.0);
        let (mut u0, mut u1, mut v0, mut v1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for v in vs {
            cu += v[0] / n;
            cv += v[1] / n;
            u0 = u0.min(v[0]);
            u1 = u1.max(v[0]);
            v0 = v0.min(v[1]);
            v1 = v1.max(v[1]);
        }
        let line = if u1 - u0 >= v1 - v0 {
            HalfPlane {
                a: 1.0,
                b: 0.0,
                c: -cu,
                positive: true,
            }
        } else {
            HalfPlane {
                a: 0.0,
                b: 1.0,
                c: -cv,
                positive: true,
            }
        };
        self.stats.bisections += 1;
        self.split(victim, line);
    }

    fn split(&mut self, victim: u32, line: HalfPlane) {
        self.stats.splits += 1;
        let vi = victim as usize;
        let local = self.local[vi];
        let plane = self.planes[local as usize];
        let obox = self.bbox[vi];
        let (hs, hn) = self.hrange[vi];
        // Retire the victim.
        self.state[vi] |= DONE;
        if self.state[vi] & IN_FRONT != 0
            && let Some(i) = self.front.iter().rposition(|&f| f == victim)
        {
            self.front.remove(i);
        }
        for positive in [true, false] {
            let half = HalfPlane { positive, ..line };
            let mut piece = std::mem::take(&mut self.scratch);
            clip(self.verts_of(victim), &half, &plane, &mut piece);
            if piece.len() < 3 {
                // Degenerate in f64: keep the parent's polygon as a conservative bound.
                piece.clear();
                piece.extend_from_slice(self.verts_of(victim));
            }
            let bbox = pixel_box(&piece, obox);
            if bbox[2] > bbox[0] && bbox[3] > bbox[1] {
                let hstart = self.halves.len() as u32;
                self.halves
                    .extend_from_within(hs as usize..(hs + hn) as usize);
                self.halves.push(half);
                let id = self.push_polygon(local, &piece, (hstart, hn + 1), bbox, PIECE);
                let e = self.entry(id);
                self.for_tiles(id, |list, cursor| list.insert_sorted(cursor, e));
                self.heap.push(self.key(id));
            }
            self.scratch = piece;
        }
    }

    /// Retires `id` as painted next (its pixels are painted after the sort, [`Self::paint_all`]).
    fn paint(&mut self, id: u32) {
        let i = id as usize;
        self.state[i] |= DONE;
        self.painted.push(id);
        let local = self.local[i];
        self.records.push(PaintRecord {
            local,
            row: self.rows[local as usize],
            bbox: self.bbox[i],
            hrange: self.hrange[i],
        });
        let [x0, y0, x1, y1] = self.bbox[i];
        self.stats.work += (i64::from(x1 - x0) * i64::from(y1 - y0)) as u64 / 64 + 1;
        self.stats.pieces_painted += 1;
    }

    /// Paints everything left, in list order, with a depth test.
    fn fallback(&mut self) {
        while let Some(p) = self.head() {
            self.front.pop();
            self.paint(p);
            self.stats.fallback_pieces += 1;
        }
    }

    /// Paints the pieces in paint order, the last `fallback_pieces` with a depth test. Bands of
    /// rows are painted in parallel, each with the pieces that touch it in paint order, so every
    /// pixel sees the same writes in the same order as a serial pass (any thread count).
    fn paint_all(&mut self, vis: &mut VisibilityBuffer, out: &mut PainterOutput) {
        let width = vis.width() as usize;
        let band = (self.tile.max(1) as usize).max(8);
        let height = vis.height() as usize;
        let bands = height.div_ceil(band).max(1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bands];
        for (k, rec) in self.records.iter().enumerate() {
            let [_, y0, _, y1] = rec.bbox;
            let (b0, b1) = (y0.max(0) as usize / band, (y1.max(1) as usize - 1) / band);
            for list in &mut lists[b0.min(bands - 1)..=b1.min(bands - 1)] {
                list.push(k as u32);
            }
        }
        let tested_from = self.painted.len() - self.stats.fallback_pieces as usize;
        let s = &*self;
        // Per band: (piece index, pixels covered, pixels written) of each piece it painted.
        let counts: Vec<Vec<(u32, u64, u64)>> = vis
            .id
            .par_chunks_mut(band * width)
            .zip(vis.depth.par_chunks_mut(band * width))
            .zip(lists.par_iter())
            .enumerate()
            .map(|(b, ((ids, depths), list))| {
                let top = (b * band) as i32;
                list.iter()
                    .map(|&k| {
                        let (c, w) = s.paint_piece(
                            &s.records[k as usize],
                            k as usize >= tested_from,
                            top,
                            ids,
                            depths,
                            width,
                        );
                        (k, c, w)
                    })
                    .collect()
            })
            .collect();
        let mut covered = vec![0u64; self.painted.len()];
        for (k, c, w) in counts.into_iter().flatten() {
            covered[k as usize] += c;
            self.stats.pixels_written += w;
        }
        out.order.reserve(self.painted.len());
        for (k, &id) in self.painted.iter().enumerate() {
            let i = id as usize;
            out.order.push(PaintedPiece {
                row: self.rows[self.local[i] as usize],
                split: self.state[i] & PIECE != 0,
                depth_tested: k >= tested_from,
                pixels: covered[k],
            });
        }
    }

    /// Paints the pixels of piece `rec` in the band of rows starting at `top` (`ids`, `depths`: the
    /// band's rows of the buffer); returns the pixel centres covered and written.
    fn paint_piece(
        &self,
        rec: &PaintRecord,
        depth_test: bool,
        top: i32,
        ids: &mut [u32],
        depths: &mut [f32],
        width: usize,
    ) -> (u64, u64) {
        let setup = &self.setups[rec.local as usize];
        let row = rec.row;
        let rows_in_band = (ids.len() / width.max(1)) as i32;
        let [x0, y0, x1, y1] = rec.bbox;
        let (y0, y1) = (y0.max(top), y1.min(top + rows_in_band));
        let (hs, hn) = rec.hrange;
        let halves = &self.halves[hs as usize..(hs + hn) as usize];
        let (mut covered, mut written) = (0u64, 0u64);
        for y in y0..y1 {
            let (xs, xe) = span(setup, y, x0, x1);
            let line = (y - top) as usize * width;
            for x in xs..xe {
                if halves.iter().all(|h| h.inside(x, y)) {
                    covered += 1;
                    let k = line + x as usize;
                    let d = setup.depth_at(x, y);
                    // Without the depth test a fragment still has to beat the cleared buffer:
                    // one beyond the far plane (a covered centre whose plane, moved by the
                    // snapping, passes 1.0 there) or with a NaN depth stays background, as in
                    // the z-buffer.
                    let (cur_depth, cur_id) = if depth_test {
                        (depths[k], ids[k])
                    } else {
                        (VisibilityBuffer::FAR, VisibilityBuffer::NONE)
                    };
                    if VisibilityBuffer::closer(d, row, cur_depth, cur_id) {
                        ids[k] = row;
                        depths[k] = d;
                        written += 1;
                    }
                }
            }
        }
        (covered, written)
    }
}

/// The pixels `[xs, xe)` of row `y` within `[x0, x1)` whose centres `setup` covers (a row of a
/// triangle is one run), found by stepping the exact integer edge functions across the row; empty
/// as `xs ≥ xe`.
#[inline]
fn span(setup: &TriangleSetup, y: i32, x0: i32, x1: i32) -> (i32, i32) {
    let [e0, e1, e2] = &setup.edge;
    let mut w = [e0.eval(x0, y), e1.eval(x0, y), e2.eval(x0, y)];
    let inside = |w: &[i64; 3]| (w[0] >= e0.bias) & (w[1] >= e1.bias) & (w[2] >= e2.bias);
    let mut x = x0;
    while x < x1 && !inside(&w) {
        w = [w[0] + e0.a, w[1] + e1.a, w[2] + e2.a];
        x += 1;
    }
    let xs = x;
    while x < x1 && inside(&w) {
        w = [w[0] + e0.a, w[1] + e1.a, w[2] + e2.a];
        x += 1;
    }
    (xs, x)
}

/// Side of a polygon's vertices relative to a depth plane.
fn side(verts: &[[f64; 3]], plane: &Plane, eps: f64) -> Side {
    let (mut front, mut behind) = (false, false);
    for v in verts {
        let d = v[2] - plane.at(v[0], v[1]);
        front |= d < -eps;
        behind |= d > eps;
    }
    match (front, behind) {
        (true, true) => Side::Straddle,
        (true, false) => Side::Front,
        (false, true) => Side::Behind,
        (false, false) => Side::Coplanar,
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Clips a convex polygon to the closed side of `half` (`≥ 0` when positive, `≤ 0` otherwise);
/// new vertices lie on the line, with depth from `plane`.
fn clip(poly: &[[f64; 3]], half: &HalfPlane, plane: &Plane, out: &mut Vec<[f64; 3]>) {
    out.clear();
    let n = poly.len();
    let s = if half.positive { 1.0 } else { -1.0 };
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let da = s * half.value(a[0], a[1]);
        let db = s * half.value(b[0], b[1]);
        if da >= 0.0 {
            out.push(a);
        }
        if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
            let t = da / (da - db);
            let u = a[0] + (b[0] - a[0]) * t;
            let v = a[1] + (b[1] - a[1]) * t;
            out.push([u, v, plane.at(u, v)]);
        }
    }
}

/// The pixels whose centres may lie in `poly` (with a small margin), within `parent`.
fn pixel_box(poly: &[[f64; 3]], parent: [i32; 4]) -> [i32; 4] {
    const MARGIN: f64 = 1e-6;
    let (mut u0, mut u1, mut v0, mut v1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in poly {
        u0 = u0.min(p[0]);
        u1 = u1.max(p[0]);
        v0 = v0.min(p[1]);
        v1 = v1.max(p[1]);
    }
    if !(u0.is_finite() && u1.is_finite() && v0.is_finite() && v1.is_finite()) {
        return parent;
    }
    let lo = |m: f64, p: i32| ((m - MARGIN).ceil().max(f64::from(i32::MIN / 2)) as i32).max(p);
    let hi =
        |m: f64, p: i32| (((m + MARGIN).floor().min(f64::from(i32::MAX / 2)) as i32) + 1).min(p);
    [
        lo(u0, parent[0]),
        lo(v0, parent[1]),
        hi(u1, parent[2]),
        hi(v1, parent[3]),
    ]
}

/// Whether the interiors of two snapped triangles overlap: separating-axis test on their six edge
/// lines, exact in `i64`, touching counts as separated.
#[must_use]
fn triangles_overlap(a: [glam::IVec2; 3], b: [glam::IVec2; 3]) -> bool {
    use prism_core::raster::orient2d;
    let separates = |t: &[glam::IVec2; 3], o: &[glam::IVec2; 3]| {
        let s = orient2d(t[0], t[1], t[2]).signum();
        (0..3).any(|i| {
            let (p, q) = (t[i], t[(i + 1) % 3]);
            o.iter().all(|&w| orient2d(p, q, w) * s <= 0)
        })
    };
    !(separates(&a, &b) || separates(&b, &a))
}

/// Whether two convex polygons are separated by a gap of at least 1e-7 pixels along one of their
/// edge normals (conservative: `false` when in doubt).
///
/// An axis separates when the far side of one polygon's projection on it lies at least the gap
/// before the near side of the other's, both measured: an edge's line is not taken to support its
/// own polygon. For a true edge the two are the same, but split pieces can carry near-duplicate
/// vertices (a clip line passing within rounding of a vertex), and the direction of an edge of
/// such a pair, some 1e-15 pixels long, is rounding noise: its line may cut through the polygon,
/// and it once "separated" two pieces that shared pixels, so depth sort painted the farther one
/// on top (a strip of pixels against the z-buffer, found by the `render` fuzz target).
fn polygons_separated(a: &[[f64; 3]], b: &[[f64; 3]]) -> bool {
    const GAP: f64 = 1e-7;
    if a.iter()
        .chain(b)
        .any(|w| !(w[0].is_finite() && w[1].is_finite()))
    {
        return false;
    }
    let separates = |t: &[[f64; 3]], o: &[[f64; 3]]| {
        let n = t.len();
        let mut area = 0.0;
        for i in 0..n {
            let (p, q) = (t[i], t[(i + 1) % n]);
            area += p[0] * q[1] - q[0] * p[1];
        }
        if area == 0.0 || !area.is_finite() {
            return false;
        }
        let s = area.signum();
        (0..n).any(|i| {
            let (p, q) = (t[i], t[(i + 1) % n]);
            let (ex, ey) = (q[0] - p[0], q[1] - p[1]);
            let len = (ex * ex + ey * ey).sqrt();
            if len == 0.0 {
                return false;
            }
            // Signed distance from the edge's line times `len`, positive on `t`'s inner side.
            let at = |w: &[f64; 3]| (ex * (w[1] - p[1]) - ey * (w[0] - p[0])) * s;
            let near = t.iter().map(at).fold(f64::INFINITY, f64::min);
            let far = o.iter().map(at).fold(f64::NEG_INFINITY, f64::max);
            far < near - GAP * len
        })
    };
    separates(a, b) || separates(b, a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{IVec2, Vec3};
    use prism_core::{FrameSize, TriangleId};

    /// The row runs of `span` are exactly the covered pixel centres, also for triangles that reach
    /// outside the frame, slivers and edges on pixel centres.
    #[test]
    fn span_is_exactly_the_covered_run() {
        let mut rng = prism_core::procedural::Rng::new(17);
        let size = FrameSize::new(40, 30).unwrap();
        for i in 0..2000 {
            // Every other triangle on the half-pixel grid: edges through pixel centres.
            let snap = |v: f32| {
                let v = (v * 256.0).round() as i32;
                if i % 2 == 0 {
                    v
                } else {
                    v.div_euclid(128) * 128
                }
            };
            let xy = [0; 3]
                .map(|_| IVec2::new(snap(rng.range(-10.0, 50.0)), snap(rng.range(-10.0, 40.0))));
            let Some(setup) = TriangleSetup::from_vertices(xy, [0.5; 3], [1.0; 3], size) else {
                continue;
            };
            let b = setup.bbox;
            for y in b.y0..b.y1 {
                let (xs, xe) = span(&setup, y, b.x0, b.x1);
                for x in b.x0..b.x1 {
                    assert_eq!(setup.covers(x, y), x >= xs && x < xe, "{xy:?} ({x}, {y})");
                }
            }
        }
    }

    /// Every covered pixel centre of every row is claimed by exactly one painted piece of that row
    /// (checked pixel by pixel, not by counts).
    #[test]
    fn pieces_partition_each_triangle_exactly() {
        let mut rng = prism_core::procedural::Rng::new(5);
        let mut t = ScreenTriangles {
            size: FrameSize::new(48, 48).unwrap(),
            ..ScreenTriangles::default()
        };
        for i in 0..300 {
            let xy = [0; 3].map(|_| {
                IVec2::new(
                    (rng.range(-8.0, 56.0) * 256.0) as i32,
                    (rng.range(-8.0, 56.0) * 256.0) as i32,
                )
            });
            if prism_core::raster::orient2d(xy[0], xy[1], xy[2]) == 0 {
                continue;
            }
            t.source.push(TriangleId(i));
            t.xy.push(xy);
            t.z.push([0; 3].map(|_| rng.range(0.05, 0.95)));
            t.inv_w.push([1.0; 3]);
            t.bary.push([Vec3::X, Vec3::Y, Vec3::Z]);
        }
        let selection: Vec<u32> = (0..t.len() as u32).collect();
        let mut s = Sorter::new(
            &t,
            &selection,
            &PainterConfig {
                split_budget: Some(5000),
                work_budget: Some(u64::MAX),
                ..PainterConfig::default()
            },
        );
        let mut vis = VisibilityBuffer::new(t.size);
        let mut out = PainterOutput::default();
        s.run(&mut vis, &mut out);
        assert!(s.stats.splits > 50, "{}", s.stats.json());
        let mut claims = vec![0u32; t.len() * t.size.pixels()];
        for &id in &s.painted {
            let local = s.local[id as usize] as usize;
            let row = s.rows[local] as usize;
            let (hs, hn) = s.hrange[id as usize];
            let halves = &s.halves[hs as usize..(hs + hn) as usize];
            for y in 0..48 {
                for x in 0..48 {
                    if s.setups[local].covers(x, y) && halves.iter().all(|h| h.inside(x, y)) {
                        claims[row * t.size.pixels() + (y * 48 + x) as usize] += 1;
                    }
                }
            }
        }
        for row in 0..t.len() {
            let Some(setup) = TriangleSetup::new(&t, row) else {
                continue;
            };
            for y in 0..48 {
                for x in 0..48 {
                    let c = claims[row * t.size.pixels() + (y * 48 + x) as usize];
                    assert_eq!(
                        c,
                        u32::from(setup.covers(x, y)),
                        "row {row} pixel ({x}, {y})"
                    );
                }
            }
        }
    }

    /// Two split pieces from the `render` fuzz target's scene that share pixels, one with a pair
    /// of near-duplicate vertices: the edge between them, 1e-15 pixels long, must not count as a
    /// separating axis (it did, and depth sort painted the farther piece over the nearer one).
    #[test]
    fn a_rounding_noise_edge_separates_nothing() {
        let thin = [
            [42.828125, -0.19921875, 0.0],
            [-0.48828125, 18.1328125, 0.5547628998756409],
            [-0.48828124999999906, 18.1328125, 0.5547628998756409],
            [38.9212754467624, -0.5390787242763854, 0.04390710977053203],
        ];
        let other = [
            [22.30681790885349, 7.4385436686697854, 0.28289470707240527],
            [29.58984375, 15.52734375, 0.24239641427993774],
            [44.5625, 2.15625, 0.0],
            [36.119548287237244, 0.8301593721573275, 0.08965520327969817],
        ];
        // Pixel centre (30, 4) lies in both.
        assert!(!polygons_separated(&thin, &other));
        assert!(!polygons_separated(&other, &thin));
        // True separations still count: the thin piece moved away, and squares 1e-6 pixels
        // apart (touching ones are not separated).
        let moved = |d: f64| thin.map(|[u, v, z]| [u + d, v + 2.0 * d, z]);
        assert!(polygons_separated(&moved(-30.0), &other));
        let square = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let beside = square.map(|[u, v, z]| [u + 1.0 + 1e-6, v, z]);
        let touching = square.map(|[u, v, z]| [u + 1.0, v, z]);
        assert!(polygons_separated(&square, &beside));
        assert!(!polygons_separated(&square, &touching));
        let nan = [[f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
        assert!(!polygons_separated(&nan, &beside));
    }
}
