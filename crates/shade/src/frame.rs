//! Shared machinery of the shading passes: the viewer, which screen rows and scene triangles are
//! visible, per-row triangle setups, the double-sided flip, and the band driver that runs a pixel
//! function over the frame sequentially or with rayon.
//!
//! Every pixel's colour depends only on its own visibility entry and on per-row / per-triangle
//! tables computed before the pixel pass, never on which band or thread computed it, so the image
//! is bit-identical for any thread count and band size.

use glam::Vec3;
use prism_core::raster::{TriangleSetup, source_barycentrics};
use prism_core::{Camera, Image, Scene, ScreenTriangles, VisibilityBuffer};
use rayon::prelude::*;

/// Rows of pixels per parallel work item.
pub(crate) const BAND_ROWS: usize = 16;

/// The direction to the viewer, with the camera's inverse computed once.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Viewer {
    parallel: bool,
    eye: Vec3,
    back: Vec3,
}

impl Viewer {
    pub(crate) fn new(camera: &Camera) -> Self {
        Viewer {
            parallel: camera.projection.is_parallel(),
            eye: camera.eye(),
            back: -camera.forward(),
        }
    }

    /// Same as [`Camera::to_viewer`].
    #[inline]
    pub(crate) fn to_viewer(self, p: Vec3) -> Vec3 {
        if self.parallel {
            self.back
        } else {
            (self.eye - p).normalize_or(self.back)
        }
    }
}

/// Per visible screen row: its setup and source triangle. Rows that are not visible (or whose
/// setup is empty) are `None`.
pub(crate) struct Rows {
    pub(crate) setup: Vec<Option<TriangleSetup>>,
    /// Visible scene triangles (sources of visible rows), ascending, deduplicated.
    pub(crate) triangles: Vec<u32>,
}

/// Marks the visible rows and sets them up.
///
/// # Panics
/// If a visibility id (other than NONE) is not a row of `screen`.
pub(crate) fn visible_rows(
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    parallel: bool,
) -> Rows {
    let mut visible = vec![false; screen.len()];
    for &id in &vis.id {
        if id != VisibilityBuffer::NONE {
            visible[id as usize] = true;
        }
    }
    let set = |(row, &v): (usize, &bool)| {
        if v {
            TriangleSetup::new(screen, row)
        } else {
            None
        }
    };
    let setup: Vec<Option<TriangleSetup>> = if parallel {
        visible.par_iter().enumerate().map(set).collect()
    } else {
        visible.iter().enumerate().map(set).collect()
    };
    let mut triangles: Vec<u32> = visible
        .iter()
        .enumerate()
        .filter(|(_, v)| **v)
        .map(|(row, _)| screen.source[row].get())
        .collect();
    triangles.sort_unstable();
    triangles.dedup();
    Rows { setup, triangles }
}

/// Unit face normal of scene triangle `t`, flipped towards the viewer when the triangle is double
/// sided and seen from its back. The facing of a plane is the same at every point of it (for
/// perspective and parallel views alike), so testing at the centroid decides it exactly.
/// Returns `(normal, centroid, flipped)`.
#[inline]
pub(crate) fn face(scene: &Scene, viewer: &Viewer, t: usize) -> (Vec3, Vec3, bool) {
    let [a, b, c] = scene.triangle_positions(t);
    let n = (b - a).cross(c - a).normalize_or_zero();
    let centroid = (a + b + c) / 3.0;
    let flip = scene.triangles.double_sided[t] && n.dot(viewer.to_viewer(centroid)) < 0.0;
    (if flip { -n } else { n }, centroid, flip)
}

/// The weights of the source triangle's vertices at pixel (x, y) of screen row `row`.
#[inline]
pub(crate) fn weights(
    screen: &ScreenTriangles,
    row: usize,
    setup: &TriangleSetup,
    x: i32,
    y: i32,
) -> Vec3 {
    source_barycentrics(screen, row, setup, x, y)
}

/// One band of the three planes, numbered.
type Band<'a> = (usize, ((&'a mut [f32], &'a mut [f32]), &'a mut [f32]));

/// Runs `pixel(x, y, row)` for every covered pixel and writes its colour; uncovered pixels keep
/// the background `image` was cleared to. `image` must have `vis`'s size.
pub(crate) fn for_each_pixel<F>(vis: &VisibilityBuffer, image: &mut Image, parallel: bool, pixel: F)
where
    F: Fn(i32, i32, usize) -> Vec3 + Sync,
{
    let width = vis.width() as usize;
    let chunk = width * BAND_ROWS;
    let band = |(b, ((r, g), bl)): Band<'_>| {
        let start = b * chunk;
        for (k, &id) in vis.id[start..start + r.len()].iter().enumerate() {
            if id == VisibilityBuffer::NONE {
                continue;
            }
            let i = start + k;
            let c = pixel((i % width) as i32, (i / width) as i32, id as usize);
            r[k] = c.x;
            g[k] = c.y;
            bl[k] = c.z;
        }
    };
    let Image { r, g, b, .. } = image;
    if parallel {
        r.par_chunks_mut(chunk)
            .zip(g.par_chunks_mut(chunk))
            .zip(b.par_chunks_mut(chunk))
            .enumerate()
            .for_each(band);
    } else {
        r.chunks_mut(chunk)
            .zip(g.chunks_mut(chunk))
            .zip(b.chunks_mut(chunk))
            .enumerate()
            .for_each(band);
    }
}
