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

/// Classifies every scene triangle in object space: bit 0 = front facing (`N · P ≥ 0`), bit 1 =
/// edge-on. One column-wise loop; `out` is resized to the triangle count.
///
/// # Panics
/// If the scene's vertex indices are out of range (a scene that passed `Scene::validate` never is).
pub fn classify_scene_into(scene: &Scene, camera: &Camera, out: &mut Vec<u8>) {
    let tris = &scene.triangles.vertices;
    let pos = &scene.vertices.position;
    out.clear();
    out.resize(tris.len(), 0);
    let eps2 = EDGE_ON * EDGE_ON;
    if camera.projection.is_parallel() {
        // P is the same for every face: the reverse view direction.
        let p = camera.to_viewer(Vec3::ZERO);
        let pp = p.length_squared();
        for (flag, &[a, b, c]) in out.iter_mut().zip(tris) {
            let (v1, v2, v3) = (pos[a as usize], pos[b as usize], pos[c as usize]);
            let n = (v2 - v1).cross(v3 - v2);
            let d = n.dot(p);
            let edge = d * d < eps2 * n.length_squared() * pp;
            *flag = u8::from(d >= 0.0) | (u8::from(edge) << 1);
        }
    } else {
        let eye = camera.eye();
        for (flag, &[a, b, c]) in out.iter_mut().zip(tris) {
            let (v1, v2, v3) = (pos[a as usize], pos[b as usize], pos[c as usize]);
            let n = (v2 - v1).cross(v3 - v2);
            let p = eye - v1;
            let d = n.dot(p);
            let edge = d * d < eps2 * n.length_squared() * p.length_squared();
            *flag = u8::from(d >= 0.0) | (u8::from(edge) << 1);
        }
    }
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

#[inline]
fn count(stats: &mut BackfaceStats, front: bool, edge_on: bool, double_sided: bool) -> bool {
    stats.edge_on += usize::from(edge_on);
    if front {
        stats.front += 1;
        true
    } else {
        stats.back += 1;
        if double_sided {
            stats.double_sided_kept += 1;
        }
        double_sided
    }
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
            classify_scene_into(scene, camera, &mut flags);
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
