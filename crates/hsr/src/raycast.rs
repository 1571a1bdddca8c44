//! Ray casting: one primary ray per pixel centre against a BVH of the *world-space* source
//! triangles — different code from every raster algorithm, reaching (nearly) the same answer, so
//! it serves as an independent oracle.
//!
//! The pixel centre is unprojected through the inverse view-projection (in `f64`) at clip depth 0
//! (the near plane) and 1 (the far plane); the ray is the segment between the two points,
//! `P(t) = near + t·(far − near)` with `t ∈ [0, 1]`. That is a ray from the eye for a perspective
//! camera and a ray along the view direction for a parallel one, and hits in front of the near
//! plane (`t < 0`) or beyond the far plane (`t > 1`) are misses, like clipping.
//!
//! The triangles tested are the source triangles (`tris.source`) of the selected rows, with their
//! scene positions; the BVH is an obvhs BVH2 over their boxes (slightly padded so the `f32` box
//! test never rejects what the `f64` triangle test would hit). The triangle test is Möller–Trumbore
//! in `f64`, double-sided (the selection already says which faces take part). The nearest hit
//! wins; equal `t` goes to the source whose lowest selected row is lower.
//!
//! What is written: the id is the ScreenTriangles row of the hit source — the selected row of that
//! source whose setup covers the pixel (clipped pieces), else its lowest selected row. The depth is
//! **the hit point projected to clip depth `z / w`** (in `f64`, stored as `f32`), not the row's
//! depth plane: an independent measurement, which differs from `TriangleSetup::depth_at` by
//! rounding only.
//!
//! Rows of pixels run in parallel with rayon; every pixel is computed independently, so the result
//! is the same for any thread count.
//!
//! The contract with the raster algorithms (near ties, intersection lines, edges) assumes the
//! geometry stage's pieces are the exact ones up to snapping. The stage clips in `f32` clip
//! space, so a triangle whose vertices differ by many orders of magnitude (the `render` fuzz
//! target's raw `f32` positions: one vertex near 1e38, another near 1e-38) can have pieces
//! pixels away from the exact clipped shape, which ray casting, in `f64` world space, does
//! not share; there the two answers may differ anywhere.

use glam::{DMat4, DVec3, DVec4, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use rayon::prelude::*;

use prism_core::raster::TriangleSetup;
use prism_core::{Camera, Scene, ScreenTriangles, VisibilityBuffer};

/// Options for [`render_into`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RaycastConfig {
    /// Trace rows of pixels with rayon (the result is the same either way).
    pub parallel: bool,
}

impl Default for RaycastConfig {
    fn default() -> Self {
        RaycastConfig { parallel: true }
    }
}

/// What the ray caster did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RaycastStats {
    /// Source triangles in the BVH.
    pub triangles: u64,
    /// BVH nodes.
    pub bvh_nodes: u64,
    /// Rays cast (one per pixel).
    pub rays: u64,
    /// Rays that hit a triangle.
    pub hits: u64,
    /// BVH nodes visited.
    pub nodes_visited: u64,
    /// Ray–triangle tests.
    pub triangles_tested: u64,
}

impl RaycastStats {
    fn add(&mut self, o: &RaycastStats) {
        self.rays += o.rays;
        self.hits += o.hits;
        self.nodes_visited += o.nodes_visited;
        self.triangles_tested += o.triangles_tested;
    }

    /// The statistics as one JSON object.
    #[must_use]
    pub fn json(&self) -> String {
        format!(
            "{{\"triangles\":{},\"bvh_nodes\":{},\"rays\":{},\"hits\":{},\"nodes_visited\":{},\"triangles_tested\":{}}}",
            self.triangles,
            self.bvh_nodes,
            self.rays,
            self.hits,
            self.nodes_visited,
            self.triangles_tested
        )
    }
}

/// Casts the rows in `selection` of `tris` (made from `scene` by `camera`) into a new buffer.
///
/// # Panics
/// If a selected row is out of range, or its source triangle is not in `scene`.
#[must_use]
pub fn render(
    scene: &Scene,
    camera: &Camera,
    tris: &ScreenTriangles,
    selection: &[u32],
    config: &RaycastConfig,
) -> (VisibilityBuffer, RaycastStats) {
    let mut vis = VisibilityBuffer::new(tris.size);
    let stats = render_into(scene, camera, tris, selection, &mut vis, config);
    (vis, stats)
}

/// One source triangle to intersect.
struct Source {
    p: [DVec3; 3],
    /// Its selected rows, ascending (several for a clipped triangle).
    rows: Vec<u32>,
}

/// Casts the rows in `selection` of `tris` (made from `scene` by `camera`) into `vis` (cleared first).
///
/// # Panics
/// If a selected row is out of range, or its source triangle is not in `scene`.
pub fn render_into(
    scene: &Scene,
    camera: &Camera,
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
    config: &RaycastConfig,
) -> RaycastStats {
    vis.clear(tris.size);
    let mut pairs: Vec<(u32, u32)> = selection
        .iter()
        .map(|&r| (tris.source[r as usize].get(), r))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut sources: Vec<Source> = Vec::new();
    let mut last = None;
    for &(s, r) in &pairs {
        if last == Some(s) {
            if let Some(src) = sources.last_mut() {
                src.rows.push(r);
            }
        } else {
            let p = scene.triangle_positions(s as usize).map(|v| v.as_dvec3());
            sources.push(Source { p, rows: vec![r] });
            last = Some(s);
        }
    }
    // Setups of the selected rows, for picking the covering piece of a clipped triangle.
    let setups: Vec<(u32, TriangleSetup)> = pairs
        .iter()
        .filter_map(|&(_, r)| TriangleSetup::new(tris, r as usize).map(|s| (r, s)))
        .collect();
    let setup_of = |row: u32| {
        setups
            .binary_search_by_key(&row, |&(r, _)| r)
            .ok()
            .map(|i| &setups[i].1)
    };

    let magnitude = sources
        .iter()
        .flat_map(|s| s.p)
        .map(|p| p.abs().max_element())
        .filter(|m| m.is_finite())
        .fold(0.0f64, f64::max);
    let pad = (magnitude * 1e-5 + 1e-12) as f32;
    let boxes: Vec<Aabb> = sources
        .iter()
        .map(|s| {
            let lo = s.p[0].min(s.p[1]).min(s.p[2]).as_vec3a() - Vec3A::splat(pad);
            let hi = s.p[0].max(s.p[1]).max(s.p[2]).as_vec3a() + Vec3A::splat(pad);
            Aabb::new(lo, hi)
        })
        .collect();
    let groups = Groups::of(&boxes);
    let bvh = obvhs::bvh2::builder::build_bvh2(
        &groups.boxes,
        obvhs::BvhBuildParams::fast_build(),
        &mut std::time::Duration::default(),
    );

    let vp = camera.view_projection().as_dmat4();
    let inv = vp.inverse();
    let (w, h) = (tris.size.width() as usize, tris.size.height() as usize);
    let ctx = Ctx {
        sources: &sources,
        groups: &groups,
        bvh: &bvh,
        vp,
        inv,
        w: w as f64,
        h: h as f64,
    };

    let trace_row = |(y, (ids, depths)): (usize, (&mut [u32], &mut [f32]))| -> RaycastStats {
        let mut stats = RaycastStats::default();
        let mut stack = Vec::new();
        for x in 0..w {
            stats.rays += 1;
            let Some((src, depth)) = ctx.trace(x, y, &mut stack, &mut stats) else {
                continue;
            };
            stats.hits += 1;
            let rows = &sources[src].rows;
            let row = rows
                .iter()
                .copied()
                .find(|&r| setup_of(r).is_some_and(|s| s.covers(x as i32, y as i32)))
                .unwrap_or(rows[0]);
            ids[x] = row;
            depths[x] = depth;
        }
        stats
    };
    let per_row: Vec<RaycastStats> = if config.parallel {
        vis_rows_par(&mut vis.id, &mut vis.depth, w)
            .map(trace_row)
            .collect()
    } else {
        vis.id
            .chunks_mut(w.max(1))
            .zip(vis.depth.chunks_mut(w.max(1)))
            .enumerate()
            .map(trace_row)
            .collect()
    };
    let mut stats = RaycastStats {
        triangles: sources.len() as u64,
        bvh_nodes: bvh.nodes.len() as u64,
        ..Default::default()
    };
    for s in &per_row {
        stats.add(s);
    }
    stats
}

fn vis_rows_par<'a>(
    id: &'a mut [u32],
    depth: &'a mut [f32],
    w: usize,
) -> impl IndexedParallelIterator<Item = (usize, (&'a mut [u32], &'a mut [f32]))> {
    id.par_chunks_mut(w.max(1))
        .zip(depth.par_chunks_mut(w.max(1)))
        .enumerate()
}

/// The tree's primitives: the sources grouped by their box. Stacked copies of a triangle (boxes
/// equal to the bit) are one primitive, since PLOC merges only pairs of nodes that choose each
/// other and, among equal merge costs, each node chooses its right neighbour: a run of equal
/// boxes merged one pair a pass, and 200 000 stacked copies built for minutes (quadratic).
struct Groups {
    /// One box per group, in order of the groups' first sources.
    boxes: Vec<Aabb>,
    /// Group `g`'s sources are `members[start[g]..start[g + 1]]`, ascending.
    start: Vec<u32>,
    members: Vec<u32>,
}

impl Groups {
    fn of(boxes: &[Aabb]) -> Groups {
        let key = |b: &Aabb| {
            let (lo, hi) = (b.min.to_array(), b.max.to_array());
            [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]].map(f32::to_bits)
        };
        let mut first: std::collections::HashMap<[u32; 6], u32> = Default::default();
        let mut unique = Vec::new();
        let group_of: Vec<u32> = boxes
            .iter()
            .map(|b| {
                *first.entry(key(b)).or_insert_with(|| {
                    unique.push(*b);
                    (unique.len() - 1) as u32
                })
            })
            .collect();
        // Counting sort of the sources by group.
        let mut start = vec![0u32; unique.len() + 1];
        for &g in &group_of {
            start[g as usize + 1] += 1;
        }
        for g in 0..unique.len() {
            start[g + 1] += start[g];
        }
        let mut next = start.clone();
        let mut members = vec![0u32; boxes.len()];
        for (s, &g) in group_of.iter().enumerate() {
            members[next[g as usize] as usize] = s as u32;
            next[g as usize] += 1;
        }
        Groups {
            boxes: unique,
            start,
            members,
        }
    }

    fn members(&self, g: usize) -> &[u32] {
        &self.members[self.start[g] as usize..self.start[g + 1] as usize]
    }
}

struct Ctx<'a> {
    sources: &'a [Source],
    groups: &'a Groups,
    bvh: &'a Bvh2,
    vp: DMat4,
    inv: DMat4,
    w: f64,
    h: f64,
}

impl Ctx<'_> {
    /// The nearest hit of pixel `(x, y)`'s ray: the source index and the projected depth.
    fn trace(
        &self,
        x: usize,
        y: usize,
        stack: &mut Vec<u32>,
        stats: &mut RaycastStats,
    ) -> Option<(usize, f32)> {
        if self.bvh.nodes.is_empty() {
            return None;
        }
        let nx = (x as f64 + 0.5) / self.w * 2.0 - 1.0;
        let ny = 1.0 - (y as f64 + 0.5) / self.h * 2.0;
        let unproject = |z: f64| {
            let p = self.inv * DVec4::new(nx, ny, z, 1.0);
            p.truncate() / p.w
        };
        let (o, e) = (unproject(0.0), unproject(1.0));
        let d = e - o;
        if !o.is_finite() || !d.is_finite() {
            return None;
        }
        let (of, df) = (o.as_vec3a(), d.as_vec3a());
        let inv_d = Vec3A::new(safe_inv(df.x), safe_inv(df.y), safe_inv(df.z));

        // Best: (t, lowest row of the source, source index).
        let mut best: Option<(f64, u32, usize)> = None;
        stack.clear();
        stack.push(0);
        while let Some(n) = stack.pop() {
            stats.nodes_visited += 1;
            let node = &self.bvh.nodes[n as usize];
            let tmax = best.map_or(1.0, |b| b.0 as f32 * (1.0 + 1e-5) + 1e-6);
            if !hits_box(node.aabb(), of, inv_d, tmax) {
                continue;
            }
            if node.is_leaf() {
                let first = node.first_index as usize;
                let groups = &self.bvh.primitive_indices[first..first + node.prim_count as usize];
                for s in groups.iter().flat_map(|&g| self.groups.members(g as usize)) {
                    let s = *s as usize;
                    stats.triangles_tested += 1;
                    let Some(t) = intersect(&self.sources[s].p, o, d) else {
                        continue;
                    };
                    let key = (t, self.sources[s].rows[0], s);
                    if best.is_none_or(|b| (key.0, key.1) < (b.0, b.1)) {
                        best = Some(key);
                    }
                }
            } else {
                stack.push(node.first_index);
                stack.push(node.first_index + 1);
            }
        }
        let (t, _, s) = best?;
        let p = o + d * t;
        let c = self.vp * p.extend(1.0);
        Some((s, (c.z / c.w) as f32))
    }
}

fn safe_inv(v: f32) -> f32 {
    if v.abs() <= f32::EPSILON * 1e-10 {
        1.0 / (f32::EPSILON * 1e-10).copysign(v)
    } else {
        1.0 / v
    }
}

/// Slab test of the segment `t ∈ [0, tmax]`.
#[inline]
fn hits_box(b: &Aabb, o: Vec3A, inv_d: Vec3A, tmax: f32) -> bool {
    let t1 = (b.min - o) * inv_d;
    let t2 = (b.max - o) * inv_d;
    let near = t1.min(t2).max_element().max(0.0);
    let far = t1.max(t2).min_element().min(tmax);
    near <= far
}

/// Möller–Trumbore in `f64`, both faces; `t` of the hit within `[0, 1]`.
#[inline]
fn intersect(p: &[DVec3; 3], o: DVec3, d: DVec3) -> Option<f64> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let tv = o - p[0];
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv;
    (0.0..=1.0).contains(&t).then_some(t)
}
