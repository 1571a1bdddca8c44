//! Gouraud shading: the illumination model is evaluated at the vertices, with the vertex normals
//! (area-weighted averages over the faces sharing each vertex), and the resulting colours are
//! interpolated perspective-correctly over each triangle.
//!
//! # Per (vertex, material, side)
//! A vertex shared by triangles of different materials has a different colour under each, and a
//! vertex of a double-sided triangle seen from its back is lit with the flipped normal. So the
//! per-vertex pass runs over the table of distinct keys `(vertex, material, flipped)` used by the
//! *visible* triangles: the keys of every visible triangle's three corners are collected, sorted
//! and deduplicated, each key is evaluated once (in parallel), and each visible triangle then
//! looks its three corner colours up. For an ordinary mesh with one material this is exactly one
//! evaluation per visible vertex; vertices of hidden triangles cost nothing.

use glam::Vec3;
use prism_core::Scene;
use rayon::prelude::*;

use crate::frame::{Viewer, face};
use crate::light::{Reflectance, illuminate_with};

/// Corner colours per scene triangle (zero for triangles that are not visible).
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
    let mut keys: Vec<(u32, u32, bool)> = Vec::with_capacity(triangles.len() * 3);
    for (&t, &flip) in triangles.iter().zip(&flips) {
        let m = tris.material[t as usize].get();
        for v in tris.vertices[t as usize] {
            keys.push((v, m, flip));
        }
    }
    if parallel {
        keys.par_sort_unstable();
    } else {
        keys.sort_unstable();
    }
    keys.dedup();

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
    for (&t, &flip) in triangles.iter().zip(&flips) {
        let m = tris.material[t as usize].get();
        let vs = tris.vertices[t as usize];
        corners[t as usize] = vs.map(|v| {
            keys.binary_search(&(v, m, flip))
                .map_or(Vec3::ZERO, |k| values[k])
        });
    }
    corners
}
