//! Shared machinery of the shading passes: the viewer, which scene triangles are visible, the
//! per-row perspective weight planes and their cache, the double-sided flip, and the band driver
//! that runs a pixel function over the frame sequentially or with rayon.
//!
//! Every pixel's colour depends only on its own visibility entry and on per-row / per-triangle
//! tables computed before the pixel pass, never on which band or thread computed it, so the image
//! is bit-identical for any thread count and band size.

use glam::Vec3;
use prism_color::rgb::linear_to_srgb8;
use prism_core::raster::{TriangleSetup, source_barycentrics};
use prism_core::{Camera, Image, Scene, ScreenTriangles, VisibilityBuffer};
use rayon::prelude::*;

/// Rows of pixels per parallel work item at most (fewer for wide frames, see `band_rows`).
pub(crate) const BAND_ROWS: usize = 16;

/// The direction to the viewer, with the camera's inverse computed once.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Viewer {
    /// A parallel (orthographic) view: the direction to the viewer is `back` everywhere.
    pub(crate) parallel: bool,
    /// The eye point (perspective views).
    pub(crate) eye: Vec3,
    /// The unit vector opposite the view direction.
    pub(crate) back: Vec3,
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

/// A function `a·x + b·y + c` of a pixel centre's integer coordinates, in `f64`.
#[derive(Clone, Copy, Debug, Default)]
struct Plane {
    a: f64,
    b: f64,
    c: f64,
}

impl Plane {
    #[inline(always)]
    fn at(&self, x: f64, y: f64) -> f64 {
        // Plain products and sums: `mul_add` would be a libm call without the `fma` target
        // feature.
        self.a * x + (self.b * y + self.c)
    }
}

/// Edge function `i` of a screen triangle with vertices `xy` (edge `i` opposite vertex `i`,
/// positive inside; that of `TriangleSetup::from_vertices`) scaled by `(1/w_i) / area2`.
#[inline(always)]
fn edge_plane(xy: [glam::IVec2; 3], inv_w: [f32; 3], sign: f64, area: f64, i: usize) -> Plane {
    let one = f64::from(prism_core::raster::SUBPIXEL_ONE);
    let half = one / 2.0;
    let pj = xy[(i + 1) % 3];
    let pk = xy[(i + 2) % 3];
    let dx = f64::from(pk.x) - f64::from(pj.x);
    let dy = f64::from(pk.y) - f64::from(pj.y);
    let k = sign * f64::from(inv_w[i]) / area;
    Plane {
        a: -dy * one * k,
        b: dx * one * k,
        c: (dx * (half - f64::from(pj.y)) - dy * (half - f64::from(pj.x))) * k,
    }
}

/// Weight plane `W_j = Σ_i bary_i[j]·E_i` of the scaled edge planes `e`.
#[inline(always)]
fn weight_plane(bary: &[glam::DVec3; 3], e: &[Plane; 3], j: usize) -> Plane {
    let (b0, b1, b2) = (bary[0][j], bary[1][j], bary[2][j]);
    Plane {
        a: b0 * e[0].a + b1 * e[1].a + b2 * e[2].a,
        b: b0 * e[0].b + b1 * e[1].b + b2 * e[2].b,
        c: b0 * e[0].c + b1 * e[1].c + b2 * e[2].c,
    }
}

/// The perspective-correct weights of a screen row's *source* triangle vertices as functions of
/// the pixel: `w_j(x, y) = W_j(x, y) / Σ_k W_k(x, y)` with each `W_j = Σ_i bary_i[j]·E_i/w_i`
/// linear in `(x, y)`, so a pixel costs three plane evaluations and one reciprocal instead of
/// [`source_barycentrics`]' edge evaluations and divisions. Planes are in `f64` (exact enough for
/// any screen position; as cheap as `f32` in scalar code).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowWeights {
    w: [Plane; 3],
}

impl RowWeights {
    /// The weight planes of screen row `row`; `None` for a zero-area row (the rows
    /// [`TriangleSetup::new`] rejects).
    #[inline(always)]
    pub(crate) fn new(screen: &ScreenTriangles, row: usize) -> Option<Self> {
        let xy = screen.xy[row];
        let raw = prism_core::raster::orient2d(xy[0], xy[1], xy[2]);
        if raw == 0 {
            return None;
        }
        let sign = if raw > 0 { 1.0 } else { -1.0 };
        let area = raw as f64 * sign;
        let inv_w = screen.inv_w[row];
        // Written out plane by plane (constant indices, no loops over arrays in memory), so the
        // planes stay in registers: filled in a loop on the stack and then read as vectors, they
        // cost a store-forwarding stall per setup.
        let e = [
            edge_plane(xy, inv_w, sign, area, 0),
            edge_plane(xy, inv_w, sign, area, 1),
            edge_plane(xy, inv_w, sign, area, 2),
        ];
        let [b0, b1, b2] = screen.barycentrics(row);
        let bary = [b0.as_dvec3(), b1.as_dvec3(), b2.as_dvec3()];
        let w = [
            weight_plane(&bary, &e, 0),
            weight_plane(&bary, &e, 1),
            weight_plane(&bary, &e, 2),
        ];
        Some(RowWeights { w })
    }

    /// The source weights at pixel `(x, y)`, or `None` where the perspective denominator
    /// vanishes or overflows (degenerate `1/w`; [`weights`] handles that case).
    #[inline(always)]
    pub(crate) fn at(&self, x: i32, y: i32) -> Option<Vec3> {
        let (x, y) = (f64::from(x), f64::from(y));
        let w0 = self.w[0].at(x, y);
        let w1 = self.w[1].at(x, y);
        let w2 = self.w[2].at(x, y);
        normalized(w0, w1, w2)
    }

    /// The three planes `W_j` as `[a, b, c]`: `W_j(x, y) = a·x + (b·y + c)`.
    #[inline(always)]
    pub(crate) fn planes(&self) -> [[f64; 3]; 3] {
        let [p, q, r] = self.w;
        [[p.a, p.b, p.c], [q.a, q.b, q.c], [r.a, r.b, r.c]]
    }

    /// [`RowWeights::at`], falling back to the shared [`source_barycentrics`] where it fails.
    #[inline(always)]
    pub(crate) fn at_or_reference(
        &self,
        screen: &ScreenTriangles,
        row: usize,
        x: i32,
        y: i32,
    ) -> Vec3 {
        match self.at(x, y) {
            Some(w) => w,
            None => reference_weights(screen, row, x, y),
        }
    }
}

/// The plane values `w0, w1, w2` divided by their sum (the perspective-correct weights), `None`
/// where the sum is zero or not finite.
#[inline(always)]
fn normalized(w0: f64, w1: f64, w2: f64) -> Option<Vec3> {
    let d = w0 + w1 + w2;
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    let inv = 1.0 / d;
    Some(Vec3::new(
        (w0 * inv) as f32,
        (w1 * inv) as f32,
        (w2 * inv) as f32,
    ))
}

/// The shared weights of the core crate, for the rare pixels [`RowWeights::at`] cannot do.
#[cold]
pub(crate) fn reference_weights(screen: &ScreenTriangles, row: usize, x: i32, y: i32) -> Vec3 {
    match TriangleSetup::new(screen, row) {
        Some(setup) => weights(screen, row, &setup, x, y),
        None => Vec3::ZERO,
    }
}

/// Entries of a per-thread [`RowCache`] (a power of two). FlightHelmet at 1920×1080 shows
/// 12 900 visible rows; set-ups per Phong pass with 1024 entries: 18 650 (conflicts evict rows
/// the next scanlines or band still need), 2048: 15 240, 4096: 13 780, 8192: 13 370. The
/// pass was 3 % faster with 4096 entries than with 1024 (its minimum over 300 passes, 2
/// threads, ten alternating rounds), and no faster with 8192. (Keeping the caches between
/// calls instead of allocating them anew, about 1.2 MB a thread, measured no faster.)
const CACHE: usize = 4096;

/// A direct-mapped cache of per-row values, keyed by screen row, kept per worker thread across
/// the bands it shades in one call: a row id changes rarely along a scanline, and a band meets
/// the same triangles on each of its scanlines. Values must be pure functions of the row, so
/// the image never depends on what a thread happened to cache.
pub(crate) struct RowCache<T> {
    tag: Vec<u32>,
    value: Vec<Option<T>>,
}

impl<T: Clone> RowCache<T> {
    pub(crate) fn new() -> Self {
        RowCache {
            tag: vec![VisibilityBuffer::NONE; CACHE],
            value: vec![None; CACHE],
        }
    }

    /// The slot holding row `id`'s value, computing it with `f` on a miss.
    #[inline(always)]
    pub(crate) fn slot(&mut self, id: u32, f: impl FnOnce() -> Option<T>) -> usize {
        let slot = id as usize & (CACHE - 1);
        if self.tag[slot] != id {
            self.tag[slot] = id;
            self.value[slot] = f();
        }
        slot
    }

    /// Where `claim` holds, marks `id` as cached ahead of computing its value (see
    /// [`RowCache::claimed`]) and returns `true` when it was not, so the caller must compute
    /// it; where it does not, changes nothing and returns `false`. Without a branch on either.
    #[inline(always)]
    pub(crate) fn claim_if(&mut self, id: u32, claim: bool) -> bool {
        let slot = id as usize & (CACHE - 1);
        let old = self.tag[slot];
        self.tag[slot] = if claim { id } else { old };
        claim & (old != id)
    }

    /// The slot of a claimed `id`, unless another id has claimed it since (which then computes
    /// its own; a later look-up of `id` recomputes it): where [`RowCache::put`] stores `id`'s
    /// value. (Not a closure like [`RowCache::slot`]'s: the caller computes the value inline,
    /// compiled with its own target features.)
    #[inline(always)]
    pub(crate) fn claimed(&self, id: u32) -> Option<usize> {
        let slot = id as usize & (CACHE - 1);
        (self.tag[slot] == id).then_some(slot)
    }

    /// Prefetches the lines of `id`'s value slot ([`prism_core::prefetch`]), ahead of
    /// [`RowCache::put`]. Changes nothing.
    #[inline(always)]
    pub(crate) fn prefetch(&self, id: u32) {
        prism_core::prefetch(&self.value[id as usize & (CACHE - 1)]);
    }

    /// Stores `value` in `slot` (from [`RowCache::claimed`]).
    #[inline(always)]
    pub(crate) fn put(&mut self, slot: usize, value: Option<T>) {
        self.value[slot] = value;
    }

    /// The value in `slot`.
    #[inline(always)]
    pub(crate) fn get(&self, slot: usize) -> Option<&T> {
        self.value[slot].as_ref()
    }
}

/// Shades every pixel of `vis` into `target` (which must have `vis`'s size): the background
/// where nothing is visible, and `pixel(value, x, y, row)` where screen row `row` is, with
/// `value` the row's cached `setup(row)` (the background when that is `None`). Parallel over
/// bands. Returns the number of covered pixels.
pub(crate) fn shade_rows<T, S, P>(
    vis: &VisibilityBuffer,
    target: crate::Target<'_>,
    parallel: bool,
    background: Vec3,
    setup: S,
    pixel: P,
) -> usize
where
    T: Clone + Send,
    S: Fn(usize) -> Option<T> + Sync + Send,
    P: Fn(&T, i32, i32, usize) -> Vec3 + Sync + Send,
{
    let width = vis.width() as usize;
    let code = background.to_array().map(linear_to_srgb8);
    let init = || (RowCache::<T>::new(), Columns::new());
    for_each_band(vis, target, parallel, init, |(cache, cols), mut px| {
        let y0 = px.start / width.max(1);
        let mut covered = 0;
        for (line, ids) in px.id.chunks(width).enumerate() {
            let y = (y0 + line) as i32;
            let o = line * width;
            // Runs of one id: the background is a fill, a row's value is looked up once; the
            // covered pixels' colours are collected and written (encoded) a batch at a time.
            let mut x = 0;
            while x < ids.len() {
                let id = ids[x];
                let end = run_end(ids, x, id);
                let value = if id == VisibilityBuffer::NONE {
                    None
                } else {
                    covered += end - x;
                    let slot = cache.slot(id, || setup(id as usize));
                    cache.get(slot)
                };
                match value {
                    None => px.out.fill(o + x, o + end, background, code),
                    Some(v) => {
                        for k in x..end {
                            if cols.len == COLUMNS {
                                cols.flush(&mut px.out, o);
                            }
                            cols.push(k, pixel(v, k as i32, y, id as usize));
                        }
                    }
                }
                x = end;
            }
            cols.flush(&mut px.out, o);
        }
        covered
    })
}

/// Pixels per [`Columns`] batch.
const COLUMNS: usize = 256;

/// Colours of covered pixels of one scanline collected as columns, written to the band with one
/// [`BandOut::scatter`] (one bulk encode for an 8-bit target).
struct Columns {
    len: usize,
    x: [u32; COLUMNS],
    c: [[f32; COLUMNS]; 3],
    codes: [u8; 3 * COLUMNS],
}

impl Columns {
    fn new() -> Box<Self> {
        Box::new(Columns {
            len: 0,
            x: [0; COLUMNS],
            c: [[0.0; COLUMNS]; 3],
            codes: [0; 3 * COLUMNS],
        })
    }

    #[inline(always)]
    fn push(&mut self, x: usize, c: Vec3) {
        let j = self.len;
        self.x[j] = x as u32;
        self.c[0][j] = c.x;
        self.c[1][j] = c.y;
        self.c[2][j] = c.z;
        self.len = j + 1;
    }

    /// Writes the collected pixels to the scanline starting at pixel `o` of `out`.
    fn flush(&mut self, out: &mut BandOut<'_>, o: usize) {
        let m = self.len;
        if m > 0 {
            let [r, g, b] = &self.c;
            out.scatter(
                o,
                &self.x[..m],
                [&r[..m], &g[..m], &b[..m]],
                &mut self.codes,
            );
            self.len = 0;
        }
    }
}

/// The end of the run of `id` that starts at `ids[x]`: per block of 16 ids, a bit mask of the
/// ids that differ (vector compares, no early exit) and its first set bit, so a run's end costs
/// no data-dependent branch per pixel (runs are short: about 4 pixels on FlightHelmet at
/// 1080p); the frame's last ids one by one. (A scan that compares each id once with its left
/// neighbour, whose mask bits are the run starts, measured level: the scan is bound by reading
/// the ids.)
#[inline]
pub(crate) fn run_end(ids: &[u32], mut x: usize, id: u32) -> usize {
    const RUN_BLOCK: usize = 16;
    while let Some(block) = ids.get(x..x + RUN_BLOCK) {
        let mut differ = 0u32;
        for (k, &i) in block.iter().enumerate() {
            differ |= u32::from(i != id) << k;
        }
        if differ != 0 {
            return x + differ.trailing_zeros() as usize;
        }
        x += RUN_BLOCK;
    }
    x + ids[x..].iter().take_while(|&&i| i == id).count()
}

/// Visible scene triangles (sources of the rows `vis` shows), ascending, deduplicated; marked
/// in parallel (a set of flags: the result is the same for any thread count).
///
/// # Panics
/// If a visibility id (other than NONE) is not a row of `screen`.
pub(crate) fn visible_triangles(
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    parallel: bool,
) -> Vec<u32> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let seen: Vec<AtomicBool> = (0..screen.len()).map(|_| AtomicBool::new(false)).collect();
    let mark = |ids: &[u32]| {
        let mut last = VisibilityBuffer::NONE;
        for &id in ids {
            if id != last && id != VisibilityBuffer::NONE {
                seen[id as usize].store(true, Ordering::Relaxed);
            }
            last = id;
        }
    };
    if parallel {
        vis.id.par_chunks(1 << 16).for_each(mark);
    } else {
        mark(&vis.id);
    }
    let mut triangles: Vec<u32> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.load(Ordering::Relaxed))
        .map(|(row, _)| screen.source[row].get())
        .collect();
    // Rows of the geometry stage come in source order (the pieces of a clipped triangle next
    // to each other), so the list is usually sorted already.
    if !triangles.is_sorted() {
        if parallel {
            triangles.par_sort_unstable();
        } else {
            triangles.sort_unstable();
        }
    }
    triangles.dedup();
    triangles
}

/// Where a band function writes its band: the band's three linear planes, or (when the target
/// keeps no linear image) its interleaved 8-bit codes. Indices are pixels from the band's start.
pub(crate) enum BandOut<'a> {
    /// Linear planes (all the band's length).
    Linear([&'a mut [f32]; 3]),
    /// 8-bit sRGB, 3 bytes a pixel: each colour written as its exact code.
    Srgb8(&'a mut [u8]),
}

/// Pixels of a repeated colour per pattern copy in [`BandOut::fill`].
const FILL_PIXELS: usize = 16;

impl BandOut<'_> {
    /// Pixels `i0..i1` set to `c`, whose exact code is `code`.
    #[inline]
    pub(crate) fn fill(&mut self, i0: usize, i1: usize, c: Vec3, code: [u8; 3]) {
        match self {
            BandOut::Linear([r, g, b]) => {
                r[i0..i1].fill(c.x);
                g[i0..i1].fill(c.y);
                b[i0..i1].fill(c.z);
            }
            BandOut::Srgb8(out) => {
                let mut pattern = [0u8; 3 * FILL_PIXELS];
                for px in pattern.chunks_exact_mut(3) {
                    px.copy_from_slice(&code);
                }
                // Opaque to the optimiser: knowing the pattern is one code repeated, LLVM
                // otherwise writes each copy as 32 byte and word stores (a store per 1.5 bytes)
                // instead of three 16-byte ones; the empty 1080p frame took 2.5× as long.
                let pattern = std::hint::black_box(pattern);
                // Whole patterns as fixed-size copies (plain stores, no memcpy call), then
                // the tail pixel by pixel.
                let mut chunks = out[3 * i0..3 * i1].chunks_exact_mut(pattern.len());
                for chunk in &mut chunks {
                    chunk.copy_from_slice(&pattern);
                }
                for px in chunks.into_remainder().chunks_exact_mut(3) {
                    px.copy_from_slice(&code);
                }
            }
        }
    }

    /// Pixels `o + xs[j]` set to `(r[j], g[j], b[j])`; `codes` is scratch of at least
    /// `3 · xs.len()` bytes for the 8-bit encoding (done for all of them in one bulk call).
    /// `xs` must be increasing. Its stretches of consecutive columns (a scanline's covered runs
    /// usually touch) are copied whole, and a batch that is one stretch is encoded straight
    /// into its pixels.
    #[inline]
    pub(crate) fn scatter(
        &mut self,
        o: usize,
        xs: &[u32],
        [r, g, b]: [&[f32]; 3],
        codes: &mut [u8],
    ) {
        let m = xs.len();
        if m == 0 {
            return;
        }
        let (r, g, b) = (&r[..m], &g[..m], &b[..m]);
        match self {
            BandOut::Linear([pr, pg, pb]) => {
                let (pr, pg, pb) = (&mut pr[o..], &mut pg[o..], &mut pb[o..]);
                for_stretches(xs, |x, j, k| {
                    pr[x..x + k - j].copy_from_slice(&r[j..k]);
                    pg[x..x + k - j].copy_from_slice(&g[j..k]);
                    pb[x..x + k - j].copy_from_slice(&b[j..k]);
                });
            }
            BandOut::Srgb8(out) => {
                let out = &mut out[3 * o..];
                if one_stretch(xs) {
                    let x = 3 * xs[0] as usize;
                    prism_color::rgb::linear_planes_to_srgb8_seq([r, g, b], &mut out[x..x + 3 * m]);
                    return;
                }
                let codes = &mut codes[..3 * m];
                prism_color::rgb::linear_planes_to_srgb8_seq([r, g, b], codes);
                for_stretches(xs, |x, j, k| {
                    out[3 * x..3 * (x + k - j)].copy_from_slice(&codes[3 * j..3 * k]);
                });
            }
        }
    }

    /// Prefetches the cache lines of pixel `i` ahead of the writes ([`prism_core::prefetch`]).
    #[inline(always)]
    pub(crate) fn prefetch(&self, i: usize) {
        match self {
            BandOut::Linear([r, g, b]) => {
                prism_core::prefetch(&r[i]);
                prism_core::prefetch(&g[i]);
                prism_core::prefetch(&b[i]);
            }
            BandOut::Srgb8(out) => prism_core::prefetch(&out[3 * i]),
        }
    }
}

/// Whether the increasing, non-empty columns `xs` are consecutive (one stretch).
#[inline(always)]
fn one_stretch(xs: &[u32]) -> bool {
    (xs[xs.len() - 1] - xs[0]) as usize == xs.len() - 1
}

/// Calls `f(x, j, k)` for each maximal stretch `xs[j..k]` of consecutive columns starting at
/// column `x` (`xs` increasing, not empty; a batch that is one stretch is one call at once).
#[inline(always)]
fn for_stretches(xs: &[u32], mut f: impl FnMut(usize, usize, usize)) {
    if one_stretch(xs) {
        f(xs[0] as usize, 0, xs.len());
        return;
    }
    let mut j = 0;
    while j < xs.len() {
        let x = xs[j];
        let mut k = j + 1;
        while k < xs.len() && xs[k] == x + (k - j) as u32 {
            k += 1;
        }
        f(x as usize, j, k);
        j = k;
    }
}

/// The pixels of one band handed to a band function: the index of its first pixel, its
/// visibility ids and where its colours go.
pub(crate) struct BandPixels<'a> {
    /// Index of the band's first pixel in the frame.
    pub(crate) start: usize,
    /// Visibility ids of the band.
    pub(crate) id: &'a [u32],
    /// The band's colours.
    pub(crate) out: BandOut<'a>,
}

/// Pixels per band at most, once a band has more than one row: with a linear image the band's
/// planes (12 bytes a pixel), its ids (and, for [`crate::Target::Both`], its encoded bytes) then
/// stay in a core's L2 cache between shading and encoding.
const BAND_PIXELS: usize = 32 * 1024;

/// Rows per band of a frame `width` pixels wide: up to [`BAND_ROWS`], fewer for wide frames.
fn band_rows(width: usize) -> usize {
    (BAND_PIXELS / width.max(1)).clamp(1, BAND_ROWS)
}

/// One band's share of a [`crate::Target`].
struct Job<'a> {
    start: usize,
    len: usize,
    planes: Option<[&'a mut [f32]; 3]>,
    srgb8: Option<&'a mut [u8]>,
}

/// Runs `band(state, pixels)` over bands of whole rows (up to [`BAND_ROWS`]), sequentially or
/// with rayon, into `target`. A target with a linear image gets the band's planes, which are
/// then encoded right away if the target has an 8-bit buffer too (while the band is still in
/// the cache); an 8-bit-only target gets the band's codes directly, so no linear plane is
/// written anywhere.
///
/// `init` makes scratch state (a cache, say), one per worker thread for the call, which the band
/// function may keep across the bands that thread is given; the band function must write every
/// pixel of its band, and what it writes must not depend on the state's history (a cache of
/// pure values is fine), so the image is bit-identical for any thread count and band size. The
/// band function returns the number of covered pixels of its band; the sum over the bands is
/// returned.
///
/// # Panics
/// If the target's buffers are not `vis`'s size (`3 · pixels` bytes for the 8-bit one).
pub(crate) fn for_each_band<S, I, F>(
    vis: &VisibilityBuffer,
    target: crate::Target<'_>,
    parallel: bool,
    init: I,
    band: F,
) -> usize
where
    S: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, BandPixels<'_>) -> usize + Sync + Send,
{
    let width = vis.width() as usize;
    let n = vis.id.len();
    let chunk = (width * band_rows(width)).max(1);
    let (image, srgb8) = target.into_parts();
    let mut jobs: Vec<Job<'_>> = (0..n.div_ceil(chunk))
        .map(|k| Job {
            start: k * chunk,
            len: chunk.min(n - k * chunk),
            planes: None,
            srgb8: None,
        })
        .collect();
    if let Some(image) = image {
        assert_eq!(
            image.size(),
            vis.size(),
            "image and visibility sizes differ"
        );
        let Image { r, g, b, .. } = image;
        let planes = r
            .chunks_mut(chunk)
            .zip(g.chunks_mut(chunk))
            .zip(b.chunks_mut(chunk));
        for (job, ((r, g), b)) in jobs.iter_mut().zip(planes) {
            job.planes = Some([r, g, b]);
        }
    }
    if let Some(out) = srgb8 {
        assert_eq!(out.len(), 3 * n, "8-bit target is not 3 bytes a pixel");
        for (job, out) in jobs.iter_mut().zip(out.chunks_mut(3 * chunk)) {
            job.srgb8 = Some(out);
        }
    }
    let run = |state: &mut S, job: Job<'_>| {
        let id = &vis.id[job.start..job.start + job.len];
        let start = job.start;
        match (job.planes, job.srgb8) {
            (Some([r, g, b]), srgb8) => {
                let out = BandOut::Linear([&mut *r, &mut *g, &mut *b]);
                let covered = band(state, BandPixels { start, id, out });
                if let Some(srgb8) = srgb8 {
                    prism_color::rgb::linear_planes_to_srgb8_seq([r, g, b], srgb8);
                }
                covered
            }
            (None, Some(srgb8)) => {
                let out = BandOut::Srgb8(srgb8);
                band(state, BandPixels { start, id, out })
            }
            (None, None) => unreachable!("a target has a linear image or an 8-bit buffer"),
        }
    };
    if parallel {
        // One band per rayon job, so the pass ends on a single band (a coarser split can leave
        // one thread idle for several, and an idle rayon worker soon sleeps: waking it costs
        // more than a band). Scratch states are kept per worker thread for the call, not made
        // per job; a job outside the pool's workers makes its own.
        let slots: Vec<std::sync::Mutex<Option<S>>> = (0..rayon::current_num_threads())
            .map(|_| std::sync::Mutex::new(None))
            .collect();
        jobs.into_par_iter()
            .with_max_len(1)
            .map(|job| {
                let slot = rayon::current_thread_index().and_then(|i| slots.get(i));
                let mut state = slot
                    .and_then(|s| s.lock().ok()?.take())
                    .unwrap_or_else(&init);
                let covered = run(&mut state, job);
                if let Some(mut s) = slot.and_then(|s| s.lock().ok()) {
                    *s = Some(state);
                }
                covered
            })
            .sum()
    } else {
        let mut state = init();
        jobs.into_iter().map(|job| run(&mut state, job)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `claim_if` claims like a claim where asked (new once, then cached) and changes nothing
    /// where not: not a free slot, not a slot another row holds, not a row already cached.
    #[test]
    fn claims_only_where_asked() {
        let mut cache = RowCache::<u32>::new();
        let (a, b) = (5u32, 5 + CACHE as u32); // the same slot
        assert!(!cache.claim_if(a, false));
        assert_eq!(cache.claimed(a), None, "a refused claim left the slot free");
        assert!(cache.claim_if(a, true));
        assert!(!cache.claim_if(a, true), "claimed already");
        let slot = cache.claimed(a).unwrap();
        cache.put(slot, Some(7));
        assert!(!cache.claim_if(b, false));
        assert_eq!(
            cache.claimed(a),
            Some(slot),
            "a refused claim evicted the row"
        );
        assert_eq!(cache.get(slot), Some(&7));
        assert!(!cache.claim_if(VisibilityBuffer::NONE, false));
        assert_eq!(cache.claimed(a), Some(slot));
        assert!(
            cache.claim_if(b, true),
            "another row takes the slot when asked"
        );
        assert_eq!(cache.claimed(a), None);
    }
}
