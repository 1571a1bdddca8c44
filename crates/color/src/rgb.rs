//! RGB working spaces, the sRGB transfer function, 8-bit codes and bulk conversion over planes.
//!
//! # Matrices
//! A working space is its primaries and white point as CIE xy chromaticities. Its RGB → XYZ
//! matrix is computed from those (in `f64`, at compile time) the textbook way: the columns are the
//! primaries' XYZ scaled so that RGB = (1, 1, 1) maps to the white point with Y = 1. For sRGB this is
//! the matrix IEC 61966-2-1 derives from its primaries and D65 (0.3127, 0.3290); the standard prints
//! it rounded to four decimals (0.4124 0.3576 0.1805 / 0.2126 0.7152 0.0722 / 0.0193 0.1192 0.9505),
//! and our unrounded one agrees with that within 5e-5. XYZ is scaled so that white has Y = 1.
//!
//! # Transfer function and 8-bit codes
//! [`srgb_encode`] and [`srgb_decode`] are the piecewise IEC 61966-2-1 curves (linear segment
//! below 0.0031308 / 0.04045, exponent 2.4). 8-bit decoding is a 256-entry table. 8-bit encoding
//! ([`linear_to_srgb8`]) is *exact*: it returns the code `round(255 · srgb_encode(x))` computed in
//! `f64`, for every `f32` input. It finds the code with two 3,329-entry tables indexed by the top
//! bits of the float (exponent and 8 mantissa bits: every bucket holds at most one decision
//! threshold) — the bucket's lowest code and the exact threshold to the next code, loaded side by
//! side — and a single compare, so it needs no `powf` and no branch.
//!
//! # Planes
//! Images are three `f32` planes ([`RgbPlanes`]). The bulk functions take plane slices so their
//! inner loops are plain indexed loops over equal-length slices, which the compiler vectorises
//! (the matrix and HSV paths) or keeps branch-free (the table look-ups); the interleaved ones
//! work in unrolled blocks of 16 pixels. Every bulk function is a per-pixel map: with the
//! `rayon` feature (on by default) it splits images of at least
//! [`PAR_MIN_PIXELS`](crate::PAR_MIN_PIXELS) pixels into chunks on rayon's current pool, with
//! output identical to the single-threaded `*_seq` companion that each one has.

use std::sync::LazyLock;

use glam::{Mat3, Vec3};

use crate::bulk;

/// An RGB working space: primaries and white point as CIE 1931 xy chromaticities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RgbSpace {
    /// Short name, e.g. `"sRGB"`.
    pub name: &'static str,
    /// Red primary (x, y).
    pub red: [f64; 2],
    /// Green primary (x, y).
    pub green: [f64; 2],
    /// Blue primary (x, y).
    pub blue: [f64; 2],
    /// White point (x, y).
    pub white: [f64; 2],
}

/// sRGB (IEC 61966-2-1): Rec. 709 primaries, D65.
pub const SRGB: RgbSpace = RgbSpace {
    name: "sRGB",
    red: [0.64, 0.33],
    green: [0.30, 0.60],
    blue: [0.15, 0.06],
    white: [0.3127, 0.3290],
};

/// Display P3 (DCI-P3 primaries, D65 white; Apple's display space).
pub const DISPLAY_P3: RgbSpace = RgbSpace {
    name: "Display P3",
    red: [0.680, 0.320],
    green: [0.265, 0.690],
    blue: [0.150, 0.060],
    white: [0.3127, 0.3290],
};

/// ITU-R BT.2020 (Rec. 2020), D65.
pub const REC2020: RgbSpace = RgbSpace {
    name: "Rec. 2020",
    red: [0.708, 0.292],
    green: [0.170, 0.797],
    blue: [0.131, 0.046],
    white: [0.3127, 0.3290],
};

type M3 = [[f64; 3]; 3];

const fn xy_to_xyz64(xy: [f64; 2]) -> [f64; 3] {
    [xy[0] / xy[1], 1.0, (1.0 - xy[0] - xy[1]) / xy[1]]
}

const fn det3(m: &M3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Inverse of a row-major 3×3 matrix (adjugate / determinant).
const fn inv3(m: &M3) -> M3 {
    let d = det3(m);
    [
        [
            (m[1][1] * m[2][2] - m[1][2] * m[2][1]) / d,
            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / d,
            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / d,
        ],
        [
            (m[1][2] * m[2][0] - m[1][0] * m[2][2]) / d,
            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / d,
            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / d,
        ],
        [
            (m[1][0] * m[2][1] - m[1][1] * m[2][0]) / d,
            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / d,
            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / d,
        ],
    ]
}

const fn to_mat3(m: &M3) -> Mat3 {
    // glam is column-major.
    Mat3::from_cols_array(&[
        m[0][0] as f32,
        m[1][0] as f32,
        m[2][0] as f32,
        m[0][1] as f32,
        m[1][1] as f32,
        m[2][1] as f32,
        m[0][2] as f32,
        m[1][2] as f32,
        m[2][2] as f32,
    ])
}

impl RgbSpace {
    /// The RGB → XYZ matrix in `f64`, row-major (rows X, Y, Z); white maps to Y = 1.
    #[must_use]
    pub const fn rgb_to_xyz_f64(&self) -> [[f64; 3]; 3] {
        let r = xy_to_xyz64(self.red);
        let g = xy_to_xyz64(self.green);
        let b = xy_to_xyz64(self.blue);
        let w = xy_to_xyz64(self.white);
        let p = [[r[0], g[0], b[0]], [r[1], g[1], b[1]], [r[2], g[2], b[2]]];
        let pi = inv3(&p);
        let s = [
            pi[0][0] * w[0] + pi[0][1] * w[1] + pi[0][2] * w[2],
            pi[1][0] * w[0] + pi[1][1] * w[1] + pi[1][2] * w[2],
            pi[2][0] * w[0] + pi[2][1] * w[1] + pi[2][2] * w[2],
        ];
        [
            [p[0][0] * s[0], p[0][1] * s[1], p[0][2] * s[2]],
            [p[1][0] * s[0], p[1][1] * s[1], p[1][2] * s[2]],
            [p[2][0] * s[0], p[2][1] * s[1], p[2][2] * s[2]],
        ]
    }

    /// The linear RGB → XYZ matrix (white RGB (1, 1, 1) → XYZ of the white point with Y = 1).
    #[must_use]
    pub const fn rgb_to_xyz(&self) -> Mat3 {
        to_mat3(&self.rgb_to_xyz_f64())
    }

    /// The XYZ → linear RGB matrix, inverted in `f64` before rounding to `f32`.
    #[must_use]
    pub const fn xyz_to_rgb(&self) -> Mat3 {
        to_mat3(&inv3(&self.rgb_to_xyz_f64()))
    }

    /// White point as `glam::Vec2`.
    #[must_use]
    pub const fn white_xy(&self) -> glam::Vec2 {
        glam::Vec2::new(self.white[0] as f32, self.white[1] as f32)
    }

    /// Primaries as `glam::Vec2` in the order red, green, blue.
    #[must_use]
    pub const fn primaries_xy(&self) -> [glam::Vec2; 3] {
        [
            glam::Vec2::new(self.red[0] as f32, self.red[1] as f32),
            glam::Vec2::new(self.green[0] as f32, self.green[1] as f32),
            glam::Vec2::new(self.blue[0] as f32, self.blue[1] as f32),
        ]
    }
}

/// Linear sRGB → XYZ (Y = 1 for white).
pub const SRGB_TO_XYZ: Mat3 = SRGB.rgb_to_xyz();
/// XYZ → linear sRGB.
pub const XYZ_TO_SRGB: Mat3 = SRGB.xyz_to_rgb();

/// Linear sRGB → XYZ for one colour.
#[must_use]
pub fn linear_srgb_to_xyz(rgb: Vec3) -> Vec3 {
    SRGB_TO_XYZ * rgb
}

/// XYZ → linear sRGB for one colour (may be negative or above 1 outside the gamut).
#[must_use]
pub fn xyz_to_linear_srgb(xyz: Vec3) -> Vec3 {
    XYZ_TO_SRGB * xyz
}

/// The sRGB transfer function (IEC 61966-2-1), linear → encoded. Negative inputs map to their
/// negated encoding (odd extension), so out-of-gamut values survive a round trip.
#[must_use]
pub fn srgb_encode(linear: f32) -> f32 {
    let a = linear.abs();
    let e = if a <= 0.003_130_8 {
        12.92 * a
    } else {
        1.055 * a.powf(1.0 / 2.4) - 0.055
    };
    e.copysign(linear)
}

/// The inverse sRGB transfer function (IEC 61966-2-1), encoded → linear (odd extension below 0).
#[must_use]
pub fn srgb_decode(encoded: f32) -> f32 {
    let a = encoded.abs();
    let l = if a <= 0.040_45 {
        a / 12.92
    } else {
        ((a + 0.055) / 1.055).powf(2.4)
    };
    l.copysign(encoded)
}

fn srgb_decode_f64(e: f64) -> f64 {
    if e <= 0.040_45 {
        e / 12.92
    } else {
        ((e + 0.055) / 1.055).powf(2.4)
    }
}

/// Encode a linear value to sRGB in `f64` (reference for tests and table building).
#[must_use]
pub fn srgb_encode_f64(linear: f64) -> f64 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// Decoding table: linear value of every 8-bit sRGB code.
static DECODE_LUT: LazyLock<[f32; 256]> = LazyLock::new(|| {
    let mut t = [0.0f32; 256];
    for (i, v) in t.iter_mut().enumerate() {
        *v = srgb_decode_f64(i as f64 / 255.0) as f32;
    }
    t
});

/// Mantissa bits kept in the encode bucket index.
const ENC_MANTISSA_BITS: u32 = 8;
/// Smallest float the encode table distinguishes: 2^-13 (< the first threshold, 1.5e-4).
const ENC_MIN_BITS: u32 = (127 - 13) << 23;
const ENC_SHIFT: u32 = 23 - ENC_MANTISSA_BITS;
const ENC_TABLE_LEN: usize = (((127u32 << 23) - ENC_MIN_BITS) >> ENC_SHIFT) as usize + 1;
/// The tables' allocated length: a power of two, so that `idx & (ENC_TABLE_CAP - 1)` (a no-op on
/// the clamped index) proves to the compiler that the look-ups need no bounds check.
const ENC_TABLE_CAP: usize = ENC_TABLE_LEN.next_power_of_two();

struct EncodeTables {
    /// Code of the lowest float in each bucket (a fixed-size array: the clamped index needs no
    /// bounds check).
    base: [u8; ENC_TABLE_CAP],
    /// `thresholds[base[i]]` per bucket: the one threshold that can lie in the bucket, loaded
    /// with the same index as `base` instead of after it.
    next: [f32; ENC_TABLE_CAP],
}

static ENCODE: LazyLock<EncodeTables> = LazyLock::new(|| {
    // thresholds[k]: smallest f32 whose exact code is k + 1 (k < 255); +∞ for k = 255.
    let mut thresholds = [f32::INFINITY; 256];
    for (k, t) in thresholds.iter_mut().enumerate().take(255) {
        // The exact code switches from k to k + 1 where 255·encode(x) = k + 0.5.
        let x = srgb_decode_f64((k as f64 + 0.5) / 255.0);
        let mut f = x as f32;
        if f64::from(f) < x {
            f = f32::from_bits(f.to_bits() + 1);
        }
        *t = f;
    }
    let mut base = [255u8; ENC_TABLE_CAP];
    for (i, b) in base.iter_mut().enumerate().take(ENC_TABLE_LEN) {
        let lo = f32::from_bits(ENC_MIN_BITS + ((i as u32) << ENC_SHIFT));
        *b = thresholds.iter().take_while(|&&t| t <= lo).count() as u8;
    }
    let next = std::array::from_fn(|i| thresholds[base[i] as usize]);
    EncodeTables { base, next }
});

/// Linear value of an 8-bit sRGB code (table look-up).
#[must_use]
pub fn srgb8_to_linear(code: u8) -> f32 {
    DECODE_LUT[code as usize]
}

#[inline(always)]
fn encode_with(tables: &EncodeTables, linear: f32) -> u8 {
    // A comparison, not `clamp`, so that NaN and -0.0 map to +0.0 (bits matter below).
    let x = if linear > 0.0 { linear.min(1.0) } else { 0.0 };
    let idx = ((x.to_bits().saturating_sub(ENC_MIN_BITS)) >> ENC_SHIFT) as usize;
    let idx = idx.min(ENC_TABLE_LEN - 1);
    tables.base[idx] + u8::from(x >= tables.next[idx])
}

/// Exact 8-bit sRGB code of a linear value: `round(255 · srgb_encode(x))` with `x` clamped to
/// [0, 1] (NaN → 0), decided exactly for every `f32`.
#[must_use]
pub fn linear_to_srgb8(linear: f32) -> u8 {
    encode_with(&ENCODE, linear)
}

/// Encoded value in [0, 1] → 8-bit code by rounding (no transfer function); NaN → 0.
#[must_use]
pub fn unit_to_u8(v: f32) -> u8 {
    // `as` saturates: below 0 (and NaN) → 0, above 1 → 255.
    (v * 255.0 + 0.5) as u8
}

/// Three-plane `f32` image, row-major, `width · height` samples per plane. The bulk functions
/// in this crate use it for any three-component colour: linear or encoded RGB in `r, g, b`; the
/// same struct holds X, Y, Z or H, S, V in `r, g, b` when the caller says so.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RgbPlanes {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Red plane (or the first component).
    pub r: Vec<f32>,
    /// Green plane (or the second component).
    pub g: Vec<f32>,
    /// Blue plane (or the third component).
    pub b: Vec<f32>,
}

impl RgbPlanes {
    /// Zero-filled planes of `width × height`.
    ///
    /// # Panics
    /// If a plane's bytes overflow `usize` (an allocation too large for memory aborts, as for
    /// any `Vec`).
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            r: vec![0.0; n],
            g: vec![0.0; n],
            b: vec![0.0; n],
        }
    }

    /// Number of pixels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.r.len()
    }

    /// True when there are no pixels.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.r.is_empty()
    }

    /// The three planes as slices.
    #[must_use]
    pub fn planes(&self) -> [&[f32]; 3] {
        [&self.r, &self.g, &self.b]
    }

    /// The three planes as mutable slices.
    pub fn planes_mut(&mut self) -> [&mut [f32]; 3] {
        [&mut self.r, &mut self.g, &mut self.b]
    }

    /// The pixel at index `i` as a `Vec3`.
    #[must_use]
    pub fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.r[i], self.g[i], self.b[i])
    }

    /// Linear planes from interleaved 8-bit sRGB (`width · height · 3` bytes).
    ///
    /// # Panics
    /// If `rgb8.len() != width · height · 3`.
    #[must_use]
    pub fn from_srgb8(width: u32, height: u32, rgb8: &[u8]) -> Self {
        // Checked before the planes are allocated: a short slice must not cost their memory.
        let bytes = (width as usize * height as usize).checked_mul(3);
        assert!(
            bytes == Some(rgb8.len()),
            "plane lengths must match the pixel count"
        );
        let mut p = Self::new(width, height);
        srgb8_to_linear_planes(rgb8, p.planes_mut());
        p
    }

    /// Interleaved 8-bit sRGB (exactly encoded) of these linear planes.
    #[must_use]
    pub fn to_srgb8(&self) -> Vec<u8> {
        let mut out = vec![0u8; self.len() * 3];
        linear_planes_to_srgb8(self.planes(), &mut out);
        out
    }
}

fn check_lengths(n: usize, dst: &[&mut [f32]; 3]) {
    assert!(
        dst.iter().all(|p| p.len() == n),
        "plane lengths must match the pixel count"
    );
}

/// Pixels per unrolled block of the interleaved kernels.
const BLOCK: usize = 16;

/// Interleaved bytes → three planes with `f` per byte, in blocks of [`BLOCK`] pixels (fixed-size
/// arrays: no bounds checks, fully unrolled).
#[inline(always)]
fn deinterleave_with(rgb8: &[u8], dst: [&mut [f32]; 3], f: impl Fn(u8) -> f32) {
    let [r, g, b] = dst;
    let mut src = rgb8.chunks_exact(3 * BLOCK);
    let mut rs = r.chunks_exact_mut(BLOCK);
    let mut gs = g.chunks_exact_mut(BLOCK);
    let mut bs = b.chunks_exact_mut(BLOCK);
    for (((px, r), g), b) in (&mut src).zip(&mut rs).zip(&mut gs).zip(&mut bs) {
        let px: &[u8; 3 * BLOCK] = px.try_into().expect("block");
        let r: &mut [f32; BLOCK] = r.try_into().expect("block");
        let g: &mut [f32; BLOCK] = g.try_into().expect("block");
        let b: &mut [f32; BLOCK] = b.try_into().expect("block");
        for i in 0..BLOCK {
            r[i] = f(px[3 * i]);
            g[i] = f(px[3 * i + 1]);
            b[i] = f(px[3 * i + 2]);
        }
    }
    let tail = src.remainder().chunks_exact(3);
    let (r, g, b) = (
        rs.into_remainder(),
        gs.into_remainder(),
        bs.into_remainder(),
    );
    for (((px, r), g), b) in tail.zip(r).zip(g).zip(b) {
        *r = f(px[0]);
        *g = f(px[1]);
        *b = f(px[2]);
    }
}

/// Three planes → interleaved bytes with `f` per value, in blocks of [`BLOCK`] pixels.
#[inline(always)]
fn interleave_with(src: [&[f32]; 3], out: &mut [u8], f: impl Fn(f32) -> u8) {
    let mut os = out.chunks_exact_mut(3 * BLOCK);
    let mut rs = src[0].chunks_exact(BLOCK);
    let mut gs = src[1].chunks_exact(BLOCK);
    let mut bs = src[2].chunks_exact(BLOCK);
    for (((o, r), g), b) in (&mut os).zip(&mut rs).zip(&mut gs).zip(&mut bs) {
        let o: &mut [u8; 3 * BLOCK] = o.try_into().expect("block");
        let r: &[f32; BLOCK] = r.try_into().expect("block");
        let g: &[f32; BLOCK] = g.try_into().expect("block");
        let b: &[f32; BLOCK] = b.try_into().expect("block");
        for i in 0..BLOCK {
            o[3 * i] = f(r[i]);
            o[3 * i + 1] = f(g[i]);
            o[3 * i + 2] = f(b[i]);
        }
    }
    let tail = os.into_remainder().chunks_exact_mut(3);
    for (((o, &r), &g), &b) in tail
        .zip(rs.remainder())
        .zip(gs.remainder())
        .zip(bs.remainder())
    {
        o[0] = f(r);
        o[1] = f(g);
        o[2] = f(b);
    }
}

fn check_interleaved_in(rgb8: &[u8], dst: &[&mut [f32]; 3]) {
    assert!(
        rgb8.len().is_multiple_of(3),
        "interleaved RGB length must be a multiple of 3"
    );
    check_lengths(rgb8.len() / 3, dst);
}

fn check_interleaved_out(src: &[&[f32]; 3], out: &[u8]) {
    let n = src[0].len();
    assert!(
        src[1].len() == n && src[2].len() == n && out.len() == n * 3,
        "length mismatch"
    );
}

fn decode8_kernel(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    decode8_with(&DECODE_LUT, rgb8, dst);
}

/// The decode loop, compiled twice: for the baseline target and, chosen at run time when the CPU
/// has it, for AVX2 (`multiversion` does the detection; the code is the same safe loop). With
/// AVX2 the loop vectoriser assembles eight looked-up values per plane and stores them as one
/// vector instead of eight scalar stores: 1.27–1.35× the baseline loop on a Zen 4 core, in L3 and
/// in memory alike (the baseline loop alone is level with palette's interleaved one in L3 and
/// 0.87× it in memory, where three output streams cost more than one). Output is identical.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn decode8_with(lut: &[f32; 256], rgb8: &[u8], dst: [&mut [f32]; 3]) {
    let [r, g, b] = dst;
    // One pass, three plane streams; indexing a 256-entry table by a `u8` needs no bounds check.
    for (((px, r), g), b) in rgb8
        .chunks_exact(3)
        .zip(r.iter_mut())
        .zip(g.iter_mut())
        .zip(b.iter_mut())
    {
        *r = lut[usize::from(px[0])];
        *g = lut[usize::from(px[1])];
        *b = lut[usize::from(px[2])];
    }
}

fn unit8_kernel(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    const K: f32 = 1.0 / 255.0;
    deinterleave_with(rgb8, dst, |c| f32::from(c) * K);
}

/// Whether every value of the block has the first one's bits (a branch-free fold the compiler
/// vectorises).
#[inline(always)]
fn uniform(v: &[f32; BLOCK]) -> bool {
    let first = v[0].to_bits();
    v.iter().fold(0, |d, x| d | (x.to_bits() ^ first)) == 0
}

/// Clamps a block of linear values and computes their bucket indices: straight-line arithmetic
/// over fixed-size arrays, which the compiler vectorises (the table look-ups that follow cannot
/// be).
#[inline(always)]
fn encode_prepare(v: &[f32; BLOCK], x: &mut [f32; BLOCK], idx: &mut [u32; BLOCK]) {
    for i in 0..BLOCK {
        let c = if v[i] > 0.0 { v[i].min(1.0) } else { 0.0 };
        x[i] = c;
        idx[i] =
            (c.to_bits().saturating_sub(ENC_MIN_BITS) >> ENC_SHIFT).min(ENC_TABLE_LEN as u32 - 1);
    }
}

fn encode8_kernel(src: [&[f32]; 3], out: &mut [u8]) {
    encode8_with(&ENCODE, src, out);
}

/// The encode loop, with an AVX2 clone chosen at run time like [`decode8_with`]'s (identical
/// output: no fused or reordered arithmetic). The clone and the bounds-check-free index make it
/// 1.2× the previous loop on a Zen 4 core (1920 × 1080: 4.75 → 3.95 ms on one thread). Blocks of
/// one colour are encoded once: ~2 % slower on random pixels, 1.35× faster on an image whose
/// right half is flat background, as a render's is.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn encode8_with(t: &EncodeTables, src: [&[f32]; 3], out: &mut [u8]) {
    let mut os = out.chunks_exact_mut(3 * BLOCK);
    let mut rs = src[0].chunks_exact(BLOCK);
    let mut gs = src[1].chunks_exact(BLOCK);
    let mut bs = src[2].chunks_exact(BLOCK);
    let mut x = [[0f32; BLOCK]; 3];
    let mut idx = [[0u32; BLOCK]; 3];
    for (((o, r), g), b) in (&mut os).zip(&mut rs).zip(&mut gs).zip(&mut bs) {
        let o: &mut [u8; 3 * BLOCK] = o.try_into().expect("block");
        let planes: [&[f32; BLOCK]; 3] = [r, g, b].map(|p| p.try_into().expect("block"));
        // A block of one colour (a rendered background, a flat fill) is encoded once: the same
        // bits give the same code, so the bytes are those of the look-up path.
        if planes.iter().all(|p| uniform(p)) {
            let px = planes.map(|p| encode_with(t, p[0]));
            for o in o.chunks_exact_mut(3) {
                o.copy_from_slice(&px);
            }
            continue;
        }
        for (c, plane) in planes.into_iter().enumerate() {
            encode_prepare(plane, &mut x[c], &mut idx[c]);
        }
        for i in 0..BLOCK {
            for c in 0..3 {
                let k = idx[c][i] as usize & (ENC_TABLE_CAP - 1);
                o[3 * i + c] = t.base[k] + u8::from(x[c][i] >= t.next[k]);
            }
        }
    }
    let tail = os.into_remainder().chunks_exact_mut(3);
    for (((o, &r), &g), &b) in tail
        .zip(rs.remainder())
        .zip(gs.remainder())
        .zip(bs.remainder())
    {
        o[0] = encode_with(t, r);
        o[1] = encode_with(t, g);
        o[2] = encode_with(t, b);
    }
}

fn unit_to_u8_kernel(src: [&[f32]; 3], out: &mut [u8]) {
    interleave_with(src, out, unit_to_u8);
}

/// Interleaved 8-bit sRGB → three linear planes (table look-up). With the `rayon` feature (on by
/// default) images of at least [`PAR_MIN_PIXELS`](crate::PAR_MIN_PIXELS) pixels are converted on
/// rayon's current pool; the result is identical either way. See
/// [`srgb8_to_linear_planes_seq`] for the single-threaded version.
///
/// # Panics
/// If a plane's length is not `rgb8.len() / 3` or `rgb8.len()` is not a multiple of 3.
pub fn srgb8_to_linear_planes(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    check_interleaved_in(rgb8, &dst);
    bulk::bytes_to3(rgb8, dst, decode8_kernel);
}

/// [`srgb8_to_linear_planes`] on the calling thread only.
///
/// # Panics
/// As [`srgb8_to_linear_planes`].
pub fn srgb8_to_linear_planes_seq(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    check_interleaved_in(rgb8, &dst);
    decode8_kernel(rgb8, dst);
}

/// Interleaved 8-bit codes → three planes of encoded values `code / 255` (no transfer function;
/// the input of HSV and CMY, which work on encoded RGB). Parallel for large images as
/// [`srgb8_to_linear_planes`].
///
/// # Panics
/// As [`srgb8_to_linear_planes`].
pub fn srgb8_to_unit_planes(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    check_interleaved_in(rgb8, &dst);
    bulk::bytes_to3(rgb8, dst, unit8_kernel);
}

/// [`srgb8_to_unit_planes`] on the calling thread only.
///
/// # Panics
/// As [`srgb8_to_linear_planes`].
pub fn srgb8_to_unit_planes_seq(rgb8: &[u8], dst: [&mut [f32]; 3]) {
    check_interleaved_in(rgb8, &dst);
    unit8_kernel(rgb8, dst);
}

/// Three linear planes → interleaved exact 8-bit sRGB (see [`linear_to_srgb8`]). Parallel for
/// large images as [`srgb8_to_linear_planes`] (identical output).
///
/// # Panics
/// If `out.len() != 3 · n` or the planes differ in length.
pub fn linear_planes_to_srgb8(src: [&[f32]; 3], out: &mut [u8]) {
    check_interleaved_out(&src, out);
    bulk::to_bytes3(src, out, encode8_kernel);
}

/// [`linear_planes_to_srgb8`] on the calling thread only.
///
/// # Panics
/// As [`linear_planes_to_srgb8`].
pub fn linear_planes_to_srgb8_seq(src: [&[f32]; 3], out: &mut [u8]) {
    check_interleaved_out(&src, out);
    encode8_kernel(src, out);
}

/// Three planes of encoded values in [0, 1] → interleaved 8-bit codes by rounding. Parallel for
/// large images as [`srgb8_to_linear_planes`].
///
/// # Panics
/// As [`linear_planes_to_srgb8`].
pub fn unit_planes_to_srgb8(src: [&[f32]; 3], out: &mut [u8]) {
    check_interleaved_out(&src, out);
    bulk::to_bytes3(src, out, unit_to_u8_kernel);
}

/// [`unit_planes_to_srgb8`] on the calling thread only.
///
/// # Panics
/// As [`linear_planes_to_srgb8`].
pub fn unit_planes_to_srgb8_seq(src: [&[f32]; 3], out: &mut [u8]) {
    check_interleaved_out(&src, out);
    unit_to_u8_kernel(src, out);
}

fn encode_plane_kernel(plane: &mut [f32]) {
    for v in plane {
        *v = srgb_encode(*v);
    }
}

fn decode_plane_kernel(plane: &mut [f32]) {
    for v in plane {
        *v = srgb_decode(*v);
    }
}

/// Applies the sRGB transfer function (encode) to a plane in place (parallel for large planes,
/// identical output).
pub fn srgb_encode_plane(plane: &mut [f32]) {
    bulk::in_place(plane, encode_plane_kernel);
}

/// [`srgb_encode_plane`] on the calling thread only.
pub fn srgb_encode_plane_seq(plane: &mut [f32]) {
    encode_plane_kernel(plane);
}

/// Applies the inverse sRGB transfer function (decode) to a plane in place (parallel for large
/// planes, identical output).
pub fn srgb_decode_plane(plane: &mut [f32]) {
    bulk::in_place(plane, decode_plane_kernel);
}

/// [`srgb_decode_plane`] on the calling thread only.
pub fn srgb_decode_plane_seq(plane: &mut [f32]) {
    decode_plane_kernel(plane);
}

fn mat3_kernel(c: &[f32; 9], src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    let n = src[0].len();
    let (s0, s1, s2) = (&src[0][..n], &src[1][..n], &src[2][..n]);
    let [d0, d1, d2] = dst;
    let (d0, d1, d2) = (&mut d0[..n], &mut d1[..n], &mut d2[..n]);
    for i in 0..n {
        let (x, y, z) = (s0[i], s1[i], s2[i]);
        d0[i] = c[0] * x + c[3] * y + c[6] * z;
        d1[i] = c[1] * x + c[4] * y + c[7] * z;
        d2[i] = c[2] * x + c[5] * y + c[8] * z;
    }
}

fn check_planes(src: &[&[f32]; 3], dst: &[&mut [f32]; 3]) {
    let n = src[0].len();
    assert!(src[1].len() == n && src[2].len() == n, "length mismatch");
    check_lengths(n, dst);
}

/// `dst = m · src` per pixel over three planes (e.g. linear RGB → XYZ with [`SRGB_TO_XYZ`]);
/// parallel for large images as [`srgb8_to_linear_planes`] (identical output).
///
/// # Panics
/// If the six planes differ in length.
pub fn mat3_planes(m: &Mat3, src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    check_planes(&src, &dst);
    let c = m.to_cols_array();
    bulk::map3(src, dst, |s, d| mat3_kernel(&c, s, d));
}

/// [`mat3_planes`] on the calling thread only.
///
/// # Panics
/// If the six planes differ in length.
pub fn mat3_planes_seq(m: &Mat3, src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    check_planes(&src, &dst);
    mat3_kernel(&m.to_cols_array(), src, dst);
}

/// Linear sRGB planes → XYZ planes (Y = 1 for white); parallel for large images.
///
/// # Panics
/// If the planes differ in length.
pub fn linear_srgb_to_xyz_planes(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    mat3_planes(&SRGB_TO_XYZ, src, dst);
}

/// [`linear_srgb_to_xyz_planes`] on the calling thread only.
///
/// # Panics
/// If the planes differ in length.
pub fn linear_srgb_to_xyz_planes_seq(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    mat3_planes_seq(&SRGB_TO_XYZ, src, dst);
}

/// XYZ planes → linear sRGB planes; parallel for large images.
///
/// # Panics
/// If the planes differ in length.
pub fn xyz_to_linear_srgb_planes(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    mat3_planes(&XYZ_TO_SRGB, src, dst);
}

/// [`xyz_to_linear_srgb_planes`] on the calling thread only.
///
/// # Panics
/// If the planes differ in length.
pub fn xyz_to_linear_srgb_planes_seq(src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    mat3_planes_seq(&XYZ_TO_SRGB, src, dst);
}
