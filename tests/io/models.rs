//! Every shared model loads with the triangle count its README gives, and the features each one
//! exists to test come through.

use super::common;

use std::path::Path;

use glam::Vec3;
use prism_core::{Attenuation, LightKind};

const COUNTS: &[(&str, usize)] = &[
    ("Box/glTF/Box.gltf", 12),
    ("Box/glTF-Binary/Box.glb", 12),
    ("Box/glTF-Embedded/Box.gltf", 12),
    ("BoxInterleaved/glTF-Embedded/BoxInterleaved.gltf", 12),
    (
        "TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
        1,
    ),
    (
        "SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
        12,
    ),
    (
        "MeshPrimitiveModes/glTF-Embedded/MeshPrimitiveModes.gltf",
        16,
    ),
    ("Duck/glTF-Binary/Duck.glb", 4_212),
    ("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf", 6_000),
    ("DamagedHelmet/glTF-Binary/DamagedHelmet.glb", 15_452),
    ("BrainStem/glTF-Binary/BrainStem.glb", 61_666),
    ("StanfordBunny/stanford-bunny.obj", 69_451),
    ("UtahTeapot/teapot.obj", 6_320),
    ("FlightHelmet/glTF/FlightHelmet.gltf", 94_722),
];

fn load(models: &Path, rel: &str) -> prism_io::Loaded {
    let path = models.join(rel);
    prism_io::load(&path).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

#[test]
fn every_shared_model_has_its_readme_triangle_count() {
    let Some(models) = common::models() else {
        return;
    };
    for &(rel, expected) in COUNTS {
        let loaded = load(&models, rel);
        assert_eq!(loaded.scene.triangles.len(), expected, "{rel}");
        assert_eq!(loaded.stats.triangles, expected, "{rel}");
        assert_eq!(loaded.stats.non_finite_dropped, 0, "{rel}");
        loaded
            .scene
            .validate()
            .unwrap_or_else(|e| panic!("{rel}: {e}"));
        for n in &loaded.scene.vertices.normal {
            assert!(
                (n.length() - 1.0).abs() < 1e-3,
                "{rel}: normal {n} is not unit"
            );
        }
    }
}

#[test]
fn box_containers_agree() {
    let Some(models) = common::models() else {
        return;
    };
    let a = load(&models, "Box/glTF/Box.gltf").scene;
    let b = load(&models, "Box/glTF-Binary/Box.glb").scene;
    let c = load(&models, "Box/glTF-Embedded/Box.gltf").scene;
    assert_eq!(a, b);
    assert_eq!(a, c);
    // baseColorFactor [0.8, 0, 0] with metallicFactor 0 → Kd = base.
    assert_eq!(a.materials.diffuse, vec![Vec3::new(0.8, 0.0, 0.0)]);
    assert_eq!(a.materials.specular, vec![Vec3::splat(0.04)]);
    assert!(a.camera.is_none());
    // The node matrix of Box.gltf rotates Z-up to Y-up: the unit cube spans y in [-0.5, 0.5].
    let bounds = a.bounds().unwrap();
    assert!(
        (bounds.min - Vec3::splat(-0.5)).length() < 1e-5,
        "{bounds:?}"
    );
    assert!(
        (bounds.max - Vec3::splat(0.5)).length() < 1e-5,
        "{bounds:?}"
    );
    // Normals come from the file and are perpendicular to their faces.
    for t in 0..a.triangles.len() {
        let [p0, p1, p2] = a.triangle_positions(t);
        let face = (p1 - p0).cross(p2 - p0).normalize();
        let n = a.vertices.normal[a.triangles.vertices[t][0] as usize];
        assert!(
            face.dot(n) > 0.999,
            "triangle {t}: face {face} vs normal {n}"
        );
    }
}

#[test]
fn interleaved_box_matches_plain_box_geometry() {
    let Some(models) = common::models() else {
        return;
    };
    let a = load(&models, "Box/glTF/Box.gltf").scene;
    let b = load(&models, "BoxInterleaved/glTF-Embedded/BoxInterleaved.gltf").scene;
    assert_eq!(a.bounds(), b.bounds());
    assert_eq!(b.triangles.len(), 12);
}

#[test]
fn sparse_accessor_replaces_three_positions() {
    let Some(models) = common::models() else {
        return;
    };
    let loaded = load(
        &models,
        "SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
    );
    let p = &loaded.scene.vertices.position;
    assert_eq!(p.len(), 14);
    // The base has y = 0 at vertices 8, 10 and 12; the sparse values lift them to 2, 3, 4.
    assert_eq!([p[8].y, p[10].y, p[12].y], [2.0, 3.0, 4.0]);
    // The other top-row vertices keep their base height.
    assert_eq!([p[9].y, p[11].y, p[13].y], [1.0, 1.0, 1.0]);
    // No normals in the file: they are computed and unit length.
    assert!(
        loaded
            .scene
            .vertices
            .normal
            .iter()
            .all(|n| (n.length() - 1.0).abs() < 1e-5)
    );
}

#[test]
fn primitive_modes_expand_strips_and_fans_and_skip_points_and_lines() {
    let Some(models) = common::models() else {
        return;
    };
    let loaded = load(
        &models,
        "MeshPrimitiveModes/glTF-Embedded/MeshPrimitiveModes.gltf",
    );
    let s = &loaded.stats;
    assert_eq!(s.points_skipped, 1);
    assert_eq!(s.lines_skipped, 3, "LINES, LINE_LOOP, LINE_STRIP");
    assert_eq!(s.primitives, 3, "TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN");
    assert_eq!(s.triangles, 16);
    // Every triangle of this flat model faces +Z: strips alternate correctly, fans too.
    let scene = &loaded.scene;
    for t in 0..scene.triangles.len() {
        let [a, b, c] = scene.triangle_positions(t);
        let n = (b - a).cross(c - a);
        assert!(
            n.z > 0.0 && n.x.abs() < 1e-6 && n.y.abs() < 1e-6,
            "triangle {t} has normal {n}"
        );
    }
    // No material in the file: one default material, used by all.
    assert_eq!(scene.materials.len(), 1);
    assert_eq!(scene.materials.name[0], "glTF default");
}

#[test]
fn triangle_without_indices_gets_default_material_and_white_vertices() {
    let Some(models) = common::models() else {
        return;
    };
    let loaded = load(
        &models,
        "TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
    );
    assert_eq!(loaded.scene.triangles.vertices, vec![[0, 1, 2]]);
    assert!(loaded.scene.vertices.color.iter().all(|&c| c == Vec3::ONE));
    assert_eq!(loaded.scene.materials.diffuse, vec![Vec3::ONE]);
}

#[test]
fn lamp_has_its_five_point_lights() {
    let Some(models) = common::models() else {
        return;
    };
    let loaded = load(&models, "LightsPunctualLamp/glTF/LightsPunctualLamp.gltf");
    let lights = &loaded.scene.lights;
    assert_eq!(lights.len(), 5, "{lights:?}");
    assert_eq!(loaded.stats.lights, 5);
    assert!(lights.kind.iter().all(|&k| k == LightKind::Point));
    assert!(
        lights
            .attenuation
            .iter()
            .all(|&a| a == Attenuation::InverseSquare),
        "no range in the file"
    );
    // Intensities 1.5..180 cd times colours in [0, 1].
    let max = lights
        .color
        .iter()
        .map(|c| c.max_element())
        .fold(0.0f32, f32::max);
    let min = lights
        .color
        .iter()
        .map(|c| c.max_element())
        .fold(f32::INFINITY, f32::min);
    assert!(max > 10.0 && max <= 180.0, "brightest light {max}");
    assert!(min > 0.0, "dimmest light {min}");
    // Light 0 is 15 cd of (1, 0.632, 0.239); light 1 has no colour (white) and 1.5 cd. Their
    // nodes place them by translation: light 1 sits below the lamp's base at y = −0.764.
    assert!((lights.color[0] - 15.0 * Vec3::new(1.0, 0.631_875, 0.239_099_76)).length() < 1e-4);
    assert_eq!(lights.color[1], Vec3::splat(1.5));
    assert!(
        (lights.position[1] - Vec3::new(0.175_456_23, -0.764_219_9, -0.005_704_083)).length()
            < 1e-6
    );
    assert!((lights.position[4] - Vec3::new(0.292_021, 1.032_4, 1.558_916)).length() < 1e-5);
}

#[test]
fn brainstem_keeps_its_59_materials_and_nodes() {
    let Some(models) = common::models() else {
        return;
    };
    let loaded = load(&models, "BrainStem/glTF-Binary/BrainStem.glb");
    assert_eq!(loaded.scene.materials.len(), 59);
    assert_eq!(loaded.stats.primitives, 59);
    let used: std::collections::BTreeSet<u32> = loaded
        .scene
        .triangles
        .material
        .iter()
        .map(|m| m.get())
        .collect();
    assert_eq!(used.len(), 59);
}

#[test]
fn duck_camera_is_placed_and_valid() {
    let Some(models) = common::models() else {
        return;
    };
    let loaded = load(&models, "Duck/glTF-Binary/Duck.glb");
    let camera = loaded.scene.camera.expect("Duck.glb has a camera node");
    assert!(camera.is_valid());
    // The duck is in front of the camera: its centre has negative view-space z.
    let center = loaded.scene.bounds().unwrap().center();
    assert!(camera.view.transform_point3(center).z < 0.0);
}

#[test]
fn obj_models_have_grey_default_and_unit_normals() {
    let Some(models) = common::models() else {
        return;
    };
    let bunny = load(&models, "StanfordBunny/stanford-bunny.obj");
    // The file has 35,947 `v` lines; tobj's single index keeps only the referenced ones.
    assert!(
        (34_000..=35_947).contains(&bunny.scene.vertices.len()),
        "{}",
        bunny.scene.vertices.len()
    );
    assert_eq!(bunny.scene.materials.diffuse, vec![Vec3::splat(0.8)]);
    let teapot = load(&models, "UtahTeapot/teapot.obj");
    assert_eq!(teapot.scene.vertices.len(), 3_644);
}
