//! Wavefront OBJ → [`Scene`] through `tobj` (polygons triangulated, one index per vertex).
//!
//! Each OBJ model (`o`/`g` group) becomes a run of triangles whose `node` is the model's index.
//! Materials come from the `.mtl` files the OBJ names (resolved next to it): `Ka`, `Kd`, `Ks`
//! and `Ns` map straight to the Phong table (a missing `Ka` takes `Kd`, a missing `Ks` is 0.04
//! grey, a missing `Ns` is 32). Models without a material, or whose `.mtl` cannot be read, get the
//! default grey: `Ka = Kd = 0.8`, `Ks = 0.04`, `n = 32`. OBJ has no notion of back faces, so
//! nothing is double-sided. Normals come from the file when it has one per vertex, otherwise they
//! are computed area-weighted. Non-finite positions follow the glTF loader's policy (the triangles
//! that use them are dropped and counted). Faces' texture-coordinate and normal indices are
//! checked against the file's elements before `tobj` reads them, since its own checks overflow
//! on huge or wrapped indices (an error naming the line, not a panic).

use std::io::BufReader;
use std::path::{Path, PathBuf};

use glam::Vec3;
use prism_core::scene::area_weighted_normals;
use prism_core::{MaterialId, Scene};

use crate::gltf::MAX_TRIANGLES;
use crate::{IoError, LoadStats, Loaded};

const DEFAULT_GREY: Vec3 = Vec3::splat(0.8);

/// Loads an OBJ file and the `.mtl` files it names.
///
/// # Errors
/// [`IoError::Read`] when the file cannot be read, [`IoError::Obj`] when it cannot be parsed,
/// [`IoError::IndexOutOfRange`] for faces naming missing vertices, texture coordinates or
/// normals.
pub fn load(path: &Path) -> Result<Loaded, IoError> {
    let file = path.to_path_buf();
    let bytes = std::fs::read(path).map_err(|source| IoError::Read {
        file: file.clone(),
        source,
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    load_impl(&bytes, Some(base), file)
}

/// Loads OBJ text from memory. The `.mtl` files it names are read relative to `base_dir`; with
/// `None`, none is read and every model gets the default grey. Errors name the file
/// `<memory>`.
///
/// ```
/// let loaded = prism_io::obj::load_slice(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", None).unwrap();
/// assert_eq!(loaded.scene.triangles.len(), 1);
/// // A face naming a vertex that does not exist: a clear error, no panic.
/// assert!(prism_io::obj::load_slice(b"v 0 0 0\nf 1 2 3\n", None).is_err());
/// ```
///
/// # Errors
/// As [`load`], less the read error.
pub fn load_slice(bytes: &[u8], base_dir: Option<&Path>) -> Result<Loaded, IoError> {
    let file = base_dir.map_or_else(|| PathBuf::from("<memory>"), |b| b.join("<memory>"));
    load_impl(bytes, base_dir, file)
}

fn load_impl(bytes: &[u8], base: Option<&Path>, file: PathBuf) -> Result<Loaded, IoError> {
    check_attribute_indices(bytes, &file)?;
    // The update stays: tobj's `merging`/`reordering` features (which another crate may enable)
    // add fields.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, materials) =
        tobj::load_obj_buf(&mut BufReader::new(bytes), &options, |mtl| match base {
            Some(base) => tobj::load_mtl(base.join(mtl)),
            None => Err(tobj::LoadError::OpenFileFailed),
        })
        .map_err(|e| IoError::Obj {
            file: file.clone(),
            reason: e.to_string(),
        })?;
    // A missing or broken .mtl is not fatal: the models fall back to the default grey.
    let materials = materials.unwrap_or_default();

    let mut scene = Scene::default();
    let mut stats = LoadStats::default();
    for m in &materials {
        let kd = m.diffuse.map_or(DEFAULT_GREY, Vec3::from);
        let ka = m.ambient.map_or(kd, Vec3::from);
        let ks = m.specular.map_or(Vec3::splat(0.04), Vec3::from);
        let n = m.shininess.unwrap_or(32.0);
        let fix = |v: Vec3, d: Vec3| if v.is_finite() { v.max(Vec3::ZERO) } else { d };
        let n = if n.is_finite() {
            n.clamp(1.0, 1024.0)
        } else {
            32.0
        };
        scene.materials.push(
            fix(ka, kd),
            fix(kd, DEFAULT_GREY),
            fix(ks, Vec3::splat(0.04)),
            n,
            &m.name,
        );
    }
    let mut default_material: Option<MaterialId> = None;

    for (node, model) in models.iter().enumerate() {
        let mesh = &model.mesh;
        stats.nodes += 1;
        stats.primitives += 1;
        let nv = mesh.positions.len() / 3;
        let mut positions: Vec<Vec3> = mesh
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let mut tris: Vec<[u32; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        if let Some(&bad) = mesh.indices.iter().find(|&&i| i as usize >= nv) {
            return Err(IoError::IndexOutOfRange {
                file,
                context: format!("model {node} ({:?})", model.name),
                index: u64::from(bad),
                count: nv as u64,
            });
        }
        let bad: Vec<bool> = positions.iter().map(|p| !p.is_finite()).collect();
        let before = tris.len();
        tris.retain(|t| t.iter().all(|&i| !bad[i as usize]));
        stats.non_finite_dropped += before - tris.len();
        for (p, &b) in positions.iter_mut().zip(&bad) {
            if b {
                *p = Vec3::ZERO;
            }
        }
        for &[a, b, c] in &tris {
            let (pa, pb, pc) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            if (pb - pa).cross(pc - pa).length_squared() == 0.0 {
                stats.degenerate += 1;
            }
        }
        let computed = area_weighted_normals(&positions, &tris);
        let normals: Vec<Vec3> = if mesh.normals.len() == mesh.positions.len() {
            mesh.normals
                .chunks_exact(3)
                .zip(&computed)
                .map(|(n, &f)| {
                    let n = Vec3::new(n[0], n[1], n[2]).normalize_or_zero();
                    if n.is_finite() && n != Vec3::ZERO {
                        n
                    } else {
                        f
                    }
                })
                .collect()
        } else {
            computed
        };
        let colors: Vec<Vec3> = if mesh.vertex_color.len() == mesh.positions.len() {
            mesh.vertex_color
                .chunks_exact(3)
                .map(|c| {
                    let c = Vec3::new(c[0], c[1], c[2]);
                    if c.is_finite() { c } else { Vec3::ONE }
                })
                .collect()
        } else {
            vec![Vec3::ONE; nv]
        };
        let material = match mesh.material_id.filter(|&i| i < scene.materials.len()) {
            Some(i) => MaterialId(i as u32),
            None => *default_material.get_or_insert_with(|| {
                scene.materials.push(
                    DEFAULT_GREY,
                    DEFAULT_GREY,
                    Vec3::splat(0.04),
                    32.0,
                    "OBJ default",
                )
            }),
        };
        let base = scene.vertices.len();
        if base + nv > MAX_TRIANGLES || scene.triangles.len() + tris.len() > MAX_TRIANGLES {
            return Err(IoError::TooLarge {
                file,
                what: format!("more than {MAX_TRIANGLES} vertices or triangles"),
            });
        }
        scene.vertices.position.extend_from_slice(&positions);
        scene.vertices.normal.extend_from_slice(&normals);
        scene.vertices.color.extend_from_slice(&colors);
        let base = base as u32;
        let t = &mut scene.triangles;
        for [a, b, c] in tris {
            t.vertices.push([a + base, b + base, c + base]);
            t.material.push(material);
            t.double_sided.push(false);
            t.node.push(node as u32);
        }
    }
    stats.triangles = scene.triangles.len();
    stats.vertices = scene.vertices.len();
    scene
        .validate()
        .map_err(|source| IoError::InvalidScene { file, source })?;
    Ok(Loaded { scene, stats })
}

/// Rejects faces whose texture-coordinate or normal indices lie outside the file's elements,
/// before `tobj` sees them: its bounds checks (`vt * 2 + 1`, `vn * 3 + 2`) overflow for huge
/// indices, and a relative index past the elements read so far wraps to a huge one, so a
/// hostile file could make it panic (`f 1//6148914691236517206` indexes past the normals once
/// `vn * 3 + 2` wraps to 1) instead of returning its out-of-bounds error. The scan reads the
/// lines as `tobj` does (`BufRead::lines`, words split on whitespace, `f` and `l` statements,
/// `v/vt/vn` parts); statements of fewer than 3 elements (points and lines, which the loader
/// ignores) and kinds the file has none of (whose indices `tobj` ignores) are not checked. A
/// positive index must name one of the file's elements of its kind, a relative one one of
/// those before it. Where a line would not parse, the scan stops: `tobj` fails there.
fn check_attribute_indices(bytes: &[u8], file: &Path) -> Result<(), IoError> {
    // By a face element's part: `v/vt/vn` (vertex indices are tobj's to check).
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let lines = || {
        bytes.split(|&b| b == b'\n').map_while(|l| {
            let l = l.strip_suffix(b"\r").unwrap_or(l);
            std::str::from_utf8(l).ok()
        })
    };
    let kind = |word: Option<&str>| match word {
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    };
    let mut total = [0u64; 3];
    for line in lines() {
        if let Some(k) = kind(line.split_whitespace().next()) {
            total[k] += 1;
        }
    }
    if total[1] == 0 && total[2] == 0 {
        return Ok(());
    }
    let mut seen = [0u64; 3];
    let mut parts: Vec<[Option<i64>; 3]> = Vec::new();
    for (n, line) in lines().enumerate() {
        let mut words = line.split_whitespace();
        let first = words.next();
        if let Some(k) = kind(first) {
            seen[k] += 1;
            continue;
        }
        if !matches!(first, Some("f" | "l")) {
            continue;
        }
        parts.clear();
        for word in words {
            let mut element = [None; 3];
            for (i, part) in word.split('/').enumerate() {
                if part.is_empty() {
                    continue;
                }
                match (element.get_mut(i), part.parse::<isize>()) {
                    (Some(slot), Ok(x)) => *slot = Some(x as i64),
                    // tobj refuses the line: nothing after it is read.
                    _ => return Ok(()),
                }
            }
            parts.push(element);
        }
        if parts.len() < 3 {
            continue;
        }
        for element in &parts {
            for k in 1..3 {
                let Some(x) = element[k].filter(|_| total[k] > 0) else {
                    continue;
                };
                let count = if x < 0 { seen[k] } else { total[k] };
                if x.unsigned_abs() > count {
                    let relative = if x < 0 {
                        format!(" (relative index {x})")
                    } else {
                        String::new()
                    };
                    return Err(IoError::IndexOutOfRange {
                        file: file.to_path_buf(),
                        context: format!("line {}: face {}{relative}", n + 1, KINDS[k]),
                        index: x.unsigned_abs(),
                        count,
                    });
                }
            }
        }
    }
    Ok(())
}
