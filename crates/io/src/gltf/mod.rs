//! glTF 2.0 → [`Scene`]: `.gltf` (external or base64-embedded buffers) and `.glb`.
//!
//! # What is read
//! - The default scene (or the first scene; or, with no scene at all, every root node). The node
//!   graph is walked with an explicit stack; each node's world matrix is baked into the vertices:
//!   positions by the matrix, normals by its inverse transpose (renormalised). A node whose world
//!   matrix has a negative determinant mirrors its geometry, so its triangles' winding is flipped to
//!   keep front faces counter-clockwise. The walk refuses graphs deeper than [`MAX_DEPTH`] (which
//!   catches cycles) and more than [`MAX_NODE_VISITS`] node instances (a shared node may be visited
//!   more than once; the glTF rule that nodes form a tree is not required).
//! - Primitives: TRIANGLES, TRIANGLE_STRIP (winding alternates as the specification defines:
//!   triangle `i` is `(vᵢ, vᵢ₊₁₊ᵢ﹪₂, vᵢ₊₂₋ᵢ﹪₂)`) and TRIANGLE_FAN (`(vᵢ₊₁, vᵢ₊₂, v₀)`), indexed (u8,
//!   u16, u32) or not, sparse accessors applied. POINTS and LINE* primitives, and primitives
//!   without POSITION, are skipped and counted in [`LoadStats`]. Normals come from NORMAL or are
//!   computed area-weighted (after the transform) when absent; COLOR_0 (VEC3 or VEC4, any
//!   component type) goes into [`prism_core::Vertices::color`], otherwise white. Textures are never
//!   decoded; skins, morph targets and animations are ignored (the bind pose via node transforms).
//! - Materials, lights and the first camera: see [`phong_from_metallic_roughness`],
//!   the "Lights" and "Camera" sections below.
//!
//! # Bad data
//! Every accessor is bounds-checked before it is read, every index is checked against the
//! vertex count, and wrong accessor types are errors ([`IoError`]); nothing panics.
//!
//! **Non-finite positions** (NaN or ±∞ in the file, or produced by a huge node matrix): every
//! triangle that uses such a vertex is dropped and counted in [`LoadStats::non_finite_dropped`];
//! the vertex itself stays in the table (so indices keep their meaning) with its position set to
//! the origin, its normal to +Y and its colour to white. Non-finite normals are replaced by the
//! computed normal, non-finite colours by white. **Zero-area triangles** (including the repeated
//! indices strips use for restarts) are kept and counted in [`LoadStats::degenerate`]: the
//! rasteriser covers no pixel for them, and keeping them makes the counts match the file.
//! The returned scene always passes [`Scene::validate`].
//!
//! # Lights (`KHR_lights_punctual`)
//! Position is the node's world origin, direction its world −Z. `color × intensity` goes into
//! [`prism_core::Lights::color`] unscaled: point and spot intensities are candela and are used as
//! is with [`Attenuation::Range`] when the light has a `range` and [`Attenuation::InverseSquare`]
//! otherwise (so a 1 cd light lights a surface 1 m away with intensity 1); directional intensity
//! (lux) is used as is (physical units that can wash a picture out: [`prism_core::Lights::scale`]
//! is an exposure). Spot lights keep their cone as [`Cone`] (`inner`/`outer` half-angles,
//! clamped to `0 ≤ inner ≤ outer ≤ π/2`), Warn exponent 0 (a flood inside the cone), no flaps.
//! Lights with non-finite numbers are skipped and counted.
//!
//! # Camera
//! The first node (in walk order) that carries a camera places it: the view matrix is the
//! inverse of the node's world matrix with scale removed. Perspective keeps `yfov`/`znear`;
//! a missing `zfar` is set to 1.5 × the distance from the eye to the far side of the scene's
//! bounding sphere (at least `100 × znear`). Orthographic becomes
//! [`Projection::Parallel`] with `height = 2·ymag`. The frame size suggestion is 480 pixels high
//! and as wide as the camera's aspect ratio asks (640×480 without one). A camera whose numbers are
//! unusable is dropped (`camera_rejected`). Without a camera, [`Scene::camera`] is `None` and the
//! pipeline frames the scene itself.

mod accessor;
mod container;

use std::path::{Path, PathBuf};

use ::gltf::Document;
use ::gltf::accessor::Dimensions;
use ::gltf::mesh::{Mode, Semantic};
use glam::{Mat3, Mat4, Vec3};
use prism_core::scene::area_weighted_normals;
use prism_core::{Attenuation, Camera, Cone, FrameSize, MaterialId, Projection, Scene};

use crate::{IoError, LoadStats, Loaded};
use accessor::Ctx;

/// Deepest node nesting the walk accepts; deeper (or cyclic) graphs are an error.
pub const MAX_DEPTH: usize = 256;
/// Most node instances the walk visits (a node reachable along several paths counts each time).
pub const MAX_NODE_VISITS: usize = 1 << 20;
/// Most triangles (and most vertices) a loaded scene may have.
pub const MAX_TRIANGLES: usize = 1 << 27;

/// Loads a `.gltf` or `.glb` file; external buffers are resolved next to it.
///
/// # Errors
/// See [`IoError`]: unreadable file, not glTF, truncated `.glb`, missing or short buffers,
/// accessors out of bounds or of the wrong type, indices out of range, graphs too deep.
pub fn load(path: &Path) -> Result<Loaded, IoError> {
    let bytes = crate::read_file(path, u64::MAX).map_err(|source| IoError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    let base = path.parent().map(|p| {
        if p.as_os_str().is_empty() {
            Path::new(".")
        } else {
            p
        }
    });
    load_impl(&bytes, base, path)
}

/// Loads a glTF document from memory (JSON text or `.glb` bytes). External buffer files are
/// resolved relative to `base_dir`; with `None`, only embedded (`data:` or `.glb`) buffers work.
/// Errors name the file `<memory>`.
///
/// ```
/// // Not glTF at all: a clear error, no panic.
/// let err = prism_io::gltf::load_slice(b"hello", None).unwrap_err();
/// assert!(err.to_string().contains("not a valid glTF"));
/// ```
///
/// # Errors
/// As [`load`].
pub fn load_slice(bytes: &[u8], base_dir: Option<&Path>) -> Result<Loaded, IoError> {
    let file = base_dir.map_or_else(|| PathBuf::from("<memory>"), |b| b.join("<memory>"));
    load_impl(bytes, base_dir, &file)
}

fn load_impl(bytes: &[u8], base_dir: Option<&Path>, file: &Path) -> Result<Loaded, IoError> {
    let (json, bin) = container::split(bytes, file)?;
    let not_gltf = |reason: String| IoError::NotGltf {
        file: file.to_path_buf(),
        reason,
    };
    let root = ::gltf::json::Root::from_slice(json).map_err(|e| not_gltf(e.to_string()))?;
    validate(&root).map_err(not_gltf)?;
    let doc = Document::from_json_without_validation(root);
    let buffers = container::load_buffers(&doc, base_dir, bin, file)?;
    let ctx = Ctx {
        file,
        buffers: &buffers,
    };
    let mut b = Builder::new(&ctx, &doc);
    b.walk(&doc)?;
    b.finish()
}

/// glTF validation, with two relaxations and one guard.
///
/// The relaxations: a POSITION accessor without `min`/`max` (the specification requires them,
/// many exporters omit them, and this loader never reads them) and a primitive without POSITION
/// (which the specification says to skip) are accepted. The guard: gltf-json's primitive check
/// indexes the accessor list with the POSITION index unchecked, so out-of-range POSITION indices
/// are rejected here first.
fn validate(root: &::gltf::json::Root) -> Result<(), String> {
    use ::gltf::json::validation::{Checked, Error, Validate};
    let version = &root.asset.version;
    if version.split('.').next() != Some("2") {
        return Err(format!("asset.version is {version:?}, expected 2.x"));
    }
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(i) = prim.attributes.get(&Checked::Valid(Semantic::Positions))
                && i.value() >= root.accessors.len()
            {
                return Err(format!(
                    "meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {} does not exist",
                    i.value()
                ));
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(root, ::gltf::json::Path::new, &mut |path, error| {
        let path = path();
        let p = path.as_str();
        let tolerated = matches!(error, Error::Missing | Error::Invalid)
            && (p.ends_with("[\"POSITION\"].min") || p.ends_with("[\"POSITION\"].max"))
            || matches!(error, Error::Missing) && p.ends_with("[\"POSITION\"]");
        if !tolerated {
            errors.push(format!("{path}: {error}"));
        }
    });
    if errors.is_empty() {
        Ok(())
    } else {
        let n = errors.len();
        errors.truncate(5);
        Err(format!(
            "{}{}",
            errors.join("; "),
            if n > 5 {
                format!(" (and {} more)", n - 5)
            } else {
                String::new()
            }
        ))
    }
}

/// Phong coefficients `(Ka, Kd, Ks, n)` for a glTF metallic-roughness material.
///
/// Phong has no environment reflection, so this is an approximation chosen to keep the look:
/// `Kd = base·(1 − metallic)` (metals have no diffuse), `Ks = mix(0.04, base, metallic)`
/// (dielectrics reflect 4 %, metals their base colour), `Ka = Kd`, and the exponent from the GGX
/// roughness `α = roughness²` through the Blinn-Phong equivalence `n = 2/α² − 2`, clamped to
/// `[1, 1024]`. Inputs are clamped to [0, 1]; non-finite inputs take the glTF defaults.
#[must_use]
pub fn phong_from_metallic_roughness(
    base: Vec3,
    metallic: f32,
    roughness: f32,
) -> (Vec3, Vec3, Vec3, f32) {
    let base = if base.is_finite() {
        base.clamp(Vec3::ZERO, Vec3::ONE)
    } else {
        Vec3::ONE
    };
    let m = if metallic.is_finite() {
        metallic.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let r = if roughness.is_finite() {
        roughness.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let kd = base * (1.0 - m);
    let ks = Vec3::splat(0.04).lerp(base, m);
    let alpha = r * r;
    let n = if alpha > 0.0 {
        2.0 / (alpha * alpha) - 2.0
    } else {
        1024.0
    };
    (kd, kd, ks, n.clamp(1.0, 1024.0))
}

struct Builder<'c> {
    ctx: &'c Ctx<'c>,
    scene: Scene,
    stats: LoadStats,
    double_sided: Vec<bool>,
    default_material: Option<MaterialId>,
    camera: Option<(usize, Mat4)>,
}

impl<'c> Builder<'c> {
    fn new(ctx: &'c Ctx<'c>, doc: &Document) -> Self {
        let mut scene = Scene::default();
        let mut double_sided = Vec::new();
        for m in doc.materials() {
            let pbr = m.pbr_metallic_roughness();
            let [r, g, b, _] = pbr.base_color_factor();
            // Textures are not decoded. A metallic-roughness texture carries the real metalness
            // (the factor only scales it, and is 1 by default), so with a texture the surface is
            // taken as a dielectric rather than turned black.
            let metallic = if pbr.metallic_roughness_texture().is_some() {
                0.0
            } else {
                pbr.metallic_factor()
            };
            let (ka, kd, ks, n) =
                phong_from_metallic_roughness(Vec3::new(r, g, b), metallic, pbr.roughness_factor());
            scene.materials.push(ka, kd, ks, n, m.name().unwrap_or(""));
            double_sided.push(m.double_sided());
        }
        Builder {
            ctx,
            scene,
            stats: LoadStats::default(),
            double_sided,
            default_material: None,
            camera: None,
        }
    }

    fn err_unsupported(&self, what: String) -> IoError {
        IoError::Unsupported {
            file: self.ctx.file.to_path_buf(),
            what,
        }
    }

    fn walk(&mut self, doc: &Document) -> Result<(), IoError> {
        let roots: Vec<usize> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(scene) => scene.nodes().map(|n| n.index()).collect(),
            None => {
                let mut is_child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        if let Some(slot) = is_child.get_mut(c.index()) {
                            *slot = true;
                        }
                    }
                }
                (0..is_child.len()).filter(|&i| !is_child[i]).collect()
            }
        };
        let nodes: Vec<::gltf::Node> = doc.nodes().collect();
        let mut stack: Vec<(usize, Mat4, usize)> = roots
            .iter()
            .rev()
            .map(|&i| (i, Mat4::IDENTITY, 0))
            .collect();
        while let Some((index, parent, depth)) = stack.pop() {
            if depth >= MAX_DEPTH {
                return Err(self.err_unsupported(format!(
                    "node graph deeper than {MAX_DEPTH} levels at node {index} (cyclic?)"
                )));
            }
            self.stats.nodes += 1;
            if self.stats.nodes > MAX_NODE_VISITS {
                return Err(IoError::TooLarge {
                    file: self.ctx.file.to_path_buf(),
                    what: format!("more than {MAX_NODE_VISITS} node instances"),
                });
            }
            let Some(node) = nodes.get(index) else {
                return Err(self.err_unsupported(format!("node {index} does not exist")));
            };
            let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
            if let Some(mesh) = node.mesh() {
                for prim in mesh.primitives() {
                    self.primitive(&prim, mesh.index(), index as u32, world)?;
                }
            }
            // Read through the JSON: gltf's `Node::light` unwraps the document's light list.
            let json = doc.as_json();
            let light_index = json
                .nodes
                .get(index)
                .and_then(|n| n.extensions.as_ref())
                .and_then(|e| e.khr_lights_punctual.as_ref())
                .map(|l| l.light.value());
            if let Some(i) = light_index {
                let light = json
                    .extensions
                    .as_ref()
                    .and_then(|e| e.khr_lights_punctual.as_ref())
                    .and_then(|k| k.lights.get(i));
                match light {
                    Some(light) => self.light(light, world),
                    None => self.stats.lights_skipped += 1,
                }
            }
            if let (Some(cam), None) = (node.camera(), &self.camera) {
                self.camera = Some((cam.index(), world));
            }
            for child in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((child.index(), world, depth + 1));
            }
        }
        if let Some((cam, world)) = self.camera
            && let Some(c) = doc.as_json().cameras.get(cam)
        {
            self.scene.camera = self.camera_from(c, world);
            self.stats.camera_rejected = self.scene.camera.is_none();
        }
        Ok(())
    }

    fn material_for(&mut self, prim: &::gltf::Primitive) -> (MaterialId, bool) {
        if let Some(i) = prim.material().index()
            && i < self.scene.materials.len()
        {
            return (
                MaterialId(i as u32),
                self.double_sided.get(i).copied().unwrap_or(false),
            );
        }
        // The glTF default material is white, metallic 1, roughness 1. Taken literally it would
        // be black under Phong (see `phong_from_metallic_roughness`), so it is treated as a
        // white dielectric, like a textured material.
        let id = *self.default_material.get_or_insert_with(|| {
            let (ka, kd, ks, n) = phong_from_metallic_roughness(Vec3::ONE, 0.0, 1.0);
            self.scene.materials.push(ka, kd, ks, n, "glTF default")
        });
        (id, false)
    }

    fn primitive(
        &mut self,
        prim: &::gltf::Primitive,
        mesh: usize,
        node: u32,
        world: Mat4,
    ) -> Result<(), IoError> {
        let ctx = self.ctx;
        let context = || format!("mesh {mesh} primitive {}", prim.index());
        match prim.mode() {
            Mode::Points => {
                self.stats.points_skipped += 1;
                return Ok(());
            }
            Mode::Lines | Mode::LineLoop | Mode::LineStrip => {
                self.stats.lines_skipped += 1;
                return Ok(());
            }
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
        }
        let Some(pos_acc) = prim.get(&Semantic::Positions) else {
            self.stats.no_position_skipped += 1;
            return Ok(());
        };
        self.stats.primitives += 1;
        let (pos, _) = ctx.read_floats(&pos_acc, "POSITION", &[Dimensions::Vec3], "VEC3")?;
        let nv = pos.len() / 3;
        let indices = match prim.indices() {
            Some(a) => ctx.read_indices(&a)?,
            None => (0..nv as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= nv) {
            return Err(IoError::IndexOutOfRange {
                file: ctx.file.to_path_buf(),
                context: context(),
                index: u64::from(bad),
                count: nv as u64,
            });
        }
        let mut tris = expand(prim.mode(), &indices);
        let flip = world.determinant() < 0.0;
        if flip {
            for t in &mut tris {
                t.swap(1, 2);
            }
        }

        let mut positions: Vec<Vec3> = pos
            .chunks_exact(3)
            .map(|p| world.transform_point3(Vec3::new(p[0], p[1], p[2])))
            .collect();
        let bad: Vec<bool> = positions.iter().map(|p| !p.is_finite()).collect();
        if bad.iter().any(|&b| b) {
            let before = tris.len();
            tris.retain(|t| t.iter().all(|&i| !bad[i as usize]));
            self.stats.non_finite_dropped += before - tris.len();
            for (p, &b) in positions.iter_mut().zip(&bad) {
                if b {
                    *p = Vec3::ZERO;
                }
            }
        }
        for &[a, b, c] in &tris {
            let (pa, pb, pc) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            let n = (pb - pa).cross(pc - pa);
            if n.length_squared() == 0.0 {
                self.stats.degenerate += 1;
            }
        }

        let computed = area_weighted_normals(&positions, &tris);
        let normals = match prim.get(&Semantic::Normals) {
            Some(acc) => {
                let (nrm, _) = ctx.read_floats(&acc, "NORMAL", &[Dimensions::Vec3], "VEC3")?;
                if nrm.len() != pos.len() {
                    return Err(IoError::AccessorType {
                        file: ctx.file.to_path_buf(),
                        accessor: acc.index(),
                        semantic: "NORMAL",
                        found: format!("{} elements", nrm.len() / 3),
                        expected: "as many elements as POSITION",
                    });
                }
                let m = Mat3::from_mat4(world).inverse().transpose();
                nrm.chunks_exact(3)
                    .zip(&computed)
                    .map(|(n, &fallback)| {
                        let t = (m * Vec3::new(n[0], n[1], n[2])).normalize_or_zero();
                        if t.is_finite() && t != Vec3::ZERO {
                            t
                        } else {
                            fallback
                        }
                    })
                    .collect()
            }
            None => computed,
        };
        let colors: Vec<Vec3> = match prim.get(&Semantic::Colors(0)) {
            Some(acc) => {
                let (col, k) = ctx.read_floats(
                    &acc,
                    "COLOR_0",
                    &[Dimensions::Vec3, Dimensions::Vec4],
                    "VEC3 or VEC4",
                )?;
                if col.len() / k != nv {
                    return Err(IoError::AccessorType {
                        file: ctx.file.to_path_buf(),
                        accessor: acc.index(),
                        semantic: "COLOR_0",
                        found: format!("{} elements", col.len() / k),
                        expected: "as many elements as POSITION",
                    });
                }
                col.chunks_exact(k)
                    .zip(&bad)
                    .map(|(c, &b)| {
                        let c = Vec3::new(c[0], c[1], c[2]);
                        if c.is_finite() && !b { c } else { Vec3::ONE }
                    })
                    .collect()
            }
            None => vec![Vec3::ONE; nv],
        };

        let base = self.scene.vertices.len();
        if base + nv > MAX_TRIANGLES || self.scene.triangles.len() + tris.len() > MAX_TRIANGLES {
            return Err(IoError::TooLarge {
                file: ctx.file.to_path_buf(),
                what: format!("more than {MAX_TRIANGLES} vertices or triangles"),
            });
        }
        let (material, double_sided) = self.material_for(prim);
        let v = &mut self.scene.vertices;
        v.position.extend_from_slice(&positions);
        v.normal.extend_from_slice(&normals);
        v.color.extend_from_slice(&colors);
        let t = &mut self.scene.triangles;
        let base = base as u32;
        for [a, b, c] in tris {
            t.vertices.push([a + base, b + base, c + base]);
            t.material.push(material);
            t.double_sided.push(double_sided);
            t.node.push(node);
        }
        Ok(())
    }

    fn light(
        &mut self,
        light: &::gltf::json::extensions::scene::khr_lights_punctual::Light,
        world: Mat4,
    ) {
        use ::gltf::json::extensions::scene::khr_lights_punctual::Type;
        use ::gltf::json::validation::Checked;
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let color = Vec3::from(light.color) * light.intensity.max(0.0);
        let attenuation = match light.range {
            Some(r) if r.is_finite() && r > 0.0 => Attenuation::Range(r),
            _ => Attenuation::InverseSquare,
        };
        let ok = position.is_finite() && color.is_finite();
        let aimed = direction.is_finite() && direction != Vec3::ZERO;
        let lights = &mut self.scene.lights;
        let spot = light
            .spot
            .as_ref()
            .map(|s| (s.inner_cone_angle, s.outer_cone_angle));
        match (&light.type_, spot) {
            (Checked::Valid(Type::Directional), _) if ok && aimed => {
                lights.push_directional(direction, color)
            }
            (Checked::Valid(Type::Point), _) if ok => {
                lights.push_point(position, color, attenuation)
            }
            (Checked::Valid(Type::Spot), Some((inner, outer)))
                if ok && aimed && inner.is_finite() && outer.is_finite() =>
            {
                let outer = outer.clamp(0.0, std::f32::consts::FRAC_PI_2);
                let inner = inner.clamp(0.0, outer);
                lights.push_spot(
                    position,
                    direction,
                    color,
                    attenuation,
                    0.0,
                    Some(Cone { inner, outer }),
                    None,
                );
            }
            _ => {
                self.stats.lights_skipped += 1;
                return;
            }
        }
        self.stats.lights += 1;
    }

    /// Reads the camera from its JSON: gltf's `Camera::projection` unwraps the member named by
    /// `type`, which validation does not require to exist.
    fn camera_from(&self, cam: &::gltf::json::Camera, world: Mat4) -> Option<Camera> {
        use ::gltf::json::camera::Type;
        use ::gltf::json::validation::Checked;
        let (_, rotation, translation) = world.to_scale_rotation_translation();
        let view = Mat4::from_rotation_translation(rotation.normalize(), translation).inverse();
        let size_for = |aspect: Option<f32>| {
            aspect
                .filter(|a| a.is_finite() && *a > 0.0)
                .and_then(|a| {
                    let w = (480.0 * a).round().clamp(1.0, FrameSize::MAX_SIDE as f32) as u32;
                    FrameSize::new(w, 480).ok()
                })
                .unwrap_or_default()
        };
        let (projection, size) = match (&cam.type_, &cam.perspective, &cam.orthographic) {
            (Checked::Valid(Type::Perspective), Some(p), _) => {
                let near = p.znear;
                let far = p.zfar.unwrap_or_else(|| {
                    let eye = translation;
                    let reach = self
                        .scene
                        .bounds()
                        .map_or(0.0, |b| (b.center() - eye).length() + b.radius());
                    (reach * 1.5).max(near * 100.0)
                });
                (
                    Projection::Perspective {
                        fov_y: p.yfov,
                        near,
                        far,
                    },
                    size_for(p.aspect_ratio),
                )
            }
            (Checked::Valid(Type::Orthographic), _, Some(o)) => {
                let (xmag, ymag) = (o.xmag.abs(), o.ymag.abs());
                (
                    Projection::Parallel {
                        height: 2.0 * ymag,
                        near: o.znear,
                        far: o.zfar,
                    },
                    size_for(Some(xmag / ymag)),
                )
            }
            _ => return None,
        };
        let camera = Camera {
            view,
            projection,
            size,
        };
        camera.is_valid().then_some(camera)
    }

    fn finish(self) -> Result<Loaded, IoError> {
        let mut stats = self.stats;
        stats.triangles = self.scene.triangles.len();
        stats.vertices = self.scene.vertices.len();
        self.scene
            .validate()
            .map_err(|source| IoError::InvalidScene {
                file: self.ctx.file.to_path_buf(),
                source,
            })?;
        Ok(Loaded {
            scene: self.scene,
            stats,
        })
    }
}

/// Expands a triangle list, strip or fan into triangles (local vertex indices).
fn expand(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (0..idx.len().saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i], idx[i + 2], idx[i + 1]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..idx.len().saturating_sub(1))
            .map(|i| [idx[i], idx[i + 1], idx[0]])
            .collect(),
        _ => idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_winding_alternates() {
        assert_eq!(
            expand(Mode::TriangleStrip, &[0, 1, 2, 3, 4]),
            vec![[0, 1, 2], [1, 3, 2], [2, 3, 4]]
        );
    }

    #[test]
    fn fan_pivots_on_first() {
        assert_eq!(
            expand(Mode::TriangleFan, &[0, 1, 2, 3]),
            vec![[1, 2, 0], [2, 3, 0]]
        );
        assert!(expand(Mode::TriangleFan, &[0, 1]).is_empty());
    }

    #[test]
    fn list_ignores_trailing_indices() {
        assert_eq!(expand(Mode::Triangles, &[0, 1, 2, 3]), vec![[0, 1, 2]]);
    }

    #[test]
    fn phong_mapping_endpoints() {
        let (ka, kd, ks, n) = phong_from_metallic_roughness(Vec3::new(0.8, 0.0, 0.0), 0.0, 1.0);
        assert_eq!(kd, Vec3::new(0.8, 0.0, 0.0));
        assert_eq!(ka, kd);
        assert_eq!(ks, Vec3::splat(0.04));
        assert_eq!(n, 1.0);
        let (_, kd, ks, n) = phong_from_metallic_roughness(Vec3::new(1.0, 0.5, 0.0), 1.0, 0.5);
        assert_eq!(kd, Vec3::ZERO);
        assert_eq!(ks, Vec3::new(1.0, 0.5, 0.0));
        assert!(
            (n - 30.0).abs() < 1e-4,
            "α = 0.25 gives n = 2/0.0625 − 2 = 30, got {n}"
        );
        let (_, _, _, n) = phong_from_metallic_roughness(Vec3::ONE, 0.0, 0.0);
        assert_eq!(n, 1024.0);
    }
}
