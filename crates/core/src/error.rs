//! Typed errors for data that comes from outside: user-built tables and frame sizes.

use thiserror::Error;

/// Why a scene's tables are not valid. Returned by [`crate::Scene::validate`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    /// Two columns of one table have different lengths.
    #[error("table {table}: column {column} has {len} rows, expected {expected}")]
    ColumnLength {
        /// The table's name.
        table: &'static str,
        /// The column's name.
        column: &'static str,
        /// Its length.
        len: usize,
        /// The table's row count.
        expected: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "triangle {triangle} refers to vertex {vertex}, but there are only {vertices} vertices"
    )]
    VertexOutOfRange {
        /// The triangle row.
        triangle: usize,
        /// The vertex index it names.
        vertex: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A triangle refers to a material that does not exist.
    #[error(
        "triangle {triangle} refers to material {material}, but there are only {materials} materials"
    )]
    MaterialOutOfRange {
        /// The triangle row.
        triangle: usize,
        /// The material index it names.
        material: u32,
        /// Number of materials.
        materials: usize,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{table} row {row}: {column} is not finite")]
    NotFinite {
        /// The table's name.
        table: &'static str,
        /// The column's name.
        column: &'static str,
        /// The row.
        row: usize,
    },
    /// More rows than a `u32` id can address.
    #[error("table {table} has {len} rows; ids are 32-bit, at most {max}")]
    TooManyRows {
        /// The table's name.
        table: &'static str,
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
}

/// Why a frame size was refused. Returned by [`crate::FrameSize::new`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SizeError {
    /// Width or height is zero.
    #[error("frame size {width}x{height} is empty: both sides must be at least 1 pixel")]
    Empty {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// A side is larger than the raster supports.
    #[error(
        "frame size {width}x{height} is too large: its buffers would need {} (the limit is {max} pixels per side)",
        human_bytes(*bytes)
    )]
    TooLarge {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Bytes the frame's buffers would need.
        bytes: u64,
        /// The largest allowed side.
        max: u32,
    },
}

/// Formats a byte count with a binary unit, e.g. `190.7 GiB`.
#[must_use]
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}
