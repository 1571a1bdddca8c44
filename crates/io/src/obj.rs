//! Wavefront OBJ → [`Scene`] through `tobj` (polygons triangulated, one index per vertex).
//!
//! Each OBJ model (`o`/`g` group) becomes a run of triangles whose `node` is the model's index.
//! Materials come from the `.mtl` libraries the OBJ names (resolved next to it, or through
//! [`load_slice_with`]'s reader; several on one `mtllib` line, each read once, at most
//! [`MAX_MTL_BYTES`] in all): `Ka`, `Kd`, `Ks` and `Ns` map straight to the Phong table (a
//! missing `Ka` takes `Kd`, a missing `Ks` is 0.04 grey, a missing `Ns` is 32). Prism reads the
//! libraries itself, since `tobj`'s reader panics on a colour of one or two values; a statement
//! it cannot read is skipped and counted ([`LoadStats::material_statements_skipped`]), a library
//! it cannot read too ([`LoadStats::material_libraries_unread`]). Models without a material, or
//! whose library cannot be read, get the default grey: `Ka = Kd = 0.8`, `Ks = 0.04`, `n = 32`.
//! OBJ has no notion of back faces, so nothing is double-sided. Normals come from the file when
//! it has one per vertex, otherwise they are computed area-weighted. Non-finite positions follow the glTF loader's policy (the triangles
//! that use them are dropped and counted). Faces' texture-coordinate and normal indices are
//! checked against the file's elements before `tobj` reads them, since its own checks overflow
//! on huge or wrapped indices (an error naming the line, not a panic).

use std::cell::RefCell;
use std::collections::HashMap;
use std::io::{BufReader, ErrorKind};
use std::path::{Path, PathBuf};

use glam::Vec3;
use prism_core::scene::area_weighted_normals;
use prism_core::{MaterialId, Scene};

use crate::gltf::MAX_TRIANGLES;
use crate::{IoError, LoadStats, Loaded};

const DEFAULT_GREY: Vec3 = Vec3::splat(0.8);

/// The most bytes of `.mtl` libraries one OBJ load reads, all libraries together (64 MiB). Real
/// libraries are kilobytes; a hostile OBJ could name one huge file a million times over. Once a
/// library would pass the budget, no more are read.
pub const MAX_MTL_BYTES: u64 = 1 << 26;

/// The most materials one OBJ load takes from its libraries, all together (a library named
/// again adds its materials again, as in `tobj`). Past it, `newmtl` statements are skipped and
/// libraries named again are unread: a 64 MiB library of `newmtl a` lines would otherwise be
/// millions of materials.
pub const MAX_MTL_MATERIALS: usize = 1 << 16;

/// Loads an OBJ file and the `.mtl` files it names (next to it).
///
/// # Errors
/// [`IoError::Read`] when the file cannot be read, [`IoError::Obj`] when it cannot be parsed,
/// [`IoError::IndexOutOfRange`] for faces naming missing vertices, texture coordinates or
/// normals. A `.mtl` library that cannot be read is no error: see
/// [`LoadStats::material_libraries_unread`].
pub fn load(path: &Path) -> Result<Loaded, IoError> {
    let file = path.to_path_buf();
    let bytes = crate::read_file(path, u64::MAX).map_err(|source| IoError::Read {
        file: file.clone(),
        source,
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    load_impl(
        &bytes,
        &mut |name, limit| read_next_to(base, name, limit),
        file,
    )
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
    let mut read = |name: &Path, limit| match base_dir {
        Some(base) => read_next_to(base, name, limit),
        None => Err(ErrorKind::NotFound.into()),
    };
    load_impl(bytes, &mut read, file)
}

/// Loads OBJ text from memory, asking `read_mtl` for the bytes of each `.mtl` library it names
/// (by the name as written after `mtllib`): for models kept in an archive, in memory or behind
/// some other store. A library `read_mtl` fails for counts in
/// [`LoadStats::material_libraries_unread`]. Errors name the file `<memory>`.
///
/// ```
/// use std::path::Path;
/// let obj = b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
/// let loaded = prism_io::obj::load_slice_with(obj, |name: &Path| {
///     assert_eq!(name, Path::new("m.mtl"));
///     Ok(b"newmtl red\nKd 1 0 0\n".to_vec())
/// })
/// .unwrap();
/// assert_eq!(loaded.scene.materials.name, ["red"]);
/// ```
///
/// # Errors
/// As [`load`], less the read error.
pub fn load_slice_with(
    bytes: &[u8],
    mut read_mtl: impl FnMut(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<Loaded, IoError> {
    load_impl(
        bytes,
        &mut |name, _| read_mtl(name),
        PathBuf::from("<memory>"),
    )
}

/// Reads a `.mtl` library named `name` next to the OBJ, in `base`: at most `max` bytes.
fn read_next_to(base: &Path, name: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    crate::read_file(&base.join(name), max)
}

/// One parsed `.mtl` library: its materials, and their names' indices among them.
#[derive(Clone, Default)]
struct Library {
    materials: Vec<tobj::Material>,
    names: HashMap<String, usize>,
}

impl Library {
    /// Appends `other` as `tobj` merges libraries: its materials after these, its names (with
    /// their indices moved along) replacing any of the same name.
    fn append(&mut self, other: &Library) {
        let offset = self.materials.len();
        self.materials.extend_from_slice(&other.materials);
        for (name, &i) in &other.names {
            self.names.insert(name.clone(), i + offset);
        }
    }
}

/// Reads `.mtl` libraries for one OBJ load: each name once (a library named again is added
/// again from memory, as `tobj` would merge it again), within [`MAX_MTL_BYTES`] and
/// [`MAX_MTL_MATERIALS`] in all.
struct Libraries<'r> {
    read: &'r mut dyn FnMut(&Path, u64) -> std::io::Result<Vec<u8>>,
    /// Every name tried so far: its library, or `None` where it could not be read.
    tried: HashMap<PathBuf, Option<Library>>,
    /// Names that could not be read (each counted once in the statistics).
    unread: std::collections::HashSet<PathBuf>,
    budget: u64,
    /// Materials handed to `tobj` so far (at most [`MAX_MTL_MATERIALS`]).
    materials: usize,
    skipped: usize,
}

impl Libraries<'_> {
    fn new(read: &mut dyn FnMut(&Path, u64) -> std::io::Result<Vec<u8>>) -> Libraries<'_> {
        Libraries {
            read,
            tried: HashMap::new(),
            unread: Default::default(),
            budget: MAX_MTL_BYTES,
            materials: 0,
            skipped: 0,
        }
    }

    /// The materials of the library (or libraries) an `mtllib` statement names, as `tobj`
    /// merges them: the materials, and their names' indices among them.
    fn load(&mut self, name: &Path) -> tobj::MTLLoadResult {
        let mut out = Library::default();
        // `tobj` hands over the whole rest of the line, since a name may hold spaces; the
        // format also allows several names on one line. The whole first, then word by word;
        // where no word can be read either, the whole name is what is unread.
        if !self.add(name, &mut out) {
            let words: Vec<&str> = name
                .to_str()
                .map_or(Vec::new(), |s| s.split_whitespace().collect());
            let mut failed = Vec::new();
            if words.len() > 1 {
                for word in &words {
                    if !self.add(Path::new(word), &mut out) {
                        failed.push(*word);
                    }
                }
            }
            if words.len() > 1 && failed.len() < words.len() {
                for word in failed {
                    self.note_unread(Path::new(word));
                }
            } else {
                self.note_unread(name);
            }
        }
        Ok((out.materials, out.names.into_iter().collect()))
    }

    /// Adds the library `name` to `out`, reading it the first time; false when it cannot be
    /// read or would pass [`MAX_MTL_MATERIALS`].
    fn add(&mut self, name: &Path, out: &mut Library) -> bool {
        if !self.tried.contains_key(name) {
            let library = self.read_library(name);
            self.tried.insert(name.to_path_buf(), library);
        }
        match &self.tried[name] {
            Some(library) if self.materials + library.materials.len() <= MAX_MTL_MATERIALS => {
                self.materials += library.materials.len();
                out.append(library);
                true
            }
            _ => false,
        }
    }

    /// Reads and parses one library, within what is left of the budgets.
    fn read_library(&mut self, name: &Path) -> Option<Library> {
        if self.budget == 0 {
            return None;
        }
        let bytes = (self.read)(name, self.budget + 1).ok()?;
        if bytes.len() as u64 > self.budget {
            // Past the budget: nothing more is read, so reading stays bounded however many
            // names point at a big file.
            self.budget = 0;
            return None;
        }
        self.budget -= bytes.len() as u64;
        let mut library = Library::default();
        let room = MAX_MTL_MATERIALS - self.materials;
        self.skipped += parse_mtl(&bytes, &mut library, room);
        Some(library)
    }

    /// Notes `name` as unread (once however often it is named).
    fn note_unread(&mut self, name: &Path) {
        self.unread.insert(name.to_path_buf());
    }
}

/// Parses a `.mtl` library into `library` (at most `room` materials; a `newmtl` past them is
/// skipped), returning how many statements it could not read. Only the statements the Phong
/// table uses are read: `newmtl`, `Ka`, `Kd`, `Ks` (`r g b`, or one value for all three, as the
/// format allows) and `Ns`. This replaces `tobj::load_mtl_buf`, which panics on a colour of one
/// or two values and drops the whole library for any statement it cannot read. Statements
/// outside a named material are ignored, as in `tobj`. A material named again starts over in
/// its first one's place (in `tobj` the later one wins and the earlier one can never be used).
fn parse_mtl(bytes: &[u8], library: &mut Library, room: usize) -> usize {
    fn number(word: Option<&str>) -> Option<f32> {
        word?.parse().ok()
    }
    fn colour<'a>(mut words: impl Iterator<Item = &'a str>) -> Option<[f32; 3]> {
        let r = number(words.next())?;
        match words.next() {
            None => Some([r; 3]),
            g => Some([r, number(g)?, number(words.next())?]),
        }
    }
    let Library { materials, names } = library;
    let mut skipped = 0;
    // The material being read: an index into `materials`, none before the first `newmtl` or
    // after one that was skipped.
    let mut current: Option<usize> = None;
    for line in bytes.split(|&b| b == b'\n') {
        let line = String::from_utf8_lossy(line);
        let line = line.trim();
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        if keyword == "newmtl" {
            // After `trim`, the keyword starts the line: byte 6 is a character boundary.
            let name = line["newmtl".len()..].trim();
            current = match names.get(name) {
                Some(&i) => Some(i),
                None if name.is_empty() || materials.len() >= room => None,
                None => {
                    names.insert(name.to_owned(), materials.len());
                    materials.push(tobj::Material::default());
                    Some(materials.len() - 1)
                }
            };
            match current {
                Some(i) => {
                    materials[i] = tobj::Material {
                        name: name.to_owned(),
                        ..Default::default()
                    }
                }
                None => skipped += 1,
            }
            continue;
        }
        let Some(m) = current.map(|i| &mut materials[i]) else {
            continue;
        };
        let read = match keyword {
            "Ka" => colour(words).map(|c| m.ambient = Some(c)),
            "Kd" => colour(words).map(|c| m.diffuse = Some(c)),
            "Ks" => colour(words).map(|c| m.specular = Some(c)),
            "Ns" => number(words.next()).map(|n| m.shininess = Some(n)),
            _ => Some(()),
        };
        if read.is_none() {
            skipped += 1;
        }
    }
    skipped
}

fn load_impl(
    bytes: &[u8],
    read_mtl: &mut dyn FnMut(&Path, u64) -> std::io::Result<Vec<u8>>,
    file: PathBuf,
) -> Result<Loaded, IoError> {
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
    let libraries = RefCell::new(Libraries::new(read_mtl));
    let (models, materials) = tobj::load_obj_buf(&mut BufReader::new(bytes), &options, |name| {
        libraries.borrow_mut().load(name)
    })
    .map_err(|e| IoError::Obj {
        file: file.clone(),
        reason: e.to_string(),
    })?;
    let libraries = libraries.into_inner();
    // A library that cannot be read is not fatal: the models fall back to the default grey.
    let materials = materials.unwrap_or_default();

    let mut scene = Scene::default();
    let mut stats = LoadStats {
        material_libraries_unread: libraries.unread.len(),
        material_statements_skipped: libraries.skipped,
        ..LoadStats::default()
    };
    for m in &materials {
        let fix = |v: Vec3, d: Vec3| if v.is_finite() { v.max(Vec3::ZERO) } else { d };
        let kd = fix(m.diffuse.map_or(DEFAULT_GREY, Vec3::from), DEFAULT_GREY);
        let ka = fix(m.ambient.map_or(kd, Vec3::from), kd);
        let ks = fix(
            m.specular.map_or(Vec3::splat(0.04), Vec3::from),
            Vec3::splat(0.04),
        );
        let n = m.shininess.unwrap_or(32.0);
        let n = if n.is_finite() {
            n.clamp(1.0, 1024.0)
        } else {
            32.0
        };
        scene.materials.push(ka, kd, ks, n, &m.name);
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
