//! Warnock's area subdivision: the viewport is a quadtree of windows; each window is decided when
//! its picture is simple, otherwise split in four, down to pixel-level windows.
//!
//! # Classification
//! Every candidate triangle is set up once, with the z-buffer's compact setup
//! ([`crate::zbuffer::bin::setup_tri`]: the exact arithmetic of
//! [`TriangleSetup`](prism_core::raster::TriangleSetup), its integer edge functions divided by
//! the sub-pixel scale with the fill rule folded in, so a centre is covered when all three are
//! `≥ 0`), and classified against a window *exactly* with those edges. An edge function is linear
//! in the pixel coordinates, so its minimum and maximum over the window's pixel centres are at the
//! four corner centres:
//! - **outside** — some edge's maximum over the corners of (window ∩ triangle bbox) is negative,
//!   or the bboxes are disjoint: no pixel centre of the window is covered;
//! - **surrounding** — every edge's minimum over the window corners is `≥ 0`: every pixel centre
//!   of the window is covered;
//! - **contained** — the triangle's bbox lies within the window (counted on its own for the stats);
//! - **intersecting** — the rest. Contained and intersecting are treated alike by the decisions.
//!
//! A triangle whose bbox has at most `TINY_BOX` (8) pixels, none of whose centres it covers, is
//! no candidate anywhere (it could never win a pixel): it is dropped at setup.
//!
//! # Depth bounds, exactly
//! [`DepthPlane::at`](prism_core::raster::DepthPlane::at) computes
//! `(z0 + dzdx·(x − x0)) + dzdy·(y − y0)` in `f32`. Every operation there is monotonic in its
//! operands (rounding to nearest is monotonic), so for a fixed row the computed depth is monotonic
//! in `x` and for a fixed column monotonic in `y`: its maximum and minimum over a window's pixels
//! are attained at corner pixels, *bit for bit*. A surrounding polygon's maximum depth over a window
//! is therefore the maximum of four `depth_at` calls, and another candidate's minimum is at least
//! the minimum of four calls over (window ∩ its bbox); over its whole bbox, that minimum is the
//! triangle's depth bound `zlo`, which orders the pixel-level scan and bounds the BVH's subtrees.
//! With these bounds:
//! - a surrounding polygon `S` *hides* a candidate `C` over a window when
//!   `max_S < min_C` (strictly; touching bounds decide nothing and the window is split), so `C` is
//!   dropped for the whole subtree;
//! - when one surrounding polygon remains → fill the window with it ("surround fill" if it was
//!   alone, "in-front fill" if it hid others);
//! - nothing remains → background; exactly one non-surrounding candidate remains → rasterise it
//!   clipped to the window ("single");
//! - otherwise a window of at most [`WarnockConfig::pixel_window`] pixels (2048 by default) is a
//!   *pixel-level* window ([`Decision::Pixel`]): Warnock's one-pixel rule is applied to each of
//!   its pixels — the nearest candidate at the pixel centre with [`VisibilityBuffer::closer`]
//!   against the cleared background, exactly as the z-buffer does. Here the candidates are
//!   scanned once, nearest depth bound first, each drawn into a cleared tile of the window with
//!   the z-buffer's own lane kernels (those of [`crate::zbuffer::raster`]), and the
//!   scan ends when the next bound lies behind every pixel already resolved (such a candidate
//!   cannot be the nearest anywhere; `pixel_skipped` counts them). A "single" window is drawn
//!   the same way;
//! - larger windows are split.
//!
//! ## Why a pixel window gives the classic picture
//! With `pixel_window = 1` the descent is the classic one, down to single pixels. A larger
//! pixel window changes nothing in the output: take a pixel `p` of a pixel window `W` with
//! survivors `L(W)`. Descending from `W` to `p` classically would only ever drop candidates that
//! are *outside* a window containing `p` (they cover no centre of it, so not `p`'s) or *hidden*
//! there, i.e. strictly behind a surrounding polygon `S` at every pixel of it, `p` included — and
//! `S` itself is never dropped on the way (it surrounds every sub-window, and its maximum depth
//! there can only fall). So `p`'s one-pixel window keeps every candidate that covers `p` and could
//! be nearest there, and every decision it can reach — background, single, fill, the one-pixel
//! rule — writes the nearest candidate covering `p`'s centre (by `closer`, against the
//! background). Taking that nearest over `L(W)` directly is the same minimum over a superset
//! whose extra members lose at `p` strictly or do not cover it: the same id and depth, for each
//! pixel, without the up to 85 windows per 8×8 block (each classifying its parent's survivors
//! again) that the descent visits. The tests check `pixel_window` 1, 64, 256, 512, 1024, 2048 and 4096 give
//! identical buffers.
//!
//! Every written depth is `depth_at(x, y)` (the expression of
//! [`DepthPlane::at`](prism_core::raster::DepthPlane::at)) and every written pixel passes the same
//! `closer(depth, row, 1.0, NONE)` test that a cleared z-buffer applies, so the result equals the
//! z-buffer's bit for bit — ids and depths — not only up to the 1e-5 near-tie allowance.
//!
//! # Candidates: BVH or list
//! [`Candidates::List`] is the classic algorithm: a window's candidates are its parent's survivors,
//! all classified, since the children need the whole list.
//!
//! [`Candidates::Bvh`] builds a BVH per frame with obvhs over *groups* of `GROUP` (16)
//! consecutive selected rows: each group's screen-space box (x, y the pixel bboxes, z the depth
//! ranges, united) is one obvhs primitive, so the build handles a sixteenth of the triangles
//! (rows that follow each other in a mesh are mostly neighbours on screen, so a group's box is
//! not much larger than a leaf of sixteen triangles would be). Not every file lists its
//! triangles so: a sample of groups is checked first (`coherent`), and a selection in no spatial
//! order (the Stanford bunny's scan: its groups of four had boxes 460 times their triangles',
//! and the queries visited 12 times the nodes FlightHelmet's do) is reordered along a Morton
//! curve of the rows' box centres before the setup (`spatial_order`, a two-pass counting sort;
//! 2.4× faster on the bunny at 1080p). The picture does not depend on the order of the rows,
//! only the work does. obvhs runs with its cheapest settings (`fastest_build`: PLOC with the
//! minimum search radius, no reinsertion, no collapse; its buffers are kept between frames, see
//! `BUILDER`), on one thread while the triangles are set up on the others, in selection order.
//! The tree is laid out depth first in 16-byte nodes (a leaf is one group: contiguous prims),
//! each holding an `i16` rect refitted from the set-up bboxes and the smallest depth bound below
//! it. Its advantage is that a window need not look at everything:
//! - *phase A*: only a triangle whose bbox contains the window can surround it, and then every
//!   ancestor's box contains the window too, so walking the few nodes that contain the window
//!   finds every surrounding triangle and the exact nearest surrounding depth first;
//! - *phase B*: the nodes overlapping the window are walked nearer child first (a node is tested
//!   before it is pushed), subtrees whose
//!   smallest depth bound lies behind the nearest surrounding polygon (the window's or the
//!   parent's) are skipped whole, and — in windows larger than both `BVH_FULL_PIXELS` (1024)
//!   and the pixel window, which will be split whatever else they hold — the walk stops at the
//!   second survivor. Profiling
//!   showed the list variant's time going into classifying every candidate at every level; this
//!   early stop removes most of that work from the upper levels;
//! - a window hands its children its *frontier*: the first node on each explored path no larger
//!   than the window (or a leaf) plus the nodes left unexplored, so a child's query does not walk
//!   the upper tree again; after a complete query (windows up to `BVH_FULL_PIXELS`, or few
//!   survivors) the children filter the survivors as lists instead, since a frontier's leaves
//!   would bring back triangles already known to be outside.
//!
//! Both variants produce the same picture and the same windows; they differ in the work done
//! (and in how fills split between "surround" and "in front", which depends on what the source
//! still offers a window).
//!
//! # Parallelism and bounds
//! Triangle setup runs on rayon, alongside the obvhs build (`rayon::join`; the build itself is
//! sequential: over a sixteenth of the rows it is a few per cent of a frame's work and hidden
//! behind the setup, so obvhs's `parallel` feature, which below 100k primitives parallelises
//! only its sort, is left off). Windows with more than [`WarnockConfig::task_pixels`] pixels
//! are processed sequentially from the viewport down; smaller windows become tasks that rayon
//! runs, each writing straight into its own row segments of the frame (tasks are disjoint; the
//! segments are split off the frame's rows). The frame is cleared beforehand in a few long
//! parallel fills (clearing each final window's rows instead, in fills of a window's width, cost
//! about 1.1× the whole pass); a background window then writes nothing, a fill its window, and a
//! pixel-level or single window its tile (or the single triangle's box within it). The quadtree
//! and every decision are the same for any thread count, so the result is bit-identical.
//! Recursion depth is bounded by `log2` of the viewport side (≤ 15 levels
//! for the largest frame); each window does work linear in its candidate count.

use std::cell::RefCell;
use std::ops::Range;

use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::PlocBuilder;
use rayon::prelude::*;

use prism_core::raster::{PixelRect, SUBPIXEL_BITS};
use prism_core::{ScreenTriangles, VisibilityBuffer};

use crate::zbuffer::BlockWidth;
use crate::zbuffer::bin::{self, Setup, SetupSink, Tri};
use crate::zbuffer::raster::{self, Band};

/// The most quadtree levels the statistics distinguish (a 16384-pixel side needs 15).
pub const MAX_LEVELS: usize = 16;

/// Where a window's candidate triangles come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Candidates {
    /// An overlap query of the window against a screen-space BVH (built with obvhs per frame).
    #[default]
    Bvh,
    /// The parent window's surviving candidates (the classic algorithm).
    List,
}

/// Options for [`render_into`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WarnockConfig {
    /// Candidate source: BVH query or the parent's list.
    pub candidates: Candidates,
    /// Collect every final window and its decision in [`WarnockStats::windows`] (for overlays).
    pub record_windows: bool,
    /// Run the small windows with rayon (the result is the same either way).
    pub parallel: bool,
    /// Windows of at most this many pixels become parallel tasks; larger ones are split
    /// sequentially. Any value gives the same picture; the default is 16384.
    pub task_pixels: u32,
    /// Pixel-level windows: a window of at most this many pixels that still has two or more
    /// candidates is resolved pixel by pixel ([`Decision::Pixel`]) instead of being split
    /// further. 1 is the classic descent to single pixels; any value gives the same picture
    /// (see the module docs), larger ones visit fewer windows. 0 counts as 1. The default,
    /// 2048, was measured fastest against 512 and 4096 on FlightHelmet, spheres and sphere
    /// clouds at 1920 × 1080 (with `task_pixels` 16384: 1.1–1.3× faster than 512 and 4096).
    pub pixel_window: u32,
}

impl Default for WarnockConfig {
    fn default() -> Self {
        WarnockConfig {
            candidates: Candidates::Bvh,
            record_windows: false,
            parallel: true,
            task_pixels: 16_384,
            pixel_window: 2048,
        }
    }
}

impl WarnockConfig {
    /// The classic list variant with default options.
    #[must_use]
    pub fn list() -> Self {
        WarnockConfig {
            candidates: Candidates::List,
            ..Self::default()
        }
    }
}

/// How a final (not subdivided) window was decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Decision {
    /// No candidate: left at background.
    Background,
    /// One intersecting or contained triangle, rasterised clipped to the window.
    Single,
    /// One surrounding triangle and nothing else: filled.
    SurroundFill,
    /// A surrounding triangle in front of every other candidate: filled with it.
    InFrontFill,
    /// A pixel-level window (at most [`WarnockConfig::pixel_window`] pixels, two or more
    /// survivors): at each pixel, the nearest candidate at the pixel centre.
    Pixel,
}

/// A final window, for an overlay.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FinalWindow {
    /// The window's pixels.
    pub rect: PixelRect,
    /// How it was decided.
    pub decision: Decision,
}

/// What Warnock's algorithm did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct WarnockStats {
    /// Candidate triangles: selected rows that may cover a pixel centre (with area, a box on
    /// the frame, and a covered centre if the box has at most 8 pixels).
    pub triangles: u64,
    /// Windows visited per quadtree level (level 0 = the viewport).
    pub windows_per_level: [u64; MAX_LEVELS],
    /// Classifications: surrounding.
    pub surrounding: u64,
    /// Classifications: intersecting.
    pub intersecting: u64,
    /// Classifications: contained (bbox within the window).
    pub contained: u64,
    /// Classifications: outside / disjoint.
    pub outside: u64,
    /// Candidates dropped because a surrounding triangle hides them over the window.
    pub hidden: u64,
    /// Decisions: background.
    pub background: u64,
    /// Decisions: a single triangle rasterised within the window.
    pub single: u64,
    /// Decisions: filled with the only (surrounding) triangle.
    pub surround_fill: u64,
    /// Decisions: filled with a surrounding triangle in front of all others.
    pub in_front_fill: u64,
    /// Decisions: pixel-level windows resolved by depth at each pixel centre.
    pub pixel: u64,
    /// Windows subdivided.
    pub subdivided: u64,
    /// Depth evaluations in pixel-level windows.
    pub pixel_depth_tests: u64,
    /// Candidates of pixel-level windows skipped because they lie behind every pixel already
    /// resolved there (counted per strip of at most 65536 pixels, which a window of up to
    /// that many pixels is as a whole).
    pub pixel_skipped: u64,
    /// BVH nodes in the tree (0 for the list variant).
    pub bvh_nodes: u64,
    /// BVH nodes visited by window queries.
    pub bvh_nodes_visited: u64,
    /// BVH nodes skipped because a surrounding triangle hides them.
    pub bvh_nodes_hidden: u64,
    /// Final windows, when [`WarnockConfig::record_windows`] is set (not part of [`json`](Self::json)).
    pub windows: Vec<FinalWindow>,
}

impl WarnockStats {
    fn add(&mut self, o: &WarnockStats) {
        self.triangles += o.triangles;
        for (a, b) in self.windows_per_level.iter_mut().zip(o.windows_per_level) {
            *a += b;
        }
        self.surrounding += o.surrounding;
        self.intersecting += o.intersecting;
        self.contained += o.contained;
        self.outside += o.outside;
        self.hidden += o.hidden;
        self.background += o.background;
        self.single += o.single;
        self.surround_fill += o.surround_fill;
        self.in_front_fill += o.in_front_fill;
        self.pixel += o.pixel;
        self.subdivided += o.subdivided;
        self.pixel_depth_tests += o.pixel_depth_tests;
        self.pixel_skipped += o.pixel_skipped;
        self.bvh_nodes += o.bvh_nodes;
        self.bvh_nodes_visited += o.bvh_nodes_visited;
        self.bvh_nodes_hidden += o.bvh_nodes_hidden;
        self.windows.extend_from_slice(&o.windows);
    }

    /// Total windows visited.
    #[must_use]
    pub fn windows_visited(&self) -> u64 {
        self.windows_per_level.iter().sum()
    }

    /// The statistics as one JSON object (numbers and arrays only).
    #[must_use]
    pub fn json(&self) -> String {
        let levels = self
            .windows_per_level
            .iter()
            .rposition(|&n| n > 0)
            .map_or(0, |i| i + 1);
        let per_level: Vec<String> = self.windows_per_level[..levels]
            .iter()
            .map(u64::to_string)
            .collect();
        format!(
            concat!(
                "{{\"triangles\":{},\"windows\":{},\"windows_per_level\":[{}],",
                "\"classified\":{{\"surrounding\":{},\"intersecting\":{},\"contained\":{},\"outside\":{}}},",
                "\"hidden\":{},",
                "\"decisions\":{{\"background\":{},\"single\":{},\"surround_fill\":{},\"in_front_fill\":{},",
                "\"pixel\":{},\"subdivided\":{}}},",
                "\"pixel_depth_tests\":{},\"pixel_skipped\":{},\"bvh_nodes\":{},\"bvh_nodes_visited\":{},\"bvh_nodes_hidden\":{}}}"
            ),
            self.triangles,
            self.windows_visited(),
            per_level.join(","),
            self.surrounding,
            self.intersecting,
            self.contained,
            self.outside,
            self.hidden,
            self.background,
            self.single,
            self.surround_fill,
            self.in_front_fill,
            self.pixel,
            self.subdivided,
            self.pixel_depth_tests,
            self.pixel_skipped,
            self.bvh_nodes,
            self.bvh_nodes_visited,
            self.bvh_nodes_hidden,
        )
    }
}

/// Renders the rows in `selection` of `tris` into a new buffer.
///
/// # Panics
/// If a selected row is out of range.
#[must_use]
pub fn render(
    tris: &ScreenTriangles,
    selection: &[u32],
    config: &WarnockConfig,
) -> (VisibilityBuffer, WarnockStats) {
    let mut vis = VisibilityBuffer::new(tris.size);
    let stats = render_into(tris, selection, &mut vis, config);
    (vis, stats)
}

/// The classic list variant: [`render_into`] with [`Candidates::List`] whatever `config` says.
///
/// # Panics
/// If a selected row is out of range.
pub fn render_list_into(
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
    config: &WarnockConfig,
) -> WarnockStats {
    render_into(
        tris,
        selection,
        vis,
        &WarnockConfig {
            candidates: Candidates::List,
            ..*config
        },
    )
}

/// Renders the rows in `selection` of `tris` into `vis` (cleared first) by area subdivision.
///
/// # Panics
/// If a selected row is out of range.
pub fn render_into(
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
    config: &WarnockConfig,
) -> WarnockStats {
    // The whole frame is cleared up front in a few long fills (in parallel), so no window
    // clears its own pixels: final windows are disjoint, and each writes only what it decides.
    let size = tris.size;
    if vis.size() != size || vis.id.len() != size.pixels() || vis.depth.len() != size.pixels() {
        vis.clear(size);
    } else if config.parallel {
        const CLEAR: usize = 1 << 16;
        rayon::join(
            || {
                vis.depth
                    .par_chunks_mut(CLEAR)
                    .for_each(VisibilityBuffer::clear_depth);
            },
            || {
                vis.id
                    .par_chunks_mut(CLEAR)
                    .for_each(|i| i.fill(VisibilityBuffer::NONE));
            },
        );
    } else {
        VisibilityBuffer::clear_depth(&mut vis.depth);
        vis.id.fill(VisibilityBuffer::NONE);
    }
    let tables = TABLES.with_borrow_mut(std::mem::take);
    let mut spatial = ORDER.with_borrow_mut(std::mem::take);
    let (tables, bvh) = match config.candidates {
        Candidates::Bvh => {
            // The BVH groups consecutive rows: when the selection order is not spatially
            // coherent, the rows are reordered along a Morton curve first (the picture does
            // not depend on the order of the rows, only the work does).
            let selection = if coherent(tris, selection) {
                selection
            } else {
                spatial_order(tris, selection, &mut spatial);
                &spatial.rows[..]
            };
            // obvhs builds over groups of `GROUP` consecutive selected rows (their screen-space
            // boxes, united); the triangles are set up in selection order meanwhile, and each
            // obvhs leaf (one group) becomes a flat leaf over its contiguous rows.
            let build = || {
                let groups = selection.chunks(GROUP);
                let aabb = |rows: &[u32]| group_aabb(tris, rows);
                let aabbs: Vec<Aabb> = if config.parallel {
                    selection
                        .par_chunks(GROUP)
                        .with_min_len(1024)
                        .map(aabb)
                        .collect()
                } else {
                    groups.map(aabb).collect()
                };
                BUILDER.with_borrow_mut(|(builder, bvh2)| {
                    builder.build_with_bvh(
                        bvh2,
                        BVH_BUILD.ploc_search_distance,
                        &aabbs,
                        (0..aabbs.len() as u32).collect(),
                        BVH_BUILD.sort_precision,
                        BVH_BUILD.search_depth_threshold,
                    );
                    let nodes = flatten(bvh2);
                    if bvh2.nodes.len() > 2 * BUILDER_KEEP {
                        // Do not hold on to a very large frame's buffers.
                        *builder = PlocBuilder::new();
                        *bvh2 = Bvh2::default();
                    }
                    nodes
                })
            };
            let setup = || {
                let mut t = tables;
                t.fill(tris, selection, config.parallel);
                t.pad(GROUP);
                t
            };
            let (tables, mut nodes) = if config.parallel {
                rayon::join(setup, build)
            } else {
                (setup(), build())
            };
            refit(&mut nodes, &tables.boxes, &tables.zlo, config.parallel);
            (tables, Some(nodes))
        }
        Candidates::List => {
            let mut t = tables;
            t.fill(tris, selection, config.parallel);
            (t, None)
        }
    };
    let (prims, boxes) = (&tables.prims[..], &tables.boxes[..]);
    let ctx = Ctx {
        tris,
        prims,
        boxes,
        zlo: &tables.zlo,
        bvh: bvh.as_deref(),
        config,
    };
    let frame = PixelRect::frame(tris.size);
    let mut stats = WarnockStats {
        triangles: boxes.iter().filter(|b| !b.is_empty()).count() as u64,
        ..WarnockStats::default()
    };
    stats.bvh_nodes = bvh.as_ref().map_or(0, |b| b.len() as u64);

    let root_start = match &bvh {
        Some(b) if !b.is_empty() => Start::Bvh(vec![0]),
        Some(_) => Start::Bvh(Vec::new()),
        None => Start::List(
            (0..prims.len() as u32)
                .filter(|&p| !boxes[p as usize].is_empty())
                .map(|prim| Entry {
                    prim,
                    surround: false,
                })
                .collect(),
        ),
    };
    let width = size.width() as usize;
    let mut tasks = Vec::new();
    let root = Task {
        rect: frame,
        level: 0,
        start: root_start,
        cull: f32::INFINITY,
    };
    if pixels(&frame) <= u64::from(config.task_pixels) {
        tasks.push(root);
    } else {
        // Phase 1: the large windows, sequentially, straight into the frame.
        let (mut worker, from) = Worker::new(&ctx, root.start);
        let mut canvas = Canvas {
            rect: frame,
            rows: frame_rows(vis, width).collect(),
        };
        worker.window(&mut canvas, frame, 0, from, f32::INFINITY, Some(&mut tasks));
        stats.add(&worker.stats);
    }

    // Phase 2: the small windows, in parallel, each straight into its own rows of the frame (the
    // tasks are disjoint; each gets its row segments, split off the frame's rows left to right).
    let mut segments: Vec<Vec<Row<'_>>> = tasks
        .iter()
        .map(|t| Vec::with_capacity(t.rect.height() as usize))
        .collect();
    let mut order: Vec<(i32, i32, usize)> = tasks
        .iter()
        .enumerate()
        .flat_map(|(k, t)| (t.rect.y0..t.rect.y1).map(move |y| (y, t.rect.x0, k)))
        .collect();
    order.sort_unstable();
    let mut next = order.iter().peekable();
    for (y, (mut id, mut depth)) in frame_rows(vis, width).enumerate() {
        let mut at = 0;
        while let Some(&(_, x0, k)) = next.next_if(|e| e.0 == y as i32) {
            let (x0, x1) = (x0 as usize, tasks[k].rect.x1 as usize);
            let (seg_id, rest_id) = std::mem::take(&mut id)[x0 - at..].split_at_mut(x1 - x0);
            let (seg_depth, rest_depth) =
                std::mem::take(&mut depth)[x0 - at..].split_at_mut(x1 - x0);
            (id, depth, at) = (rest_id, rest_depth, x1);
            segments[k].push((seg_id, seg_depth));
        }
    }
    let run = |(task, rows): (Task, Vec<Row<'_>>)| -> WarnockStats {
        let (mut worker, from) = Worker::new(&ctx, task.start);
        let mut canvas = Canvas {
            rect: task.rect,
            rows,
        };
        worker.window(&mut canvas, task.rect, task.level, from, task.cull, None);
        worker.stats
    };
    let outs: Vec<WarnockStats> = if config.parallel {
        // One rayon job per task: the tasks' costs differ by 100× and the costly ones lie
        // together (where the model is), so rayon's default split into runs of tasks left one
        // thread idle for the last ones (the tasks' time summed to 1.45–1.63× the phase's wall
        // time on 2 threads; one job each, 1.75–1.85×).
        tasks
            .into_par_iter()
            .zip(segments)
            .with_max_len(1)
            .map(run)
            .collect()
    } else {
        tasks.into_iter().zip(segments).map(run).collect()
    };
    // The statistics, added up in task order.
    for out in &outs {
        stats.add(out);
    }
    if tables.prims.capacity() <= BUILDER_KEEP {
        TABLES.with_borrow_mut(|t| *t = tables);
        ORDER.with_borrow_mut(|o| *o = spatial);
    }
    stats
}

/// The bits of `v` mapped to a `u32` whose order is [`f32::total_cmp`]'s.
#[inline]
fn ordered_bits(v: f32) -> u32 {
    let b = v.to_bits();
    if b >> 31 == 1 { !b } else { b | 0x8000_0000 }
}

/// The inverse of [`ordered_bits`].
#[inline]
fn from_ordered_bits(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & 0x7fff_ffff } else { !k })
}

/// [`PixelRect::intersect`], inlined into the classification loop.
#[inline(always)]
fn intersect(a: &PixelRect, b: &PixelRect) -> PixelRect {
    PixelRect {
        x0: a.x0.max(b.x0),
        y0: a.y0.max(b.y0),
        x1: a.x1.min(b.x1),
        y1: a.y1.min(b.y1),
    }
}

fn pixels(r: &PixelRect) -> u64 {
    r.width() as u64 * r.height() as u64
}

/// A selected triangle ready for classification: the z-buffer's compact setup of it
/// ([`bin::setup_tri`]) — the shared setup's exact edge functions divided by the sub-pixel scale
/// with the fill rule folded in (a centre is covered when all three are `≥ 0`), in `i32` relative
/// to the box origin, the depth plane with the bits of [`DepthPlane::at`], the box and the row:
/// the record itself, so a pixel-level window draws a list of prims in one call of the
/// z-buffer's kernels ([`raster::draw_tris`]). `wide` is [`Tri::NONE`] when the `i32` edges are
/// exact over the box; otherwise it is 0 and the exact `i64` edges are recomputed from the
/// row when needed ([`Prim::edges`]): such triangles are few (wider than
/// [`bin::SPAN_MIN_WIDTH`] pixels, or huge), so 64 bytes a triangle stay in cache where the
/// shared setup's 160 would not. Its lower depth bound ([`Prim::bound`]) is kept in a table of
/// its own ([`Ctx::zlo`]).
///
/// [`DepthPlane::at`]: prism_core::raster::DepthPlane::at
type Prim = Tri;

/// The exact scaled edges of a triangle over pixel coordinates relative to an origin: edge `i` at
/// `(x, y)` is `c[i] + a[i]·(x − ox) + b[i]·(y − oy)`, and the centre is covered when all three
/// are `≥ 0`.
#[derive(Clone, Copy, Debug)]
struct Edges {
    a: [i64; 3],
    b: [i64; 3],
    c: [i64; 3],
    ox: i32,
    oy: i32,
}

impl Prim {
    /// Sets up row `row`: `None` for zero area (no triangle), a dead entry when it covers no
    /// pixel centre (its box misses the frame, or is a box of at most [`TINY_BOX`] pixels none of
    /// whose centres it covers — such a triangle could never win a pixel: dropping it changes no
    /// picture, only which windows need splitting).
    fn new(tris: &ScreenTriangles, row: u32) -> Option<Prim> {
        let r = row as usize;
        let tri = match bin::setup_tri::<TINY_BOX>(tris.xy[r], tris.z[r], tris.size, row) {
            Setup::ZeroArea => return None,
            Setup::Empty => return Some(Prim::dead(row)),
            Setup::Tri(tri, wide) => Tri {
                wide: if wide.is_some() { 0 } else { Tri::NONE },
                ..tri
            },
        };
        Some(tri)
    }

    /// A lower bound on `depth_at(x, y)` at every pixel centre the triangle covers: the
    /// smallest of the computed depths at the four corner pixels of its box, which is the exact
    /// minimum over the box (see the module docs on monotonicity); `-∞` if the plane gives NaN,
    /// `+∞` for a dead entry (an empty box).
    #[inline(always)]
    fn bound(&self) -> f32 {
        let b = self.bbox();
        if b.is_empty() {
            return f32::INFINITY;
        }
        corner_depths(self, &b).map_or(f32::NEG_INFINITY, min4)
    }

    /// An entry for a row that covers no pixel centre: empty box, outside every window.
    fn dead(row: u32) -> Prim {
        Tri {
            a: [0; 3],
            b: [0; 3],
            c: [-1; 3],
            rect: [0; 4],
            z0: 1.0,
            dzdx: 0.0,
            dzdy: 0.0,
            row,
            wide: Tri::NONE,
        }
    }

    /// The exact scaled edges: the `i32` ones relative to the box origin, or the `i64` ones of
    /// a wide triangle recomputed from its row (relative to the frame origin).
    #[inline]
    fn edges(&self, tris: &ScreenTriangles) -> Edges {
        if self.wide == Tri::NONE {
            Edges {
                a: self.a.map(i64::from),
                b: self.b.map(i64::from),
                c: self.c.map(i64::from),
                ox: i32::from(self.rect[0]),
                oy: i32::from(self.rect[1]),
            }
        } else {
            let w = bin::wide_edges(tris.xy[self.row as usize]);
            Edges {
                a: w.a,
                b: w.b,
                c: w.c,
                ox: 0,
                oy: 0,
            }
        }
    }

    /// Exact class against window `w` (non-empty). Inlined into its callers (the compiler kept
    /// it a call: Warnock's samples per sample of the frame's fixed work went from 1.70 to 1.67,
    /// one-thread FlightHelmet frames, 8 runs each).
    #[inline(always)]
    fn classify(&self, w: &PixelRect, tris: &ScreenTriangles) -> Class {
        let b = self.bbox();
        let r = intersect(&b, w);
        if r.is_empty() {
            return Class::Outside;
        }
        let e = self.edges(tris);
        let (ox, oy) = (e.ox, e.oy);
        let mut surround = true;
        for i in 0..3 {
            let (a, bb, c) = (e.a[i], e.b[i], e.c[i]);
            // Max over the corners of window ∩ bbox: if negative, no covered centre.
            let (ax0, ax1) = (a * i64::from(r.x0 - ox), a * i64::from(r.x1 - 1 - ox));
            let (by0, by1) = (bb * i64::from(r.y0 - oy), bb * i64::from(r.y1 - 1 - oy));
            if c + ax0.max(ax1) + by0.max(by1) < 0 {
                return Class::Outside;
            }
            if surround {
                let (wx0, wx1) = (a * i64::from(w.x0 - ox), a * i64::from(w.x1 - 1 - ox));
                let (wy0, wy1) = (bb * i64::from(w.y0 - oy), bb * i64::from(w.y1 - 1 - oy));
                if c + wx0.min(wx1) + wy0.min(wy1) < 0 {
                    surround = false;
                }
            }
        }
        if surround {
            Class::Surrounding
        } else if b.x0 >= w.x0 && b.y0 >= w.y0 && b.x1 <= w.x1 && b.y1 <= w.y1 {
            Class::Contained
        } else {
            Class::Intersecting
        }
    }

    /// The exact maximum of `depth_at` over the window's pixels (see the module docs); `+∞` if
    /// the plane gives NaN.
    #[inline]
    fn max_depth(&self, w: &PixelRect) -> f32 {
        corner_depths(self, w).map_or(f32::INFINITY, |c| c[0].max(c[1]).max(c[2]).max(c[3]))
    }

    /// A lower bound of `depth_at` over the pixels of `w` the triangle covers (`zlo` is its
    /// [`bound`](Self::bound)).
    #[inline]
    fn min_depth(&self, w: &PixelRect, zlo: f32) -> f32 {
        let r = intersect(&self.bbox(), w);
        if r.is_empty() {
            return f32::INFINITY;
        }
        corner_depths(self, &r).map_or(zlo, |c| min4(c).max(zlo))
    }
}

/// The computed depths at the four corner pixels of `r` (not empty): their minimum and maximum
/// are the extremes of `depth_at` over `r`, bit for bit (see the module docs); `None` if one of
/// them is NaN.
#[inline]
fn corner_depths(t: &Tri, r: &PixelRect) -> Option<[f32; 4]> {
    let c = [
        t.depth_at(r.x0, r.y0),
        t.depth_at(r.x1 - 1, r.y0),
        t.depth_at(r.x0, r.y1 - 1),
        t.depth_at(r.x1 - 1, r.y1 - 1),
    ];
    (!c.iter().any(|v| v.is_nan())).then_some(c)
}

#[inline]
fn min4(c: [f32; 4]) -> f32 {
    c[0].min(c[1]).min(c[2]).min(c[3])
}

/// The most pixels of the tile a window is resolved in ([`Worker::resolve_pixels`]): larger
/// windows (only with a large [`WarnockConfig::pixel_window`]) and single triangles' boxes are
/// resolved in strips of whole rows, each with its own scan.
const TILE_PIXELS: usize = 1 << 16;

/// Bboxes of at most this many pixels are tested pixel by pixel for coverage
/// ([`Prim::new`]).
const TINY_BOX: i32 = 8;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    Outside,
    Surrounding,
    Contained,
    Intersecting,
}

/// The obvhs build settings: `fastest_build` — PLOC with the minimum search radius, no
/// reinsertion, one primitive (group of [`GROUP`] rows) per leaf and no collapse. The windows'
/// queries are 2D overlaps whose cost is dominated by the triangles they classify, which barely
/// depends on the tree's quality (see the example `warnock_timing`), so the cheapest build wins.
const BVH_BUILD: BvhBuildParams = BvhBuildParams::fastest_build();

/// Frames up to this many triangles (or groups) leave their buffers in [`BUILDER`],
/// [`TABLES`] and [`ORDER`] for the next one.
const BUILDER_KEEP: usize = 1 << 18;

thread_local! {
    /// The per-triangle tables, kept between frames on each thread (up to [`BUILDER_KEEP`]
    /// triangles): fresh allocations this large are new pages the kernel faults in and clears.
    static TABLES: RefCell<Tables> = RefCell::new(Tables::default());
    /// obvhs's PLOC builder and tree, kept between frames on each thread (up to
    /// [`BUILDER_KEEP`] groups, about 250 bytes each): allocated afresh every frame, their
    /// buffers are new pages the kernel faults in and clears, which profiling showed costing
    /// about as much as the build itself. Only the buffers are reused; every build starts over.
    static BUILDER: RefCell<(PlocBuilder, Bvh2)> =
        RefCell::new((PlocBuilder::new(), Bvh2::default()));
}

/// A group's screen-space box for the obvhs build: x and y span the pixel bbox of its rows'
/// vertices (whole pixels, the same rounding as
/// [`TriangleSetup`](prism_core::raster::TriangleSetup), unclamped), z their depth range.
/// Every extent is made positive (obvhs normalises each axis by the scene's extent, which must
/// not be zero) and non-finite values are replaced, so the build never sees NaN. The box only
/// shapes the tree: the flat nodes are refitted from the set-up triangles ([`flatten`],
/// [`refit`]). The rows' sub-pixel boxes and depth ranges are united first and rounded once
/// (rounding each row's box and uniting the `Aabb`s took 1.68 % of a one-thread FlightHelmet
/// frame's samples, this 1.51 %).
fn group_aabb(tris: &ScreenTriangles, rows: &[u32]) -> Aabb {
    let (mut lo, mut hi) = (glam::IVec2::MAX, glam::IVec2::MIN);
    let (mut z0, mut z1) = (f32::INFINITY, f32::NEG_INFINITY);
    for &row in rows {
        let (l, h) = subpixel_box(tris, row);
        (lo, hi) = (lo.min(l), hi.max(h));
        // (`min` and `max` pass over a NaN; a group of NaN depths is caught below.)
        let (a, b) = tris.depth_range(row as usize);
        (z0, z1) = (z0.min(a), z1.max(b));
    }
    let one = 1i64 << SUBPIXEL_BITS;
    let first = |m: i32| (i64::from(m) - one / 2 + one - 1).div_euclid(one) as f32;
    let last = |m: i32| ((i64::from(m) - one / 2).div_euclid(one) + 1) as f32;
    let (x0, y0) = (first(lo.x), first(lo.y));
    let (x1, y1) = (last(hi.x).max(x0 + 1.0), last(hi.y).max(y0 + 1.0));
    // (Depths far beyond [0, 1] — hand-made tables; the geometry stage clamps — would make the
    // padded top or the scene's extent overflow.)
    const HUGE: f32 = 1e30;
    let (z0, z1) = if z0.abs() <= HUGE && z1.abs() <= HUGE {
        (z0, z1)
    } else {
        (0.0, 1.0)
    };
    Aabb::new(
        Vec3A::new(x0, y0, z0),
        Vec3A::new(x1, y1, z1.max(z0) + (1.0 + z1.abs()) * 2f32.powi(-12)),
    )
}

/// The flat traversal layout of an obvhs tree built over the groups of [`GROUP`] consecutive
/// selected rows: a leaf holds one group ([`Node::rows`] of the selection, hence of the prims),
/// an inner node's two children follow each other, after it. The nodes are laid out depth first
/// (a subtree is contiguous, so a query walks memory mostly forwards: measured ~5% faster than
/// obvhs's own PLOC order); a leaf of several groups (reinsertion, collapse) becomes a small
/// subtree. The rects and depth bounds are filled in by [`refit`]. Returns no nodes for an
/// empty tree.
fn flatten(bvh: &Bvh2) -> Vec<Node> {
    if bvh.nodes.is_empty() || bvh.primitive_indices.is_empty() {
        return Vec::new();
    }
    let leaf = Node::leaf;
    // (work, flat node): an obvhs node, or a run of primitive indices of an obvhs leaf.
    enum Work {
        Node(u32),
        Prims(usize, usize),
    }
    let mut nodes = vec![Node::EMPTY];
    let mut todo = vec![(Work::Node(0), 0usize)];
    let mut budget = 2 * bvh.nodes.len() + 2 * bvh.primitive_indices.len();
    while let Some((work, at)) = todo.pop() {
        if budget == 0 {
            debug_assert!(false, "malformed obvhs tree");
            break;
        }
        budget -= 1;
        let (l, r) = match work {
            Work::Node(n) => {
                let b = &bvh.nodes[n as usize];
                if b.prim_count == 0 {
                    (Work::Node(b.first_index), Work::Node(b.first_index + 1))
                } else if b.prim_count == 1 {
                    nodes[at] = leaf(bvh.primitive_indices[b.first_index as usize]);
                    continue;
                } else {
                    let (f, k) = (b.first_index as usize, b.prim_count as usize);
                    (Work::Prims(f, k / 2), Work::Prims(f + k / 2, k - k / 2))
                }
            }
            Work::Prims(f, 1) => {
                nodes[at] = leaf(bvh.primitive_indices[f]);
                continue;
            }
            Work::Prims(f, k) => (Work::Prims(f, k / 2), Work::Prims(f + k / 2, k - k / 2)),
        };
        let left = nodes.len();
        nodes.push(Node::EMPTY);
        nodes.push(Node::EMPTY);
        nodes[at] = Node::inner(left as u32);
        todo.push((r, left + 1));
        todo.push((l, left));
    }
    nodes
}

/// Fills in the flat nodes' integer rects (inclusive) and smallest `zlo` from the set-up
/// triangles (`boxes` are their bboxes; dead rows add nothing to a box): the leaves in parallel,
/// then the inner nodes in one backwards pass (children come after their parent).
fn refit(nodes: &mut [Node], boxes: &[PixelRect], zlo: &[f32], parallel: bool) {
    // Every group's leaf, fitted in one streaming pass over the tables (the tree visits the
    // groups in no memory order, and the small table of leaves stays in cache where the boxes
    // would not).
    let fit = |(g, (boxes, zlo)): (usize, (&[PixelRect], &[f32]))| {
        let (mut x0, mut y0, mut x1, mut y1, mut zmin) =
            (i32::MAX, i32::MAX, i32::MIN, i32::MIN, f32::INFINITY);
        for (r, &z) in boxes.iter().zip(zlo) {
            if r.is_empty() {
                continue;
            }
            x0 = x0.min(r.x0);
            y0 = y0.min(r.y0);
            x1 = x1.max(r.x1 - 1);
            y1 = y1.max(r.y1 - 1);
            zmin = zmin.min(z);
        }
        let mut n = Node::leaf(g as u32);
        if x0 <= x1 {
            // Inside the frame, whose sides fit `i16`.
            (n.x0, n.y0, n.x1, n.y1) = (x0 as i16, y0 as i16, x1 as i16, y1 as i16);
            n.zmin = zmin;
        }
        n
    };
    let leaves: Vec<Node> = if parallel {
        boxes
            .par_chunks(GROUP)
            .zip(zlo.par_chunks(GROUP))
            .enumerate()
            .with_min_len(1024)
            .map(fit)
            .collect()
    } else {
        boxes
            .chunks(GROUP)
            .zip(zlo.chunks(GROUP))
            .enumerate()
            .map(fit)
            .collect()
    };
    let fit_leaf = |n: &mut Node| {
        if n.is_leaf() {
            *n = leaves[(n.link & !LEAF) as usize];
        }
    };
    if parallel {
        nodes.par_iter_mut().with_min_len(4096).for_each(fit_leaf);
    } else {
        nodes.iter_mut().for_each(fit_leaf);
    }
    for i in (0..nodes.len()).rev() {
        let n = nodes[i];
        if !n.is_leaf() {
            let (l, r) = (nodes[n.link as usize], nodes[n.link as usize + 1]);
            nodes[i] = Node {
                x0: l.x0.min(r.x0),
                y0: l.y0.min(r.y0),
                x1: l.x1.max(r.x1),
                y1: l.y1.max(r.y1),
                zmin: l.zmin.min(r.zmin),
                link: n.link,
            };
        }
    }
}

/// Spatial reordering of the selection for the BVH's groups, kept between frames on each
/// thread: the order, the keys (of the selection's rows, in its order) and the first sort
/// pass's output.
#[derive(Default)]
struct Order {
    rows: Vec<u32>,
    keys: Vec<u16>,
    tmp: Vec<(u16, u32)>,
}

thread_local! {
    static ORDER: RefCell<Order> = RefCell::new(Order::default());
}

/// Groups sampled by [`coherent`]: every `COHERENCE_SAMPLE`th.
const COHERENCE_SAMPLE: usize = 8;

/// How much larger than its rows' boxes together the sampled groups' boxes may be for the
/// selection order to be kept ([`coherent`]); checked with groups of 16 ([`GROUP`]): the
/// models in mesh order come to 2.9–4.4×, the bunny's scan to 374×.
const COHERENCE_LIMIT: f64 = 16.0;

/// A row's box in sub-pixel units: `(min, max)` of its vertices.
#[inline]
fn subpixel_box(tris: &ScreenTriangles, row: u32) -> (glam::IVec2, glam::IVec2) {
    let xy = &tris.xy[row as usize];
    (xy[0].min(xy[1]).min(xy[2]), xy[0].max(xy[1]).max(xy[2]))
}

/// Whether groups of [`GROUP`] consecutive rows of `selection` are compact on screen: the
/// boxes of a sample of groups cover at most [`COHERENCE_LIMIT`] times the area of their rows'
/// boxes (both summed over the sample, so weighted by area). Rows that follow each other in a
/// mesh are usually neighbours (FlightHelmet: 3.0×, BrainStem 4.4×, DamagedHelmet 3.6×), but not
/// in every file: the Stanford bunny's scan lists its triangles in no spatial order (374×), and
/// grouping them as they come gives boxes spanning most of the model, which every window's
/// query then visits.
fn coherent(tris: &ScreenTriangles, selection: &[u32]) -> bool {
    let area = |(lo, hi): (glam::IVec2, glam::IVec2)| {
        let d = (hi.as_i64vec2() - lo.as_i64vec2()).as_dvec2() + 1.0;
        d.x * d.y
    };
    let (mut union, mut rows) = (0.0, 0.0);
    for group in selection.chunks(GROUP).step_by(COHERENCE_SAMPLE) {
        let (mut lo, mut hi) = subpixel_box(tris, group[0]);
        for &row in group {
            let b = subpixel_box(tris, row);
            rows += area(b);
            (lo, hi) = (lo.min(b.0), hi.max(b.1));
        }
        union += area((lo, hi));
    }
    union <= COHERENCE_LIMIT * rows
}

/// Spreads the low 8 bits of `v` to the even bits of a `u16`.
#[inline]
fn spread8(v: u32) -> u16 {
    let mut v = v & 0xff;
    v = (v | (v << 4)) & 0x0f0f;
    v = (v | (v << 2)) & 0x3333;
    ((v | (v << 1)) & 0x5555) as u16
}

/// `selection` reordered along a Morton curve, by the cell of each row's box centre (clamped
/// to the frame) on a grid of at most 256 × 256 cells fitted to the centres' extent; stable:
/// rows of a cell keep their selection order. Two passes of a byte-wide counting sort: linear
/// in the rows. `order.keys[i]` is the key of `selection[i]`.
fn spatial_order(tris: &ScreenTriangles, selection: &[u32], order: &mut Order) {
    let frame = glam::I64Vec2::new(i64::from(tris.size.width()), i64::from(tris.size.height()))
        << SUBPIXEL_BITS;
    let centre = |row: u32| {
        let (lo, hi) = subpixel_box(tris, row);
        ((lo.as_i64vec2() + hi.as_i64vec2()) / 2).clamp(glam::I64Vec2::ZERO, frame)
    };
    let (mut lo, mut hi) = (frame, glam::I64Vec2::ZERO);
    for &row in selection {
        let c = centre(row);
        (lo, hi) = (lo.min(c), hi.max(c));
    }
    // Cells of 2^shift sub-pixel units: the fewest that still put the extent's far end in
    // cell 255 or before.
    let shift = (hi - lo).max_element().max(1).ilog2().saturating_sub(7);
    let Order { rows, keys, tmp } = order;
    keys.clear();
    keys.extend(selection.iter().map(|&row| {
        let cell = (centre(row) - lo) >> shift;
        let cell = cell.min(glam::I64Vec2::splat(255));
        spread8(cell.x as u32) | (spread8(cell.y as u32) << 1)
    }));
    // Low byte first, then the high byte (each pass stable).
    let n = selection.len();
    tmp.clear();
    tmp.resize(n, (0, 0));
    let pairs = keys.iter().copied().zip(selection.iter().copied());
    counting_pass(pairs, 0, |i, k, row| tmp[i] = (k, row));
    rows.clear();
    rows.resize(n, 0);
    counting_pass(tmp.iter().copied(), 8, |i, _, row| rows[i] = row);
}

/// One stable counting-sort pass over `(key, row)` pairs by the byte of the key at `shift`:
/// `put(i, key, row)` for each pair, `i` its place in the sorted order.
fn counting_pass(
    pairs: impl Iterator<Item = (u16, u32)> + Clone,
    shift: u32,
    mut put: impl FnMut(usize, u16, u32),
) {
    let digit = |k: u16| usize::from((k >> shift) & 0xff);
    let mut at = [0u32; 257];
    for (k, _) in pairs.clone() {
        at[digit(k) + 1] += 1;
    }
    for b in 0..256 {
        at[b + 1] += at[b];
    }
    for (k, row) in pairs {
        let a = &mut at[digit(k)];
        put(*a as usize, k, row);
        *a += 1;
    }
}

/// Consecutive selected rows per obvhs primitive (and per flat leaf). Rows that follow each other
/// in a mesh are mostly neighbours on screen, so a group's box is not much larger than its
/// triangles' (when they are not, the selection is reordered first: [`coherent`],
/// [`spatial_order`]). Sixteen rather than four: the obvhs build, which runs on one thread, and
/// the flattening and refit handle a quarter as many primitives and nodes, while a query scans
/// a leaf's 16 boxes as one contiguous run (its prims prefetched together). In `prism bench` at
/// 1080p on 2 threads Warnock got 1.05–1.46× faster on every scene of 16k triangles or more
/// (FlightHelmet 1.17×, BrainStem 1.09×, cloud-64 1.46×, sphere-640000 1.30×); groups of 32
/// were level with 16 on FlightHelmet and slower on the clouds and spheres.
const GROUP: usize = 16;
// (A leaf's rows are tested as bits of a `u32`.)
const _: () = assert!(GROUP <= 32);

/// The per-triangle tables of a frame, in the order of the rows given to the setup (the
/// selection's, or its spatial reordering for the BVH). Kept between frames on each thread
/// (see [`TABLES`]): written afresh every frame, but into memory already mapped.
#[derive(Default)]
struct Tables {
    prims: Vec<Prim>,
    /// `prims[i].bbox()`, packed (see [`Ctx::boxes`]).
    boxes: Vec<PixelRect>,
    /// `prims[i].bound()` (see [`Ctx::zlo`]).
    zlo: Vec<f32>,
}

impl Tables {
    /// Appends dead entries up to a multiple of `group` (whole BVH leaves).
    fn pad(&mut self, group: usize) {
        while !self.prims.len().is_multiple_of(group) {
            let dead = Prim::dead(VisibilityBuffer::NONE);
            self.boxes.push(dead.bbox());
            self.zlo.push(dead.bound());
            self.prims.push(dead);
        }
    }

    /// Sets up `rows` of `tris`, in order (in parallel when allowed). A row that covers no pixel
    /// centre becomes a dead entry with an empty bbox — outside every window, in no list and in
    /// no BVH box — so the tables are written in place, without filtering: resized to the rows
    /// (which, frame after frame of one scene, writes nothing) and filled chunk by chunk with
    /// [`fill_rows`], one pass writing all three tables (the prims are too large to read again
    /// from cache).
    fn fill(&mut self, tris: &ScreenTriangles, rows: &[u32], parallel: bool) {
        let n = rows.len();
        let dead = Prim::dead(VisibilityBuffer::NONE);
        self.prims.resize(n, dead);
        self.boxes.resize(n, dead.bbox());
        self.zlo.resize(n, dead.bound());
        if parallel {
            self.prims
                .par_chunks_mut(FILL_CHUNK)
                .zip(self.boxes.par_chunks_mut(FILL_CHUNK))
                .zip(self.zlo.par_chunks_mut(FILL_CHUNK))
                .zip(rows.par_chunks(FILL_CHUNK))
                .for_each(|(((p, b), z), r)| fill_rows(tris, r, p, b, z));
        } else {
            fill_rows(tris, rows, &mut self.prims, &mut self.boxes, &mut self.zlo);
        }
    }
}

/// Rows per task of [`Tables::fill`] (a multiple of [`bin::SETUP_LANES`], so only the last task
/// has rows set up one by one).
const FILL_CHUNK: usize = 16 * bin::SETUP_LANES;
const _: () = assert!(FILL_CHUNK.is_multiple_of(bin::SETUP_LANES));

/// Sets up `rows` into the same entries of `prims`, `boxes` and `zlo` (each as long as
/// `rows`): blocks of [`bin::SETUP_LANES`] with the z-buffer's lane setup
/// ([`bin::setup_block`], each record the one [`Prim::new`] makes), the rest one by one.
/// Compiled three times with `multiversion`, for the baseline target, AVX2 and AVX-512, like the
/// z-buffer's [`bin::setup_chunk`]. The AVX-512 copy measured level while a prim was a record
/// and a bound (68 bytes); since prims are the 64-byte records themselves it took this
/// function from 8.0 % to 6.3 % of a one-thread FlightHelmet frame's samples (4 runs each).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512vl+avx512dq", "x86_64+avx2"))]
fn fill_rows(
    tris: &ScreenTriangles,
    rows: &[u32],
    prims: &mut [Prim],
    boxes: &mut [PixelRect],
    zlo: &mut [f32],
) {
    const L: usize = bin::SETUP_LANES;
    let mut sink = PrimSink {
        tris,
        prims,
        boxes,
        zlo,
        base: 0,
    };
    let mut blocks = rows.chunks_exact(L);
    for block in &mut blocks {
        let block: &[u32; L] = block.try_into().expect("SETUP_LANES rows");
        bin::setup_block::<L, TINY_BOX, _>(tris, block, &mut sink);
        sink.base += L;
    }
    for (k, &row) in blocks.remainder().iter().enumerate() {
        sink.alone(k, row);
    }
}

/// [`fill_rows`]' sink: lane `k` of the block at `base` goes to entry `base + k` of each table,
/// as what [`Prim::new`] (or, for a row without area, [`Prim::dead`]) makes of its row.
struct PrimSink<'a> {
    tris: &'a ScreenTriangles,
    prims: &'a mut [Prim],
    boxes: &'a mut [PixelRect],
    zlo: &'a mut [f32],
    base: usize,
}

impl PrimSink<'_> {
    #[inline(always)]
    fn put(&mut self, k: usize, p: Prim) {
        let i = self.base + k;
        self.prims[i] = p;
        self.boxes[i] = p.bbox();
        self.zlo[i] = p.bound();
    }
}

impl SetupSink for PrimSink<'_> {
    #[inline(always)]
    fn zero_area(&mut self, k: usize, row: u32) {
        self.put(k, Prim::dead(row));
    }

    #[inline(always)]
    fn empty(&mut self, k: usize, row: u32) {
        self.put(k, Prim::dead(row));
    }

    #[inline(always)]
    fn tri(&mut self, k: usize, tri: Tri) {
        self.put(k, tri);
    }

    #[inline(always)]
    fn alone(&mut self, k: usize, row: u32) -> bool {
        let p = Prim::new(self.tris, row);
        self.put(k, p.unwrap_or_else(|| Prim::dead(row)));
        p.is_some()
    }
}

/// A flat binary BVH node, 16 bytes: inclusive pixel rect (frame sides fit `i16`), smallest
/// `zlo` below it, and a link: [`LEAF`] and a group index (the node holds that group's
/// [`GROUP`] rows, see [`Node::rows`]), or the index of the first of its two children (`link`
/// and `link + 1`).
#[derive(Clone, Copy, Debug)]
struct Node {
    x0: i16,
    y0: i16,
    x1: i16,
    y1: i16,
    zmin: f32,
    link: u32,
}

/// The leaf flag of [`Node::link`].
const LEAF: u32 = 1 << 31;

impl Node {
    /// An empty box (min > max).
    const EMPTY: Node = Node {
        x0: i16::MAX,
        y0: i16::MAX,
        x1: i16::MIN,
        y1: i16::MIN,
        zmin: f32::INFINITY,
        link: 0,
    };

    /// A leaf over group `group`, its box still empty.
    fn leaf(group: u32) -> Node {
        Node {
            link: LEAF | group,
            ..Node::EMPTY
        }
    }

    /// An inner node whose children are `child` and `child + 1`, its box still empty.
    fn inner(child: u32) -> Node {
        Node {
            link: child,
            ..Node::EMPTY
        }
    }

    #[inline]
    fn is_leaf(&self) -> bool {
        self.link & LEAF != 0
    }

    /// A leaf's prims (the tables are padded to whole groups).
    #[inline]
    fn rows(&self) -> Range<usize> {
        let first = (self.link & !LEAF) as usize * GROUP;
        first..first + GROUP
    }

    /// The rect, inclusive: `(x0, y0, x1, y1)`.
    #[inline]
    fn rect(&self) -> (i32, i32, i32, i32) {
        (
            i32::from(self.x0),
            i32::from(self.y0),
            i32::from(self.x1),
            i32::from(self.y1),
        )
    }
}

struct Ctx<'a> {
    /// The screen triangles (for the exact edges of wide triangles).
    tris: &'a ScreenTriangles,
    prims: &'a [Prim],
    /// `prims[i].bbox()`, packed: most candidates of a window are rejected by their bbox
    /// alone, and 16 bytes a triangle stay in cache where the whole setup would not.
    boxes: &'a [PixelRect],
    /// `prims[i].bound()`, packed: read to cull hidden candidates and to order a pixel-level
    /// window's draws.
    zlo: &'a [f32],
    bvh: Option<&'a [Node]>,
    config: &'a WarnockConfig,
}

/// A candidate of the window being processed.
#[derive(Clone, Copy, Debug)]
struct Entry {
    prim: u32,
    surround: bool,
}

/// Where a window's candidates come from: ranges of the worker's arena or frontier.
#[derive(Clone, Debug)]
enum From {
    List(Range<usize>),
    Frontier(Range<usize>),
}

/// The BVH variant hands its survivors down as a list after a complete query that leaves at most
/// this many (and after every complete query of a window up to [`BVH_FULL_PIXELS`]).
const BVH_TO_LIST: usize = 48;

/// Windows of at most this many pixels (or of at most [`WarnockConfig::pixel_window`], if
/// larger: a pixel window needs all its survivors) run complete BVH queries, and their children
/// filter the survivors; larger ones stop at two survivors.
const BVH_FULL_PIXELS: u64 = 1024;

/// What a worker starts from: the parent's survivors (list) or BVH frontier.
enum Start {
    List(Vec<Entry>),
    Bvh(Vec<u32>),
}

/// A subtree of the quadtree run as one parallel task.
struct Task {
    rect: PixelRect,
    level: usize,
    start: Start,
    /// The parent's nearest surrounding maximum depth (prunes BVH nodes).
    cull: f32,
}

/// The largest of `depths` (never NaN: canvas depths are the background or won a strict
/// comparison), in eight independent lanes so the loop vectorises; `-∞` for none.
#[inline]
fn row_max(depths: &[f32]) -> f32 {
    let mut lanes = [f32::NEG_INFINITY; 8];
    let mut chunks = depths.chunks_exact(8);
    for c in &mut chunks {
        for (m, &d) in lanes.iter_mut().zip(c) {
            *m = if d > *m { d } else { *m };
        }
    }
    let max = |m: f32, d: f32| if d > m { d } else { m };
    let far = chunks
        .remainder()
        .iter()
        .fold(f32::NEG_INFINITY, |m, &d| max(m, d));
    lanes.into_iter().fold(far, max)
}

/// One row of pixels a worker writes: ids and depths, the same columns.
type Row<'a> = (&'a mut [u32], &'a mut [f32]);

/// The frame's rows.
fn frame_rows(vis: &mut VisibilityBuffer, width: usize) -> impl Iterator<Item = Row<'_>> {
    vis.id.chunks_mut(width).zip(vis.depth.chunks_mut(width))
}

/// Pixels a worker writes: `rect` of the frame, one row slice (columns `rect.x0..rect.x1`) per
/// frame row from `rect.y0`, holding the background until written. Windows are written only
/// once decided; final windows are disjoint, so each pixel is written by one window only.
struct Canvas<'a> {
    rect: PixelRect,
    rows: Vec<Row<'a>>,
}

impl Canvas<'_> {
    /// Columns `x0..x1` of frame row `y`.
    #[inline]
    fn row(&mut self, y: i32, x0: i32, x1: i32) -> (&mut [u32], &mut [f32]) {
        let (id, depth) = &mut self.rows[(y - self.rect.y0) as usize];
        let (a, b) = ((x0 - self.rect.x0) as usize, (x1 - self.rect.x0) as usize);
        (&mut id[a..b], &mut depth[a..b])
    }
}

struct Worker<'a> {
    ctx: &'a Ctx<'a>,
    stats: WarnockStats,
    /// Candidate lists of the windows on the current path, one after another.
    arena: Vec<Entry>,
    /// BVH frontiers of the windows on the current path, one after another.
    frontier: Vec<u32>,
    stack: Vec<(u32, bool)>,
    /// Scratch: a pixel-level window's candidates (depth bound, prim) as sort keys.
    order: Vec<u64>,
    /// Scratch: the depth and id tile a pixel-level or single window is drawn into.
    tile: (Vec<f32>, Vec<u32>),
    /// Scratch: the prims a pixel-level window draws in one call.
    batch: Vec<u32>,
}

impl<'a> Worker<'a> {
    /// A worker and the candidate source of its first window.
    fn new(ctx: &'a Ctx<'a>, start: Start) -> (Self, From) {
        let (arena, frontier, from) = match start {
            Start::List(a) => {
                let n = a.len();
                (a, Vec::new(), From::List(0..n))
            }
            Start::Bvh(f) => {
                let n = f.len();
                (Vec::new(), f, From::Frontier(0..n))
            }
        };
        (
            Worker {
                ctx,
                stats: WarnockStats::default(),
                arena,
                frontier,
                stack: Vec::new(),
                order: Vec::new(),
                tile: (Vec::new(), Vec::new()),
                batch: Vec::new(),
            },
            from,
        )
    }

    fn record(&mut self, rect: PixelRect, decision: Decision) {
        match decision {
            Decision::Background => self.stats.background += 1,
            Decision::Single => self.stats.single += 1,
            Decision::SurroundFill => self.stats.surround_fill += 1,
            Decision::InFrontFill => self.stats.in_front_fill += 1,
            Decision::Pixel => self.stats.pixel += 1,
        }
        if self.ctx.config.record_windows {
            self.stats.windows.push(FinalWindow { rect, decision });
        }
    }

    /// Classifies prim `p` against `w`; keeps it unless outside; tracks the nearest surrounding.
    #[inline]
    fn consider(&mut self, p: u32, w: &PixelRect, best: &mut f32) {
        if intersect(&self.ctx.boxes[p as usize], w).is_empty() {
            self.stats.outside += 1;
            return;
        }
        let prim = &self.ctx.prims[p as usize];
        match prim.classify(w, self.ctx.tris) {
            Class::Outside => self.stats.outside += 1,
            Class::Surrounding => {
                self.stats.surrounding += 1;
                *best = best.min(prim.max_depth(w));
                self.arena.push(Entry {
                    prim: p,
                    surround: true,
                });
            }
            class => {
                if class == Class::Contained {
                    self.stats.contained += 1;
                } else {
                    self.stats.intersecting += 1;
                }
                self.arena.push(Entry {
                    prim: p,
                    surround: false,
                });
            }
        }
    }

    /// Overlap query of the BVH against `w`, starting from the parent's frontier nodes
    /// (`self.frontier[parent]`); pushes the survivors (not outside, not hidden) to the arena and
    /// returns how many triangles were found before the hidden test and whether the query ran to
    /// completion.
    ///
    /// Phase A finds every surrounding triangle, so the nearest surrounding depth `best` is exact
    /// before anything else is decided: a triangle can only surround `w` if its bbox contains `w`,
    /// and then so do the boxes of all its ancestors, so phase A walks only nodes containing `w`.
    /// Phase B walks the nodes overlapping `w`, nearer child first, skipping subtrees the nearest
    /// surrounding polygon hides, and classifies the other triangles (bbox not containing `w`).
    ///
    /// Unless `full`, phase B stops as soon as two survivors are known: the window is then
    /// subdivided whatever the rest holds (it is larger than a pixel window), so classifying the
    /// rest would be wasted — the list variant cannot stop, since its children need the whole
    /// list. The nodes left on the stack join the frontier handed to the children, so every
    /// triangle that may reach a child still lies under a frontier node: the frontier is the
    /// first node on each explored path no larger than `w` (or a leaf) plus the unexplored ones.
    #[allow(clippy::too_many_arguments)]
    fn gather_bvh(
        &mut self,
        nodes: &[Node],
        w: &PixelRect,
        parent: Range<usize>,
        cull_in: f32,
        best: &mut f32,
        full: bool,
    ) -> (usize, bool) {
        let (wx0, wx1, wy0, wy1) = (w.x0, w.x1 - 1, w.y0, w.y1 - 1);
        let (ww, wh) = (w.width(), w.height());
        let (prims, boxes) = (self.ctx.prims, self.ctx.boxes);
        // (`&`, not `&&`: phase B's leaf masks use it without branches.)
        let bbox_contains =
            |b: &PixelRect| (b.x0 <= w.x0) & (b.y0 <= w.y0) & (b.x1 >= w.x1) & (b.y1 >= w.y1);
        let start = self.arena.len();
        let mut visited = 0u64;
        let mut stack = std::mem::take(&mut self.stack);

        // Phase A: the triangles whose bbox contains the window (all surrounding ones among them).
        // A node is tested before it is pushed (its children when its parent is expanded).
        let mut hidden = 0u64;
        let contains = |node: &Node, hidden: &mut u64| {
            let (nx0, ny0, nx1, ny1) = node.rect();
            if nx0 > wx0 || nx1 < wx1 || ny0 > wy0 || ny1 < wy1 {
                return false;
            }
            if cull_in < node.zmin {
                *hidden += 1;
                return false;
            }
            true
        };
        stack.clear();
        for &n in &self.frontier[parent.clone()] {
            if contains(&nodes[n as usize], &mut hidden) {
                stack.push((n, false));
            }
        }
        while let Some((n, _)) = stack.pop() {
            visited += 1;
            let node = nodes[n as usize];
            if node.is_leaf() {
                let rows = node.rows();
                for (k, b) in rows.clone().zip(&boxes[rows]) {
                    if bbox_contains(b) {
                        self.consider(k as u32, w, best);
                    }
                }
            } else {
                for c in [node.link, node.link + 1] {
                    if contains(&nodes[c as usize], &mut hidden) {
                        stack.push((c, false));
                    }
                }
            }
        }
        let mut found = self.arena.len() - start;
        let mut keep = start;
        for j in start..self.arena.len() {
            let e = self.arena[j];
            let p = e.prim as usize;
            if *best < f32::INFINITY && *best < prims[p].min_depth(w, self.ctx.zlo[p]) {
                self.stats.hidden += 1;
                continue;
            }
            self.arena[keep] = e;
            keep += 1;
        }
        self.arena.truncate(keep);
        let mut survivors = keep - start;

        // Phase B: the other overlapping triangles, and the children's frontier.
        let best = *best;
        let cull = best.min(cull_in);
        let mut complete = true;
        stack.clear();
        // (node, whether an ancestor on its path is already in the new frontier)
        let admit = |node: &Node, hidden: &mut u64| {
            let (nx0, ny0, nx1, ny1) = node.rect();
            if nx1 < wx0 || nx0 > wx1 || ny1 < wy0 || ny0 > wy1 {
                return false;
            }
            if cull < node.zmin {
                *hidden += 1;
                return false;
            }
            true
        };
        // A leaf's boxes and prims are asked for when it is pushed, so they arrive while the
        // nodes popped before it are walked: each row's box and record used to miss as it was
        // read (`Worker::window` and `Prim::classify` went from 20.6 % to 17.1 % of a
        // one-thread FlightHelmet frame's samples, 1080p, 4 runs each).
        let warm = |node: &Node| {
            if node.is_leaf() {
                let rows = node.rows();
                let group: &[PixelRect; GROUP] = boxes[rows.clone()].try_into().expect("a group");
                prism_core::prefetch(group);
                let group: &[Prim; GROUP] = prims[rows].try_into().expect("a group");
                prism_core::prefetch(group);
            }
        };
        for &n in self.frontier[parent].iter().rev() {
            let node = &nodes[n as usize];
            if admit(node, &mut hidden) {
                warm(node);
                stack.push((n, false));
            }
        }
        while let Some((n, recorded)) = stack.pop() {
            if !full && survivors >= 2 {
                complete = false;
                if !recorded {
                    self.frontier.push(n);
                }
                continue;
            }
            visited += 1;
            let node = nodes[n as usize];
            let (nx0, ny0, nx1, ny1) = node.rect();
            let small = nx1 - nx0 < ww && ny1 - ny0 < wh;
            let leaf = node.is_leaf();
            let record = !recorded && (small || leaf);
            if record {
                self.frontier.push(n);
            }
            if leaf {
                // The leaf's boxes tested first, without branches (whether a box meets the
                // window follows no pattern a predictor could learn): which rows to classify
                // (meeting the window, and not phase A's, whose boxes contain it), and how many
                // the boxes alone put outside. Branching on each box instead cost the window and
                // classification functions 16.3 % of a one-thread FlightHelmet frame's samples,
                // against 14.5 % (4 runs each).
                let rows = node.rows();
                let first = rows.start;
                let group: &[PixelRect; GROUP] = boxes[rows].try_into().expect("a group");
                let (mut todo, mut outside) = (0u32, 0u32);
                for (j, b) in group.iter().enumerate() {
                    let contains = bbox_contains(b);
                    let meets = !intersect(b, w).is_empty();
                    todo |= u32::from(meets & !contains) << j;
                    // (A box that contains the window meets it.)
                    outside |= u32::from(!meets) << j;
                }
                self.stats.outside += u64::from(outside.count_ones());
                while todo != 0 {
                    let k = first + todo.trailing_zeros() as usize;
                    todo &= todo - 1;
                    let prim = &prims[k];
                    let class = prim.classify(w, self.ctx.tris);
                    // Only a triangle whose bbox contains the window can surround it.
                    debug_assert_ne!(class, Class::Surrounding);
                    match class {
                        Class::Outside => {
                            self.stats.outside += 1;
                            continue;
                        }
                        Class::Contained => self.stats.contained += 1,
                        _ => self.stats.intersecting += 1,
                    }
                    found += 1;
                    if best < f32::INFINITY && best < prim.min_depth(w, self.ctx.zlo[k]) {
                        self.stats.hidden += 1;
                        continue;
                    }
                    self.arena.push(Entry {
                        prim: k as u32,
                        surround: class == Class::Surrounding,
                    });
                    survivors += 1;
                }
            } else {
                let (l, r) = (node.link, node.link + 1);
                let (ln, rn) = (nodes[l as usize], nodes[r as usize]);
                let below = recorded || record;
                let (lo, ro) = (admit(&ln, &mut hidden), admit(&rn, &mut hidden));
                // Pop the nearer child first: its triangles are the likelier survivors.
                let order = if ln.zmin <= rn.zmin {
                    [(r, ro), (l, lo)]
                } else {
                    [(l, lo), (r, ro)]
                };
                for (c, ok) in order {
                    if ok {
                        warm(&nodes[c as usize]);
                        stack.push((c, below));
                    }
                }
            }
        }
        self.stats.bvh_nodes_visited += visited;
        self.stats.bvh_nodes_hidden += hidden;
        self.stack = stack;
        (found, complete)
    }

    /// The pixel-level rule at every pixel of `region` (a pixel-level window, or a single
    /// candidate's box within its window): each pixel takes the nearest survivor covering its
    /// centre ([`VisibilityBuffer::closer`], against the cleared background), exactly as a
    /// one-pixel window would. The survivors are drawn in the scan's order into a cleared tile
    /// of the region (in strips of at most [`TILE_PIXELS`]) with the z-buffer's kernels (exact
    /// integer coverage, the depth expression of [`DepthPlane::at`], the same `closer` test):
    /// the runs between two far refreshes as one list ([`raster::draw_tris`]), a wide one alone
    /// ([`raster::draw_tri`]); the tile is then copied into the canvas. `closer` is a strict total
    /// order on the candidates that can win, so the order of the scan does not matter. Returns
    /// the fragments (covered pixel centres) tested.
    ///
    /// [`DepthPlane::at`]: prism_core::raster::DepthPlane::at
    fn resolve_pixels(
        &mut self,
        canvas: &mut Canvas<'_>,
        region: &PixelRect,
        survivors: Range<usize>,
    ) -> u64 {
        let mut tests = 0u64;
        // Nearest lower bound first, so the far test can end the scan.
        let mut order = std::mem::take(&mut self.order);
        order.clear();
        // Sorted by one integer key: `zlo` in `total_cmp` order (its bits mapped to an
        // order-preserving `u32`), then the prim.
        order.extend(self.arena[survivors].iter().map(|e| {
            let zlo = self.ctx.zlo[e.prim as usize];
            u64::from(ordered_bits(zlo)) << 32 | u64::from(e.prim)
        }));
        order.sort_unstable();
        let (mut depth, mut id) = std::mem::take(&mut self.tile);
        let mut batch = std::mem::take(&mut self.batch);
        let ww = region.width() as usize;
        let strip = (TILE_PIXELS / ww.max(1)).max(1) as i32;
        let mut y0 = region.y0;
        while y0 < region.y1 {
            let y1 = (y0 + strip).min(region.y1);
            let s = PixelRect { y0, y1, ..*region };
            depth.clear();
            depth.resize(pixels(&s) as usize, 1.0);
            id.clear();
            id.resize(pixels(&s) as usize, VisibilityBuffer::NONE);
            let mut band = Band {
                depth: &mut depth,
                id: &mut id,
                width: ww,
                x0: s.x0,
                y0,
                y1,
                blocks: BlockWidth::Auto,
                // (Candidates are drawn nearest bound first with the far test above; the
                // z-buffer's occlusion test measured level here, and off, every candidate drawn
                // counts in `pixel_depth_tests`, whether drawn alone or in a list.)
                occlusion: false,
            };
            // The largest depth now in the strip (background counts as 1.0): a candidate
            // whose depth lower bound exceeds it cannot be the nearest at any pixel, so it is
            // skipped. Refreshed once the candidates scanned since the last refresh have
            // covered boxes of half the strip's pixels (a refresh reads the whole strip, so
            // this keeps its cost below the drawing's; any schedule gives the same result,
            // since a stale maximum is never below the true one); the scan goes in increasing
            // bound order, so the first candidate behind it ends the scan. A skipped
            // candidate's depth at any pixel it covers is at least its bound, strictly more
            // than the depth there, so it would lose `closer` (no tie on equal depths) — the
            // result is the same as scanning everything.
            //
            // The candidates between two refreshes are drawn as one list ([`raster::draw_tris`]:
            // one call of the kernels, each record prefetched ahead), in the scan's order; a
            // wide one is drawn on its own, with its exact edges recomputed.
            let (mut far, mut dirty) = (f32::INFINITY, 0u64);
            let refresh = (pixels(&s) / 2).max(1);
            let (prims, boxes) = (self.ctx.prims, self.ctx.boxes);
            // Draws the listed prims and empties the list; returns the fragments tested.
            let draw_batch = |batch: &mut Vec<u32>, band: &mut Band<'_>| {
                let tests = raster::draw_tris(prims, batch, &[], band) as u64;
                batch.clear();
                tests
            };
            batch.clear();
            for (k, &key) in order.iter().enumerate() {
                let zlo = from_ordered_bits((key >> 32) as u32);
                if dirty >= refresh {
                    tests += draw_batch(&mut batch, &mut band);
                    far = row_max(band.depth);
                    dirty = 0;
                }
                if zlo > far {
                    // This and every later candidate (larger bounds) lie behind the strip.
                    self.stats.pixel_skipped += (order.len() - k) as u64;
                    break;
                }
                let p = key as u32;
                dirty += pixels(&intersect(&boxes[p as usize], &s));
                let prim = &prims[p as usize];
                if prim.wide == Tri::NONE {
                    batch.push(p);
                } else {
                    tests += draw_batch(&mut batch, &mut band);
                    // `wide` is 0 for a wide prim: its edges, recomputed, are the only entry.
                    let wide = bin::wide_edges(self.ctx.tris.xy[prim.row as usize]);
                    tests += raster::draw_tri(prim, std::slice::from_ref(&wide), &mut band) as u64;
                }
            }
            tests += draw_batch(&mut batch, &mut band);
            let rows = depth.chunks_exact(ww).zip(id.chunks_exact(ww));
            for (y, (d, i)) in (y0..y1).zip(rows) {
                let (ids, depths) = canvas.row(y, s.x0, s.x1);
                ids.copy_from_slice(i);
                depths.copy_from_slice(d);
            }
            y0 = y1;
        }
        self.tile = (depth, id);
        self.order = order;
        self.batch = batch;
        tests
    }

    /// Processes window `w`: `from` is where its candidates come from (the parent's survivors in
    /// the arena, or the parent's BVH frontier), `cull_in` the parent's nearest surrounding maximum
    /// depth. With `tasks`, children small enough become tasks instead of being recursed into.
    fn window(
        &mut self,
        canvas: &mut Canvas<'_>,
        w: PixelRect,
        level: usize,
        from: From,
        cull_in: f32,
        mut tasks: Option<&mut Vec<Task>>,
    ) {
        self.stats.windows_per_level[level.min(MAX_LEVELS - 1)] += 1;
        let start = self.arena.len();
        let fstart = self.frontier.len();
        let mut best = f32::INFINITY;
        let bvh_mode = matches!(from, From::Frontier(_));
        // Windows this small get a complete BVH query and hand lists to their children.
        let pixel_window = u64::from(self.ctx.config.pixel_window.max(1));
        let full = pixels(&w) <= BVH_FULL_PIXELS.max(pixel_window);
        let (mut complete, mut found, mut filtered) = (true, 0, false);
        match (from, self.ctx.bvh) {
            (From::Frontier(range), Some(bvh)) => {
                (found, complete) = self.gather_bvh(bvh, &w, range, cull_in, &mut best, full);
                filtered = true;
            }
            (From::Frontier(_), None) => {}
            (From::List(range), _) => {
                for i in range {
                    let p = self.arena[i].prim;
                    self.consider(p, &w, &mut best);
                }
                found = self.arena.len() - start;
            }
        }
        let end = self.arena.len();
        // Drop what the nearest surrounding polygon hides (strictly behind it everywhere).
        let mut keep = end;
        if best < f32::INFINITY && !filtered {
            keep = start;
            for j in start..end {
                let e = self.arena[j];
                let p = e.prim as usize;
                if best < self.ctx.prims[p].min_depth(&w, self.ctx.zlo[p]) {
                    self.stats.hidden += 1;
                    continue;
                }
                self.arena[keep] = e;
                keep += 1;
            }
            self.arena.truncate(keep);
        }
        let n = keep - start;
        if n == 0 {
            self.record(w, Decision::Background);
        } else if n == 1 {
            let e = self.arena[start];
            let prim = self.ctx.prims[e.prim as usize];
            if e.surround {
                let (tri, row) = (&prim, prim.row);
                for y in w.y0..w.y1 {
                    let (ids, depths) = canvas.row(y, w.x0, w.x1);
                    let depths = &mut depths[..ids.len()];
                    for i in 0..ids.len() {
                        let d = tri.depth_at(w.x0 + i as i32, y);
                        // The test a cleared z-buffer applies, against the background.
                        let win = VisibilityBuffer::closer(d, row, 1.0, VisibilityBuffer::NONE);
                        ids[i] = if win { row } else { VisibilityBuffer::NONE };
                        depths[i] = if win { d } else { 1.0 };
                    }
                }
                self.record(
                    w,
                    if found > 1 {
                        Decision::InFrontFill
                    } else {
                        Decision::SurroundFill
                    },
                );
            } else {
                // Rasterised within the window (over its box, where it may cover pixels): the
                // pixel-level scan of one candidate.
                let r = intersect(&prim.bbox(), &w);
                self.resolve_pixels(canvas, &r, start..keep);
                self.record(w, Decision::Single);
            }
        } else if pixels(&w) <= pixel_window {
            self.stats.pixel_depth_tests += self.resolve_pixels(canvas, &w, start..keep);
            self.record(w, Decision::Pixel);
        } else {
            self.stats.subdivided += 1;
            let limit = u64::from(self.ctx.config.task_pixels);
            // After a complete query, filtering the survivors beats walking the BVH frontier
            // again (its leaves hold triangles already known to be outside); an incomplete one
            // hands its frontier down. The decisions are the same either way.
            let frontier = bvh_mode && !(complete && (full || n <= BVH_TO_LIST));
            let fend = self.frontier.len();
            for child in split(&w) {
                let from = if frontier {
                    From::Frontier(fstart..fend)
                } else {
                    From::List(start..keep)
                };
                match tasks.as_deref_mut() {
                    Some(list) if pixels(&child) <= limit => {
                        let start = match from {
                            From::Frontier(r) => Start::Bvh(self.frontier[r].to_vec()),
                            From::List(r) => Start::List(self.arena[r].to_vec()),
                        };
                        list.push(Task {
                            rect: child,
                            level: level + 1,
                            start,
                            cull: best,
                        });
                    }
                    _ => self.window(canvas, child, level + 1, from, best, tasks.as_deref_mut()),
                }
            }
        }
        self.arena.truncate(start);
        self.frontier.truncate(fstart);
    }
}

/// The four (or two) children of a window: each axis longer than one pixel is split at its middle.
fn split(w: &PixelRect) -> impl Iterator<Item = PixelRect> {
    let mx = if w.width() > 1 {
        w.x0 + w.width() / 2
    } else {
        w.x1
    };
    let my = if w.height() > 1 {
        w.y0 + w.height() / 2
    } else {
        w.y1
    };
    let xs = [(w.x0, mx), (mx, w.x1)];
    let ys = [(w.y0, my), (my, w.y1)];
    ys.into_iter()
        .flat_map(move |(y0, y1)| {
            xs.into_iter()
                .map(move |(x0, x1)| PixelRect { x0, y0, x1, y1 })
        })
        .filter(|r| !r.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;
    use obvhs::bvh2::builder::build_bvh2;
    use prism_core::{FrameSize, TriangleId};
    use std::time::Duration;

    /// A primitive is a z-buffer record, 64 bytes: the tables of a large scene are read from
    /// memory, so padding would cost time.
    #[test]
    fn a_primitive_is_a_record() {
        assert_eq!(std::mem::size_of::<Prim>(), 64);
    }

    /// The tables [`Tables::fill`] writes (with the lane setup, sequentially and in parallel)
    /// are exactly those of [`Prim::new`] row by row, for every kind of triangle (the z-buffer's
    /// lane test table: tiny, wide, huge, zero-area, far-off, NaN depths) and selections that
    /// are not whole blocks.
    #[test]
    fn lane_fill_is_the_one_row_setup() {
        let t = crate::zbuffer::bin::tests::table(6000, 11);
        let all: Vec<u32> = (0..t.len() as u32).collect();
        let bits = |p: &Prim| {
            (
                p.a,
                p.b,
                p.c,
                p.rect,
                p.row,
                p.wide,
                [p.z0, p.dzdx, p.dzdy, p.bound()].map(f32::to_bits),
            )
        };
        let mut live = 0;
        for rows in [&all[..], &all[7..5000 + 7 + 13], &all[100..100]] {
            for (parallel, before) in [false, true]
                .into_iter()
                .flat_map(|p| [(p, 6000), (p, 100)])
            {
                let mut tables = Tables::default();
                // Dirty tables first, longer or shorter: every entry must be rewritten.
                tables.fill(&t, &all[..before], parallel);
                tables.fill(&t, rows, parallel);
                assert_eq!(tables.prims.len(), rows.len());
                for (i, &row) in rows.iter().enumerate() {
                    let want = Prim::new(&t, row).unwrap_or_else(|| Prim::dead(row));
                    let got = &tables.prims[i];
                    assert_eq!(bits(got), bits(&want), "row {row}");
                    assert_eq!(tables.boxes[i], want.bbox());
                    assert_eq!(tables.zlo[i].to_bits(), want.bound().to_bits());
                    // The bound is the smallest corner depth of the box (-∞ for a NaN plane).
                    if !want.bbox().is_empty() {
                        let corners = corner_depths(&want, &want.bbox());
                        let z = corners.map_or(f32::NEG_INFINITY, min4);
                        assert_eq!(tables.zlo[i].to_bits(), z.to_bits(), "row {row}");
                    }
                    live += usize::from(!want.bbox().is_empty());
                }
            }
        }
        assert!(live > 1000, "{live}");
    }

    /// A grid of small triangles over a `w × h` frame, row by row (spatially coherent), each
    /// followed by a twin with the same box (so two rows share every cell), starting at pixel
    /// `origin` (negative: the first columns and rows of the grid lie off the frame).
    fn grid(w: u32, h: u32, origin: i32) -> ScreenTriangles {
        let one = 1 << SUBPIXEL_BITS;
        let mut t = ScreenTriangles {
            size: FrameSize::new(w, h).unwrap(),
            ..ScreenTriangles::default()
        };
        for y in 0..(h as i32 - origin) / 4 {
            for x in 0..(w as i32 - origin) / 4 {
                let p = |dx: i32, dy: i32| {
                    glam::IVec2::new((origin + 4 * x + dx) * one, (origin + 4 * y + dy) * one)
                };
                for _twin in 0..2 {
                    t.source.push(TriangleId(t.xy.len() as u32));
                    t.xy.push([p(0, 0), p(3, 0), p(0, 3)]);
                    t.z.push([0.5; 3]);
                    t.inv_w.push([1.0; 3]);
                    t.bary.push([glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z]);
                }
            }
        }
        t
    }

    /// `rows` in a fixed pseudo-random order.
    fn shuffle(rows: &mut [u32]) {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for i in (1..rows.len()).rev() {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            rows.swap(i, (state >> 33) as usize % (i + 1));
        }
    }

    /// Rows in mesh order are coherent; the same rows shuffled are not.
    #[test]
    fn coherence_tells_mesh_order_from_no_order() {
        let t = grid(256, 128, 0);
        let mut rows: Vec<u32> = (0..t.len() as u32).collect();
        assert!(coherent(&t, &rows));
        shuffle(&mut rows);
        assert!(!coherent(&t, &rows));
    }

    /// The spatial order is a permutation of the selection sorted by its keys, rows of equal
    /// keys (the twins) in selection order, and its groups are compact again — on a small
    /// frame, and on a wide one whose grid starts off the frame (centres clamped to it).
    #[test]
    fn spatial_order_is_a_stable_morton_sort() {
        for (w, h, origin) in [(256, 128, 0), (1920, 1080, -40), (4000, 3, -8)] {
            let t = grid(w, h, origin);
            let mut rows: Vec<u32> = (0..t.len() as u32).collect();
            shuffle(&mut rows);
            let mut order = Order::default();
            spatial_order(&t, &rows, &mut order);
            let mut sorted = order.rows.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..t.len() as u32).collect::<Vec<_>>());
            let mut key = vec![0u16; t.len()];
            let mut position = vec![0usize; t.len()];
            for (i, &row) in rows.iter().enumerate() {
                (key[row as usize], position[row as usize]) = (order.keys[i], i);
            }
            let mut ties = 0;
            for pair in order.rows.windows(2) {
                let [a, b] = [pair[0], pair[1]].map(|r| r as usize);
                assert!(key[a] <= key[b], "{w}x{h}: keys out of order");
                if key[a] == key[b] {
                    ties += 1;
                    assert!(
                        position[a] < position[b],
                        "{w}x{h}: a tie out of selection order"
                    );
                }
            }
            assert!(ties >= t.len() / 2, "{w}x{h}: only {ties} ties");
            // The twins share a cell, and so do neighbours on the coarse grids.
            assert!(coherent(&t, &order.rows), "{w}x{h}: groups not compact");
        }
    }

    /// Rows at the ends of the `i32` range (far outside the frame) neither overflow the
    /// coherence check nor the keys: they clamp to the frame's edges.
    #[test]
    fn extreme_coordinates_are_clamped() {
        let mut t = grid(64, 64, 0);
        let (lo, hi) = (glam::IVec2::splat(i32::MIN), glam::IVec2::splat(i32::MAX));
        for xy in [[lo, hi, glam::IVec2::new(i32::MIN, i32::MAX)], [hi, hi, lo]] {
            t.source.push(TriangleId(t.xy.len() as u32));
            t.xy.push(xy);
            t.z.push([0.5; 3]);
            t.inv_w.push([1.0; 3]);
            t.bary.push([glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z]);
        }
        let mut rows: Vec<u32> = (0..t.len() as u32).rev().collect();
        shuffle(&mut rows);
        let n = t.len() as u32;
        let _ = coherent(&t, &[n - 2, n - 1]);
        let _ = coherent(&t, &rows);
        let mut order = Order::default();
        spatial_order(&t, &rows, &mut order);
        let mut sorted = order.rows.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..t.len() as u32).collect::<Vec<_>>());
    }

    /// A group's box for obvhs is finite with positive extents whatever its rows hold: NaN,
    /// infinite or huge depths, `i32` extreme coordinates; and it spans its rows' pixel boxes.
    #[test]
    fn group_boxes_are_finite_and_positive() {
        let mut t = grid(64, 64, 0);
        let (lo, hi) = (glam::IVec2::splat(i32::MIN), glam::IVec2::splat(i32::MAX));
        let depths = [
            [f32::NAN; 3],
            [f32::NAN, 0.5, f32::NAN],
            [f32::INFINITY, 0.5, 0.25],
            [f32::NEG_INFINITY; 3],
            [-f32::MAX, f32::MAX, 0.0],
            [0.5; 3],
        ];
        let first = t.len() as u32;
        for z in depths {
            for xy in [[lo, hi, glam::IVec2::new(i32::MIN, i32::MAX)], [hi, hi, hi]] {
                t.source.push(TriangleId(t.xy.len() as u32));
                t.xy.push(xy);
                t.z.push(z);
                t.inv_w.push([1.0; 3]);
                t.bary.push([glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z]);
            }
        }
        let extra: Vec<u32> = (first..t.len() as u32).collect();
        let mixed = [0, first];
        let groups = extra
            .chunks(1)
            .chain(extra.chunks(2))
            .chain(extra.chunks(5))
            .chain([&[0, 1, 2][..], &mixed[..]]);
        for rows in groups {
            let b = group_aabb(&t, rows);
            for (l, h) in b.min.to_array().into_iter().zip(b.max.to_array()) {
                assert!(l.is_finite() && h.is_finite() && h > l, "{rows:?}: {b:?}");
            }
        }
        // The grid's first rows: the box holds each row's pixel box.
        let b = group_aabb(&t, &[0, 1, 2]);
        for row in 0..3 {
            let p = Prim::new(&t, row).expect("a grid triangle has area").bbox();
            assert!(
                b.min.x <= p.x0 as f32 && b.min.y <= p.y0 as f32,
                "{b:?} {p:?}"
            );
            assert!(
                b.max.x >= p.x1 as f32 && b.max.y >= p.y1 as f32,
                "{b:?} {p:?}"
            );
        }
    }

    /// The sort key of the pixel-level scan orders depths as `total_cmp` does and gives them
    /// back exactly.
    #[test]
    fn ordered_bits_follow_total_cmp_and_invert() {
        let mut v = vec![
            -f32::MAX,
            -1.0,
            -f32::MIN_POSITIVE,
            -1e-45,
            -0.0,
            0.0,
            1e-45,
            0.25,
            0.5,
            1.0,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        for k in 0..200 {
            v.push((k as f32 * 0.731).sin() * 10f32.powi(k % 7 - 3));
        }
        for &a in &v {
            assert_eq!(from_ordered_bits(ordered_bits(a)).to_bits(), a.to_bits());
            for &b in &v {
                assert_eq!(
                    ordered_bits(a).cmp(&ordered_bits(b)),
                    a.total_cmp(&b),
                    "{a} {b}"
                );
            }
        }
    }

    /// Whatever layout obvhs returns (PLOC order, or reordered by reinsertion and collapse), the
    /// flat tree's leaves are the groups, each once, and children follow their parent.
    #[test]
    fn flatten_partitions_the_groups_for_any_obvhs_layout() {
        let aabbs: Vec<Aabb> = (0..1000)
            .map(|i| {
                let (x, y) = ((i * 37 % 500) as f32, (i * 91 % 300) as f32);
                Aabb::new(Vec3A::new(x, y, 0.0), Vec3A::new(x + 3.0, y + 2.0, 1.0))
            })
            .collect();
        let mut layouts = Vec::new();
        for params in [
            BVH_BUILD,
            BvhBuildParams::fast_build(),
            BvhBuildParams::very_fast_build(),
        ] {
            let bvh = build_bvh2(&aabbs, params, &mut Duration::default());
            layouts.push((
                bvh.children_are_ordered_after_parents,
                bvh.nodes.iter().any(|n| n.prim_count > 1),
            ));
            {
                let nodes = flatten(&bvh);
                let mut seen = vec![0u8; aabbs.len() * GROUP];
                for (i, n) in nodes.iter().enumerate() {
                    if n.is_leaf() {
                        assert_eq!(n.rows().len(), GROUP);
                        for k in n.rows() {
                            seen[k] += 1;
                        }
                    } else {
                        assert!(n.link as usize > i && (n.link as usize) < nodes.len() - 1);
                    }
                }
                assert!(seen.iter().all(|&c| c == 1));
            }
        }
        assert!(layouts.contains(&(true, false)));
        assert!(layouts.iter().any(|&(ordered, multi)| !ordered && multi));
        let empty = build_bvh2(&aabbs[..0], BVH_BUILD, &mut Duration::default());
        assert!(flatten(&empty).is_empty());
    }
}
