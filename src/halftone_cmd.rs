//! `prism halftone IN.png -o OUT.png …`: halftones a PNG, and the `--halftone` options that
//! `prism render` flattens in to halftone a rendered frame.
//!
//! The PNG's 8-bit sRGB is decoded to linear RGB, halftoned by [`prism_shade::halftone`] (which
//! works on the sRGB-encoded tone, so coverage follows perceived lightness), and the composite of
//! the inks on white is written back. `--separations DIR` also writes each ink alone on white as
//! `DIR/<ink>.png` (`black.png` for one ink; `cyan.png`, `magenta.png`, `yellow.png`, `black.png`
//! with `--cmyk`).

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use prism_core::{FrameSize, Image};
use prism_shade::halftone::{self, HalftoneConfig, Inks, Kernel, Method, Spot, quality};

/// A halftoning method on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MethodArg {
    /// Clustered-dot AM screen, Euclidean dot (dot size varies).
    #[default]
    Am,
    /// Clustered-dot AM screen, round dot.
    AmRound,
    /// Bayer ordered dither (`--cell` = matrix side, a power of two).
    Bayer,
    /// Floyd–Steinberg error diffusion, serpentine.
    #[value(name = "floyd-steinberg", alias = "floyd")]
    Floyd,
    /// Jarvis–Judice–Ninke error diffusion, serpentine.
    Jjn,
    /// Stucki error diffusion, serpentine.
    Stucki,
    /// 64 × 64 void-and-cluster blue-noise threshold array.
    BlueNoise,
}

/// Screen parameters shared by `prism halftone` and `prism render --halftone`.
#[derive(clap::Args, Clone, Debug, PartialEq, Default)]
pub struct ScreenOptions {
    /// Separate into cyan, magenta, yellow and black inks (default: one black ink).
    #[arg(long)]
    pub cmyk: bool,
    /// AM cell size in pixels (default 8), or the Bayer matrix side (a power of two, default 8).
    #[arg(long, value_name = "N")]
    pub cell: Option<f32>,
    /// Screen angle of the black (or only) ink in degrees; C, M, Y keep −30°, +30°, −45° from it.
    #[arg(long, value_name = "DEG", default_value_t = 45.0)]
    pub angle: f32,
    /// AM screen ruling in lines per inch (overrides `--cell`: cell = dpi / lpi).
    #[arg(long, value_name = "LPI")]
    pub lpi: Option<f32>,
    /// Output resolution in dots (pixels) per inch for `--lpi`.
    #[arg(long, value_name = "DPI", default_value_t = 300.0)]
    pub dpi: f32,
}

/// The halftone options of `prism render`: a method (off when absent) and its screen.
#[derive(clap::Args, Clone, Debug, PartialEq, Default)]
pub struct HalftoneOptions {
    /// Halftone the image with this method (off when absent).
    #[arg(long = "halftone", value_enum, value_name = "METHOD")]
    pub method: Option<MethodArg>,
    /// The screen.
    #[command(flatten)]
    pub screen: ScreenOptions,
}

impl HalftoneOptions {
    /// The library configuration, or `None` when no method was asked for.
    ///
    /// # Errors
    /// A non-finite or non-positive cell, lpi or dpi, or a Bayer side that is not a power of two.
    pub fn config(&self) -> anyhow::Result<Option<HalftoneConfig>> {
        let Some(method) = self.method else {
            return Ok(None);
        };
        let screen = &self.screen;
        if !screen.angle.is_finite() {
            return Err(anyhow!("--angle must be a finite number of degrees"));
        }
        let mut cell = screen.cell.unwrap_or(8.0);
        if let Some(lpi) = screen.lpi {
            if !(lpi > 0.0 && lpi.is_finite() && screen.dpi > 0.0 && screen.dpi.is_finite()) {
                return Err(anyhow!("--lpi and --dpi must be positive"));
            }
            cell = halftone::cell_from_lpi(lpi, screen.dpi);
        }
        if !(cell.is_finite() && (1.0..=4096.0).contains(&cell)) {
            return Err(anyhow!(
                "--cell must be between 1 and 4096 pixels, got {cell}"
            ));
        }
        let ed = |kernel| Method::ErrorDiffusion {
            kernel,
            serpentine: true,
        };
        let method = match method {
            MethodArg::Am => Method::Am {
                cell,
                spot: Spot::Euclidean,
            },
            MethodArg::AmRound => Method::Am {
                cell,
                spot: Spot::Round,
            },
            MethodArg::Bayer => {
                let side = cell as u32;
                if cell.fract() != 0.0 || !side.is_power_of_two() || side > 4096 {
                    return Err(anyhow!(
                        "--cell for bayer must be a power of two up to 4096, got {cell}"
                    ));
                }
                Method::Bayer {
                    order: side.trailing_zeros(),
                }
            }
            MethodArg::Floyd => ed(Kernel::FloydSteinberg),
            MethodArg::Jjn => ed(Kernel::JarvisJudiceNinke),
            MethodArg::Stucki => ed(Kernel::Stucki),
            MethodArg::BlueNoise => Method::BlueNoise,
        };
        let inks = if screen.cmyk { Inks::Cmyk } else { Inks::Grey };
        Ok(Some(HalftoneConfig {
            method,
            inks,
            angle: screen.angle,
            ..HalftoneConfig::default()
        }))
    }
}

/// Halftones `image` as `options` ask (a copy when no method is given): the composite of the inks
/// on white, linear RGB.
///
/// # Errors
/// Invalid options (see [`HalftoneOptions::config`]).
pub fn apply(options: &HalftoneOptions, image: &Image) -> anyhow::Result<Image> {
    Ok(match options.config()? {
        Some(config) => halftone::halftone(image, &config).image,
        None => image.clone(),
    })
}

/// Arguments of `prism halftone`.
#[derive(clap::Args, Clone, Debug)]
pub struct HalftoneArgs {
    /// The input PNG (8-bit sRGB).
    pub input: PathBuf,
    /// The output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The method.
    #[arg(long, value_enum, default_value_t = MethodArg::Am)]
    pub method: MethodArg,
    /// The screen.
    #[command(flatten)]
    pub screen: ScreenOptions,
    /// Also write each ink on white as `DIR/<ink>.png`.
    #[arg(long, value_name = "DIR")]
    pub separations: Option<PathBuf>,
    /// Print the filtered PSNR (dB) of each separation after a Gaussian low-pass of this σ (pixels).
    #[arg(long, value_name = "SIGMA")]
    pub psnr_sigma: Option<f32>,
}

impl HalftoneArgs {
    /// The screen options these arguments ask for.
    #[must_use]
    pub fn options(&self) -> HalftoneOptions {
        HalftoneOptions {
            method: Some(self.method),
            screen: self.screen.clone(),
        }
    }
}

fn write_png(path: &Path, image: &Image) -> anyhow::Result<()> {
    let mut rgb8 = vec![0u8; image.size().pixels() * 3];
    prism_color::rgb::linear_planes_to_srgb8([&image.r, &image.g, &image.b], &mut rgb8);
    prism_io::png::write_rgb8(path, image.width(), image.height(), &rgb8)
        .map_err(|e| anyhow!("writing {}: {e}", path.display()))
}

/// Runs `prism halftone`.
///
/// # Errors
/// Unreadable input, invalid options, unwritable output.
pub fn halftone(args: &HalftoneArgs) -> anyhow::Result<()> {
    let config = args.options().config()?.context("no halftone method")?;
    let (w, h, rgb8) = prism_io::png::read_rgb8(&args.input)
        .map_err(|e| anyhow!("reading {}: {e}", args.input.display()))?;
    let size = FrameSize::new(w, h).map_err(|e| anyhow!("{}: {e}", args.input.display()))?;
    let mut image = Image::new(size, glam::Vec3::ZERO);
    prism_color::rgb::srgb8_to_linear_planes(&rgb8, [&mut image.r, &mut image.g, &mut image.b]);
    let out = halftone::halftone(&image, &config);
    write_png(&args.output, &out.image)?;
    if let Some(dir) = &args.separations {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for s in &out.separations {
            write_png(
                &dir.join(format!("{}.png", s.ink.name())),
                &s.to_image(size),
            )?;
        }
    }
    if let Some(sigma) = args.psnr_sigma {
        let (wu, hu) = (w as usize, h as usize);
        for s in &out.separations {
            let db = quality::filtered_psnr(&s.coverage, &s.dots, wu, hu, sigma);
            println!("{}: filtered PSNR {db:.2} dB (σ = {sigma})", s.ink.name());
        }
    }
    Ok(())
}
