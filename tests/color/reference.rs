//! Reference values: the embedded CIE data against the CIE files, illuminants, chromaticity,
//! working-space matrices, HSV and CMYK against analytic answers, and the exhaustive 8-bit round trips.

use std::path::PathBuf;

use glam::{Vec2, Vec3};
use prism_color::observer::{self, CMF_1931_2DEG, CMF_START_NM, D65_SPD, D65_START_NM};
use prism_color::rgb::{self, SRGB_TO_XYZ, XYZ_TO_SRGB};
use prism_color::{CmykConfig, DISPLAY_P3, REC2020, SRGB, cmyk, hsv, spectrum, xyz};

/// `shared/data/cie`, or `None` (with a message) when the shared folder is not there.
fn cie_dir() -> Option<PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared/data/cie"))
        .find(|d| d.is_dir());
    if dir.is_none() {
        println!("skipping: ../shared/data/cie not found (the CIE reference tables live there)");
    }
    dir
}

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn embedded_cmf_equals_cie_file_everywhere() {
    let Some(dir) = cie_dir() else { return };
    let t = observer::load_table(&dir.join("CIE_xyz_1931_2deg.csv")).unwrap();
    assert_eq!(t.len(), CMF_1931_2DEG.len());
    for (row, l) in t.wavelength_nm.iter().enumerate() {
        assert_eq!(*l, CMF_START_NM + row as u32);
        for (c, column) in t.columns.iter().enumerate() {
            assert_eq!(
                CMF_1931_2DEG[row][c], column[row] as f32,
                "row {l} nm column {c}"
            );
        }
    }
    let sum_y: f64 = t.columns[1].iter().sum();
    assert!((sum_y - 106.856917).abs() < 5e-7, "file Σȳ = {sum_y}");
}

#[test]
fn embedded_d65_equals_cie_file_everywhere() {
    let Some(dir) = cie_dir() else { return };
    let t = observer::load_table(&dir.join("CIE_std_illum_D65.csv")).unwrap();
    assert_eq!(t.len(), D65_SPD.len());
    for (row, l) in t.wavelength_nm.iter().enumerate() {
        assert_eq!(*l, D65_START_NM + row as u32);
        assert_eq!(D65_SPD[row], t.columns[0][row] as f32, "{l} nm");
    }
}

#[test]
fn embedded_sum_of_ybar_is_cie_value() {
    let sum: f64 = CMF_1931_2DEG.iter().map(|r| f64::from(r[1])).sum();
    assert!((sum - 106.856917).abs() < 2e-5, "Σȳ = {sum}");
    assert_eq!(observer::cmf_1931_at(555).unwrap().y, 1.0);
    assert!(close(observer::cmf_1931_at(600).unwrap().x, 1.0622, 1e-6));
    assert_eq!(observer::cmf_1931_at(359), None);
    assert_eq!(observer::cmf_1931_at(831), None);
    // Interpolation halfway between rows.
    let a = observer::cmf_1931_at(555).unwrap();
    let b = observer::cmf_1931_at(556).unwrap();
    assert!(
        (observer::cmf_1931(555.5) - (a + b) * 0.5)
            .abs()
            .max_element()
            < 1e-7
    );
    assert_eq!(observer::cmf_1931(f32::NAN), Vec3::ZERO);
}

#[test]
fn illuminant_a_from_planck_matches_cie_table() {
    let a = spectrum::illuminant_a();
    assert!(close(a.value_at(560.0), 100.0, 1e-4));
    let Some(dir) = cie_dir() else { return };
    let t = observer::load_table(&dir.join("CIE_std_illum_A_1nm.csv")).unwrap();
    for (row, l) in t.wavelength_nm.iter().enumerate() {
        let table = t.columns[0][row];
        let ours = f64::from(a.value_at(*l as f32));
        // The table is rounded to 6 significant digits; f32 adds ~6e-8.
        assert!(
            ((ours - table) / table).abs() < 1e-5,
            "{l} nm: {ours} vs {table}"
        );
    }
}

#[test]
fn white_points_of_d65_and_a() {
    // README values by 1 nm summation: D65 X = 95.0471, Z = 108.8829 (Y = 100).
    let d65 = spectrum::illuminant_d65().to_xyz_normalized() * 100.0;
    assert!(
        close(d65.x, 95.0471, 2e-3) && close(d65.z, 108.8829, 2e-3),
        "{d65}"
    );
    let xy = xyz::chromaticity(d65).unwrap();
    assert!(
        close(xy.x, 0.31273, 1e-5) && close(xy.y, 0.32902, 1e-5),
        "{xy}"
    );
    let a = spectrum::illuminant_a().to_xyz_normalized() * 100.0;
    assert!(
        close(a.x, 109.8503, 2e-3) && close(a.z, 35.5849, 2e-3),
        "{a}"
    );
    // The perfect reflector under D65 has Y = 1 and D65's chromaticity.
    let white = spectrum::Spectrum::new(300.0, 10.0, vec![1.0; 60]);
    let r = white.reflectance_to_xyz(&spectrum::illuminant_d65());
    assert!(close(r.y, 1.0, 1e-6) && close(r.x, 0.950471, 2e-5));
}

#[test]
fn blackbody_chromaticities() {
    // Planckian locus: 2856 K ≈ illuminant A's (0.4476, 0.4074) (A uses the older c2 at 2848 K,
    // equivalent to 2856 K with the modern c2); 6504 K ≈ (0.3135, 0.3237) (CIE 015).
    let a = xyz::chromaticity(spectrum::blackbody_xyz(2856.0).unwrap()).unwrap();
    assert!(close(a.x, 0.4476, 2e-4) && close(a.y, 0.4074, 2e-4), "{a}");
    let d = xyz::chromaticity(spectrum::blackbody_xyz(6504.0).unwrap()).unwrap();
    assert!(close(d.x, 0.3135, 3e-4) && close(d.y, 0.3237, 3e-4), "{d}");
    assert!(spectrum::blackbody(0.0).is_none() && spectrum::blackbody(f64::NAN).is_none());
    assert!(spectrum::blackbody_xyz(100.0).is_some());
    assert!(spectrum::blackbody_xyz(1.0e6).is_some());
}

#[test]
fn chromaticity_ignores_luminance_and_xyy_round_trips() {
    let c = Vec3::new(0.3, 0.5, 0.2);
    let xy = xyz::chromaticity(c).unwrap();
    for k in [1e-3f32, 0.5, 7.0, 1e3] {
        let xy2 = xyz::chromaticity(c * k).unwrap();
        assert!((xy - xy2).abs().max_element() < 1e-6);
    }
    assert!(close(xy.x, 0.3, 1e-7) && close(xy.y, 0.5, 1e-7));
    assert!(close(xyz::chromaticity_z(xy), 0.2, 1e-6));
    let back = xyz::xyy_to_xyz(xyz::xyz_to_xyy(c, xyz::D65_XY));
    assert!((back - c).abs().max_element() < 1e-6);
    assert_eq!(xyz::chromaticity(Vec3::ZERO), None);
    assert_eq!(
        xyz::xyz_to_xyy(Vec3::ZERO, xyz::D65_XY),
        Vec3::new(0.3127, 0.3290, 0.0)
    );
    assert_eq!(xyz::xyy_to_xyz(Vec3::new(0.3127, 0.3290, 0.0)), Vec3::ZERO);
}

#[test]
fn spectral_locus_matches_readme() {
    for (l, x, y) in [
        (380, 0.17411, 0.00496),
        (450, 0.15664, 0.01770),
        (500, 0.00817, 0.53842),
        (520, 0.07430, 0.83380),
        (560, 0.37310, 0.62445),
        (600, 0.62704, 0.37249),
        (700, 0.73469, 0.26531),
    ] {
        let xy = xyz::spectral_chromaticity(l).unwrap();
        assert!(close(xy.x, x, 1e-5) && close(xy.y, y, 1e-5), "{l}: {xy}");
    }
}

#[test]
fn dominant_wavelength_and_purity() {
    let w = xyz::D65_XY;
    // Spectral colours are their own dominant wavelength with purity 1.
    for l in [450u32, 480, 500, 520, 550, 580, 600, 650] {
        let d = xyz::dominant_wavelength(xyz::spectral_chromaticity(l).unwrap(), w).unwrap();
        assert!(!d.complementary);
        assert!(close(d.wavelength_nm, l as f32, 0.05), "{l}: {d:?}");
        assert!(close(d.excitation_purity, 1.0, 1e-4), "{l}: {d:?}");
    }
    // Halfway between white and 580 nm: purity 0.5.
    let s = xyz::spectral_chromaticity(580).unwrap();
    let d = xyz::dominant_wavelength(w + (s - w) * 0.5, w).unwrap();
    assert!(close(d.wavelength_nm, 580.0, 0.05) && close(d.excitation_purity, 0.5, 1e-4));
    // A purple: halfway between white and the middle of the line of purples. Its complementary
    // wavelength is where the ray from the purple through white meets the locus (green).
    let p380 = xyz::spectral_chromaticity(380).unwrap();
    let p780 = xyz::spectral_chromaticity(780).unwrap();
    let purple_edge = (p380 + p780) * 0.5;
    let d = xyz::dominant_wavelength(w + (purple_edge - w) * 0.5, w).unwrap();
    assert!(d.complementary, "{d:?}");
    assert!(close(d.excitation_purity, 0.5, 1e-4), "{d:?}");
    assert!((490.0..570.0).contains(&d.wavelength_nm), "{d:?}");
    // The complementary wavelength really is on the far side: white lies between the two.
    let comp = xyz::spectral_chromaticity(d.wavelength_nm.round() as u32).unwrap();
    let a = (purple_edge - w).normalize();
    let b = (comp - w).normalize();
    assert!(a.dot(b) < -0.999, "{a} {b}");
    assert_eq!(xyz::dominant_wavelength(w, w), None);
    assert_eq!(xyz::dominant_wavelength(Vec2::NAN, w), None);
}

#[test]
fn srgb_matrix_matches_iec_61966_2_1() {
    let iec = [
        [0.4124, 0.3576, 0.1805],
        [0.2126, 0.7152, 0.0722],
        [0.0193, 0.1192, 0.9505],
    ];
    for (r, row) in iec.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            let m = SRGB_TO_XYZ.col(c)[r];
            assert!(close(m, v, 5e-5), "[{r}][{c}] {m} vs {v}");
        }
    }
    // Primaries and white.
    for (rgb, x, y) in [
        (Vec3::X, 0.64, 0.33),
        (Vec3::Y, 0.30, 0.60),
        (Vec3::Z, 0.15, 0.06),
        (Vec3::ONE, 0.3127, 0.3290),
    ] {
        let xy = xyz::chromaticity(SRGB_TO_XYZ * rgb).unwrap();
        assert!(close(xy.x, x, 1e-6) && close(xy.y, y, 1e-6), "{rgb}: {xy}");
    }
    assert!(close((SRGB_TO_XYZ * Vec3::ONE).y, 1.0, 1e-6));
    let id = XYZ_TO_SRGB * SRGB_TO_XYZ;
    assert!(id.abs_diff_eq(glam::Mat3::IDENTITY, 1e-6));
}

#[test]
fn wide_gamut_spaces_have_their_primaries() {
    for space in [DISPLAY_P3, REC2020] {
        let m = space.rgb_to_xyz();
        let p = space.primaries_xy();
        for (k, e) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
            let xy = xyz::chromaticity(m * e).unwrap();
            assert!((xy - p[k]).abs().max_element() < 1e-6, "{}", space.name);
        }
        assert!(close((m * Vec3::ONE).y, 1.0, 1e-6));
        assert!((space.xyz_to_rgb() * m).abs_diff_eq(glam::Mat3::IDENTITY, 1e-5));
    }
    // Rec. 2020 luminance coefficients (ITU-R BT.2020: 0.2627, 0.6780, 0.0593).
    let y = REC2020.rgb_to_xyz().row(1);
    assert!(close(y.x, 0.2627, 1e-4) && close(y.y, 0.6780, 1e-4) && close(y.z, 0.0593, 1e-4));
    assert_eq!(SRGB.white_xy(), xyz::D65_XY);
}

#[test]
fn srgb_transfer_function() {
    assert_eq!(rgb::srgb_encode(0.0), 0.0);
    assert!(close(rgb::srgb_encode(1.0), 1.0, 1e-6));
    assert!(close(rgb::srgb_encode(0.0031308), 0.04045, 1e-6));
    assert!(close(rgb::srgb_encode(0.18), 0.461356, 1e-5));
    assert!(close(rgb::srgb_decode(0.5), 0.214041, 1e-6));
    assert!(close(
        rgb::srgb_decode(rgb::srgb_encode(-0.25)),
        -0.25,
        1e-6
    ));
    assert!(close(rgb::srgb8_to_linear(128), 0.215861, 1e-6));
    assert_eq!(rgb::srgb8_to_linear(255), 1.0);
    assert_eq!(rgb::srgb8_to_linear(0), 0.0);
}

fn exact_code(x: f32) -> u8 {
    let x = f64::from(x).clamp(0.0, 1.0);
    (rgb::srgb_encode_f64(x) * 255.0).round() as u8
}

#[test]
fn linear_to_srgb8_is_exact_at_every_threshold() {
    // The code changes only at the 255 thresholds; check the floats on both sides of each, and
    // every code's own linear value.
    for k in 0..255u32 {
        let t = rgb::srgb8_to_linear(k as u8);
        assert_eq!(rgb::linear_to_srgb8(t), k as u8);
        let mid = {
            let e = (f64::from(k) + 0.5) / 255.0;
            (if e <= 0.04045 {
                e / 12.92
            } else {
                ((e + 0.055) / 1.055).powf(2.4)
            }) as f32
        };
        let mut x = mid;
        for _ in 0..4 {
            x = f32::from_bits(x.to_bits() - 1);
        }
        for _ in 0..9 {
            assert_eq!(rgb::linear_to_srgb8(x), exact_code(x), "x = {x:e}");
            x = f32::from_bits(x.to_bits() + 1);
        }
    }
    for x in [
        -1.0,
        -0.0,
        0.0,
        1e-30,
        1.0,
        1.0000001,
        2.0,
        f32::INFINITY,
        f32::NAN,
    ] {
        let want = if x.is_nan() { 0 } else { exact_code(x) };
        assert_eq!(rgb::linear_to_srgb8(x), want, "{x}");
    }
    // A dense sweep of the whole [0, 1] range (every 97th float above 1e-6).
    let mut bits = 1e-6f32.to_bits();
    while bits <= 1.0f32.to_bits() {
        let x = f32::from_bits(bits);
        assert_eq!(rgb::linear_to_srgb8(x), exact_code(x), "x = {x:e}");
        bits += 97;
    }
}

/// Runs `f` over all 2^24 sRGB colours in chunks of 65,536 on a few threads.
fn all_colours(f: impl Fn(&[u8], &mut [u8]) + Sync) {
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(8);
    std::thread::scope(|s| {
        for t in 0..threads {
            let f = &f;
            s.spawn(move || {
                let mut src = vec![0u8; 65536 * 3];
                let mut dst = vec![0u8; 65536 * 3];
                for hi in (t..256).step_by(threads) {
                    for (i, px) in src.chunks_exact_mut(3).enumerate() {
                        px.copy_from_slice(&[hi as u8, (i >> 8) as u8, i as u8]);
                    }
                    f(&src, &mut dst);
                    if src != dst {
                        let i = src.iter().zip(&dst).position(|(a, b)| a != b).unwrap() / 3;
                        panic!(
                            "{:?} came back as {:?}",
                            &src[i * 3..i * 3 + 3],
                            &dst[i * 3..i * 3 + 3]
                        );
                    }
                }
            });
        }
    });
}

#[test]
fn all_srgb8_colours_round_trip_through_xyz() {
    all_colours(|src, dst| {
        let mut lin = rgb::RgbPlanes::new(256, 256);
        let mut xyz = rgb::RgbPlanes::new(256, 256);
        rgb::srgb8_to_linear_planes(src, lin.planes_mut());
        rgb::linear_srgb_to_xyz_planes(lin.planes(), xyz.planes_mut());
        rgb::xyz_to_linear_srgb_planes(xyz.planes(), lin.planes_mut());
        rgb::linear_planes_to_srgb8(lin.planes(), dst);
    });
}

#[test]
fn all_srgb8_colours_round_trip_through_hsv() {
    all_colours(|src, dst| {
        let mut rgbp = rgb::RgbPlanes::new(256, 256);
        let mut hsvp = rgb::RgbPlanes::new(256, 256);
        hsv::srgb8_to_hsv_planes(src, hsvp.planes_mut());
        // The fused path equals the two-step one bit for bit.
        let mut two_step = rgb::RgbPlanes::new(256, 256);
        rgb::srgb8_to_unit_planes(src, rgbp.planes_mut());
        hsv::rgb_to_hsv_planes(rgbp.planes(), two_step.planes_mut());
        assert!(two_step == hsvp);
        assert!(hsvp.r.iter().all(|h| (0.0..360.0).contains(h)));
        assert!(hsvp.g.iter().all(|s| (0.0..=1.0).contains(s)));
        hsv::hsv_to_rgb_planes(hsvp.planes(), rgbp.planes_mut());
        rgb::unit_planes_to_srgb8(rgbp.planes(), dst);
    });
}

#[test]
fn planes_agree_with_single_values() {
    let src: Vec<u8> = (0..300u32).map(|i| (i * 37 % 256) as u8).collect();
    let lin = rgb::RgbPlanes::from_srgb8(10, 10, &src);
    let mut x = rgb::RgbPlanes::new(10, 10);
    rgb::linear_srgb_to_xyz_planes(lin.planes(), x.planes_mut());
    for i in 0..100 {
        let want = rgb::linear_srgb_to_xyz(lin.get(i));
        assert!((x.get(i) - want).abs().max_element() < 1e-6);
    }
    assert_eq!(lin.to_srgb8(), src);
}

#[test]
fn hsv_reference_values() {
    let check = |rgb: Vec3, want: Vec3| {
        let got = hsv::rgb_to_hsv(rgb);
        assert!(
            (got - want).abs().max_element() < 1e-5,
            "{rgb} → {got}, want {want}"
        );
        let back = hsv::hsv_to_rgb(want);
        assert!(
            (back - rgb).abs().max_element() < 1e-5,
            "{want} → {back}, want {rgb}"
        );
    };
    check(Vec3::X, Vec3::new(0.0, 1.0, 1.0));
    check(Vec3::Y, Vec3::new(120.0, 1.0, 1.0));
    check(Vec3::Z, Vec3::new(240.0, 1.0, 1.0));
    check(Vec3::new(1.0, 1.0, 0.0), Vec3::new(60.0, 1.0, 1.0));
    check(Vec3::new(0.0, 1.0, 1.0), Vec3::new(180.0, 1.0, 1.0));
    check(Vec3::new(1.0, 0.0, 1.0), Vec3::new(300.0, 1.0, 1.0));
    check(Vec3::new(1.0, 0.5, 0.0), Vec3::new(30.0, 1.0, 1.0));
    check(Vec3::new(0.5, 0.25, 0.25), Vec3::new(0.0, 0.5, 0.5));
    // Achromatic colours have S = 0 (and H = 0).
    for v in [0.0, 0.3, 1.0] {
        check(Vec3::splat(v), Vec3::new(0.0, 0.0, v));
    }
    // Hue wraps: just below red (b slightly above g) is just below 360, never 360.
    let h = hsv::rgb_to_hsv(Vec3::new(1.0, 0.0, 1e-3)).x;
    assert!(close(h, 359.94, 1e-3), "{h}");
    // A hue a hair below 360° rounds to 360 in f32 and must wrap to 0, never be 360.
    let h = hsv::rgb_to_hsv(Vec3::new(1.0, 0.0, 1e-7)).x;
    assert!(h == 0.0 || (h < 360.0 && h > 359.99), "{h}");
    assert_eq!(hsv::wrap_hue(360.0), 0.0);
    assert_eq!(hsv::wrap_hue(-1e-7), 0.0);
    assert!(close(hsv::wrap_hue(-30.0), 330.0, 1e-5));
    assert!(close(hsv::wrap_hue(725.0), 5.0, 1e-4));
    let a = hsv::hsv_to_rgb(Vec3::new(360.0, 1.0, 1.0));
    let b = hsv::hsv_to_rgb(Vec3::new(0.0, 1.0, 1.0));
    let c = hsv::hsv_to_rgb(Vec3::new(-1e-6, 1.0, 1.0));
    assert!((a - b).abs().max_element() < 1e-6 && (c - b).abs().max_element() < 1e-5);
}

#[test]
fn cmy_and_cmyk() {
    let orange = Vec3::new(1.0, 0.5, 0.0);
    assert_eq!(cmyk::rgb_to_cmy(orange), Vec3::new(0.0, 0.5, 1.0));
    // Textbook full GCR: K = min(C, M, Y), C' = C − K.
    let grey_red = Vec3::new(0.8, 0.4, 0.4); // CMY (0.2, 0.6, 0.6)
    let full = cmyk::rgb_to_cmyk(grey_red, &CmykConfig::default());
    for (a, b) in full.iter().zip([0.0, 0.4, 0.4, 0.2]) {
        assert!(close(*a, b, 1e-6), "{full:?}");
    }
    // Half black generation, no under-colour removal.
    let cfg = CmykConfig {
        black_generation: 0.5,
        under_color_removal: 0.0,
    };
    let half = cmyk::rgb_to_cmyk(grey_red, &cfg);
    for (a, b) in half.iter().zip([0.2, 0.6, 0.6, 0.1]) {
        assert!(close(*a, b, 1e-6), "{half:?}");
    }
    assert_eq!(
        cmyk::rgb_to_cmyk(Vec3::ZERO, &CmykConfig::default()),
        [0.0, 0.0, 0.0, 1.0]
    );
    assert_eq!(
        cmyk::rgb_to_cmyk(Vec3::ONE, &CmykConfig::default()),
        [0.0, 0.0, 0.0, 0.0]
    );
    // Round trips for several configurations, and planes agree with values.
    for (bg, ucr) in [(1.0, 1.0), (0.5, 0.0), (0.7, 0.3), (0.0, 1.0)] {
        let cfg = CmykConfig {
            black_generation: bg,
            under_color_removal: ucr,
        };
        for rgb in [orange, grey_red, Vec3::new(0.1, 0.9, 0.3)] {
            let back = cmyk::cmyk_to_rgb(cmyk::rgb_to_cmyk(rgb, &cfg), &cfg);
            assert!((back - rgb).abs().max_element() < 1e-6);
        }
        let src = [vec![0.8f32, 0.1], vec![0.4f32, 0.9], vec![0.4f32, 0.3]];
        let mut out = [vec![0.0f32; 2], vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]];
        let [o0, o1, o2, o3] = &mut out;
        cmyk::rgb_to_cmyk_planes([&src[0], &src[1], &src[2]], [o0, o1, o2, o3], &cfg);
        for i in 0..2 {
            let v = cmyk::rgb_to_cmyk(Vec3::new(src[0][i], src[1][i], src[2][i]), &cfg);
            for c in 0..4 {
                assert_eq!(out[c][i], v[c]);
            }
        }
    }
}

#[test]
fn loader_reports_malformed_tables() {
    use prism_color::observer::{DataError, read_table};
    let ok = read_table("360,1,2\r\n361,3,4\r\n\r\n".as_bytes()).unwrap();
    assert_eq!(ok.wavelength_nm, vec![360, 361]);
    assert_eq!(ok.value_at(1, 361), Some(4.0));
    assert!(matches!(read_table("".as_bytes()), Err(DataError::Empty)));
    assert!(matches!(
        read_table("360,1,2\n361,3\n".as_bytes()),
        Err(DataError::FieldCount { line: 2, .. })
    ));
    assert!(matches!(
        read_table("360,x,2\n".as_bytes()),
        Err(DataError::BadNumber {
            line: 1,
            field: 2,
            ..
        })
    ));
    assert!(matches!(
        read_table("361,1\n360,1\n".as_bytes()),
        Err(DataError::NotIncreasing { line: 2, .. })
    ));
    assert!(matches!(
        observer::load_table(std::path::Path::new("/nonexistent/cie.csv")),
        Err(DataError::Io(_))
    ));
}
