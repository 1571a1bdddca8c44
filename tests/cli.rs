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

#[test]
fn ids_file_has_one_u32_per_pixel() {
    let out = tmp("ids.png");
    let ids = tmp("ids.bin");
    let o = prism(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "64x40",
        "--ids",
        ids.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&ids).unwrap();
    assert_eq!(bytes.len(), 64 * 40 * 4);
    let values: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert!(values.contains(&u32::MAX), "the sky is background");
    let scene = prism::builtin::scene();
    assert!(
        values
            .iter()
            .all(|&v| v == u32::MAX || (v as usize) < scene.triangles.len())
    );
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
