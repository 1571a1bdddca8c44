//! `prism-shade`: illumination models and shading algorithms that run after visibility, once per
//! visible pixel (deferred), over a [`prism_core::VisibilityBuffer`]; output is linear RGB.
#![forbid(unsafe_code)]

use glam::Vec3;
use prism_core::raster::TriangleSetup;
use prism_core::{Camera, Image, LightKind, Scene, ScreenTriangles, VisibilityBuffer};

/// The shading algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Shading {
    /// One intensity per triangle from its face normal.
    #[default]
    Flat,
}

/// Options for [`shade_into`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadeConfig {
    /// The shading algorithm.
    pub shading: Shading,
    /// Colour of pixels no triangle covers (linear RGB).
    pub background: Vec3,
}

impl Default for ShadeConfig {
    fn default() -> Self {
        ShadeConfig { shading: Shading::Flat, background: Vec3::new(0.05, 0.06, 0.08) }
    }
}

/// Shades every visible pixel of `vis` into `image` (resized and cleared to the background).
pub fn shade_into(
    scene: &Scene,
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    camera: &Camera,
    config: &ShadeConfig,
    image: &mut Image,
) {
    let _ = camera;
    image.clear(vis.size(), config.background);
    let width = vis.width() as usize;
    let mut cache: Option<(u32, Vec3)> = None;
    for (i, &row) in vis.id.iter().enumerate() {
        if row == VisibilityBuffer::NONE {
            continue;
        }
        let color = match cache {
            Some((r, c)) if r == row => c,
            _ => {
                let c = flat_lambert(scene, screen, row as usize);
                cache = Some((row, c));
                c
            }
        };
        let _ = (i % width, TriangleSetup::new);
        image.set(i, color);
    }
}

fn flat_lambert(scene: &Scene, screen: &ScreenTriangles, row: usize) -> Vec3 {
    let tri = screen.source[row].index();
    let [a, b, c] = scene.triangle_positions(tri);
    let n = (b - a).cross(c - a).normalize_or_zero();
    let centroid = (a + b + c) / 3.0;
    let m = scene.triangles.material[tri].index();
    let kd = scene.materials.diffuse[m];
    let ka = scene.materials.ambient[m];
    let lights = &scene.lights;
    let mut sum = ka * lights.ambient;
    for l in 0..lights.len() {
        let to_light = match lights.kind[l] {
            LightKind::Directional => -lights.direction[l],
            _ => (lights.position[l] - centroid).normalize_or_zero(),
        };
        let mut ndotl = n.dot(to_light);
        if scene.triangles.double_sided[tri] {
            ndotl = ndotl.abs();
        }
        sum += kd * lights.color[l] * ndotl.max(0.0);
    }
    sum
}
