//! The colour-value parser and the pictures.

use glam::{Vec2, Vec3};
use prism_color::parse::{ColorForm, ColorValue, ParseError, parse_color};
use prism_color::raster::{self, DiagramConfig};
use prism_color::{DISPLAY_P3, REC2020, SRGB, xyz};

fn resolve(text: &str) -> prism_color::ResolvedColor {
    parse_color(text)
        .unwrap_or_else(|e| panic!("{text}: {e}"))
        .resolve()
}

#[test]
fn hex_and_srgb_forms_agree() {
    assert_eq!(
        parse_color("#ff8000").unwrap(),
        ColorValue::Srgb(Vec3::new(1.0, 128.0 / 255.0, 0.0))
    );
    assert_eq!(
        parse_color("  #FF8000 ").unwrap(),
        parse_color("srgb:255, 128, 0").unwrap()
    );
    assert_eq!(
        parse_color("#f80").unwrap(),
        parse_color("#ff8800").unwrap()
    );
    let c = resolve("#ff8000");
    assert_eq!(c.form(ColorForm::Srgb8), vec![255.0, 128.0, 0.0]);
    let hsv = c.form(ColorForm::Hsv);
    assert!(
        (hsv[0] - 30.117647).abs() < 1e-3 && hsv[1] == 1.0 && hsv[2] == 1.0,
        "{hsv:?}"
    );
    assert_eq!(c.form(ColorForm::Cmy), vec![0.0, 1.0 - 128.0 / 255.0, 1.0]);
}

#[test]
fn white_is_d65_with_y_one() {
    for text in [
        "#ffffff",
        "srgb:255,255,255",
        "linear:1,1,1",
        "hsv:0,0,1",
        "cmy:0,0,0",
        "cmyk:0,0,0,0",
    ] {
        let c = resolve(text);
        let x = c.form(ColorForm::Xyz);
        assert!(
            (x[0] - 0.950456).abs() < 1e-4
                && (x[1] - 1.0).abs() < 1e-5
                && (x[2] - 1.089058).abs() < 1e-4,
            "{text}: {x:?}"
        );
        let xyy = c.form(ColorForm::Xyy);
        assert!(
            (xyy[0] - 0.3127).abs() < 1e-5 && (xyy[1] - 0.3290).abs() < 1e-5,
            "{text}"
        );
        assert!(c.form(ColorForm::Dominant).is_empty());
        assert_eq!(c.form(ColorForm::Srgb8), vec![255.0; 3], "{text}");
    }
    let back = resolve("xyz:0.950456,1,1.089058").form(ColorForm::Srgb8);
    assert_eq!(back, vec![255.0; 3]);
    let back = resolve("xyy:0.3127,0.3290,1").form(ColorForm::Srgb8);
    assert_eq!(back, vec![255.0; 3]);
}

#[test]
fn spectral_and_blackbody_values() {
    let c = resolve("nm:580");
    assert!(!c.in_srgb_gamut());
    let d = c.form(ColorForm::Dominant);
    assert!(
        (d[0] - 580.0).abs() < 0.05 && (d[1] - 1.0).abs() < 1e-3 && d[2] == 0.0,
        "{d:?}"
    );
    let y = c.form(ColorForm::Xyz)[1];
    assert!(
        (y - 0.87).abs() < 1e-6,
        "ȳ(580) = 0.870 in the CIE table, got {y}"
    );
    // A 6504 K blackbody is near D65's chromaticity and Y = 1.
    let k = resolve("k:6504").form(ColorForm::Xyy);
    assert!(
        (k[0] - 0.3135).abs() < 5e-4 && (k[1] - 0.3237).abs() < 5e-4 && (k[2] - 1.0).abs() < 1e-5,
        "{k:?}"
    );
    // A purple has a complementary dominant wavelength.
    let p = resolve("#ff00ff").form(ColorForm::Dominant);
    assert_eq!(p[2], 1.0, "{p:?}");
}

#[test]
fn every_form_is_finite_for_extreme_inputs() {
    for text in [
        "xyz:0,0,0",
        "xyz:1000000,0,0",
        "nm:360",
        "nm:830",
        "k:100",
        "k:1000000",
        "linear:-5,2,1000000",
        "xyy:0,1,0",
        "xyy:0.2,0.000001,1",
        "hsv:-720,1,1",
        // A subnormal chroma: its reciprocal overflowed to a NaN hue.
        "xyz:1e-45,0,0",
        "linear:1e-39,0,0",
    ] {
        let c = resolve(text);
        for f in ColorForm::ALL {
            assert!(
                c.form(f).iter().all(|v| v.is_finite()),
                "{text} {f:?}: {:?}",
                c.form(f)
            );
        }
    }
}

#[test]
fn malformed_values_are_errors_not_panics() {
    type Check = fn(&ParseError) -> bool;
    let cases: &[(&str, Check)] = &[
        ("", |e| matches!(e, ParseError::Empty)),
        ("   ", |e| matches!(e, ParseError::Empty)),
        ("#12345", |e| matches!(e, ParseError::BadHex(_))),
        ("#gg0000", |e| matches!(e, ParseError::BadHex(_))),
        ("#ééé", |e| matches!(e, ParseError::BadHex(_))),
        ("rgb(1,2,3)", |e| matches!(e, ParseError::UnknownForm(_))),
        ("lab:50,0,0", |e| matches!(e, ParseError::UnknownForm(_))),
        ("srgb:1,2", |e| {
            matches!(
                e,
                ParseError::WrongCount {
                    expected: 3,
                    found: 2,
                    ..
                }
            )
        }),
        ("srgb:", |e| {
            matches!(e, ParseError::WrongCount { found: 0, .. })
        }),
        ("srgb:1,2,x", |e| matches!(e, ParseError::BadNumber { .. })),
        ("srgb:1,2,256", |e| {
            matches!(e, ParseError::OutOfRange { .. })
        }),
        ("linear:nan,0,0", |e| {
            matches!(e, ParseError::BadNumber { .. })
        }),
        ("linear:inf,0,0", |e| {
            matches!(e, ParseError::BadNumber { .. })
        }),
        ("linear:1e30,0,0", |e| {
            matches!(e, ParseError::BadNumber { .. })
        }),
        ("hsv:0,1.5,1", |e| {
            matches!(e, ParseError::OutOfRange { .. })
        }),
        ("xyz:-1,0,0", |e| matches!(e, ParseError::OutOfRange { .. })),
        // X = x·Y/y would be infinite.
        ("xyy:0,1e-45,1000000", |e| {
            matches!(e, ParseError::OutOfRange { what: "Y / y", .. })
        }),
        ("xyy:0.3,0,1", |e| {
            matches!(e, ParseError::OutOfRange { .. })
        }),
        ("xyy:0.8,0.8,1", |e| {
            matches!(e, ParseError::OutOfRange { .. })
        }),
        ("cmyk:0,0,0", |e| {
            matches!(e, ParseError::WrongCount { expected: 4, .. })
        }),
        ("nm:900", |e| matches!(e, ParseError::OutOfRange { .. })),
        ("k:0", |e| matches!(e, ParseError::OutOfRange { .. })),
        ("k:-6500", |e| matches!(e, ParseError::OutOfRange { .. })),
    ];
    for (text, is_expected) in cases {
        let e = parse_color(text).expect_err(text);
        assert!(is_expected(&e), "{text}: {e:?}");
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn output_form_names() {
    assert_eq!(
        ColorForm::parse_list("hsv, XYZ,xyy").unwrap(),
        vec![ColorForm::Hsv, ColorForm::Xyz, ColorForm::Xyy]
    );
    assert_eq!(ColorForm::parse("hex").unwrap(), ColorForm::Srgb8);
    assert!(matches!(
        ColorForm::parse("lab"),
        Err(ParseError::UnknownOutputForm(_))
    ));
    for f in ColorForm::ALL {
        assert_eq!(ColorForm::parse(f.name()).unwrap(), f);
    }
}

#[test]
fn diagram_colours_inside_and_background_outside() {
    // Inside the sRGB triangle the hue is exact: sRGB's green primary is pure green.
    assert_eq!(
        raster::chromaticity_display_color(Vec2::new(0.30, 0.60)),
        [0, 255, 0]
    );
    assert_eq!(
        raster::chromaticity_display_color(xyz::D65_XY),
        [255, 255, 255]
    );
    let cfg = DiagramConfig {
        size: 400,
        gamuts: vec![SRGB, DISPLAY_P3, REC2020],
        points: vec![Vec2::new(0.45, 0.41); 1000],
        ..DiagramConfig::default()
    };
    let img = raster::chromaticity_diagram(&cfg);
    assert_eq!(
        (img.width, img.height, img.data.len()),
        (400, 400, 400 * 400 * 3)
    );
    let mut inside_saturated = 0;
    let mut white = 0;
    for px in img.data.chunks_exact(3) {
        if px == [255, 255, 255] {
            white += 1;
        }
        if px.iter().max().unwrap() - px.iter().min().unwrap() > 200 {
            inside_saturated += 1;
        }
    }
    // The horseshoe covers roughly a third of the frame, the rest is (mostly white) background.
    assert!(inside_saturated > 20_000, "{inside_saturated}");
    assert!(white > 50_000, "{white}");
    // Top-left corner of the frame lies outside the locus: background.
    assert_eq!(img.pixel(2, 2), [255, 255, 255]);
    // Same input, same picture.
    assert_eq!(raster::chromaticity_diagram(&cfg), img);
}

#[test]
fn model_pictures_have_the_right_colours() {
    let size = 200;
    let hsv = raster::hsv_model_image(size);
    assert_eq!((hsv.width, hsv.height), (400, 200));
    // Wheel centre is white (S = 0, V = 1); a point right of centre is red-ish.
    let c = hsv.pixel(100, 94);
    assert!(c.iter().all(|&v| v > 240), "{c:?}");
    let r = hsv.pixel(160, 94);
    assert!(r[0] > 240 && r[1] < 140 && r[2] < 140, "{r:?}");
    // Section apex (bottom) is black.
    let a = hsv.pixel(300, 168);
    assert!(a.iter().all(|&v| v < 20), "{a:?}");

    let cmy = raster::cmy_model_image(size);
    // Centre of the subtractive figure (all three dyes) is black; of the additive one, white.
    assert_eq!(cmy.pixel(100, 96), [0, 0, 0]);
    assert_eq!(cmy.pixel(300, 96), [255, 255, 255]);
    // Corners: white paper, black room.
    assert_eq!(cmy.pixel(5, 5), [255, 255, 255]);
    assert_eq!(cmy.pixel(395, 5), [0, 0, 0]);
}

/// Gamut primaries far outside the diagram (or not finite) draw only what meets the picture:
/// the line loops once ran over the segment's whole box, billions of pixels for a primary at
/// 10⁶. Text placed far off the image (or at infinity) draws nothing.
#[test]
fn far_off_primaries_and_text_draw_only_what_meets_the_picture() {
    let far = prism_color::RgbSpace {
        name: "far",
        red: [1e6, 0.3],
        green: [-1e30, 0.3],
        blue: [f64::NAN, f64::INFINITY],
        white: [0.3, 0.3],
    };
    let cfg = |gamuts| DiagramConfig {
        size: 96,
        gamuts,
        labels: false,
        ..DiagramConfig::default()
    };
    let with = raster::chromaticity_diagram(&cfg(vec![far]));
    let without = raster::chromaticity_diagram(&cfg(Vec::new()));
    assert_eq!((with.width, with.height), (96, 96));
    // The red–green segment crosses the picture; the segments to the NaN blue are not drawn.
    assert_ne!(
        with, without,
        "the visible part of the red–green segment is drawn"
    );

    let mut img = raster::Rgb8Image::filled(32, 16, [0, 0, 0]);
    for at in [
        Vec2::new(3e9, 0.0),
        Vec2::new(-3e9, 5.0),
        Vec2::new(0.0, f32::INFINITY),
        Vec2::new(f32::NAN, 0.0),
    ] {
        img.text("far", at, Vec2::ZERO, 16, [255, 255, 255]);
    }
    assert!(img.data.iter().all(|&b| b == 0), "nothing drawn");
    img.text("A", Vec2::new(1.0, 0.0), Vec2::ZERO, 16, [255, 255, 255]);
    assert!(
        img.data.iter().any(|&b| b > 0),
        "text on the image is drawn"
    );
}

/// `from_srgb8` checks the bytes before it allocates the planes: a 10⁵ × 10⁵ size with an empty
/// slice is the documented panic, not 120 GB asked for first.
#[test]
#[should_panic(expected = "plane lengths must match the pixel count")]
fn from_srgb8_checks_the_length_before_allocating() {
    let _ = prism_color::RgbPlanes::from_srgb8(100_000, 100_000, &[]);
}
