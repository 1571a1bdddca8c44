//! Flat shading: one colour per triangle, from its face normal, with the illumination model
//! evaluated once at the triangle's centroid (where the vertex colours are averaged too).
//!
//! The colour is computed once per screen row when the pixel pass first meets it (the per-thread
//! row cache of [`crate::frame::RowCache`]; clipped pieces of one triangle each compute the same
//! value), and every other pixel of the row is a look-up.

use glam::Vec3;
use prism_core::Scene;

use crate::frame::{Viewer, face};
use crate::light::{Reflectance, illuminate_with};

/// The flat colour of scene triangle `t` seen from `viewer`.
#[inline]
pub(crate) fn triangle_color<const BLINN: bool>(scene: &Scene, viewer: &Viewer, t: usize) -> Vec3 {
    let (n, centroid, _) = face(scene, viewer, t);
    let [a, b, c] = scene.triangles.vertices[t];
    let col = &scene.vertices.color;
    let vc = (col[a as usize] + col[b as usize] + col[c as usize]) / 3.0;
    let m = scene.triangles.material[t].index();
    let r = Reflectance::from_material(&scene.materials, m, vc);
    illuminate_with::<BLINN>(&scene.lights, &r, centroid, n, viewer.to_viewer(centroid))
}
