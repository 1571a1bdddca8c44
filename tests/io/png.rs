//! PNG out and in: sRGB encoding of linear images, depth and id pictures, raw id layout.

use std::path::{Path, PathBuf};

use glam::Vec3;
use prism_core::{FrameSize, Image, TriangleId, VisibilityBuffer};
use prism_io::IoError;
use prism_io::png::{self, DEPTH_FAR_GREY};

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("prism-io-png");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// IEC 61966-2-1 encode, written out independently of prism-color, in f64.
fn srgb8(linear: f32) -> u8 {
    let x = f64::from(linear).clamp(0.0, 1.0);
    let x = if x.is_nan() { 0.0 } else { x };
    let e = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0).round() as u8
}

#[test]
fn write_image_encodes_srgb_and_reads_back() {
    // 16×17 pixels: a ramp over [−0.1, 1.1] in red, its square in green, a constant in blue,
    // and one NaN.
    let size = FrameSize::new(16, 17).unwrap();
    let mut img = Image::new(size, Vec3::ZERO);
    let n = size.pixels();
    for i in 0..n {
        let t = -0.1 + 1.2 * i as f32 / (n - 1) as f32;
        img.set(i, Vec3::new(t, t * t, 0.214_041_14));
    }
    img.r[5] = f32::NAN;
    let path = tmp("ramp.png");
    png::write_image(&path, &img).unwrap();
    let (w, h, data) = png::read_rgb8(&path).unwrap();
    assert_eq!((w, h), (16, 17));
    assert_eq!(data.len(), n * 3);
    for i in 0..n {
        let c = img.get(i);
        let expected = [srgb8(c.x), srgb8(c.y), srgb8(c.z)];
        assert_eq!(&data[i * 3..i * 3 + 3], &expected, "pixel {i}: linear {c}");
    }
    assert_eq!(data[5 * 3], 0, "NaN encodes as 0");
    assert_eq!(data[2], 128, "linear 0.214 is sRGB 128");
    assert_eq!(
        &data[(n - 1) * 3..],
        &[255, 255, 128],
        "values above 1 clamp"
    );
}

#[test]
fn rgb8_round_trip_and_size_checks() {
    let data: Vec<u8> = (0..5 * 3 * 3).map(|i| (i * 7) as u8).collect();
    let path = tmp("rgb8.png");
    png::write_rgb8(&path, 5, 3, &data).unwrap();
    assert_eq!(png::read_rgb8(&path).unwrap(), (5, 3, data.clone()));
    let e = png::write_rgb8(&path, 5, 4, &data).unwrap_err();
    assert!(
        matches!(e, IoError::ImageData { .. }) && e.to_string().contains("rgb8.png"),
        "{e}"
    );
    assert!(matches!(
        png::write_rgb8(&path, 0, 3, &[]),
        Err(IoError::ImageData { .. })
    ));
    let e = png::write_rgb8(&tmp("no/such/dir/x.png"), 5, 3, &data).unwrap_err();
    assert!(matches!(e, IoError::PngWrite { .. }), "{e:?}");
}

#[test]
fn read_rgb8_converts_grey_and_rgba() {
    let grey = tmp("grey.png");
    image::GrayImage::from_raw(2, 1, vec![10, 200])
        .unwrap()
        .save(&grey)
        .unwrap();
    assert_eq!(
        png::read_rgb8(&grey).unwrap(),
        (2, 1, vec![10, 10, 10, 200, 200, 200])
    );
    let rgba = tmp("rgba.png");
    image::RgbaImage::from_raw(1, 1, vec![1, 2, 3, 4])
        .unwrap()
        .save(&rgba)
        .unwrap();
    assert_eq!(png::read_rgb8(&rgba).unwrap(), (1, 1, vec![1, 2, 3]));
    let not_png = tmp("not.png");
    std::fs::write(&not_png, b"nope").unwrap();
    assert!(matches!(
        png::read_rgb8(&not_png),
        Err(IoError::PngRead { .. })
    ));
    assert!(matches!(
        png::read_rgb8(&tmp("missing.png")),
        Err(IoError::Read { .. })
    ));
}

fn vis_3x2() -> VisibilityBuffer {
    let mut vis = VisibilityBuffer::new(FrameSize::new(3, 2).unwrap());
    // Row-major from the top-left: (0,0) row 1, (1,0) background, (2,0) row 0, (0,1) row 0 ...
    vis.id = vec![1, VisibilityBuffer::NONE, 0, 0, 1, VisibilityBuffer::NONE];
    vis.depth = vec![0.25, 1.0, 0.5, 0.75, 0.5, 1.0];
    vis
}

#[test]
fn ids_raw_layout_is_le_u32_row_major_scene_ids() {
    let source = [TriangleId(7), TriangleId(0x0102_0304)];
    let path = tmp("ids.raw");
    png::write_ids_raw(&path, &vis_3x2(), &source).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut expected = Vec::new();
    for id in [0x0102_0304u32, u32::MAX, 7, 7, 0x0102_0304, u32::MAX] {
        expected.extend(id.to_le_bytes());
    }
    assert_eq!(bytes, expected);
    assert_eq!(&bytes[..4], &[4, 3, 2, 1]);
    // A row outside `source` is an error, not a panic.
    let e = png::write_ids_raw(&path, &vis_3x2(), &source[..1]).unwrap_err();
    assert!(matches!(e, IoError::ImageData { .. }), "{e:?}");
}

#[test]
fn ids_false_colour_is_bright_and_background_black() {
    let source = [TriangleId(7), TriangleId(8)];
    let path = tmp("ids.png");
    png::write_ids(&path, &vis_3x2(), &source).unwrap();
    let (_, _, data) = png::read_rgb8(&path).unwrap();
    assert_eq!(&data[0..3], &png::id_color(8));
    assert_eq!(&data[3..6], &[0, 0, 0]);
    assert_eq!(&data[6..9], &png::id_color(7));
    assert_ne!(png::id_color(7), png::id_color(8));
    for id in 0..10_000 {
        assert!(
            png::id_color(id).iter().all(|&c| c >= 64),
            "id {id} too dark"
        );
    }
}

#[test]
fn depth_is_white_near_grey_far_black_background() {
    let path = tmp("depth.png");
    png::write_depth(&path, &vis_3x2()).unwrap();
    let (_, _, data) = png::read_rgb8(&path).unwrap();
    let grey: Vec<u8> = data.chunks_exact(3).map(|p| p[0]).collect();
    // Covered depths 0.25 (nearest), 0.5, 0.75 (farthest).
    let mid = ((255.0 + f32::from(DEPTH_FAR_GREY)) / 2.0).round() as u8;
    assert_eq!(grey, vec![255, 0, mid, DEPTH_FAR_GREY, mid, 0]);
    // A buffer whose columns do not match its size is refused.
    let mut bad = vis_3x2();
    bad.depth.pop();
    assert!(matches!(
        png::write_depth(&path, &bad),
        Err(IoError::ImageData { .. })
    ));
    // A buffer that keeps only ids has no depth image, but its ids are written as ever.
    let mut ids_only = vis_3x2();
    ids_only.depth.clear();
    assert!(!ids_only.has_depth() && vis_3x2().has_depth());
    let e = png::write_depth(&path, &ids_only).unwrap_err();
    assert!(e.to_string().contains("keeps no depth"), "{e}");
    let source = [TriangleId(7), TriangleId(8)];
    png::write_ids(&tmp("ids-only.png"), &ids_only, &source).unwrap();
    let with_depth = tmp("ids-with-depth.png");
    png::write_ids(&with_depth, &vis_3x2(), &source).unwrap();
    assert_eq!(
        png::read_rgb8(&tmp("ids-only.png")).unwrap(),
        png::read_rgb8(&with_depth).unwrap()
    );
}
