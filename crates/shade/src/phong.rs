//! Phong shading: the vertex normals, positions and colours are interpolated perspective-correctly
//! to each pixel (with the source triangle's weights, identical for clipped pieces), the normal is
//! renormalised, and the illumination model is evaluated per pixel. Highlights inside a large
//! triangle, which Gouraud shading misses, appear; the intensity is continuous across edges
//! wherever the vertex normals are shared.
//!
//! # The per-pixel path
//! Each screen row is set up once — the perspective weight planes of its source triangle
//! ([`RowWeights`]), the three vertices' positions, normals and colours gathered, the material,
//! the double-sided flip and the exponent law folded in — in a small per-task cache keyed by the
//! row ([`crate::frame::RowCache`]). A pixel then costs three plane evaluations and a reciprocal
//! for its weights, the three blends, one normalisation and the light loop, whose per-light
//! constants (cone cosines, flap frames) are computed once per frame
//! ([`crate::light::Prepared`]). Integer exponents (the usual case) are raised by repeated
//! squaring instead of `powf`. The setup is cheap on purpose: on dense meshes most triangles
//! cover a handful of pixels.

use glam::Vec3;
use prism_core::{Scene, ScreenTriangles};

use crate::frame::{RowWeights, Viewer, face};
use crate::light::{Exponent, Prepared};

/// Everything a pixel of one screen row needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowSetup {
    weights: RowWeights,
    position: [Vec3; 3],
    normal: [Vec3; 3],
    /// `Some` when the vertex colours differ.
    color: Option<[Vec3; 3]>,
    /// `Kd` times the vertex colour when it is the same at all three vertices; `Kd` otherwise.
    diffuse: Vec3,
    /// The double-sided flip.
    flip: bool,
    /// `Ka · Ia`.
    ambient: Vec3,
    specular: Vec3,
    exponent: Exponent,
}

/// Per-frame constants of the pass.
pub(crate) struct Pass<'a> {
    scene: &'a Scene,
    screen: &'a ScreenTriangles,
    viewer: Viewer,
    lights: Vec<Prepared>,
}

impl<'a> Pass<'a> {
    pub(crate) fn new(scene: &'a Scene, screen: &'a ScreenTriangles, viewer: Viewer) -> Self {
        let lights = Prepared::all(&scene.lights);
        Pass {
            scene,
            screen,
            viewer,
            lights,
        }
    }

    /// The setup of screen row `row`; `None` for a zero-area row.
    pub(crate) fn row_setup(&self, row: usize) -> Option<RowSetup> {
        let weights = RowWeights::new(self.screen, row)?;
        let scene = self.scene;
        let t = self.screen.source[row].index();
        let vx = &scene.vertices;
        let vs = scene.triangles.vertices[t].map(|v| v as usize);
        let cols = vs.map(|v| vx.color[v]);
        let uniform = cols[0] == cols[1] && cols[1] == cols[2];
        let m = scene.triangles.material[t].index();
        let mats = &scene.materials;
        let flip = scene.triangles.double_sided[t] && face(scene, &self.viewer, t).2;
        Some(RowSetup {
            weights,
            position: vs.map(|v| vx.position[v]),
            normal: vs.map(|v| vx.normal[v]),
            color: (!uniform).then_some(cols),
            diffuse: if uniform {
                mats.diffuse[m] * cols[0]
            } else {
                mats.diffuse[m]
            },
            flip,
            ambient: mats.ambient[m] * scene.lights.ambient,
            specular: mats.specular[m],
            exponent: Exponent::new(mats.shininess[m]),
        })
    }

    /// The colour of pixel `(x, y)` of screen row `row` set up as `s`.
    #[inline(always)]
    pub(crate) fn pixel<const BLINN: bool>(
        &self,
        s: &RowSetup,
        x: i32,
        y: i32,
        row: usize,
    ) -> Vec3 {
        let w = s.weights.at_or_reference(self.screen, row, x, y);
        let blend = |a: &[Vec3; 3]| a[0] * w.x + a[1] * w.y + a[2] * w.z;
        let p = blend(&s.position);
        let n = blend(&s.normal).normalize_or_zero();
        let n = if s.flip { -n } else { n };
        let diffuse = match &s.color {
            Some(c) => s.diffuse * blend(c),
            None => s.diffuse,
        };
        let v = self.viewer.to_viewer(p);
        let mut sum = s.ambient;
        for light in &self.lights {
            let (l, intensity) = light.incident(p);
            if intensity == Vec3::ZERO {
                continue;
            }
            let ndotl = n.dot(l);
            if ndotl <= 0.0 {
                continue;
            }
            let cos = if BLINN {
                n.dot((l + v).normalize_or_zero())
            } else {
                (n * (2.0 * ndotl) - l).dot(v)
            };
            let spec = s.exponent.pow(cos.max(0.0));
            sum += intensity * (diffuse * ndotl + s.specular * spec);
        }
        sum
    }
}
