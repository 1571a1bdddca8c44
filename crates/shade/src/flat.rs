//! Flat shading: one colour per triangle, from its face normal, with the illumination model
//! evaluated once at the triangle's centroid (where the vertex colours are averaged too).
//!
//! The colour is computed once per visible screen row before the pixel pass (a cache per row, so
//! clipped pieces of one triangle each compute the same value), and the pixel pass is a look-up.

use glam::Vec3;
use prism_core::{Scene, ScreenTriangles};
use rayon::prelude::*;

use crate::frame::{Rows, Viewer, face};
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

/// Colour per screen row (zero for rows that are not visible).
pub(crate) fn row_colors<const BLINN: bool>(
    scene: &Scene,
    screen: &ScreenTriangles,
    rows: &Rows,
    viewer: &Viewer,
    parallel: bool,
) -> Vec<Vec3> {
    let f = |(row, s): (usize, &Option<prism_core::TriangleSetup>)| match s {
        Some(_) => triangle_color::<BLINN>(scene, viewer, screen.source[row].index()),
        None => Vec3::ZERO,
    };
    if parallel {
        rows.setup.par_iter().enumerate().map(f).collect()
    } else {
        rows.setup.iter().enumerate().map(f).collect()
    }
}
