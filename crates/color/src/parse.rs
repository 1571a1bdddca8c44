//! Colour values written as text (`#ff8000`, `hsv:30,1,1`, `nm:580`, …) and their conversion to
//! every form this crate knows. This is what the `prism color` command is built on.
//!
//! | text | meaning |
//! |---|---|
//! | `#rrggbb`, `#rgb` | 8-bit sRGB in hex |
//! | `srgb:R,G,B` | sRGB codes 0–255 (fractions allowed) |
//! | `linear:R,G,B` | linear sRGB (1 = white; out-of-gamut values allowed) |
//! | `hsv:H,S,V` | hexcone HSV of sRGB: H in degrees (wrapped), S and V in [0, 1] |
//! | `xyz:X,Y,Z` | CIE XYZ, non-negative, Y = 1 for white |
//! | `xyy:x,y,Y` | chromaticity x, y and luminance Y |
//! | `cmy:C,M,Y` | subtractive complement of sRGB, each in [0, 1] |
//! | `cmyk:C,M,Y,K` | CMYK with full under-colour removal, each in [0, 1] |
//! | `nm:λ` | the spectral colour at λ nm (360–830): XYZ = (x̄, ȳ, z̄)(λ), i.e. the light whose power would give Y = 1 at 555 nm |
//! | `k:T` | a blackbody at T kelvin (100–1,000,000), scaled to Y = 1 |

use glam::Vec3;

use crate::cmyk::{CmykConfig, cmyk_to_rgb, rgb_to_cmy, rgb_to_cmyk};
use crate::hsv::{hsv_to_rgb, rgb_to_hsv, wrap_hue};
use crate::rgb::{SRGB_TO_XYZ, XYZ_TO_SRGB, linear_to_srgb8, srgb_decode, srgb_encode};
use crate::xyz::{D65_XY, dominant_wavelength, xyy_to_xyz, xyz_to_xyy};

/// Largest magnitude accepted for any number, so conversions stay finite.
const MAX_MAGNITUDE: f32 = 1.0e6;

/// A parsed colour value, in the form it was written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColorValue {
    /// Encoded sRGB in [0, 1] (from `#rrggbb` or `srgb:`).
    Srgb(Vec3),
    /// Linear sRGB.
    Linear(Vec3),
    /// HSV: degrees in [0, 360), fractions.
    Hsv(Vec3),
    /// CIE XYZ (Y = 1 for white).
    Xyz(Vec3),
    /// CIE xyY as `Vec3(x, y, Y)`.
    Xyy(Vec3),
    /// CMY in [0, 1].
    Cmy(Vec3),
    /// CMYK in [0, 1] (full under-colour removal).
    Cmyk([f32; 4]),
    /// A spectral colour, wavelength in nm.
    Wavelength(f32),
    /// A blackbody, temperature in K.
    Kelvin(f32),
}

/// Why a colour value could not be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParseError {
    /// Nothing was given.
    #[error("empty colour value; try e.g. #ff8000, srgb:255,128,0, hsv:30,1,1 or nm:580")]
    Empty,
    /// `#` was not followed by 3 or 6 hex digits.
    #[error("{0:?} is not a hex colour: expected #rrggbb or #rgb")]
    BadHex(String),
    /// The text before `:` is not a known form.
    #[error(
        "unknown colour form {0:?}; expected one of #rrggbb, srgb:, linear:, hsv:, xyz:, xyy:, cmy:, cmyk:, nm:, k:"
    )]
    UnknownForm(String),
    /// Wrong number of comma-separated numbers.
    #[error("{form}: expected {expected} comma-separated numbers, found {found}")]
    WrongCount {
        /// The form, e.g. `hsv`.
        form: &'static str,
        /// How many it takes.
        expected: usize,
        /// How many were given.
        found: usize,
    },
    /// A field is not a finite number.
    #[error("{form}: {text:?} is not a finite number")]
    BadNumber {
        /// The form, e.g. `hsv`.
        form: &'static str,
        /// The offending text.
        text: String,
    },
    /// A number is outside the allowed range.
    #[error("{form}: {what} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// The form, e.g. `hsv`.
        form: &'static str,
        /// Which component.
        what: &'static str,
        /// The value given.
        value: f32,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A name given to `--to` is not a known output form.
    #[error("unknown output form {0:?}; expected one of {list}", list = ColorForm::names())]
    UnknownOutputForm(String),
}

fn numbers<const N: usize>(form: &'static str, text: &str) -> Result<[f32; N], ParseError> {
    let fields: Vec<&str> = text.split(',').map(str::trim).collect();
    if fields.len() != N {
        return Err(ParseError::WrongCount {
            form,
            expected: N,
            found: if text.trim().is_empty() {
                0
            } else {
                fields.len()
            },
        });
    }
    let mut out = [0.0f32; N];
    for (o, t) in out.iter_mut().zip(&fields) {
        let v: f32 = t.parse().map_err(|_| ParseError::BadNumber {
            form,
            text: (*t).to_owned(),
        })?;
        if !v.is_finite() || v.abs() > MAX_MAGNITUDE {
            return Err(ParseError::BadNumber {
                form,
                text: (*t).to_owned(),
            });
        }
        *o = v;
    }
    Ok(out)
}

fn in_range(
    form: &'static str,
    what: &'static str,
    value: f32,
    lo: f32,
    hi: f32,
    allowed: &'static str,
) -> Result<(), ParseError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ParseError::OutOfRange {
            form,
            what,
            value,
            allowed,
        })
    }
}

fn parse_hex(text: &str) -> Result<ColorValue, ParseError> {
    let digits = &text[1..];
    let bad = || ParseError::BadHex(text.to_owned());
    if !digits.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let nibble = |i: usize| u8::from_str_radix(&digits[i..=i], 16).map_err(|_| bad());
    let rgb = match digits.len() {
        6 => [
            nibble(0)? * 16 + nibble(1)?,
            nibble(2)? * 16 + nibble(3)?,
            nibble(4)? * 16 + nibble(5)?,
        ],
        3 => [nibble(0)? * 17, nibble(1)? * 17, nibble(2)? * 17],
        _ => return Err(bad()),
    };
    Ok(ColorValue::Srgb(
        Vec3::new(f32::from(rgb[0]), f32::from(rgb[1]), f32::from(rgb[2])) / 255.0,
    ))
}

/// Parses a colour value (see the module docs for the forms). Case and surrounding spaces are
/// ignored. Never panics; every malformed value is a [`ParseError`] saying what is wrong.
///
/// # Errors
/// [`ParseError`] for empty, unknown, malformed or out-of-range values.
pub fn parse_color(text: &str) -> Result<ColorValue, ParseError> {
    let text = text.trim().to_ascii_lowercase();
    if text.is_empty() {
        return Err(ParseError::Empty);
    }
    if text.starts_with('#') {
        return parse_hex(&text);
    }
    let Some((form, rest)) = text.split_once(':') else {
        return Err(ParseError::UnknownForm(text));
    };
    let unit = "0 to 1";
    match form.trim() {
        "srgb" => {
            let v = numbers::<3>("srgb", rest)?;
            for (what, x) in ["R", "G", "B"].into_iter().zip(v) {
                in_range("srgb", what, x, 0.0, 255.0, "0 to 255")?;
            }
            Ok(ColorValue::Srgb(Vec3::from_array(v) / 255.0))
        }
        "linear" => Ok(ColorValue::Linear(Vec3::from_array(numbers::<3>(
            "linear", rest,
        )?))),
        "hsv" => {
            let [h, s, v] = numbers::<3>("hsv", rest)?;
            in_range("hsv", "S", s, 0.0, 1.0, unit)?;
            in_range("hsv", "V", v, 0.0, 1.0, unit)?;
            Ok(ColorValue::Hsv(Vec3::new(wrap_hue(h), s, v)))
        }
        "xyz" => {
            let v = numbers::<3>("xyz", rest)?;
            for (what, x) in ["X", "Y", "Z"].into_iter().zip(v) {
                in_range("xyz", what, x, 0.0, MAX_MAGNITUDE, "0 or more")?;
            }
            Ok(ColorValue::Xyz(Vec3::from_array(v)))
        }
        "xyy" => {
            let [x, y, big_y] = numbers::<3>("xyy", rest)?;
            in_range("xyy", "x", x, 0.0, 1.0, unit)?;
            if !(y > 0.0 && y <= 1.0) {
                return Err(ParseError::OutOfRange {
                    form: "xyy",
                    what: "y",
                    value: y,
                    allowed: "above 0, up to 1",
                });
            }
            in_range("xyy", "x + y", x + y, 0.0, 1.0, "at most 1")?;
            in_range("xyy", "Y", big_y, 0.0, MAX_MAGNITUDE, "0 or more")?;
            // X = x·Y/y and Z = (1 − x − y)·Y/y: both stay within the magnitude limit (and
            // finite) only if Y/y does.
            in_range("xyy", "Y / y", big_y / y, 0.0, MAX_MAGNITUDE, "at most 1e6")?;
            Ok(ColorValue::Xyy(Vec3::new(x, y, big_y)))
        }
        "cmy" => {
            let v = numbers::<3>("cmy", rest)?;
            for (what, x) in ["C", "M", "Y"].into_iter().zip(v) {
                in_range("cmy", what, x, 0.0, 1.0, unit)?;
            }
            Ok(ColorValue::Cmy(Vec3::from_array(v)))
        }
        "cmyk" => {
            let v = numbers::<4>("cmyk", rest)?;
            for (what, x) in ["C", "M", "Y", "K"].into_iter().zip(v) {
                in_range("cmyk", what, x, 0.0, 1.0, unit)?;
            }
            Ok(ColorValue::Cmyk(v))
        }
        "nm" => {
            let [l] = numbers::<1>("nm", rest)?;
            in_range("nm", "wavelength", l, 360.0, 830.0, "360 to 830 nm")?;
            Ok(ColorValue::Wavelength(l))
        }
        "k" => {
            let [t] = numbers::<1>("k", rest)?;
            in_range("k", "temperature", t, 100.0, 1.0e6, "100 to 1000000 K")?;
            Ok(ColorValue::Kelvin(t))
        }
        other => Err(ParseError::UnknownForm(other.to_owned())),
    }
}

/// A colour resolved to the three representations every output form derives from. Each is
/// computed by the most direct path from the input, so e.g. `#ff8000` keeps its exact sRGB.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedColor {
    /// CIE XYZ, Y = 1 for white.
    pub xyz: Vec3,
    /// Linear sRGB (unclipped; outside [0, 1] when out of gamut).
    pub linear_srgb: Vec3,
    /// Encoded sRGB (unclipped, odd-extended below 0).
    pub srgb: Vec3,
}

impl ResolvedColor {
    fn from_srgb(srgb: Vec3) -> Self {
        let linear_srgb = Vec3::new(
            srgb_decode(srgb.x),
            srgb_decode(srgb.y),
            srgb_decode(srgb.z),
        );
        Self {
            xyz: SRGB_TO_XYZ * linear_srgb,
            linear_srgb,
            srgb,
        }
    }

    fn from_linear(linear_srgb: Vec3) -> Self {
        Self {
            xyz: SRGB_TO_XYZ * linear_srgb,
            linear_srgb,
            srgb: Vec3::new(
                srgb_encode(linear_srgb.x),
                srgb_encode(linear_srgb.y),
                srgb_encode(linear_srgb.z),
            ),
        }
    }

    fn from_xyz(xyz: Vec3) -> Self {
        let linear_srgb = XYZ_TO_SRGB * xyz;
        Self {
            xyz,
            ..Self::from_linear(linear_srgb)
        }
    }

    /// True when the colour is inside the sRGB gamut (linear components in [0, 1], ±1e-5).
    #[must_use]
    pub fn in_srgb_gamut(&self) -> bool {
        let l = self.linear_srgb;
        l.min_element() >= -1e-5 && l.max_element() <= 1.0 + 1e-5
    }

    /// Encoded sRGB clipped to [0, 1] (what HSV, CMY and CMYK are computed from).
    #[must_use]
    pub fn srgb_clipped(&self) -> Vec3 {
        self.srgb.clamp(Vec3::ZERO, Vec3::ONE)
    }

    /// The numbers of `form` for this colour. Empty for [`ColorForm::Dominant`] when the colour
    /// is white or black (no dominant wavelength).
    #[must_use]
    pub fn form(&self, form: ColorForm) -> Vec<f32> {
        let clipped = self.srgb_clipped();
        match form {
            ColorForm::Srgb8 => {
                let l = self.linear_srgb;
                vec![
                    f32::from(linear_to_srgb8(l.x)),
                    f32::from(linear_to_srgb8(l.y)),
                    f32::from(linear_to_srgb8(l.z)),
                ]
            }
            ColorForm::Srgb => self.srgb.to_array().to_vec(),
            ColorForm::Linear => self.linear_srgb.to_array().to_vec(),
            ColorForm::Xyz => self.xyz.to_array().to_vec(),
            ColorForm::Xyy => xyz_to_xyy(self.xyz, D65_XY).to_array().to_vec(),
            ColorForm::Hsv => rgb_to_hsv(clipped).to_array().to_vec(),
            ColorForm::Cmy => rgb_to_cmy(clipped).to_array().to_vec(),
            ColorForm::Cmyk => rgb_to_cmyk(clipped, &CmykConfig::default()).to_vec(),
            ColorForm::Dominant => crate::xyz::chromaticity(self.xyz)
                .and_then(|xy| dominant_wavelength(xy, D65_XY))
                .map(|d| {
                    vec![
                        d.wavelength_nm,
                        d.excitation_purity,
                        if d.complementary { 1.0 } else { 0.0 },
                    ]
                })
                .unwrap_or_default(),
        }
    }
}

impl ColorValue {
    /// Resolves the value to XYZ, linear and encoded sRGB.
    ///
    /// A blackbody that gives no finite result (it cannot for the accepted 100 K – 1,000,000 K)
    /// resolves to black.
    #[must_use]
    pub fn resolve(&self) -> ResolvedColor {
        match *self {
            Self::Srgb(v) => ResolvedColor::from_srgb(v),
            Self::Linear(v) => ResolvedColor::from_linear(v),
            Self::Hsv(v) => ResolvedColor::from_srgb(hsv_to_rgb(v)),
            Self::Cmy(v) => ResolvedColor::from_srgb(Vec3::ONE - v),
            Self::Cmyk(v) => ResolvedColor::from_srgb(cmyk_to_rgb(v, &CmykConfig::default())),
            Self::Xyz(v) => ResolvedColor::from_xyz(v),
            Self::Xyy(v) => ResolvedColor::from_xyz(xyy_to_xyz(v)),
            Self::Wavelength(l) => ResolvedColor::from_xyz(crate::observer::cmf_1931(l)),
            Self::Kelvin(t) => ResolvedColor::from_xyz(
                crate::spectrum::blackbody_xyz(f64::from(t)).unwrap_or(Vec3::ZERO),
            ),
        }
    }
}

/// An output form of `prism color --to`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorForm {
    /// 8-bit sRGB codes (clipped to the gamut, exactly rounded).
    Srgb8,
    /// Encoded sRGB in [0, 1] (unclipped).
    Srgb,
    /// Linear sRGB (unclipped).
    Linear,
    /// CIE XYZ, Y = 1 for white.
    Xyz,
    /// CIE xyY.
    Xyy,
    /// HSV: degrees, fraction, fraction (of the clipped sRGB).
    Hsv,
    /// CMY (of the clipped sRGB).
    Cmy,
    /// CMYK with full black generation and under-colour removal (of the clipped sRGB).
    Cmyk,
    /// Dominant (or complementary) wavelength against D65: `[nm, excitation purity, 1 if complementary else 0]`.
    Dominant,
}

impl ColorForm {
    /// Every form, in display order.
    pub const ALL: [ColorForm; 9] = [
        Self::Srgb8,
        Self::Srgb,
        Self::Linear,
        Self::Xyz,
        Self::Xyy,
        Self::Hsv,
        Self::Cmy,
        Self::Cmyk,
        Self::Dominant,
    ];

    /// The form's name, as `--to` and the JSON keys spell it.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Srgb8 => "srgb8",
            Self::Srgb => "srgb",
            Self::Linear => "linear",
            Self::Xyz => "xyz",
            Self::Xyy => "xyy",
            Self::Hsv => "hsv",
            Self::Cmy => "cmy",
            Self::Cmyk => "cmyk",
            Self::Dominant => "dominant",
        }
    }

    /// Names of the components, for tables.
    #[must_use]
    pub const fn components(self) -> &'static [&'static str] {
        match self {
            Self::Srgb8 | Self::Srgb | Self::Linear => &["R", "G", "B"],
            Self::Xyz => &["X", "Y", "Z"],
            Self::Xyy => &["x", "y", "Y"],
            Self::Hsv => &["H (deg)", "S", "V"],
            Self::Cmy => &["C", "M", "Y"],
            Self::Cmyk => &["C", "M", "Y", "K"],
            Self::Dominant => &["nm", "purity", "complementary"],
        }
    }

    /// All names, comma-separated.
    #[must_use]
    pub fn names() -> String {
        Self::ALL.map(Self::name).join(", ")
    }

    /// Parses one form name (case-insensitive; `rgb8`/`hex` mean `srgb8`).
    ///
    /// # Errors
    /// [`ParseError::UnknownOutputForm`].
    pub fn parse(name: &str) -> Result<Self, ParseError> {
        let n = name.trim().to_ascii_lowercase();
        let alias = match n.as_str() {
            "hex" | "rgb8" => "srgb8",
            "lin" | "linear-srgb" => "linear",
            other => other,
        };
        Self::ALL
            .into_iter()
            .find(|f| f.name() == alias)
            .ok_or(ParseError::UnknownOutputForm(name.to_owned()))
    }

    /// Parses a comma-separated list of form names.
    ///
    /// # Errors
    /// [`ParseError::UnknownOutputForm`] for the first unknown name.
    pub fn parse_list(list: &str) -> Result<Vec<Self>, ParseError> {
        list.split(',')
            .filter(|s| !s.trim().is_empty())
            .map(Self::parse)
            .collect()
    }
}
