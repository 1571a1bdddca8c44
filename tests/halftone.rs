//! Halftoning tests: exact matrices, mean tone preserved (in coverage, i.e. sRGB-encoded, space),
//! filtered PSNR comparisons measured, CMYK separations recombining.

use glam::Vec3;
use prism_color::CmykConfig;
use prism_core::{FrameSize, Image};
use prism_shade::halftone::{
    self, HalftoneConfig, Ink, Inks, Kernel, Method, Spot, blue_noise, ordered, quality,
};

const N: usize = 256;

fn mean(p: &[f32]) -> f32 {
    (p.iter().map(|&v| f64::from(v)).sum::<f64>() / p.len() as f64) as f32
}

fn flat(c: f32) -> Vec<f32> {
    vec![c; N * N]
}

/// A horizontal coverage ramp 0 → 1.
fn gradient(w: usize, h: usize) -> Vec<f32> {
    (0..w * h)
        .map(|i| (i % w) as f32 / (w - 1) as f32)
        .collect()
}

fn write_plane_png(name: &str, dots: &[f32], w: usize, h: usize) {
    let dir = std::env::temp_dir().join("prism-shade");
    std::fs::create_dir_all(&dir).unwrap();
    let buf: Vec<u8> = dots
        .iter()
        .map(|&d| if d > 0.5 { 0 } else { 255 })
        .collect();
    let path = dir.join(name);
    image::save_buffer(&path, &buf, w as u32, h as u32, image::ColorType::L8).unwrap();
    println!("wrote {}", path.display());
}

fn write_image_png(name: &str, image: &Image) {
    let dir = std::env::temp_dir().join("prism-shade");
    std::fs::create_dir_all(&dir).unwrap();
    let mut buf = vec![0u8; image.size().pixels() * 3];
    prism_color::rgb::linear_planes_to_srgb8([&image.r, &image.g, &image.b], &mut buf);
    let path = dir.join(name);
    image::save_buffer(
        &path,
        &buf,
        image.width(),
        image.height(),
        image::ColorType::Rgb8,
    )
    .unwrap();
    println!("wrote {}", path.display());
}

#[test]
fn bayer_4x4_is_exact() {
    assert_eq!(
        ordered::bayer_matrix(2),
        vec![0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5]
    );
    assert_eq!(ordered::bayer_matrix(1), vec![0, 2, 3, 1]);
    assert_eq!(ordered::bayer_matrix(0), vec![0]);
}

#[test]
fn bayer_matrices_are_permutations() {
    for k in 0..=7 {
        let mut m = ordered::bayer_matrix(k);
        assert_eq!(m.len(), 1 << (2 * k));
        m.sort_unstable();
        assert!(
            m.iter().enumerate().all(|(i, &v)| v as usize == i),
            "order {k}"
        );
    }
}

#[test]
fn blue_noise_array_is_a_deterministic_permutation() {
    let a = blue_noise::void_and_cluster(32, 1.5, 9);
    let b = blue_noise::void_and_cluster(32, 1.5, 9);
    assert_eq!(a, b);
    let mut s = a.clone();
    s.sort_unstable();
    assert!(s.iter().enumerate().all(|(i, &v)| v as usize == i));
    assert_eq!(blue_noise::thresholds_64().len(), 64 * 64);
}

fn levels() -> impl Iterator<Item = f32> {
    (0..=40)
        .map(|i| i as f32 / 40.0)
        .chain([0.013, 0.333, 0.5001, 0.777, 0.991])
}

#[test]
fn ordered_dither_preserves_flat_field_mean_within_half_a_level() {
    for order in 1..=4 {
        let n2 = (1u32 << (2 * order)) as f32;
        let method = Method::Bayer { order };
        for c in levels() {
            let dots = halftone::screen_plane(&flat(c), N, N, &method, 0.0, true);
            let err = (mean(&dots) - c).abs();
            assert!(
                err <= 0.5 / n2 + 1e-6,
                "bayer {order}: c = {c}, mean {}",
                mean(&dots)
            );
        }
    }
    for c in levels() {
        let dots = halftone::screen_plane(&flat(c), N, N, &Method::BlueNoise, 0.0, true);
        let err = (mean(&dots) - c).abs();
        assert!(
            err <= 0.5 / 4096.0 + 1e-6,
            "blue noise: c = {c}, mean {}",
            mean(&dots)
        );
    }
}

#[test]
fn error_diffusion_preserves_flat_field_mean_within_half_a_percent() {
    let mut worst = 0f32;
    for kernel in [
        Kernel::FloydSteinberg,
        Kernel::JarvisJudiceNinke,
        Kernel::Stucki,
    ] {
        for serpentine in [true, false] {
            let method = Method::ErrorDiffusion { kernel, serpentine };
            for c in levels() {
                let dots = halftone::screen_plane(&flat(c), N, N, &method, 0.0, true);
                let err = (mean(&dots) - c).abs();
                worst = worst.max(err);
                assert!(
                    err < 0.005,
                    "{kernel:?} serpentine {serpentine}: c = {c}, mean {}",
                    mean(&dots)
                );
            }
        }
    }
    println!("error diffusion: worst |mean − c| = {worst}");
}

#[test]
fn am_screen_preserves_flat_field_mean() {
    for spot in [Spot::Euclidean, Spot::Round] {
        for (cell, angle) in [
            (8.0, 45.0),
            (8.0, 15.0),
            (8.0, 75.0),
            (8.0, 0.0),
            (6.0, 0.0),
            (6.0, 45.0),
            (12.5, 75.0),
            (16.0, 45.0),
            (4.0, 15.0),
        ] {
            let method = Method::Am { cell, spot };
            let mut worst = 0f32;
            for c in levels() {
                let dots = halftone::screen_plane(&flat(c), N, N, &method, angle, true);
                let err = (mean(&dots) - c).abs();
                worst = worst.max(err);
                // A screen samples each cell at about cell² pixel centres, so the tone is
                // quantised to about one pixel per cell.
                let tol = (1.0 / (cell * cell)).max(0.01);
                assert!(
                    err < tol,
                    "{spot:?} cell {cell} angle {angle}: c = {c}, mean {}",
                    mean(&dots)
                );
            }
            println!("AM {spot:?} cell {cell} angle {angle}: worst |mean − c| = {worst}");
        }
    }
}

/// Filtered PSNR of a gradient, measured (not assumed) for each method.
fn gradient_psnr(method: &Method, angle: f32, sigma: f32) -> f32 {
    let g = gradient(N, N);
    let dots = halftone::screen_plane(&g, N, N, method, angle, true);
    quality::filtered_psnr(&g, &dots, N, N, sigma)
}

#[test]
fn filtered_psnr_measurements() {
    let sigma = 2.0;
    let am: Vec<(f32, f32)> = [4.0, 6.0, 8.0, 12.0, 16.0]
        .iter()
        .map(|&cell| {
            (
                cell,
                gradient_psnr(
                    &Method::Am {
                        cell,
                        spot: Spot::Euclidean,
                    },
                    45.0,
                    sigma,
                ),
            )
        })
        .collect();
    println!("AM (σ = {sigma}): {am:?}");
    let bayer: Vec<(u32, f32)> = (1..=4)
        .map(|k| (k, gradient_psnr(&Method::Bayer { order: k }, 0.0, sigma)))
        .collect();
    println!("Bayer (σ = {sigma}): {bayer:?}");
    let blue = gradient_psnr(&Method::BlueNoise, 0.0, sigma);
    let fs = gradient_psnr(
        &Method::ErrorDiffusion {
            kernel: Kernel::FloydSteinberg,
            serpentine: true,
        },
        0.0,
        sigma,
    );
    let jjn = gradient_psnr(
        &Method::ErrorDiffusion {
            kernel: Kernel::JarvisJudiceNinke,
            serpentine: true,
        },
        0.0,
        sigma,
    );
    let stucki = gradient_psnr(
        &Method::ErrorDiffusion {
            kernel: Kernel::Stucki,
            serpentine: true,
        },
        0.0,
        sigma,
    );
    println!("blue noise {blue}, FS {fs}, JJN {jjn}, Stucki {stucki}");
    for s in [1.0, 3.0] {
        let a: Vec<f32> = [4.0, 8.0, 16.0]
            .iter()
            .map(|&cell| {
                gradient_psnr(
                    &Method::Am {
                        cell,
                        spot: Spot::Euclidean,
                    },
                    45.0,
                    s,
                )
            })
            .collect();
        println!(
            "AM cells 4/8/16 at σ = {s}: {a:?}; bayer8 {}, blue {}",
            gradient_psnr(&Method::Bayer { order: 3 }, 0.0, s),
            gradient_psnr(&Method::BlueNoise, 0.0, s)
        );
    }
    // Measured: with the eye's σ fixed, a coarser AM screen puts more of its pattern below the
    // filter's cut-off, so the filtered PSNR *falls* as the cell grows.
    for w in am.windows(2) {
        assert!(w[1].1 < w[0].1, "AM PSNR vs cell: {am:?}");
    }
    // A larger ordered-dither cell (Bayer 2ᵏ × 2ᵏ) reproduces n² + 1 tones instead of fewer, while
    // its dots stay dispersed, so the filtered PSNR rises with the cell from 2×2 to 4×4 to 8×8
    // (at 16×16 the 256-step gradient has no more tones to gain).
    assert!(
        bayer[0].1 < bayer[1].1 && bayer[1].1 < bayer[2].1,
        "Bayer PSNR vs cell: {bayer:?}"
    );
    // Dispersed dots beat clustered dots of comparable level count; blue noise beats Bayer 8×8.
    assert!(blue > bayer[2].1, "blue {blue} vs bayer8 {}", bayer[2].1);
    assert!(fs > am[2].1);
}

#[test]
fn cmyk_separations_recombine_to_the_original_after_low_pass() {
    let size = FrameSize::new(N as u32, N as u32).unwrap();
    let colors = [
        Vec3::new(0.6, 0.2, 0.1),
        Vec3::new(0.1, 0.4, 0.3),
        Vec3::new(0.5, 0.5, 0.5),
        Vec3::new(0.05, 0.1, 0.6),
    ];
    for method in [
        Method::Am {
            cell: 6.0,
            spot: Spot::Euclidean,
        },
        Method::BlueNoise,
        Method::ErrorDiffusion {
            kernel: Kernel::FloydSteinberg,
            serpentine: true,
        },
        Method::Bayer { order: 3 },
    ] {
        for &color in &colors {
            let image = Image::new(size, color);
            let config = HalftoneConfig {
                method,
                inks: Inks::Cmyk,
                ..HalftoneConfig::default()
            };
            let out = halftone::halftone(&image, &config);
            assert_eq!(out.separations.len(), 4);
            // Each separation's low-passed dots give back its coverage; cmyk_to_rgb of those gives
            // back the encoded colour.
            let blurred: Vec<f32> = out
                .separations
                .iter()
                .map(|s| mean(&quality::gaussian_blur(&s.dots, N, N, 4.0)))
                .collect();
            let back = prism_color::cmyk::cmyk_to_rgb(
                [blurred[0], blurred[1], blurred[2], blurred[3]],
                &CmykConfig::default(),
            );
            let want = color.to_array().map(prism_color::rgb::srgb_encode);
            let err = (back - Vec3::from(want)).abs().max_element();
            // Each channel sums two inks (colour + black), each within half a level: 1/128 for
            // Bayer 8 × 8; the other screens do better.
            let tol = if let Method::Bayer { .. } = method {
                2.0 / 128.0 + 1e-3
            } else {
                0.01
            };
            assert!(err < tol, "{method:?} {color}: {back} vs {want:?}");
            // The composite (inks multiplying white) is not 1 − (C + K) but what independently
            // placed dots give (Demichel): red survives where neither C nor K prints,
            // (1 − C)(1 − K). Differently angled / phased screens make the inks close to
            // independent.
            let c: Vec<f32> = out.separations.iter().map(|s| mean(&s.coverage)).collect();
            let demichel = Vec3::new(
                (1.0 - c[0]) * (1.0 - c[3]),
                (1.0 - c[1]) * (1.0 - c[3]),
                (1.0 - c[2]) * (1.0 - c[3]),
            );
            let composite = Vec3::new(mean(&out.image.r), mean(&out.image.g), mean(&out.image.b));
            let err = (composite - demichel).abs().max_element();
            println!(
                "{method:?} {color}: composite {composite}, Demichel {demichel}, encoded colour {want:?}"
            );
            if let Method::Bayer { .. } = method {
                // A small ordered matrix is too regular for phase shifts to decorrelate the inks:
                // only the bounds hold, between dots beside (1 − a − k) and on (1 − max(a, k))
                // each other.
                for (ch, a) in [
                    (composite.x, c[0]),
                    (composite.y, c[1]),
                    (composite.z, c[2]),
                ] {
                    let (lo, hi) = ((1.0 - a - c[3]).max(0.0), 1.0 - a.max(c[3]));
                    assert!(
                        ch > lo - 0.01 && ch < hi + 0.01,
                        "{method:?} {color}: {ch} not in [{lo}, {hi}]"
                    );
                }
            } else {
                assert!(
                    err < 0.03,
                    "{method:?} {color}: composite {composite} vs Demichel {demichel}"
                );
            }
        }
    }
}

#[test]
fn grey_ink_halftones_perceived_tone() {
    // Linear 0.2140 is sRGB 0.5: half the area gets ink.
    let size = FrameSize::new(N as u32, N as u32).unwrap();
    let image = Image::new(size, Vec3::splat(prism_color::rgb::srgb_decode(0.5)));
    let out = halftone::halftone(
        &image,
        &HalftoneConfig {
            method: Method::Bayer { order: 4 },
            ..HalftoneConfig::default()
        },
    );
    assert_eq!(out.separations[0].ink, Ink::Black);
    assert!((mean(&out.separations[0].dots) - 0.5).abs() < 0.5 / 256.0 + 1e-6);
    assert!((mean(&out.image.r) - 0.5).abs() < 0.5 / 256.0 + 1e-6);
}

#[test]
fn halftone_parallel_equals_sequential() {
    let size = FrameSize::new(200, 120).unwrap();
    let mut image = Image::new(size, Vec3::ZERO);
    for i in 0..size.pixels() {
        let (x, y) = ((i % 200) as f32 / 199.0, (i / 200) as f32 / 119.0);
        image.set(i, Vec3::new(x, y, 1.0 - x * y));
    }
    for method in [
        Method::default(),
        Method::Bayer { order: 3 },
        Method::BlueNoise,
        Method::ErrorDiffusion {
            kernel: Kernel::Stucki,
            serpentine: true,
        },
    ] {
        let par = HalftoneConfig {
            method,
            inks: Inks::Cmyk,
            ..HalftoneConfig::default()
        };
        let seq = HalftoneConfig {
            parallel: false,
            ..par
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        assert_eq!(
            halftone::halftone(&image, &seq),
            pool.install(|| halftone::halftone(&image, &par)),
            "{method:?}"
        );
    }
}

#[test]
fn pictures_of_each_method_on_a_gradient() {
    let (w, h) = (512, 96);
    let g = gradient(w, h);
    let methods = [
        (
            "am_euclid8",
            Method::Am {
                cell: 8.0,
                spot: Spot::Euclidean,
            },
            45.0,
        ),
        (
            "am_round8",
            Method::Am {
                cell: 8.0,
                spot: Spot::Round,
            },
            45.0,
        ),
        ("bayer4", Method::Bayer { order: 2 }, 0.0),
        ("bayer8", Method::Bayer { order: 3 }, 0.0),
        (
            "floyd",
            Method::ErrorDiffusion {
                kernel: Kernel::FloydSteinberg,
                serpentine: true,
            },
            0.0,
        ),
        (
            "jjn",
            Method::ErrorDiffusion {
                kernel: Kernel::JarvisJudiceNinke,
                serpentine: true,
            },
            0.0,
        ),
        (
            "stucki",
            Method::ErrorDiffusion {
                kernel: Kernel::Stucki,
                serpentine: true,
            },
            0.0,
        ),
        ("bluenoise", Method::BlueNoise, 0.0),
    ];
    for (name, method, angle) in methods {
        let dots = halftone::screen_plane(&g, w, h, &method, angle, true);
        write_plane_png(&format!("ht_{name}.png"), &dots, w, h);
    }
    let size = FrameSize::new(256, 256).unwrap();
    let mut image = Image::new(size, Vec3::ZERO);
    for i in 0..size.pixels() {
        let (x, y) = ((i % 256) as f32 / 255.0, (i / 256) as f32 / 255.0);
        let c = prism_color::hsv::hsv_to_rgb(Vec3::new(x * 360.0, 1.0 - 0.5 * y, 1.0 - 0.7 * y));
        image.set(i, c.to_array().map(prism_color::rgb::srgb_decode).into());
    }
    write_image_png("ht_cmyk_source.png", &image);
    let out = halftone::halftone(
        &image,
        &HalftoneConfig {
            method: Method::Am {
                cell: 6.0,
                spot: Spot::Euclidean,
            },
            inks: Inks::Cmyk,
            ..HalftoneConfig::default()
        },
    );
    write_image_png("ht_cmyk_am.png", &out.image);
    for s in &out.separations {
        write_image_png(
            &format!("ht_cmyk_am_{}.png", s.ink.name()),
            &s.to_image(size),
        );
    }
}

/// A phase of any size shifts the threshold array by its remainder (`y + phase` once overflowed),
/// and a blur too narrow for `2σ²` to be a normal number is the identity (it was all NaN).
#[test]
fn huge_phases_and_tiny_blurs_are_well_defined() {
    let (w, h) = (40, 24);
    let cov = gradient(w, h);
    let side = blue_noise::SIDE;
    let m = blue_noise::thresholds_64();
    let dither = |phase| {
        let mut dst = vec![0.0; w * h];
        ordered::dither_into(&cov, w, m, side, phase, false, &mut dst);
        dst
    };
    let huge = (usize::MAX - 1, usize::MAX - 3);
    assert_eq!(dither(huge), dither((huge.0 % side, huge.1 % side)));

    for sigma in [1e-30f32, 1e-20, f32::MIN_POSITIVE] {
        let blurred = quality::gaussian_blur(&cov, w, h, sigma);
        assert_eq!(blurred, cov, "sigma {sigma}");
    }
    let blurred = quality::gaussian_blur(&cov, w, h, 0.5);
    assert!(blurred.iter().all(|v| v.is_finite()) && blurred != cov);
}
