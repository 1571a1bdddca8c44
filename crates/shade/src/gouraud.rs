//! Gouraud shading: the illumination model is evaluated at the vertices, with the vertex normals
//! (area-weighted averages over the faces sharing each vertex), and the resulting colours are
//! interpolated perspective-correctly over each triangle.
//!
//! # Per (vertex, material, side)
//! A vertex shared by triangles of different materials has a different colour under each, and a
//! vertex of a double-sided triangle seen from its back is lit with the flipped normal. So the
//! per-vertex pass runs over the table of distinct keys `(vertex, material, flipped)` used by the
//! *visible* triangles: the keys of every visible triangle's three corners are numbered in one
//! pass (a vertex's first key in a per-vertex table, its rare further keys in a hash map), each
//! key is evaluated once (in parallel), and each visible triangle then takes its three corner
//! colours by number. For an ordinary mesh with one material this is exactly one
//! evaluation per visible vertex; vertices of hidden triangles cost nothing.

use std::collections::HashMap;

use glam::Vec3;
use prism_core::Scene;
use rayon::prelude::*;

use crate::frame::{Viewer, face};
use crate::light::{Reflectance, illuminate_with};

/// No key yet (in the per-vertex key table of [`corner_colors`]).
const NO_KEY: u32 = u32::MAX;

/// Corner colours per scene triangle (zero for triangles that are not visible).
///
/// The distinct `(vertex, material, flipped)` keys are numbered in one sequential pass over the
/// visible triangles' corners: a vertex's first key sits in a per-vertex table, and the rare
/// further keys of a vertex (other materials, the other side) in a hash map. The
/// numbering depends only on `triangles`, and each value only on its key, so the colours are the
/// same for any thread count.
pub(crate) fn corner_colors<const BLINN: bool>(
    scene: &Scene,
    triangles: &[u32],
    viewer: &Viewer,
    parallel: bool,
) -> Vec<[Vec3; 3]> {
    let tris = &scene.triangles;
    let flip = |&t: &u32| tris.double_sided[t as usize] && face(scene, viewer, t as usize).2;
    let flips: Vec<bool> = if parallel {
        triangles.par_iter().map(flip).collect()
    } else {
        triangles.iter().map(flip).collect()
    };
    let mut first = vec![NO_KEY; scene.vertices.len()];
    let mut keys: Vec<(u32, u32, bool)> = Vec::with_capacity(triangles.len());
    let mut extra: HashMap<(u32, u32, bool), u32> = HashMap::new();
    let mut corner_keys: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
    for (&t, &flip) in triangles.iter().zip(&flips) {
        let m = tris.material[t as usize].get();
        corner_keys.push(tris.vertices[t as usize].map(|v| {
            let key = (v, m, flip);
            let k = first[v as usize];
            if k == NO_KEY {
                first[v as usize] = keys.len() as u32;
                keys.push(key);
                return keys.len() as u32 - 1;
            }
            if keys[k as usize] == key {
                return k;
            }
            *extra.entry(key).or_insert_with(|| {
                keys.push(key);
                keys.len() as u32 - 1
            })
        }));
    }

    let eval = |&(v, m, flip): &(u32, u32, bool)| {
        let vx = &scene.vertices;
        let p = vx.position[v as usize];
        let n = if flip {
            -vx.normal[v as usize]
        } else {
            vx.normal[v as usize]
        };
        let r = Reflectance::from_material(&scene.materials, m as usize, vx.color[v as usize]);
        illuminate_with::<BLINN>(&scene.lights, &r, p, n, viewer.to_viewer(p))
    };
    let values: Vec<Vec3> = if parallel {
        keys.par_iter().map(eval).collect()
    } else {
        keys.iter().map(eval).collect()
    };

    let mut corners = vec![[Vec3::ZERO; 3]; tris.len()];
    for (&t, ks) in triangles.iter().zip(&corner_keys) {
        corners[t as usize] = ks.map(|k| values[k as usize]);
    }
    corners
}

#[cfg(test)]
mod tests {
    use super::*;
    use prism_core::{Camera, Projection, SceneBuilder, procedural};

    /// Each visible triangle's corners get exactly the model evaluated at that vertex with the
    /// triangle's material and side, also where a vertex is shared by two materials and by
    /// double-sided triangles seen from either side; hidden triangles get zero.
    #[test]
    fn corner_colors_are_the_model_per_vertex_material_and_side() {
        let mut b = SceneBuilder::new();
        let red = b.material(Vec3::splat(0.1), Vec3::new(0.9, 0.1, 0.1), Vec3::ONE, 20.0);
        let blue = b.material(Vec3::ZERO, Vec3::new(0.1, 0.2, 0.9), Vec3::splat(0.3), 5.0);
        b.add_mesh(&procedural::uv_sphere(Vec3::ZERO, 1.0, 12, 24), red, false);
        b.lights()
            .push_directional(Vec3::new(-0.3, -1.0, -0.5), Vec3::ONE);
        let mut scene = b.build().unwrap();
        let n = scene.triangles.len();
        for t in 0..n {
            if t % 3 == 0 {
                scene.triangles.material[t] = blue;
            }
            scene.triangles.double_sided[t] = t % 5 == 0;
        }
        let size = prism_core::FrameSize::new(64, 64).unwrap();
        let camera = Camera::fit(
            &scene.bounds().unwrap(),
            Projection::perspective_default(),
            size,
        );
        let viewer = Viewer::new(&camera);
        // Every other triangle "visible", front and back faces alike.
        let visible: Vec<u32> = (0..n as u32).filter(|t| t % 2 == 0).collect();
        let flips: Vec<bool> = visible
            .iter()
            .map(|&t| {
                scene.triangles.double_sided[t as usize] && face(&scene, &viewer, t as usize).2
            })
            .collect();
        assert!(
            flips.iter().any(|&f| f),
            "some double-sided triangle is seen from its back"
        );
        for parallel in [false, true] {
            let corners = corner_colors::<true>(&scene, &visible, &viewer, parallel);
            for t in 0..n {
                if t % 2 == 1 {
                    assert_eq!(corners[t], [Vec3::ZERO; 3], "hidden triangle {t}");
                    continue;
                }
                let flip = flips[t / 2];
                let m = scene.triangles.material[t].index();
                for (c, &v) in scene.triangles.vertices[t].iter().enumerate() {
                    let vx = &scene.vertices;
                    let p = vx.position[v as usize];
                    let nrm = if flip {
                        -vx.normal[v as usize]
                    } else {
                        vx.normal[v as usize]
                    };
                    let r = Reflectance::from_material(&scene.materials, m, vx.color[v as usize]);
                    let want =
                        illuminate_with::<true>(&scene.lights, &r, p, nrm, viewer.to_viewer(p));
                    assert_eq!(corners[t][c], want, "triangle {t} corner {c}");
                }
            }
        }
    }
}
