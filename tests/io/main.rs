//! prism-io: glTF 2.0 and OBJ loading (every shared model, every feature, hostile files, a bounded
//! fuzz replay) and PNG output. One test binary, one module per area.

mod bad_input;
mod common;
mod fuzz_replay;
mod gltf_features;
mod models;
mod png;
