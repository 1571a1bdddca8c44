//! Drawing binned triangles into one tile: corner tests per edge, then blocks of [`LANES`]
//! pixels as fixed-size arrays (branch-free, so the compiler vectorises them).

use prism_core::VisibilityBuffer;
use prism_core::raster::PixelRect;

use super::bin::{BinTri, Chunk, TileGrid};
use super::{LANES, ZBufferStats};

/// One band of the frame ([`TILE`](super::TILE) rows, or fewer at the bottom): depth and id, row-major with a
/// stride of the frame width. Tiles draw straight into it; the band stays in cache while a tile
/// is drawn because a tile touches only `TILE` × `TILE` pixels of it.
#[derive(Debug)]
pub struct Band<'a> {
    /// Depth per pixel.
    pub depth: &'a mut [f32],
    /// Visible row per pixel.
    pub id: &'a mut [u32],
    /// Frame width (the row stride).
    pub width: usize,
    /// First frame row of the band.
    pub y0: i32,
}

/// Clears `band` (one large `fill` per buffer) and draws every tile of tile row `ty` into it.
pub fn draw_band(
    grid: &TileGrid,
    ty: usize,
    bins: &[Chunk],
    band: &mut Band<'_>,
    stats: &mut ZBufferStats,
) {
    band.depth.fill(1.0);
    band.id.fill(VisibilityBuffer::NONE);
    for tx in 0..grid.cols {
        let r = grid.rect(tx, ty);
        let t = ty * grid.cols + tx;
        for chunk in bins {
            for tri in chunk.bin(t) {
                draw(tri, &r, band, stats);
            }
        }
    }
}

/// The least and greatest value of edge `i` over the pixels `[x0, x1] × [y0, y1]` (inclusive).
#[inline]
fn edge_range(tri: &BinTri, i: usize, x0: i32, y0: i32, x1: i32, y1: i32) -> (i64, i64) {
    let e = tri.edge(i, x0, y0);
    let dx = tri.ea[i] * i64::from(x1 - x0);
    let dy = tri.eb[i] * i64::from(y1 - y0);
    (e + dx.min(0) + dy.min(0), e + dx.max(0) + dy.max(0))
}

/// Draws one triangle into the tile whose pixels are `r`.
fn draw(tri: &BinTri, r: &PixelRect, band: &mut Band<'_>, stats: &mut ZBufferStats) {
    stats.bin_entries += 1;
    let b = tri.bbox.intersect(r);
    if b.is_empty() {
        stats.tile_rejects += 1;
        return;
    }
    // Blocks are aligned to the tile: lanes cover columns [ax0, ax1] (inclusive).
    let lx0 = (b.x0 - r.x0) as usize;
    let lx1 = (b.x1 - r.x0) as usize;
    let (c0, c1) = (lx0 / LANES, lx1.div_ceil(LANES));
    let ax0 = r.x0 + (c0 * LANES) as i32;
    let ax1 = r.x0 + (c1 * LANES) as i32 - 1;
    let (y0, y1) = (b.y0, b.y1 - 1);

    let mut active = [false; 3];
    let mut narrow = true;
    for (i, act) in active.iter_mut().enumerate() {
        let (lo, hi) = edge_range(tri, i, b.x0, y0, b.x1 - 1, y1);
        if hi < 0 {
            stats.tile_rejects += 1;
            return;
        }
        if lo < 0 {
            *act = true;
            let (alo, ahi) = edge_range(tri, i, ax0, y0, ax1, y1);
            narrow &= alo >= i64::from(i32::MIN) && ahi <= i64::from(i32::MAX);
        }
    }
    let any_active = active.iter().any(|&a| a);
    if !any_active {
        stats.tile_accepts += 1;
    }
    // Blocks of the last row may reach past the band's end when the frame width is not a
    // multiple of LANES (lanes past the frame edge are masked and rewrite nothing, but they must
    // stay inside the slice).
    let width = band.width;
    let last = (y1 - band.y0) as usize * width + ax1 as usize;
    if !narrow || last >= band.depth.len() {
        draw_wide(tri, &b, band, stats);
        return;
    }

    // i32 edge values at (ax0, y) and per-lane offsets; edges that hold over the whole rectangle
    // are zeroed so they always pass.
    let mut ea = [0i32; 3];
    let mut eb = [0i32; 3];
    let mut erow = [0i32; 3];
    let mut step = [[0i32; LANES]; 3];
    for i in 0..3 {
        if active[i] {
            ea[i] = tri.ea[i] as i32;
            eb[i] = tri.eb[i] as i32;
            erow[i] = tri.edge(i, ax0, y0) as i32;
            for (k, s) in step[i].iter_mut().enumerate() {
                *s = ea[i].wrapping_mul(k as i32);
            }
        }
    }
    let block_step = ea.map(|a| a.wrapping_mul(LANES as i32));
    let (lo, hi) = (b.x0, b.x1);
    let mut fragments = 0u32;
    let mut writes = 0u32;
    for y in y0..=y1 {
        let line = (y - band.y0) as usize * width + ax0 as usize;
        let zy = tri.dzdy * (y - tri.zy0) as f32;
        let n = (c1 - c0) * LANES;
        let depth = &mut band.depth[line..line + n];
        let id = &mut band.id[line..line + n];
        let mut e = erow;
        let mut xs = ax0;
        for (d, ids) in depth
            .chunks_exact_mut(LANES)
            .zip(id.chunks_exact_mut(LANES))
        {
            let d: &mut [f32; LANES] = d.try_into().expect("chunks_exact");
            let ids: &mut [u32; LANES] = ids.try_into().expect("chunks_exact");
            let (f, w) = if any_active {
                block::<true>(d, ids, e, &step, xs, lo, hi, tri, zy)
            } else {
                block::<false>(d, ids, e, &step, xs, lo, hi, tri, zy)
            };
            fragments += f;
            writes += w;
            for i in 0..3 {
                e[i] = e[i].wrapping_add(block_step[i]);
            }
            xs += LANES as i32;
        }
        for i in 0..3 {
            erow[i] = erow[i].wrapping_add(eb[i]);
        }
    }
    stats.fragments += fragments as usize;
    stats.writes += writes as usize;
}

/// One block of [`LANES`] pixels starting at column `xs`: coverage (columns in `[lo, hi)` and, when
/// `EDGES`, the three edge values `e + step ≥ 0`), the exact depth, and the tie-breaking test.
/// Written as separate lane loops over fixed-size arrays with integer masks and bitwise selects,
/// the form the compiler turns into SIMD. Returns (fragments, writes).
#[inline(always)]
#[allow(
    clippy::too_many_arguments,
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
fn block<const EDGES: bool>(
    d: &mut [f32; LANES],
    ids: &mut [u32; LANES],
    e: [i32; 3],
    step: &[[i32; LANES]; 3],
    xs: i32,
    lo: i32,
    hi: i32,
    tri: &BinTri,
    zy: f32,
) -> (u32, u32) {
    let (z0, dzdx, row) = (tri.z0, tri.dzdx, tri.row);
    let rel = xs - tri.zx0;
    let span = (hi - lo) as u32;
    let first = xs - lo;
    // Coverage mask: all ones where covered.
    let mut inside = [0u32; LANES];
    for k in 0..LANES {
        let in_x = ((first + k as i32) as u32) < span;
        let in_e = if EDGES {
            ((e[0].wrapping_add(step[0][k]))
                | (e[1].wrapping_add(step[1][k]))
                | (e[2].wrapping_add(step[2][k])))
                >= 0
        } else {
            true
        };
        inside[k] = u32::from(in_x & in_e).wrapping_neg();
    }
    // Exactly DepthPlane::at: (z0 + dzdx·(x − x0)) + dzdy·(y − y0).
    let mut z = [0f32; LANES];
    for k in 0..LANES {
        z[k] = (z0 + dzdx * (rel + k as i32) as f32) + zy;
    }
    let mut win = [0u32; LANES];
    for k in 0..LANES {
        let closer = (z[k] < d[k]) | ((z[k] == d[k]) & (row < ids[k]));
        win[k] = u32::from(closer).wrapping_neg() & inside[k];
    }
    let mut fragments = 0u32;
    let mut writes = 0u32;
    for k in 0..LANES {
        d[k] = f32::from_bits((z[k].to_bits() & win[k]) | (d[k].to_bits() & !win[k]));
        ids[k] = (row & win[k]) | (ids[k] & !win[k]);
        fragments += inside[k] & 1;
        writes += win[k] & 1;
    }
    (fragments, writes)
}

/// The exact `i64` path, pixel by pixel: for triangles whose edge values over the tile do not fit
/// `i32` (huge triangles near the guard band) and for blocks that would leave the band.
fn draw_wide(tri: &BinTri, b: &PixelRect, band: &mut Band<'_>, stats: &mut ZBufferStats) {
    for y in b.y0..b.y1 {
        let line = (y - band.y0) as usize * band.width;
        for x in b.x0..b.x1 {
            if tri.edge(0, x, y) >= 0 && tri.edge(1, x, y) >= 0 && tri.edge(2, x, y) >= 0 {
                stats.fragments += 1;
                let i = line + x as usize;
                let z = tri.depth_at(x, y);
                if VisibilityBuffer::closer(z, tri.row, band.depth[i], band.id[i]) {
                    band.depth[i] = z;
                    band.id[i] = tri.row;
                    stats.writes += 1;
                }
            }
        }
    }
}
