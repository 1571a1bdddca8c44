//! `prism-io` is the only Prism crate that touches files. It reads glTF 2.0 (`.gltf`, `.glb`) and
//! Wavefront OBJ into the world-space tables of a [`prism_core::Scene`], and writes PNG: linear
//! images (the one place the sRGB transfer function is applied for output), depth buffers and
//! triangle-id buffers (false colour, or raw little-endian `u32`).
//!
//! Input from files is hostile until proven otherwise: every loader validates bounds, indices
//! and types before reading, returns an [`IoError`] naming the file and the fault, never panics,
//! and hands back a scene that passes [`prism_core::Scene::validate`].
//!
//! ```
//! use std::path::Path;
//!
//! // A one-triangle glTF with its buffer embedded as base64 (three VEC3 float positions).
//! let positions: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
//!     .iter()
//!     .flat_map(|v| v.to_le_bytes())
//!     .collect();
//! let json = format!(
//!     r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
//!     "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
//!     "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}}],
//!     "bufferViews":[{{"buffer":0,"byteLength":36}}],
//!     "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
//!     prism_io::base64_encode(&positions)
//! );
//! let loaded = prism_io::gltf::load_slice(json.as_bytes(), None).unwrap();
//! assert_eq!(loaded.stats.triangles, 1);
//! assert_eq!(loaded.scene.triangles.len(), 1);
//! assert!(loaded.scene.validate().is_ok());
//!
//! // Missing files are errors that name the file.
//! let err = prism_io::load(Path::new("no/such/model.glb")).unwrap_err();
//! assert!(err.to_string().contains("no/such/model.glb"));
//! ```
#![forbid(unsafe_code)]

mod error;
pub mod gltf;
pub mod obj;
pub mod png;

use std::path::Path;

pub use error::IoError;
use prism_core::Scene;

/// A loaded scene and what the loader did to get it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Loaded {
    /// The scene, validated.
    pub scene: Scene,
    /// Counts of what was read, skipped and repaired.
    pub stats: LoadStats,
}

/// What a loader read, skipped and repaired.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadStats {
    /// Node instances visited (glTF; OBJ: models).
    pub nodes: usize,
    /// Triangle primitives (strip, fan, list) turned into triangles, counted per instance
    /// (OBJ: models).
    pub primitives: usize,
    /// Triangles in the scene (after drops).
    pub triangles: usize,
    /// Vertices in the scene.
    pub vertices: usize,
    /// POINTS primitives skipped.
    pub points_skipped: usize,
    /// LINES, LINE_LOOP and LINE_STRIP primitives skipped.
    pub lines_skipped: usize,
    /// Triangle primitives skipped because they have no POSITION attribute.
    pub no_position_skipped: usize,
    /// Triangles dropped because a vertex position is NaN or infinite (in the file or after the
    /// node transform).
    pub non_finite_dropped: usize,
    /// Zero-area triangles (kept in the scene; rasterisers cover no pixel for them).
    pub degenerate: usize,
    /// Lights read into the light table.
    pub lights: usize,
    /// Lights skipped because their numbers are not finite (or a spot/directional has no aim).
    pub lights_skipped: usize,
    /// True when the file placed a camera whose numbers were unusable (it was dropped).
    pub camera_rejected: bool,
    /// OBJ: `.mtl` libraries named by `mtllib` that could not be read (missing, not a regular
    /// file, past [`obj::MAX_MTL_BYTES`] or [`obj::MAX_MTL_MATERIALS`], or loaded from memory
    /// with nothing to read them from), each name counted once. The models that use their
    /// materials get the default grey.
    pub material_libraries_unread: usize,
    /// OBJ: `newmtl`, `Ka`, `Kd`, `Ks` and `Ns` statements in `.mtl` libraries that could not be
    /// read (no name, missing or non-numeric values, `spectral` and `xyz` colours); the
    /// material keeps its default for that value.
    pub material_statements_skipped: usize,
}

/// Reads a file's first `max` bytes (all of it when shorter), refusing anything but a regular
/// file: a device such as `/dev/zero` never ends, and opening a FIFO blocks until a writer opens
/// it. The read stops at the length the file's metadata reports, so files of the kernel's
/// pseudo file systems that report 0 (`/proc/self/pagemap` holds terabytes) read as empty. A
/// file named inside a model is input from outside like the model itself.
pub(crate) fn read_file(path: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind, Read};
    // `metadata` follows symbolic links, so a link to a device is refused too.
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file"
        };
        return Err(Error::new(ErrorKind::InvalidInput, what));
    }
    let len = meta.len().min(max);
    let mut bytes = Vec::with_capacity(usize::try_from(len.min(1 << 30)).unwrap_or(0));
    std::fs::File::open(path)?
        .take(len)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Loads a model, choosing the format by the extension: `.gltf`/`.glb` ([`gltf::load`]) or
/// `.obj` ([`obj::load`]), case-insensitively.
///
/// # Errors
/// [`IoError::UnknownFormat`] for other extensions; otherwise the format loader's errors.
pub fn load(path: &Path) -> Result<Loaded, IoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("gltf" | "glb") => gltf::load(path),
        Some("obj") => obj::load(path),
        _ => Err(IoError::UnknownFormat {
            file: path.to_path_buf(),
        }),
    }
}

/// Standard base64 with padding: handy for building glTF `data:` URIs in tests and examples.
#[must_use]
pub fn base64_encode(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}
