//! Warnock (BVH and list variants) against the z-buffer: equal ids and depths at every pixel.

use std::time::{Duration, Instant};

use glam::{IVec2, Vec3};
use prism_core::procedural::Mesh;
use prism_core::raster::SUBPIXEL_ONE;
use prism_core::{
    Camera, FrameSize, Projection, SceneBuilder, ScreenTriangles, TriangleId, VisibilityBuffer,
    geometry,
};
use prism_hsr::agreement::{self, ContractKind};
use prism_hsr::warnock::{self, Candidates, Decision, WarnockConfig};
use prism_hsr::zbuffer;

/// The depths as bits (`f32` equality would take −0 for +0).
fn depth_bits(v: &VisibilityBuffer) -> Vec<u32> {
    v.depth.iter().map(|d| d.to_bits()).collect()
}

fn all_rows(t: &ScreenTriangles) -> Vec<u32> {
    (0..t.len() as u32).collect()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// Checks both variants against the z-buffer, each other, and themselves on 1 vs 2 threads.
/// Returns the mismatch count and the number of "single" decisions (BVH variant).
fn check(name: &str, tris: &ScreenTriangles, selection: &[u32]) -> (u64, u64) {
    let mut singles = 0;
    let reference = zbuffer::render(tris, selection);
    let mut mismatches = 0;
    let mut decisions = None;
    for candidates in [Candidates::Bvh, Candidates::List] {
        let config = WarnockConfig {
            candidates,
            record_windows: true,
            task_pixels: 64,
            ..WarnockConfig::default()
        };
        let (one, s1) = pool(1).install(|| warnock::render(tris, selection, &config));
        let (two, s2) = pool(2).install(|| warnock::render(tris, selection, &config));
        assert_eq!(one, two, "{name} {candidates:?}: 1 vs 2 threads differ");
        assert_eq!(
            s1, s2,
            "{name} {candidates:?}: stats differ by thread count"
        );
        let seq = warnock::render(
            tris,
            selection,
            &WarnockConfig {
                parallel: false,
                task_pixels: 1 << 30,
                ..config
            },
        )
        .0;
        assert_eq!(one, seq, "{name} {candidates:?}: parallel vs sequential");
        let a = agreement::compare(tris, &reference, &one);
        agreement::check_contract(ContractKind::Exact, &a)
            .unwrap_or_else(|e| panic!("{name} {candidates:?}: {e}"));
        mismatches += a.mismatches();
        // Aim: exact equality, depths included.
        assert_eq!(
            one.id, reference.id,
            "{name} {candidates:?}: ids differ from the z-buffer"
        );
        assert_eq!(
            depth_bits(&one),
            depth_bits(&reference),
            "{name} {candidates:?}: depth bits differ from the z-buffer"
        );
        // Final windows tile the frame exactly once.
        let mut count = vec![0u8; tris.size.pixels()];
        for w in &s1.windows {
            for y in w.rect.y0..w.rect.y1 {
                for x in w.rect.x0..w.rect.x1 {
                    count[y as usize * tris.size.width() as usize + x as usize] += 1;
                }
            }
        }
        assert!(
            count.iter().all(|&c| c == 1),
            "{name}: final windows do not tile the frame"
        );
        // The split between the two fill kinds depends on what the candidate source still
        // offers a window (the BVH skips hidden nodes unseen); everything else is the same.
        let mut rects: Vec<_> = s1
            .windows
            .iter()
            .map(|w| (w.rect.y0, w.rect.x0, w.rect.y1, w.rect.x1))
            .collect();
        rects.sort_unstable();
        let d = (
            s1.background,
            s1.single,
            s1.surround_fill + s1.in_front_fill,
            s1.pixel,
            s1.subdivided,
            rects,
        );
        if let Some(prev) = decisions {
            assert_eq!(prev, d, "{name}: BVH and list variants decide differently");
        }
        singles = s1.single;
        decisions = Some(d);
        assert!(s1.json().starts_with('{') && !s1.json().contains("NaN"));
    }
    (mismatches, singles)
}

#[test]
fn built_cases_equal_the_zbuffer() {
    let (mut total, mut singles) = (0, 0);
    let mut frames = 0;
    for case in agreement::cases::all(true) {
        for camera in &case.cameras {
            let tris = geometry::transform(&case.scene, camera);
            let sel = all_rows(&tris);
            let (m, s) = check(case.name, &tris, &sel);
            total += m;
            singles += s;
            frames += 1;
        }
    }
    println!(
        "warnock: {frames} frames, {total} mismatching pixels against the z-buffer, {singles} single windows"
    );
    assert_eq!(total, 0);
    assert!(singles > 0);
}

#[test]
fn near_plane_case_is_clipped() {
    let case = agreement::cases::all(false)
        .into_iter()
        .find(|c| c.name == "near_clipped")
        .unwrap();
    let tris = geometry::transform(&case.scene, &case.cameras.last().unwrap().clone());
    assert!(
        tris.len() > case.scene.triangles.len(),
        "the big triangle should be split by the near plane"
    );
    let sel = all_rows(&tris);
    assert_eq!(check("near_clipped", &tris, &sel).0, 0);
}

#[test]
fn odd_selection_subsets() {
    // Every other row, to make sure rows not selected stay invisible.
    for case in agreement::cases::all(false) {
        let camera = &case.cameras[0];
        let tris = geometry::transform(&case.scene, camera);
        let sel: Vec<u32> = (0..tris.len() as u32).filter(|r| r % 2 == 1).collect();
        assert_eq!(check(case.name, &tris, &sel).0, 0);
    }
}

#[test]
fn decisions_cover_every_kind_on_a_cloud() {
    let case = agreement::cases::all(false)
        .into_iter()
        .find(|c| c.name == "sphere_cloud_medium")
        .unwrap();
    // Large enough that surrounding triangles outgrow 512-pixel pixel-level windows (a quarter
    // of the default, which would need a frame four times as large). Front faces only, so a
    // window inside one triangle can have it alone ("surround fill").
    let camera = case.cameras[0].with_size(FrameSize::new(3200, 2400).unwrap());
    let tris = geometry::transform(&case.scene, &camera);
    let sel: Vec<u32> = all_rows(&tris)
        .into_iter()
        .filter(|&r| tris.signed_area2(r as usize) < 0)
        .collect();
    let config = WarnockConfig {
        record_windows: true,
        pixel_window: 512,
        ..WarnockConfig::default()
    };
    let (vis, stats) = warnock::render(&tris, &sel, &config);
    assert_eq!(vis, zbuffer::render(&tris, &sel));
    for d in [
        Decision::Background,
        Decision::SurroundFill,
        Decision::InFrontFill,
        Decision::Pixel,
    ] {
        assert!(
            stats.windows.iter().any(|w| w.decision == d),
            "no {d:?} window: {}",
            stats.json()
        );
    }
    assert!(stats.hidden > 0 && stats.bvh_nodes_visited > 0);
    let (_, list) = warnock::render(&tris, &sel, &WarnockConfig::list());
    println!("bvh: {}\nlist: {}", stats.json(), list.json());
}

fn screen_of(size: FrameSize, tris: &[([IVec2; 3], [f32; 3])]) -> ScreenTriangles {
    let mut t = ScreenTriangles {
        size,
        ..ScreenTriangles::default()
    };
    for (k, (xy, z)) in tris.iter().enumerate() {
        t.source.push(TriangleId(k as u32));
        t.xy.push(*xy);
        t.z.push(*z);
        t.inv_w.push([1.0; 3]);
        t.bary.push([Vec3::X, Vec3::Y, Vec3::Z]);
    }
    t
}

fn px(x: f32, y: f32) -> IVec2 {
    IVec2::new(
        (x * SUBPIXEL_ONE as f32) as i32,
        (y * SUBPIXEL_ONE as f32) as i32,
    )
}

#[test]
fn hundred_thousand_triangles_on_one_spot_and_zero_area_rows() {
    let size = FrameSize::new(128, 96).unwrap();
    let mut rng = prism_core::procedural::Rng::new(7);
    let mut list = Vec::new();
    for k in 0..100_000 {
        let c = (64.0 + rng.range(-3.0, 3.0), 48.0 + rng.range(-3.0, 3.0));
        let r = rng.range(0.5, 6.0);
        let z = rng.range(0.1, 0.9);
        let xy = [
            px(c.0 - r, c.1 - r),
            px(c.0 + r, c.1 - r * 0.3),
            px(c.0, c.1 + r),
        ];
        // Some exact duplicates (equal depth ties) and some zero-area rows.
        let z3 = if k % 10 == 0 {
            [0.5; 3]
        } else {
            [z, z + 0.01, z - 0.01]
        };
        let xy = if k % 97 == 0 {
            [xy[0], xy[0], xy[1]]
        } else {
            xy
        };
        list.push((xy, z3));
    }
    let tris = screen_of(size, &list);
    let sel = all_rows(&tris);
    let reference = zbuffer::render(&tris, &sel);
    for config in [WarnockConfig::default(), WarnockConfig::list()] {
        let start = Instant::now();
        let (vis, stats) = warnock::render(&tris, &sel, &config);
        let took = start.elapsed();
        println!("{:?}: {took:?} {}", config.candidates, stats.json());
        assert_eq!(vis, reference);
        assert!(took < Duration::from_secs(120), "took {took:?}");
    }
}

#[test]
fn empty_and_degenerate_inputs() {
    let size = FrameSize::new(5, 3).unwrap();
    let tris = screen_of(size, &[]);
    let (vis, stats) = warnock::render(&tris, &[], &WarnockConfig::default());
    assert_eq!(vis, VisibilityBuffer::new(size));
    assert_eq!(stats.background, 1);
    // Only zero-area rows and a triangle entirely off screen.
    let tris = screen_of(
        size,
        &[
            ([px(1.0, 1.0), px(2.0, 2.0), px(3.0, 3.0)], [0.5; 3]),
            ([px(-9.0, -9.0), px(-5.0, -9.0), px(-7.0, -5.0)], [0.5; 3]),
            (
                [px(-1e4, -1e4), px(1e4, -1e4), px(0.0, 1e4)],
                [0.99, 1.0, 1.0],
            ),
        ],
    );
    let sel = all_rows(&tris);
    for config in [WarnockConfig::default(), WarnockConfig::list()] {
        assert_eq!(
            warnock::render(&tris, &sel, &config).0,
            zbuffer::render(&tris, &sel)
        );
    }
}

#[test]
fn depth_beyond_far_is_background_like_the_zbuffer() {
    // Vertex depths at 1.0 exactly and a plane that rounds above 1.0 in places.
    let size = FrameSize::new(37, 23).unwrap();
    let tris = screen_of(
        size,
        &[
            (
                [px(-20.0, -20.0), px(80.0, -10.0), px(10.0, 60.0)],
                [1.0, 1.0, 0.9999999],
            ),
            (
                [px(-20.0, -20.0), px(80.0, -10.0), px(10.0, 60.0)],
                [1.0, 1.0, 1.0],
            ),
            (
                [px(3.0, 2.0), px(30.0, 4.0), px(9.0, 20.0)],
                [1.0, 0.9999, 1.0],
            ),
        ],
    );
    let sel = all_rows(&tris);
    for config in [WarnockConfig::default(), WarnockConfig::list()] {
        assert_eq!(
            warnock::render(&tris, &sel, &config).0,
            zbuffer::render(&tris, &sel)
        );
    }
}

#[test]
fn large_perspective_cloud_bvh_vs_list_timing() {
    // Informative: a ~10k-triangle cloud at 320×240 (the release bench uses 100k at 1280×720).
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(
        &prism_core::procedural::sphere_cloud(60, 4.0, 0.35, 10, 10, 11),
        m,
        false,
    );
    let scene = b.build().unwrap();
    let camera = Camera::fit(
        &scene.bounds().unwrap(),
        Projection::perspective_default(),
        FrameSize::new(320, 240).unwrap(),
    );
    let tris = geometry::transform(&scene, &camera);
    let sel = all_rows(&tris);
    let t = Instant::now();
    let reference = zbuffer::render(&tris, &sel);
    let tz = t.elapsed();
    for config in [WarnockConfig::default(), WarnockConfig::list()] {
        let t = Instant::now();
        let (vis, _) = warnock::render(&tris, &sel, &config);
        println!(
            "{} rows: {:?} {:?} (z-buffer {tz:?})",
            tris.len(),
            config.candidates,
            t.elapsed()
        );
        assert_eq!(vis, reference);
    }
    let _ = Mesh::default();
}

/// Shared data (../shared), if present.
fn shared() -> Option<std::path::PathBuf> {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared"))
        .find(|s| s.join("models").is_dir())
}

/// BVH and list variants (and the z-buffer) on one scene: identical buffers, the same windows,
/// identical on 1 and 2 threads.
fn bvh_equals_list(name: &str, scene: &prism_core::Scene, size: FrameSize) {
    let camera = Camera::fit(
        &scene.bounds().unwrap(),
        Projection::perspective_default(),
        size,
    );
    let tris = geometry::transform(scene, &camera);
    let sel = prism_hsr::backface::select(
        scene,
        &camera,
        &tris,
        &prism_hsr::backface::BackfaceConfig::default(),
    )
    .rows;
    assert!(sel.len() >= 3_000, "{name}: {} rows selected", sel.len());
    let reference = zbuffer::render(&tris, &sel);
    let config = WarnockConfig {
        record_windows: true,
        ..WarnockConfig::default()
    };
    let (bvh, bs) = pool(2).install(|| warnock::render(&tris, &sel, &config));
    let (bvh1, bs1) = pool(1).install(|| warnock::render(&tris, &sel, &config));
    let (list, ls) = pool(2).install(|| warnock::render(&tris, &sel, &WarnockConfig::list()));
    assert_eq!(bvh, bvh1, "{name}: BVH differs by thread count");
    assert_eq!(bs, bs1, "{name}: BVH stats differ by thread count");
    assert!(bvh == list, "{name}: BVH and list buffers differ");
    assert!(bvh == reference, "{name}: BVH differs from the z-buffer");
    for s in [&bs, &ls] {
        assert!(s.json().starts_with('{') && !s.json().contains("NaN"));
    }
    let key = |s: &warnock::WarnockStats| {
        (
            s.windows_per_level,
            s.background,
            s.single,
            s.surround_fill + s.in_front_fill,
            s.pixel,
            s.subdivided,
        )
    };
    assert_eq!(
        key(&bs),
        key(&ls),
        "{name}: the variants decide differently"
    );
    println!("{name}:\n  bvh:  {}\n  list: {}", bs.json(), ls.json());
}

#[test]
fn bvh_and_list_identical_on_large_scenes() {
    let build = |mesh: &Mesh| {
        let mut b = SceneBuilder::new();
        let m = b.material_diffuse(Vec3::ONE);
        b.add_mesh(mesh, m, false);
        b.build().unwrap()
    };
    let size = FrameSize::new(480, 270).unwrap();
    let cloud = prism_core::procedural::sphere_cloud(40, 4.0, 0.7, 9, 32, 0x5eed);
    assert!(cloud.triangle_count() >= 10_000);
    bvh_equals_list("cloud40", &build(&cloud), size);
    let field = prism_core::procedural::wavy_field(80, 4.0, 0.25);
    assert!(field.triangle_count() >= 10_000);
    bvh_equals_list("field", &build(&field), size);
    match shared() {
        Some(s) => {
            // FlightHelmet lists its triangles in mesh order; the Stanford bunny's scan lists
            // them in no spatial order, so the BVH's groups are formed along a Morton curve.
            for (name, file) in [
                ("FlightHelmet", "models/FlightHelmet/glTF/FlightHelmet.gltf"),
                ("StanfordBunny", "models/StanfordBunny/stanford-bunny.obj"),
            ] {
                match prism_io::load(&s.join(file)) {
                    Ok(l) => bvh_equals_list(name, &l.scene, size),
                    Err(e) => println!("skipping {name}: {e}"),
                }
            }
        }
        None => println!("skipping the shared models: ../shared not found"),
    }
}

/// A selection in no spatial order (a mesh's rows shuffled) gives the same buffers as the
/// mesh order, and the BVH variant's queries visit about as many nodes: its groups are formed
/// along a Morton curve then, not of consecutive rows (which would span the whole mesh, and
/// every window's query would visit most of the tree).
#[test]
fn shuffled_selection_is_grouped_spatially() {
    let field = prism_core::procedural::wavy_field(80, 4.0, 0.25);
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(&field, m, false);
    let scene = b.build().unwrap();
    let size = FrameSize::new(480, 270).unwrap();
    let camera = Camera::fit(
        &scene.bounds().unwrap(),
        Projection::perspective_default(),
        size,
    );
    let tris = geometry::transform(&scene, &camera);
    let ordered = all_rows(&tris);
    // A fixed pseudo-random permutation (Fisher-Yates with a linear congruential generator).
    let mut shuffled = ordered.clone();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for i in (1..shuffled.len()).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        shuffled.swap(i, (state >> 33) as usize % (i + 1));
    }
    let reference = zbuffer::render(&tris, &ordered);
    let shuffled_reference = zbuffer::render(&tris, &shuffled);
    assert!(
        shuffled_reference == reference,
        "the z-buffer depends on the row order"
    );
    assert_eq!(depth_bits(&shuffled_reference), depth_bits(&reference));
    let config = WarnockConfig::default();
    let (a, sa) = pool(2).install(|| warnock::render(&tris, &ordered, &config));
    let (b, sb) = pool(2).install(|| warnock::render(&tris, &shuffled, &config));
    let (b1, sb1) = pool(1).install(|| warnock::render(&tris, &shuffled, &config));
    assert!(
        a == reference && b == reference,
        "Warnock differs from the z-buffer"
    );
    assert_eq!(depth_bits(&a), depth_bits(&b));
    assert_eq!(
        (&b, &sb),
        (&b1, &sb1),
        "the shuffled order differs by thread count"
    );
    assert_eq!(sa.windows_per_level, sb.windows_per_level);
    println!(
        "BVH nodes visited: mesh order {}, shuffled {}",
        sa.bvh_nodes_visited, sb.bvh_nodes_visited
    );
    assert!(
        sb.bvh_nodes_visited <= 2 * sa.bvh_nodes_visited,
        "shuffled rows visit {} BVH nodes, the mesh order {}",
        sb.bvh_nodes_visited,
        sa.bvh_nodes_visited
    );
}

/// `pixel_window = 1` (the classic descent to single pixels), 64, 256, 512, 1024, the default 2048
/// and 4096
/// give identical buffers, for both candidate sources, on the built cases and a sphere cloud.
#[test]
fn pixel_window_one_equals_sixty_four() {
    let mut frames = Vec::new();
    for case in agreement::cases::all(false) {
        let camera = &case.cameras[0];
        frames.push((case.name, geometry::transform(&case.scene, camera)));
    }
    let cloud = agreement::cases::all(false)
        .into_iter()
        .find(|c| c.name == "sphere_cloud_medium")
        .unwrap();
    let camera = cloud.cameras[0].with_size(FrameSize::new(640, 480).unwrap());
    frames.push((
        "sphere_cloud_640x480",
        geometry::transform(&cloud.scene, &camera),
    ));
    for (name, tris) in &frames {
        let sel = all_rows(tris);
        let reference = zbuffer::render(tris, &sel);
        for candidates in [Candidates::Bvh, Candidates::List] {
            let at = |pixel_window| {
                warnock::render(
                    tris,
                    &sel,
                    &WarnockConfig {
                        candidates,
                        pixel_window,
                        ..WarnockConfig::default()
                    },
                )
            };
            let ((one, s1), (big, s64)) = (at(1), at(64));
            assert_eq!(
                one, big,
                "{name} {candidates:?}: pixel_window 1 vs 64 differ"
            );
            assert_eq!(
                one, reference,
                "{name} {candidates:?}: differs from the z-buffer"
            );
            assert!(
                s1.windows_visited() >= s64.windows_visited(),
                "{name}: a larger pixel window visits more windows"
            );
            // Zero counts as one; 256, 512, 1024, the default (2048) and a larger window agree too.
            assert_eq!(at(0).0, one, "{name} {candidates:?}: pixel_window 0");
            for pixel_window in [256, 512, 1024, 2048, 4096] {
                assert_eq!(
                    at(pixel_window).0,
                    one,
                    "{name} {candidates:?}: pixel_window 1 vs {pixel_window} differ"
                );
            }
        }
    }
}

/// Random triangles from a few pixels to far beyond the frame, zero-area ones, and tall slivers
/// whose edge values over their box pass the `i32` limits (drawn and classified with the exact
/// `i64` edges), in a narrow tall frame (no lane block fits 7 columns) and a wide one: both
/// variants equal the z-buffer, with small and default pixel windows.
#[test]
fn huge_random_and_sliver_triangles_equal_the_zbuffer() {
    let mut rng = prism_core::procedural::Rng::new(7);
    for (w, h) in [(7, 900), (21, 700), (301, 173)] {
        let size = FrameSize::new(w, h).unwrap();
        let mut list = Vec::new();
        for i in 0..1500 {
            // Up to 40000 pixels (the geometry stage keeps snapped coordinates within about
            // 1.3e7 sub-pixels; the slivers below go to 2^24, beyond it, as a stress case).
            let scale = [3.0, 40.0, 400.0, 4.0e3, 4.0e4][i % 5];
            let c = (
                rng.range(-20.0, w as f32 + 20.0),
                rng.range(-20.0, h as f32 + 20.0),
            );
            let v = [0; 3].map(|_| {
                px(
                    c.0 + rng.range(-scale, scale),
                    c.1 + rng.range(-scale, scale),
                )
            });
            list.push((v, [0; 3].map(|_| rng.range(0.0, 1.0))));
        }
        let tall = 1 << 24;
        for k in 0..200 {
            let xa = -(30 + k % 40) * SUBPIXEL_ONE + k;
            let xb = rng.range(1.0, w as f32) as i32 * SUBPIXEL_ONE;
            let yb = rng.range(0.0, h as f32) as i32 * SUBPIXEL_ONE;
            list.push((
                [
                    IVec2::new(xa, -tall),
                    IVec2::new(xa, tall),
                    IVec2::new(xb, yb),
                ],
                [0; 3].map(|_| rng.range(0.0, 1.0)),
            ));
        }
        list.push(([px(1.0, 1.0), px(2.0, 2.0), px(3.0, 3.0)], [0.5; 3]));
        let tris = screen_of(size, &list);
        let sel = all_rows(&tris);
        let reference = zbuffer::render(&tris, &sel);
        assert!(reference.covered() > w as usize * h as usize / 2);
        for candidates in [Candidates::Bvh, Candidates::List] {
            for pixel_window in [16, 2048] {
                let config = WarnockConfig {
                    candidates,
                    pixel_window,
                    task_pixels: 256,
                    ..WarnockConfig::default()
                };
                let what = format!("{w}x{h} {candidates:?}, pixel window {pixel_window}");
                let (vis, stats) = pool(2).install(|| warnock::render(&tris, &sel, &config));
                assert_eq!(vis.id, reference.id, "{what}");
                assert_eq!(depth_bits(&vis), depth_bits(&reference), "{what}");
                let (one, s1) = pool(1).install(|| warnock::render(&tris, &sel, &config));
                let seq = warnock::render(
                    &tris,
                    &sel,
                    &WarnockConfig {
                        parallel: false,
                        ..config
                    },
                );
                assert_eq!((&one, &s1), (&vis, &stats), "{what}: 1 vs 2 threads");
                assert_eq!(seq.0, vis, "{what}: sequential");
            }
        }
    }
}

/// One triangle over most of a large frame: the root window is "single", its box drawn in
/// strips (the tile of a window is bounded), equal to the z-buffer; and the same with a
/// pixel-level window as large as the frame.
#[test]
fn a_large_single_window_is_drawn_in_strips() {
    let size = FrameSize::new(1500, 1100).unwrap();
    let tris = screen_of(
        size,
        &[(
            [px(-30.5, 20.25), px(1400.0, -50.0), px(700.0, 1090.5)],
            [0.2, 0.7, 0.4],
        )],
    );
    let sel = all_rows(&tris);
    let reference = zbuffer::render(&tris, &sel);
    assert!(reference.covered() > 500_000);
    for pixel_window in [2048, u32::MAX] {
        let config = WarnockConfig {
            pixel_window,
            ..WarnockConfig::default()
        };
        let (vis, stats) = warnock::render(&tris, &sel, &config);
        assert_eq!(stats.windows_visited(), 1);
        assert_eq!(stats.single, 1, "{}", stats.json());
        assert_eq!(vis.id, reference.id);
        assert_eq!(depth_bits(&vis), depth_bits(&reference));
    }
    // Two overlapping triangles, one pixel-level window of the whole frame.
    let tris = screen_of(
        size,
        &[
            (
                [px(-30.5, 20.25), px(1400.0, -50.0), px(700.0, 1090.5)],
                [0.2, 0.7, 0.4],
            ),
            (
                [px(100.0, 1000.0), px(1450.0, 900.0), px(800.0, 3.5)],
                [0.6, 0.1, 0.5],
            ),
        ],
    );
    let sel = all_rows(&tris);
    let reference = zbuffer::render(&tris, &sel);
    let config = WarnockConfig {
        pixel_window: u32::MAX,
        ..WarnockConfig::default()
    };
    let (vis, stats) = warnock::render(&tris, &sel, &config);
    assert_eq!(
        (stats.windows_visited(), stats.pixel),
        (1, 1),
        "{}",
        stats.json()
    );
    assert_eq!(vis.id, reference.id);
    assert_eq!(depth_bits(&vis), depth_bits(&reference));
}
