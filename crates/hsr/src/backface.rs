//! Back-face detection and removal.
//!
//! A closed opaque surface never shows the inside of its faces, so a face turned away from the
//! viewer can be dropped before any hidden-surface algorithm runs: on a closed convex mesh under a
//! parallel projection about half of the faces go, and under perspective more than half (the eye
//! sees less than a hemisphere, less and less as it approaches).
//!
//! Two equivalent tests are offered ([`BackfaceMethod`]):
//!
//! - **Object space** (the classical test over the tables): the face normal
//!   `N = (V2 − V1) × (V3 − V2)` from the scene's world positions, and the vector `P` from the face
//!   to the viewer (towards the eye from a vertex of the face under perspective, the reverse view
//!   direction under parallel projection, as [`Camera::to_viewer`] defines it). The face is front
//!   facing when `N · P ≥ 0`. For a planar face `N · (E − V)` is the same for every vertex `V` of
//!   the face, so the choice of vertex does not matter.
//! - **Screen space**: the signed area of the snapped screen triangle; counter-clockwise on the
//!   y-down screen ([`ScreenTriangles::signed_area2`] `< 0`, [`prism_core::TriangleSetup::ccw`]) is
//!   a front face.
//!
//! Both agree on every face that is not edge-on (they are the same sign test before and after the
//! projection); the tests check that on random closed meshes under both projections. A face is
//! counted as *edge-on* when `|N̂ · P̂| < 1e-4` ([`EDGE_ON`]); it is still classified by the sign.
//! Materials flagged double sided are never removed.
//!
//! The object-space pass is one plain loop over the triangle column that computes the normal, the
//! dot product and the edge-on measure without square roots (`(N·P)² < ε²·|N|²·|P|²`) and writes one
//! flag per triangle: no allocation per triangle, no branches beyond the flag writes.

use glam::Vec3;
use prism_core::{Camera, Scene, ScreenTriangles};
use rayon::prelude::*;

/// `|N̂ · P̂|` below which a face counts as edge-on.
pub const EDGE_ON: f32 = 1e-4;

/// Which facing test to run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BackfaceMethod {
    /// `N · P ≥ 0` over the scene's world positions.
    #[default]
    ObjectSpace,
    /// The signed area of the snapped screen triangle.
    ScreenSpace,
}

/// Options of the back-face pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BackfaceConfig {
    /// The facing test.
    pub method: BackfaceMethod,
    /// Remove back faces (`false`: every row is selected, the statistics are still counted).
    pub cull: bool,
}

impl Default for BackfaceConfig {
    fn default() -> Self {
        BackfaceConfig {
            method: BackfaceMethod::ObjectSpace,
            cull: true,
        }
    }
}

/// What the back-face pass found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BackfaceStats {
    /// Triangles (screen rows, or scene triangles for the scene pass) examined.
    pub triangles: usize,
    /// Front facing.
    pub front: usize,
    /// Back facing (including the double-sided ones that were kept).
    pub back: usize,
    /// Back faces kept because their material is double sided.
    pub double_sided_kept: usize,
    /// Faces with `|N̂ · P̂| <` [`EDGE_ON`] (object space) or of zero screen area (screen space).
    pub edge_on: usize,
}

impl BackfaceStats {
    /// Adds the counters of another pass (over other triangles).
    pub fn add(&mut self, o: &BackfaceStats) {
        self.triangles += o.triangles;
        self.front += o.front;
        self.back += o.back;
        self.double_sided_kept += o.double_sided_kept;
        self.edge_on += o.edge_on;
    }

    /// Share of the examined triangles that face away, in `[0, 1]` (0 when none were examined).
    #[must_use]
    pub fn back_fraction(&self) -> f64 {
        if self.triangles == 0 {
            0.0
        } else {
            self.back as f64 / self.triangles as f64
        }
    }

    /// The statistics as one JSON object.
    #[must_use]
    pub fn json(&self) -> String {
        format!(
            "{{\"triangles\":{},\"front\":{},\"back\":{},\"double_sided_kept\":{},\"edge_on\":{},\"back_fraction\":{:.6}}}",
            self.triangles,
            self.front,
            self.back,
            self.double_sided_kept,
            self.edge_on,
            self.back_fraction()
        )
    }
}

/// The rows a back-face pass keeps.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Selection {
    /// Kept `ScreenTriangles` rows, ascending.
    pub rows: Vec<u32>,
    /// What the pass found.
    pub stats: BackfaceStats,
}

/// Facing of one face, as the object-space pass classifies it.
const FRONT: u8 = 1;
const EDGE: u8 = 2;

/// Triangles per block of the object-space pass: positions are gathered into lanes, then the
/// arithmetic runs over the lanes (vectorised).
const LANES: usize = 8;

/// Triangles per rayon task of [`classify_scene_par_into`].
const PAR_CHUNK: usize = 1 << 13;

/// `P` for every face: the same vector under parallel projection, else the eye.
#[derive(Clone, Copy)]
enum Viewer {
    Parallel { p: Vec3, pp: f32 },
    Eye(Vec3),
}

impl Viewer {
    fn new(camera: &Camera) -> Self {
        if camera.projection.is_parallel() {
            // P is the same for every face: the reverse view direction.
            let p = camera.to_viewer(Vec3::ZERO);
            Viewer::Parallel {
                p,
                pp: p.length_squared(),
            }
        } else {
            Viewer::Eye(camera.eye())
        }
    }
}

/// The flag of one face from its vertices' coordinates `v[k] = [x1, y1, z1, x2, …, z3]`: the
/// exact operations of `(V2 − V1) × (V3 − V2) · P` in `glam`'s order, so the lane and scalar
/// paths agree bit for bit.
#[inline(always)]
fn face_flag<const PARALLEL: bool>(v: [f32; 9], viewer: Viewer) -> u8 {
    let (e1x, e1y, e1z) = (v[3] - v[0], v[4] - v[1], v[5] - v[2]);
    let (e2x, e2y, e2z) = (v[6] - v[3], v[7] - v[4], v[8] - v[5]);
    let nx = e1y * e2z - e2y * e1z;
    let ny = e1z * e2x - e2z * e1x;
    let nz = e1x * e2y - e2x * e1y;
    let (px, py, pz, pp) = match viewer {
        Viewer::Parallel { p, pp } if PARALLEL => (p.x, p.y, p.z, pp),
        Viewer::Eye(e) if !PARALLEL => {
            let (px, py, pz) = (e.x - v[0], e.y - v[1], e.z - v[2]);
            (px, py, pz, (px * px) + (py * py) + (pz * pz))
        }
        _ => unreachable!("the block pass is instantiated for its viewer"),
    };
    let d = (nx * px) + (ny * py) + (nz * pz);
    let nn = (nx * nx) + (ny * ny) + (nz * nz);
    let edge = d * d < EDGE_ON * EDGE_ON * nn * pp;
    u8::from(d >= 0.0) | (u8::from(edge) << 1)
}

#[inline(always)]
fn gather(pos: &[Vec3], [a, b, c]: [u32; 3]) -> [f32; 9] {
    let (v1, v2, v3) = (pos[a as usize], pos[b as usize], pos[c as usize]);
    [v1.x, v1.y, v1.z, v2.x, v2.y, v2.z, v3.x, v3.y, v3.z]
}

/// The object-space pass over `tris` into `out` (same length): blocks of [`LANES`] faces are
/// gathered into lanes (`[coordinate][lane]`) and classified lane by lane without branches.
/// Compiled twice and picked at run time: for the baseline target (the 8 lanes in two SSE2
/// registers) and for AVX2 (one register); no fused multiply-add, so the same bits. The AVX2
/// copy classified FlightHelmet 20 % faster (0.47 → 0.38 ms on one thread of an Intel Xeon);
/// an AVX-512 copy was level with it. Classifying and counting in the same task, instead of
/// two passes, was measured 20 % slower on 2 threads and is not done.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn classify_block(tris: &[[u32; 3]], pos: &[Vec3], viewer: Viewer, out: &mut [u8]) {
    // One loop per viewer kind, so neither has a branch on it.
    match viewer {
        Viewer::Parallel { .. } => classify_lanes::<true>(tris, pos, viewer, out),
        Viewer::Eye(_) => classify_lanes::<false>(tris, pos, viewer, out),
    }
}

#[inline(always)]
fn classify_lanes<const PARALLEL: bool>(
    tris: &[[u32; 3]],
    pos: &[Vec3],
    viewer: Viewer,
    out: &mut [u8],
) {
    let mut blocks = tris.chunks_exact(LANES);
    let mut outs = out.chunks_exact_mut(LANES);
    for (block, flags) in (&mut blocks).zip(&mut outs) {
        let mut lanes = [[0f32; LANES]; 9];
        for (l, &t) in block.iter().enumerate() {
            for (k, c) in gather(pos, t).into_iter().enumerate() {
                lanes[k][l] = c;
            }
        }
        for (l, flag) in flags.iter_mut().enumerate() {
            *flag = face_flag::<PARALLEL>(std::array::from_fn(|k| lanes[k][l]), viewer);
        }
    }
    for (&t, flag) in blocks.remainder().iter().zip(outs.into_remainder()) {
        *flag = face_flag::<PARALLEL>(gather(pos, t), viewer);
    }
}

/// Classifies every scene triangle in object space: bit 0 = front facing (`N · P ≥ 0`), bit 1 =
/// edge-on. One column-wise pass on one thread; `out` is resized to the triangle count.
///
/// # Panics
/// If the scene's vertex indices are out of range (a scene that passed `Scene::validate` never is).
pub fn classify_scene_into(scene: &Scene, camera: &Camera, out: &mut Vec<u8>) {
    let tris = &scene.triangles.vertices;
    out.clear();
    out.resize(tris.len(), 0);
    classify_block(tris, &scene.vertices.position, Viewer::new(camera), out);
}

/// [`classify_scene_into`] split into chunks over rayon's thread pool; the flags are the same
/// bit for bit (every face is classified by the same operations, wherever it runs).
///
/// # Panics
/// If the scene's vertex indices are out of range.
pub fn classify_scene_par_into(scene: &Scene, camera: &Camera, out: &mut Vec<u8>) {
    let tris = &scene.triangles.vertices;
    let pos = &scene.vertices.position;
    out.clear();
    out.resize(tris.len(), 0);
    let viewer = Viewer::new(camera);
    out.par_chunks_mut(PAR_CHUNK)
        .zip(tris.par_chunks(PAR_CHUNK))
        .for_each(|(flags, tris)| classify_block(tris, pos, viewer, flags));
}

/// Object-space facing of every scene triangle (`true` = front facing), without a screen table:
/// the textbook statistic is over scene triangles.
#[must_use]
pub fn front_facing_scene(scene: &Scene, camera: &Camera) -> Vec<bool> {
    let mut flags = Vec::new();
    classify_scene_into(scene, camera, &mut flags);
    flags.iter().map(|f| f & FRONT != 0).collect()
}

/// Counts front, back, double-sided and edge-on scene triangles in object space.
#[must_use]
pub fn scene_stats(scene: &Scene, camera: &Camera) -> BackfaceStats {
    let mut flags = Vec::new();
    classify_scene_into(scene, camera, &mut flags);
    let mut stats = BackfaceStats {
        triangles: flags.len(),
        ..BackfaceStats::default()
    };
    for (i, &f) in flags.iter().enumerate() {
        count(
            &mut stats,
            f & FRONT != 0,
            f & EDGE != 0,
            scene.triangles.double_sided[i],
        );
    }
    stats
}

/// Object-space back-face removal ahead of the geometry stage: `keep` is set to the scene
/// triangles [`select_into`] would keep (front faces and double-sided back faces), ascending, so
/// the geometry stage can skip the others instead of transforming them
/// (`prism_core::geometry::transform_projected_list_into`). Returns the statistics over the
/// scene triangles. The flags come from the same classification as [`select_into`]'s object
/// space pass, so the rows that reach hidden-surface removal are the same triangles.
///
/// `flags` is scratch for the classification (kept between frames by the caller).
///
/// # Panics
/// If the scene's vertex indices are out of range.
pub fn keep_scene_into(
    scene: &Scene,
    camera: &Camera,
    flags: &mut Vec<u8>,
    keep: &mut Vec<u32>,
) -> BackfaceStats {
    classify_scene_par_into(scene, camera, flags);
    let double_sided = &scene.triangles.double_sided;
    let count_chunk = |(k, (flags, double_sided)): (usize, (&[u8], &[bool]))| {
        let mut stats = BackfaceStats {
            triangles: flags.len(),
            ..BackfaceStats::default()
        };
        let first = k * PAR_CHUNK;
        // Every index is written, and the count of kept ones advances only past those kept:
        // no branch (half the triangles of a closed mesh face away, in no pattern a branch
        // predictor can follow).
        let mut kept = vec![0u32; flags.len()];
        let mut n = 0;
        for (i, (&f, &ds)) in flags.iter().zip(double_sided).enumerate() {
            kept[n] = (first + i) as u32;
            n += usize::from(count(&mut stats, f & FRONT != 0, f & EDGE != 0, ds));
        }
        kept.truncate(n);
        (stats, kept)
    };
    let parts: Vec<(BackfaceStats, Vec<u32>)> = flags
        .par_chunks(PAR_CHUNK)
        .zip(double_sided.par_chunks(PAR_CHUNK))
        .enumerate()
        .map(count_chunk)
        .collect();
    keep.clear();
    let mut stats = BackfaceStats::default();
    for (s, kept) in &parts {
        stats.add(s);
        keep.extend_from_slice(kept);
    }
    stats
}

/// Counts one triangle into `stats` and returns whether it is kept (front facing, or double
/// sided): without a branch on either, for the callers' kept lists.
#[inline(always)]
fn count(stats: &mut BackfaceStats, front: bool, edge_on: bool, double_sided: bool) -> bool {
    stats.edge_on += usize::from(edge_on);
    stats.front += usize::from(front);
    stats.back += usize::from(!front);
    stats.double_sided_kept += usize::from(!front & double_sided);
    front | double_sided
}

/// Selects the rows of `tris` to keep: front faces and double-sided back faces (every row when
/// `config.cull` is false).
#[must_use]
pub fn select(
    scene: &Scene,
    camera: &Camera,
    tris: &ScreenTriangles,
    config: &BackfaceConfig,
) -> Selection {
    let mut selection = Selection::default();
    select_into(scene, camera, tris, config, &mut selection);
    selection
}

/// [`select`] into `out` (cleared first); also returns the statistics stored in `out.stats`.
///
/// # Panics
/// If a row's `source` is not a triangle of `scene` (the table was not made from this scene).
pub fn select_into(
    scene: &Scene,
    camera: &Camera,
    tris: &ScreenTriangles,
    config: &BackfaceConfig,
    out: &mut Selection,
) -> BackfaceStats {
    out.rows.clear();
    let mut stats = BackfaceStats {
        triangles: tris.len(),
        ..BackfaceStats::default()
    };
    let double_sided = &scene.triangles.double_sided;
    match config.method {
        BackfaceMethod::ObjectSpace => {
            let mut flags = Vec::new();
            classify_scene_par_into(scene, camera, &mut flags);
            for (row, source) in tris.source.iter().enumerate() {
                let s = source.index();
                let f = flags[s];
                let keep = count(&mut stats, f & FRONT != 0, f & EDGE != 0, double_sided[s]);
                if keep || !config.cull {
                    out.rows.push(row as u32);
                }
            }
        }
        BackfaceMethod::ScreenSpace => {
            for (row, source) in tris.source.iter().enumerate() {
                let area = tris.signed_area2(row);
                let keep = count(
                    &mut stats,
                    area < 0,
                    area == 0,
                    double_sided[source.index()],
                );
                if keep || !config.cull {
                    out.rows.push(row as u32);
                }
            }
        }
    }
    out.stats = stats;
    stats
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The copy of the lane pass that the CPU picks, the baseline body called directly, and the
    /// one-face form give the same flags, for both kinds of viewer and a count of faces that is
    /// not a multiple of the lane width.
    #[test]
    fn every_copy_of_the_lane_pass_gives_the_one_face_flags() {
        let mut seed = 0x1234_5678_u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        };
        let pos: Vec<Vec3> = (0..300)
            .map(|_| {
                let mut c = || (next() % 2001) as f32 / 100.0 - 10.0;
                Vec3::new(c(), c(), c())
            })
            .collect();
        let tris: Vec<[u32; 3]> = (0..1003).map(|_| [0, 1, 2].map(|_| next() % 300)).collect();
        for viewer in [
            Viewer::Eye(Vec3::new(0.5, 30.0, -2.0)),
            Viewer::Parallel {
                p: Vec3::new(0.0, 0.6, 0.8),
                pp: 1.0,
            },
        ] {
            let one: Vec<u8> = tris
                .iter()
                .map(|&t| match viewer {
                    Viewer::Parallel { .. } => face_flag::<true>(gather(&pos, t), viewer),
                    Viewer::Eye(_) => face_flag::<false>(gather(&pos, t), viewer),
                })
                .collect();
            let mut picked = vec![0; tris.len()];
            classify_block(&tris, &pos, viewer, &mut picked);
            let mut baseline = vec![0; tris.len()];
            match viewer {
                Viewer::Parallel { .. } => {
                    classify_lanes::<true>(&tris, &pos, viewer, &mut baseline)
                }
                Viewer::Eye(_) => classify_lanes::<false>(&tris, &pos, viewer, &mut baseline),
            }
            assert_eq!(picked, one);
            assert_eq!(baseline, one);
            // Both facings occur.
            assert!(one.iter().any(|&f| f & FRONT != 0) && one.iter().any(|&f| f & FRONT == 0));
        }
    }
}
