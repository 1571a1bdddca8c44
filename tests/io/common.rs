//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The shared model folder, if this checkout has one.
pub fn models() -> Option<PathBuf> {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared"))
        .find(|s| s.join("models").is_dir());
    match shared {
        Some(s) => Some(s.join("models")),
        None => {
            println!("skipping: ../shared not found");
            None
        }
    }
}

/// Little-endian bytes of f32 values.
pub fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Little-endian bytes of u16 values.
pub fn u16_bytes(v: &[u16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A glTF document whose single buffer is `buffer`, embedded as base64. `body` is the rest of
/// the top-level JSON object (without braces), e.g. `"meshes":[...],"accessors":[...]`.
pub fn gltf_with_buffer(buffer: &[u8], body: &str) -> String {
    format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}],{body}}}"#,
        buffer.len(),
        prism_io::base64_encode(buffer)
    )
}

/// A unit right triangle in the XY plane, counter-clockwise seen from +Z.
pub const TRIANGLE: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

/// A glTF with one mesh of one triangle (36-byte POSITION buffer), instanced by one node whose
/// JSON properties (besides `"mesh":0`) are `node_extra` (e.g. `"scale":[-1,1,1]`), and extra
/// top-level members `extra` (each followed by a comma, or empty).
pub fn one_triangle(positions: &[f32; 9], node_extra: &str, extra: &str) -> String {
    let sep = if node_extra.is_empty() { "" } else { "," };
    gltf_with_buffer(
        &f32_bytes(positions),
        &format!(
            r#"{extra}"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0{sep}{node_extra}}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}]"#
        ),
    )
}
