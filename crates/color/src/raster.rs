//! Pictures of colour models as 8-bit sRGB images: the CIE 1931 chromaticity diagram
//! ([`chromaticity_diagram`]), the HSV hexcone ([`hsv_model_image`]) and subtractive CMY beside
//! additive RGB ([`cmy_model_image`]).
//!
//! Labels are set in Noto Sans Mono from the `noto-sans-mono-bitmap` crate (pre-rasterised
//! glyphs with 8-bit coverage), blended over the picture. Lines are anti-aliased by their
//! distance to each pixel centre; filled areas of the model pictures are supersampled 3 × 3.
//!
//! # How the diagram is coloured
//! A chromaticity has no single colour: only a luminance makes it one, and most of the horseshoe
//! lies outside every display's gamut. Each pixel inside the locus is coloured as a displayable
//! approximation: xy → XYZ with Y = 1 → linear sRGB; negative components are clipped to zero
//! (this moves the colour to the nearest sRGB gamut edge along the missing primary, so the figure
//! keeps saturated corners as textbooks print it); the result is scaled so that its largest
//! channel is 1 (the brightest colour of that chromaticity sRGB can show), then encoded. Inside
//! the sRGB triangle the hue is therefore right and only the luminance is changed.

use glam::{Vec2, Vec3};
use noto_sans_mono_bitmap::{FontWeight, RasterHeight, get_raster, get_raster_width};

use crate::hsv::hsv_to_rgb;
use crate::rgb::{RgbSpace, XYZ_TO_SRGB, srgb_encode, unit_to_u8};
use crate::xyz::{D65_XY, spectral_chromaticity, spectral_locus, xy_to_xyz};

/// The smallest `size` of the pictures of colour models; smaller ones are drawn at this size.
pub const MIN_PICTURE: u32 = 64;
/// The largest `size` of the pictures of colour models (an HSV or CMY picture of this size is
/// 16384 × 8192 pixels, 400 MB); larger ones are drawn at this size.
pub const MAX_PICTURE: u32 = 8192;

/// An 8-bit sRGB image, rows top to bottom, `width · height · 3` bytes interleaved R, G, B.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rgb8Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Interleaved RGB bytes.
    pub data: Vec<u8>,
}

impl Rgb8Image {
    /// An image filled with one colour.
    ///
    /// # Panics
    /// If `width · height · 3` bytes overflow `usize` (an allocation too large for memory aborts,
    /// as for any `Vec`).
    #[must_use]
    pub fn filled(width: u32, height: u32, rgb: [u8; 3]) -> Self {
        // u32 × u32 fits usize; `repeat` checks the bytes (`capacity overflow`).
        let data = rgb.repeat(width as usize * height as usize);
        Self {
            width,
            height,
            data,
        }
    }

    /// The pixel at (x, y).
    ///
    /// # Panics
    /// If (x, y) is outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(x < self.width && y < self.height, "pixel outside the image");
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Draws `text` in Noto Sans Mono about `px` pixels tall (16, 20, 24 or 32; other sizes use
    /// the largest of those not above it, at least 16), placing the point `anchor` of its box
    /// (fractions: 0 = left/top, 1 = right/bottom) at `at`. Returns the box (min, max).
    /// Characters outside Basic Latin are drawn as `?`.
    pub fn text(
        &mut self,
        text: &str,
        at: Vec2,
        anchor: Vec2,
        px: u32,
        rgb: [u8; 3],
    ) -> (Vec2, Vec2) {
        let font = match px {
            0..=19 => RasterHeight::Size16,
            20..=23 => RasterHeight::Size20,
            24..=31 => RasterHeight::Size24,
            _ => RasterHeight::Size32,
        };
        draw_text(self, text, at, anchor, font, rgb)
    }

    fn blend(&mut self, x: i32, y: i32, rgb: [u8; 3], alpha: f32) {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 || alpha <= 0.0 {
            return;
        }
        let a = alpha.min(1.0);
        let i = (y as usize * self.width as usize + x as usize) * 3;
        for (d, &s) in self.data[i..i + 3].iter_mut().zip(&rgb) {
            let old = f32::from(*d);
            *d = (old + (f32::from(s) - old) * a + 0.5) as u8;
        }
    }

    fn set(&mut self, x: usize, y: usize, rgb: [u8; 3]) {
        let i = (y * self.width as usize + x) * 3;
        self.data[i..i + 3].copy_from_slice(&rgb);
    }
}

/// Anti-aliased line segment of `width` pixels; `dash` = (on, off) lengths in pixels.
fn draw_line(
    img: &mut Rgb8Image,
    p0: Vec2,
    p1: Vec2,
    width: f32,
    rgb: [u8; 3],
    dash: Option<(f32, f32)>,
) {
    if !(p0.is_finite() && p1.is_finite() && width.is_finite()) {
        return;
    }
    let half = width * 0.5;
    let pad = half + 1.0;
    // The pixels near the segment, clipped to the image: a point far outside it (a gamut
    // primary at 1e6) must not make the loops run over billions of pixels.
    let (lo, hi) = (p0.min(p1) - pad, p0.max(p1) + pad);
    let size = Vec2::new(img.width as f32, img.height as f32);
    let (lo, hi) = (lo.max(Vec2::ZERO), hi.min(size));
    let d = p1 - p0;
    let len2 = d.length_squared();
    for y in lo.y.floor() as i32..=hi.y.ceil() as i32 {
        for x in lo.x.floor() as i32..=hi.x.ceil() as i32 {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let t = if len2 > 0.0 {
                ((p - p0).dot(d) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if let Some((on, off)) = dash
                && (t * len2.sqrt()) % (on + off) > on
            {
                continue;
            }
            let dist = (p - (p0 + d * t)).length();
            img.blend(x, y, rgb, half + 0.5 - dist);
        }
    }
}

fn draw_polyline(img: &mut Rgb8Image, pts: &[Vec2], width: f32, rgb: [u8; 3]) {
    for w in pts.windows(2) {
        draw_line(img, w[0], w[1], width, rgb, None);
    }
}

/// Anti-aliased filled disc.
fn draw_disc(img: &mut Rgb8Image, c: Vec2, radius: f32, rgb: [u8; 3]) {
    for y in (c.y - radius - 1.0).floor() as i32..=(c.y + radius + 1.0).ceil() as i32 {
        for x in (c.x - radius - 1.0).floor() as i32..=(c.x + radius + 1.0).ceil() as i32 {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            img.blend(x, y, rgb, radius + 0.5 - p.distance(c));
        }
    }
}

/// The font size for a picture of `size` pixels.
fn font_for(size: u32) -> RasterHeight {
    match size {
        0..=499 => RasterHeight::Size16,
        500..=749 => RasterHeight::Size20,
        750..=1099 => RasterHeight::Size24,
        _ => RasterHeight::Size32,
    }
}

fn text_size(text: &str, font: RasterHeight) -> Vec2 {
    let w = get_raster_width(FontWeight::Regular, font) * text.chars().count();
    Vec2::new(w as f32, font.val() as f32)
}

/// Draws `text` with its box's point `anchor` (fractions: 0 = left/top, 1 = right/bottom) at
/// `at`. Characters the font lacks are drawn as `?`. Returns the box (min, max).
fn draw_text(
    img: &mut Rgb8Image,
    text: &str,
    at: Vec2,
    anchor: Vec2,
    font: RasterHeight,
    rgb: [u8; 3],
) -> (Vec2, Vec2) {
    let size = text_size(text, font);
    let origin = (at - size * anchor).round();
    // A box not wholly within ±2²⁴ pixels (or not finite) meets no pixel of any image this
    // crate makes, and its pixel coordinates would overflow `i32`.
    const FAR: f32 = 16_777_216.0;
    if !(origin.abs().cmple(Vec2::splat(FAR)).all() && size.x <= FAR) {
        return (origin, origin + size);
    }
    let advance = get_raster_width(FontWeight::Regular, font) as i32;
    for (i, ch) in text.chars().enumerate() {
        let Some(glyph) = get_raster(ch, FontWeight::Regular, font)
            .or_else(|| get_raster('?', FontWeight::Regular, font))
        else {
            continue;
        };
        let x0 = origin.x as i32 + i as i32 * advance;
        for (gy, row) in glyph.rows().enumerate() {
            for (gx, &a) in row.iter().enumerate() {
                if a > 0 {
                    img.blend(
                        x0 + gx as i32,
                        origin.y as i32 + gy as i32,
                        rgb,
                        f32::from(a) / 255.0,
                    );
                }
            }
        }
    }
    (origin, origin + size)
}

fn boxes_overlap(a: (Vec2, Vec2), b: (Vec2, Vec2), gap: f32) -> bool {
    a.0.x < b.1.x + gap && b.0.x < a.1.x + gap && a.0.y < b.1.y + gap && b.0.y < a.1.y + gap
}

/// Displayable colour of chromaticity `xy` (see the module docs), as 8-bit sRGB.
#[must_use]
pub fn chromaticity_display_color(xy: Vec2) -> [u8; 3] {
    let Some(xyz) = xy_to_xyz(xy) else {
        return [0, 0, 0];
    };
    let rgb = (XYZ_TO_SRGB * xyz).max(Vec3::ZERO);
    let m = rgb.max_element();
    if m.is_nan() || m <= 0.0 {
        return [0, 0, 0];
    }
    let rgb = rgb / m;
    [
        unit_to_u8(srgb_encode(rgb.x)),
        unit_to_u8(srgb_encode(rgb.y)),
        unit_to_u8(srgb_encode(rgb.z)),
    ]
}

/// What to draw in [`chromaticity_diagram`].
#[derive(Debug, Clone, PartialEq)]
pub struct DiagramConfig {
    /// Width and height of the square picture in pixels (clamped to
    /// [`MIN_PICTURE`]`..=`[`MAX_PICTURE`]).
    pub size: u32,
    /// Gamut triangles to outline, e.g. `vec![SRGB, DISPLAY_P3, REC2020]`.
    pub gamuts: Vec<RgbSpace>,
    /// Chromaticities to plot as dots (e.g. every pixel of an image); duplicates that fall on the
    /// same diagram pixel are drawn once, so millions of points are cheap.
    pub points: Vec<Vec2>,
    /// Mark the D65 white point.
    pub white_point: bool,
    /// Draw wavelength labels, axis labels and the legend.
    pub labels: bool,
}

impl Default for DiagramConfig {
    /// 800 pixels, the sRGB triangle, the white point and labels.
    fn default() -> Self {
        Self {
            size: 800,
            gamuts: vec![crate::rgb::SRGB],
            points: Vec::new(),
            white_point: true,
            labels: true,
        }
    }
}

/// A line colour and an optional (on, off) dash pattern in pixels.
type LineStyle = ([u8; 3], Option<(f32, f32)>);

/// Line styles of the gamut triangles, in `gamuts` order.
const GAMUT_STYLES: [LineStyle; 4] = [
    ([0, 0, 0], None),
    ([255, 255, 255], None),
    ([70, 70, 70], Some((8.0, 5.0))),
    ([120, 0, 120], Some((3.0, 3.0))),
];

/// Wavelengths (nm) that get a tick on the locus; labels are set where they fit.
const TICKS_NM: [u32; 25] = [
    380, 450, 460, 470, 475, 480, 485, 490, 495, 500, 505, 510, 515, 520, 530, 540, 550, 560, 570,
    580, 590, 600, 620, 650, 700,
];

/// The CIE 1931 xy chromaticity diagram: the horseshoe of the spectral locus (380–780 nm from the
/// embedded observer) closed by the line of purples, filled with the displayable colour of each
/// chromaticity (see the module docs), on a white background with an x/y grid, axes with ticks
/// and labels, wavelength ticks and labels, gamut triangles, the D65 white point and points.
#[must_use]
pub fn chromaticity_diagram(cfg: &DiagramConfig) -> Rgb8Image {
    let size = cfg.size.clamp(MIN_PICTURE, MAX_PICTURE);
    let n = size as f32;
    let font = font_for(size);
    let fh = font.val() as f32;
    let mut img = Rgb8Image::filled(size, size, [255, 255, 255]);

    // Plot frame: equal scale on x and y; x in [-0.1, 0.8], y in [-0.05, 0.9], so the wavelength
    // labels left of and below the locus have room inside the frame.
    const X0: f32 = -0.1;
    const X1: f32 = 0.8;
    const Y0: f32 = -0.05;
    const Y1: f32 = 0.9;
    let left = if cfg.labels { 5.0 * fh } else { 0.03 * n };
    let bottom = if cfg.labels { 2.8 * fh } else { 0.03 * n };
    let top = 0.03 * n;
    let right = 0.03 * n;
    let scale = ((n - left - right) / (X1 - X0)).min((n - top - bottom) / (Y1 - Y0));
    let origin = Vec2::new(left - X0 * scale, n - bottom + Y0 * scale);
    let to_px = |xy: Vec2| Vec2::new(origin.x + xy.x * scale, origin.y - xy.y * scale);
    let from_px = |p: Vec2| Vec2::new((p.x - origin.x) / scale, (origin.y - p.y) / scale);

    // Grid.
    let grid = [225, 225, 225];
    for i in 0..=8 {
        let x = i as f32 * 0.1;
        draw_line(
            &mut img,
            to_px(Vec2::new(x, Y0)),
            to_px(Vec2::new(x, Y1)),
            1.0,
            grid,
            None,
        );
    }
    for i in 0..=9 {
        let y = i as f32 * 0.1;
        draw_line(
            &mut img,
            to_px(Vec2::new(X0, y)),
            to_px(Vec2::new(X1, y)),
            1.0,
            grid,
            None,
        );
    }

    // Fill the horseshoe by scanlines: crossings of each pixel row with the closed locus.
    let locus: Vec<Vec2> = spectral_locus().into_iter().map(|(_, xy)| xy).collect();
    let mut closed: Vec<Vec2> = locus.iter().map(|&xy| to_px(xy)).collect();
    closed.push(closed[0]);
    let mut xs: Vec<f32> = Vec::new();
    for py in 0..size {
        let cy = py as f32 + 0.5;
        xs.clear();
        for e in closed.windows(2) {
            let (a, b) = (e[0], e[1]);
            if (a.y <= cy) != (b.y <= cy) {
                xs.push(a.x + (cy - a.y) / (b.y - a.y) * (b.x - a.x));
            }
        }
        xs.sort_by(f32::total_cmp);
        for span in xs.chunks_exact(2) {
            // Pixels whose centre lies inside the span.
            let x0 = (span[0] - 0.5).ceil().max(0.0) as u32;
            let x1 = ((span[1] - 0.5).floor()).min(n - 1.0);
            if x1 < 0.0 {
                continue;
            }
            for px in x0..=x1 as u32 {
                let px = px as usize;
                let xy = from_px(Vec2::new(px as f32 + 0.5, cy));
                img.set(px, py as usize, chromaticity_display_color(xy));
            }
        }
    }

    // Locus outline and the line of purples.
    let outline = [40, 40, 40];
    let px_locus: Vec<Vec2> = locus.iter().map(|&xy| to_px(xy)).collect();
    draw_polyline(&mut img, &px_locus, 1.5, outline);
    draw_line(
        &mut img,
        px_locus[0],
        px_locus[px_locus.len() - 1],
        1.5,
        outline,
        None,
    );

    // Gamut triangles.
    let line_w = (n / 500.0).max(1.2);
    for (i, space) in cfg.gamuts.iter().enumerate() {
        let (rgb, dash) = GAMUT_STYLES[i % GAMUT_STYLES.len()];
        let p = space.primaries_xy().map(to_px);
        for k in 0..3 {
            draw_line(&mut img, p[k], p[(k + 1) % 3], line_w, rgb, dash);
        }
    }

    // Points: one dot per distinct diagram pixel.
    if !cfg.points.is_empty() {
        let mut hit = vec![false; size as usize * size as usize];
        for &xy in &cfg.points {
            let p = to_px(xy);
            if p.is_finite() && p.x >= 0.0 && p.y >= 0.0 && p.x < n && p.y < n {
                hit[p.y as usize * size as usize + p.x as usize] = true;
            }
        }
        let r = (n / 500.0).max(1.0);
        for (i, _) in hit.iter().enumerate().filter(|(_, h)| **h) {
            let c = Vec2::new(
                (i % size as usize) as f32 + 0.5,
                (i / size as usize) as f32 + 0.5,
            );
            draw_disc(&mut img, c, r, [0, 0, 0]);
        }
    }

    // White point.
    if cfg.white_point {
        let c = to_px(D65_XY);
        let r = (n / 160.0).max(2.5);
        draw_disc(&mut img, c, r + 1.2, [0, 0, 0]);
        draw_disc(&mut img, c, r, [255, 255, 255]);
        if cfg.labels {
            draw_text(
                &mut img,
                "D65",
                c + Vec2::new(r + 4.0, 2.0),
                Vec2::new(0.0, 0.0),
                font,
                [0, 0, 0],
            );
        }
    }

    // Wavelength ticks (outward normals) and labels that fit.
    let tick_len = (n / 70.0).max(4.0);
    let centre = to_px(Vec2::new(0.33, 0.33));
    let mut placed: Vec<(Vec2, Vec2)> = Vec::new();
    for &l in &TICKS_NM {
        let (Some(a), Some(b), Some(p)) = (
            spectral_chromaticity(l - 1),
            spectral_chromaticity(l + 1),
            spectral_chromaticity(l),
        ) else {
            continue;
        };
        let p = to_px(p);
        let tangent = (to_px(b) - to_px(a)).normalize_or_zero();
        let mut normal = tangent.perp();
        if normal.dot(p - centre) < 0.0 {
            normal = -normal;
        }
        if l == 380 {
            normal = Vec2::new(-0.6, 0.8).normalize();
        }
        draw_line(&mut img, p, p + normal * tick_len, 1.2, outline, None);
        if cfg.labels {
            let label = l.to_string();
            let at = p + normal * (tick_len + 3.0);
            // Anchor the text on the side facing the tick.
            let anchor = Vec2::new(0.5 - 0.5 * normal.x, 0.5 - 0.5 * normal.y);
            let sz = text_size(&label, font);
            let o = (at - sz * anchor).round();
            let bx = (o, o + sz);
            if placed.iter().all(|&q| !boxes_overlap(q, bx, 1.0)) {
                placed.push(draw_text(&mut img, &label, at, anchor, font, [0, 0, 0]));
            }
        }
    }

    // Frame with ticks and labels on the left and bottom edges.
    let axis = [0, 0, 0];
    let corners = [
        to_px(Vec2::new(X0, Y0)),
        to_px(Vec2::new(X1, Y0)),
        to_px(Vec2::new(X1, Y1)),
        to_px(Vec2::new(X0, Y1)),
    ];
    for k in 0..4 {
        draw_line(&mut img, corners[k], corners[(k + 1) % 4], 1.2, axis, None);
    }
    let t = (n / 110.0).max(3.0);
    for i in 0..=8 {
        let x = i as f32 * 0.1;
        let p = to_px(Vec2::new(x, Y0));
        draw_line(&mut img, p, p + Vec2::new(0.0, t), 1.2, axis, None);
        if cfg.labels {
            let s = format!("{x:.1}");
            draw_text(
                &mut img,
                &s,
                p + Vec2::new(0.0, t + 1.0),
                Vec2::new(0.5, 0.0),
                font,
                axis,
            );
        }
    }
    for i in 0..=9 {
        let y = i as f32 * 0.1;
        let p = to_px(Vec2::new(X0, y));
        draw_line(&mut img, p, p - Vec2::new(t, 0.0), 1.2, axis, None);
        if cfg.labels {
            let s = format!("{y:.1}");
            draw_text(
                &mut img,
                &s,
                p - Vec2::new(t + 3.0, 0.0),
                Vec2::new(1.0, 0.5),
                font,
                axis,
            );
        }
    }
    if cfg.labels {
        let xl = to_px(Vec2::new(0.35, Y0)) + Vec2::new(0.0, t + fh + 2.0);
        draw_text(&mut img, "x", xl, Vec2::new(0.5, 0.0), font, axis);
        let yl =
            to_px(Vec2::new(X0, 0.45)) - Vec2::new(t + 3.0 + 3.5 * text_size("0", font).x, 0.0);
        draw_text(&mut img, "y", yl, Vec2::new(1.0, 0.5), font, axis);

        // Title and legend in the empty upper right.
        let mut at = to_px(Vec2::new(0.79, 0.89));
        draw_text(
            &mut img,
            "CIE 1931 2 deg",
            at,
            Vec2::new(1.0, 0.0),
            font,
            axis,
        );
        at.y += fh * 1.1;
        draw_text(
            &mut img,
            "chromaticity diagram",
            at,
            Vec2::new(1.0, 0.0),
            font,
            axis,
        );
        at.y += fh * 1.6;
        for (i, space) in cfg.gamuts.iter().enumerate() {
            let (rgb, dash) = GAMUT_STYLES[i % GAMUT_STYLES.len()];
            let (lo, _) = draw_text(&mut img, space.name, at, Vec2::new(1.0, 0.0), font, axis);
            let y = lo.y + fh * 0.55;
            let x1 = lo.x - fh * 0.5;
            // White lines get a grey backing so they show on the white background.
            if rgb == [255, 255, 255] {
                draw_line(
                    &mut img,
                    Vec2::new(x1 - 2.5 * fh, y),
                    Vec2::new(x1, y),
                    line_w + 2.0,
                    [150, 150, 150],
                    None,
                );
            }
            draw_line(
                &mut img,
                Vec2::new(x1 - 2.5 * fh, y),
                Vec2::new(x1, y),
                line_w,
                rgb,
                dash,
            );
            at.y += fh * 1.2;
        }
    }
    img
}

/// Averages `f` over 3 × 3 sub-samples of pixel (x, y); `f` returns encoded RGB in [0, 1].
fn supersample(x: u32, y: u32, f: &impl Fn(Vec2) -> Vec3) -> [u8; 3] {
    let mut acc = Vec3::ZERO;
    for j in 0..3 {
        for i in 0..3 {
            let p = Vec2::new(
                x as f32 + (i as f32 + 0.5) / 3.0,
                y as f32 + (j as f32 + 0.5) / 3.0,
            );
            acc += f(p);
        }
    }
    let c = acc / 9.0;
    [unit_to_u8(c.x), unit_to_u8(c.y), unit_to_u8(c.z)]
}

fn paint(img: &mut Rgb8Image, x0: u32, x1: u32, f: impl Fn(Vec2) -> Vec3) {
    for y in 0..img.height {
        for x in x0..x1 {
            let c = supersample(x, y, &f);
            img.set(x as usize, y as usize, c);
        }
    }
}

/// The HSV model picture, `2·size × size` pixels (`size` clamped to
/// [`MIN_PICTURE`]`..=`[`MAX_PICTURE`]) on a mid-grey background: left, the hue wheel at V = 1
/// (hue is the angle counter-clockwise from red at 3 o'clock, S the distance from the centre); right, the hexcone's vertical section through H = 0° (right half)
/// and H = 180° (left half), from black at the bottom apex (V = 0) to the top edge at V = 1 with
/// white in its middle.
#[must_use]
pub fn hsv_model_image(size: u32) -> Rgb8Image {
    let size = size.clamp(MIN_PICTURE, MAX_PICTURE);
    let s = size as f32;
    let font = font_for(size);
    let fh = font.val() as f32;
    let bg = Vec3::splat(0.55);
    let mut img = Rgb8Image::filled(2 * size, size, [140, 140, 140]);
    let wheel_c = Vec2::new(0.5 * s, 0.47 * s);
    let radius = 0.36 * s;
    paint(&mut img, 0, size, |p| {
        let d = p - wheel_c;
        let r = d.length() / radius;
        if r > 1.0 {
            return bg;
        }
        let hue = (-d.y).atan2(d.x).to_degrees();
        hsv_to_rgb(Vec3::new(hue, r, 1.0))
    });
    // Section: apex at the bottom, top edge V = 1.
    let apex = Vec2::new(1.5 * s, 0.86 * s);
    let top_y = 0.12 * s;
    let half_w = 0.38 * s;
    paint(&mut img, size, 2 * size, |p| {
        let v = (apex.y - p.y) / (apex.y - top_y);
        if !(0.0..=1.0).contains(&v) {
            return bg;
        }
        let u = p.x - apex.x;
        let sat = u.abs() / (v * half_w);
        if sat.is_nan() || sat > 1.0 {
            return bg;
        }
        let hue = if u >= 0.0 { 0.0 } else { 180.0 };
        hsv_to_rgb(Vec3::new(hue, sat, v))
    });
    let ink = [0, 0, 0];
    for (deg, name) in [
        (0.0f32, "0 red"),
        (60.0, "60"),
        (120.0, "120 green"),
        (180.0, "180"),
        (240.0, "240 blue"),
        (300.0, "300"),
    ] {
        let dir = Vec2::new(deg.to_radians().cos(), -deg.to_radians().sin());
        let at = wheel_c + dir * (radius + 6.0);
        draw_line(
            &mut img,
            wheel_c + dir * radius,
            wheel_c + dir * (radius + 5.0),
            1.5,
            ink,
            None,
        );
        draw_text(
            &mut img,
            name,
            at,
            Vec2::new(0.5 - 0.5 * dir.x, 0.5 - 0.5 * dir.y),
            font,
            ink,
        );
    }
    draw_text(
        &mut img,
        "hue wheel, V = 1",
        Vec2::new(0.5 * s, s - 0.3 * fh),
        Vec2::new(0.5, 1.0),
        font,
        ink,
    );
    draw_text(
        &mut img,
        "V = 1",
        Vec2::new(apex.x, top_y - 4.0),
        Vec2::new(0.5, 1.0),
        font,
        ink,
    );
    draw_text(
        &mut img,
        "V = 0 (black)",
        Vec2::new(apex.x, apex.y + 4.0),
        Vec2::new(0.5, 0.0),
        font,
        ink,
    );
    draw_text(
        &mut img,
        "H = 0",
        Vec2::new(apex.x + half_w, top_y - 4.0),
        Vec2::new(0.5, 1.0),
        font,
        ink,
    );
    draw_text(
        &mut img,
        "H = 180",
        Vec2::new(apex.x - half_w, top_y - 4.0),
        Vec2::new(0.5, 1.0),
        font,
        ink,
    );
    draw_text(
        &mut img,
        "section H = 180 | 0",
        Vec2::new(1.5 * s, s - 0.3 * fh),
        Vec2::new(0.5, 1.0),
        font,
        ink,
    );
    img
}

/// The CMY / RGB mixing picture, `2·size × size` pixels (`size` clamped to
/// [`MIN_PICTURE`]`..=`[`MAX_PICTURE`]): left, cyan, magenta and yellow dyes as overlapping
/// circles on white (each dye removes one primary, so overlaps are blue, red, green, and black
/// where all three meet); right, red, green and blue lights overlapping on black (overlaps
/// yellow, cyan, magenta and white).
#[must_use]
pub fn cmy_model_image(size: u32) -> Rgb8Image {
    let size = size.clamp(MIN_PICTURE, MAX_PICTURE);
    let s = size as f32;
    let font = font_for(size);
    let fh = font.val() as f32;
    let mut img = Rgb8Image::filled(2 * size, size, [255, 255, 255]);
    let r = 0.22 * s;
    let d = 0.14 * s;
    let centres = |cx: f32| {
        let c = Vec2::new(cx, 0.48 * s);
        [
            c + Vec2::new(0.0, -d),
            c + Vec2::new(-d * 0.866, d * 0.5),
            c + Vec2::new(d * 0.866, d * 0.5),
        ]
    };
    let left = centres(0.5 * s);
    let right = centres(1.5 * s);
    // Dye transmittances and light colours, in the order of the circles (top, lower left, lower right).
    let dyes = [
        Vec3::new(0.0, 1.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 0.0),
    ];
    let lights = [Vec3::X, Vec3::Y, Vec3::Z];
    paint(&mut img, 0, size, |p| {
        let mut c = Vec3::ONE;
        for (k, dye) in dyes.iter().enumerate() {
            if p.distance(left[k]) <= r {
                c *= *dye;
            }
        }
        c
    });
    paint(&mut img, size, 2 * size, |p| {
        let mut c = Vec3::ZERO;
        for (k, light) in lights.iter().enumerate() {
            if p.distance(right[k]) <= r {
                c += *light;
            }
        }
        c.min(Vec3::ONE)
    });
    let dirs = [
        Vec2::new(0.0, -1.0),
        Vec2::new(-0.866, 0.5),
        Vec2::new(0.866, 0.5),
    ];
    for (k, (name, light)) in ["cyan", "magenta", "yellow"]
        .iter()
        .zip(["red", "green", "blue"])
        .enumerate()
    {
        let dir = dirs[k];
        let anchor = Vec2::new(0.5 - 0.5 * dir.x, 0.5 - 0.5 * dir.y);
        let off = dir * (r + d + 4.0);
        draw_text(
            &mut img,
            name,
            left[k] - dir * d + off,
            anchor,
            font,
            [0, 0, 0],
        );
        draw_text(
            &mut img,
            light,
            right[k] - dir * d + off,
            anchor,
            font,
            [255, 255, 255],
        );
    }
    draw_text(
        &mut img,
        "CMY: subtractive (dyes on white)",
        Vec2::new(0.5 * s, s - 0.4 * fh),
        Vec2::new(0.5, 1.0),
        font,
        [0, 0, 0],
    );
    draw_text(
        &mut img,
        "RGB: additive (lights on black)",
        Vec2::new(1.5 * s, s - 0.4 * fh),
        Vec2::new(0.5, 1.0),
        font,
        [255, 255, 255],
    );
    img
}
