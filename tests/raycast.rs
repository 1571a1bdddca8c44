//! Ray casting against the z-buffer under its contract: mismatches only at near ties and edges.

use glam::Vec3;
use prism_core::{
    Camera, FrameSize, Projection, Scene, SceneBuilder, ScreenTriangles, geometry, procedural,
};
use prism_hsr::agreement::{self, Agreement, ContractKind};
use prism_hsr::raycast::{self, RaycastConfig};
use prism_hsr::zbuffer;

fn all_rows(t: &ScreenTriangles) -> Vec<u32> {
    (0..t.len() as u32).collect()
}

/// Ray casting `rows` against the z-buffer's picture of them.
fn raycast_agreement(
    scene: &Scene,
    camera: &Camera,
    tris: &ScreenTriangles,
    rows: &[u32],
) -> Agreement {
    let reference = zbuffer::render(tris, rows);
    let (vis, _) = raycast::render(scene, camera, tris, rows, &RaycastConfig::default());
    agreement::compare(tris, &reference, &vis)
}

fn add(total: &mut Agreement, a: &Agreement) {
    total.pixels += a.pixels;
    total.equal += a.equal;
    total.near_tie += a.near_tie;
    total.intersection += a.intersection;
    total.edge += a.edge;
    total.unexplained += a.unexplained;
}

#[test]
fn built_cases_agree_with_the_zbuffer_under_the_raycast_contract() {
    let mut total = Agreement::default();
    let mut frames = 0;
    for case in agreement::cases::all(true) {
        let mut per_case = Agreement::default();
        for camera in &case.cameras {
            let tris = geometry::transform(&case.scene, camera);
            let sel = all_rows(&tris);
            let reference = zbuffer::render(&tris, &sel);
            let (vis, stats) =
                raycast::render(&case.scene, camera, &tris, &sel, &RaycastConfig::default());
            let a = agreement::compare(&tris, &reference, &vis);
            agreement::check_contract(ContractKind::Raycast, &a).unwrap_or_else(|e| {
                panic!(
                    "{} {:?} {:?}: {e}",
                    case.name, camera.projection, camera.size
                )
            });
            assert_eq!(stats.rays, tris.size.pixels() as u64);
            assert!(!stats.json().contains("NaN"));
            add(&mut per_case, &a);
            frames += 1;
        }
        println!("{:>20}: {}", case.name, per_case.json());
        add(&mut total, &per_case);
    }
    println!(
        "raycast: {frames} frames, agreement rate {:.6}: {}",
        total.rate(),
        total.json()
    );
    assert_eq!(total.unexplained, 0);
    // Pixels at the crossing lines of interpenetrating spheres, where the snapped screen planes and
    // the world-space triangles differ by more than the near-tie tolerance: a handful.
    assert!(
        total.intersection * 100_000 <= total.pixels,
        "{}",
        total.json()
    );
    assert!(total.rate() > 0.99);
}

#[test]
fn parallel_equals_sequential() {
    let case = agreement::cases::all(false)
        .into_iter()
        .find(|c| c.name == "sphere_cloud_medium")
        .unwrap();
    let camera = case.cameras[0];
    let tris = geometry::transform(&case.scene, &camera);
    let sel = all_rows(&tris);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one
        .install(|| raycast::render(&case.scene, &camera, &tris, &sel, &RaycastConfig::default()));
    let b = two
        .install(|| raycast::render(&case.scene, &camera, &tris, &sel, &RaycastConfig::default()));
    let c = raycast::render(
        &case.scene,
        &camera,
        &tris,
        &sel,
        &RaycastConfig { parallel: false },
    );
    assert_eq!(a, b);
    assert_eq!(a, c);
}

#[test]
fn back_faces_not_selected_are_transparent() {
    // With only front faces selected, rays pass through the back faces of the nearer sphere.
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(&procedural::uv_sphere(Vec3::ZERO, 1.0, 12, 24), m, false);
    b.add_mesh(
        &procedural::uv_sphere(Vec3::new(0.6, 0.2, -2.0), 1.0, 12, 24),
        m,
        false,
    );
    let scene = b.build().unwrap();
    for projection in [
        Projection::perspective_default(),
        Projection::parallel_default(),
    ] {
        let camera = Camera::fit(
            &scene.bounds().unwrap(),
            projection,
            FrameSize::new(120, 90).unwrap(),
        );
        let tris = geometry::transform(&scene, &camera);
        let front: Vec<u32> = (0..tris.len() as u32)
            .filter(|&r| tris.signed_area2(r as usize) < 0)
            .collect();
        let a = raycast_agreement(&scene, &camera, &tris, &front);
        println!("{projection:?}: {}", a.json());
        agreement::check_contract(ContractKind::Raycast, &a).unwrap();
    }
}

#[test]
fn empty_selection_and_near_plane() {
    let case = agreement::cases::all(false)
        .into_iter()
        .find(|c| c.name == "near_clipped")
        .unwrap();
    for camera in &case.cameras {
        let tris = geometry::transform(&case.scene, camera);
        let (vis, stats) =
            raycast::render(&case.scene, camera, &tris, &[], &RaycastConfig::default());
        assert_eq!(vis.covered(), 0);
        assert_eq!(stats.hits, 0);
        let sel = all_rows(&tris);
        let (vis, stats) =
            raycast::render(&case.scene, camera, &tris, &sel, &RaycastConfig::default());
        let a = agreement::compare(&tris, &zbuffer::render(&tris, &sel), &vis);
        println!("near: {} {}", a.json(), stats.json());
        agreement::check_contract(ContractKind::Raycast, &a).unwrap();
    }
}

/// A one-mesh, double-sided scene and a camera at `eye` looking at `target`: the form the
/// `render` fuzz target builds its cases in.
fn fuzz_case(
    positions: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
    (eye, target): (Vec3, Vec3),
    projection: Projection,
    (w, h): (u32, u32),
) -> (Scene, Camera) {
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(&procedural::Mesh { positions, indices }, m, true);
    let camera = Camera::look_at(
        eye,
        target,
        Vec3::Y,
        projection,
        FrameSize::new(w, h).unwrap(),
    );
    (b.build().unwrap(), camera)
}

/// Found by the `render` fuzz target: a triangle with an edge exactly on a column of pixel
/// centres, clipped into two pieces by the left side of the view. The fill rule leaves the
/// centres on that (right) edge uncovered; the rays hit the triangle there, and with no piece
/// covering the centre ray casting writes the source's lowest row — the other piece, whose own
/// edges are pixels away. The mismatches are edge mismatches of the source triangle.
#[test]
fn rays_on_a_clipped_triangles_edge_are_edge_mismatches() {
    let (scene, camera) = fuzz_case(
        vec![
            Vec3::new(2.03125, -3.3125, -3.3125),
            Vec3::new(2.8125, 0.0, 0.0),
            Vec3::new(0.0, 0.8125, 0.0),
        ],
        vec![[2, 0, 1]],
        (
            Vec3::new(0.0625, 0.0, 0.0),
            Vec3::new(3.65625, 0.03125, 0.0),
        ),
        Projection::Parallel {
            height: 2.4375,
            near: -2.0,
            far: 4.875,
        },
        (33, 34),
    );
    let tris = geometry::transform(&scene, &camera);
    assert_eq!(tris.len(), 2, "the triangle is clipped into two pieces");
    let rows = all_rows(&tris);
    let a = raycast_agreement(&scene, &camera, &tris, &rows);
    assert!(a.edge > 0, "the case no longer arises: {}", a.json());
    agreement::check_contract(ContractKind::Raycast, &a).unwrap();
}

/// Found by the `render` fuzz target: triangles lying on the far plane of a parallel camera
/// whose far plane passes through the eye (the scene as the fuzzer made it). The z-buffer keeps
/// their fragments at depth 1.0 (the tie with the cleared buffer goes to the row); a ray's
/// parameter there may round past the far plane and miss. Those pixels are near ties with the
/// background.
#[test]
fn triangles_on_the_far_plane_are_near_ties_with_the_background() {
    let (scene, camera) = fuzz_case(
        vec![
            Vec3::new(-1.46875, 0.0, -3.28125),
            Vec3::new(-0.03125, -1.0, 3.375),
            Vec3::new(3.4375, -0.15625, 0.53125),
            Vec3::new(0.03125, 0.0625, -0.15625),
            Vec3::new(-0.96875, -0.28125, 0.0),
            Vec3::new(1.21875, -0.75, 0.28125),
            Vec3::new(-0.03125, -0.03125, -0.03125),
            Vec3::new(-0.03125, -0.03125, -0.03125),
            Vec3::new(-0.03125, 1.84375, -0.03125),
            Vec3::new(-0.03125, -2.5625, 0.28125),
            Vec3::new(-2.59375, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -0.03125),
            Vec3::new(0.53125, 0.03125, 0.0625),
            Vec3::new(-0.09375, -0.5625, -0.03125),
            Vec3::new(-0.03125, -0.5625, -0.0625),
            Vec3::new(-0.53125, 0.0, 0.0),
            Vec3::new(0.0, 0.71875, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(-3.59375, -2.375, -3.59375),
            Vec3::new(0.0625, 1.46875, 1.40625),
        ],
        vec![
            [20, 2, 1],
            [9, 2, 7],
            [0, 10, 9],
            [0, 0, 0],
            [10, 18, 16],
            [0, 9, 1],
            [2, 2, 8],
            [9, 0, 17],
            [1, 2, 0],
            [7, 0, 2],
            [2, 8, 9],
            [0, 17, 1],
            [2, 0, 8],
            [2, 2, 12],
            [12, 1, 2],
            [0, 7, 8],
            [2, 2, 9],
            [0, 16, 2],
            [9, 0, 2],
            [2, 8, 12],
            [12, 18, 18],
            [18, 9, 18],
            [18, 12, 12],
            [0, 0, 2],
            [0, 0, 2],
            [1, 2, 15],
            [2, 8, 0],
            [12, 0, 2],
            [2, 2, 17],
            [0, 20, 9],
            [0, 0, 17],
            [1, 0, 0],
        ],
        (Vec3::ZERO, Vec3::ZERO),
        Projection::Parallel {
            height: 1.0625,
            near: -1.875,
            far: 0.0,
        },
        (51, 33),
    );
    let tris = geometry::transform(&scene, &camera);
    let rows = all_rows(&tris);
    let a = raycast_agreement(&scene, &camera, &tris, &rows);
    assert!(a.near_tie > 0, "the case no longer arises: {}", a.json());
    agreement::check_contract(ContractKind::Raycast, &a).unwrap();
}

/// Stacked copies of a triangle (one box) build as one primitive of the tree: PLOC, merging
/// pairs that choose each other, had merged one pair of a run of equal boxes per pass
/// (quadratic: 20 000 copies took seconds, 200 000 minutes; in test builds obvhs's recursive
/// validation overflowed a worker's stack). The picture still agrees with the z-buffer, the
/// lowest row winning every tie, and another triangle beside the stack is found as before.
#[test]
fn stacked_copies_of_a_triangle_build_one_primitive() {
    const COPIES: u32 = 20_000;
    let mut positions = vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let mut indices = vec![[0, 1, 2]; COPIES as usize];
    positions.extend([
        Vec3::new(1.0, -1.0, 0.5),
        Vec3::new(2.0, -1.0, 0.5),
        Vec3::new(1.5, 0.5, 0.5),
    ]);
    indices.push([3, 4, 5]);
    let (scene, camera) = fuzz_case(
        positions,
        indices,
        (Vec3::new(0.5, 0.0, 4.0), Vec3::new(0.5, 0.0, 0.0)),
        Projection::Perspective {
            fov_y: 1.0,
            near: 0.1,
            far: 10.0,
        },
        (24, 16),
    );
    let tris = geometry::transform(&scene, &camera);
    let sel = all_rows(&tris);
    let (vis, stats) = raycast::render(&scene, &camera, &tris, &sel, &RaycastConfig::default());
    assert_eq!(stats.triangles, u64::from(COPIES) + 1);
    assert!(stats.bvh_nodes <= 3, "two primitives: {}", stats.bvh_nodes);
    let reference = zbuffer::render(&tris, &sel);
    let a = agreement::compare(&tris, &reference, &vis);
    agreement::check_contract(ContractKind::Raycast, &a).unwrap();
    let ids: std::collections::BTreeSet<u32> = vis.id.iter().copied().collect();
    assert!(ids.contains(&0) && ids.contains(&COPIES), "{ids:?}");
    assert!(
        ids.iter().all(|&i| i == 0 || i == COPIES || i == u32::MAX),
        "{ids:?}"
    );
}
