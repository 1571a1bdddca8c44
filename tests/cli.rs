//! The `prism` command end to end: the main job, statistics, and bad input that must give a clear
//! one-line error and a non-zero exit, never a panic or a hang.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn prism(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_prism"))
        .args(args)
        .output()
        .expect("run prism")
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failure is one line on stderr, starting with `prism:`, and no panic.
fn assert_clean_failure(o: &Output, needle: &str) {
    assert!(!o.status.success(), "expected failure, got success");
    let err = stderr(o);
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert!(
        err.starts_with("prism: ") || err.starts_with("error: "),
        "unexpected message: {err}"
    );
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "expected one line, got: {err}"
    );
    assert!(
        err.to_lowercase().contains(&needle.to_lowercase()),
        "`{needle}` not in: {err}"
    );
}

#[test]
fn render_builtin_with_stats() {
    let out = tmp("builtin.png");
    let o = prism(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "160x90",
        "--stats",
        "--frames",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = String::from_utf8(o.stdout).unwrap();
    for key in [
        "\"triangles\":",
        "\"triangles_front\":",
        "\"triangles_clipped\":",
        "\"pixels_covered\":",
        "\"ms\":{",
        "\"frame\":",
    ] {
        assert!(json.contains(key), "{key} missing from {json}");
    }
    assert!(std::fs::metadata(&out).unwrap().len() > 100);
}

/// Renders the built-in scene at 64 × 40 to `NAME.png` with `--ids NAME-ids.bin` and the `extra`
/// flags, which must succeed; returns the ids file's values, checking it holds one per pixel.
fn render_ids(name: &str, extra: &[&str]) -> Vec<u32> {
    let (out, ids) = (tmp(&format!("{name}.png")), tmp(&format!("{name}-ids.bin")));
    let mut args = vec![
        "render",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "64x40",
        "--ids",
        ids.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = prism(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&ids).unwrap();
    assert_eq!(bytes.len(), 64 * 40 * 4);
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn ids_file_has_one_u32_per_pixel() {
    let values = render_ids("ids", &[]);
    assert!(values.contains(&u32::MAX), "the sky is background");
    let scene = prism::builtin::scene();
    assert!(
        values
            .iter()
            .all(|&v| v == u32::MAX || (v as usize) < scene.triangles.len())
    );
}

/// `--depth` keeps the depths (a frame keeps none by default): the depth image is grey where
/// the ids file names a triangle and black where it names none.
#[test]
fn depth_image_follows_the_ids() {
    let depth = tmp("d-depth.png");
    let ids = render_ids("d", &["--depth", depth.to_str().unwrap()]);
    let (w, h, grey) = prism::io::png::read_rgb8(&depth).unwrap();
    assert_eq!((w, h, grey.len()), (64, 40, 64 * 40 * 3));
    let mut levels = std::collections::BTreeSet::new();
    for (&id, px) in ids.iter().zip(grey.chunks_exact(3)) {
        if id == u32::MAX {
            assert_eq!(px, [0, 0, 0]);
        } else {
            assert!(px[0] >= prism::io::png::DEPTH_FAR_GREY, "{px:?}");
            levels.insert(px[0]);
        }
    }
    assert!(levels.len() > 10, "a flat depth image: {levels:?}");
}

#[test]
fn sizes_that_are_empty_or_absurd_are_refused() {
    let out = tmp("size.png");
    let o = prism(&["render", "-o", out.to_str().unwrap(), "--size", "0x0"]);
    assert_clean_failure(&o, "empty");
    let o = prism(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "100000x100000",
    ]);
    assert_clean_failure(&o, "GiB");
    let o = prism(&["render", "-o", out.to_str().unwrap(), "--size", "banana"]);
    assert!(!o.status.success());
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn missing_and_malformed_files_are_named_in_the_error() {
    let out = tmp("bad.png");
    let o = prism(&[
        "render",
        "/nonexistent/model.gltf",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_clean_failure(&o, "model.gltf");

    let junk = tmp("junk.gltf");
    std::fs::write(&junk, b"this is not json at all").unwrap();
    let o = prism(&[
        "render",
        junk.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_clean_failure(&o, "junk.gltf");

    let glb = tmp("truncated.glb");
    std::fs::write(&glb, b"glTF\x02\x00\x00\x00\xff\xff\x00\x00").unwrap();
    let o = prism(&["render", glb.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_clean_failure(&o, "truncated.glb");
}

/// What the loader repaired is said on stderr, and the picture is still written: an OBJ whose
/// `.mtl` is missing renders grey, and says why.
#[test]
fn load_repairs_are_noted_on_stderr() {
    let obj = tmp("no-mtl.obj");
    std::fs::write(
        &obj,
        "mtllib not-here.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    )
    .unwrap();
    let out = tmp("no-mtl.png");
    let _ = std::fs::remove_file(&out);
    let o = prism(&[
        "render",
        obj.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "32x32",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.exists());
    let err = stderr(&o);
    assert!(
        err.contains("no-mtl.obj: 1 material library (mtllib) could not be read"),
        "{err}"
    );

    // Two triangles with a NaN vertex are dropped, and said so.
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\nf 2 3 4\n",
    )
    .unwrap();
    let o = prism(&["render", obj.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("no-mtl.obj: 2 triangles dropped: a vertex position is NaN"),
        "{err}"
    );

    // A file without repairs says nothing but what it wrote.
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let o = prism(&["render", obj.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
}

#[test]
fn a_scene_without_triangles_renders_the_background() {
    let empty = tmp("empty.gltf");
    std::fs::write(
        &empty,
        br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[]}],"scene":0}"#,
    )
    .unwrap();
    let out = tmp("empty.png");
    let o = prism(&[
        "render",
        empty.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "32x32",
        "--stats",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = String::from_utf8(o.stdout).unwrap();
    assert!(json.contains("\"triangles\":0"), "{json}");
    assert!(json.contains("\"pixels_covered\":0"), "{json}");
}

#[test]
fn camera_and_light_flags_apply() {
    let out = tmp("flags.png");
    let o = prism(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "80x60",
        "--eye",
        "0,3,9",
        "--target",
        "0,1,0",
        "--fov",
        "40",
        "--light",
        "dir:-1,-1,-1",
        "--projection",
        "parallel",
        "--stats",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = prism(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--light",
        "dir:0,0,0",
    ]);
    assert!(!o.status.success());
    let o = prism(&["render", "-o", out.to_str().unwrap(), "--eye", "1,nan,2"]);
    assert!(!o.status.success());
    assert!(!stderr(&o).contains("panicked"));
}

/// `--exposure` darkens (negative stops) or brightens the lit surfaces and leaves the
/// background; a number out of range or not a number is a clean error.
#[test]
fn exposure_scales_the_lit_pixels() {
    let render = |ev: &str| {
        let out = tmp(&format!("exposure{ev}.png"));
        let o = prism(&[
            "render",
            "-o",
            out.to_str().unwrap(),
            "--size",
            "96x54",
            &format!("--exposure={ev}"),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        image::open(&out).unwrap().to_rgb8()
    };
    let (plain, dark, bright) = (render("0"), render("-2"), render("1.5"));
    let background = *plain.get_pixel(0, 0);
    let (mut darker, mut brighter) = (0, 0);
    for ((p, d), b) in plain.pixels().zip(dark.pixels()).zip(bright.pixels()) {
        if *p == background {
            continue;
        }
        let sum = |c: &image::Rgb<u8>| c.0.iter().map(|&v| u32::from(v)).sum::<u32>();
        assert!(sum(d) <= sum(p) && sum(p) <= sum(b));
        darker += usize::from(sum(d) < sum(p));
        brighter += usize::from(sum(b) > sum(p));
    }
    assert!(
        darker > 500 && brighter > 500,
        "{darker} darker, {brighter} brighter"
    );
    assert_eq!(*dark.get_pixel(0, 0), background);
    let out = tmp("exposure-bad.png");
    for bad in ["40", "-33", "nan", "inf", "two"] {
        let o = prism(&["render", "-o", out.to_str().unwrap(), "--exposure", bad]);
        // clap's usage error: its first line names the flag and the reason.
        assert!(!o.status.success(), "{bad}");
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            err.starts_with("error: ") && err.contains("--exposure"),
            "{err}"
        );
    }
}

/// The shared models folder (../shared/models), if present.
fn shared_models() -> Option<PathBuf> {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared").join("models"))
        .find(|m| m.is_dir())
}

/// `prism bench --quick` writes the report (tables for every algorithm and shading mode, the
/// Warnock factors, the real-model table for `--model`, a repeated model under a new name), two
/// plots of the plot size, and with `--json` one object with a row per scene, algorithm and
/// shading mode.
#[test]
fn bench_writes_the_report_plots_and_json() {
    let dir = tmp("bench");
    let _ = std::fs::remove_dir_all(&dir);
    let mut args = vec!["bench", "--quick", "--json", "-o", dir.to_str().unwrap()];
    let duck = shared_models()
        .map(|m| m.join("Duck/glTF-Binary/Duck.glb"))
        .filter(|p| p.is_file());
    if let Some(duck) = &duck {
        // Twice: the second copy is named Duck-2 (rows are matched by scene name).
        args.extend(["--model", duck.to_str().unwrap()]);
        args.extend(["--model", duck.to_str().unwrap()]);
    } else {
        println!("no ../shared Duck.glb: the report is checked without a real model");
    }
    let o = prism(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for heading in [
        "## Warnock's factors",
        "## Growing triangle count",
        "## Growing depth complexity",
    ] {
        assert!(report.contains(heading), "no `{heading}` in the report");
    }
    assert_eq!(report.contains("## Real models"), duck.is_some());
    assert_eq!(report.contains("| Duck-2 | 4212 |"), duck.is_some());
    for algorithm in ["zbuffer", "painter", "warnock", "warnock-list", "raycast"] {
        for shading in ["flat", "gouraud", "phong"] {
            assert!(
                report.contains(&format!("| {algorithm} | {shading} |")),
                "no {algorithm} / {shading} row"
            );
        }
    }
    for plot in ["time_vs_triangles.png", "time_vs_depth.png"] {
        let img = image::open(dir.join(plot)).unwrap();
        assert_eq!((img.width(), img.height()), (720, 450), "{plot}");
    }
    let json = String::from_utf8(o.stdout).unwrap();
    let scenes = 6 + 2 * usize::from(duck.is_some());
    assert_eq!(json.matches("\"algorithm\":").count(), scenes * 5 * 3);
    let file = std::fs::read_to_string(dir.join("report.json")).unwrap();
    assert!(json.trim_end() == file, "stdout and report.json differ");
}

/// A model that does not load, or has nothing to time, is named in a one-line error before
/// any timing starts.
#[test]
fn bench_names_a_model_it_cannot_use() {
    let missing = tmp("no-such-model.glb");
    let o = prism(&["bench", "--quick", "--model", missing.to_str().unwrap()]);
    assert_clean_failure(&o, "no-such-model.glb");
    let empty = tmp("bench-empty.gltf");
    std::fs::write(
        &empty,
        br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[]}],"scene":0}"#,
    )
    .unwrap();
    let o = prism(&["bench", "--quick", "--model", empty.to_str().unwrap()]);
    assert_clean_failure(&o, "bench-empty.gltf: the model has no triangles");
}
