//! The depth (z) buffer: every selected triangle's covered pixel centres take the triangle when it
//! is [closer](prism_core::VisibilityBuffer::closer) than what the buffer holds (smaller depth, or
//! equal depth and a lower row id).
//!
//! # Design
//! The frame is cut into square tiles of [`TILE`] × [`TILE`] pixels, whose depth and id (32 KiB)
//! stay in the L2 cache while every triangle that touches the tile is drawn into them.
//!
//! 1. **Setup and binning** ([`bin`]): the selection is cut into fixed chunks of rows; each chunk
//!    (one rayon task) sets its triangles up once with [`TriangleSetup::new`], keeps a compact
//!    copy of what the inner loop needs (edge functions divided by the sub-pixel scale so that
//!    they fit `i32` lanes, the depth plane, the bounding box, the row), and sorts them into
//!    per-tile bins with a counting sort (count, prefix sum, scatter). Bins are read back in chunk
//!    order, so every tile sees its triangles in selection order whatever the thread count.
//! 2. **Tiles** ([`raster`]): one rayon task per band of tiles (a band is [`TILE`] rows of the
//!    frame, a contiguous slice of both buffers, cleared with one `fill`). In each tile every
//!    binned triangle is classified against the tile's corners edge by edge: outside one edge →
//!    skipped; inside an edge → that edge is dropped from the per-pixel test; inside all three →
//!    the tile part is drawn with no edge test at all. The remaining pixels are stepped in blocks
//!    of [`LANES`] with fixed-size arrays (`i32` edge values, `f32` depths, `u32` ids, branch-free
//!    selects), which the compiler turns into SIMD.
//!    Tiles draw straight into the frame (a tile touches only its `TILE` × `TILE` part of the
//!    band, which stays in cache), so there is no copy, and the clear is part of the band's task.
//!
//! Depth is evaluated per pixel with exactly the expression of [`TriangleSetup::depth_at`]
//! (never stepped incrementally, which would change bits), coverage is the exact integer edge test
//! of the shared setup, and each pixel sees the same fragments in the same order as the reference
//! scan ([`render_reference`]), so the result — depth bits, ids and statistics — is identical to it
//! for any thread count.

pub mod bin;
pub mod raster;

use prism_core::raster::TriangleSetup;
use prism_core::{ScreenTriangles, VisibilityBuffer};
use rayon::prelude::*;

/// Side of a square tile in pixels.
pub const TILE: usize = 64;
/// Pixels per block in the inner loop.
pub const LANES: usize = 4;

/// What the z-buffer did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ZBufferStats {
    /// Triangles set up (those with area that touch the frame).
    pub triangles: usize,
    /// Pixel centres covered (fragments), before the depth test.
    pub fragments: usize,
    /// Fragments that won the depth test when they were drawn.
    pub writes: usize,
    /// Tile × triangle pairs binned (0 for the reference scan).
    pub bin_entries: usize,
    /// Bin entries rejected by the tile-corner test without touching a pixel.
    pub tile_rejects: usize,
    /// Bin entries drawn with no per-pixel edge test (tile part fully inside the triangle).
    pub tile_accepts: usize,
}

impl ZBufferStats {
    /// One JSON object of the counters.
    #[must_use]
    pub fn json(&self) -> String {
        format!(
            "{{\"triangles\":{},\"fragments\":{},\"writes\":{},\"bin_entries\":{},\"tile_rejects\":{},\"tile_accepts\":{}}}",
            self.triangles,
            self.fragments,
            self.writes,
            self.bin_entries,
            self.tile_rejects,
            self.tile_accepts
        )
    }

    fn add(&mut self, o: &ZBufferStats) {
        self.triangles += o.triangles;
        self.fragments += o.fragments;
        self.writes += o.writes;
        self.bin_entries += o.bin_entries;
        self.tile_rejects += o.tile_rejects;
        self.tile_accepts += o.tile_accepts;
    }
}

/// How the z-buffer runs. The result is bit-identical for every setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ZBufferConfig {
    /// Use rayon's current thread pool for binning and tiles.
    pub parallel: bool,
}

impl Default for ZBufferConfig {
    fn default() -> Self {
        ZBufferConfig { parallel: true }
    }
}

/// Renders the rows in `selection` of `tris` into a new buffer (tiled, parallel).
///
/// # Panics
/// If a selected row is out of range.
#[must_use]
pub fn render(tris: &ScreenTriangles, selection: &[u32]) -> VisibilityBuffer {
    let mut vis = VisibilityBuffer::new(tris.size);
    render_into(tris, selection, &mut vis);
    vis
}

/// Renders the rows in `selection` of `tris` into `vis` (cleared first), tiled and parallel.
///
/// # Panics
/// If a selected row is out of range.
pub fn render_into(
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
) -> ZBufferStats {
    render_with(tris, selection, vis, &ZBufferConfig::default())
}

/// Renders the rows in `selection` of `tris` into `vis` (every pixel is rewritten) with `config`.
///
/// # Panics
/// If a selected row is out of range.
pub fn render_with(
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
    config: &ZBufferConfig,
) -> ZBufferStats {
    let size = tris.size;
    // Every band is cleared by its own task, so only a size change needs the buffers rebuilt.
    if vis.size() != size || vis.id.len() != size.pixels() || vis.depth.len() != size.pixels() {
        vis.clear(size);
    }
    let grid = bin::TileGrid::new(size);
    let bins = bin::bin(tris, selection, &grid, config.parallel);
    let width = size.width() as usize;
    let band = TILE * width;
    let mut stats = ZBufferStats::default();
    for c in &bins {
        stats.triangles += c.set_up;
    }
    let work = |(ty, (depth, id)): (usize, (&mut [f32], &mut [u32]))| {
        let mut s = ZBufferStats::default();
        let mut band = raster::Band {
            depth,
            id,
            width,
            y0: (ty * TILE) as i32,
        };
        raster::draw_band(&grid, ty, &bins, &mut band, &mut s);
        s
    };
    let parts: Vec<ZBufferStats> = if config.parallel {
        vis.depth
            .par_chunks_mut(band)
            .zip(vis.id.par_chunks_mut(band))
            .enumerate()
            .with_max_len(1)
            .map(work)
            .collect()
    } else {
        vis.depth
            .chunks_mut(band)
            .zip(vis.id.chunks_mut(band))
            .enumerate()
            .map(work)
            .collect()
    };
    for p in &parts {
        stats.add(p);
    }
    stats
}

/// The straightforward reference scan (the lead's original z-buffer): every selected triangle in
/// order, every pixel of its bounding box, the shared `covers` and `depth_at`. Kept as the oracle
/// for tests and as the benches' baseline.
///
/// # Panics
/// If a selected row is out of range.
pub fn render_reference(
    tris: &ScreenTriangles,
    selection: &[u32],
    vis: &mut VisibilityBuffer,
) -> ZBufferStats {
    vis.clear(tris.size);
    let width = tris.size.width() as usize;
    let mut stats = ZBufferStats::default();
    for &row in selection {
        let Some(setup) = TriangleSetup::new(tris, row as usize) else {
            continue;
        };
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
