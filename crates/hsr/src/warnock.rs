//! Warnock's area subdivision: the viewport is a quadtree of windows; each window is decided when
//! its picture is simple, otherwise split in four, down to pixel-level windows.
//!
//! # Classification
//! Every candidate triangle is classified against a window *exactly*, with the shared integer edge
//! functions of [`TriangleSetup`]. An edge function is linear in the pixel coordinates, so its
//! minimum and maximum over the window's pixel centres are at the four corner centres:
//! - **outside** — some edge's maximum over the corners of (window ∩ triangle bbox) is below its
//!   bias, or the bboxes are disjoint: no pixel centre of the window is covered;
//! - **surrounding** — every edge's minimum over the window corners is at least its bias: every
//!   pixel centre of the window is covered;
//! - **contained** — the triangle's bbox lies within the window (counted on its own for the stats);
//! - **intersecting** — the rest. Contained and intersecting are treated alike by the decisions.
//!
//! # Depth bounds, exactly
//! [`DepthPlane::at`](prism_core::raster::DepthPlane::at) computes
//! `(z0 + dzdx·(x − x0)) + dzdy·(y − y0)` in `f32`. Every operation there is monotonic in its
//! operands (rounding to nearest is monotonic), so for a fixed row the computed depth is monotonic
//! in `x` and for a fixed column monotonic in `y`: its maximum and minimum over a window's pixels
//! are attained at corner pixels, *bit for bit*. A surrounding polygon's maximum depth over a window
//! is therefore the maximum of four `depth_at` calls, and another candidate's minimum is at least
//! the minimum of four calls over (window ∩ its bbox), further clamped from below by its vertex
//! depth range minus a rounding-error bound (`zlo`, see `Prim`). With these bounds:
//! - a surrounding polygon `S` *hides* a candidate `C` over a window when
//!   `max_S < min_C` (strictly; touching bounds decide nothing and the window is split), so `C` is
//!   dropped for the whole subtree;
//! - when one surrounding polygon remains → fill the window with it ("surround fill" if it was
//!   alone, "in-front fill" if it hid others);
//! - nothing remains → background; exactly one non-surrounding candidate remains → rasterise it
//!   clipped to the window ("single");
//! - otherwise a window of at most [`WarnockConfig::pixel_window`] pixels (64 by default) is a
//!   *pixel-level* window ([`Decision::Pixel`]): Warnock's one-pixel rule is applied to each of
//!   its pixels — the nearest candidate at the pixel centre with [`VisibilityBuffer::closer`]
//!   against the cleared background, exactly as the z-buffer does. Here the candidates are
//!   scanned once, nearest depth bound first, with stepped edge functions, and the scan ends when
//!   the next bound lies behind every pixel already resolved (such a candidate cannot be the
//!   nearest anywhere; `pixel_skipped` counts them);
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
//! again) that the descent visits. The tests check `pixel_window` 1 and 64 give identical
//! buffers.
//!
//! Every written depth is `setup.depth_at(x, y)` and every written pixel passes the same
//! `closer(depth, row, 1.0, NONE)` test that a cleared z-buffer applies, so the result equals the
//! z-buffer's bit for bit — ids and depths — not only up to the 1e-5 near-tie allowance.
//!
//! # Candidates: BVH or list
//! [`Candidates::List`] is the classic algorithm: a window's candidates are its parent's survivors,
//! all classified, since the children need the whole list.
//!
//! [`Candidates::Bvh`] builds a BVH per frame with obvhs over the triangles' screen-space boxes
//! (x, y the pixel bbox, z the depth range), with its cheapest settings (`fastest_build`: PLOC
//! with the minimum search radius, no reinsertion, no collapse; the build's buffers are kept
//! between frames, see `BUILDER`). The tree is converted into a flat layout for the traversal:
//! subtrees of at most four triangles become leaves, the triangles are set up in the leaf
//! order (a leaf's triangles are contiguous), and each node holds an integer rect refitted from
//! the set-up bboxes and the smallest depth bound below it. Its
//! advantage is that a window need not look at everything:
//! - *phase A*: only a triangle whose bbox contains the window can surround it, and then every
//!   ancestor's box contains the window too, so walking the few nodes that contain the window
//!   finds every surrounding triangle and the exact nearest surrounding depth first;
//! - *phase B*: the nodes overlapping the window are walked nearer child first, subtrees whose
//!   smallest depth bound lies behind the nearest surrounding polygon (the window's or the
//!   parent's) are skipped whole, and — in windows larger than `BVH_FULL_PIXELS` (1024), which
//!   will be split whatever else they hold — the walk stops at the second survivor. Profiling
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
//! Triangle setup runs on rayon; the obvhs build is sequential (its `parallel` feature is off
//! in the workspace, and measured no faster on two cores). Windows with more than
//! [`WarnockConfig::task_pixels`] pixels are processed sequentially from the viewport down; smaller
//! windows become tasks that rayon runs into private buffers, copied back row by row (tasks are
//! disjoint). The quadtree and every decision are the same for any thread count, so the
//! result is bit-identical. Recursion depth is bounded by `log2` of the viewport side (≤ 15 levels
//! for the largest frame); each window does work linear in its candidate count.

use std::cell::RefCell;
use std::ops::Range;

use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::PlocBuilder;
use rayon::prelude::*;

use prism_core::raster::{DepthPlane, EdgeFn, PixelRect, SUBPIXEL_BITS, TriangleSetup};
use prism_core::{ScreenTriangles, VisibilityBuffer};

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
    /// sequentially. Any value gives the same picture.
    pub task_pixels: u32,
    /// Pixel-level windows: a window of at most this many pixels that still has two or more
    /// candidates is resolved pixel by pixel ([`Decision::Pixel`]) instead of being split
    /// further. 1 is the classic descent to single pixels; any value gives the same picture
    /// (see the module docs), larger ones visit fewer windows. 0 counts as 1.
    pub pixel_window: u32,
}

impl Default for WarnockConfig {
    fn default() -> Self {
        WarnockConfig {
            candidates: Candidates::Bvh,
            record_windows: false,
            parallel: true,
            task_pixels: 4096,
            pixel_window: 64,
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
    /// Triangles set up (selected rows with area and at least one bbox pixel).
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
    /// resolved there.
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
    vis.clear(tris.size);
    let (prims, mut bvh) = match config.candidates {
        Candidates::Bvh => {
            // obvhs builds over the rows' screen-space boxes; the triangles are then set up
            // straight in its leaf order (`primitive_indices`), so a leaf's triangles are
            // contiguous in memory and no table is reordered afterwards.
            let aabb = |&row: &u32| screen_aabb(tris, row);
            let aabbs: Vec<Aabb> = if config.parallel {
                selection.par_iter().with_min_len(4096).map(aabb).collect()
            } else {
                selection.iter().map(aabb).collect()
            };
            let (rows, nodes) = BUILDER.with_borrow_mut(|(builder, bvh2)| {
                builder.build_with_bvh(
                    bvh2,
                    BVH_BUILD.ploc_search_distance,
                    &aabbs,
                    (0..aabbs.len() as u32).collect(),
                    BVH_BUILD.sort_precision,
                    BVH_BUILD.search_depth_threshold,
                );
                let flat = flatten(bvh2, selection);
                if bvh2.nodes.len() > 2 * BUILDER_KEEP {
                    // Do not hold on to a very large frame's buffers.
                    *builder = PlocBuilder::new();
                    *bvh2 = Bvh2::default();
                }
                flat
            });
            (setup_prims(tris, &rows, config.parallel), Some(nodes))
        }
        Candidates::List => (setup_prims(tris, selection, config.parallel), None),
    };
    let boxes: Vec<PixelRect>;
    if let Some(nodes) = &mut bvh {
        let zlo: Vec<f32>;
        (boxes, zlo) = prims.iter().map(|p| (p.setup.bbox, p.zlo)).unzip();
        refit(nodes, &boxes, &zlo);
    } else {
        boxes = prims.iter().map(|p| p.setup.bbox).collect();
    }
    let ctx = Ctx {
        prims: &prims,
        boxes: &boxes,
        bvh: bvh.as_deref(),
        config,
    };
    let frame = PixelRect::frame(tris.size);
    let mut stats = WarnockStats {
        triangles: prims.iter().filter(|p| !p.setup.bbox.is_empty()).count() as u64,
        ..WarnockStats::default()
    };
    stats.bvh_nodes = bvh.as_ref().map_or(0, |b| b.len() as u64);

    let root_start = match &bvh {
        Some(b) if !b.is_empty() => Start::Bvh(vec![0]),
        Some(_) => Start::Bvh(Vec::new()),
        None => Start::List(
            (0..prims.len() as u32)
                .filter(|&p| !prims[p as usize].setup.bbox.is_empty())
                .map(|prim| Entry {
                    prim,
                    surround: false,
                })
                .collect(),
        ),
    };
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
        let (id, depth) = (&mut vis.id[..], &mut vis.depth[..]);
        let mut canvas = Canvas {
            rect: frame,
            id,
            depth,
        };
        worker.window(&mut canvas, frame, 0, from, f32::INFINITY, Some(&mut tasks));
        stats.add(&worker.stats);
    }

    // Phase 2: the small windows, in parallel, into private buffers.
    let run = |task: Task| -> TaskOut {
        let (mut worker, from) = Worker::new(&ctx, task.start);
        let n = pixels(&task.rect) as usize;
        let (mut id, mut depth) = (vec![VisibilityBuffer::NONE; n], vec![1.0f32; n]);
        let mut canvas = Canvas {
            rect: task.rect,
            id: &mut id,
            depth: &mut depth,
        };
        worker.window(&mut canvas, task.rect, task.level, from, task.cull, None);
        TaskOut {
            rect: task.rect,
            id,
            depth,
            stats: worker.stats,
        }
    };
    let outs: Vec<TaskOut> = if config.parallel {
        tasks.into_par_iter().map(run).collect()
    } else {
        tasks.into_iter().map(run).collect()
    };

    // Phase 3: copy back (tasks are disjoint, so rows can be filled in parallel) and add up the
    // statistics in task order.
    let width = tris.size.width() as usize;
    let copy_row = |y: usize, id: &mut [u32], depth: &mut [f32]| {
        let y = y as i32;
        for out in outs.iter().filter(|o| o.rect.y0 <= y && y < o.rect.y1) {
            let r = out.rect;
            let (w, k) = (r.width() as usize, (y - r.y0) as usize);
            let x0 = r.x0 as usize;
            id[x0..x0 + w].copy_from_slice(&out.id[k * w..(k + 1) * w]);
            depth[x0..x0 + w].copy_from_slice(&out.depth[k * w..(k + 1) * w]);
        }
    };
    if config.parallel {
        vis.id
            .par_chunks_mut(width)
            .zip(vis.depth.par_chunks_mut(width))
            .enumerate()
            .for_each(|(y, (id, depth))| copy_row(y, id, depth));
    } else {
        for (y, (id, depth)) in vis
            .id
            .chunks_mut(width)
            .zip(vis.depth.chunks_mut(width))
            .enumerate()
        {
            copy_row(y, id, depth);
        }
    }
    for out in &outs {
        stats.add(&out.stats);
    }
    stats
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

/// A selected triangle ready for classification.
#[derive(Clone, Copy, Debug)]
struct Prim {
    setup: TriangleSetup,
    row: u32,
    /// A lower bound on `setup.depth_at(x, y)` at every pixel centre the triangle covers: the
    /// smallest vertex depth minus a generous bound on the rounding of the plane's `f32`
    /// coefficients and of its evaluation. The true plane at a covered centre is a convex
    /// combination of the vertex depths (the edge values are non-negative and sum to `area2`).
    zlo: f32,
}

impl Prim {
    fn new(tris: &ScreenTriangles, row: u32) -> Option<Prim> {
        let setup = TriangleSetup::new(tris, row as usize)?;
        if setup.bbox.is_empty() {
            return None;
        }
        let z = tris.z[row as usize];
        let (zmin, _) = tris.depth_range(row as usize);
        let d = setup.depth;
        let (bw, bh) = (
            f64::from(setup.bbox.width()),
            f64::from(setup.bbox.height()),
        );
        let af = setup.area2 as f64;
        // Rounding of z0, dzdx, dzdy to f32 and of the three f32 operations: a few ulps of the
        // magnitudes involved; rounding of the f64 sums that produced them: a few f64 ulps of the
        // sums of absolute terms. Both are over-estimated by large factors.
        let f32_part =
            (f64::from(d.z0).abs() + f64::from(d.dzdx).abs() * bw + f64::from(d.dzdy).abs() * bh)
                * 2f64.powi(-19);
        let e0 = setup.edge.map(|e| e.eval(setup.bbox.x0, setup.bbox.y0));
        let mut abs_terms = 0.0;
        for ((zi, ei), e) in z.iter().zip(e0).zip(&setup.edge) {
            let zi = f64::from(*zi).abs();
            abs_terms += (ei as f64).abs() * zi
                + (e.a as f64).abs() * zi * bw
                + (e.b as f64).abs() * zi * bh;
        }
        let f64_part = abs_terms / af * 2f64.powi(-40);
        // The last term covers rounding `zlo` itself to f32.
        let err = f32_part + f64_part + f64::from(zmin).abs() * 2f64.powi(-21) + 1e-12;
        let zlo64 = f64::from(zmin) - err;
        let zlo =
            if zlo64.is_finite() && d.z0.is_finite() && d.dzdx.is_finite() && d.dzdy.is_finite() {
                zlo64 as f32
            } else {
                -f32::MAX
            };
        Some(Prim {
            setup,
            row,
            zlo: zlo.max(-f32::MAX),
        })
    }

    /// An entry for a row that covers no pixel centre: empty bbox, outside every window.
    fn dead(row: u32) -> Prim {
        let edge = EdgeFn {
            a: 0,
            b: 0,
            c: 0,
            bias: 1,
        };
        Prim {
            setup: TriangleSetup {
                edge: [edge; 3],
                area2: 0,
                bbox: PixelRect::default(),
                depth: DepthPlane {
                    x0: 0,
                    y0: 0,
                    z0: 1.0,
                    dzdx: 0.0,
                    dzdy: 0.0,
                },
                inv_w: [1.0; 3],
                ccw: false,
            },
            row,
            zlo: f32::INFINITY,
        }
    }

    /// Exact class against window `w` (non-empty).
    #[inline]
    fn classify(&self, w: &PixelRect) -> Class {
        let b = self.setup.bbox;
        let r = intersect(&b, w);
        if r.is_empty() {
            return Class::Outside;
        }
        let mut surround = true;
        for e in &self.setup.edge {
            // Max over the corners of window ∩ bbox: if below the bias, no covered centre.
            let (ax0, ax1) = (e.a * i64::from(r.x0), e.a * i64::from(r.x1 - 1));
            let (by0, by1) = (e.b * i64::from(r.y0), e.b * i64::from(r.y1 - 1));
            if e.c + ax0.max(ax1) + by0.max(by1) < e.bias {
                return Class::Outside;
            }
            if surround {
                let (wx0, wx1) = (e.a * i64::from(w.x0), e.a * i64::from(w.x1 - 1));
                let (wy0, wy1) = (e.b * i64::from(w.y0), e.b * i64::from(w.y1 - 1));
                if e.c + wx0.min(wx1) + wy0.min(wy1) < e.bias {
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
        let s = &self.setup;
        let c = [
            s.depth_at(w.x0, w.y0),
            s.depth_at(w.x1 - 1, w.y0),
            s.depth_at(w.x0, w.y1 - 1),
            s.depth_at(w.x1 - 1, w.y1 - 1),
        ];
        if c.iter().any(|v| v.is_nan()) {
            f32::INFINITY
        } else {
            c[0].max(c[1]).max(c[2]).max(c[3])
        }
    }

    /// A lower bound of `depth_at` over the pixels of `w` the triangle covers.
    #[inline]
    fn min_depth(&self, w: &PixelRect) -> f32 {
        let s = &self.setup;
        let r = intersect(&s.bbox, w);
        if r.is_empty() {
            return f32::INFINITY;
        }
        let c = [
            s.depth_at(r.x0, r.y0),
            s.depth_at(r.x1 - 1, r.y0),
            s.depth_at(r.x0, r.y1 - 1),
            s.depth_at(r.x1 - 1, r.y1 - 1),
        ];
        if c.iter().any(|v| v.is_nan()) {
            return self.zlo;
        }
        c[0].min(c[1]).min(c[2]).min(c[3]).max(self.zlo)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    Outside,
    Surrounding,
    Contained,
    Intersecting,
}

/// The obvhs build settings: `fastest_build` — PLOC with the minimum search radius, no
/// reinsertion, one triangle per leaf and no collapse. The windows' queries are 2D overlaps whose
/// cost is dominated by the triangles they classify, which barely depends on the tree's quality
/// (see the example `warnock_timing`), so the cheapest build wins; [`flatten`] merges the small
/// subtrees into leaves.
const BVH_BUILD: BvhBuildParams = BvhBuildParams::fastest_build();

/// Frames up to this many triangles leave obvhs's buffers in [`BUILDER`] for the next one.
const BUILDER_KEEP: usize = 1 << 18;

thread_local! {
    /// obvhs's PLOC builder and tree, kept between frames on each thread (up to
    /// [`BUILDER_KEEP`] triangles, about 250 bytes each): allocated afresh every frame, their
    /// buffers are new pages the kernel faults in and clears, which profiling showed costing
    /// about as much as the build itself. Only the buffers are reused; every build starts over.
    static BUILDER: RefCell<(PlocBuilder, Bvh2)> =
        RefCell::new((PlocBuilder::new(), Bvh2::default()));
}

/// A row's screen-space box for the obvhs build: x and y span its pixel bbox (whole pixels, the
/// same rounding as [`TriangleSetup`], unclamped), z its depth range. Every extent is made
/// positive (obvhs normalises each axis by the scene's extent, which must not be zero) and
/// non-finite values are replaced, so the build never sees NaN. The box only shapes the tree:
/// the flat nodes are refitted from the set-up triangles ([`flatten`], [`refit`]).
fn screen_aabb(tris: &ScreenTriangles, row: u32) -> Aabb {
    let xy = &tris.xy[row as usize];
    let (mut lo, mut hi) = (xy[0], xy[0]);
    for v in &xy[1..] {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let one = 1i64 << SUBPIXEL_BITS;
    let first = |m: i32| (i64::from(m) - one / 2 + one - 1).div_euclid(one) as f32;
    let last = |m: i32| ((i64::from(m) - one / 2).div_euclid(one) + 1) as f32;
    let (x0, y0) = (first(lo.x), first(lo.y));
    let (x1, y1) = (last(hi.x).max(x0 + 1.0), last(hi.y).max(y0 + 1.0));
    let (z0, z1) = tris.depth_range(row as usize);
    let (z0, z1) = if z0.is_finite() && z1.is_finite() {
        (z0, z1)
    } else {
        (0.0, 1.0)
    };
    Aabb::new(
        Vec3A::new(x0, y0, z0),
        Vec3A::new(x1, y1, z1.max(z0) + (1.0 + z1.abs()) * 2f32.powi(-12)),
    )
}

/// The flat traversal layout of an obvhs tree, and the rows in its leaf order.
///
/// The obvhs nodes are walked depth first from the root; a subtree with at most [`LEAF_SIZE`]
/// triangles (or an obvhs leaf) becomes one flat leaf whose rows are appended to the order
/// (`selection[primitive_indices[..]]` of its obvhs leaves, left to right), so a flat leaf's
/// triangles are `first..first + count` of that order. An inner node's two children are
/// allocated next to each other, after it. This merges the bottom levels of the obvhs tree the
/// way its collapse pass would (which costs more than the whole PLOC build here) without
/// changing its topology above them. The rects and depth bounds are filled in by [`refit`].
/// Returns no nodes for an empty tree.
fn flatten(bvh: &Bvh2, selection: &[u32]) -> (Vec<u32>, Vec<Node>) {
    let mut rows = Vec::with_capacity(selection.len());
    let mut nodes = Vec::new();
    if bvh.nodes.is_empty() || selection.is_empty() {
        return (rows, nodes);
    }
    // Triangles below each reachable node, children before parents: PLOC places children after
    // their parent, so a backwards pass over the array does; otherwise a pre-order of the
    // reachable nodes walked backwards. Bounded: a well-formed tree reaches each node once.
    let mut count = vec![0u32; bvh.nodes.len()];
    let mut count_node = |n: u32| {
        let b = &bvh.nodes[n as usize];
        count[n as usize] = if b.prim_count > 0 {
            b.prim_count
        } else {
            count[b.first_index as usize].saturating_add(count[b.first_index as usize + 1])
        };
    };
    if bvh.children_are_ordered_after_parents {
        (0..bvh.nodes.len() as u32).rev().for_each(&mut count_node);
    } else {
        let mut order = Vec::with_capacity(bvh.nodes.len());
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            if order.len() >= bvh.nodes.len() {
                debug_assert!(false, "malformed obvhs tree");
                break;
            }
            order.push(n);
            let b = &bvh.nodes[n as usize];
            if b.prim_count == 0 {
                stack.push(b.first_index);
                stack.push(b.first_index + 1);
            }
        }
        order.into_iter().rev().for_each(&mut count_node);
    }
    // (obvhs node, flat node); the right child is pushed first so rows follow the tree left to
    // right.
    nodes.push(Node::EMPTY);
    let mut todo = vec![(0u32, 0usize)];
    let mut below = Vec::new();
    while let Some((n, at)) = todo.pop() {
        let b = &bvh.nodes[n as usize];
        if b.prim_count > 0 || count[n as usize] as usize <= LEAF_SIZE {
            let first = rows.len() as u32;
            below.clear();
            below.push(n);
            while let Some(m) = below.pop() {
                let c = &bvh.nodes[m as usize];
                if c.prim_count > 0 {
                    let (f, k) = (c.first_index as usize, c.prim_count as usize);
                    rows.extend(
                        bvh.primitive_indices[f..f + k]
                            .iter()
                            .map(|&i| selection[i as usize]),
                    );
                } else {
                    below.push(c.first_index + 1);
                    below.push(c.first_index);
                }
            }
            nodes[at].first = first;
            nodes[at].count = rows.len() as u32 - first;
        } else {
            let left = nodes.len();
            nodes.push(Node::EMPTY);
            nodes.push(Node::EMPTY);
            nodes[at].first = left as u32;
            nodes[at].count = 0;
            todo.push((b.first_index + 1, left + 1));
            todo.push((b.first_index, left));
        }
    }
    (rows, nodes)
}

/// Fills in the flat nodes' integer rects (inclusive) and smallest `zlo` from the set-up
/// triangles (`boxes` and `zlo` of the prims in the leaf order of [`flatten`], packed so the pass
/// streams 20 bytes a triangle; dead rows add nothing to a box). Children come after their
/// parent, so a backwards pass refits children first.
fn refit(nodes: &mut [Node], boxes: &[PixelRect], zlo: &[f32]) {
    for i in (0..nodes.len()).rev() {
        let n = nodes[i];
        let (first, count) = (n.first as usize, n.count as usize);
        nodes[i] = if count > 0 {
            let mut node = Node {
                first: n.first,
                count: n.count,
                ..Node::EMPTY
            };
            for (r, &z) in boxes[first..first + count]
                .iter()
                .zip(&zlo[first..first + count])
            {
                if r.is_empty() {
                    continue;
                }
                node.x0 = node.x0.min(r.x0);
                node.y0 = node.y0.min(r.y0);
                node.x1 = node.x1.max(r.x1 - 1);
                node.y1 = node.y1.max(r.y1 - 1);
                node.zmin = node.zmin.min(z);
            }
            node
        } else {
            let (l, r) = (nodes[first], nodes[first + 1]);
            Node {
                x0: l.x0.min(r.x0),
                y0: l.y0.min(r.y0),
                x1: l.x1.max(r.x1),
                y1: l.y1.max(r.y1),
                zmin: l.zmin.min(r.zmin),
                first: n.first,
                count: 0,
            }
        };
    }
}

/// Triangles per flat BVH leaf, at most (unless an obvhs leaf holds more).
const LEAF_SIZE: usize = 4;

/// Sets up `rows` of `tris`, in order (in parallel when allowed; `collect` keeps the order). A
/// row that covers no pixel centre becomes a dead entry with an empty bbox — outside every
/// window, in no list and in no BVH box — so the table is written in place, without filtering.
fn setup_prims(tris: &ScreenTriangles, rows: &[u32], parallel: bool) -> Vec<Prim> {
    let make = |&row: &u32| Prim::new(tris, row).unwrap_or(Prim::dead(row));
    if parallel {
        rows.par_iter().with_min_len(1024).map(make).collect()
    } else {
        rows.iter().map(make).collect()
    }
}

/// A flat binary BVH node: inclusive pixel rect, smallest `zlo` below it; a leaf holds `count > 0`
/// triangles from `first` (in leaf order), an inner node has children `first` and `first + 1`.
#[derive(Clone, Copy, Debug)]
struct Node {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
    zmin: f32,
    first: u32,
    count: u32,
}

impl Node {
    /// An empty box (min > max) with no triangles.
    const EMPTY: Node = Node {
        x0: i32::MAX,
        y0: i32::MAX,
        x1: i32::MIN,
        y1: i32::MIN,
        zmin: f32::INFINITY,
        first: 0,
        count: 0,
    };
}

struct Ctx<'a> {
    prims: &'a [Prim],
    /// `prims[i].setup.bbox`, packed: most candidates of a window are rejected by their bbox
    /// alone, and 16 bytes a triangle stay in cache where the whole setup would not.
    boxes: &'a [PixelRect],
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

struct TaskOut {
    rect: PixelRect,
    id: Vec<u32>,
    depth: Vec<f32>,
    stats: WarnockStats,
}

/// Pixels a worker writes: `rect` of the frame, row-major.
struct Canvas<'a> {
    rect: PixelRect,
    id: &'a mut [u32],
    depth: &'a mut [f32],
}

impl Canvas<'_> {
    #[inline]
    fn put(&mut self, x: i32, y: i32, row: u32, depth: f32) {
        // The test a cleared z-buffer applies: depth ≤ 1.0 (and not NaN) wins over background.
        if VisibilityBuffer::closer(depth, row, 1.0, VisibilityBuffer::NONE) {
            let i = (y - self.rect.y0) as usize * self.rect.width() as usize
                + (x - self.rect.x0) as usize;
            self.id[i] = row;
            self.depth[i] = depth;
        }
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
    /// Scratch: a pixel-level window's candidates sorted by depth bound.
    order: Vec<(f32, Entry)>,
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
        match prim.classify(w) {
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
        let bbox_contains =
            |b: &PixelRect| b.x0 <= w.x0 && b.y0 <= w.y0 && b.x1 >= w.x1 && b.y1 >= w.y1;
        let start = self.arena.len();
        let mut visited = 0u64;
        let mut stack = std::mem::take(&mut self.stack);

        // Phase A: the triangles whose bbox contains the window (all surrounding ones among them).
        stack.clear();
        stack.extend(self.frontier[parent.clone()].iter().map(|&n| (n, false)));
        while let Some((n, _)) = stack.pop() {
            visited += 1;
            let node = nodes[n as usize];
            if node.x0 > wx0 || node.x1 < wx1 || node.y0 > wy0 || node.y1 < wy1 {
                continue;
            }
            if cull_in < node.zmin {
                self.stats.bvh_nodes_hidden += 1;
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                let leaf = &boxes[first..first + node.count as usize];
                for (k, b) in (first..).zip(leaf) {
                    if bbox_contains(b) {
                        self.consider(k as u32, w, best);
                    }
                }
            } else {
                stack.push((node.first, false));
                stack.push((node.first + 1, false));
            }
        }
        let mut found = self.arena.len() - start;
        let mut keep = start;
        for j in start..self.arena.len() {
            let e = self.arena[j];
            if *best < f32::INFINITY && *best < prims[e.prim as usize].min_depth(w) {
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
        stack.extend(self.frontier[parent].iter().rev().map(|&n| (n, false)));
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
            if node.x1 < wx0 || node.x0 > wx1 || node.y1 < wy0 || node.y0 > wy1 {
                continue;
            }
            if cull < node.zmin {
                self.stats.bvh_nodes_hidden += 1;
                continue;
            }
            let small = node.x1 - node.x0 < ww && node.y1 - node.y0 < wh;
            let leaf = node.count > 0;
            let record = !recorded && (small || leaf);
            if record {
                self.frontier.push(n);
            }
            if leaf {
                let first = node.first as usize;
                for k in first..first + node.count as usize {
                    let b = &boxes[k];
                    if bbox_contains(b) {
                        continue; // phase A's
                    }
                    if intersect(b, w).is_empty() {
                        self.stats.outside += 1;
                        continue;
                    }
                    let prim = &prims[k];
                    let class = prim.classify(w);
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
                    if best < f32::INFINITY && best < prim.min_depth(w) {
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
                let (l, r) = (node.first, node.first + 1);
                let below = recorded || record;
                // Pop the nearer child first: its triangles are the likelier survivors.
                if nodes[l as usize].zmin <= nodes[r as usize].zmin {
                    stack.push((r, below));
                    stack.push((l, below));
                } else {
                    stack.push((l, below));
                    stack.push((r, below));
                }
            }
        }
        self.stats.bvh_nodes_visited += visited;
        self.stack = stack;
        (found, complete)
    }

    /// The pixel-level rule at every pixel of a small window: each pixel takes the nearest
    /// survivor covering its centre ([`VisibilityBuffer::closer`], against the cleared
    /// background), exactly as a one-pixel window would. The survivors are scanned one after
    /// another into the (still cleared) window of the canvas; `closer` is a strict total order on
    /// the candidates that can win, so the order of the scan does not matter.
    fn resolve_pixels(&mut self, canvas: &mut Canvas<'_>, w: &PixelRect, survivors: Range<usize>) {
        let stride = canvas.rect.width() as usize;
        let mut tests = 0u64;
        // The largest depth now in the window (background counts as 1.0): a candidate whose
        // depth lower bound exceeds it cannot be the nearest at any pixel, so it is skipped.
        // Refreshed every four scanned candidates; the scan goes in increasing bound order, so
        // the first candidate behind it ends the scan. A skipped candidate's depth at any pixel
        // it covers is at least its bound, strictly more than the depth there, so it would lose
        // `closer` (no tie on equal depths) — the result is the same as scanning everything.
        let (mut far, mut dirty) = (f32::INFINITY, 0u32);
        let (cx0, cy0) = (
            (w.x0 - canvas.rect.x0) as usize,
            (w.y0 - canvas.rect.y0) as usize,
        );
        let (ww, wh) = (w.width() as usize, w.height() as usize);
        // Nearest lower bound first, so the far test can end the scan.
        let mut order = std::mem::take(&mut self.order);
        order.clear();
        order.extend(
            self.arena[survivors]
                .iter()
                .map(|e| (self.ctx.prims[e.prim as usize].zlo, *e)),
        );
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.prim.cmp(&b.1.prim)));
        for (k, &(zlo, e)) in order.iter().enumerate() {
            if dirty >= 4 {
                far = (cy0..cy0 + wh)
                    .flat_map(|y| &canvas.depth[y * stride + cx0..y * stride + cx0 + ww])
                    .fold(f32::NEG_INFINITY, |m, &d| m.max(d));
                dirty = 0;
            }
            if zlo > far {
                // This and every later candidate (larger bounds) lie behind the whole window.
                self.stats.pixel_skipped += (order.len() - k) as u64;
                break;
            }
            dirty += 1;
            let prim = &self.ctx.prims[e.prim as usize];
            let s = &prim.setup;
            let r = intersect(&s.bbox, w);
            let [e0, e1, e2] = s.edge;
            for y in r.y0..r.y1 {
                let base = (y - canvas.rect.y0) as usize * stride;
                // The exact edge values, stepped along the row (`EdgeFn::eval` is `a·x + b·y + c`).
                let (mut v0, mut v1, mut v2) =
                    (e0.eval(r.x0, y), e1.eval(r.x0, y), e2.eval(r.x0, y));
                for x in r.x0..r.x1 {
                    let inside = e.surround || (v0 >= e0.bias && v1 >= e1.bias && v2 >= e2.bias);
                    v0 += e0.a;
                    v1 += e1.a;
                    v2 += e2.a;
                    if inside {
                        let d = s.depth_at(x, y);
                        tests += 1;
                        let i = base + (x - canvas.rect.x0) as usize;
                        if VisibilityBuffer::closer(d, prim.row, canvas.depth[i], canvas.id[i]) {
                            canvas.depth[i] = d;
                            canvas.id[i] = prim.row;
                        }
                    }
                }
            }
        }
        self.stats.pixel_depth_tests += tests;
        self.order = order;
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
                if best < self.ctx.prims[e.prim as usize].min_depth(&w) {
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
                for y in w.y0..w.y1 {
                    for x in w.x0..w.x1 {
                        canvas.put(x, y, prim.row, prim.setup.depth_at(x, y));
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
                let r = intersect(&prim.setup.bbox, &w);
                for y in r.y0..r.y1 {
                    for x in r.x0..r.x1 {
                        if prim.setup.covers(x, y) {
                            canvas.put(x, y, prim.row, prim.setup.depth_at(x, y));
                        }
                    }
                }
                self.record(w, Decision::Single);
            }
        } else if pixels(&w) <= pixel_window {
            self.resolve_pixels(canvas, &w, start..keep);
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
    use std::time::Duration;

    /// Whatever layout obvhs returns (PLOC order, or reordered by reinsertion and collapse), the
    /// flat tree's leaves partition the rows and children follow their parent.
    #[test]
    fn flatten_partitions_the_rows_for_any_obvhs_layout() {
        let aabbs: Vec<Aabb> = (0..1000)
            .map(|i| {
                let (x, y) = ((i * 37 % 500) as f32, (i * 91 % 300) as f32);
                Aabb::new(Vec3A::new(x, y, 0.0), Vec3A::new(x + 3.0, y + 2.0, 1.0))
            })
            .collect();
        let selection: Vec<u32> = (0..1000).map(|i| 2 * i + 1).collect();
        let mut layouts = Vec::new();
        for params in [
            BVH_BUILD,
            BvhBuildParams::fast_build(),
            BvhBuildParams::very_fast_build(),
        ] {
            let bvh = build_bvh2(&aabbs, params, &mut Duration::default());
            layouts.push(bvh.children_are_ordered_after_parents);
            let (rows, nodes) = flatten(&bvh, &selection);
            let mut sorted = rows.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, selection);
            let mut seen = vec![0u8; rows.len()];
            for (i, n) in nodes.iter().enumerate() {
                if n.count > 0 {
                    for k in n.first..n.first + n.count {
                        seen[k as usize] += 1;
                    }
                } else {
                    assert!(n.first as usize > i && (n.first as usize) < nodes.len() - 1);
                }
            }
            assert!(seen.iter().all(|&c| c == 1));
        }
        assert!(layouts.contains(&true) && layouts.contains(&false));
        assert!(
            flatten(
                &build_bvh2(&aabbs[..0], BVH_BUILD, &mut Duration::default()),
                &[]
            )
            .1
            .is_empty()
        );
    }
}
