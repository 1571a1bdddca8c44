//! Phong shading: the vertex normals, positions and colours are interpolated perspective-correctly
//! to each pixel (with the source triangle's weights, identical for clipped pieces), the normal is
//! renormalised, and the illumination model is evaluated per pixel. Highlights inside a large
//! triangle, which Gouraud shading misses, appear; the intensity is continuous across edges
//! wherever the vertex normals are shared.

use glam::Vec3;
use prism_core::Scene;

use crate::frame::Viewer;
use crate::light::{Reflectance, illuminate_with};

/// The Phong-shaded colour of scene triangle `t` at source weights `w`; `flip` turns the normal
/// (a double-sided triangle seen from the back).
#[inline]
pub(crate) fn pixel<const BLINN: bool>(
    scene: &Scene,
    viewer: &Viewer,
    t: usize,
    flip: bool,
    w: Vec3,
) -> Vec3 {
    let vx = &scene.vertices;
    let [a, b, c] = scene.triangles.vertices[t].map(|i| i as usize);
    let p = vx.position[a] * w.x + vx.position[b] * w.y + vx.position[c] * w.z;
    let n = (vx.normal[a] * w.x + vx.normal[b] * w.y + vx.normal[c] * w.z).normalize_or_zero();
    let n = if flip { -n } else { n };
    let col = vx.color[a] * w.x + vx.color[b] * w.y + vx.color[c] * w.z;
    let m = scene.triangles.material[t].index();
    let r = Reflectance::from_material(&scene.materials, m, col);
    illuminate_with::<BLINN>(&scene.lights, &r, p, n, viewer.to_viewer(p))
}
