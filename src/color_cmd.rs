//! The colour subcommands of `prism`: `color`, `chromaticity`, `hsv` and `cmy`.
//!
//! Each has a clap `Args` struct and a handler returning `anyhow::Result<()>`; `main.rs` wires
//! them into its subcommand enum. All the colour science lives in `prism-color`; this module
//! parses arguments, reads and writes PNGs through `prism-io`, and prints.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use prism_color::parse::{ColorForm, parse_color};
use prism_color::raster::{self, DiagramConfig, Rgb8Image};
use prism_color::rgb::{RgbSpace, linear_srgb_to_xyz, srgb8_to_linear};
use prism_color::{DISPLAY_P3, REC2020, SRGB, xyz};

/// Show one colour in every form: sRGB, linear, XYZ, xyY, HSV, CMY, CMYK, dominant wavelength.
///
/// Examples: `prism color '#ff8000'`, `prism color nm:580 --to xyz,xyy`,
/// `prism color k:6500 --json`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
VALUE forms:
  #rrggbb, #rgb      8-bit sRGB in hex (quote it in a shell: '#ff8000')
  srgb:R,G,B         sRGB codes 0-255
  linear:R,G,B       linear sRGB (1 = white)
  hsv:H,S,V          H in degrees, S and V in 0-1 (of sRGB)
  xyz:X,Y,Z          CIE XYZ, Y = 1 for white
  xyy:x,y,Y          chromaticity x, y and luminance Y
  cmy:C,M,Y          0-1 each
  cmyk:C,M,Y,K       0-1 each (full under-colour removal)
  nm:580             the spectral colour at 580 nm (360-830)
  k:6500             a blackbody at 6500 K, scaled to Y = 1

Output forms (--to): srgb8, srgb, linear, xyz, xyy, hsv, cmy, cmyk, dominant.
HSV, CMY and CMYK are of the sRGB colour clipped to the gamut; srgb and linear are unclipped.
dominant is [wavelength nm, excitation purity, 1 if the wavelength is complementary (a purple)]
against D65; it is empty for white and black.")]
pub struct ColorArgs {
    /// The colour, e.g. '#ff8000', srgb:255,128,0, hsv:30,1,1, xyz:0.5,0.4,0.1, nm:580, k:6500.
    #[arg(value_name = "VALUE", allow_hyphen_values = true)]
    pub value: String,
    /// Comma-separated output forms (default: all).
    #[arg(long, value_name = "FORMS", value_delimiter = ',')]
    pub to: Vec<String>,
    /// Print one JSON object keyed by form name, each an array of numbers.
    #[arg(long)]
    pub json: bool,
}

/// Draw the CIE 1931 xy chromaticity diagram as a PNG: the spectral locus filled with its colours,
/// wavelength and axis labels, gamut triangles, the D65 white point, and optionally the
/// chromaticities of every pixel of an image.
///
/// Example: `prism chromaticity -o cie.png --gamut srgb,display-p3,rec2020 --points photo.png`.
#[derive(Debug, Clone, clap::Args)]
pub struct ChromaticityArgs {
    /// Where to write the PNG.
    #[arg(short, long, value_name = "PNG")]
    pub output: PathBuf,
    /// Gamut triangles to draw, comma-separated: srgb, display-p3, rec2020 (or "none").
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "srgb"
    )]
    pub gamut: Vec<String>,
    /// An 8-bit sRGB PNG whose pixels are plotted as dots at their chromaticities (black pixels
    /// have none and are skipped).
    #[arg(long, value_name = "IMAGE.png")]
    pub points: Option<PathBuf>,
    /// Width and height of the square picture in pixels (64 to 8192).
    #[arg(long, value_name = "N", default_value_t = 800)]
    pub size: u32,
}

/// Draw the HSV hexcone as a PNG: the hue wheel at V = 1 beside a vertical section from black
/// (V = 0, bottom) to white (V = 1, top). The picture is 2·size × size.
///
/// Example: `prism hsv -o hsv.png --size 400`.
#[derive(Debug, Clone, clap::Args)]
pub struct HsvArgs {
    /// Where to write the PNG.
    #[arg(short, long, value_name = "PNG")]
    pub output: PathBuf,
    /// Height of the picture in pixels (64 to 8192); the width is twice that.
    #[arg(long, value_name = "N", default_value_t = 400)]
    pub size: u32,
}

/// Draw subtractive CMY (cyan, magenta, yellow dyes overlapping on white) beside additive RGB
/// (red, green, blue lights overlapping on black) as a PNG. The picture is 2·size × size.
///
/// Example: `prism cmy -o cmy.png`.
#[derive(Debug, Clone, clap::Args)]
pub struct CmyArgs {
    /// Where to write the PNG.
    #[arg(short, long, value_name = "PNG")]
    pub output: PathBuf,
    /// Height of the picture in pixels (64 to 8192); the width is twice that.
    #[arg(long, value_name = "N", default_value_t = 400)]
    pub size: u32,
}

fn check_size(size: u32) -> Result<()> {
    let (min, max) = (raster::MIN_PICTURE, raster::MAX_PICTURE);
    if !(min..=max).contains(&size) {
        bail!("--size must be between {min} and {max} pixels, got {size}");
    }
    Ok(())
}

fn write_png(path: &std::path::Path, img: &Rgb8Image) -> Result<()> {
    prism_io::png::write_rgb8(path, img.width, img.height, &img.data)
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {} ({}x{})", path.display(), img.width, img.height);
    Ok(())
}

/// A JSON number; non-finite values (which the conversions should never produce) become null.
fn json_number(v: f32) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "null".to_owned()
    }
}

/// Renders `forms` of `value` as a JSON object (one array of numbers per form).
fn color_json(value: &prism_color::ResolvedColor, forms: &[ColorForm]) -> String {
    let mut out = String::from("{");
    for (i, f) in forms.iter().enumerate() {
        let nums: Vec<String> = value.form(*f).into_iter().map(json_number).collect();
        let sep = if i == 0 { "" } else { ", " };
        let _ = write!(out, "{sep}\"{}\": [{}]", f.name(), nums.join(", "));
    }
    out.push('}');
    out
}

/// Renders `forms` of `value` as an aligned table.
fn color_table(value: &prism_color::ResolvedColor, forms: &[ColorForm]) -> String {
    let mut out = String::new();
    for f in forms {
        let nums = value.form(*f);
        let _ = write!(out, "{:<9}", f.name());
        if nums.is_empty() {
            out.push_str("(none: white or black has no dominant wavelength)");
        }
        for (label, v) in f.components().iter().zip(&nums) {
            let text = match f {
                ColorForm::Srgb8 => format!("{v:.0}"),
                ColorForm::Dominant if *label == "complementary" => {
                    (if *v > 0.5 { "yes" } else { "no" }).to_owned()
                }
                ColorForm::Hsv if label.starts_with('H') => format!("{v:.3}"),
                _ => format!("{v:.6}"),
            };
            let _ = write!(out, "  {label} {text:<10}");
        }
        if *f == ColorForm::Srgb8 && nums.len() == 3 {
            let _ = write!(
                out,
                "  #{:02x}{:02x}{:02x}",
                nums[0] as u8, nums[1] as u8, nums[2] as u8
            );
            if !value.in_srgb_gamut() {
                out.push_str("  (clipped: outside the sRGB gamut)");
            }
        }
        out.truncate(out.trim_end().len());
        out.push('\n');
    }
    out
}

/// `prism color VALUE [--to FORMS] [--json]`: parses VALUE and prints the requested forms.
///
/// # Errors
/// A malformed VALUE or an unknown form name, with a message saying what is wrong.
pub fn color(args: &ColorArgs) -> Result<()> {
    let value =
        parse_color(&args.value).with_context(|| format!("invalid colour {:?}", args.value))?;
    let forms = if args.to.iter().all(|s| s.trim().is_empty()) {
        ColorForm::ALL.to_vec()
    } else {
        args.to
            .iter()
            .filter(|s| !s.trim().is_empty())
            .map(|s| ColorForm::parse(s))
            .collect::<Result<Vec<_>, _>>()?
    };
    let resolved = value.resolve();
    if args.json {
        println!("{}", color_json(&resolved, &forms));
    } else {
        print!("{}", color_table(&resolved, &forms));
    }
    Ok(())
}

fn parse_gamut(name: &str) -> Result<Option<RgbSpace>> {
    Ok(match name.trim().to_ascii_lowercase().as_str() {
        "srgb" | "rec709" | "bt709" => Some(SRGB),
        "display-p3" | "p3" | "displayp3" => Some(DISPLAY_P3),
        "rec2020" | "bt2020" | "rec.2020" => Some(REC2020),
        "none" | "" => None,
        other => bail!("unknown gamut {other:?}; expected srgb, display-p3, rec2020 or none"),
    })
}

/// Chromaticities of the distinct non-black colours of an interleaved 8-bit sRGB image.
fn image_chromaticities(rgb8: &[u8]) -> Vec<glam::Vec2> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for px in rgb8.chunks_exact(3) {
        let code = u32::from(px[0]) << 16 | u32::from(px[1]) << 8 | u32::from(px[2]);
        if !seen.insert(code) {
            continue;
        }
        let lin = glam::Vec3::new(
            srgb8_to_linear(px[0]),
            srgb8_to_linear(px[1]),
            srgb8_to_linear(px[2]),
        );
        if let Some(xy) = xyz::chromaticity(linear_srgb_to_xyz(lin)) {
            out.push(xy);
        }
    }
    out
}

/// `prism chromaticity -o cie.png [--gamut …] [--points IMAGE.png] [--size N]`.
///
/// # Errors
/// A bad size or gamut name, an unreadable points image, or a PNG that cannot be written.
pub fn chromaticity(args: &ChromaticityArgs) -> Result<()> {
    check_size(args.size)?;
    let mut gamuts = Vec::new();
    for g in &args.gamut {
        match parse_gamut(g)? {
            Some(space) if !gamuts.contains(&space) => gamuts.push(space),
            _ => {}
        }
    }
    let points = match &args.points {
        Some(path) => {
            let (w, h, data) = prism_io::png::read_rgb8(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            if data.len() != w as usize * h as usize * 3 {
                bail!("{}: pixel data does not match {w}x{h} RGB", path.display());
            }
            image_chromaticities(&data)
        }
        None => Vec::new(),
    };
    let cfg = DiagramConfig {
        size: args.size,
        gamuts,
        points,
        white_point: true,
        labels: true,
    };
    write_png(&args.output, &raster::chromaticity_diagram(&cfg))
}

/// `prism hsv -o hsv.png [--size N]`.
///
/// # Errors
/// A bad size or a PNG that cannot be written.
pub fn hsv(args: &HsvArgs) -> Result<()> {
    check_size(args.size)?;
    write_png(&args.output, &raster::hsv_model_image(args.size))
}

/// `prism cmy -o cmy.png [--size N]`.
///
/// # Errors
/// A bad size or a PNG that cannot be written.
pub fn cmy(args: &CmyArgs) -> Result<()> {
    check_size(args.size)?;
    write_png(&args.output, &raster::cmy_model_image(args.size))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resolved(text: &str) -> prism_color::ResolvedColor {
        parse_color(text).unwrap().resolve()
    }

    #[test]
    fn json_has_every_form_as_an_array() {
        let j = color_json(&resolved("#ff8000"), &ColorForm::ALL);
        assert!(j.starts_with("{\"srgb8\": [255, 128, 0]"), "{j}");
        for f in ColorForm::ALL {
            assert!(j.contains(&format!("\"{}\": [", f.name())), "{j}");
        }
        assert!(!j.contains("NaN") && !j.contains("inf"));
        let white = color_json(&resolved("#fff"), &[ColorForm::Dominant, ColorForm::Hsv]);
        assert_eq!(white, "{\"dominant\": [], \"hsv\": [0, 0, 1]}");
    }

    #[test]
    fn table_marks_out_of_gamut() {
        let t = color_table(&resolved("nm:520"), &[ColorForm::Srgb8]);
        assert!(t.contains("outside the sRGB gamut"), "{t}");
        let t = color_table(&resolved("#ff8000"), &[ColorForm::Srgb8, ColorForm::Hsv]);
        assert!(t.contains("#ff8000") && t.contains("H (deg) 30.118"), "{t}");
    }

    #[test]
    fn gamut_names_and_points() {
        assert_eq!(parse_gamut("Display-P3").unwrap(), Some(DISPLAY_P3));
        assert!(parse_gamut("adobe").is_err());
        let pts = image_chromaticities(&[0, 0, 0, 255, 255, 255, 255, 255, 255]);
        assert_eq!(pts.len(), 1);
        assert!((pts[0] - xyz::D65_XY).abs().max_element() < 1e-4);
    }
}
