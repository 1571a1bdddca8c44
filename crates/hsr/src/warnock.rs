//! Warnock's area subdivision: the viewport is a quadtree of windows; each window is decided when
//! its picture is simple, otherwise split in four, down to single pixels.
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
//! - a one-pixel window takes the nearest candidate at the pixel centre with
//!   [`VisibilityBuffer::closer`] against the cleared background, exactly as the z-buffer does.
//!
//! Every written depth is `setup.depth_at(x, y)` and every written pixel passes the same
//! `closer(depth, row, 1.0, NONE)` test that a cleared z-buffer applies, so the result equals the
//! z-buffer's bit for bit — ids and depths — not only up to the 1e-5 near-tie allowance.
//!
//! # Candidates: BVH or list
//! [`Candidates::List`] is the classic algorithm: a window's candidates are its parent's survivors.
//! [`Candidates::Bvh`] builds one obvhs BVH2 per frame over the screen-space boxes of the triangles
//! (x, y = pixel bbox; z = conservative depth range, refitted after a build over the xy boxes)
//! and answers each window with an overlap query, nearer child first: a node is skipped when it is
//! disjoint from the window or when the nearest surrounding polygon found so far (or inherited from
//! the parent window) lies entirely in front of the node's minimum depth — whole hidden subtrees
//! are never touched. A window hands its children its *frontier* (the first node on each path no
//! larger than the window, or a leaf), so a child's query does not walk the upper tree again; once
//! a window has at most `BVH_TO_LIST` survivors its children filter that list instead, since a
//! frontier's leaves would bring back triangles already known to be outside. Both variants produce
//! the same picture and the same windows; they differ in the work done (and in how fills split
//! between "surround" and "in front", which depends on what the source still offers a window).
//!
//! # Parallelism and bounds
//! Windows with more than [`WarnockConfig::task_pixels`] pixels are processed sequentially from
//! the viewport down; smaller windows become tasks that rayon runs into private buffers, copied
//! back in task order. The quadtree and every decision are the same for any thread count, so the
//! result is bit-identical. Recursion depth is bounded by `log2` of the viewport side (≤ 15 levels
//! for the largest frame); each window does work linear in its candidate count.

use std::ops::Range;

use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use rayon::prelude::*;

use glam::Vec3A;
use prism_core::raster::{PixelRect, TriangleSetup};
use prism_core::{ScreenTriangles, VisibilityBuffer};

/// The most quadtree levels the statistics distinguish (a 16384-pixel side needs 15).
pub const MAX_LEVELS: usize = 16;

/// Where a window's candidate triangles come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Candidates {
    /// An overlap query of the window against a screen-space BVH (obvhs BVH2).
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
}

impl Default for WarnockConfig {
    fn default() -> Self {
        WarnockConfig {
            candidates: Candidates::Bvh,
            record_windows: false,
            parallel: true,
            task_pixels: 4096,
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
    /// A one-pixel window: nearest candidate at the pixel centre.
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
    /// Decisions: one-pixel windows resolved by depth at the centre.
    pub pixel: u64,
    /// Windows subdivided.
    pub subdivided: u64,
    /// Depth evaluations at one-pixel windows.
    pub pixel_depth_tests: u64,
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
                "\"pixel_depth_tests\":{},\"bvh_nodes\":{},\"bvh_nodes_visited\":{},\"bvh_nodes_hidden\":{}}}"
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
    let mut prims: Vec<Prim> = selection
        .iter()
        .filter_map(|&row| Prim::new(tris, row))
        .collect();
    let bvh = match config.candidates {
        Candidates::Bvh => {
            let bvh = build_bvh(&prims);
            // Lay the triangles out in leaf order, so a leaf's triangles are contiguous in memory
            // and `primitive_indices` need not be followed during queries.
            prims = bvh
                .primitive_indices
                .iter()
                .map(|&i| prims[i as usize])
                .collect();
            Some(bvh)
        }
        Candidates::List => None,
    };
    let ctx = Ctx {
        prims: &prims,
        bvh: bvh.as_ref(),
        config,
    };
    let frame = PixelRect::frame(tris.size);
    let mut stats = WarnockStats {
        triangles: prims.len() as u64,
        ..WarnockStats::default()
    };
    stats.bvh_nodes = bvh.as_ref().map_or(0, |b| b.nodes.len() as u64);

    let root_start = match &bvh {
        Some(b) if !b.nodes.is_empty() => Start::Bvh(vec![0]),
        Some(_) => Start::Bvh(Vec::new()),
        None => Start::List(
            (0..prims.len() as u32)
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

    // Phase 3: copy back in task order.
    let width = tris.size.width() as usize;
    for out in &outs {
        let r = out.rect;
        let w = r.width() as usize;
        for (k, y) in (r.y0..r.y1).enumerate() {
            let dst = y as usize * width + r.x0 as usize;
            vis.id[dst..dst + w].copy_from_slice(&out.id[k * w..(k + 1) * w]);
            vis.depth[dst..dst + w].copy_from_slice(&out.depth[k * w..(k + 1) * w]);
        }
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
    zhi: f32,
}

impl Prim {
    fn new(tris: &ScreenTriangles, row: u32) -> Option<Prim> {
        let setup = TriangleSetup::new(tris, row as usize)?;
        if setup.bbox.is_empty() {
            return None;
        }
        let z = tris.z[row as usize];
        let (zmin, zmax) = tris.depth_range(row as usize);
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
            zhi: zmax.max(zlo),
        })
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

/// The screen-space BVH: x, y = the pixel bbox (inclusive pixel indices), z = [zlo, zhi].
///
/// The tree is built over the xy boxes alone (flat in z): the queries are 2D window overlaps, and
/// a Morton order that weighed depth like x and y would cluster far-apart triangles. The depth
/// ranges are then filled in at the leaves and refitted up the tree for the hidden-node test.
fn build_bvh(prims: &[Prim]) -> Bvh2 {
    let boxes: Vec<Aabb> = prims
        .iter()
        .map(|p| {
            let b = p.setup.bbox;
            Aabb::new(
                Vec3A::new(b.x0 as f32, b.y0 as f32, 0.0),
                Vec3A::new((b.x1 - 1) as f32, (b.y1 - 1) as f32, 0.0),
            )
        })
        .collect();
    let mut bvh = obvhs::bvh2::builder::build_bvh2(
        &boxes,
        obvhs::BvhBuildParams::fast_build(),
        &mut std::time::Duration::default(),
    );
    for node in &mut bvh.nodes {
        if node.is_leaf() {
            let first = node.first_index as usize;
            let mut a = *node.aabb();
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for &i in &bvh.primitive_indices[first..first + node.prim_count as usize] {
                lo = lo.min(prims[i as usize].zlo);
                hi = hi.max(prims[i as usize].zhi);
            }
            a.min.z = lo;
            a.max.z = hi;
            node.set_aabb(a);
        }
    }
    bvh.refit_all();
    bvh
}

struct Ctx<'a> {
    prims: &'a [Prim],
    bvh: Option<&'a Bvh2>,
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

/// The BVH variant hands its survivors down as a list once a window has at most this many.
const BVH_TO_LIST: usize = 48;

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
    /// (`self.frontier[parent]`), nearer child first. Appends `w`'s own frontier — the first node
    /// on each path whose box is no larger than `w` (all its descendants are no larger either), or
    /// a leaf — so the children need not walk the upper tree again. Every triangle overlapping a
    /// child overlaps `w`, so it lies under one of these nodes unless hidden or disjoint.
    fn gather_bvh(
        &mut self,
        bvh: &Bvh2,
        w: &PixelRect,
        parent: Range<usize>,
        cull_in: f32,
        best: &mut f32,
    ) {
        let (fx0, fx1, fy0, fy1) = (
            w.x0 as f32,
            (w.x1 - 1) as f32,
            w.y0 as f32,
            (w.y1 - 1) as f32,
        );
        let (ww, wh) = (w.width() as f32, w.height() as f32);
        let mut stack = std::mem::take(&mut self.stack);
        stack.clear();
        // (node, whether an ancestor on its path is already in the new frontier)
        stack.extend(self.frontier[parent].iter().rev().map(|&n| (n, false)));
        while let Some((n, recorded)) = stack.pop() {
            self.stats.bvh_nodes_visited += 1;
            let node = &bvh.nodes[n as usize];
            let a = node.aabb();
            if a.max.x < fx0 || a.min.x > fx1 || a.max.y < fy0 || a.min.y > fy1 {
                continue;
            }
            if best.min(cull_in) < a.min.z {
                self.stats.bvh_nodes_hidden += 1;
                continue;
            }
            let small = a.max.x - a.min.x < ww && a.max.y - a.min.y < wh;
            let record = !recorded && (small || node.is_leaf());
            if record {
                self.frontier.push(n);
            }
            if node.is_leaf() {
                let first = node.first_index as usize;
                for k in first..first + node.prim_count as usize {
                    self.consider(k as u32, w, best);
                }
            } else {
                let (l, r) = (node.first_index, node.first_index + 1);
                let below = recorded || record;
                // Pop the nearer child first so surrounding polygons are found early.
                if bvh.nodes[l as usize].aabb().min.z <= bvh.nodes[r as usize].aabb().min.z {
                    stack.push((r, below));
                    stack.push((l, below));
                } else {
                    stack.push((l, below));
                    stack.push((r, below));
                }
            }
        }
        self.stack = stack;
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
        match (from, self.ctx.bvh) {
            (From::Frontier(range), Some(bvh)) => {
                self.gather_bvh(bvh, &w, range, cull_in, &mut best)
            }
            (From::Frontier(_), None) => {}
            (From::List(range), _) => {
                for i in range {
                    let p = self.arena[i].prim;
                    self.consider(p, &w, &mut best);
                }
            }
        }
        let end = self.arena.len();
        let found = end - start;
        // Drop what the nearest surrounding polygon hides (strictly behind it everywhere).
        let mut keep = start;
        let mut surround = 0usize;
        for j in start..end {
            let e = self.arena[j];
            if best < self.ctx.prims[e.prim as usize].min_depth(&w) {
                self.stats.hidden += 1;
                continue;
            }
            surround += usize::from(e.surround);
            self.arena[keep] = e;
            keep += 1;
        }
        self.arena.truncate(keep);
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
        } else if w.width() == 1 && w.height() == 1 {
            // Every survivor covers the centre (a one-pixel window is surrounded or outside).
            debug_assert_eq!(surround, n);
            let (x, y) = (w.x0, w.y0);
            let (mut bd, mut bid) = (1.0f32, VisibilityBuffer::NONE);
            for e in &self.arena[start..keep] {
                let prim = &self.ctx.prims[e.prim as usize];
                let d = prim.setup.depth_at(x, y);
                if VisibilityBuffer::closer(d, prim.row, bd, bid) {
                    bd = d;
                    bid = prim.row;
                }
            }
            self.stats.pixel_depth_tests += n as u64;
            if bid != VisibilityBuffer::NONE {
                canvas.put(x, y, bid, bd);
            }
            self.record(w, Decision::Pixel);
        } else {
            self.stats.subdivided += 1;
            let limit = u64::from(self.ctx.config.task_pixels);
            // Once few candidates are left, filtering them beats walking the BVH frontier (whose
            // leaves hold triangles that are already outside); the decisions are the same.
            let frontier = bvh_mode && n > BVH_TO_LIST;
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
