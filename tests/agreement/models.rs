//! The contract on real models: every hidden-surface algorithm against the z-buffer,
//! with mismatches sorted by cause (DESIGN.md, "The visibility contract").
//!
//! Needs `../shared/models`; skips with a message when it is absent.

use std::path::PathBuf;

use prism::hsr::agreement;
use prism::pipeline::{self, Frame, FrameConfig, HsrAlgorithm};
use prism::{Camera, FrameSize, Projection, Scene};

fn shared() -> Option<PathBuf> {
    let found = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared"))
        .find(|s| s.join("models").is_dir());
    if found.is_none() {
        eprintln!("skipping: ../shared not found (the real models live there)");
    }
    found
}

const MODELS: [&str; 12] = [
    "Box/glTF/Box.gltf",
    "BoxInterleaved/glTF-Embedded/BoxInterleaved.gltf",
    "TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
    "SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
    "MeshPrimitiveModes/glTF-Embedded/MeshPrimitiveModes.gltf",
    "Duck/glTF-Binary/Duck.glb",
    "LightsPunctualLamp/glTF/LightsPunctualLamp.gltf",
    "DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
    "BrainStem/glTF-Binary/BrainStem.glb",
    "StanfordBunny/stanford-bunny.obj",
    "UtahTeapot/teapot.obj",
    "FlightHelmet/glTF/FlightHelmet.gltf",
];

/// Geometry, back faces and visibility with one algorithm (no shading).
fn visible(scene: &Scene, camera: &Camera, hsr: HsrAlgorithm) -> Frame {
    let config = FrameConfig::with_hsr(hsr);
    let mut frame = Frame::new(camera);
    pipeline::prepare(scene, camera, &config, &mut frame);
    pipeline::visibility(scene, camera, &config, &mut frame);
    frame
}

fn check_model(path: &std::path::Path, projection: Projection) {
    let loaded = prism::io::load(path).unwrap_or_else(|e| panic!("{e}"));
    let scene = loaded.scene;
    let Some(bounds) = scene.bounds() else { return };
    let camera = Camera::fit(&bounds, projection, FrameSize::new(200, 150).unwrap());
    let reference = visible(&scene, &camera, HsrAlgorithm::ZBuffer);
    for hsr in HsrAlgorithm::ALL {
        let frame = visible(&scene, &camera, hsr);
        let a = agreement::compare(&frame.screen, &reference.vis, &frame.vis);
        eprintln!(
            "{} {:?} {}: {:.4} % equal, near-tie {}, intersection {}, edge {}, unexplained {}",
            path.file_name().unwrap().to_string_lossy(),
            projection.is_parallel(),
            hsr.name(),
            a.rate() * 100.0,
            a.near_tie,
            a.intersection,
            a.edge,
            a.unexplained
        );
        if let Err(why) = agreement::check_contract(hsr.contract(), &a) {
            panic!("{} with {}: {why}", path.display(), hsr.name());
        }
    }
}

#[test]
fn every_algorithm_keeps_the_contract_on_every_shared_model() {
    let Some(shared) = shared() else { return };
    for model in MODELS {
        check_model(
            &shared.join("models").join(model),
            Projection::perspective_default(),
        );
    }
}

#[test]
fn every_algorithm_keeps_the_contract_under_parallel_projection() {
    let Some(shared) = shared() else { return };
    for model in [
        "Duck/glTF-Binary/Duck.glb",
        "BrainStem/glTF-Binary/BrainStem.glb",
        "UtahTeapot/teapot.obj",
    ] {
        check_model(
            &shared.join("models").join(model),
            Projection::parallel_default(),
        );
    }
}

#[test]
fn every_algorithm_keeps_the_contract_on_the_builtin_scene() {
    let scene = prism::builtin::scene();
    let camera = prism::builtin::camera(FrameSize::new(320, 180).unwrap());
    let reference = visible(&scene, &camera, HsrAlgorithm::ZBuffer);
    for hsr in HsrAlgorithm::ALL {
        let frame = visible(&scene, &camera, hsr);
        let a = agreement::compare(&frame.screen, &reference.vis, &frame.vis);
        agreement::check_contract(hsr.contract(), &a)
            .unwrap_or_else(|e| panic!("{}: {e}", hsr.name()));
    }
}
