//! Colour, through the root package: prism-color's conversions as the pipeline uses them (linear
//! planes → 8-bit sRGB), and the CIE data the crate embeds against `shared/data/cie`.

use std::path::PathBuf;

use prism_color::observer::{self, CMF_1931_2DEG};
use prism_color::rgb::{self, RgbPlanes};

#[test]
fn embedded_observer_matches_shared_cie_file() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/cie");
    if !dir.is_dir() {
        println!("skipped: {} not found", dir.display());
        return;
    }
    let t = observer::load_table(&dir.join("CIE_xyz_1931_2deg.csv")).expect("read the CIE file");
    assert_eq!(t.len(), CMF_1931_2DEG.len());
    for (row, cmf) in CMF_1931_2DEG.iter().enumerate() {
        for (c, column) in t.columns.iter().enumerate() {
            assert_eq!(cmf[c], column[row] as f32, "{} nm", t.wavelength_nm[row]);
        }
    }
    let sum: f64 = t.columns[1].iter().sum();
    assert!((sum - 106.856917).abs() < 5e-7);
}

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
