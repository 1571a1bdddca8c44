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
#[must_use]
pub fn separate(image: &Image, inks: Inks, cmyk: &CmykConfig) -> Vec<(Ink, Vec<f32>)> {
    let n = image.size().pixels();
    let enc = |v: f32| prism_color::rgb::srgb_encode(v.clamp(0.0, 1.0));
    match inks {
        Inks::Grey => {
            let k = (0..n).map(|i| 1.0 - enc(luminance(image.get(i)))).collect();
            vec![(Ink::Black, k)]
        }
        Inks::Cmy => [
            (Ink::Cyan, &image.r),
            (Ink::Magenta, &image.g),
            (Ink::Yellow, &image.b),
        ]
        .into_iter()
        .map(|(ink, p)| (ink, p.iter().map(|&v| 1.0 - enc(v)).collect()))
        .collect(),
        Inks::Cmyk => {
            let planes: Vec<Vec<f32>> = [&image.r, &image.g, &image.b]
                .iter()
                .map(|p| p.iter().map(|&v| enc(v)).collect())
                .collect();
            let (mut c, mut m, mut y, mut k) =
                (vec![0f32; n], vec![0f32; n], vec![0f32; n], vec![0f32; n]);
            prism_color::rgb_to_cmyk_planes(
                [&planes[0], &planes[1], &planes[2]],
                [&mut c, &mut m, &mut y, &mut k],
                cmyk,
            );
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
        coverage.len() == width * height && dst.len() == coverage.len(),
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
/// every ink whose dot prints there (linear RGB).
///
/// # Panics
/// If a separation's dot plane is not `size.pixels()` long.
#[must_use]
pub fn composite(size: FrameSize, separations: &[Separation]) -> Image {
    let mut image = Image::new(size, Vec3::ONE);
    for s in separations {
        assert_eq!(s.dots.len(), size.pixels(), "separation size");
        let c = s.ink.color();
        for (i, &d) in s.dots.iter().enumerate() {
            if d > 0.5 {
                image.set(i, image.get(i) * c);
            }
        }
    }
    image
}

/// Halftones an image: separation, screening of each ink (inks in parallel when
/// `config.parallel`), and the composite on white.
#[must_use]
pub fn halftone(image: &Image, config: &HalftoneConfig) -> Halftoned {
    let size = image.size();
    let (w, h) = (size.width() as usize, size.height() as usize);
    let planes = separate(image, config.inks, &config.cmyk);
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
        image: composite(size, &separations),
        separations,
    }
}
