//! The one error type of the crate. Every variant names the file and the fault in one line, so a
//! message can go straight to a user.

use std::path::PathBuf;

use prism_core::SceneError;
use thiserror::Error;

/// Why a file could not be read or written.
///
/// `file` is the path as given; for [`crate::gltf::load_slice`] it is `<memory>` (or
/// `<base_dir>/<memory>` when a base directory was passed).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum IoError {
    /// The file could not be opened or read (missing, unreadable, a directory...).
    #[error("{}: cannot read file: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file could not be created or written.
    #[error("{}: cannot write file: {source}", file.display())]
    Write {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The extension names no format this crate reads.
    #[error("{}: unknown extension (expected .gltf, .glb or .obj)", file.display())]
    UnknownFormat {
        /// The file.
        file: PathBuf,
    },
    /// The bytes are not a glTF 2.0 document (bad JSON, failed glTF validation, wrong version).
    #[error("{}: not a valid glTF 2.0 file: {reason}", file.display())]
    NotGltf {
        /// The file.
        file: PathBuf,
        /// What the parser or validator said.
        reason: String,
    },
    /// A binary glTF (`.glb`) container whose header or chunks are cut short or inconsistent.
    #[error("{}: truncated or malformed .glb: {reason}", file.display())]
    Glb {
        /// The file.
        file: PathBuf,
        /// Which part is wrong.
        reason: String,
    },
    /// A glTF buffer could not be loaded (missing .bin, bad base64, shorter than declared).
    #[error("{}: buffer {buffer}: {reason}", file.display())]
    Buffer {
        /// The file.
        file: PathBuf,
        /// The glTF buffer index.
        buffer: usize,
        /// What is wrong.
        reason: String,
    },
    /// An accessor reaches past the end of its buffer view or buffer.
    #[error(
        "{}: accessor {accessor} ({what}) needs bytes up to {needed}, but only {available} are there",
        file.display()
    )]
    AccessorBounds {
        /// The file.
        file: PathBuf,
        /// The glTF accessor index.
        accessor: usize,
        /// Which part: `"buffer view"`, `"buffer"`, `"sparse indices"`, `"sparse values"`.
        what: &'static str,
        /// The end offset the accessor needs.
        needed: u64,
        /// The bytes available.
        available: u64,
    },
    /// An accessor has the wrong type or component type for its use (e.g. POSITION as VEC2).
    #[error("{}: accessor {accessor} used as {semantic} is {found}, expected {expected}", file.display())]
    AccessorType {
        /// The file.
        file: PathBuf,
        /// The glTF accessor index.
        accessor: usize,
        /// The attribute or role (`POSITION`, `indices`, ...).
        semantic: &'static str,
        /// What the file declares.
        found: String,
        /// What the role allows.
        expected: &'static str,
    },
    /// A vertex index (or sparse index) is not below the number of elements it addresses.
    #[error(
        "{}: {context}: index {index} is out of range (only {count} elements)",
        file.display()
    )]
    IndexOutOfRange {
        /// The file.
        file: PathBuf,
        /// Where, e.g. `mesh 0 primitive 1` or `accessor 3 sparse indices`.
        context: String,
        /// The offending index.
        index: u64,
        /// The number of elements available.
        count: u64,
    },
    /// A feature the loader does not support (or refuses, like cyclic node graphs).
    #[error("{}: unsupported: {what}", file.display())]
    Unsupported {
        /// The file.
        file: PathBuf,
        /// What is not supported.
        what: String,
    },
    /// The content exceeds a limit of the loader or of the scene tables.
    #[error("{}: too large: {what}", file.display())]
    TooLarge {
        /// The file.
        file: PathBuf,
        /// Which limit.
        what: String,
    },
    /// The OBJ (or its .mtl) could not be parsed.
    #[error("{}: cannot parse OBJ: {reason}", file.display())]
    Obj {
        /// The file.
        file: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// The assembled scene failed [`prism_core::Scene::validate`] (a loader bug: it should
    /// repair or reject all bad input before this point).
    #[error("{}: loaded scene is invalid: {source}", file.display())]
    InvalidScene {
        /// The file.
        file: PathBuf,
        /// The validator's finding.
        source: SceneError,
    },
    /// Encoding or writing a PNG failed.
    #[error("{}: cannot write PNG: {source}", file.display())]
    PngWrite {
        /// The file.
        file: PathBuf,
        /// The encoder's reason.
        source: image::ImageError,
    },
    /// Reading or decoding an image failed.
    #[error("{}: cannot read image: {source}", file.display())]
    PngRead {
        /// The file.
        file: PathBuf,
        /// The decoder's reason.
        source: image::ImageError,
    },
    /// The pixel data handed to a writer does not match its stated size, or the size is unusable.
    #[error("{}: bad image data: {reason}", file.display())]
    ImageData {
        /// The file that was to be written.
        file: PathBuf,
        /// What does not match.
        reason: String,
    },
}
