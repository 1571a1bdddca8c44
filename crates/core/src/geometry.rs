//! The geometry stage: world → clip → (clipping) → screen, snapped to fixed point.
//!
//! Each scene triangle is transformed by the camera's view-projection matrix. A triangle wholly
//! outside one clip plane is dropped; one wholly inside every plane is passed on as it is; the rest
//! are clipped in homogeneous space (Sutherland–Hodgman) against the near and far planes and
//! against a guard band [`GUARD_BAND`] viewports wide in x and y, and the clipped polygon is fanned
//! into triangles. The guard band keeps snapped coordinates small enough that edge functions never
//! overflow, while most triangles that only poke over the screen edge are not split.
//!
//! Every output vertex carries the barycentric weights of its source triangle's three vertices
//! ("clip barycentrics"), so attributes interpolated over a clipped piece equal those of the
//! whole triangle. Clip-plane intersections are computed from the endpoints in a canonical order,
//! so two triangles that share an edge get bit-identical new vertices on it (no cracks). The
//! weights column is written only up to the last clipped piece ([`ScreenTriangles::bary`]; the
//! rows after it have the identity's, [`ScreenTriangles::barycentrics`]): FlightHelmet at
//! 1920 × 1080 (nothing clipped) then writes 52 bytes a row instead of 88: the stage's
//! functions, the copies and the shading's table prefetches went from 11.7 % to 9.6 % of a
//! one-thread frame's samples (AMD EPYC Zen 5, 4 runs each), the stage 1.18× faster on 2
//! threads (10 paired rounds).
//!
//! # Speed
//! Every vertex is projected once ([`project_vertices`]: clip position, out-codes and, for
//! vertices inside every plane, the snapped position, depth and `1 / w`), so the common
//! all-inside triangle only gathers three 20-byte records and checks its area; only triangles
//! that need clipping recompute (bit for bit) their clip-space positions. Snapping rounds without
//! the libm `roundf` call baseline x86-64 would make, and the out-code and rounding tests are
//! branch-free. The stage is sequential (prism-core has no thread pool), but any range of the
//! triangle table can be run on its own ([`transform_range_into`],
//! [`transform_projected_into`]): the tables of consecutive ranges, concatenated in order, are
//! exactly the whole table, so callers parallelise over ranges.

use std::ops::Range;

use glam::{IVec2, Mat4, Vec3, Vec4};

use crate::buffer::FrameSize;
use crate::camera::Camera;
use crate::id::TriangleId;
use crate::raster::SUBPIXEL_ONE;
use crate::scene::Scene;

/// Half-width of the guard band in viewports: clip x and y are limited to `±GUARD_BAND · w`.
pub const GUARD_BAND: f32 = 2.0;

/// The screen triangles table: one row per post-clip triangle.
///
/// Screen coordinates are fixed point with [`crate::raster::SUBPIXEL_BITS`] fractional bits,
/// origin at the top-left corner of the frame, x right, y down. Vertex order is the source
/// triangle's (a clipped piece keeps its winding), so the signed area tells the facing.
#[derive(Clone, Debug, Default)]
pub struct ScreenTriangles {
    /// The frame the coordinates refer to.
    pub size: FrameSize,
    /// The scene triangle each row came from.
    pub source: Vec<TriangleId>,
    /// Snapped screen positions of the three vertices, each coordinate within
    /// `±`[`COORD_LIMIT`](crate::raster::COORD_LIMIT).
    pub xy: Vec<[IVec2; 3]>,
    /// Screen-space depth of each vertex, 0 at near, 1 at far.
    pub z: Vec<[f32; 3]>,
    /// `1 / w` of each vertex (1 for parallel projection), for perspective-correct interpolation.
    pub inv_w: Vec<[f32; 3]>,
    /// Weights of the source triangle's vertices at each vertex of the first `bary.len()` rows:
    /// the rows of the identity for a triangle that was not clipped. The column may be shorter
    /// than the table (never longer): a row past its end has the identity's weights (read them with
    /// [`ScreenTriangles::barycentrics`]). The geometry stage writes it up to its last clipped
    /// piece only, so an unclipped frame writes no weights at all (36 bytes of its 88 a row).
    pub bary: Vec<[Vec3; 3]>,
}

/// Tables are equal when their rows are: a row past the end of one's `bary` column has the
/// identity's weights, as if it were written.
impl PartialEq for ScreenTriangles {
    fn eq(&self, other: &Self) -> bool {
        let n = self.bary.len().max(other.bary.len());
        self.size == other.size
            && self.source == other.source
            && self.xy == other.xy
            && self.z == other.z
            && self.inv_w == other.inv_w
            && (0..n).all(|r| self.barycentrics(r) == other.barycentrics(r))
    }
}

impl ScreenTriangles {
    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.source.len()
    }

    /// True when the table has no rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.source.is_empty()
    }

    /// Empties every column and sets the frame size.
    pub fn clear(&mut self, size: FrameSize) {
        self.size = size;
        self.source.clear();
        self.xy.clear();
        self.z.clear();
        self.inv_w.clear();
        self.bary.clear();
    }

    /// The weights of the source triangle's vertices at the three vertices of row `row`
    /// ([`ScreenTriangles::bary`]; the identity's rows past the column's end).
    #[inline]
    #[must_use]
    pub fn barycentrics(&self, row: usize) -> [Vec3; 3] {
        self.bary.get(row).copied().unwrap_or(IDENTITY_WEIGHTS)
    }

    /// Twice the signed area of row `i` in fixed-point units (y down: counter-clockwise on
    /// screen, i.e. a glTF front face, is negative).
    #[must_use]
    pub fn signed_area2(&self, i: usize) -> i64 {
        let [a, b, c] = self.xy[i];
        crate::raster::orient2d(a, b, c)
    }

    /// Depth range `(min, max)` of row `i`.
    #[must_use]
    pub fn depth_range(&self, i: usize) -> (f32, f32) {
        let [a, b, c] = self.z[i];
        (a.min(b).min(c), a.max(b).max(c))
    }

    fn push(&mut self, source: TriangleId, v: [&ClipVertex; 3], size: FrameSize) -> bool {
        let xy = v.map(|c| snap(c.pos, size));
        if crate::raster::orient2d(xy[0], xy[1], xy[2]) == 0 {
            return false;
        }
        self.source.push(source);
        self.xy.push(xy);
        self.z.push(v.map(|c| (c.pos.z / c.pos.w).clamp(0.0, 1.0)));
        self.inv_w.push(v.map(|c| 1.0 / c.pos.w));
        // The rows since the column's end (unclipped ones) get the identity first.
        debug_assert!(
            self.bary.len() < self.source.len(),
            "weights past the table's end"
        );
        self.bary.resize(self.source.len() - 1, IDENTITY_WEIGHTS);
        self.bary.push(v.map(|c| c.bary));
        true
    }
}

/// What the geometry stage did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GeometryStats {
    /// Scene triangles read.
    pub input: usize,
    /// Scene triangles culled before the stage and not read (see
    /// [`transform_projected_list_into`]; set by the caller that culled them).
    pub skipped: usize,
    /// Dropped because they lie wholly outside one clip plane.
    pub outside: usize,
    /// That needed clipping against a plane.
    pub clipped: usize,
    /// Pieces dropped because they snapped to zero area.
    pub degenerate: usize,
    /// Rows written.
    pub output: usize,
}

#[derive(Clone, Copy, Debug)]
struct ClipVertex {
    pos: Vec4,
    bary: Vec3,
}

/// A scene vertex after the view-projection transform, with what the all-inside fast path needs
/// precomputed once per vertex (rather than once per triangle corner). 20 bytes, so the
/// triangles' gathers stay in cache; the clip-space position is recomputed (bit for bit) for the
/// few triangles that need clipping.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProjectedVertex {
    /// Snapped screen position (valid when `outcode` is 0).
    pub xy: IVec2,
    /// Screen depth `z / w` clamped to `[0, 1]` (valid when `outcode` is 0).
    pub z: f32,
    /// `1 / w` (valid when `outcode` is 0).
    pub inv_w: f32,
    /// Bit `p` set when the vertex is outside clip plane `p`; bit 6 when it is not finite.
    pub outcode: u8,
}

const NOT_FINITE: u8 = 1 << 6;
/// The weights of an unclipped triangle's vertices: the rows of the identity.
pub const IDENTITY_WEIGHTS: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];

/// Projects `positions` with the camera's view-projection matrix into the first
/// `positions.len()` entries of `out` (the rest are left as they are). Callers may split the
/// vertex array into chunks (and run them in parallel): every vertex is computed on its own, so
/// the result does not depend on the split.
///
/// # Panics
/// If `out` is shorter than `positions`.
pub fn project_vertices(positions: &[Vec3], camera: &Camera, out: &mut [ProjectedVertex]) {
    project_with(positions, &camera.view_projection(), camera.size, out);
}

/// The loop of [`project_vertices`], compiled twice with `multiversion` and picked at run time:
/// for the baseline target and for AVX2, where each lane loop of [`project_block`] runs in
/// 8-wide vectors. The same operations (no fused multiply-add), so the same bits.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn project_with(positions: &[Vec3], vp: &Mat4, size: FrameSize, out: &mut [ProjectedVertex]) {
    let vp = *vp;
    let out = &mut out[..positions.len()];
    let mut blocks = out.chunks_exact_mut(PROJECT_LANES);
    let mut inputs = positions.chunks_exact(PROJECT_LANES);
    for (o, p) in (&mut blocks).zip(&mut inputs) {
        project_block(
            p.try_into().expect("PROJECT_LANES"),
            &vp,
            size,
            o.try_into().expect("PROJECT_LANES"),
        );
    }
    for (o, &p) in blocks.into_remainder().iter_mut().zip(inputs.remainder()) {
        *o = project_one(p, &vp, size);
    }
}

/// Vertices per block of [`project_vertices`]: each step of [`project_block`] is a loop over
/// this many lanes, which LLVM vectorises as a whole loop (blocks of 8, one AVX2 register, it
/// left partly scalar): FlightHelmet's 55 392 vertices took 0.72× the time of blocks of 8 on
/// one thread (16 and 32: 0.95× and 0.88×; 128 no better; AMD EPYC Zen 3).
const PROJECT_LANES: usize = 64;

/// One vertex, the reference form of the projection: `vp · (p, 1)`, its outcode, and (inside
/// every plane) its snapped position, depth and `1/w`.
#[inline]
fn project_one(p: Vec3, vp: &Mat4, size: FrameSize) -> ProjectedVertex {
    let clip = *vp * p.extend(1.0);
    let mut code = outcode(clip);
    if !clip.is_finite() {
        code |= NOT_FINITE;
    }
    if code == 0 {
        ProjectedVertex {
            xy: snap(clip, size),
            z: (clip.z / clip.w).clamp(0.0, 1.0),
            inv_w: 1.0 / clip.w,
            outcode: 0,
        }
    } else {
        ProjectedVertex {
            outcode: code,
            ..ProjectedVertex::default()
        }
    }
}

/// [`project_one`] for [`PROJECT_LANES`] vertices as lane loops the compiler vectorises (the
/// vertices are independent): the same operations in the same order — glam's column-by-column
/// matrix product, the plane tests of [`plane_distance`] / [`outcode`], [`snap`], the depth and
/// `1/w` — so the same bits. A change to any of those must be made here too
/// (`lane_blocks_are_the_one_vertex_projection` checks the two forms agree).
#[inline(always)]
#[allow(
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
fn project_block(
    p: &[Vec3; PROJECT_LANES],
    vp: &Mat4,
    size: FrameSize,
    out: &mut [ProjectedVertex; PROJECT_LANES],
) {
    const L: usize = PROJECT_LANES;
    let (px, py, pz): ([f32; L], [f32; L], [f32; L]) = (
        std::array::from_fn(|k| p[k].x),
        std::array::from_fn(|k| p[k].y),
        std::array::from_fn(|k| p[k].z),
    );
    let m = vp.to_cols_array_2d();
    // res = x_axis·x, + y_axis·y, + z_axis·z, + w_axis·1 (glam's mul_vec4), per component.
    let clip = |c: usize| -> [f32; L] {
        std::array::from_fn(|k| {
            ((m[0][c] * px[k] + m[1][c] * py[k]) + m[2][c] * pz[k]) + m[3][c] * 1.0
        })
    };
    let (cx, cy, cz, cw) = (clip(0), clip(1), clip(2), clip(3));
    let mut code = [0u8; L];
    for k in 0..L {
        let g = GUARD_BAND * cw[k];
        let d = [
            cz[k],
            cw[k] - cz[k],
            g + cx[k],
            g - cx[k],
            g + cy[k],
            g - cy[k],
        ];
        let mut c = 0u8;
        for (plane, d) in d.into_iter().enumerate() {
            // As `outcode`: a NaN distance counts as outside.
            c |= u8::from(d < 0.0 || d.is_nan()) << plane;
        }
        let finite = cx[k].is_finite() & cy[k].is_finite() & cz[k].is_finite() & cw[k].is_finite();
        code[k] = c | (NOT_FINITE * u8::from(!finite));
    }
    let (w, h) = (size.width() as f32, size.height() as f32);
    let one = SUBPIXEL_ONE as f32;
    let limit = SNAP_LIMIT;
    let mut sx = [0i32; L];
    let mut sy = [0i32; L];
    let mut z = [0f32; L];
    let mut inv = [0f32; L];
    for k in 0..L {
        let inv_w = 1.0 / cw[k];
        let x = (cx[k] * inv_w * 0.5 + 0.5) * w;
        let y = (0.5 - cy[k] * inv_w * 0.5) * h;
        sx[k] = round_clamped(x * one, limit);
        sy[k] = round_clamped(y * one, limit);
        z[k] = (cz[k] / cw[k]).clamp(0.0, 1.0);
        inv[k] = inv_w;
    }
    for k in 0..L {
        out[k] = if code[k] == 0 {
            ProjectedVertex {
                xy: IVec2::new(sx[k], sy[k]),
                z: z[k],
                inv_w: inv[k],
                outcode: 0,
            }
        } else {
            ProjectedVertex {
                outcode: code[k],
                ..ProjectedVertex::default()
            }
        };
    }
}

/// Runs the geometry stage into a new table.
#[must_use]
pub fn transform(scene: &Scene, camera: &Camera) -> ScreenTriangles {
    let mut out = ScreenTriangles::default();
    transform_into(scene, camera, &mut out);
    out
}

/// Runs the geometry stage into `out` (cleared first) and returns what it did.
///
/// # Panics
/// If the scene is not valid ([`Scene::validate`]).
pub fn transform_into(scene: &Scene, camera: &Camera, out: &mut ScreenTriangles) -> GeometryStats {
    let mut projected = vec![ProjectedVertex::default(); scene.vertices.position.len()];
    project_vertices(&scene.vertices.position, camera, &mut projected);
    transform_projected_into(scene, camera, &projected, 0..scene.triangles.len(), out)
}

/// The geometry stage for scene triangles `triangles` only, into `out` (cleared first): its
/// rows are exactly the rows [`transform_into`] writes for those triangles, in the same order,
/// so tables of consecutive ranges concatenated in order equal the whole table (with the
/// statistics added up). Sequential; callers parallelise over ranges.
///
/// # Panics
/// If the scene is not valid or the range is out of bounds.
pub fn transform_range_into(
    scene: &Scene,
    camera: &Camera,
    triangles: Range<usize>,
    out: &mut ScreenTriangles,
) -> GeometryStats {
    let mut projected = vec![ProjectedVertex::default(); scene.vertices.position.len()];
    project_vertices(&scene.vertices.position, camera, &mut projected);
    transform_projected_into(scene, camera, &projected, triangles, out)
}

/// [`transform_range_into`] with the vertices already projected by [`project_vertices`] with the
/// same camera (all of them, in order).
///
/// # Panics
/// If the scene is not valid, `projected` is shorter than the vertex array or the range is out
/// of bounds.
pub fn transform_projected_into(
    scene: &Scene,
    camera: &Camera,
    projected: &[ProjectedVertex],
    triangles: Range<usize>,
    out: &mut ScreenTriangles,
) -> GeometryStats {
    let tris = &scene.triangles.vertices[triangles.clone()];
    let stats = transform_inner(scene, camera, projected, triangles.zip(tris), out);
    GeometryStats {
        input: tris.len(),
        ..stats
    }
}

/// [`transform_projected_into`] for the scene triangles listed in `triangles` (ascending, each
/// at most once): the rows are exactly those of the listed triangles in the full table, in the
/// same order. A caller that culls in object space (back faces, say) before the stage gets the
/// full table with the culled triangles' rows left out, without transforming them; the
/// triangles not listed are counted in [`GeometryStats::skipped`] by whoever knows them (the
/// statistics here count the listed ones as read).
///
/// # Panics
/// As [`transform_projected_into`], and if a listed triangle is out of range.
pub fn transform_projected_list_into(
    scene: &Scene,
    camera: &Camera,
    projected: &[ProjectedVertex],
    triangles: &[u32],
    out: &mut ScreenTriangles,
) -> GeometryStats {
    let tris = &scene.triangles.vertices;
    let list = triangles.iter().map(|&t| (t as usize, &tris[t as usize]));
    GeometryStats {
        input: triangles.len(),
        ..transform_inner(scene, camera, projected, list, out)
    }
}

/// The stage over `(scene triangle, its vertices)` pairs in order (statistics without `input`).
fn transform_inner<'t>(
    scene: &Scene,
    camera: &Camera,
    projected: &[ProjectedVertex],
    triangles: impl ExactSizeIterator<Item = (usize, &'t [u32; 3])>,
    out: &mut ScreenTriangles,
) -> GeometryStats {
    let size = camera.size;
    let vp = camera.view_projection();
    let positions = &scene.vertices.position;
    out.clear(size);
    let mut stats = GeometryStats::default();
    out.reserve(triangles.len());
    let mut poly = Vec::with_capacity(12);
    let mut scratch = Vec::with_capacity(12);
    let mut staged = Staged::new();
    for (t, tri) in triangles {
        let source = TriangleId(t as u32);
        let [a, b, c] = *tri;
        let p = [
            &projected[a as usize],
            &projected[b as usize],
            &projected[c as usize],
        ];
        let (all, any) = (
            p[0].outcode & p[1].outcode & p[2].outcode,
            p[0].outcode | p[1].outcode | p[2].outcode,
        );
        if all & !NOT_FINITE != 0 || any & NOT_FINITE != 0 {
            stats.outside += 1;
            continue;
        }
        if any == 0 {
            // The fast path: every vertex inside every plane, its screen data precomputed.
            let xy = [p[0].xy, p[1].xy, p[2].xy];
            if crate::raster::orient2d(xy[0], xy[1], xy[2]) == 0 {
                stats.degenerate += 1;
            } else {
                let z = [p[0].z, p[1].z, p[2].z];
                let inv_w = [p[0].inv_w, p[1].inv_w, p[2].inv_w];
                staged.push(source, xy, z, inv_w, out);
                stats.output += 1;
            }
            continue;
        }
        // The clipped rows come after the staged ones.
        staged.flush(out);
        stats.clipped += 1;
        // Exactly the projection of `project_vertices`.
        let v = [0, 1, 2].map(|c| ClipVertex {
            pos: vp * positions[tri[c] as usize].extend(1.0),
            bary: Vec3::AXES[c],
        });
        poly.clear();
        poly.extend_from_slice(&v);
        for plane in 0..PLANES {
            clip_polygon(&poly, plane, &mut scratch);
            std::mem::swap(&mut poly, &mut scratch);
            if poly.len() < 3 {
                break;
            }
        }
        if poly.len() < 3 {
            stats.outside += 1;
            continue;
        }
        for k in 1..poly.len() - 1 {
            if out.push(source, [&poly[0], &poly[k], &poly[k + 1]], size) {
                stats.output += 1;
            } else {
                stats.degenerate += 1;
            }
        }
    }
    staged.flush(out);
    stats
}

/// Rows of the fast path (no clipping, identity barycentrics) collected in fixed arrays and
/// appended to the output columns [`Staged::ROWS`] at a time: one bulk copy per column instead
/// of four pushes (each with its capacity check) per triangle, and no weights
/// ([`ScreenTriangles::bary`]).
struct Staged {
    len: usize,
    source: [TriangleId; Staged::ROWS],
    xy: [[IVec2; 3]; Staged::ROWS],
    z: [[f32; 3]; Staged::ROWS],
    inv_w: [[f32; 3]; Staged::ROWS],
}

impl Staged {
    const ROWS: usize = 64;

    fn new() -> Self {
        Staged {
            len: 0,
            source: [TriangleId(0); Staged::ROWS],
            xy: [[IVec2::ZERO; 3]; Staged::ROWS],
            z: [[0.0; 3]; Staged::ROWS],
            inv_w: [[0.0; 3]; Staged::ROWS],
        }
    }

    /// Stages one row, appending the batch to `out` first when it is full.
    #[inline(always)]
    fn push(
        &mut self,
        source: TriangleId,
        xy: [IVec2; 3],
        z: [f32; 3],
        inv_w: [f32; 3],
        out: &mut ScreenTriangles,
    ) {
        if self.len == Staged::ROWS {
            self.flush(out);
        }
        let j = self.len;
        self.source[j] = source;
        self.xy[j] = xy;
        self.z[j] = z;
        self.inv_w[j] = inv_w;
        self.len = j + 1;
    }

    /// Appends the staged rows to `out`, in order.
    fn flush(&mut self, out: &mut ScreenTriangles) {
        let n = self.len;
        out.source.extend_from_slice(&self.source[..n]);
        out.xy.extend_from_slice(&self.xy[..n]);
        out.z.extend_from_slice(&self.z[..n]);
        out.inv_w.extend_from_slice(&self.inv_w[..n]);
        // No weights: the rows past the end of `out.bary` have the identity's.
        self.len = 0;
    }
}

impl GeometryStats {
    /// Adds the counters of another range's run.
    pub fn add(&mut self, o: &GeometryStats) {
        self.input += o.input;
        self.skipped += o.skipped;
        self.outside += o.outside;
        self.clipped += o.clipped;
        self.degenerate += o.degenerate;
        self.output += o.output;
    }
}

impl ScreenTriangles {
    /// Reserves room for `n` more rows in every column but the weights (written only up to the
    /// last clipped row).
    pub fn reserve(&mut self, n: usize) {
        self.source.reserve(n);
        self.xy.reserve(n);
        self.z.reserve(n);
        self.inv_w.reserve(n);
    }

    /// Appends every row of `other` (same frame size assumed), in order.
    pub fn extend_from(&mut self, other: &ScreenTriangles) {
        self.source.extend_from_slice(&other.source);
        self.xy.extend_from_slice(&other.xy);
        self.z.extend_from_slice(&other.z);
        self.inv_w.extend_from_slice(&other.inv_w);
        append_bary(&mut self.bary, self.source.len() - other.len(), &other.bary);
    }
}

/// Appends to a [`ScreenTriangles::bary`] column the weights `bary` of rows that start at row
/// `start` of its table: the column is padded with [`IDENTITY_WEIGHTS`] up to `start` first,
/// and left as it is when `bary` is empty (its rows then have the identity's weights too).
pub fn append_bary(column: &mut Vec<[Vec3; 3]>, start: usize, bary: &[[Vec3; 3]]) {
    debug_assert!(
        column.len() <= start,
        "weights past the rows they belong to"
    );
    if !bary.is_empty() {
        column.resize(start, IDENTITY_WEIGHTS);
        column.extend_from_slice(bary);
    }
}

const PLANES: usize = 6;

/// Signed distance of a clip-space point to plane `plane` (inside when ≥ 0).
#[inline]
/// (Written out again, lane by lane, in [`project_block`]: keep the two in step.)
fn plane_distance(p: Vec4, plane: usize) -> f32 {
    let g = GUARD_BAND * p.w;
    match plane {
        0 => p.z,       // near: z ≥ 0
        1 => p.w - p.z, // far: z ≤ w
        2 => g + p.x,   // left guard band
        3 => g - p.x,   // right
        4 => g + p.y,   // bottom
        _ => g - p.y,   // top
    }
}

/// [`plane_distance`] in `f64`, for the crossings of clipped edges (keep the two in step).
fn plane_distance_f64(p: glam::DVec4, plane: usize) -> f64 {
    let g = f64::from(GUARD_BAND) * p.w;
    match plane {
        0 => p.z,
        1 => p.w - p.z,
        2 => g + p.x,
        3 => g - p.x,
        4 => g + p.y,
        _ => g - p.y,
    }
}

#[inline]
fn outcode(p: Vec4) -> u8 {
    let mut code = 0;
    for plane in 0..PLANES {
        // A NaN distance counts as outside, so such
        // triangles never reach the raster. Branch-free: the bits are unpredictable.
        let d = plane_distance(p, plane);
        code |= u8::from(d < 0.0 || d.is_nan()) << plane;
    }
    code
}

fn clip_polygon(input: &[ClipVertex], plane: usize, output: &mut Vec<ClipVertex>) {
    output.clear();
    let n = input.len();
    for i in 0..n {
        let a = input[i];
        let b = input[(i + 1) % n];
        let da = plane_distance(a.pos, plane);
        let db = plane_distance(b.pos, plane);
        let a_in = da >= 0.0;
        let b_in = db >= 0.0;
        if a_in {
            output.push(a);
        }
        if a_in != b_in {
            output.push(intersect(a, b, plane));
        }
    }
}

/// The point where edge a–b crosses `plane`, computed from the endpoints in a canonical order so
/// that the shared edge of two triangles gives the same point whichever way it is walked.
fn intersect(a: ClipVertex, b: ClipVertex, plane: usize) -> ClipVertex {
    let key = |v: &ClipVertex| v.pos.to_array().map(f32::to_bits);
    let (p, q, swapped) = if key(&a) <= key(&b) {
        (a, b, false)
    } else {
        (b, a, true)
    };
    // In f64: for an edge 10⁸ viewports long, the distances to a guard-band plane are about 10⁸
    // and `f32` rounds the crossing's parameter by about 10⁻⁷ of the edge, some ten viewports:
    // the clipped piece then missed half of a frame it covers. `f64` holds to edges of some
    // 10¹⁵ viewports. (Clipped edges only: the all-inside path never gets here.)
    let (pp, qq) = (p.pos.as_dvec4(), q.pos.as_dvec4());
    let dp = plane_distance_f64(pp, plane);
    let dq = plane_distance_f64(qq, plane);
    let t = (dp / (dp - dq)).clamp(0.0, 1.0);
    let pos = (pp + (qq - pp) * t).as_vec4();
    // The barycentric weights belong to each triangle, so lerp them with the same t (the positions
    // are shared, the weights are not).
    let (from, to) = if swapped {
        (b.bary, a.bary)
    } else {
        (a.bary, b.bary)
    };
    let (from, to) = (from.as_dvec3(), to.as_dvec3());
    let bary = (from + (to - from) * t).as_vec3();
    let mut pos = pos;
    // Put the point exactly on the plane it was clipped to, so later planes see it inside.
    match plane {
        0 => pos.z = 0.0,
        1 => pos.z = pos.w,
        _ => {}
    }
    ClipVertex { pos, bary }
}

/// Clip → snapped screen position.
/// (Written out again, lane by lane, in [`project_block`]: keep the two in step.)
fn snap(p: Vec4, size: FrameSize) -> IVec2 {
    let inv_w = 1.0 / p.w;
    let sx = (p.x * inv_w * 0.5 + 0.5) * size.width() as f32;
    let sy = (0.5 - p.y * inv_w * 0.5) * size.height() as f32;
    let one = SUBPIXEL_ONE as f32;
    let limit = SNAP_LIMIT;
    IVec2::new(
        round_clamped(sx * one, limit),
        round_clamped(sy * one, limit),
    )
}

/// The bound of snapped coordinates (as this stage writes [`ScreenTriangles::xy`], well within
/// [`COORD_LIMIT`](crate::raster::COORD_LIMIT)): inside the guard band |sx| < (2·GUARD_BAND + 1)
/// · MAX_SIDE, so the cast cannot saturate; clamping keeps the bound explicit for NaN-free
/// rounding noise.
pub const SNAP_LIMIT: i32 =
    ((GUARD_BAND + 1.0) * FrameSize::MAX_SIDE as f32 * SUBPIXEL_ONE as f32) as i32;
const _: () = assert!(SNAP_LIMIT < crate::raster::COORD_LIMIT);

/// Exactly `(v.round() as i32).clamp(-limit, limit)` for `0 < limit < 2^24`, without the libm
/// call `round` becomes on baseline x86-64 (no SSE4.1): clamping to `±(limit + 1)` first does not
/// change the result, then truncation and the exact remainder `v − trunc(v)` decide the rounding
/// (half away from zero). NaN gives 0, as the saturating cast does.
#[inline]
fn round_clamped(v: f32, limit: i32) -> i32 {
    let bound = (limit + 1) as f32;
    let v = v.clamp(-bound, bound);
    let t = v as i32;
    let frac = v - t as f32;
    // Branch-free: the rounding direction is unpredictable.
    let r = t + i32::from(frac >= 0.5) - i32::from(frac <= -0.5);
    r.clamp(-limit, limit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;

    /// A row past the end of the weights column has the identity's weights: tables that differ
    /// only in how much of the identity they wrote are equal, and appending pads the column.
    #[test]
    fn missing_weights_are_the_identity() {
        let mut a = ScreenTriangles::default();
        for k in 0..4 {
            a.source.push(TriangleId(k));
            a.xy.push([IVec2::ZERO, IVec2::X, IVec2::Y]);
            a.z.push([0.5; 3]);
            a.inv_w.push([1.0; 3]);
        }
        let mut b = a.clone();
        b.bary = vec![IDENTITY_WEIGHTS; 3];
        assert_eq!(a, b);
        assert_eq!(a.barycentrics(3), IDENTITY_WEIGHTS);
        let clipped = [Vec3::X, Vec3::new(0.5, 0.5, 0.0), Vec3::Z];
        b.bary[1] = clipped;
        assert_ne!(a, b);
        assert_eq!(b.barycentrics(1), clipped);
        // Appending a table with weights pads the column with the identity first.
        let mut c = a.clone();
        c.extend_from(&b);
        assert_eq!(c.bary.len(), 4 + 3);
        assert_eq!(c.barycentrics(5), clipped);
        assert!(
            (0..8)
                .filter(|&r| r != 5)
                .all(|r| c.barycentrics(r) == IDENTITY_WEIGHTS)
        );
        // Appending one without leaves the column as it is.
        let before = c.bary.clone();
        c.extend_from(&a);
        assert_eq!(c.bary, before);
        assert_eq!(c.len(), 12);
    }

    /// The lane blocks of `project_vertices` give every vertex exactly what the one-vertex form
    /// gives: inside, outside each plane, behind the eye, on the eye, NaN and infinite
    /// coordinates, huge values, under a perspective and a parallel camera, at every lane
    /// position and in the tail.
    #[test]
    fn lane_blocks_are_the_one_vertex_projection() {
        let mut positions = Vec::new();
        let mut seed = 0x2545_f491_u32;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed as f32 / u32::MAX as f32) * 2.0 - 1.0
        };
        for _ in 0..4000 {
            let s = 1.0 + 30.0 * next().abs();
            positions.push(Vec3::new(next() * s, next() * s, next() * s));
        }
        let special = [
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(f32::NAN, 0.0, 0.0),
            Vec3::new(0.0, f32::INFINITY, 0.0),
            Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
            Vec3::splat(1e30),
            Vec3::splat(-1e30),
            Vec3::new(1e-30, -1e-30, 0.0),
        ];
        // Each special vertex at eight places inside the blocks (at different lane positions),
        // and once more in the tail.
        for (j, &v) in special.iter().enumerate() {
            for m in 0..8 {
                positions[(j * 8 + m) * 59] = v;
            }
        }
        positions.extend(special);
        // An odd count: the last vertices take the one-vertex path.
        positions.push(Vec3::new(0.1, 0.2, 0.3));
        assert!(positions.len() % PROJECT_LANES > special.len());
        let size = FrameSize::new(1920, 1080).unwrap();
        let cameras = [
            Camera::look_at(
                Vec3::new(0.0, 0.0, 5.0),
                Vec3::ZERO,
                Vec3::Y,
                Projection::perspective_default(),
                size,
            ),
            Camera::look_at(
                Vec3::new(3.0, 2.0, 1.0),
                Vec3::ZERO,
                Vec3::Y,
                Projection::Parallel {
                    height: 4.0,
                    near: 0.5,
                    far: 20.0,
                },
                size,
            ),
        ];
        let bits = |v: &ProjectedVertex| (v.xy, v.z.to_bits(), v.inv_w.to_bits(), v.outcode);
        for camera in &cameras {
            let vp = camera.view_projection();
            let mut out = vec![ProjectedVertex::default(); positions.len()];
            project_vertices(&positions, camera, &mut out);
            let mut inside = 0;
            for (i, (&p, got)) in positions.iter().zip(&out).enumerate() {
                let want = project_one(p, &vp, size);
                assert_eq!(bits(got), bits(&want), "vertex {i} at {p}");
                inside += usize::from(want.outcode == 0);
            }
            assert!(inside > 100 && inside < positions.len() - 100, "{inside}");
            // The block form compiled for the baseline target too (`project_vertices` runs
            // its AVX2 copy where the CPU has it).
            for (k, block) in positions.chunks_exact(PROJECT_LANES).enumerate() {
                let mut o = [ProjectedVertex::default(); PROJECT_LANES];
                project_block(block.try_into().unwrap(), &vp, size, &mut o);
                for (l, got) in o.iter().enumerate() {
                    let i = k * PROJECT_LANES + l;
                    assert_eq!(bits(got), bits(&out[i]), "baseline block, vertex {i}");
                }
            }
        }
    }
}
