//! The depth (z) buffer: every selected triangle is scanned over its bounding box; a covered pixel
//! centre takes the triangle when it is [closer](prism_core::VisibilityBuffer::closer) than what
//! the buffer holds (smaller depth, or equal depth and a lower row id). Because the tie rule is a
//! total order on (depth, id), the result does not depend on the order triangles are drawn in.

use prism_core::raster::TriangleSetup;
use prism_core::{ScreenTriangles, VisibilityBuffer};

/// What the z-buffer did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ZBufferStats {
    /// Triangles set up.
    pub triangles: usize,
    /// Pixel centres covered (fragments), before the depth test.
    pub fragments: usize,
    /// Fragments that won the depth test when they were drawn.
    pub writes: usize,
}

/// Renders the rows in `selection` of `tris` into a new buffer.
#[must_use]
pub fn render(tris: &ScreenTriangles, selection: &[u32]) -> VisibilityBuffer {
    let mut vis = VisibilityBuffer::new(tris.size);
    render_into(tris, selection, &mut vis);
    vis
}

/// Renders the rows in `selection` of `tris` into `vis` (cleared first).
///
/// # Panics
/// If a selected row is out of range.
pub fn render_into(tris: &ScreenTriangles, selection: &[u32], vis: &mut VisibilityBuffer) -> ZBufferStats {
    vis.clear(tris.size);
    let width = tris.size.width() as usize;
    let mut stats = ZBufferStats::default();
    for &row in selection {
        let Some(setup) = TriangleSetup::new(tris, row as usize) else { continue };
        stats.triangles += 1;
        let b = setup.bbox;
        for y in b.y0..b.y1 {
            let line = y as usize * width;
            for x in b.x0..b.x1 {
                if setup.covers(x, y) {
                    stats.fragments += 1;
                    if vis.test_and_set(line + x as usize, row, setup.depth_at(x, y)) {
                        stats.writes += 1;
                    }
                }
            }
        }
    }
    stats
}
