//! PNG out (and in): linear images, depth buffers and triangle-id buffers.
//!
//! [`write_image`] is the one place the sRGB transfer function is applied for output (through
//! [`prism_color::rgb::linear_planes_to_srgb8`], exact to the 8-bit code). Depth and id pictures
//! are visualisations of data, not colours, and are written as 8-bit codes directly.

use std::path::Path;

use image::{ExtendedColorType, ImageFormat};
use prism_core::{Image, TriangleId, VisibilityBuffer};

use crate::IoError;

/// Grey level of the farthest covered pixel in [`write_depth`] (the nearest is 255, background
/// 0), so that the far end of a scene stays distinguishable from the background.
pub const DEPTH_FAR_GREY: u8 = 48;

fn data_err(path: &Path, reason: String) -> IoError {
    IoError::ImageData {
        file: path.to_path_buf(),
        reason,
    }
}

fn pixels(path: &Path, width: u32, height: u32) -> Result<usize, IoError> {
    if width == 0 || height == 0 {
        return Err(data_err(
            path,
            format!("image size {width}x{height} is empty"),
        ));
    }
    (width as usize)
        .checked_mul(height as usize)
        .filter(|&n| n.checked_mul(4).is_some())
        .ok_or_else(|| data_err(path, format!("image size {width}x{height} is too large")))
}

/// Writes interleaved 8-bit RGB (`width · height · 3` bytes, row-major from the top-left) as PNG.
///
/// # Errors
/// [`IoError::ImageData`] when `data` has the wrong length or a side is 0; [`IoError::PngWrite`]
/// when encoding or writing fails.
pub fn write_rgb8(path: &Path, width: u32, height: u32, data: &[u8]) -> Result<(), IoError> {
    let n = pixels(path, width, height)?;
    if data.len() != n * 3 {
        return Err(data_err(
            path,
            format!(
                "{width}x{height} RGB needs {} bytes, got {}",
                n * 3,
                data.len()
            ),
        ));
    }
    image::save_buffer_with_format(
        path,
        data,
        width,
        height,
        ExtendedColorType::Rgb8,
        ImageFormat::Png,
    )
    .map_err(|source| IoError::PngWrite {
        file: path.to_path_buf(),
        source,
    })
}

/// Reads any PNG (grey, grey+alpha, RGB, RGBA; 8 or 16 bits) as interleaved 8-bit RGB:
/// `(width, height, data)`. Alpha is dropped, 16-bit samples are rounded to 8 bits.
///
/// # Errors
/// [`IoError::Read`] when the file cannot be opened, [`IoError::PngRead`] when it cannot be
/// decoded.
pub fn read_rgb8(path: &Path) -> Result<(u32, u32, Vec<u8>), IoError> {
    let bytes = crate::read_file(path, u64::MAX).map_err(|source| IoError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|source| IoError::Read {
            file: path.to_path_buf(),
            source,
        })?;
    let img = reader.decode().map_err(|source| IoError::PngRead {
        file: path.to_path_buf(),
        source,
    })?;
    let rgb = img.into_rgb8();
    let (w, h) = rgb.dimensions();
    Ok((w, h, rgb.into_raw()))
}

/// Writes a linear-RGB image as an 8-bit sRGB PNG (values clamped to [0, 1], NaN → 0).
///
/// # Errors
/// [`IoError::ImageData`] when the planes do not match the image size; otherwise as
/// [`write_rgb8`].
pub fn write_image(path: &Path, image: &Image) -> Result<(), IoError> {
    let n = image.size().pixels();
    if image.r.len() != n || image.g.len() != n || image.b.len() != n {
        return Err(data_err(
            path,
            format!(
                "planes have {}/{}/{} samples, the {}x{} image needs {n}",
                image.r.len(),
                image.g.len(),
                image.b.len(),
                image.width(),
                image.height()
            ),
        ));
    }
    let mut out = vec![0u8; n * 3];
    prism_color::rgb::linear_planes_to_srgb8([&image.r, &image.g, &image.b], &mut out);
    write_rgb8(path, image.width(), image.height(), &out)
}

fn check_vis(path: &Path, vis: &VisibilityBuffer, depth: bool) -> Result<usize, IoError> {
    let n = vis.size().pixels();
    if depth && vis.depth.is_empty() && vis.id.len() == n {
        return Err(data_err(
            path,
            "the visibility buffer keeps no depth (it was rendered keeping only the ids)"
                .to_string(),
        ));
    }
    if vis.id.len() != n || (depth && vis.depth.len() != n) {
        return Err(data_err(
            path,
            format!(
                "visibility buffer has {} ids and {} depths, its {}x{} size needs {n}",
                vis.id.len(),
                vis.depth.len(),
                vis.width(),
                vis.height()
            ),
        ));
    }
    Ok(n)
}

/// Writes the depth of the covered pixels as grey: the nearest covered depth is white (255), the
/// farthest [`DEPTH_FAR_GREY`], linearly in between (in the buffer's depth, which is not linear in
/// distance for perspective); uncovered pixels (id `NONE`) and non-finite depths are black. With
/// a single depth value every covered pixel is white.
///
/// # Errors
/// [`IoError::ImageData`] when the buffer's columns do not match its size; otherwise as
/// [`write_rgb8`].
pub fn write_depth(path: &Path, vis: &VisibilityBuffer) -> Result<(), IoError> {
    let n = check_vis(path, vis, true)?;
    let covered = |i: usize| vis.id[i] != VisibilityBuffer::NONE && vis.depth[i].is_finite();
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in (0..n).filter(|&i| covered(i)) {
        lo = lo.min(vis.depth[i]);
        hi = hi.max(vis.depth[i]);
    }
    let span = hi - lo;
    let far = f32::from(DEPTH_FAR_GREY);
    let mut out = vec![0u8; n * 3];
    for (i, px) in out.chunks_exact_mut(3).enumerate() {
        if covered(i) {
            let t = if span > 0.0 && span.is_finite() {
                (vis.depth[i] - lo) / span
            } else {
                0.0
            };
            let g = (255.0 + (far - 255.0) * t).round().clamp(0.0, 255.0) as u8;
            px.fill(g);
        }
    }
    write_rgb8(path, vis.width(), vis.height(), &out)
}

/// The scene triangle id behind each pixel (`source[row]`), or `u32::MAX` for background.
fn scene_ids(
    path: &Path,
    vis: &VisibilityBuffer,
    source: &[TriangleId],
) -> Result<Vec<u32>, IoError> {
    check_vis(path, vis, false)?;
    vis.id
        .iter()
        .map(|&row| {
            if row == VisibilityBuffer::NONE {
                Ok(u32::MAX)
            } else {
                source.get(row as usize).map(|t| t.get()).ok_or_else(|| {
                    data_err(
                        path,
                        format!(
                            "pixel names screen row {row}, but source has {} rows",
                            source.len()
                        ),
                    )
                })
            }
        })
        .collect()
}

/// A bright false colour for a scene triangle id: a hash of the id picks the hue, every channel
/// stays at or above 64 so no triangle looks like the black background. Stable across runs.
#[must_use]
pub fn id_color(id: u32) -> [u8; 3] {
    // SplitMix64's finaliser: neighbouring ids get unrelated colours.
    let mut x = u64::from(id).wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    let c = |shift: u32| 64 + ((x >> shift) & 0xFF) as u8 % 192;
    [c(0), c(8), c(16)]
}

/// Writes the id buffer in false colour ([`id_color`] of the scene triangle id `source[row]`);
/// background black.
///
/// # Errors
/// [`IoError::ImageData`] when a pixel names a row outside `source` or the buffer's columns do
/// not match its size; otherwise as [`write_rgb8`].
pub fn write_ids(
    path: &Path,
    vis: &VisibilityBuffer,
    source: &[TriangleId],
) -> Result<(), IoError> {
    let ids = scene_ids(path, vis, source)?;
    let mut out = vec![0u8; ids.len() * 3];
    for (px, &id) in out.chunks_exact_mut(3).zip(&ids) {
        if id != u32::MAX {
            px.copy_from_slice(&id_color(id));
        }
    }
    write_rgb8(path, vis.width(), vis.height(), &out)
}

/// Writes the id buffer raw: `width × height` little-endian `u32`, row-major from the top-left,
/// each the scene triangle id (`source[row]`) of the visible surface, `u32::MAX` for background.
/// No header: the size comes from elsewhere (e.g. a PNG written alongside).
///
/// # Errors
/// [`IoError::ImageData`] as [`write_ids`]; [`IoError::Write`] when the file cannot be written.
pub fn write_ids_raw(
    path: &Path,
    vis: &VisibilityBuffer,
    source: &[TriangleId],
) -> Result<(), IoError> {
    let ids = scene_ids(path, vis, source)?;
    let bytes: Vec<u8> = ids.iter().flat_map(|id| id.to_le_bytes()).collect();
    std::fs::write(path, bytes).map_err(|source| IoError::Write {
        file: path.to_path_buf(),
        source,
    })
}
