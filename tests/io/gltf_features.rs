//! Loader features on small documents built in the test: transforms, winding, normals, colours,
//! index types, strips, lights and cameras.

use super::common;

use common::{TRIANGLE, f32_bytes, gltf_with_buffer, one_triangle, u16_bytes};
use glam::Vec3;
use prism_core::{Attenuation, Cone, LightKind, Projection};
use prism_io::gltf::load_slice;

fn load(json: &str) -> prism_io::Loaded {
    let loaded = load_slice(json.as_bytes(), None).unwrap_or_else(|e| panic!("{e}\n{json}"));
    loaded.scene.validate().unwrap();
    loaded
}

fn face_normal(scene: &prism_core::Scene, t: usize) -> Vec3 {
    let [a, b, c] = scene.triangle_positions(t);
    (b - a).cross(c - a).normalize()
}

#[test]
fn plain_node_keeps_winding_and_computes_normals() {
    let loaded = load(&one_triangle(&TRIANGLE, "", ""));
    assert_eq!(loaded.scene.triangles.vertices, vec![[0, 1, 2]]);
    assert_eq!(face_normal(&loaded.scene, 0), Vec3::Z);
    assert!(loaded.scene.vertices.normal.iter().all(|&n| n == Vec3::Z));
    assert_eq!(loaded.stats.nodes, 1);
    assert_eq!(loaded.scene.triangles.node, vec![0]);
}

#[test]
fn negative_determinant_node_flips_winding() {
    let loaded = load(&one_triangle(&TRIANGLE, r#""scale":[-1,1,1]"#, ""));
    let s = &loaded.scene;
    // Mirrored in x: (0,0,0), (−1,0,0), (0,1,0). Kept as is it would face −Z; flipped it faces +Z.
    assert_eq!(s.vertices.position[1], Vec3::new(-1.0, 0.0, 0.0));
    assert_eq!(s.triangles.vertices, vec![[0, 2, 1]]);
    assert_eq!(face_normal(s, 0), Vec3::Z);
    assert!(
        s.vertices.normal.iter().all(|&n| n == Vec3::Z),
        "computed normals follow the flipped face"
    );
}

#[test]
fn nested_nodes_compose_parent_then_child() {
    // Parent translates by (10, 0, 0), child scales by 2: p_world = T · S · p.
    let json = one_triangle(&TRIANGLE, r#""scale":[2,2,2]"#, "")
        .replace(r#""scenes":[{"nodes":[0]}]"#, r#""scenes":[{"nodes":[1]}]"#)
        .replace(
            r#""scale":[2,2,2]}]"#,
            r#""scale":[2,2,2]},{"translation":[10,0,0],"children":[0]}]"#,
        );
    let loaded = load(&json);
    assert_eq!(
        loaded.scene.vertices.position,
        vec![
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(12.0, 0.0, 0.0),
            Vec3::new(10.0, 2.0, 0.0)
        ]
    );
    assert_eq!(loaded.stats.nodes, 2);
    assert_eq!(
        loaded.scene.triangles.node,
        vec![0],
        "the triangle names the node that holds the mesh"
    );
}

#[test]
fn normals_use_the_inverse_transpose() {
    // NORMAL (1, 1, 0)/√2 under scale (2, 1, 1) becomes (0.5, 1, 0) normalised, not (2, 1, 0).
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let mut buf = f32_bytes(&TRIANGLE);
    buf.extend(f32_bytes(&[s, s, 0.0, s, s, 0.0, s, s, 0.0]));
    let json = gltf_with_buffer(
        &buf,
        r#""nodes":[{"mesh":0,"scale":[2,1,1]}],"scenes":[{"nodes":[0]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1}}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                     {"bufferView":0,"byteOffset":36,"componentType":5126,"count":3,"type":"VEC3"}],
        "bufferViews":[{"buffer":0,"byteLength":72}]"#,
    );
    let loaded = load(&json);
    let expected = Vec3::new(0.5, 1.0, 0.0).normalize();
    for n in &loaded.scene.vertices.normal {
        assert!((*n - expected).length() < 1e-6, "{n} vs {expected}");
    }
}

#[test]
fn u8_indices_and_normalized_u8_vec4_colors() {
    let mut buf = f32_bytes(&TRIANGLE);
    buf.extend([255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 128]); // COLOR_0 at 36
    buf.extend([2u8, 1, 0, 0]); // indices at 48 (reversed winding), padded
    let json = gltf_with_buffer(
        &buf,
        r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"COLOR_0":1},"indices":2}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                     {"bufferView":0,"byteOffset":36,"componentType":5121,"normalized":true,"count":3,"type":"VEC4"},
                     {"bufferView":0,"byteOffset":48,"componentType":5121,"count":3,"type":"SCALAR"}],
        "bufferViews":[{"buffer":0,"byteLength":52}]"#,
    );
    let loaded = load(&json);
    assert_eq!(loaded.scene.triangles.vertices, vec![[2, 1, 0]]);
    assert_eq!(loaded.scene.vertices.color, vec![Vec3::X, Vec3::Y, Vec3::Z]);
    assert_eq!(face_normal(&loaded.scene, 0), -Vec3::Z);
}

#[test]
fn indexed_strip_alternates_winding() {
    // A strip over a 2×3 grid in the XY plane: four triangles, all facing +Z.
    let grid = [
        0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 2.0, 0.0, 0.0, 2.0, 1.0, 0.0,
    ];
    let mut buf = f32_bytes(&grid);
    buf.extend(u16_bytes(&[1, 0, 3, 2, 5, 4]));
    let json = gltf_with_buffer(
        &buf,
        r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":5}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":6,"type":"VEC3"},
                     {"bufferView":0,"byteOffset":72,"componentType":5123,"count":6,"type":"SCALAR"}],
        "bufferViews":[{"buffer":0,"byteLength":84}]"#,
    );
    let loaded = load(&json);
    assert_eq!(loaded.scene.triangles.len(), 4);
    for t in 0..4 {
        assert_eq!(face_normal(&loaded.scene, t), Vec3::Z, "triangle {t}");
    }
    // The same indices as a fan: 4 triangles around vertex 1.
    let fan = load(&json.replace(r#""mode":5"#, r#""mode":6"#));
    assert_eq!(fan.scene.triangles.len(), 4);
    assert_eq!(fan.scene.triangles.vertices[0], [0, 3, 1]);
}

#[test]
fn materials_map_metallic_roughness_and_double_sided() {
    let json = one_triangle(&TRIANGLE, "", "")
        .replace(r#""attributes":{"POSITION":0}"#, r#""attributes":{"POSITION":0},"material":0"#)
        .replace(
            r#""scene":0"#,
            r#""materials":[{"name":"gold","doubleSided":true,"pbrMetallicRoughness":{"baseColorFactor":[1.0,0.8,0.2,1.0],"metallicFactor":1.0,"roughnessFactor":0.5}}],"scene":0"#,
        );
    let loaded = load(&json);
    let m = &loaded.scene.materials;
    assert_eq!(m.name, vec!["gold".to_owned()]);
    assert_eq!(m.diffuse[0], Vec3::ZERO);
    assert_eq!(m.specular[0], Vec3::new(1.0, 0.8, 0.2));
    assert!((m.shininess[0] - 30.0).abs() < 1e-4);
    assert_eq!(loaded.scene.triangles.double_sided, vec![true]);
}

#[test]
fn point_spot_and_directional_lights() {
    let json = one_triangle(
        &TRIANGLE,
        "",
        r#""extensionsUsed":["KHR_lights_punctual"],
        "extensions":{"KHR_lights_punctual":{"lights":[
            {"type":"point","color":[1,0.5,0.25],"intensity":8,"range":20},
            {"type":"spot","intensity":100,"spot":{"innerConeAngle":0.2,"outerConeAngle":0.5}},
            {"type":"directional","color":[0,0,1],"intensity":3}]}},"#,
    )
    .replace(
        r#""scenes":[{"nodes":[0]}]"#,
        r#""scenes":[{"nodes":[0,1,2,3]}]"#,
    )
    .replace(
        r#""nodes":[{"mesh":0}]"#,
        r#""nodes":[{"mesh":0},
            {"translation":[1,2,3],"extensions":{"KHR_lights_punctual":{"light":0}}},
            {"translation":[0,5,0],"rotation":[-0.70710677,0,0,0.70710677],"extensions":{"KHR_lights_punctual":{"light":1}}},
            {"rotation":[0,0.70710677,0,0.70710677],"extensions":{"KHR_lights_punctual":{"light":2}}}]"#,
    );
    let loaded = load(&json);
    let l = &loaded.scene.lights;
    assert_eq!(
        l.kind,
        vec![LightKind::Point, LightKind::Spot, LightKind::Directional]
    );
    assert_eq!(l.position[0], Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(l.color[0], Vec3::new(8.0, 4.0, 2.0));
    assert_eq!(l.attenuation[0], Attenuation::Range(20.0));
    // Rotating −Z by −90° about X aims the spot straight down.
    assert!(
        (l.direction[1] - Vec3::NEG_Y).length() < 1e-6,
        "{}",
        l.direction[1]
    );
    assert_eq!(l.position[1], Vec3::new(0.0, 5.0, 0.0));
    assert_eq!(l.color[1], Vec3::splat(100.0));
    assert_eq!(l.attenuation[1], Attenuation::InverseSquare);
    assert_eq!(
        l.cone[1],
        Some(Cone {
            inner: 0.2,
            outer: 0.5
        })
    );
    assert_eq!(l.warn_exponent[1], 0.0);
    // Rotating −Z by 90° about Y points it along −X.
    assert!(
        (l.direction[2] - Vec3::NEG_X).length() < 1e-6,
        "{}",
        l.direction[2]
    );
    assert_eq!(l.color[2], Vec3::new(0.0, 0.0, 3.0));
    assert_eq!(loaded.stats.lights, 3);
}

#[test]
fn perspective_camera_without_zfar() {
    let json = one_triangle(
        &TRIANGLE,
        "",
        r#""cameras":[{"type":"perspective","perspective":{"yfov":0.8,"znear":0.1,"aspectRatio":2.0}}],"#,
    )
    .replace(r#""scenes":[{"nodes":[0]}]"#, r#""scenes":[{"nodes":[0,1]}]"#)
    .replace(r#""nodes":[{"mesh":0}]"#, r#""nodes":[{"mesh":0},{"camera":0,"translation":[0,0,5],"scale":[3,3,3]}]"#);
    let loaded = load(&json);
    let cam = loaded.scene.camera.expect("camera");
    assert!(cam.is_valid());
    assert_eq!((cam.size.width(), cam.size.height()), (960, 480));
    // The view is the inverse of the node's transform without its scale.
    assert!((cam.view.transform_point3(Vec3::ZERO) - Vec3::new(0.0, 0.0, -5.0)).length() < 1e-6);
    assert!((cam.eye() - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-5);
    let Projection::Perspective { fov_y, near, far } = cam.projection else {
        panic!("perspective")
    };
    assert_eq!((fov_y, near), (0.8, 0.1));
    // The far plane reaches past the whole scene.
    let b = loaded.scene.bounds().unwrap();
    assert!(
        far > (b.center() - cam.eye()).length() + b.radius(),
        "far {far}"
    );
}

#[test]
fn orthographic_camera_becomes_parallel() {
    let json = one_triangle(
        &TRIANGLE,
        r#""camera":0"#,
        r#""cameras":[{"type":"orthographic","orthographic":{"xmag":2,"ymag":1,"znear":0.01,"zfar":50}}],"#,
    );
    let cam = load(&json).scene.camera.expect("camera");
    assert_eq!(
        cam.projection,
        Projection::Parallel {
            height: 2.0,
            near: 0.01,
            far: 50.0
        }
    );
    assert_eq!((cam.size.width(), cam.size.height()), (960, 480));
}

#[test]
fn no_camera_means_none() {
    assert!(
        load(&one_triangle(&TRIANGLE, "", ""))
            .scene
            .camera
            .is_none()
    );
}

#[test]
fn document_without_scenes_uses_root_nodes() {
    let json =
        one_triangle(&TRIANGLE, "", "").replace(r#""scene":0,"scenes":[{"nodes":[0]}],"#, "");
    assert_eq!(load(&json).scene.triangles.len(), 1);
}

#[test]
fn sparse_accessor_without_buffer_view_starts_from_zeros() {
    // Base: no bufferView (all zeros); sparse replaces vertices 1 and 2.
    let mut buf = u16_bytes(&[1, 2]);
    buf.extend(f32_bytes(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]));
    let json = gltf_with_buffer(
        &buf,
        r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
        "accessors":[{"componentType":5126,"count":3,"type":"VEC3",
            "sparse":{"count":2,"indices":{"bufferView":0,"componentType":5123},"values":{"bufferView":1}}}],
        "bufferViews":[{"buffer":0,"byteLength":4},{"buffer":0,"byteOffset":4,"byteLength":24}]"#,
    );
    let loaded = load(&json);
    assert_eq!(
        loaded.scene.vertices.position,
        vec![Vec3::ZERO, Vec3::X, Vec3::Y]
    );
}
