//! Depth sort against the z-buffer, pixel by pixel, under the visibility contract: ids must agree
//! except where the two rows' depths differ by less than 1e-5 or within √2 pixels of the line where
//! their depth planes meet (an intersection or split line).

use std::time::Instant;

use glam::{IVec2, Vec3};
use prism_core::procedural::{self, Rng};
use prism_core::raster::TriangleSetup;
use prism_core::{
    Camera, FrameSize, Projection, SceneBuilder, ScreenTriangles, TriangleId, VisibilityBuffer,
    geometry,
};
use prism_hsr::backface::{self, BackfaceConfig};
use prism_hsr::painter::{self, PainterConfig, PainterOutput, PainterStats};
use prism_hsr::zbuffer;

/// A screen table from triangles given in pixel coordinates and depth.
fn table(w: u32, h: u32, tris: &[[[f32; 3]; 3]]) -> ScreenTriangles {
    let mut t = ScreenTriangles {
        size: FrameSize::new(w, h).unwrap(),
        ..ScreenTriangles::default()
    };
    for (i, tri) in tris.iter().enumerate() {
        let xy =
            tri.map(|p| IVec2::new((p[0] * 256.0).round() as i32, (p[1] * 256.0).round() as i32));
        if prism_core::raster::orient2d(xy[0], xy[1], xy[2]) == 0 {
            continue;
        }
        t.source.push(TriangleId(i as u32));
        t.xy.push(xy);
        t.z.push(tri.map(|p| p[2]));
        t.inv_w.push([1.0; 3]);
        t.bary.push([Vec3::X, Vec3::Y, Vec3::Z]);
    }
    t
}

/// The f64 depth plane of a row over pixel-centre coordinates: z = a·x + b·y + c.
fn plane(tris: &ScreenTriangles, row: usize) -> [f64; 3] {
    let p = [0, 1, 2].map(|k| {
        let v = tris.xy[row][k];
        [
            f64::from(v.x) / 256.0 - 0.5,
            f64::from(v.y) / 256.0 - 0.5,
            f64::from(tris.z[row][k]),
        ]
    });
    let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
    let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
    let nz = e1[0] * e2[1] - e1[1] * e2[0];
    let a = -(e1[1] * e2[2] - e1[2] * e2[1]) / nz;
    let b = -(e1[2] * e2[0] - e1[0] * e2[2]) / nz;
    [a, b, p[0][2] - a * p[0][0] - b * p[0][1]]
}

#[derive(Debug, Default)]
struct Report {
    covered: usize,
    mismatches: usize,
    ties: usize,
    lines: usize,
    unexplained: usize,
}

impl Report {
    fn rate(&self) -> f64 {
        self.mismatches as f64 / self.covered.max(1) as f64
    }
}

/// Compares the painter's buffer with the z-buffer's and classifies every differing pixel.
fn classify(
    tris: &ScreenTriangles,
    reference: &VisibilityBuffer,
    vis: &VisibilityBuffer,
) -> Report {
    let w = tris.size.width() as usize;
    let mut r = Report {
        covered: reference.covered(),
        ..Report::default()
    };
    for i in 0..vis.id.len() {
        let (a, b) = (vis.id[i], reference.id[i]);
        if a == b {
            continue;
        }
        r.mismatches += 1;
        if a == VisibilityBuffer::NONE || b == VisibilityBuffer::NONE {
            r.unexplained += 1;
            continue;
        }
        let (x, y) = ((i % w) as i32, (i / w) as i32);
        let sa = TriangleSetup::new(tris, a as usize).unwrap();
        let sb = TriangleSetup::new(tris, b as usize).unwrap();
        if (sa.depth_at(x, y) - sb.depth_at(x, y)).abs() < 1e-5 {
            r.ties += 1;
            continue;
        }
        let (pa, pb) = (plane(tris, a as usize), plane(tris, b as usize));
        let l = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
        let value = l[0] * f64::from(x) + l[1] * f64::from(y) + l[2];
        let grad = (l[0] * l[0] + l[1] * l[1]).sqrt();
        if value.abs() <= std::f64::consts::SQRT_2 * grad {
            r.lines += 1;
        } else {
            r.unexplained += 1;
            if r.unexplained <= 5 {
                eprintln!(
                    "unexplained at ({x}, {y}): painter row {a} depth {}, z-buffer row {b} depth {}",
                    sa.depth_at(x, y),
                    sb.depth_at(x, y)
                );
            }
        }
    }
    r
}

/// Runs both, asserts the contract, returns the painter's stats, order and report.
fn check(
    name: &str,
    tris: &ScreenTriangles,
    selection: &[u32],
    config: &PainterConfig,
) -> (PainterStats, PainterOutput, Report) {
    let reference = zbuffer::render(tris, selection);
    let mut vis = VisibilityBuffer::new(tris.size);
    let mut out = PainterOutput::default();
    let start = Instant::now();
    let stats = painter::render_ordered_into(tris, selection, &mut vis, config, &mut out);
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let report = classify(tris, &reference, &vis);
    println!(
        "{name}: {} rows, {ms:.1} ms, mismatch rate {:.3e} ({} of {} covered: {} ties, {} on lines, {} unexplained); splits {} cycles {} swaps {} budget_exhausted {}",
        selection.len(),
        report.rate(),
        report.mismatches,
        report.covered,
        report.ties,
        report.lines,
        report.unexplained,
        stats.splits,
        stats.cycles,
        stats.swaps,
        stats.budget_exhausted
    );
    assert_eq!(report.unexplained, 0, "{name}: unexplained mismatches");
    assert_eq!(vis.covered(), reference.covered(), "{name}: coverage");
    assert!(stats.json().starts_with('{') && !stats.json().contains("NaN"));
    (stats, out, report)
}

fn all(tris: &ScreenTriangles) -> Vec<u32> {
    (0..tris.len() as u32).collect()
}

/// Every split row's pieces together cover exactly the row's pixel centres.
fn assert_pieces_partition(tris: &ScreenTriangles, out: &PainterOutput) {
    let mut sums = std::collections::HashMap::<u32, u64>::new();
    for p in out.order.iter().filter(|p| p.split) {
        *sums.entry(p.row).or_default() += p.pixels;
    }
    for p in out.order.iter().filter(|p| !p.split) {
        assert!(
            !sums.contains_key(&p.row),
            "row {} painted whole and split",
            p.row
        );
    }
    for (&row, &sum) in &sums {
        let s = TriangleSetup::new(tris, row as usize).unwrap();
        let mut n = 0u64;
        for y in s.bbox.y0..s.bbox.y1 {
            for x in s.bbox.x0..s.bbox.x1 {
                n += u64::from(s.covers(x, y));
            }
        }
        assert_eq!(
            sum, n,
            "row {row}: pieces cover {sum} pixels, the triangle {n}"
        );
    }
}

#[test]
fn two_interpenetrating_triangles_are_split() {
    let tris = table(
        64,
        64,
        &[
            [[4.0, 6.0, 0.2], [60.0, 12.0, 0.8], [28.0, 60.0, 0.5]],
            [[6.0, 50.0, 0.8], [58.0, 44.0, 0.2], [12.0, 3.0, 0.5]],
        ],
    );
    let (stats, out, _) = check(
        "interpenetrating",
        &tris,
        &all(&tris),
        &PainterConfig::default(),
    );
    assert!(stats.splits >= 1);
    assert!(out.order.iter().any(|p| p.split));
    assert_pieces_partition(&tris, &out);
}

/// A stick: a rectangle from `s` to `e`, half-width `hw`, extended by `ext` at both ends, with
/// depth `zs` at `s` and `ze` at `e` (linear along the stick), as two triangles.
fn stick(s: [f32; 2], e: [f32; 2], hw: f32, ext: f32, zs: f32, ze: f32) -> [[[f32; 3]; 3]; 2] {
    let d = [e[0] - s[0], e[1] - s[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let t = [d[0] / len, d[1] / len];
    let n = [-t[1] * hw, t[0] * hw];
    let z = |k: f32| zs + (ze - zs) * k / len;
    let a = [s[0] - t[0] * ext, s[1] - t[1] * ext];
    let b = [e[0] + t[0] * ext, e[1] + t[1] * ext];
    let (za, zb) = (z(-ext), z(len + ext));
    let p0 = [a[0] + n[0], a[1] + n[1], za];
    let p1 = [a[0] - n[0], a[1] - n[1], za];
    let p2 = [b[0] - n[0], b[1] - n[1], zb];
    let p3 = [b[0] + n[0], b[1] + n[1], zb];
    [[p0, p1, p2], [p0, p2, p3]]
}

#[test]
fn three_sticks_tilted_along_their_length() {
    let k = [[16.0, 22.0], [82.0, 20.0], [48.0, 82.0]];
    let mut v = Vec::new();
    for i in 0..3 {
        // Far at the start, near at the end: each stick lies on the next one where they cross
        // (and each straddles the others' planes, so plane splits resolve it).
        v.extend(stick(k[i], k[(i + 1) % 3], 5.0, 9.0, 0.7, 0.3));
    }
    let tris = table(100, 100, &v);
    let (stats, out, report) = check(
        "three tilted sticks",
        &tris,
        &all(&tris),
        &PainterConfig::default(),
    );
    assert!(stats.splits >= 1);
    assert_eq!(report.mismatches, report.ties, "only depth ties may differ");
    assert_pieces_partition(&tris, &out);
}

/// The classic cycle in which no stick straddles another's plane: sticks along the sides of an
/// equilateral triangle around `c`, stick `i` on the plane `z = 0.5 + g_i·(p − c)` with
/// `g_A = 0`, `g_B = s·n_B`, `g_C = s·(n_B + n_C) = −s·n_A` (`n` the sides' outward normals): each
/// stick lies wholly behind the previous one's plane, and A is over B, B over C, C over A.
#[test]
fn three_sticks_in_a_cycle_are_split() {
    let c = [50.0f32, 50.0];
    let r = 35.0f32;
    let corner = |deg: f32| {
        let a = deg.to_radians();
        [c[0] + r * a.cos(), c[1] + r * a.sin()]
    };
    let k = [corner(-90.0), corner(30.0), corner(150.0)];
    let normal = |i: usize| {
        let (a, b) = (k[i], k[(i + 1) % 3]);
        let m = [(a[0] + b[0]) * 0.5 - c[0], (a[1] + b[1]) * 0.5 - c[1]];
        let l = (m[0] * m[0] + m[1] * m[1]).sqrt();
        [m[0] / l, m[1] / l]
    };
    let s = 0.005f32;
    let (nb, nc) = (normal(1), normal(2));
    let g = [
        [0.0, 0.0],
        [s * nb[0], s * nb[1]],
        [s * (nb[0] + nc[0]), s * (nb[1] + nc[1])],
    ];
    let mut v = Vec::new();
    for i in 0..3 {
        for mut tri in stick(k[i], k[(i + 1) % 3], 4.0, 8.0, 0.0, 0.0) {
            for p in &mut tri {
                p[2] = 0.5 + g[i][0] * (p[0] - c[0]) + g[i][1] * (p[1] - c[1]);
            }
            v.push(tri);
        }
    }
    let tris = table(100, 100, &v);
    let (stats, out, report) = check(
        "three sticks cycle",
        &tris,
        &all(&tris),
        &PainterConfig::default(),
    );
    assert!(stats.cycles >= 1, "no cycle found");
    assert!(stats.splits >= 1);
    assert!(!stats.budget_exhausted);
    assert_eq!(report.mismatches, report.ties, "only depth ties may differ");
    assert_pieces_partition(&tris, &out);
    // The z-buffer sees the cycle: each stick is on top somewhere.
    let reference = zbuffer::render(&tris, &all(&tris));
    for stick_rows in [[0u32, 1], [2, 3], [4, 5]] {
        assert!(reference.id.iter().any(|id| stick_rows.contains(id)));
    }
}

#[test]
fn coplanar_overlap_goes_to_the_lower_row() {
    // Constant depth: the z-buffer's tie rule decides, the painter must match it exactly.
    for flip in [false, true] {
        let mut v = vec![
            [[4.0, 4.0, 0.5], [50.0, 8.0, 0.5], [10.0, 50.0, 0.5]],
            [[60.0, 60.0, 0.5], [14.0, 56.0, 0.5], [54.0, 10.0, 0.5]],
        ];
        if flip {
            v.reverse();
        }
        let tris = table(64, 64, &v);
        let (_, _, report) = check(
            "coplanar flat",
            &tris,
            &all(&tris),
            &PainterConfig::default(),
        );
        assert_eq!(report.mismatches, 0);
    }
    // A slanted common plane z = 0.3 + 0.004·x + 0.002·y.
    let z = |x: f32, y: f32| 0.3 + 0.004 * x + 0.002 * y;
    let pt = |x: f32, y: f32| [x, y, z(x, y)];
    let tris = table(
        64,
        64,
        &[
            [pt(4.0, 4.0), pt(50.0, 8.0), pt(10.0, 50.0)],
            [pt(60.0, 60.0), pt(14.0, 56.0), pt(54.0, 10.0)],
            [pt(2.0, 30.0), pt(62.0, 34.0), pt(30.0, 2.0)],
        ],
    );
    let (_, _, report) = check(
        "coplanar slanted",
        &tris,
        &all(&tris),
        &PainterConfig::default(),
    );
    assert_eq!(report.mismatches, report.ties);
    let reference = zbuffer::render(&tris, &all(&tris));
    let (vis, _) = painter::render(&tris, &all(&tris), &PainterConfig::default());
    // Where all three overlap, row 0 must be on top.
    assert_eq!(vis.id[25 * 64 + 25], 0);
    assert_eq!(reference.id[25 * 64 + 25], 0);
}

fn scene_table(
    meshes: &[procedural::Mesh],
    projection: Projection,
    size: FrameSize,
    cull: bool,
) -> (ScreenTriangles, Vec<u32>) {
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    for mesh in meshes {
        b.add_mesh(mesh, m, false);
    }
    let scene = b.build().unwrap();
    let camera = Camera::fit(&scene.bounds().unwrap(), projection, size);
    let tris = geometry::transform(&scene, &camera);
    let sel = backface::select(
        &scene,
        &camera,
        &tris,
        &BackfaceConfig {
            cull,
            ..BackfaceConfig::default()
        },
    );
    (tris, sel.rows)
}

#[test]
fn nested_boxes() {
    let boxes: Vec<_> = (1..=4)
        .map(|i| procedural::cuboid(Vec3::splat(-(i as f32)), Vec3::splat(i as f32)))
        .collect();
    for projection in [
        Projection::perspective_default(),
        Projection::parallel_default(),
    ] {
        for cull in [true, false] {
            let (tris, sel) =
                scene_table(&boxes, projection, FrameSize::new(160, 120).unwrap(), cull);
            let (_, _, report) = check("nested boxes", &tris, &sel, &PainterConfig::default());
            assert_eq!(report.mismatches, report.ties);
        }
    }
}

#[test]
fn sliver_and_full_screen_triangles() {
    let tris = table(
        80,
        60,
        &[
            // Covers the whole screen, slanted, far.
            [
                [-100.0, -100.0, 0.9],
                [300.0, -90.0, 0.8],
                [-90.0, 300.0, 0.95],
            ],
            // A sliver across it, in front.
            [[1.0, 1.0, 0.1], [79.0, 58.0, 0.2], [79.3, 58.1, 0.2]],
            // A sliver that pierces the full-screen triangle.
            [[0.5, 55.0, 0.5], [79.5, 3.0, 0.99], [79.5, 3.4, 0.99]],
            // A triangle behind everything.
            [[10.0, 10.0, 0.97], [70.0, 12.0, 0.97], [40.0, 50.0, 0.97]],
            // A near full-screen triangle in front of most.
            [
                [-200.0, 50.0, 0.05],
                [300.0, 45.0, 0.05],
                [40.0, 70.0, 0.05],
            ],
        ],
    );
    let (_, out, _) = check(
        "sliver / full screen",
        &tris,
        &all(&tris),
        &PainterConfig::default(),
    );
    assert_pieces_partition(&tris, &out);
}

#[test]
fn many_triangles_on_one_pixel() {
    let mut rng = Rng::new(7);
    let mut v = Vec::new();
    for _ in 0..2000 {
        let c = [16.0 + rng.range(-0.4, 0.4), 16.0 + rng.range(-0.4, 0.4)];
        let tri = [0, 1, 2].map(|_| {
            [
                c[0] + rng.range(-2.0, 2.0),
                c[1] + rng.range(-2.0, 2.0),
                rng.range(0.05, 0.95),
            ]
        });
        v.push(tri);
    }
    let tris = table(32, 32, &v);
    let (stats, out, _) = check(
        "2000 on one pixel",
        &tris,
        &all(&tris),
        &PainterConfig::default(),
    );
    assert!(stats.pieces_painted > 0);
    if !stats.budget_exhausted {
        assert_pieces_partition(&tris, &out);
    }
}

#[test]
fn hundred_thousand_triangles_on_one_spot_finish_bounded() {
    let mut rng = Rng::new(11);
    // Half are stacked screen-parallel at distinct depths (a pure sort), half random and
    // interpenetrating (splits until the budget runs out).
    for (name, slanted) in [("100k stacked", false), ("100k interpenetrating", true)] {
        let mut v = Vec::with_capacity(100_000);
        for i in 0..100_000 {
            let c = [20.0 + rng.range(-1.0, 1.0), 20.0 + rng.range(-1.0, 1.0)];
            let z0 = 0.05 + 0.9 * (i as f32 / 100_000.0);
            let tri = [0, 1, 2].map(|_| {
                let z = if slanted { rng.range(0.05, 0.95) } else { z0 };
                [c[0] + rng.range(-3.0, 3.0), c[1] + rng.range(-3.0, 3.0), z]
            });
            v.push(tri);
        }
        let tris = table(40, 40, &v);
        let start = Instant::now();
        let (stats, _, _) = check(name, &tris, &all(&tris), &PainterConfig::default());
        let s = start.elapsed().as_secs_f64();
        println!("{name}: {s:.2} s with the check; {}", stats.json());
        if !slanted {
            assert_eq!(stats.splits, 0);
            assert!(!stats.budget_exhausted);
        }
    }
}

#[test]
fn sphere_cloud_agrees_with_the_z_buffer() {
    let mesh = procedural::sphere_cloud(60, 4.0, 0.5, 8, 16, 3);
    for (projection, cull) in [
        (Projection::perspective_default(), true),
        (Projection::parallel_default(), false),
    ] {
        let (tris, sel) = scene_table(
            std::slice::from_ref(&mesh),
            projection,
            FrameSize::new(200, 150).unwrap(),
            cull,
        );
        let (stats, out, _) = check("sphere cloud", &tris, &sel, &PainterConfig::default());
        if !stats.budget_exhausted {
            assert_pieces_partition(&tris, &out);
        }
    }
    // Far apart spheres do not intersect: exact agreement up to depth ties.
    let mesh = procedural::sphere_cloud(20, 40.0, 0.5, 8, 16, 5);
    let (tris, sel) = scene_table(
        std::slice::from_ref(&mesh),
        Projection::perspective_default(),
        FrameSize::new(200, 150).unwrap(),
        true,
    );
    let (_, _, report) = check("disjoint spheres", &tris, &sel, &PainterConfig::default());
    assert_eq!(report.mismatches, report.ties);
}

#[test]
fn tiny_budget_falls_back_to_depth_test() {
    let mesh = procedural::sphere_cloud(40, 3.0, 0.6, 8, 16, 9);
    let (tris, sel) = scene_table(
        std::slice::from_ref(&mesh),
        Projection::perspective_default(),
        FrameSize::new(120, 90).unwrap(),
        false,
    );
    let config = PainterConfig {
        split_budget: Some(3),
        work_budget: Some(2000),
        ..PainterConfig::default()
    };
    let (stats, out, _) = check("tiny budget", &tris, &sel, &config);
    assert!(stats.budget_exhausted);
    assert!(stats.fallback_pieces > 0);
    assert_eq!(
        out.order.iter().filter(|p| p.depth_tested).count() as u64,
        stats.fallback_pieces
    );
}

/// The shared data folder (`../shared`), if present.
fn shared() -> Option<std::path::PathBuf> {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared"))
        .find(|s| s.join("models").is_dir())
}

#[test]
fn flight_helmet_agrees_with_the_z_buffer_under_the_contract() {
    use prism_hsr::agreement::{ContractKind, check_contract, compare};
    let Some(shared) = shared() else {
        println!("skipping: ../shared not found");
        return;
    };
    let path = shared.join("models/FlightHelmet/glTF/FlightHelmet.gltf");
    if !path.is_file() {
        println!("skipping: {} not found", path.display());
        return;
    }
    let scene = prism_io::load(&path).expect("FlightHelmet loads").scene;
    let size = FrameSize::new(480, 270).unwrap();
    let camera = Camera::fit(
        &scene.bounds().unwrap(),
        Projection::perspective_default(),
        size,
    );
    let tris = geometry::transform(&scene, &camera);
    let sel = backface::select(&scene, &camera, &tris, &BackfaceConfig::default());
    let reference = zbuffer::render(&tris, &sel.rows);
    let start = Instant::now();
    let (vis, stats) = painter::render(&tris, &sel.rows, &PainterConfig::default());
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let agreement = compare(&tris, &reference, &vis);
    println!(
        "FlightHelmet 480x270: {} rows selected, painter {ms:.1} ms (test profile); {}; agreement {}",
        sel.rows.len(),
        stats.json(),
        agreement.json()
    );
    assert!(!stats.budget_exhausted, "{}", stats.json());
    check_contract(ContractKind::Painter, &agreement).unwrap();
}

#[test]
fn paint_order_and_buffer_do_not_depend_on_the_thread_count() {
    let mesh = procedural::sphere_cloud(40, 3.0, 0.6, 8, 16, 13);
    let (tris, sel) = scene_table(
        std::slice::from_ref(&mesh),
        Projection::perspective_default(),
        FrameSize::new(200, 150).unwrap(),
        false,
    );
    let run = |threads: usize, config: &PainterConfig| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut vis = VisibilityBuffer::new(tris.size);
            let mut out = PainterOutput::default();
            let stats = painter::render_ordered_into(&tris, &sel, &mut vis, config, &mut out);
            (vis, out, stats)
        })
    };
    for config in [
        PainterConfig::default(),
        PainterConfig {
            split_budget: Some(5),
            work_budget: Some(5000),
            tile_size: 8,
            ..PainterConfig::default()
        },
        PainterConfig {
            tile_size: u32::MAX,
            ..PainterConfig::default()
        },
    ] {
        let one = run(1, &config);
        let four = run(4, &config);
        assert_eq!(one.0.id, four.0.id);
        assert_eq!(
            one.0.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            four.0.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(one.1, four.1);
        assert_eq!(one.2, four.2);
    }
}

/// Found by the `render` fuzz target: a triangle clipped at the far plane, whose depth plane
/// passes 1.0 at covered pixel centres along an edge once its vertices are snapped. Those
/// fragments lie behind the cleared buffer, so the z-buffer leaves the pixels background; the
/// painter, which paints without a depth test, must leave them too.
#[test]
fn fragments_beyond_the_far_plane_stay_background() {
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    let mesh = procedural::Mesh {
        positions: vec![
            Vec3::new(2.03125, -3.3125, 0.1875),
            Vec3::new(2.8125, 1.40625, 0.0),
            Vec3::ZERO,
        ],
        indices: vec![[0, 2, 1]],
    };
    b.add_mesh(&mesh, m, true);
    let scene = b.build().unwrap();
    let camera = Camera::look_at(
        Vec3::ZERO,
        Vec3::ZERO,
        Vec3::Y,
        Projection::Parallel {
            height: 0.0625,
            near: -1.484375,
            far: 0.0,
        },
        FrameSize::new(63, 33).unwrap(),
    );
    let tris = geometry::transform(&scene, &camera);
    let rows = all(&tris);
    // The case arises: covered centres whose depth is beyond 1.0.
    let beyond = (0..tris.len())
        .filter_map(|r| TriangleSetup::new(&tris, r))
        .map(|s| {
            let b = s.bbox;
            (b.y0..b.y1)
                .flat_map(|y| (b.x0..b.x1).map(move |x| (x, y)))
                .filter(|&(x, y)| s.covers(x, y) && s.depth_at(x, y) > 1.0)
                .count()
        })
        .sum::<usize>();
    assert!(beyond > 0, "no fragment beyond the far plane");
    let reference = zbuffer::render(&tris, &rows);
    let (vis, _) = painter::render(&tris, &rows, &PainterConfig::default());
    assert_eq!(vis.id, reference.id);
}

/// Found by the `render` fuzz target (the scene as the fuzzer made it: double-sided triangles
/// cut by the near plane of a parallel camera). Three of its triangles share a vertex, and the
/// lines where two of them meet the third's depth plane pass within rounding of each other, so a
/// split left a piece with two near-duplicate vertices. The edge between them (1e-15 pixels long,
/// its direction rounding noise) once counted as a separating axis against a farther piece
/// that shared a strip of pixels with it, and the farther piece was painted on top: 24 pixels
/// outside the contract. Split pieces are now separated only where both projections are
/// measured apart (`painter::polygons_separated`).
#[test]
fn a_piece_with_near_duplicate_vertices_is_not_separated_by_noise() {
    use prism_hsr::agreement::{ContractKind, check_contract, compare};
    let positions = [
        [-4.0, -1.84375, 0.3125],
        [0.0, -0.21875, 2.84375],
        [-0.21875, 0.96875, -0.03125],
        [-0.03125, -0.03125, -0.03125],
        [-0.03125, -0.03125, -0.03125],
        [-3.125, -3.21875, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [3.34375, 3.34375, 3.34375],
        [3.34375, -3.15625, -1.5625],
        [0.0, 3.34375, 3.34375],
        [3.34375, 3.34375, -3.15625],
        [-1.5625, 1.34375, -0.28125],
        [3.34375, 1.0, 0.0],
        [0.0, -3.34375, 0.3125],
        [1.875, 0.96875, 0.0],
        [2.84375, -0.3125, 0.84375],
        [-2.875, 0.1875, -0.21875],
    ]
    .map(Vec3::from)
    .to_vec();
    let indices = vec![
        [3, 10, 15],
        [15, 8, 17],
        [10, 0, 9],
        [17, 10, 0],
        [12, 2, 15],
        [15, 4, 15],
        [12, 7, 9],
        [17, 0, 0],
        [15, 15, 15],
        [8, 0, 12],
        [8, 8, 11],
        [10, 8, 11],
        [9, 8, 0],
        [9, 17, 10],
        [9, 11, 11],
        [5, 17, 9],
        [12, 1, 8],
        [11, 10, 0],
        [9, 17, 14],
        [15, 15, 15],
        [15, 15, 15],
        [13, 8, 1],
        [16, 0, 0],
        [8, 3, 7],
        [7, 12, 0],
        [0, 9, 10],
        [0, 11, 0],
        [11, 6, 7],
        [4, 6, 9],
        [17, 3, 10],
        [15, 15, 8],
        [17, 10, 0],
        [9, 17, 10],
        [0, 12, 2],
        [15, 15, 4],
        [7, 12, 7],
        [9, 17, 13],
        [0, 15, 15],
    ];
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(&procedural::Mesh { positions, indices }, m, true);
    let scene = b.build().unwrap();
    let camera = Camera::look_at(
        Vec3::new(0.3125, -0.875, 2.84375),
        Vec3::new(1.34375, -4.0, 0.0),
        Vec3::Y,
        Projection::Parallel {
            height: 5.6875,
            near: -2.0,
            far: 4.0,
        },
        FrameSize::new(64, 37).unwrap(),
    );
    let tris = geometry::transform(&scene, &camera);
    let sel = backface::select(&scene, &camera, &tris, &BackfaceConfig::default());
    let reference = zbuffer::render(&tris, &sel.rows);
    let (vis, stats) = painter::render(&tris, &sel.rows, &PainterConfig::default());
    assert!(
        stats.splits > 0 && stats.cycles > 0,
        "the case no longer arises: {}",
        stats.json()
    );
    assert!(!stats.budget_exhausted, "{}", stats.json());
    check_contract(ContractKind::Painter, &compare(&tris, &reference, &vis)).unwrap();
}
