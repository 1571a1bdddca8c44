//! prism-color's conversions as the pipeline uses them (linear planes → 8-bit sRGB).

use prism_color::rgb::{self, RgbPlanes};

#[test]
fn image_planes_encode_to_exact_srgb8() {
    // A grey ramp of linear values whose 8-bit codes are known: 0.5 linear is code 188
    // (255 · encode(0.5) = 187.52), 0.215861 (decode(128/255)) is code 128.
    let mut img = RgbPlanes::new(3, 1);
    img.r = vec![0.0, 0.5, 1.0];
    img.g = vec![0.0, 0.215_861, 1.0];
    img.b = vec![0.0, 0.002, 1.0];
    let bytes = img.to_srgb8();
    assert_eq!(bytes, vec![0, 0, 0, 188, 128, 7, 255, 255, 255]);
    // 0.002 linear → 12.92 · 0.002 · 255 = 6.59 → 7.
    assert_eq!(rgb::linear_to_srgb8(0.002), 7);
}
