//! Halftoning: turning continuous tone into dots of ink, as a pass over an [`Image`] (linear RGB)
//! or over a single coverage plane.
//!
//! # Methods
//! - [`Method::Am`]: amplitude-modulated clustered dots (dot *size* varies) on a rotated screen of
//!   a given cell size (or lines per inch at a dpi: `cell = dpi / lpi`), see [`am`].
//! - [`Method::Bayer`]: ordered dither with Bayer's dispersed-dot matrix of side `2^order`.
//! - [`Method::ErrorDiffusion`]: Floyd–Steinberg, Jarvis–Judice–Ninke or Stucki, serpentine.
//! - [`Method::BlueNoise`]: ordered dither with a 64 × 64 void-and-cluster array.
//!
//! The last three are frequency-modulated (dot *spacing* varies).
//!
//! # Planes
//! A *coverage* plane holds ink amounts in [0, 1] (0 = paper, 1 = solid ink); a *dot* plane holds
//! the halftone, 1.0 where a dot of ink is printed and 0.0 elsewhere.
//!
//! # In which space
//! Ink coverage is made to follow *perceived* tone: the image's linear RGB is sRGB-encoded first
//! and coverage is `1 − encoded` (grey: `1 − srgb_encode(Y)`, `Y` the Rec. 709 luminance of the
//! linear colour; CMY(K): prism-color's separations of the encoded colour). So a linear 18 % grey
//! (sRGB ≈ 0.46) gets ≈ 54 % ink, and a 50 % encoded grey looks half covered. Every "mean tone
//! is preserved" statement is about this encoded space: the mean of a dot plane equals the mean
//! coverage. The composite returned for viewing is linear RGB whose values are 0 or 1 per channel
//! (white paper multiplied by each ink printed there), so the sRGB encode leaves it unchanged.
//!
//! # Inks
//! [`Inks::Grey`] screens one black ink at the configured angle (45° by default). [`Inks::Cmy`]
//! and [`Inks::Cmyk`] separate with black generation and under-colour removal
//! ([`prism_color::CmykConfig`]) and screen each ink at its own angle: C 15°, M 75°, Y 0°,
//! K 45° by default, i.e. `K = angle` and C, M, Y at −30°, +30°, −45° from it. Ordered and
//! blue-noise screens shift their threshold array by a different phase per ink, so inks do not
//! print on top of one another.

pub mod am;
pub mod blue_noise;
pub mod diffusion;
pub mod ordered;
pub mod quality;

use glam::Vec3;
use prism_color::CmykConfig;
use prism_core::{FrameSize, Image};
use rayon::prelude::*;

pub use am::Spot;
pub use diffusion::Kernel;

/// A halftoning method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Clustered-dot amplitude modulation.
    Am {
        /// Cell size in pixels (the screen period; ≥ 1). For `lpi` lines per inch at `dpi`, use
        /// [`cell_from_lpi`].
        cell: f32,
        /// Dot shape.
        spot: Spot,
    },
    /// Bayer ordered dither with a `2^order × 2^order` matrix.
    Bayer {
        /// log₂ of the matrix side (0..=12).
        order: u32,
    },
    /// Error diffusion.
    ErrorDiffusion {
        /// The kernel.
        kernel: Kernel,
        /// Alternate the scan direction per row.
        serpentine: bool,
    },
    /// Ordered dither with the cached 64 × 64 void-and-cluster blue-noise array.
    BlueNoise,
}

impl Default for Method {
    fn default() -> Self {
        Method::Am {
            cell: 8.0,
            spot: Spot::Euclidean,
        }
    }
}

/// The AM cell size in pixels for a screen of `lpi` lines per inch printed at `dpi` dots per inch.
#[must_use]
pub fn cell_from_lpi(lpi: f32, dpi: f32) -> f32 {
    if lpi > 0.0 && dpi > 0.0 {
        (dpi / lpi).max(1.0)
    } else {
        8.0
    }
}

/// Which inks print.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Inks {
    /// One black ink from luminance.
    #[default]
    Grey,
    /// Cyan, magenta, yellow.
    Cmy,
    /// Cyan, magenta, yellow and black.
    Cmyk,
}

/// A printing ink.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ink {
    /// Cyan: absorbs red.
    Cyan,
    /// Magenta: absorbs green.
    Magenta,
    /// Yellow: absorbs blue.
    Yellow,
    /// Black: absorbs everything.
    Black,
}

impl Ink {
    /// The colour white paper takes under a solid layer of this ink (linear RGB).
    #[must_use]
    pub fn color(self) -> Vec3 {
        match self {
            Ink::Cyan => Vec3::new(0.0, 1.0, 1.0),
            Ink::Magenta => Vec3::new(1.0, 0.0, 1.0),
            Ink::Yellow => Vec3::new(1.0, 1.0, 0.0),
            Ink::Black => Vec3::ZERO,
        }
    }

    /// Lower-case name (`cyan`, …), e.g. for separation file names.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Ink::Cyan => "cyan",
            Ink::Magenta => "magenta",
            Ink::Yellow => "yellow",
            Ink::Black => "black",
        }
    }

    /// The screen angle for this ink when black is at `k_angle` degrees (C −30°, M +30°, Y −45°).
    #[must_use]
    pub fn angle(self, k_angle: f32) -> f32 {
        match self {
            Ink::Cyan => k_angle - 30.0,
            Ink::Magenta => k_angle + 30.0,
            Ink::Yellow => k_angle - 45.0,
            Ink::Black => k_angle,
        }
    }

    /// Phase shift of ordered/blue-noise threshold arrays for this ink.
    fn phase(self) -> (usize, usize) {
        match self {
            Ink::Black => (0, 0),
            Ink::Cyan => (17, 41),
            Ink::Magenta => (37, 11),
            Ink::Yellow => (53, 29),
        }
    }
}

/// Options for [`halftone`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalftoneConfig {
    /// The method.
    pub method: Method,
    /// Which inks print.
    pub inks: Inks,
    /// Screen angle in degrees of the black (or only) ink; other inks keep their offsets.
    pub angle: f32,
    /// Black generation and under-colour removal for [`Inks::Cmyk`].
    pub cmyk: CmykConfig,
    /// Screen planes with rayon (bit-identical either way).
    pub parallel: bool,
}

impl Default for HalftoneConfig {
    fn default() -> Self {
        HalftoneConfig {
            method: Method::default(),
            inks: Inks::Grey,
            angle: 45.0,
            cmyk: CmykConfig::default(),
            parallel: true,
        }
    }
}

/// One ink's plane: its continuous coverage and its halftone dots.
#[derive(Clone, Debug, PartialEq)]
pub struct Separation {
    /// The ink.
    pub ink: Ink,
    /// Continuous coverage in [0, 1] (the separation before screening).
    pub coverage: Vec<f32>,
    /// The halftone: 1.0 where a dot prints.
    pub dots: Vec<f32>,
}

impl Separation {
    /// The separation printed alone on white paper (linear RGB, 0 or 1 per channel).
    #[must_use]
    pub fn to_image(&self, size: FrameSize) -> Image {
        composite(size, std::slice::from_ref(self))
    }
}

/// The result of [`halftone`].
#[derive(Clone, Debug, PartialEq)]
pub struct Halftoned {
    /// All inks composited on white paper for viewing (linear RGB).
    pub image: Image,
    /// Each ink's plane.
    pub separations: Vec<Separation>,
}

/// Rec. 709 luminance of a linear RGB colour.
#[inline]
#[must_use]
pub fn luminance(rgb: Vec3) -> f32 {
    rgb.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// The continuous ink coverage planes of `image` for `inks` (see the module docs for the space).
/// Parallel over chunks of pixels with rayon (identical for any thread count); see
/// [`separate_with`] to choose.
#[must_use]
pub fn separate(image: &Image, inks: Inks, cmyk: &CmykConfig) -> Vec<(Ink, Vec<f32>)> {
    separate_with(image, inks, cmyk, true)
}

/// Pixels per parallel work item of the separation and the composite.
const CHUNK: usize = 1 << 14;

/// One chunk of an output plane with the same chunk of the image's three planes.
type InChunk<'a> = (((&'a mut [f32], &'a [f32]), &'a [f32]), &'a [f32]);
/// One numbered chunk of an image's three planes.
type OutChunk<'a> = (usize, ((&'a mut [f32], &'a mut [f32]), &'a mut [f32]));

/// `out[i] = f(r[i], g[i], b[i])` over chunks, in parallel when asked.
fn map_pixels(
    image: &Image,
    parallel: bool,
    f: impl Fn(f32, f32, f32) -> f32 + Sync + Send,
) -> Vec<f32> {
    let mut out = vec![0f32; image.size().pixels()];
    let kernel = |(((o, r), g), b): InChunk<'_>| {
        for (((o, &r), &g), &b) in o.iter_mut().zip(r).zip(g).zip(b) {
            *o = f(r, g, b);
        }
    };
    if parallel {
        out.par_chunks_mut(CHUNK)
            .zip(image.r.par_chunks(CHUNK))
            .zip(image.g.par_chunks(CHUNK))
            .zip(image.b.par_chunks(CHUNK))
            .for_each(kernel);
    } else {
        out.chunks_mut(CHUNK)
            .zip(image.r.chunks(CHUNK))
            .zip(image.g.chunks(CHUNK))
            .zip(image.b.chunks(CHUNK))
            .for_each(kernel);
    }
    out
}

/// [`separate`], in parallel (with rayon, over chunks of pixels) when `parallel`; the planes
/// are identical either way.
#[must_use]
pub fn separate_with(
    image: &Image,
    inks: Inks,
    cmyk: &CmykConfig,
    parallel: bool,
) -> Vec<(Ink, Vec<f32>)> {
    let n = image.size().pixels();
    let enc = |v: f32| prism_color::rgb::srgb_encode(v.clamp(0.0, 1.0));
    match inks {
        Inks::Grey => {
            let k = map_pixels(image, parallel, |r, g, b| {
                1.0 - enc(luminance(Vec3::new(r, g, b)))
            });
            vec![(Ink::Black, k)]
        }
        Inks::Cmy => vec![
            (
                Ink::Cyan,
                map_pixels(image, parallel, |r, _, _| 1.0 - enc(r)),
            ),
            (
                Ink::Magenta,
                map_pixels(image, parallel, |_, g, _| 1.0 - enc(g)),
            ),
            (
                Ink::Yellow,
                map_pixels(image, parallel, |_, _, b| 1.0 - enc(b)),
            ),
        ],
        Inks::Cmyk => {
            let planes = [
                map_pixels(image, parallel, |r, _, _| enc(r)),
                map_pixels(image, parallel, |_, g, _| enc(g)),
                map_pixels(image, parallel, |_, _, b| enc(b)),
            ];
            let (mut c, mut m, mut y, mut k) =
                (vec![0f32; n], vec![0f32; n], vec![0f32; n], vec![0f32; n]);
            let src = [&planes[0][..], &planes[1][..], &planes[2][..]];
            let dst = [&mut c[..], &mut m[..], &mut y[..], &mut k[..]];
            if parallel {
                prism_color::rgb_to_cmyk_planes(src, dst, cmyk);
            } else {
                prism_color::cmyk::rgb_to_cmyk_planes_seq(src, dst, cmyk);
            }
            vec![
                (Ink::Cyan, c),
                (Ink::Magenta, m),
                (Ink::Yellow, y),
                (Ink::Black, k),
            ]
        }
    }
}

/// Screens one coverage plane into a dot plane with `method` (`angle_deg` is used by AM screens,
/// `phase` shifts ordered and blue-noise arrays).
///
/// # Panics
/// If the planes are not `width · height` long.
#[allow(clippy::too_many_arguments)]
pub fn screen_plane_into(
    coverage: &[f32],
    width: usize,
    height: usize,
    method: &Method,
    angle_deg: f32,
    phase: (usize, usize),
    parallel: bool,
    dst: &mut [f32],
) {
    assert!(
        width.checked_mul(height) == Some(coverage.len()) && dst.len() == coverage.len(),
        "plane lengths differ"
    );
    match *method {
        Method::Am { cell, spot } => {
            am::screen_into(coverage, width, cell, angle_deg, spot, parallel, dst)
        }
        Method::Bayer { order } => {
            let order = order.min(12);
            let m = ordered::thresholds(&ordered::bayer_matrix(order));
            ordered::dither_into(coverage, width, &m, 1 << order, phase, parallel, dst);
        }
        Method::ErrorDiffusion { kernel, serpentine } => {
            diffusion::diffuse_into(coverage, width, height, kernel, serpentine, dst)
        }
        Method::BlueNoise => ordered::dither_into(
            coverage,
            width,
            blue_noise::thresholds_64(),
            blue_noise::SIDE,
            phase,
            parallel,
            dst,
        ),
    }
}

/// [`screen_plane_into`] into a new plane.
#[must_use]
pub fn screen_plane(
    coverage: &[f32],
    width: usize,
    height: usize,
    method: &Method,
    angle_deg: f32,
    parallel: bool,
) -> Vec<f32> {
    let mut dst = vec![0f32; coverage.len()];
    screen_plane_into(
        coverage,
        width,
        height,
        method,
        angle_deg,
        (0, 0),
        parallel,
        &mut dst,
    );
    dst
}

/// Prints separations on white paper: each pixel starts white and is multiplied by the colour of
/// every ink whose dot prints there (linear RGB). Parallel over chunks of pixels with rayon; see
/// [`composite_with`].
///
/// # Panics
/// If a separation's dot plane is not `size.pixels()` long.
#[must_use]
pub fn composite(size: FrameSize, separations: &[Separation]) -> Image {
    composite_with(size, separations, true)
}

/// [`composite`], in parallel when `parallel` (identical either way: each pixel multiplies the
/// inks in the order of `separations`).
///
/// # Panics
/// If a separation's dot plane is not `size.pixels()` long.
#[must_use]
pub fn composite_with(size: FrameSize, separations: &[Separation], parallel: bool) -> Image {
    for s in separations {
        assert_eq!(s.dots.len(), size.pixels(), "separation size");
    }
    let inks: Vec<(Vec3, &[f32])> = separations
        .iter()
        .map(|s| (s.ink.color(), &s.dots[..]))
        .collect();
    let mut image = Image::new(size, Vec3::ONE);
    let kernel = |(k, ((r, g), b)): OutChunk<'_>| {
        let start = k * CHUNK;
        for (ink, dots) in &inks {
            let dots = &dots[start..start + r.len()];
            for (i, &d) in dots.iter().enumerate() {
                if d > 0.5 {
                    r[i] *= ink.x;
                    g[i] *= ink.y;
                    b[i] *= ink.z;
                }
            }
        }
    };
    let Image { r, g, b, .. } = &mut image;
    if parallel {
        r.par_chunks_mut(CHUNK)
            .zip(g.par_chunks_mut(CHUNK))
            .zip(b.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(kernel);
    } else {
        r.chunks_mut(CHUNK)
            .zip(g.chunks_mut(CHUNK))
            .zip(b.chunks_mut(CHUNK))
            .enumerate()
            .for_each(kernel);
    }
    image
}

/// Halftones an image: separation, screening of each ink (inks in parallel when
/// `config.parallel`), and the composite on white; the separation and the composite run over
/// chunks of pixels in parallel too when `config.parallel` (the result is identical either way).
#[must_use]
pub fn halftone(image: &Image, config: &HalftoneConfig) -> Halftoned {
    let size = image.size();
    let (w, h) = (size.width() as usize, size.height() as usize);
    let planes = separate_with(image, config.inks, &config.cmyk, config.parallel);
    let screen = |(ink, coverage): (Ink, Vec<f32>)| {
        let mut dots = vec![0f32; coverage.len()];
        screen_plane_into(
            &coverage,
            w,
            h,
            &config.method,
            ink.angle(config.angle),
            ink.phase(),
            config.parallel,
            &mut dots,
        );
        Separation {
            ink,
            coverage,
            dots,
        }
    };
    let separations: Vec<Separation> = if config.parallel {
        planes.into_par_iter().map(screen).collect()
    } else {
        planes.into_iter().map(screen).collect()
    };
    Halftoned {
        image: composite_with(size, &separations, config.parallel),
        separations,
    }
}

/// Runs `row` over the rows `(y, (coverage_row, dst_row))` of a `width`-wide plane, on rayon when
/// `parallel` (each row is independent, so the result is the same either way).
fn for_each_row<F>(coverage: &[f32], dst: &mut [f32], width: usize, parallel: bool, row: F)
where
    F: Fn((usize, (&[f32], &mut [f32]))) + Sync + Send,
{
    if parallel {
        coverage
            .par_chunks(width)
            .zip(dst.par_chunks_mut(width))
            .enumerate()
            .for_each(row);
    } else {
        coverage
            .chunks(width)
            .zip(dst.chunks_mut(width))
            .enumerate()
            .for_each(row);
    }
}
