//! Phong shading: the vertex normals, positions and colours are interpolated perspective-correctly
//! to each pixel (with the source triangle's weights, identical for clipped pieces), the normal is
//! renormalised, and the illumination model is evaluated per pixel. Highlights inside a large
//! triangle, which Gouraud shading misses, appear; the intensity is continuous across edges
//! wherever the vertex normals are shared.
//!
//! # The per-pixel path
//! Each screen row is set up once — from the perspective weight planes of its source triangle
//! ([`RowWeights`]) and its three vertices' positions, normals and colours, the ten planes the
//! pixels interpolate ([`RowSetup`]), with the material, the double-sided flip and the exponent
//! law folded in — in a small per-thread cache keyed by the row ([`crate::frame::RowCache`]).
//! On dense meshes most triangles cover a handful of pixels (FlightHelmet at 1080p: about
//! 13 000 visible rows, 17 pixels and 4-pixel runs on average), so the setups are bound by the
//! cache misses on the row, triangle and vertex tables (some 16 lines a row): with the loads they
//! take a quarter of the pass on one thread, and setting rows up 32 at a time as vectorised lane
//! loops measured level with one at a time. Per band of rows, a first scan therefore lists the
//! rows the cache lacks and loads their table entries all at once ([`Pass::touch`]: independent
//! loads, so the misses overlap) before they are set up.
//!
//! The pixels are then done in two steps per scanline:
//! 1. **Gather** (per run of one row, in blocks of [`GATHER`] = 4 pixels as fixed-size lane
//!    arrays): the interpolated values straight from planes. A perspective-correct value is
//!    `Σ_j v_j·W_j(x, y) / Σ_j W_j(x, y)` with the `W_j` linear in the pixel, so each component
//!    of position, normal and colour has a numerator plane `Σ_j v_j·W_j` of its own, set up once
//!    per row ([`RowSetup`]). A pixel then costs the denominator plane, one reciprocal and per
//!    component one plane and one product (in `f64`, rounded once to `f32`), written as columns
//!    of a [`Batch`] (structure of arrays, up to [`BATCH`] pixels of any rows) — instead of
//!    three weight planes, three quotients and nine blends of three products. On FlightHelmet
//!    at 1080p (alternating binaries, eight rounds each) the shading pass takes 0.94× the time
//!    of the blends on 2 threads and 0.96× on one (medians of the rounds' minima). A block at
//!    a run's end writes lanes past it, which the next run overwrites (or, at the batch's end,
//!    the columns' padding takes). Runs are short (3.8 pixels on average for FlightHelmet at
//!    1080p), so blocks of 4 beat blocks of 8, and the band's work is compiled for AVX2 as
//!    well ([`shade_band`]), whose 256-bit registers hold a block's four `f64` lanes. An
//!    AVX-512 copy of the band was no faster with blocks of 8 and 8× *slower* with blocks of 4
//!    (LLVM made lane stores scatters).
//! 2. **Light** (vectorised, per batch): each step is a loop over the batch's columns —
//!    normalise the normals, the directions to the viewer, then per directional light `N·L`, the
//!    specular cosine, the power, and the sum as a select — so the compiler evaluates 4 pixels
//!    per instruction (8 in the AVX2 copy of [`light_batch`], picked at run time) instead of
//!    one `Vec3` at a time. A point light adds one more column loop
//!    first (the direction to it and the attenuated intensity per pixel; 2× faster than the
//!    scalar loop on sphere-10k at 1080p); spot lights (cones, flaps) keep a scalar loop over
//!    the batch. The per-light constants are
//!    computed once per frame ([`crate::light::Prepared`]); integer exponents (the usual case)
//!    are raised by repeated squaring instead of `powf`, for a batch with one exponent with the
//!    loop over the exponent's bits outside the loop over the pixels.
//!
//! Every pixel gets exactly the operations of the one-pixel reference (`Pass::pixel`, kept for
//! the tests), in the same order: only the order in which pixels are done changes, so the image
//! is the same bits — and the same for any thread count.

use glam::{Vec3, Vec3A};
use prism_core::{Scene, ScreenTriangles, VisibilityBuffer};

use crate::frame::{
    BandOut, BandPixels, RowCache, RowWeights, Viewer, face, for_each_band, reference_weights,
    run_end,
};
use crate::light::{self, Exponent, Prepared};
use prism_core::Attenuation;

/// Covered pixels of a scanline lit as one batch at most: a batch's columns stay in the
/// first-level cache.
const BATCH: usize = 256;

/// Pixels of a run interpolated at once by [`Pass::gather`]: one block of lanes (fixed-size
/// arrays, so the compiler vectorises the planes across pixels).
const GATHER: usize = 4;

/// Planes of a [`RowSetup`]: the perspective denominator, then the numerators of the position,
/// the normal and the colour, three components each.
const PLANES: usize = 10;
/// The first numerator plane of the position.
const POSITION: usize = 1;
/// The first numerator plane of the normal.
const NORMAL: usize = 4;
/// The first numerator plane of the colour.
const COLOR: usize = 7;

/// Length of the columns [`Pass::gather`] writes: a batch and the lanes a last block may write
/// past its end (they are overwritten or never read).
const ROOM: usize = BATCH + GATHER;

/// Up to [`BATCH`] covered pixels of one scanline as columns (structure of arrays): what the
/// interpolation gathered per pixel, before any normalisation or lighting.
pub(crate) struct Batch {
    len: usize,
    /// Column of each pixel in its scanline.
    x: [u32; ROOM],
    /// Interpolated position.
    p: [[f32; ROOM]; 3],
    /// Interpolated normal, flipped for double-sided back faces, not yet normalised.
    n: [[f32; ROOM]; 3],
    /// `Kd` times the interpolated vertex colour.
    kd: [[f32; ROOM]; 3],
    /// `Ks`.
    ks: [[f32; ROOM]; 3],
    /// `Ka · Ia`: where the light sum starts.
    ambient: [[f32; ROOM]; 3],
    /// The specular exponent of each pixel.
    exponent: [Exponent; ROOM],
    /// Whether the exponents of the batch differ.
    mixed: bool,
    /// Scratch: the direction to the viewer.
    v: [[f32; BATCH]; 3],
    /// Scratch: `N·L` of one light.
    ndotl: [f32; BATCH],
    /// Scratch: the specular cosine, then its power.
    spec: [f32; BATCH],
    /// Scratch: the direction to a point light.
    l: [[f32; BATCH]; 3],
    /// Scratch: the intensity a point light delivers.
    e: [[f32; BATCH]; 3],
    /// Scratch: whether the point light delivers anything.
    ok: [bool; BATCH],
    /// Scratch: the batch's 8-bit codes, interleaved.
    codes: [u8; 3 * BATCH],
}

impl Batch {
    pub(crate) fn new() -> Box<Self> {
        Box::new(Batch {
            len: 0,
            x: [0; ROOM],
            p: [[0.0; ROOM]; 3],
            n: [[0.0; ROOM]; 3],
            kd: [[0.0; ROOM]; 3],
            ks: [[0.0; ROOM]; 3],
            ambient: [[0.0; ROOM]; 3],
            exponent: [Exponent::Int(0); ROOM],
            mixed: false,
            v: [[0.0; BATCH]; 3],
            ndotl: [0.0; BATCH],
            spec: [0.0; BATCH],
            l: [[0.0; BATCH]; 3],
            e: [[0.0; BATCH]; 3],
            ok: [false; BATCH],
            codes: [0; 3 * BATCH],
        })
    }
}

/// Writes pixels `x + k` (`k < GATHER`) of scanline `y` of a run set up as `s`, whose planes
/// along that scanline have the constant terms `line` ([`RowSetup::line`]), as the column
/// entries `j + k` of `batch`: per lane the values of the tests' reference
/// (`RowSetup::values`) by the same operations (so the same bits), and the row's constants.
/// Returns whether a lane's denominator or its reciprocal is not finite, where the reference
/// gives `None` and the lane's entries are garbage.
#[inline(always)]
#[allow(
    clippy::needless_range_loop,
    reason = "fixed-size lane loops index several arrays at once: the form that vectorises"
)]
fn put_block(s: &RowSetup, line: &[f64; PLANES], batch: &mut Batch, j: usize, x: i32) -> bool {
    const L: usize = GATHER;
    fn lanes(c: &mut [f32; ROOM], j: usize) -> &mut [f32; L] {
        (&mut c[j..j + L]).try_into().expect("GATHER lanes")
    }
    let mut xs = [0f64; L];
    let mut inv = [0f64; L];
    // `0 · v` is 0 exactly when `v` is finite: the sum over the lanes of `0 · d + 0 · (1/d)` is
    // 0 when every lane's denominator and its reciprocal are finite, NaN otherwise.
    let mut finite = [0f64; L];
    for k in 0..L {
        xs[k] = f64::from(x + k as i32);
        let d = s.a[0] * xs[k] + line[0];
        inv[k] = 1.0 / d;
        finite[k] = d * 0.0 + inv[k] * 0.0;
    }
    let bad = finite.iter().sum::<f64>() != 0.0;
    let value = |p: usize, out: &mut [f32; L]| {
        let (a, c) = (s.a[p], line[p]);
        for k in 0..L {
            out[k] = ((a * xs[k] + c) * inv[k]) as f32;
        }
    };
    // Negation is a sign flip, whichever side of the normalisation it is done.
    let flip = if s.flip { 0x8000_0000u32 } else { 0 };
    let (diffuse, specular, ambient) = (
        s.diffuse.to_array(),
        s.specular.to_array(),
        s.ambient.to_array(),
    );
    for c in 0..3 {
        value(POSITION + c, lanes(&mut batch.p[c], j));
        let n = lanes(&mut batch.n[c], j);
        value(NORMAL + c, n);
        for v in n.iter_mut() {
            *v = f32::from_bits(v.to_bits() ^ flip);
        }
        let kd = lanes(&mut batch.kd[c], j);
        let diffuse = diffuse[c];
        if s.colored {
            value(COLOR + c, kd);
            for v in kd.iter_mut() {
                *v *= diffuse;
            }
        } else {
            kd.fill(diffuse);
        }
        lanes(&mut batch.ks[c], j).fill(specular[c]);
        lanes(&mut batch.ambient[c], j).fill(ambient[c]);
    }
    let xs: &mut [u32; L] = (&mut batch.x[j..j + L]).try_into().expect("GATHER lanes");
    for (k, v) in xs.iter_mut().enumerate() {
        *v = (x + k as i32) as u32;
    }
    batch.exponent[j..j + L].fill(s.exponent);
    bad
}

/// Normalises the vectors `(x[j], y[j], z[j])` in place, to zero where that fails (as
/// [`Vec3::normalize_or_zero`]). The columns are separate arguments so the compiler knows they
/// do not overlap and vectorises the loop; so are the other column loops below.
#[inline(always)]
fn normalize_columns(x: &mut [f32], y: &mut [f32], z: &mut [f32]) {
    let m = x.len();
    let (y, z) = (&mut y[..m], &mut z[..m]);
    for j in 0..m {
        [x[j], y[j], z[j]] = normalize_or(x[j], y[j], z[j], [0.0; 3]);
    }
}

/// The unit vectors from the points `p` to `eye`, `back` where that fails (as
/// [`Viewer::to_viewer`] for a perspective view).
#[inline(always)]
fn view_columns(
    eye: Vec3,
    back: [f32; 3],
    [px, py, pz]: [&[f32]; 3],
    vx: &mut [f32],
    vy: &mut [f32],
    vz: &mut [f32],
) {
    let m = vx.len();
    let (px, py, pz, vy, vz) = (&px[..m], &py[..m], &pz[..m], &mut vy[..m], &mut vz[..m]);
    for j in 0..m {
        [vx[j], vy[j], vz[j]] = normalize_or(eye.x - px[j], eye.y - py[j], eye.z - pz[j], back);
    }
}

/// The specular cosine clamped at zero for unit normal `n`, view direction `v`, light direction
/// `l` and `d = N·L`: Blinn's `N·H` or Phong's `R·V`, in the operation order of
/// [`light_term`]'s `Vec3` form (so the same bits).
#[inline(always)]
fn specular_cosine<const BLINN: bool>(l: Vec3, d: f32, n: [f32; 3], v: [f32; 3]) -> f32 {
    let c = if BLINN {
        let h = normalize_or(l.x + v[0], l.y + v[1], l.z + v[2], [0.0; 3]);
        (n[0] * h[0]) + (n[1] * h[1]) + (n[2] * h[2])
    } else {
        let k = 2.0 * d;
        let r = [n[0] * k - l.x, n[1] * k - l.y, n[2] * k - l.z];
        (r[0] * v[0]) + (r[1] * v[1]) + (r[2] * v[2])
    };
    c.max(0.0)
}

/// One channel of one light's term added to `sum` where `d = N·L > 0` (a select, not a branch:
/// an unlit pixel keeps its sum): `sum + e·(kd·d + ks·spec)`.
#[inline(always)]
fn lit(sum: f32, e: f32, d: f32, kd: f32, ks: f32, spec: f32) -> f32 {
    let lit = sum + e * ((kd * d) + (ks * spec));
    if d > 0.0 { lit } else { sum }
}

/// For a light in direction `l`: `N·L` into `ndotl`, and the specular cosine clamped at zero
/// (Blinn's `N·H` or Phong's `R·V`) into `spec`.
#[inline(always)]
fn cosines<const BLINN: bool>(
    l: Vec3,
    [nx, ny, nz]: [&[f32]; 3],
    [vx, vy, vz]: [&[f32]; 3],
    ndotl: &mut [f32],
    spec: &mut [f32],
) {
    let m = ndotl.len();
    let (nx, ny, nz) = (&nx[..m], &ny[..m], &nz[..m]);
    let (vx, vy, vz, spec) = (&vx[..m], &vy[..m], &vz[..m], &mut spec[..m]);
    for j in 0..m {
        let d = (nx[j] * l.x) + (ny[j] * l.y) + (nz[j] * l.z);
        ndotl[j] = d;
        spec[j] = specular_cosine::<BLINN>(l, d, [nx[j], ny[j], nz[j]], [vx[j], vy[j], vz[j]]);
    }
}

/// One channel of one light's term: `sum += e·(kd·(N·L) + ks·spec)` where `N·L > 0` (a
/// select, not a branch: an unlit pixel keeps its sum).
#[inline(always)]
fn accumulate(e: f32, ndotl: &[f32], spec: &[f32], kd: &[f32], ks: &[f32], sum: &mut [f32]) {
    let m = sum.len();
    let (ndotl, spec, kd, ks) = (&ndotl[..m], &spec[..m], &kd[..m], &ks[..m]);
    for j in 0..m {
        sum[j] = lit(sum[j], e, ndotl[j], kd[j], ks[j], spec[j]);
    }
}

/// For a point light (no spot) at `position`: per pixel the unit vector towards it into `l`, the
/// intensity it delivers into `e`, and in `ok` whether it delivers anything — exactly what
/// [`Prepared::incident`] computes per pixel, where a light that delivers nothing is skipped.
#[inline(always)]
fn point_columns(
    (position, color, att): (Vec3, Vec3, Attenuation),
    [px, py, pz]: [&[f32]; 3],
    [lx, ly, lz]: [&mut [f32]; 3],
    [er, eg, eb]: [&mut [f32]; 3],
    ok: &mut [bool],
) {
    let m = ok.len();
    let (px, py, pz) = (&px[..m], &py[..m], &pz[..m]);
    let (lx, ly, lz) = (&mut lx[..m], &mut ly[..m], &mut lz[..m]);
    let (er, eg, eb) = (&mut er[..m], &mut eg[..m], &mut eb[..m]);
    for j in 0..m {
        let v = position - Vec3::new(px[j], py[j], pz[j]);
        let d = v.length();
        // `attenuation(…) · 1`, the spot factor of a point light, is the attenuation itself.
        let f = light::attenuation(att, d);
        let i = color * f;
        ok[j] = d > 0.0 && d.is_finite() && f > 0.0 && i != Vec3::ZERO;
        let u = v / d;
        [lx[j], ly[j], lz[j]] = [u.x, u.y, u.z];
        [er[j], eg[j], eb[j]] = [i.x, i.y, i.z];
    }
}

/// [`cosines`] with a direction to the light per pixel, and `N·L` forced to zero (unlit: the
/// sum is kept) where `ok` is false.
#[inline(always)]
fn cosines_at<const BLINN: bool>(
    [lx, ly, lz]: [&[f32]; 3],
    [nx, ny, nz]: [&[f32]; 3],
    [vx, vy, vz]: [&[f32]; 3],
    ok: &[bool],
    ndotl: &mut [f32],
    spec: &mut [f32],
) {
    let m = ndotl.len();
    let (lx, ly, lz, ok) = (&lx[..m], &ly[..m], &lz[..m], &ok[..m]);
    let (nx, ny, nz) = (&nx[..m], &ny[..m], &nz[..m]);
    let (vx, vy, vz, spec) = (&vx[..m], &vy[..m], &vz[..m], &mut spec[..m]);
    for j in 0..m {
        let l = Vec3::new(lx[j], ly[j], lz[j]);
        let d = (nx[j] * l.x) + (ny[j] * l.y) + (nz[j] * l.z);
        ndotl[j] = if ok[j] { d } else { 0.0 };
        spec[j] = specular_cosine::<BLINN>(l, d, [nx[j], ny[j], nz[j]], [vx[j], vy[j], vz[j]]);
    }
}

/// [`accumulate`] with an intensity per pixel.
#[inline(always)]
fn accumulate_at(e: &[f32], ndotl: &[f32], spec: &[f32], kd: &[f32], ks: &[f32], sum: &mut [f32]) {
    let m = sum.len();
    let (e, ndotl, spec, kd, ks) = (&e[..m], &ndotl[..m], &spec[..m], &kd[..m], &ks[..m]);
    for j in 0..m {
        sum[j] = lit(sum[j], e[j], ndotl[j], kd[j], ks[j], spec[j]);
    }
}

/// One light's term at a point with unit normal `n` and unit view direction `v`, for the light's
/// `(L, intensity)` there: `intensity·(kd·(N·L) + ks·spec)`, or `None` when it adds nothing (no
/// light arrives, or the point faces away from it). The one-pixel path and the scalar loop of
/// the batched one share it.
#[inline(always)]
fn light_term<const BLINN: bool>(
    n: Vec3,
    v: Vec3,
    (l, intensity): (Vec3, Vec3),
    kd: Vec3,
    ks: Vec3,
    exponent: Exponent,
) -> Option<Vec3> {
    if intensity == Vec3::ZERO {
        return None;
    }
    let ndotl = n.dot(l);
    if ndotl <= 0.0 {
        return None;
    }
    let cos = if BLINN {
        n.dot((l + v).normalize_or_zero())
    } else {
        (n * (2.0 * ndotl) - l).dot(v)
    };
    let spec = exponent.pow(cos.max(0.0));
    Some(intensity * (kd * ndotl + ks * spec))
}

/// A run of one id on a scanline of a band.
#[derive(Clone, Copy, Debug, Default)]
struct Run {
    line: u32,
    start: u32,
    end: u32,
    id: u32,
}

/// Per-thread scratch of [`Pass::shade`].
pub(crate) struct Scratch {
    cache: RowCache<RowSetup>,
    batch: Box<Batch>,
    /// The covered runs of the band being shaded, scanline by scanline: its first entries (as
    /// many as the band's first scan counts; the rest are leftovers, room for the next band).
    runs: Vec<Run>,
    /// Rows of the band claimed in the cache, to set up: its first entries, likewise.
    pending: Vec<u32>,
}

/// Everything a pixel of one screen row needs: the planes `v_p(x, y) = a_p·x + (b_p·y + c_p)`
/// in `f64` — `v_0 = Σ_j W_j`, the perspective denominator of the source triangle's weights
/// `W_j / Σ_k W_k` ([`RowWeights`]), and for each component `p ≥ 1` of the position, the normal
/// and the colour the numerator `Σ_j v_j·W_j` of its vertex values `v_j` — and the row's
/// material constants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowSetup {
    a: [f64; PLANES],
    b: [f64; PLANES],
    c: [f64; PLANES],
    /// Whether the vertex colours differ (else the colour planes are unused).
    colored: bool,
    /// `Kd` times the vertex colour when it is the same at all three vertices; `Kd` otherwise.
    diffuse: Vec3,
    /// The double-sided flip.
    flip: bool,
    /// `Ka · Ia`.
    ambient: Vec3,
    specular: Vec3,
    exponent: Exponent,
}

impl RowSetup {
    /// The constant terms of the planes along scanline `y`: `b_p·y + c_p`.
    #[inline(always)]
    fn line(&self, y: i32) -> [f64; PLANES] {
        let y = f64::from(y);
        std::array::from_fn(|p| self.b[p] * y + self.c[p])
    }

    /// The reciprocal of the denominator at column `x` of the scanline whose constant terms
    /// are `line`, or `None` where the denominator or its reciprocal is not finite (a zero,
    /// infinite or NaN denominator, or one too small to invert: degenerate `1/w`;
    /// [`Pass::fallback`] handles that case). [`put_block`] makes the same test in lanes.
    #[inline]
    fn reciprocal(&self, line: &[f64; PLANES], x: f64) -> Option<f64> {
        let d = self.a[0] * x + line[0];
        let inv = 1.0 / d;
        (d.is_finite() && inv.is_finite()).then_some(inv)
    }

    /// The interpolated values at pixel `(x, y)` — entry `p ≥ 1` is `v_p / v_0` rounded to
    /// `f32` — or `None` where [`RowSetup::reciprocal`] fails.
    #[cfg(test)]
    fn values(&self, x: i32, y: i32) -> Option<[f32; PLANES]> {
        let line = self.line(y);
        let x = f64::from(x);
        let inv = self.reciprocal(&line, x)?;
        Some(std::array::from_fn(|p| {
            ((self.a[p] * x + line[p]) * inv) as f32
        }))
    }
}

/// The values of the planes at vertex `v`: 1 (the denominator), position, normal, colour.
///
/// A plain function, not a closure passed to `array::map`: that closure was compiled out of
/// line, without the target features of [`shade_band`]'s AVX2 copy, and returned its array
/// through memory, stored in pieces that the caller's wide loads could not forward from.
#[inline(always)]
fn vertex_values(vx: &prism_core::Vertices, v: usize) -> [f64; PLANES] {
    let (p, n, k) = (vx.position[v], vx.normal[v], vx.color[v]);
    [
        1.0,
        f64::from(p.x),
        f64::from(p.y),
        f64::from(p.z),
        f64::from(n.x),
        f64::from(n.y),
        f64::from(n.z),
        f64::from(k.x),
        f64::from(k.y),
        f64::from(k.z),
    ]
}

/// Plane `i` (0: `a`, 1: `b`, 2: `c`) of every component: the vertex `values` blended with
/// the weights' planes `w`.
#[inline(always)]
fn plane(values: &[[f64; PLANES]; 3], w: &[[f64; 3]; 3], i: usize) -> [f64; PLANES] {
    let mut out = [0.0; PLANES];
    for (p, o) in out.iter_mut().enumerate() {
        *o = values[0][p] * w[0][i] + values[1][p] * w[1][i] + values[2][p] * w[2][i];
    }
    out
}

/// Per-frame constants of the pass.
pub(crate) struct Pass<'a> {
    scene: &'a Scene,
    screen: &'a ScreenTriangles,
    viewer: Viewer,
    lights: Vec<Prepared>,
    /// Per material: `Ka · Ia`, `Ks` and the classified exponent, computed once per frame.
    materials: Vec<(Vec3, Vec3, Exponent)>,
    /// Tests: shade with the baseline copies of [`shade_band`] and [`light_batch`] whatever the
    /// CPU has.
    #[cfg(test)]
    baseline: bool,
}

/// `v` normalised, or `fallback` where that fails: [`Vec3::normalize_or`] written out per
/// component (the same operations, so the same bits), in a form the compiler vectorises.
#[inline(always)]
fn normalize_or(x: f32, y: f32, z: f32, fallback: [f32; 3]) -> [f32; 3] {
    let rcp = 1.0 / ((x * x) + (y * y) + (z * z)).sqrt();
    if rcp.is_finite() && rcp > 0.0 {
        [x * rcp, y * rcp, z * rcp]
    } else {
        fallback
    }
}

impl<'a> Pass<'a> {
    pub(crate) fn new(scene: &'a Scene, screen: &'a ScreenTriangles, viewer: Viewer) -> Self {
        let lights = Prepared::all(&scene.lights);
        let mats = &scene.materials;
        let materials = (0..mats.len())
            .map(|m| {
                (
                    mats.ambient[m] * scene.lights.ambient,
                    mats.specular[m],
                    Exponent::new(mats.shininess[m]),
                )
            })
            .collect();
        Pass {
            scene,
            screen,
            viewer,
            lights,
            materials,
            #[cfg(test)]
            baseline: false,
        }
    }

    /// The setup of screen row `row`; `None` for a zero-area row.
    #[inline(always)]
    pub(crate) fn row_setup(&self, row: usize) -> Option<RowSetup> {
        let w = RowWeights::new(self.screen, row)?.planes();
        let scene = self.scene;
        let t = self.screen.source[row].index();
        let vx = &scene.vertices;
        let [a, b, c] = scene.triangles.vertices[t].map(|v| v as usize);
        let cols = [vx.color[a], vx.color[b], vx.color[c]];
        let uniform = cols[0] == cols[1] && cols[1] == cols[2];
        let m = scene.triangles.material[t].index();
        let diffuse = scene.materials.diffuse[m];
        let (ambient, specular, exponent) = self.materials[m];
        let flip = scene.triangles.double_sided[t] && face(scene, &self.viewer, t).2;
        // Per vertex the values of the planes: 1 (the denominator), position, normal, colour.
        let values = [
            vertex_values(vx, a),
            vertex_values(vx, b),
            vertex_values(vx, c),
        ];
        Some(RowSetup {
            a: plane(&values, &w, 0),
            b: plane(&values, &w, 1),
            c: plane(&values, &w, 2),
            colored: !uniform,
            diffuse: if uniform { diffuse * cols[0] } else { diffuse },
            flip,
            ambient,
            specular,
            exponent,
        })
    }

    /// The position, normal and colour of pixel `(x, y)` of screen row `row` where its
    /// denominator or the reciprocal is not finite: the source vertices' values blended with the
    /// shared weights of the core crate, in `f32`.
    #[cold]
    fn fallback(&self, row: usize, x: i32, y: i32) -> [[f32; 3]; 3] {
        let w = reference_weights(self.screen, row, x, y);
        let t = self.screen.source[row].index();
        let [a, b, c] = self.scene.triangles.vertices[t].map(|v| v as usize);
        let vx = &self.scene.vertices;
        let blend = |col: &[Vec3]| {
            (Vec3A::from(col[a]) * w.x + Vec3A::from(col[b]) * w.y + Vec3A::from(col[c]) * w.z)
                .to_array()
        };
        [blend(&vx.position), blend(&vx.normal), blend(&vx.color)]
    }

    /// Shades every pixel of `vis` into `target`. Per band: the band is filled with the
    /// background, then a first scan splits each scanline into runs of one id and lists the
    /// covered runs and the rows the cache lacks (without branching on the ids);
    /// their table entries are touched all at once (independent loads, so the misses overlap)
    /// before their setups are computed; then, per scanline, the covered pixels are
    /// interpolated run by run into a [`Batch`], which is normalised and lit column by column
    /// (vectorised loops). Returns the number of covered pixels. Every pixel gets exactly the
    /// operations of `Pass::pixel` (the tests' reference), in the same order, so the image is
    /// the same bits.
    pub(crate) fn shade<const BLINN: bool>(
        &self,
        vis: &VisibilityBuffer,
        target: crate::Target<'_>,
        parallel: bool,
        background: Vec3,
    ) -> usize {
        let width = vis.width() as usize;
        let init = || Scratch {
            cache: RowCache::new(),
            batch: Batch::new(),
            runs: Vec::new(),
            pending: Vec::new(),
        };
        let code = background.to_array().map(prism_color::rgb::linear_to_srgb8);
        for_each_band(vis, target, parallel, init, |st, px| {
            #[cfg(test)]
            if self.baseline {
                return band_body::<BLINN>(self, st, px, width, background, code);
            }
            shade_band::<BLINN>(self, st, px, width, background, code)
        })
    }

    /// Brings in the table entries the setups of `rows` will read, stage by stage: each stage
    /// prefetches what its rows need and loads only the indices the next stage follows, so the
    /// misses of a stage overlap instead of queueing behind the setup arithmetic one row at a
    /// time. Changes nothing.
    fn touch(&self, rows: &[u32]) {
        use prism_core::prefetch;
        let (sc, tr) = (self.screen, &self.scene.triangles);
        let vx = &self.scene.vertices;
        for &r in rows {
            let r = r as usize;
            // (Each call hints every line its value spans.)
            prefetch(&sc.xy[r]);
            prefetch(&sc.inv_w[r]);
            if let Some(b) = sc.bary.get(r) {
                prefetch(b);
            }
            prefetch(&sc.source[r]);
        }
        for &r in rows {
            let t = sc.source[r as usize].index();
            prefetch(&tr.vertices[t]);
            prefetch(&tr.material[t]);
            prefetch(&tr.double_sided[t]);
        }
        for &r in rows {
            let t = sc.source[r as usize].index();
            for v in tr.vertices[t] {
                let v = v as usize;
                prefetch(&vx.position[v]);
                prefetch(&vx.normal[v]);
                prefetch(&vx.color[v]);
            }
        }
    }

    /// Interpolates pixels `x0..x1` of scanline `y` of screen row `row` set up as `s` into the
    /// next entries of `batch` (which must have room).
    #[inline(always)]
    fn gather(&self, s: &RowSetup, batch: &mut Batch, x0: usize, x1: usize, y: i32, row: usize) {
        let j0 = batch.len;
        let j1 = j0 + (x1 - x0);
        assert!(j1 <= BATCH);
        if j0 == 0 {
            batch.mixed = false;
        } else if batch.exponent[0] != s.exponent {
            batch.mixed = true;
        }
        let line = s.line(y);
        let (mut j, mut x) = (j0, x0);
        while x < x1 {
            if put_block(s, &line, batch, j, x as i32) {
                self.fix_block(s, &line, batch, (j, x, x1), y, row);
            }
            x += GATHER;
            j += GATHER;
        }
        batch.len = j1;
    }

    /// Rare: the lanes of a block at column `x` (entry `j` of `batch`, up to `x1`) whose
    /// denominator vanished get [`Pass::fallback`]'s values, as the tests' `Pass::pixel` does.
    #[cold]
    #[inline(never)]
    fn fix_block(
        &self,
        s: &RowSetup,
        line: &[f64; PLANES],
        batch: &mut Batch,
        (j, x, x1): (usize, usize, usize),
        y: i32,
        row: usize,
    ) {
        let diffuse = s.diffuse.to_array();
        for k in 0..GATHER.min(x1 - x) {
            let xk = (x + k) as i32;
            if s.reciprocal(line, f64::from(xk)).is_some() {
                continue;
            }
            let [p, n, col] = self.fallback(row, xk, y);
            for c in 0..3 {
                batch.p[c][j + k] = p[c];
                batch.n[c][j + k] = if s.flip { -n[c] } else { n[c] };
                if s.colored {
                    batch.kd[c][j + k] = col[c] * diffuse[c];
                }
            }
        }
    }

    /// Normalises and lights the pixels of `batch` and writes them to their columns of the
    /// scanline that starts at pixel `o` of `out`: [`light_batch`].
    #[inline]
    fn light<const BLINN: bool>(&self, batch: &mut Batch, out: &mut BandOut<'_>, o: usize) {
        #[cfg(test)]
        if self.baseline {
            return light_columns::<BLINN>(self.viewer, &self.lights, batch, out, o);
        }
        light_batch::<BLINN>(self.viewer, &self.lights, batch, out, o);
    }

    /// The colour of pixel `(x, y)` of screen row `row` set up as `s`, one pixel at a time: the
    /// reference the batched path of [`Pass::shade`] must match bit for bit.
    #[cfg(test)]
    pub(crate) fn pixel<const BLINN: bool>(
        &self,
        s: &RowSetup,
        x: i32,
        y: i32,
        row: usize,
    ) -> Vec3 {
        let [p, n, col] = match s.values(x, y) {
            Some(v) => [POSITION, NORMAL, COLOR].map(|i| [v[i], v[i + 1], v[i + 2]]),
            None => self.fallback(row, x, y),
        };
        let p = Vec3::from(p);
        let n = Vec3::from(n).normalize_or_zero();
        let n = if s.flip { -n } else { n };
        let diffuse = if s.colored {
            s.diffuse * Vec3::from(col)
        } else {
            s.diffuse
        };
        let v = self.viewer.to_viewer(p);
        let mut sum = s.ambient;
        for light in &self.lights {
            let incident = light.incident(p);
            if let Some(add) = light_term::<BLINN>(n, v, incident, diffuse, s.specular, s.exponent)
            {
                sum += add;
            }
        }
        sum
    }
}

/// One band of [`Pass::shade`]: compiled twice with `multiversion` and picked at run time (for
/// the baseline target and for AVX2, whose 256-bit registers hold a gather block's four `f64`
/// lanes); the copies use no fused multiply-add, so they give the same bits. The lighting
/// inside is [`light_batch`], dispatched on its own.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn shade_band<'a, 'b, const BLINN: bool>(
    pass: &Pass<'a>,
    st: &mut Scratch,
    px: BandPixels<'b>,
    width: usize,
    background: Vec3,
    code: [u8; 3],
) -> usize {
    band_body::<BLINN>(pass, st, px, width, background, code)
}

/// The body of [`shade_band`], inlined into each of its copies.
#[inline(always)]
fn band_body<const BLINN: bool>(
    pass: &Pass<'_>,
    st: &mut Scratch,
    mut px: BandPixels<'_>,
    width: usize,
    background: Vec3,
    code: [u8; 3],
) -> usize {
    let y0 = px.start / width.max(1);
    let n = px.id.len();
    // The whole band is background first (one fill); the covered runs overwrite theirs.
    px.out.fill(0, n, background, code);
    // The first scan writes every run and advances past the covered ones only, and claims
    // rows the same way, so it has no branch on the ids (covered and background runs
    // alternate in no pattern a predictor follows): measured against the branches, the
    // shading pass 1.03× faster on 2 threads (FlightHelmet, 1080p, 10 paired rounds).
    let (mut runs, mut pending) = (0, 0);
    let mut covered = 0;
    for (line, ids) in px.id.chunks(width).enumerate() {
        let o = line * width;
        // Room for a run per pixel of the scanline (the buffers grow to what the thread's
        // bands need, and are kept across them).
        if st.runs.len() <= runs + ids.len() {
            st.runs.resize(runs + ids.len() + 1, Run::default());
        }
        if st.pending.len() <= pending + ids.len() {
            st.pending.resize(pending + ids.len() + 1, 0);
        }
        let mut x = 0;
        while x < ids.len() {
            let id = ids[x];
            let end = run_end(ids, x, id);
            let hit = id != VisibilityBuffer::NONE;
            st.runs[runs] = Run {
                line: line as u32,
                start: x as u32,
                end: end as u32,
                id,
            };
            runs += usize::from(hit);
            covered += (end - x) * usize::from(hit);
            st.pending[pending] = id;
            pending += usize::from(st.cache.claim_if(id, hit));
            // Prefetch the run's first and last pixels so that writing them later hits the
            // cache (the fill above brought most in already).
            px.out.prefetch(o + x);
            px.out.prefetch(o + end - 1);
            x = end;
        }
    }
    let pending = &st.pending[..pending];
    for &id in pending {
        st.cache.prefetch(id);
    }
    pass.touch(pending);
    for &id in pending {
        if let Some(slot) = st.cache.claimed(id) {
            st.cache.put(slot, pass.row_setup(id as usize));
        }
    }
    let Scratch {
        cache,
        batch,
        runs: all,
        ..
    } = st;
    let runs = &all[..runs];
    let out = &mut px.out;
    let mut i = 0;
    while i < runs.len() {
        let line = runs[i].line as usize;
        let o = line * width;
        let y = (y0 + line) as i32;
        batch.len = 0;
        while let Some(run) = runs.get(i).filter(|r| r.line as usize == line) {
            i += 1;
            let (id, mut x, end) = (run.id, run.start as usize, run.end as usize);
            let slot = cache.slot(id, || pass.row_setup(id as usize));
            // A zero-area row shows the background, which the band was filled with.
            let Some(s) = cache.get(slot) else {
                continue;
            };
            while x < end {
                if batch.len == BATCH {
                    pass.light::<BLINN>(&mut *batch, out, o);
                    batch.len = 0;
                }
                let to = end.min(x + BATCH - batch.len);
                pass.gather(s, batch, x, to, y, id as usize);
                x = to;
            }
        }
        if batch.len > 0 {
            pass.light::<BLINN>(&mut *batch, out, o);
        }
    }
    covered
}

/// Normalises and lights the pixels of `batch` and writes them to their columns of the scanline
/// that starts at pixel `o` of `out`. Each step is a loop over the batch's columns (structure of
/// arrays) that the compiler vectorises; the batch's normals are normalised in place.
///
/// Compiled twice with `multiversion` and picked at run time: for the baseline target (4 lanes)
/// and for AVX2 (8 lanes). The column loops are inlined into each copy; they use no fused
/// multiply-add or approximate reciprocal, so both copies give the same bits.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn light_batch<'a, 'b, const BLINN: bool>(
    viewer: Viewer,
    lights: &'a [Prepared],
    batch: &mut Batch,
    out: &mut BandOut<'b>,
    o: usize,
) {
    light_columns::<BLINN>(viewer, lights, batch, out, o);
}

/// The body of [`light_batch`], inlined into each of its copies (and called directly, compiled
/// for the baseline target, by the tests).
#[inline(always)]
fn light_columns<const BLINN: bool>(
    viewer: Viewer,
    lights: &[Prepared],
    batch: &mut Batch,
    out: &mut BandOut<'_>,
    o: usize,
) {
    let m = batch.len;
    let [nx, ny, nz] = &mut batch.n;
    let (nx, ny, nz) = (&mut nx[..m], &mut ny[..m], &mut nz[..m]);
    normalize_columns(nx, ny, nz);
    let [px, py, pz] = &batch.p;
    let (px, py, pz) = (&px[..m], &py[..m], &pz[..m]);
    let [vx, vy, vz] = &mut batch.v;
    let (vx, vy, vz) = (&mut vx[..m], &mut vy[..m], &mut vz[..m]);
    let back = viewer.back.to_array();
    if viewer.parallel {
        vx.fill(back[0]);
        vy.fill(back[1]);
        vz.fill(back[2]);
    } else {
        view_columns(viewer.eye, back, [px, py, pz], vx, vy, vz);
    }
    let (nx, ny, nz) = (&*nx, &*ny, &*nz);
    let (vx, vy, vz) = (&*vx, &*vy, &*vz);
    let [kr, kg, kb] = &batch.kd;
    let (kr, kg, kb) = (&kr[..m], &kg[..m], &kb[..m]);
    let [sr, sg, sb] = &batch.ks;
    let (sr, sg, sb) = (&sr[..m], &sg[..m], &sb[..m]);
    let [ar, ag, ab] = &mut batch.ambient;
    let (ar, ag, ab) = (&mut ar[..m], &mut ag[..m], &mut ab[..m]);

    let ndotl = &mut batch.ndotl[..m];
    let spec = &mut batch.spec[..m];
    let exponent = &batch.exponent[..m];
    for light in lights {
        match *light {
            Prepared::Directional {
                to_light,
                intensity,
            } => {
                if intensity == Vec3::ZERO {
                    continue;
                }
                cosines::<BLINN>(to_light, [nx, ny, nz], [vx, vy, vz], ndotl, spec);
                if batch.mixed {
                    for (s, e) in spec.iter_mut().zip(exponent) {
                        *s = e.pow(*s);
                    }
                } else {
                    exponent[0].pow_slice(spec);
                }
                let (ndotl, spec) = (&*ndotl, &*spec);
                accumulate(intensity.x, ndotl, spec, kr, sr, ar);
                accumulate(intensity.y, ndotl, spec, kg, sg, ag);
                accumulate(intensity.z, ndotl, spec, kb, sb, ab);
            }
            Prepared::Positional {
                position,
                color,
                attenuation,
                spot: None,
            } => {
                let ok = &mut batch.ok[..m];
                let [lx, ly, lz] = &mut batch.l;
                let [er, eg, eb] = &mut batch.e;
                point_columns(
                    (position, color, attenuation),
                    [px, py, pz],
                    [lx, ly, lz],
                    [er, eg, eb],
                    ok,
                );
                let l = [&lx[..m], &ly[..m], &lz[..m]];
                cosines_at::<BLINN>(l, [nx, ny, nz], [vx, vy, vz], ok, ndotl, spec);
                if batch.mixed {
                    for (s, e) in spec.iter_mut().zip(exponent) {
                        *s = e.pow(*s);
                    }
                } else {
                    exponent[0].pow_slice(spec);
                }
                let (ndotl, spec) = (&*ndotl, &*spec);
                accumulate_at(&er[..m], ndotl, spec, kr, sr, ar);
                accumulate_at(&eg[..m], ndotl, spec, kg, sg, ag);
                accumulate_at(&eb[..m], ndotl, spec, kb, sb, ab);
            }
            Prepared::Positional { .. } => {
                for j in 0..m {
                    let p = Vec3::new(px[j], py[j], pz[j]);
                    let n = Vec3::new(nx[j], ny[j], nz[j]);
                    let v = Vec3::new(vx[j], vy[j], vz[j]);
                    let (l, intensity) = light.incident(p);
                    let kd = Vec3::new(kr[j], kg[j], kb[j]);
                    let ks = Vec3::new(sr[j], sg[j], sb[j]);
                    if let Some(add) =
                        light_term::<BLINN>(n, v, (l, intensity), kd, ks, exponent[j])
                    {
                        ar[j] += add.x;
                        ag[j] += add.y;
                        ab[j] += add.z;
                    }
                }
            }
        }
    }
    out.scatter(o, &batch.x[..m], [ar, ag, ab], &mut batch.codes);
}

#[cfg(test)]
mod tests {
    use super::*;
    use prism_core::{Camera, FrameSize, Lights, Projection, geometry, procedural};

    /// The batched pass against [`Pass::pixel`], bit for bit, at every pixel of a frame wide
    /// enough for a scanline to fill more than one batch.
    fn check(scene: &Scene, projection: Projection) {
        check_edited(scene, projection, |_| {});
    }

    /// [`check`] with the screen table edited by `edit` after the geometry stage.
    fn check_edited(scene: &Scene, projection: Projection, edit: impl Fn(&mut ScreenTriangles)) {
        let (w, h) = (900, 400);
        let camera = fitted(scene, projection, (w, h));
        let mut screen = geometry::transform(scene, &camera);
        edit(&mut screen);
        let rows: Vec<u32> = (0..screen.len() as u32).collect();
        let vis = prism_hsr::zbuffer::render(&screen, &rows);
        let widest = vis
            .id
            .chunks(w as usize)
            .map(|l| l.iter().filter(|&&i| i != VisibilityBuffer::NONE).count())
            .max();
        assert!(widest > Some(BATCH), "{widest:?}");
        let mut pass = Pass::new(scene, &screen, Viewer::new(&camera));
        let bg = Vec3::new(0.25, 0.5, 0.75);
        // The band and lighting copies the CPU picks (AVX2 here), then the baseline ones.
        for (blinn, baseline) in [(false, false), (true, false), (false, true), (true, true)] {
            pass.baseline = baseline;
            // Stale colours where the frame is background, the background elsewhere: every
            // pixel must be written (or already hold its value).
            let mut image = prism_core::Image::new(camera.size, bg);
            for (i, &id) in vis.id.iter().enumerate() {
                if id == VisibilityBuffer::NONE && i % 3 == 0 {
                    image.r[i] = 9.0;
                    image.b[i] = -0.0;
                }
            }
            if blinn {
                pass.shade::<true>(&vis, crate::Target::Linear(&mut image), false, bg);
            } else {
                pass.shade::<false>(&vis, crate::Target::Linear(&mut image), false, bg);
            }
            for (i, &id) in vis.id.iter().enumerate() {
                let (x, y) = ((i % w as usize) as i32, (i / w as usize) as i32);
                let setup = (id != VisibilityBuffer::NONE)
                    .then(|| pass.row_setup(id as usize))
                    .flatten();
                let expected = match setup {
                    None => bg,
                    Some(s) if blinn => pass.pixel::<true>(&s, x, y, id as usize),
                    Some(s) => pass.pixel::<false>(&s, x, y, id as usize),
                };
                assert_eq!(
                    image.get(i).to_array().map(f32::to_bits),
                    expected.to_array().map(f32::to_bits),
                    "blinn {blinn}, baseline {baseline}, pixel ({x}, {y}): {} vs {expected}",
                    image.get(i)
                );
            }
        }
    }

    /// [`put_block`] writes [`RowSetup::values`]' bits in every lane where `values` gives
    /// some, and says so exactly when a lane has none (a zero, infinite or NaN denominator, or
    /// one too small to invert).
    #[test]
    fn blocks_are_the_pixel_values() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let setup = |a: [f64; PLANES], b: [f64; PLANES], c: [f64; PLANES], flip: bool| RowSetup {
            a,
            b,
            c,
            colored: true,
            diffuse: Vec3::ONE,
            flip,
            ambient: Vec3::ZERO,
            specular: Vec3::ZERO,
            exponent: Exponent::Int(1),
        };
        let mut setups: Vec<RowSetup> = (0..2000)
            .map(|i| {
                let mut a: [f64; PLANES] = std::array::from_fn(|_| next() * 1e-2);
                let b: [f64; PLANES] = std::array::from_fn(|_| next() * 1e-2);
                let mut c: [f64; PLANES] = std::array::from_fn(|_| next() * 1e3);
                // The denominator positive across the frame, as inside a triangle.
                (a[0], c[0]) = (next().abs() * 1e-3, 1.0 + next().abs());
                setup(a, b, c, i % 2 == 0)
            })
            .collect();
        // Denominators that vanish at one column (x = 5 on line 0), are infinite, NaN or too
        // small to invert (1e-310, whose reciprocal overflows) everywhere.
        let (mut a, b, mut c) = ([0.5; PLANES], [0.0; PLANES], [1.0; PLANES]);
        (a[0], c[0]) = (1.0, -5.0);
        setups.push(setup(a, b, c, false));
        for d in [f64::INFINITY, f64::NAN, 1e-310] {
            (a[0], c[0]) = (0.0, d);
            setups.push(setup(a, b, c, false));
        }
        let mut batch = Batch::new();
        let mut bad_blocks = 0;
        for s in &setups {
            let y = 0;
            let line = s.line(y);
            for x in [0, 1, 3, 4, 5, 7, 600, 1917] {
                let bad = put_block(s, &line, &mut batch, 8, x);
                let mut any = false;
                for k in 0..GATHER {
                    let Some(v) = s.values(x + k as i32, y) else {
                        any = true;
                        continue;
                    };
                    let flip = if s.flip { -1.0 } else { 1.0 };
                    for c in 0..3 {
                        let got = [batch.p[c], batch.n[c], batch.kd[c]].map(|col| col[8 + k]);
                        let want = [v[POSITION + c], flip * v[NORMAL + c], v[COLOR + c]];
                        assert_eq!(
                            got.map(f32::to_bits),
                            want.map(f32::to_bits),
                            "x {x}, lane {k}"
                        );
                    }
                    assert_eq!(batch.x[8 + k], (x + k as i32) as u32);
                }
                assert_eq!(bad, any, "x {x}");
                bad_blocks += usize::from(bad);
            }
        }
        // The zero denominator is in the blocks at 3, 4 and 5; the others are bad everywhere.
        assert_eq!(bad_blocks, 3 + 3 * 8);
    }

    fn cloud() -> Scene {
        procedural::lit_cloud_scene(procedural::CloudDetail::TEST)
    }

    /// A camera of `w × h` pixels fitted to `scene`.
    fn fitted(scene: &Scene, projection: Projection, (w, h): (u32, u32)) -> Camera {
        let size = FrameSize::new(w, h).unwrap();
        Camera::fit(&scene.bounds().unwrap(), projection, size)
    }

    /// [`Pass::gather`] on blocks that mix finite and vanishing denominators in one run (a
    /// denominator plane `x − 5`, zero at column 5 of every line), on coloured rows with a
    /// non-unit `Kd`, half of them flipped: every lane the reference's bits, the finite ones
    /// from the planes and the vanishing one from [`Pass::fallback`].
    #[test]
    fn mixed_blocks_take_the_fallback_lane_by_lane() {
        let scene = cloud();
        let camera = fitted(&scene, Projection::perspective_default(), (900, 400));
        let screen = geometry::transform(&scene, &camera);
        let pass = Pass::new(&scene, &screen, Viewer::new(&camera));
        let (mut checked, mut fallen) = (0, 0);
        for row in (0..screen.len()).step_by(97) {
            let Some(mut s) = pass.row_setup(row) else {
                continue;
            };
            (s.a[0], s.b[0], s.c[0]) = (1.0, 0.0, -5.0);
            s.colored = true;
            s.diffuse = Vec3::new(0.5, 0.25, 2.0);
            s.flip = row % 2 == 0;
            for (x0, x1) in [(2, 9), (3, 6), (5, 6), (4, 13), (0, 5)] {
                let y = 7;
                let mut batch = Batch::new();
                batch.len = 3;
                pass.gather(&s, &mut batch, x0, x1, y, row);
                assert_eq!(batch.len, 3 + x1 - x0);
                for (j, x) in (3..).zip(x0..x1) {
                    let x = x as i32;
                    let [p, n, col] = match s.values(x, y) {
                        Some(v) => [POSITION, NORMAL, COLOR].map(|i| [v[i], v[i + 1], v[i + 2]]),
                        None => {
                            fallen += 1;
                            pass.fallback(row, x, y)
                        }
                    };
                    let d = s.diffuse.to_array();
                    for c in 0..3 {
                        let n = if s.flip { -n[c] } else { n[c] };
                        let got = [batch.p[c][j], batch.n[c][j], batch.kd[c][j]];
                        let want = [p[c], n, d[c] * col[c]];
                        assert_eq!(
                            got.map(f32::to_bits),
                            want.map(f32::to_bits),
                            "row {row}, x {x}, channel {c}"
                        );
                    }
                    checked += 1;
                }
            }
        }
        assert!(
            checked > 100 && fallen > 20,
            "{checked} pixels, {fallen} fallen back"
        );
    }

    /// The planes interpolate what the shared weights of the core crate give: at pixels of
    /// covered rows (whole and clipped pieces, perspective and parallel), the position and
    /// normal of [`RowSetup::values`] are the source vertices blended with
    /// [`source_barycentrics`](prism_core::raster::source_barycentrics), up to rounding. (The
    /// batched path and the reference share the setup; this checks the setup itself.)
    #[test]
    fn planes_interpolate_the_shared_weights() {
        let scene = cloud();
        for projection in [
            Projection::perspective_default(),
            Projection::parallel_default(),
        ] {
            let camera = fitted(&scene, projection, (300, 200));
            let screen = geometry::transform(&scene, &camera);
            let rows: Vec<u32> = (0..screen.len() as u32).collect();
            let vis = prism_hsr::zbuffer::render(&screen, &rows);
            let pass = Pass::new(&scene, &screen, Viewer::new(&camera));
            let mut checked = 0;
            for (i, &id) in vis.id.iter().enumerate().step_by(7) {
                if id == VisibilityBuffer::NONE {
                    continue;
                }
                let (x, y) = ((i % 300) as i32, (i / 300) as i32);
                let row = id as usize;
                let v = pass.row_setup(row).unwrap().values(x, y).unwrap();
                let [p, n, _] = pass.fallback(row, x, y);
                for c in 0..3 {
                    for (got, want) in [(v[POSITION + c], p[c]), (v[NORMAL + c], n[c])] {
                        assert!(
                            (got - want).abs() <= 1e-4 * (1.0 + want.abs()),
                            "row {row} ({x}, {y}): {got} against {want}"
                        );
                    }
                }
                checked += 1;
            }
            assert!(checked > 500, "{checked}");
        }
    }

    #[test]
    fn batched_pass_matches_the_pixel_reference_bit_for_bit() {
        // Two materials (mixed exponents in a batch), a double-sided field, directional,
        // point and spot lights.
        let mut scene = cloud();
        check(&scene, Projection::perspective_default());
        check(&scene, Projection::parallel_default());
        // Varying vertex colours, a fractional exponent, more double-sided triangles.
        for (i, c) in scene.vertices.color.iter_mut().enumerate() {
            *c = Vec3::new(1.0, (i % 7) as f32 / 7.0, (i % 3) as f32 / 3.0);
        }
        scene.materials.shininess[0] = 12.5;
        for (i, d) in scene.triangles.double_sided.iter_mut().enumerate() {
            *d |= i % 5 == 0;
        }
        check(&scene, Projection::perspective_default());
    }

    /// Rows whose perspective denominators vanish everywhere (`1/w` zero at all three
    /// vertices) send whole gather blocks to the shared weights: still the reference's bits.
    #[test]
    fn vanishing_denominators_take_the_shared_weights() {
        let scene = cloud();
        let camera = fitted(&scene, Projection::perspective_default(), (900, 400));
        let zeroed = |screen: &mut ScreenTriangles| {
            for r in (0..screen.len()).step_by(5) {
                screen.inv_w[r] = [0.0; 3];
            }
        };
        // Those rows are visible, and their weights fail along every scanline.
        let mut screen = geometry::transform(&scene, &camera);
        zeroed(&mut screen);
        let rows: Vec<u32> = (0..screen.len() as u32).collect();
        let vis = prism_hsr::zbuffer::render(&screen, &rows);
        let pass = Pass::new(&scene, &screen, Viewer::new(&camera));
        let failing = vis
            .id
            .iter()
            .enumerate()
            .filter(|&(i, &id)| {
                id != VisibilityBuffer::NONE && id % 5 == 0 && {
                    let (x, y) = ((i % 900) as i32, (i / 900) as i32);
                    let s = pass.row_setup(id as usize).unwrap();
                    s.values(x, y).is_none()
                }
            })
            .count();
        assert!(
            failing > 1000,
            "{failing} pixels with vanishing denominators"
        );
        check_edited(&scene, Projection::perspective_default(), zeroed);
    }

    #[test]
    fn directional_only_matches_the_pixel_reference_bit_for_bit() {
        let mut scene = cloud();
        let mut lights = Lights {
            ambient: Vec3::splat(0.1),
            ..Default::default()
        };
        lights.push_directional(Vec3::new(-0.3, -1.0, -0.5), Vec3::new(1.0, 0.9, 0.8));
        lights.push_directional(Vec3::new(0.5, 0.2, -1.0), Vec3::ZERO);
        lights.push_directional(Vec3::new(0.5, -0.2, 1.0), Vec3::splat(0.3));
        scene.lights = lights;
        check(&scene, Projection::perspective_default());
        scene.materials.shininess = vec![1.0; scene.materials.shininess.len()];
        check(&scene, Projection::perspective_default());
    }

    /// The vectorised point-light columns: every attenuation law, a range that leaves part of
    /// the scene unlit, a black light, and a light on the scene's own centre.
    #[test]
    fn point_lights_match_the_pixel_reference_bit_for_bit() {
        let mut scene = cloud();
        let centre = scene.bounds().unwrap().center();
        let mut lights = Lights {
            ambient: Vec3::splat(0.05),
            ..Default::default()
        };
        lights.push_point(
            centre + Vec3::new(-3.0, 4.0, 5.0),
            Vec3::splat(40.0),
            Attenuation::InverseSquare,
        );
        lights.push_point(
            centre + Vec3::new(2.0, 1.0, 3.0),
            Vec3::new(0.6, 0.4, 0.2),
            Attenuation::None,
        );
        lights.push_point(
            centre + Vec3::new(0.0, 2.0, 0.0),
            Vec3::splat(9.0),
            Attenuation::Range(2.5),
        );
        lights.push_point(centre, Vec3::ZERO, Attenuation::None);
        lights.push_point(centre, Vec3::ONE, Attenuation::InverseSquare);
        scene.lights = lights;
        check(&scene, Projection::perspective_default());
        check(&scene, Projection::parallel_default());
    }
}
