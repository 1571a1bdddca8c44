//! Bad input: each case is a clear error naming the file (or a documented repair), never a panic.

use super::common;

use std::path::{Path, PathBuf};

use common::{TRIANGLE, f32_bytes, gltf_with_buffer, one_triangle, u16_bytes};
use prism_io::IoError;
use prism_io::gltf::load_slice;

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("prism-io-bad-input");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn err(json: &str) -> IoError {
    match load_slice(json.as_bytes(), None) {
        Ok(l) => panic!("expected an error, loaded {:?}\n{json}", l.stats),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("<memory>: "), "{msg}");
            assert!(!msg.contains('\n'), "one line: {msg}");
            e
        }
    }
}

#[test]
fn missing_file_names_the_file() {
    for name in ["nope.gltf", "nope.glb", "nope.obj"] {
        let path = tmp(name);
        let e = prism_io::load(&path).unwrap_err();
        assert!(matches!(e, IoError::Read { .. }), "{e:?}");
        assert!(e.to_string().contains(&*path.to_string_lossy()), "{e}");
    }
}

#[test]
fn unknown_extension() {
    let e = prism_io::load(Path::new("model.fbx")).unwrap_err();
    assert!(matches!(e, IoError::UnknownFormat { .. }), "{e:?}");
    assert!(e.to_string().contains("model.fbx"));
}

#[test]
fn not_gltf_at_all() {
    for bytes in [
        &b""[..],
        b"hello",
        b"{}",
        b"[1,2,3]",
        b"\x89PNG\r\n\x1a\n",
        b"{\"asset\":{\"version\":\"1.0\"}}",
    ] {
        let e = load_slice(bytes, None).unwrap_err();
        assert!(matches!(e, IoError::NotGltf { .. }), "{bytes:?}: {e:?}");
    }
    // Through a file with a .glb name: the message names it.
    let path = tmp("text.glb");
    std::fs::write(&path, "this is not a model").unwrap();
    let e = prism_io::load(&path).unwrap_err();
    assert!(
        matches!(e, IoError::NotGltf { .. }) && e.to_string().contains("text.glb"),
        "{e}"
    );
}

#[test]
fn truncated_glb_at_several_points() {
    let Some(models) = common::models() else {
        return;
    };
    let glb = std::fs::read(models.join("Box/glTF-Binary/Box.glb")).unwrap();
    for n in [4, 11, 12, 19, 20, 100, glb.len() / 2, glb.len() - 1] {
        let path = tmp(&format!("box-{n}.glb"));
        std::fs::write(&path, &glb[..n]).unwrap();
        let e = prism_io::load(&path).unwrap_err();
        assert!(matches!(e, IoError::Glb { .. }), "cut at {n}: {e:?}");
        assert!(e.to_string().contains(&format!("box-{n}.glb")), "{e}");
    }
    // Cut before the magic is complete, it is no longer recognisably binary glTF.
    assert!(matches!(
        load_slice(&glb[..3], None),
        Err(IoError::NotGltf { .. })
    ));
}

#[test]
fn glb_header_length_below_header_size() {
    let mut b = b"glTF".to_vec();
    b.extend(2u32.to_le_bytes());
    b.extend(5u32.to_le_bytes());
    b.extend([0u8; 16]);
    assert!(matches!(load_slice(&b, None), Err(IoError::Glb { .. })));
}

#[test]
fn accessor_longer_than_its_view() {
    let json = one_triangle(&TRIANGLE, "", "").replace(r#""count":3"#, r#""count":4"#);
    let e = err(&json);
    assert!(
        matches!(
            e,
            IoError::AccessorBounds {
                accessor: 0,
                needed: 48,
                available: 36,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn view_longer_than_its_buffer() {
    let json = one_triangle(&TRIANGLE, "", "").replace(
        r#""bufferViews":[{"buffer":0,"byteLength":36}]"#,
        r#""bufferViews":[{"buffer":0,"byteOffset":8,"byteLength":36}]"#,
    );
    let e = err(&json);
    assert!(
        matches!(
            e,
            IoError::AccessorBounds {
                needed: 44,
                available: 36,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn buffer_shorter_than_declared() {
    let json =
        one_triangle(&TRIANGLE, "", "").replacen(r#""byteLength":36"#, r#""byteLength":40"#, 1);
    let e = err(&json);
    assert!(matches!(e, IoError::Buffer { buffer: 0, .. }), "{e:?}");
    assert!(e.to_string().contains("declares 40 bytes"), "{e}");
}

#[test]
fn external_buffer_missing_or_unreachable() {
    // A previous run leaves the .bin behind; start without it.
    let _ = std::fs::remove_file(tmp("missing.bin"));
    let json = one_triangle(&TRIANGLE, "", "");
    let start = json.find("data:").unwrap();
    let end = start + json[start..].find('"').unwrap();
    let external = format!("{}{}{}", &json[..start], "missing.bin", &json[end..]);
    // From memory there is no directory to look in.
    let e = err(&external);
    assert!(
        matches!(e, IoError::Buffer { .. }) && e.to_string().contains("no base directory"),
        "{e}"
    );
    // From a file, the missing .bin is named.
    let path = tmp("external.gltf");
    std::fs::write(&path, &external).unwrap();
    let e = prism_io::load(&path).unwrap_err();
    assert!(
        e.to_string().contains("missing.bin") && e.to_string().contains("external.gltf"),
        "{e}"
    );
    // Bad percent-encoding and absolute-path schemes are refused, not followed.
    for uri in ["%FF.bin", "file:///etc/passwd", "http://example.com/a.bin"] {
        let e = err(&format!("{}{}{}", &json[..start], uri, &json[end..]));
        assert!(matches!(e, IoError::Buffer { .. }), "{uri}: {e:?}");
    }
    // With the file present next to the .gltf, it loads.
    std::fs::write(tmp("missing.bin"), f32_bytes(&TRIANGLE)).unwrap();
    assert_eq!(prism_io::load(&path).unwrap().stats.triangles, 1);
}

#[test]
fn bad_base64() {
    let json = one_triangle(&TRIANGLE, "", "").replace("base64,", "base64,*");
    assert!(matches!(err(&json), IoError::Buffer { .. }));
}

#[test]
fn index_out_of_range() {
    let mut buf = f32_bytes(&TRIANGLE);
    buf.extend(u16_bytes(&[0, 1, 5, 0]));
    let json = gltf_with_buffer(
        &buf,
        r#""scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                     {"bufferView":0,"byteOffset":36,"componentType":5123,"count":3,"type":"SCALAR"}],
        "bufferViews":[{"buffer":0,"byteLength":44}]"#,
    );
    let e = err(&json);
    assert!(
        matches!(
            e,
            IoError::IndexOutOfRange {
                index: 5,
                count: 3,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("mesh 0 primitive 0"), "{e}");
}

#[test]
fn wrong_accessor_types() {
    // POSITION as VEC2.
    let json = one_triangle(&TRIANGLE, "", "").replace(r#""type":"VEC3""#, r#""type":"VEC2""#);
    let e = err(&json);
    assert!(
        matches!(
            e,
            IoError::AccessorType {
                semantic: "POSITION",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("Vec2"), "{e}");
    // Float indices.
    let json = one_triangle(&TRIANGLE, "", "")
        .replace(
            r#""attributes":{"POSITION":0}"#,
            r#""attributes":{"POSITION":0},"indices":1"#,
        )
        .replace(
            r#""type":"VEC3"}"#,
            r#""type":"VEC3"},{"bufferView":0,"componentType":5126,"count":3,"type":"SCALAR"}"#,
        );
    assert!(matches!(
        err(&json),
        IoError::AccessorType {
            semantic: "indices",
            ..
        }
    ));
    // A stride shorter than the element.
    let json = one_triangle(&TRIANGLE, "", "").replace(
        r#""byteLength":36}]"#,
        r#""byteLength":36,"byteStride":8}]"#,
    );
    assert!(matches!(err(&json), IoError::AccessorType { .. }));
}

#[test]
fn sparse_index_out_of_range() {
    let mut buf = f32_bytes(&TRIANGLE);
    buf.extend(u16_bytes(&[7, 0]));
    let json = gltf_with_buffer(
        &buf,
        r#""scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
            "sparse":{"count":1,"indices":{"bufferView":1,"componentType":5123},"values":{"bufferView":0}}}],
        "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":4}]"#,
    );
    assert!(matches!(
        err(&json),
        IoError::IndexOutOfRange {
            index: 7,
            count: 3,
            ..
        }
    ));
}

#[test]
fn non_finite_positions_drop_their_triangles() {
    // Two triangles over four vertices; vertex 3 is NaN, so the second triangle is dropped.
    let mut buf = f32_bytes(&[
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        f32::NAN,
        1.0,
        0.0,
    ]);
    buf.extend(u16_bytes(&[0, 1, 2, 1, 3, 2]));
    let json = gltf_with_buffer(
        &buf,
        r#""scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"},
                     {"bufferView":0,"byteOffset":48,"componentType":5123,"count":6,"type":"SCALAR"}],
        "bufferViews":[{"buffer":0,"byteLength":60}]"#,
    );
    let loaded = load_slice(json.as_bytes(), None).unwrap();
    assert_eq!(loaded.stats.non_finite_dropped, 1);
    assert_eq!(loaded.scene.triangles.vertices, vec![[0, 1, 2]]);
    assert_eq!(loaded.scene.vertices.position[3], glam::Vec3::ZERO);
    loaded.scene.validate().unwrap();
    // Infinity produced by the node transform counts the same.
    let json = one_triangle(
        &TRIANGLE,
        r#""scale":[1e38,1e38,1e38],"translation":[3e38,0,0]"#,
        "",
    );
    let loaded = load_slice(json.as_bytes(), None).unwrap();
    assert_eq!(
        (
            loaded.stats.non_finite_dropped,
            loaded.scene.triangles.len()
        ),
        (1, 0)
    );
    loaded.scene.validate().unwrap();
}

#[test]
fn degenerate_triangles_are_kept_and_counted() {
    let loaded = load_slice(one_triangle(&[0.0; 9], "", "").as_bytes(), None).unwrap();
    assert_eq!(
        (loaded.stats.degenerate, loaded.scene.triangles.len()),
        (1, 1)
    );
}

#[test]
fn scenes_without_triangles_are_empty_and_ok() {
    for json in [
        r#"{"asset":{"version":"2.0"}}"#.to_owned(),
        r#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{}]}"#.to_owned(),
        one_triangle(&TRIANGLE, "", "").replace(
            r#""attributes":{"POSITION":0}"#,
            r#""attributes":{"POSITION":0},"mode":0"#,
        ),
        one_triangle(&TRIANGLE, "", "")
            .replace(r#""attributes":{"POSITION":0}"#, r#""attributes":{}"#),
    ] {
        let loaded = load_slice(json.as_bytes(), None).unwrap_or_else(|e| panic!("{e}\n{json}"));
        assert!(loaded.scene.triangles.is_empty());
        assert!(loaded.scene.validate().is_ok());
        assert!(loaded.scene.bounds().is_none());
    }
    let points = one_triangle(&TRIANGLE, "", "").replace(
        r#""attributes":{"POSITION":0}"#,
        r#""attributes":{"POSITION":0},"mode":0"#,
    );
    assert_eq!(
        load_slice(points.as_bytes(), None)
            .unwrap()
            .stats
            .points_skipped,
        1
    );
    let no_pos = one_triangle(&TRIANGLE, "", "")
        .replace(r#""attributes":{"POSITION":0}"#, r#""attributes":{}"#);
    assert_eq!(
        load_slice(no_pos.as_bytes(), None)
            .unwrap()
            .stats
            .no_position_skipped,
        1
    );
}

#[test]
fn cyclic_node_graph_is_refused() {
    let json = one_triangle(&TRIANGLE, r#""children":[1]"#, "").replace(
        r#""children":[1]}]"#,
        r#""children":[1]},{"children":[0]}]"#,
    );
    let e = load_slice(json.as_bytes(), None).unwrap_err();
    assert!(
        matches!(e, IoError::Unsupported { .. } | IoError::NotGltf { .. }),
        "{e:?}"
    );
}

#[test]
fn out_of_range_position_accessor_is_refused() {
    // gltf-json's own validation would index past the accessor list here.
    let json = one_triangle(&TRIANGLE, "", "").replace(r#""POSITION":0"#, r#""POSITION":9"#);
    assert!(matches!(err(&json), IoError::NotGltf { .. }));
}

#[test]
fn camera_type_without_its_member_is_dropped() {
    // "type" says orthographic, only a perspective member exists: gltf's accessor would unwrap.
    let json = one_triangle(
        &TRIANGLE,
        r#""camera":0"#,
        r#""cameras":[{"type":"orthographic","perspective":{"yfov":0.7,"znear":0.1}}],"#,
    );
    let loaded = load_slice(json.as_bytes(), None).unwrap();
    assert!(loaded.scene.camera.is_none());
    assert!(loaded.stats.camera_rejected);
}

#[test]
fn obj_with_face_past_the_vertices() {
    let path = tmp("bad.obj");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    let r = prism_io::load(&path);
    assert!(r.is_err(), "{r:?}");
    assert!(r.unwrap_err().to_string().contains("bad.obj"));
}

#[test]
fn obj_with_mtl_materials() {
    std::fs::write(
        tmp("quad.mtl"),
        "newmtl red\nKd 0.9 0.1 0.1\nKs 0.5 0.5 0.5\nNs 64\n",
    )
    .unwrap();
    let path = tmp("quad.obj");
    std::fs::write(
        &path,
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n",
    )
    .unwrap();
    let loaded = prism_io::load(&path).unwrap();
    assert_eq!(loaded.scene.triangles.len(), 2, "the quad is triangulated");
    let m = &loaded.scene.materials;
    assert_eq!(m.name, vec!["red".to_owned()]);
    assert_eq!(m.diffuse[0], glam::Vec3::new(0.9, 0.1, 0.1));
    assert_eq!(m.ambient[0], m.diffuse[0], "no Ka: Ka = Kd");
    assert_eq!(m.specular[0], glam::Vec3::splat(0.5));
    assert_eq!(m.shininess[0], 64.0);
    assert!(
        loaded
            .scene
            .vertices
            .normal
            .iter()
            .all(|n| *n == glam::Vec3::Z)
    );
}

/// From memory with no base directory, an OBJ's `mtllib` is not read: the default grey, the
/// same triangles as from the file.
#[test]
fn obj_from_memory_reads_no_mtl() {
    let text = "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n";
    std::fs::write(tmp("quad2.mtl"), "newmtl red\nKd 0.9 0.1 0.1\n").unwrap();
    let loaded = prism_io::obj::load_slice(text.as_bytes(), None).unwrap();
    assert_eq!(loaded.scene.triangles.len(), 2);
    assert_eq!(loaded.scene.materials.name, vec!["OBJ default".to_owned()]);
    let path = tmp("quad2.obj");
    std::fs::write(&path, text.replace("quad.mtl", "quad2.mtl")).unwrap();
    let from_file = prism_io::load(&path).unwrap();
    assert_eq!(
        from_file.scene.triangles.vertices,
        loaded.scene.triangles.vertices
    );
    assert_eq!(from_file.scene.materials.name, vec!["red".to_owned()]);
    assert_eq!(loaded.stats.material_libraries_unread, 1, "named, not read");
    assert_eq!(from_file.stats.material_libraries_unread, 0);
    let err = prism_io::obj::load_slice(b"v 0 0 0\nf 1 2 9\n", None).unwrap_err();
    assert!(err.to_string().contains("<memory>"), "{err}");
}

/// A triangle using material `m` from the library `lib`.
fn obj_using(lib: &str) -> String {
    format!("mtllib {lib}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n")
}

/// Loads [`obj_using`] `m.mtl`, with `mtl` as that library's text.
fn load_with_mtl(mtl: &str) -> prism_io::Loaded {
    let mtl = mtl.to_owned();
    prism_io::obj::load_slice_with(obj_using("m.mtl").as_bytes(), move |name| {
        assert_eq!(name, Path::new("m.mtl"));
        Ok(mtl.clone().into_bytes())
    })
    .unwrap()
}

/// `tobj`'s own `.mtl` reader panics on a colour of one or two values (an `unwrap` on a short
/// array); Prism reads the libraries itself. One value is all three channels, as the format
/// allows; two are skipped and counted, the rest of the material kept.
#[test]
fn mtl_colours_of_one_or_two_values_load() {
    let one = load_with_mtl("newmtl m\nKd 0.5\nKs 0.25 0.5 0.75\n");
    let m = &one.scene.materials;
    assert_eq!(m.name, ["m"]);
    assert_eq!(m.diffuse[0], glam::Vec3::splat(0.5));
    assert_eq!(m.ambient[0], glam::Vec3::splat(0.5), "no Ka: Ka = Kd");
    assert_eq!(m.specular[0], glam::Vec3::new(0.25, 0.5, 0.75));
    assert_eq!(one.stats.material_statements_skipped, 0);

    let two = load_with_mtl("newmtl m\nKd 0.5 0.5\nKs 0.25 0.5 0.75\nNs 8\n");
    let m = &two.scene.materials;
    assert_eq!(m.diffuse[0], glam::Vec3::splat(0.8), "the default grey");
    assert_eq!(m.specular[0], glam::Vec3::new(0.25, 0.5, 0.75));
    assert_eq!(m.shininess[0], 8.0);
    assert_eq!(two.stats.material_statements_skipped, 1);
    assert_eq!(
        two.scene.triangles.material[0].0, 0,
        "the triangle uses `m`"
    );
}

/// Statements the loader cannot read are skipped one by one (where `tobj` dropped the whole
/// library); statements it does not use are ignored; non-finite colours fall back to the
/// defaults, a missing `Ka` to the repaired `Kd`.
#[test]
fn mtl_statements_that_cannot_be_read_are_skipped_one_by_one() {
    let loaded = load_with_mtl(concat!(
        "Kd 1 0 0\n",             // before any material: ignored
        "newmtl\n",               // no name: skipped
        "Kd 0 1 0\n",             // for the unnamed material: ignored
        "newmtl m\r\n",           // CRLF
        "Ka spectral ka.rfl\n",   // skipped
        "Kd xyz 0.2 0.3 0.4\n",   // skipped
        "Ks 0.1 0.2 0.3 extra\n", // read, the extra word ignored
        "Ns shiny\n",             // skipped
        "illum x\n",              // not used: ignored
        "d -halo 0.5\n",          // not used
        "map_Kd\n",               // not used
        "# Kd 0 0 1\n",
        "#Kd 0 0 1\n",
        "\u{fffd}\u{0} Kd \x7f\n",
    ));
    let m = &loaded.scene.materials;
    assert_eq!(m.name, ["m"]);
    assert_eq!(m.diffuse[0], glam::Vec3::splat(0.8));
    assert_eq!(m.ambient[0], glam::Vec3::splat(0.8));
    assert_eq!(m.specular[0], glam::Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(m.shininess[0], 32.0);
    assert_eq!(loaded.stats.material_statements_skipped, 4);

    let nan = load_with_mtl("newmtl m\nKd nan 0.5 0.5\nKs inf inf inf\nNs -inf\n");
    let m = &nan.scene.materials;
    assert_eq!(
        m.diffuse[0],
        glam::Vec3::splat(0.8),
        "non-finite Kd: the default"
    );
    assert_eq!(m.ambient[0], m.diffuse[0], "Ka from the repaired Kd");
    assert_eq!(m.specular[0], glam::Vec3::splat(0.04));
    assert_eq!(m.shininess[0], 32.0);
    assert!(nan.scene.validate().is_ok());

    // Invalid UTF-8 in a library is read lossily: its other lines still count.
    let bytes = b"newmtl m\n\xff\xfe Kd\nKd 0.1 0.2 0.3\n".to_vec();
    let loaded =
        prism_io::obj::load_slice_with(obj_using("m.mtl").as_bytes(), move |_| Ok(bytes.clone()))
            .unwrap();
    assert_eq!(
        loaded.scene.materials.diffuse[0],
        glam::Vec3::new(0.1, 0.2, 0.3)
    );
}

/// `mtllib` may name several libraries. A library named again is read once but merged again,
/// as `tobj` merges it: the last-named library's material of a name wins. A name that cannot
/// be read counts once however often it is named.
#[test]
fn mtl_libraries_are_read_once_and_merged_as_named() {
    let reads = std::cell::RefCell::new(Vec::new());
    let obj = concat!(
        "mtllib a.mtl b.mtl\nmtllib a.mtl\nmtllib gone.mtl\nmtllib gone.mtl\n",
        "mtllib b.mtl no.mtl\nmtllib my lib.mtl\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        "usemtl a\nf 1 2 3\nusemtl both\nf 1 3 2\n",
    );
    let loaded = prism_io::obj::load_slice_with(obj.as_bytes(), |name| {
        reads.borrow_mut().push(name.to_path_buf());
        match name.to_str() {
            Some("a.mtl") => Ok(b"newmtl a\nKd 1 0 0\nnewmtl both\nKd 0 1 0\n".to_vec()),
            Some("b.mtl") => Ok(b"newmtl both\nKd 0 0 1\n".to_vec()),
            _ => Err(std::io::ErrorKind::NotFound.into()),
        }
    })
    .unwrap();
    let reads = reads.into_inner();
    let names: Vec<&str> = reads.iter().map(|p| p.to_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "a.mtl b.mtl",
            "a.mtl",
            "b.mtl",
            "gone.mtl",
            "b.mtl no.mtl",
            "no.mtl",
            "my lib.mtl",
            "my",
            "lib.mtl"
        ]
    );
    // gone.mtl, no.mtl and "my lib.mtl" (neither word of it could be read either).
    assert_eq!(loaded.stats.material_libraries_unread, 3);
    let m = &loaded.scene.materials;
    let colour = |t: usize| m.diffuse[loaded.scene.triangles.material[t].0 as usize];
    assert_eq!(colour(0), glam::Vec3::X);
    assert_eq!(colour(1), glam::Vec3::Z, "b.mtl was named last");

    // Named again after b.mtl, a.mtl's `both` wins.
    let obj = obj.replace("mtllib b.mtl no.mtl\n", "");
    let loaded = prism_io::obj::load_slice_with(obj.as_bytes(), |name| match name.to_str() {
        Some("a.mtl") => Ok(b"newmtl a\nKd 1 0 0\nnewmtl both\nKd 0 1 0\n".to_vec()),
        Some("b.mtl") => Ok(b"newmtl both\nKd 0 0 1\n".to_vec()),
        _ => Err(std::io::ErrorKind::NotFound.into()),
    })
    .unwrap();
    let m = &loaded.scene.materials;
    let colour = |t: usize| m.diffuse[loaded.scene.triangles.material[t].0 as usize];
    assert_eq!(colour(1), glam::Vec3::Y, "a.mtl was named last");
}

/// Libraries past the loader's byte budget are not read, nor asked for (a hostile OBJ could
/// name one big file under a thousand names).
#[test]
fn mtl_libraries_past_the_byte_budget_are_unread() {
    const SIZE: usize = 4 << 20;
    let count = (prism_io::obj::MAX_MTL_BYTES as usize).div_ceil(SIZE) + 2;
    let obj: String = (0..count).map(|i| format!("mtllib m{i}.mtl\n")).collect();
    let mut library = vec![b'#'; SIZE];
    library[..10].copy_from_slice(b"newmtl m\n#");
    let mut calls = 0;
    let loaded = prism_io::obj::load_slice_with(obj.as_bytes(), |_| {
        calls += 1;
        Ok(library.clone())
    })
    .unwrap();
    let read = (prism_io::obj::MAX_MTL_BYTES as usize) / SIZE;
    assert_eq!(
        calls, read,
        "no library is asked for once the budget is spent"
    );
    assert_eq!(loaded.stats.material_libraries_unread, count - read);
    let m = &loaded.scene.materials.name;
    assert_eq!(m.iter().filter(|n| *n == "m").count(), read);

    // One library over the budget ends the reading.
    let obj = "mtllib big.mtl\nmtllib small.mtl\n";
    let mut asked = Vec::new();
    let loaded = prism_io::obj::load_slice_with(obj.as_bytes(), |name| {
        asked.push(name.to_path_buf());
        Ok(if name == Path::new("big.mtl") {
            vec![b'#'; prism_io::obj::MAX_MTL_BYTES as usize + 1]
        } else {
            b"newmtl s\n".to_vec()
        })
    })
    .unwrap();
    assert_eq!(asked, [Path::new("big.mtl")]);
    assert_eq!(loaded.stats.material_libraries_unread, 2);
}

/// At most `MAX_MTL_MATERIALS` materials come from the libraries: past them `newmtl` is skipped,
/// and a library named again that would pass them is unread. A name repeated within a library
/// takes its first one's place.
#[test]
fn mtl_materials_past_the_limit_are_skipped() {
    let max = prism_io::obj::MAX_MTL_MATERIALS;
    let library: String = (0..max + 10)
        .map(|i| format!("newmtl m{i}\nKd 0.5\n"))
        .collect();
    let obj = "mtllib m.mtl\nmtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m3\nf 1 2 3\n";
    let loaded =
        prism_io::obj::load_slice_with(obj.as_bytes(), |_| Ok(library.clone().into_bytes()))
            .unwrap();
    // Every material is the library's: the one triangle uses m3, so no default grey is added.
    assert_eq!(loaded.scene.materials.len(), max);
    assert_eq!(loaded.stats.material_statements_skipped, 10);
    assert_eq!(
        loaded.stats.material_libraries_unread, 1,
        "named again: over the limit"
    );
    let t = loaded.scene.triangles.material[0].0 as usize;
    assert_eq!(loaded.scene.materials.name[t], "m3");

    let loaded = load_with_mtl("newmtl m\nKd 1 0 0\nKs 1 1 1\nnewmtl m\nKd 0 1 0\n");
    let m = &loaded.scene.materials;
    assert_eq!(m.name, ["m"]);
    assert_eq!(m.diffuse[0], glam::Vec3::Y);
    assert_eq!(m.specular[0], glam::Vec3::splat(0.04), "started over");
}

/// A file named inside a model that is not a regular file is refused before it is opened:
/// `/dev/zero` would be read until memory runs out, and opening a FIFO blocks until a writer
/// opens it. A directory is refused the same way. A pseudo file that reports no length, such
/// as `/proc/self/pagemap` (terabytes long), reads as empty.
#[cfg(unix)]
#[test]
fn devices_fifos_and_directories_are_not_read() {
    // A glTF buffer: an error naming the buffer.
    let json = one_triangle(&TRIANGLE, "", "");
    let start = json.find("data:").unwrap();
    let end = start + json[start..].find('"').unwrap();
    let path = tmp("device-buffer.gltf");
    let depth = path.ancestors().count();
    let zero = format!("{}dev/zero", "../".repeat(depth));
    std::fs::write(&path, format!("{}{zero}{}", &json[..start], &json[end..])).unwrap();
    let e = prism_io::load(&path).unwrap_err();
    assert!(matches!(e, IoError::Buffer { .. }), "{e:?}");
    assert!(e.to_string().contains("not a regular file"), "{e}");
    if Path::new("/proc/self/pagemap").exists() {
        let pagemap = format!("{}proc/self/pagemap", "../".repeat(depth));
        std::fs::write(
            &path,
            format!("{}{pagemap}{}", &json[..start], &json[end..]),
        )
        .unwrap();
        let e = prism_io::load(&path).unwrap_err();
        assert!(e.to_string().contains("has only 0"), "{e}");
    }

    // The model itself, through a link.
    let link = tmp("zero.obj");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let e = prism_io::load(&link).unwrap_err();
    assert!(matches!(e, IoError::Read { .. }), "{e:?}");
    assert!(e.to_string().contains("not a regular file"), "{e}");

    // Material libraries: a device, a directory and (where `mkfifo` exists) a FIFO are unread.
    let fifo = tmp("fifo.mtl");
    let _ = std::fs::remove_file(&fifo);
    let have_fifo = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if !have_fifo {
        eprintln!("skipping the FIFO case: mkfifo is not available");
    }
    let dir = tmp("");
    for lib in ["/dev/zero", dir.to_str().unwrap(), "fifo.mtl"] {
        if lib == "fifo.mtl" && !have_fifo {
            continue;
        }
        let path = tmp("device-mtl.obj");
        std::fs::write(&path, obj_using(lib)).unwrap();
        let loaded = prism_io::load(&path).unwrap();
        assert_eq!(loaded.stats.material_libraries_unread, 1, "{lib}");
        assert_eq!(loaded.scene.materials.name, ["OBJ default"], "{lib}");
    }
}

/// One triangle with a texture coordinate and a normal, for the OBJ index tests.
const OBJ_TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";

/// An OBJ text loaded from memory (no `.mtl` read).
fn load_obj(text: &str) -> Result<prism_io::Loaded, prism_io::IoError> {
    prism_io::obj::load_slice(text.as_bytes(), None)
}

/// Indices that made `tobj` overflow or index past its arrays are refused with an error
/// that names the line and the index (the first was found by the `obj_load` fuzz target).
#[test]
fn huge_or_wrapping_attribute_indices_are_errors() {
    for (face, line) in [
        // `vn * 3 + 2` wraps to 1: tobj indexed its normals at `usize::MAX`.
        (
            "f 1//6148914691236517206 2//1 3//1",
            "line 6: face normal: index 6148914691236517206 is",
        ),
        (
            "f 1/9223372036854775807/1 2/1/1 3/1/1",
            "face texture coordinate: index 9223372036854775807 is",
        ),
        // Relative indices past the elements read so far wrap around.
        (
            "f 1//-52 2//1 3//1",
            "face normal (relative index -52): index 52 is",
        ),
        ("f 1/-2/1 2/1/1 3/1/1", "(relative index -2): index 2 is"),
        ("f 1/2/1 2/1/1 3/1/1", "face texture coordinate: index 2 is"),
        (
            "f 1/1/1 2/1/1\nf 1/1/1 2/1/1 3/1/2",
            "line 7: face normal: index 2 is",
        ),
    ] {
        let text = format!("{OBJ_TRIANGLE}{face}\n");
        let err = load_obj(&text).expect_err(face).to_string();
        assert!(err.contains(line), "{face}: {err}");
        assert!(err.contains("out of range"), "{face}: {err}");
    }
}

/// In-range indices, relative ones, forward references and indices of kinds the file has
/// none of (which tobj ignores) still load, and points and lines are not checked.
#[test]
fn valid_attribute_indices_still_load() {
    for text in [
        format!("{OBJ_TRIANGLE}f 1/1/1 2/1/1 3/1/1\n"),
        format!("{OBJ_TRIANGLE}f -3/-1/-1 -2/-1/-1 -1/-1/-1\n"),
        format!("{OBJ_TRIANGLE}f 1//1 2//1 3//1\nvn 0 1 0\nf 1//2 2//2 3//-1\n"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/7/9 2/7/9 3/7/9\n".to_owned(),
        format!("{OBJ_TRIANGLE}l 1/1/99 2/1/99\nf 1 2 3\n"),
        format!("{OBJ_TRIANGLE}f 1//1 2//1 3//1\r\n"),
    ] {
        let loaded = load_obj(&text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
        assert!(!loaded.scene.triangles.is_empty(), "{text:?}");
    }
}
