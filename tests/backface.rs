//! Back-face detection: the textbook facts on a closed convex mesh and the agreement of the
//! object-space and screen-space tests.

use glam::{Mat4, Quat, Vec3};
use prism_core::procedural::{self, Rng};
use prism_core::{Camera, FrameSize, Projection, Scene, SceneBuilder, geometry};
use prism_hsr::backface::{self, BackfaceConfig, BackfaceMethod, EDGE_ON};

fn sphere_scene(stacks: u32, slices: u32, double_sided: bool) -> Scene {
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(
        &procedural::uv_sphere(Vec3::ZERO, 1.0, stacks, slices),
        m,
        double_sided,
    );
    b.build().unwrap()
}

fn size() -> FrameSize {
    FrameSize::new(320, 240).unwrap()
}

fn perspective_at(distance: f32) -> Camera {
    // An oblique direction so no ring of the UV sphere is exactly edge-on.
    let dir = Vec3::new(0.31, 0.42, 0.85).normalize();
    let projection = Projection::Perspective {
        fov_y: 100f32.to_radians(),
        near: 0.01,
        far: 100.0,
    };
    Camera::look_at(dir * distance, Vec3::ZERO, Vec3::Y, projection, size())
}

#[test]
fn sphere_parallel_removes_half() {
    let scene = sphere_scene(96, 192, false);
    let camera = Camera::fit(
        &scene.bounds().unwrap(),
        Projection::parallel_default(),
        size(),
    );
    let stats = backface::scene_stats(&scene, &camera);
    let f = stats.back_fraction();
    println!(
        "parallel: {} of {} back ({:.4}), edge-on {}",
        stats.back, stats.triangles, f, stats.edge_on
    );
    assert!((f - 0.5).abs() <= 0.02, "back fraction {f}");
    assert_eq!(stats.front + stats.back, stats.triangles);
}

#[test]
fn sphere_perspective_removes_more_than_half_rising_as_eye_approaches() {
    let scene = sphere_scene(96, 192, false);
    let mut last = 0.5;
    for d in [10.0, 5.0, 3.0, 2.0, 1.5] {
        let stats = backface::scene_stats(&scene, &perspective_at(d));
        let f = stats.back_fraction();
        // Analytically the visible cap is (1 − 1/d) / 2 of the sphere's area.
        println!(
            "eye at {d} radii: back fraction {f:.4} (cap theory {:.4})",
            1.0 - (1.0 - 1.0 / d) / 2.0
        );
        assert!(f > last, "at {d} radii {f} ≤ {last}");
        last = f;
    }
}

/// |N̂·P̂| for scene triangle `t`.
fn facing_cos(scene: &Scene, camera: &Camera, t: usize) -> f32 {
    let [v1, v2, v3] = scene.triangle_positions(t);
    let n = (v2 - v1).cross(v3 - v2).normalize_or_zero();
    n.dot(camera.to_viewer(v1)).abs()
}

fn random_closed_scene(seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    for k in 0..6 {
        let mesh = match k % 3 {
            0 => procedural::uv_sphere(
                Vec3::ZERO,
                rng.range(0.3, 1.0),
                12 + (rng.next_u64() % 20) as u32,
                16 + (rng.next_u64() % 30) as u32,
            ),
            1 => procedural::torus(Vec3::ZERO, rng.range(0.5, 1.0), rng.range(0.1, 0.4), 24, 12),
            _ => procedural::cuboid(
                Vec3::splat(-rng.range(0.2, 0.8)),
                Vec3::splat(rng.range(0.2, 0.8)),
            ),
        };
        let axis = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        )
        .normalize_or(Vec3::Y);
        let t = Mat4::from_scale_rotation_translation(
            Vec3::new(
                rng.range(0.5, 1.5),
                rng.range(0.5, 1.5),
                rng.range(0.5, 1.5),
            ),
            Quat::from_axis_angle(axis, rng.range(0.0, std::f32::consts::TAU)),
            Vec3::new(
                rng.range(-3.0, 3.0),
                rng.range(-3.0, 3.0),
                rng.range(-3.0, 3.0),
            ),
        );
        b.add_mesh_transformed(&mesh, t, m, false);
    }
    b.build().unwrap()
}

/// Whether row `row`'s snapped area is within the change that rounding its vertices to the 1/256
/// pixel grid can make (each coordinate moves by at most half a unit, which changes twice the area
/// by at most the L1 perimeter): its screen winding then says nothing about the face.
fn snap_limited(tris: &prism_core::ScreenTriangles, row: usize) -> bool {
    let [a, b, c] = tris.xy[row];
    let l1 = |p: glam::IVec2, q: glam::IVec2| i64::from((p.x - q.x).abs() + (p.y - q.y).abs());
    let perimeter = l1(a, b) + l1(b, c) + l1(c, a);
    tris.signed_area2(row).abs() <= perimeter
}

#[test]
fn object_space_equals_screen_space_where_not_edge_on() {
    let mut compared = 0;
    let mut skipped = 0;
    let mut snap_skipped = 0;
    for seed in 0..8u64 {
        let scene = random_closed_scene(seed);
        let bounds = scene.bounds().unwrap();
        for projection in [
            Projection::perspective_default(),
            Projection::parallel_default(),
        ] {
            let dir = Vec3::new(0.3 + seed as f32 * 0.1, 0.5, 1.0);
            let camera =
                Camera::fit_from(&bounds, dir, projection, FrameSize::new(800, 600).unwrap());
            let tris = geometry::transform(&scene, &camera);
            let scene_front = backface::front_facing_scene(&scene, &camera);
            let all = BackfaceConfig {
                method: BackfaceMethod::ObjectSpace,
                cull: false,
            };
            let obj = backface::select(
                &scene,
                &camera,
                &tris,
                &BackfaceConfig { cull: true, ..all },
            );
            let scr = backface::select(
                &scene,
                &camera,
                &tris,
                &BackfaceConfig {
                    method: BackfaceMethod::ScreenSpace,
                    cull: true,
                },
            );
            let everything = backface::select(&scene, &camera, &tris, &all);
            assert_eq!(everything.rows.len(), tris.len());
            assert_eq!(everything.stats, obj.stats, "cull=false still counts");
            let in_obj: std::collections::HashSet<u32> = obj.rows.iter().copied().collect();
            let in_scr: std::collections::HashSet<u32> = scr.rows.iter().copied().collect();
            for row in 0..tris.len() {
                let t = tris.source[row].index();
                if facing_cos(&scene, &camera, t) < EDGE_ON {
                    skipped += 1;
                    continue;
                }
                let r = row as u32;
                assert_eq!(in_obj.contains(&r), scene_front[t]);
                if snap_limited(&tris, row) {
                    // Thinner than the snapping error: the snapped winding is not the geometry's.
                    snap_skipped += 1;
                    continue;
                }
                assert_eq!(
                    in_obj.contains(&r),
                    in_scr.contains(&r),
                    "seed {seed} {projection:?} row {row} area {} cos {}",
                    tris.signed_area2(row),
                    facing_cos(&scene, &camera, t)
                );
                compared += 1;
            }
            assert!(obj.rows.windows(2).all(|w| w[0] < w[1]));
        }
    }
    println!(
        "compared {compared} rows, skipped {skipped} edge-on and {snap_skipped} thinner than the snapping error"
    );
    assert!(
        snap_skipped * 100 < compared,
        "more than 1 % of rows snap-limited"
    );
    assert!(compared > 10_000);
}

#[test]
fn double_sided_back_faces_are_kept() {
    let scene = sphere_scene(16, 32, true);
    let camera = Camera::fit(
        &scene.bounds().unwrap(),
        Projection::parallel_default(),
        size(),
    );
    let tris = geometry::transform(&scene, &camera);
    let sel = backface::select(&scene, &camera, &tris, &BackfaceConfig::default());
    assert_eq!(sel.rows.len(), tris.len());
    assert_eq!(sel.stats.double_sided_kept, sel.stats.back);
    assert!(sel.stats.back > 0);
    assert!(sel.stats.json().starts_with("{\"triangles\":"));
}

/// The textbook formula, one face at a time with `glam`: the blocked lane pass must give the same
/// flags bit for bit.
fn reference_flags(scene: &Scene, camera: &Camera) -> Vec<u8> {
    let eps2 = EDGE_ON * EDGE_ON;
    (0..scene.triangles.vertices.len())
        .map(|t| {
            let [v1, v2, v3] = scene.triangle_positions(t);
            let n = (v2 - v1).cross(v3 - v2);
            let p = if camera.projection.is_parallel() {
                camera.to_viewer(Vec3::ZERO)
            } else {
                camera.eye() - v1
            };
            let d = n.dot(p);
            let edge = d * d < eps2 * n.length_squared() * p.length_squared();
            u8::from(d >= 0.0) | (u8::from(edge) << 1)
        })
        .collect()
}

#[test]
fn lane_and_parallel_passes_equal_the_per_face_formula() {
    for seed in [3, 4] {
        // 6 meshes: the triangle count is not a multiple of the lane width, so the tail is run.
        let scene = random_closed_scene(seed);
        for projection in [
            Projection::perspective_default(),
            Projection::parallel_default(),
        ] {
            let camera = Camera::fit(&scene.bounds().unwrap(), projection, size());
            let expected = reference_flags(&scene, &camera);
            let mut flags = Vec::new();
            backface::classify_scene_into(&scene, &camera, &mut flags);
            assert_eq!(flags, expected);
            let mut par = Vec::new();
            backface::classify_scene_par_into(&scene, &camera, &mut par);
            assert_eq!(par, expected);
        }
    }
    // More than one rayon chunk.
    let scene = sphere_scene(200, 256, false);
    let camera = perspective_at(3.0);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    backface::classify_scene_into(&scene, &camera, &mut a);
    backface::classify_scene_par_into(&scene, &camera, &mut b);
    assert!(a.len() > 1 << 16);
    assert_eq!(a, b);
    assert_eq!(a, reference_flags(&scene, &camera));
}

/// The cull ahead of the geometry stage (`keep_scene_into`, branch-free, chunk by chunk in
/// parallel) keeps exactly the front faces and the double-sided back faces, in order, with the
/// statistics of the scene pass: several chunks of 8192 triangles, meshes single- and
/// double-sided in turn, scratch reused from a larger scene.
#[test]
fn culling_ahead_keeps_front_and_double_sided_faces() {
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    for k in 0..5 {
        let center = Vec3::new(k as f32 * 2.5 - 5.0, 0.0, 0.0);
        b.add_mesh(&procedural::uv_sphere(center, 1.0, 40, 60), m, k % 2 == 1);
    }
    let scene = b.build().unwrap();
    assert!(scene.triangles.len() > 2 * 8192);
    let camera = perspective_at(12.0);
    let front = backface::front_facing_scene(&scene, &camera);
    let expected: Vec<u32> = (0..scene.triangles.len())
        .filter(|&t| front[t] || scene.triangles.double_sided[t])
        .map(|t| t as u32)
        .collect();
    assert!(expected.len() < scene.triangles.len() && expected.len() > scene.triangles.len() / 2);
    let (mut flags, mut keep) = (vec![7u8; 100_000], vec![3u32; 5]);
    for _ in 0..2 {
        let stats = backface::keep_scene_into(&scene, &camera, &mut flags, &mut keep);
        assert_eq!(keep, expected);
        assert_eq!(stats, backface::scene_stats(&scene, &camera));
    }
}
