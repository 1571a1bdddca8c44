//! Golden images of the built-in scene: small committed PNGs compared pixel by pixel.
//!
//! On a mismatch the test writes `<name>.actual.png` and `<name>.diff.png` next to the build
//! output and prints their paths. A missing reference fails; `UPDATE_GOLDEN=1 cargo test --test
//! golden` rewrites the references on purpose.

use std::path::{Path, PathBuf};

use prism::FrameSize;
use prism::pipeline::{self, Frame, FrameConfig};
use prism::shade::{Lighting, Shading};

/// Largest allowed difference of one 8-bit channel, and the share of pixels allowed to differ at all.
const MAX_DELTA: u8 = 2;
const MAX_DIFFERING: f64 = 0.002;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn check(name: &str, config: &FrameConfig) {
    let size = FrameSize::new(240, 135).unwrap();
    let scene = prism::builtin::scene();
    let camera = prism::builtin::camera(size);
    let mut frame = Frame::new(&camera);
    pipeline::render(&scene, &camera, config, &mut frame);
    // The frame's own 8-bit output (the exact code of each linear sample).
    let actual = frame.rgb8.clone();
    let reference = golden_dir().join(format!("{name}.png"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        prism::io::png::write_rgb8(&reference, size.width(), size.height(), &actual).unwrap();
        return;
    }
    let (w, h, expected) = prism::io::png::read_rgb8(&reference).unwrap_or_else(|e| {
        panic!(
            "missing reference {} ({e}); run with UPDATE_GOLDEN=1 to create it",
            reference.display()
        )
    });
    assert_eq!(
        (w, h),
        (size.width(), size.height()),
        "reference {name} has another size"
    );
    let mut worst = 0u8;
    let mut differing = 0usize;
    let mut diff = vec![0u8; actual.len()];
    for (p, (a, e)) in actual
        .chunks_exact(3)
        .zip(expected.chunks_exact(3))
        .enumerate()
    {
        let d = a
            .iter()
            .zip(e)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        worst = worst.max(d);
        if d > 0 {
            differing += 1;
            let v = (u16::from(d) * 8).min(255) as u8;
            diff[p * 3..p * 3 + 3].copy_from_slice(&[v, v, v]);
        }
    }
    let share = differing as f64 / (w * h) as f64;
    if worst > MAX_DELTA || share > MAX_DIFFERING {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR"));
        let actual_path = out.join(format!("{name}.actual.png"));
        let diff_path = out.join(format!("{name}.diff.png"));
        prism::io::png::write_rgb8(&actual_path, w, h, &actual).unwrap();
        prism::io::png::write_rgb8(&diff_path, w, h, &diff).unwrap();
        panic!(
            "{name}: max channel difference {worst}, {:.3} % of pixels differ; see {} and {}",
            share * 100.0,
            actual_path.display(),
            diff_path.display()
        );
    }
}

fn shaded(shading: Shading, lighting: Lighting) -> FrameConfig {
    let mut c = FrameConfig::new();
    c.shade.shading = shading;
    c.shade.lighting = lighting;
    c
}

#[test]
fn builtin_flat() {
    check("builtin-flat", &shaded(Shading::Flat, Lighting::Phong));
}

#[test]
fn builtin_gouraud() {
    check(
        "builtin-gouraud",
        &shaded(Shading::Gouraud, Lighting::Phong),
    );
}

#[test]
fn builtin_phong() {
    check("builtin-phong", &shaded(Shading::Phong, Lighting::Phong));
}

#[test]
fn builtin_phong_blinn() {
    check(
        "builtin-phong-blinn",
        &shaded(Shading::Phong, Lighting::Blinn),
    );
}
