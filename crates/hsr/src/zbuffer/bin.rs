//! Triangle setup and binning into tiles: deterministic for any thread count.
//!
//! The selection is cut into chunks of [`CHUNK`] rows (a fixed size, so the chunking itself does
//! not depend on the thread count). Each chunk sets its triangles up once and sorts them into
//! per-tile bins with a counting sort into one flat array (`offsets` per tile, compressed-row
//! style). A tile reads its triangles chunk after chunk, each chunk's bin in order: selection
//! order.

use prism_core::raster::{PixelRect, SUBPIXEL_ONE, TriangleSetup};
use prism_core::{FrameSize, ScreenTriangles};
use rayon::prelude::*;

use super::TILE;

/// Rows of the selection set up and binned by one task.
pub const CHUNK: usize = 4096;

/// The tile grid over a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileGrid {
    /// Frame width in pixels.
    pub width: i32,
    /// Frame height in pixels.
    pub height: i32,
    /// Tiles across.
    pub cols: usize,
    /// Tiles down.
    pub rows: usize,
}

impl TileGrid {
    /// The grid of [`TILE`]-pixel tiles covering `size` (the last row and column may be partial).
    #[must_use]
    pub fn new(size: FrameSize) -> Self {
        let (w, h) = (size.width() as usize, size.height() as usize);
        TileGrid {
            width: w as i32,
            height: h as i32,
            cols: w.div_ceil(TILE),
            rows: h.div_ceil(TILE),
        }
    }

    /// Number of tiles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.cols * self.rows
    }

    /// True for a grid without tiles (never, for a valid frame size).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The pixels of tile `(tx, ty)`, clipped to the frame.
    #[must_use]
    pub fn rect(&self, tx: usize, ty: usize) -> PixelRect {
        let (x0, y0) = ((tx * TILE) as i32, (ty * TILE) as i32);
        PixelRect {
            x0,
            y0,
            x1: (x0 + TILE as i32).min(self.width),
            y1: (y0 + TILE as i32).min(self.height),
        }
    }
}

/// What the tile loop needs of one triangle (a compact copy of its [`TriangleSetup`]).
///
/// Edge `i` is `e(x, y) = ea[i]·x + eb[i]·y + ec[i]` with the pixel centre inside iff `e ≥ 0`:
/// the shared edge function `E = a·x + b·y + c` with `E ≥ bias`, divided exactly by the
/// sub-pixel scale (`a` and `b` are multiples of it, so `E ≥ bias ⟺ e ≥ 0` with
/// `ec = ⌊(c − bias) / scale⌋`). The smaller values let tiles use `i32` lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BinTri {
    /// x gradients of the three edges.
    pub ea: [i64; 3],
    /// y gradients of the three edges.
    pub eb: [i64; 3],
    /// Offsets of the three edges (fill rule folded in).
    pub ec: [i64; 3],
    /// Covered pixels are inside this rectangle (clamped to the frame, not empty).
    pub bbox: PixelRect,
    /// Depth plane reference column.
    pub zx0: i32,
    /// Depth plane reference row.
    pub zy0: i32,
    /// Depth at the reference pixel.
    pub z0: f32,
    /// Depth change per column.
    pub dzdx: f32,
    /// Depth change per row.
    pub dzdy: f32,
    /// The `ScreenTriangles` row.
    pub row: u32,
}

impl BinTri {
    /// The compact form of a setup.
    #[must_use]
    pub fn new(setup: &TriangleSetup, row: u32) -> Self {
        let one = i64::from(SUBPIXEL_ONE);
        let scaled = setup.edge.iter().all(|e| e.a % one == 0 && e.b % one == 0);
        let s = if scaled { one } else { 1 };
        let ea = setup.edge.map(|e| e.a / s);
        let eb = setup.edge.map(|e| e.b / s);
        let ec = setup.edge.map(|e| (e.c - e.bias).div_euclid(s));
        let d = setup.depth;
        BinTri {
            ea,
            eb,
            ec,
            bbox: setup.bbox,
            zx0: d.x0,
            zy0: d.y0,
            z0: d.z0,
            dzdx: d.dzdx,
            dzdy: d.dzdy,
            row,
        }
    }

    /// The value of edge `i` at pixel `(x, y)` (exact).
    #[inline]
    #[must_use]
    pub fn edge(&self, i: usize, x: i32, y: i32) -> i64 {
        self.ea[i] * i64::from(x) + self.eb[i] * i64::from(y) + self.ec[i]
    }

    /// The depth at pixel `(x, y)`: the exact expression of `DepthPlane::at`.
    #[inline]
    #[must_use]
    pub fn depth_at(&self, x: i32, y: i32) -> f32 {
        (self.z0 + self.dzdx * (x - self.zx0) as f32) + self.dzdy * (y - self.zy0) as f32
    }
}

/// One chunk's triangles and their bins.
#[derive(Clone, Debug, Default)]
pub struct Chunk {
    /// Triangles set up (including those whose box misses the frame).
    pub set_up: usize,
    /// Triangles that touch the frame, in selection order.
    pub tris: Vec<BinTri>,
    /// `items[offsets[t]..offsets[t + 1]]` are the indices into `tris` binned to tile `t`.
    pub offsets: Vec<u32>,
    /// Bin contents.
    pub items: Vec<u32>,
}

impl Chunk {
    /// The triangles binned to tile `t`, in selection order.
    #[inline]
    pub fn bin(&self, t: usize) -> impl Iterator<Item = &BinTri> {
        self.items[self.offsets[t] as usize..self.offsets[t + 1] as usize]
            .iter()
            .map(|&i| &self.tris[i as usize])
    }
}

fn tile_span(grid: &TileGrid, b: &PixelRect) -> (usize, usize, usize, usize) {
    let t = TILE as i32;
    let (tx0, ty0) = ((b.x0 / t) as usize, (b.y0 / t) as usize);
    let (tx1, ty1) = (((b.x1 - 1) / t) as usize + 1, ((b.y1 - 1) / t) as usize + 1);
    (tx0, ty0, tx1.min(grid.cols), ty1.min(grid.rows))
}

fn bin_chunk(tris: &ScreenTriangles, rows: &[u32], grid: &TileGrid) -> Chunk {
    let mut chunk = Chunk {
        offsets: vec![0; grid.len() + 1],
        ..Chunk::default()
    };
    chunk.tris.reserve(rows.len());
    // Count: offsets[t + 1] counts tile t's entries.
    for &row in rows {
        let Some(setup) = TriangleSetup::new(tris, row as usize) else {
            continue;
        };
        chunk.set_up += 1;
        if setup.bbox.is_empty() {
            continue;
        }
        let (tx0, ty0, tx1, ty1) = tile_span(grid, &setup.bbox);
        for ty in ty0..ty1 {
            for c in &mut chunk.offsets[ty * grid.cols + tx0 + 1..ty * grid.cols + tx1 + 1] {
                *c += 1;
            }
        }
        chunk.tris.push(BinTri::new(&setup, row));
    }
    // Prefix sum, then scatter in order.
    for t in 0..grid.len() {
        chunk.offsets[t + 1] += chunk.offsets[t];
    }
    let total = chunk.offsets[grid.len()] as usize;
    chunk.items = vec![0; total];
    let mut cursor: Vec<u32> = chunk.offsets[..grid.len()].to_vec();
    for (i, tri) in chunk.tris.iter().enumerate() {
        let (tx0, ty0, tx1, ty1) = tile_span(grid, &tri.bbox);
        for ty in ty0..ty1 {
            for c in &mut cursor[ty * grid.cols + tx0..ty * grid.cols + tx1] {
                chunk.items[*c as usize] = i as u32;
                *c += 1;
            }
        }
    }
    chunk
}

/// Sets up and bins the selected rows, chunk by chunk (in parallel when asked).
///
/// # Panics
/// If a selected row is out of range.
#[must_use]
pub fn bin(
    tris: &ScreenTriangles,
    selection: &[u32],
    grid: &TileGrid,
    parallel: bool,
) -> Vec<Chunk> {
    if parallel {
        selection
            .par_chunks(CHUNK)
            .map(|rows| bin_chunk(tris, rows, grid))
            .collect()
    } else {
        selection
            .chunks(CHUNK)
            .map(|rows| bin_chunk(tris, rows, grid))
            .collect()
    }
}
