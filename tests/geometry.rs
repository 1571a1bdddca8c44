//! The geometry stage: clipping in homogeneous space before the divide, the guard band, and the
//! fill rule through the whole chain (scene → screen → z-buffer).

use glam::{DVec3, Vec3};
use prism::hsr::zbuffer;
use prism::procedural::{Mesh, quad};
use prism::{Camera, FrameSize, Projection, Scene, SceneBuilder, VisibilityBuffer, geometry};

fn scene_of(mesh: &Mesh) -> Scene {
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(mesh, m, true);
    b.build().unwrap()
}

fn all_rows(n: usize) -> Vec<u32> {
    (0..n as u32).collect()
}

/// The pixels whose centre ray hits triangle `tri` (world space) in front of the near plane,
/// computed in f64 independently of the raster.
fn reference_coverage(camera: &Camera, tri: [Vec3; 3]) -> Vec<bool> {
    let size = camera.size;
    let inv = camera.view_projection().as_dmat4().inverse();
    let view = camera.view.as_dmat4();
    let near = match camera.projection {
        Projection::Perspective { near, .. } | Projection::Parallel { near, .. } => f64::from(near),
    };
    let [a, b, c] = tri.map(|p| p.as_dvec3());
    let mut out = vec![false; size.pixels()];
    for y in 0..size.height() {
        for x in 0..size.width() {
            let ndc_x = (f64::from(x) + 0.5) / f64::from(size.width()) * 2.0 - 1.0;
            let ndc_y = 1.0 - (f64::from(y) + 0.5) / f64::from(size.height()) * 2.0;
            let p0 = inv.project_point3(DVec3::new(ndc_x, ndc_y, 0.0));
            // A point part-way into the frustum: with a far plane at 1e7 the f32 matrix's far plane
            // is at infinity, so ndc z = 1 would unproject to a point at infinity.
            let p1 = inv.project_point3(DVec3::new(ndc_x, ndc_y, 0.5));
            let d = p1 - p0;
            // Möller–Trumbore.
            let e1 = b - a;
            let e2 = c - a;
            let h = d.cross(e2);
            let det = e1.dot(h);
            if det.abs() < 1e-12 {
                continue;
            }
            let s = p0 - a;
            let u = s.dot(h) / det;
            let q = s.cross(e1);
            let v = d.dot(q) / det;
            let t = e2.dot(q) / det;
            if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t >= 0.0 {
                let hit = p0 + d * t;
                let depth = -view.transform_point3(hit).z;
                out[(y * size.width() + x) as usize] = depth >= near;
            }
        }
    }
    out
}

/// Mismatches between raster and reference that are not within one pixel of a reference boundary.
fn unexplained(size: FrameSize, raster: &VisibilityBuffer, reference: &[bool]) -> usize {
    let (w, h) = (size.width() as i32, size.height() as i32);
    let mut bad = 0;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let covered = raster.id[i] != VisibilityBuffer::NONE;
            if covered == reference[i] {
                continue;
            }
            let near_boundary = (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0
                        && ny >= 0
                        && nx < w
                        && ny < h
                        && reference[(ny * w + nx) as usize] != reference[i]
                })
            });
            if !near_boundary {
                bad += 1;
            }
        }
    }
    bad
}

/// A camera at the origin looking down −z with its near plane at 1, for clipping tests.
fn near_plane_camera(size: FrameSize) -> Camera {
    Camera::look_at(
        Vec3::ZERO,
        Vec3::NEG_Z,
        Vec3::Y,
        Projection::Perspective {
            fov_y: 60f32.to_radians(),
            near: 1.0,
            far: 50.0,
        },
        size,
    )
}

#[test]
fn triangle_crossing_the_near_plane_renders_exactly_its_visible_part() {
    let size = FrameSize::new(160, 120).unwrap();
    let camera = near_plane_camera(size);
    // A long triangle from behind the camera to far in front, below the eye.
    let tri = [
        Vec3::new(-3.0, -1.0, 4.0),
        Vec3::new(3.0, -1.0, 4.0),
        Vec3::new(0.5, -0.2, -20.0),
    ];
    let scene = scene_of(&Mesh {
        positions: tri.to_vec(),
        indices: vec![[0, 1, 2]],
    });
    let mut screen = prism::ScreenTriangles::default();
    let stats = geometry::transform_into(&scene, &camera, &mut screen);
    assert_eq!(stats.clipped, 1, "the triangle must be clipped");
    assert!(!screen.is_empty());
    let vis = zbuffer::render(&screen, &all_rows(screen.len()));
    let reference = reference_coverage(&camera, tri);
    let expected = reference.iter().filter(|&&c| c).count();
    assert!(
        expected > 1000,
        "the visible part should be large, got {expected}"
    );
    assert_eq!(unexplained(size, &vis, &reference), 0);
    // The clipped pieces share edges: no pixel is drawn twice.
    let mut hits = vec![0u32; size.pixels()];
    for row in 0..screen.len() {
        let s = prism::TriangleSetup::new(&screen, row).unwrap();
        for y in s.bbox.y0..s.bbox.y1 {
            for x in s.bbox.x0..s.bbox.x1 {
                if s.covers(x, y) {
                    hits[(y as u32 * size.width() + x as u32) as usize] += 1;
                }
            }
        }
    }
    assert!(
        hits.iter().all(|&h| h <= 1),
        "a pixel was covered by two clipped pieces"
    );
}

#[test]
fn huge_triangles_are_clipped_without_overflow() {
    let size = FrameSize::new(64, 48).unwrap();
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective {
            fov_y: 50f32.to_radians(),
            near: 0.1,
            far: 1e7,
        },
        size,
    );
    // One covers the whole view with coordinates far beyond the fixed-point range; one lies far
    // off screen; one has a vertex behind the eye at a huge distance.
    let big = 1.0e6;
    let tris = [
        [
            Vec3::new(-big, -big, 0.0),
            Vec3::new(big, -big, 0.0),
            Vec3::new(0.0, big, 0.0),
        ],
        [
            Vec3::new(big, big, 0.0),
            Vec3::new(big * 2.0, big, 0.0),
            Vec3::new(big, big * 2.0, 0.0),
        ],
        [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, big),
        ],
    ];
    for tri in tris {
        let scene = scene_of(&Mesh {
            positions: tri.to_vec(),
            indices: vec![[0, 1, 2]],
        });
        let screen = geometry::transform(&scene, &camera);
        for xy in &screen.xy {
            for p in xy {
                assert!(
                    p.x.abs() < 1 << 26 && p.y.abs() < 1 << 26,
                    "snapped coordinate {p} escaped the guard band"
                );
            }
        }
        let vis = zbuffer::render(&screen, &all_rows(screen.len()));
        let reference = reference_coverage(&camera, tri);
        assert_eq!(unexplained(size, &vis, &reference), 0, "triangle {tri:?}");
    }
    // The first one covers every pixel.
    let scene = scene_of(&Mesh {
        positions: tris[0].to_vec(),
        indices: vec![[0, 1, 2]],
    });
    let screen = geometry::transform(&scene, &camera);
    assert_eq!(
        zbuffer::render(&screen, &all_rows(screen.len())).covered(),
        size.pixels()
    );
}

/// A triangle covering the whole view covers every pixel, up to spans of 10¹⁵. Clipped in
/// `f32`, an edge 10⁸ viewports long crossed a guard-band plane some ten viewports from where
/// it should: from 2·10⁸ on, the piece covered half of the frame (1 536 of 3 072 pixels). In
/// `f64` the same happens only from about 10¹⁶.
#[test]
fn covering_triangles_of_any_size_cover_every_pixel() {
    let size = FrameSize::new(64, 48).unwrap();
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 3.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective {
            fov_y: 50f32.to_radians(),
            near: 0.1,
            far: 100.0,
        },
        size,
    );
    for big in [1e3f32, 1e8, 2e8, 5e8, 1e10, 1e12, 1e15] {
        for z in [-1.0, 0.0, 2.0] {
            let tri = [
                Vec3::new(-big, -big, z),
                Vec3::new(big, -big, z),
                Vec3::new(0.0, big, z),
            ];
            let scene = scene_of(&Mesh {
                positions: tri.to_vec(),
                indices: vec![[0, 1, 2]],
            });
            let screen = geometry::transform(&scene, &camera);
            let vis = zbuffer::render(&screen, &all_rows(screen.len()));
            assert_eq!(vis.covered(), size.pixels(), "span {big:e} at z = {z}");
            let depth = |i: usize| vis.depth[i];
            // A plane facing the camera: one depth across the frame, to the rounding.
            let (lo, hi) = (0..size.pixels()).fold((f32::MAX, f32::MIN), |(lo, hi), i| {
                (lo.min(depth(i)), hi.max(depth(i)))
            });
            assert!(hi - lo < 1e-4, "span {big:e} at z = {z}: depths {lo}..{hi}");
        }
    }
}

#[test]
fn triangles_behind_the_camera_vanish() {
    let size = FrameSize::new(32, 32).unwrap();
    let camera = Camera::look_at(
        Vec3::ZERO,
        Vec3::NEG_Z,
        Vec3::Y,
        Projection::perspective_default(),
        size,
    );
    let scene = scene_of(&quad(
        Vec3::new(-1.0, -1.0, 3.0),
        Vec3::X * 2.0,
        Vec3::Y * 2.0,
    ));
    let mut screen = prism::ScreenTriangles::default();
    let stats = geometry::transform_into(&scene, &camera, &mut screen);
    assert_eq!(screen.len(), 0);
    assert_eq!(stats.outside, 2);
}

#[test]
fn a_closed_mesh_covers_its_silhouette_once_per_layer() {
    // Front faces of a closed convex mesh cover each pixel of its silhouette exactly once, and so
    // do the back faces: the fill rule through the whole geometry stage.
    let size = FrameSize::new(96, 72).unwrap();
    let mesh = prism::procedural::uv_sphere(Vec3::ZERO, 1.0, 12, 24);
    let scene = scene_of(&mesh);
    for projection in [
        Projection::perspective_default(),
        Projection::parallel_default(),
    ] {
        let camera = Camera::fit(&scene.bounds().unwrap(), projection, size);
        let screen = geometry::transform(&scene, &camera);
        let mut front = vec![0u32; size.pixels()];
        let mut back = vec![0u32; size.pixels()];
        for row in 0..screen.len() {
            let s = prism::TriangleSetup::new(&screen, row).unwrap();
            let layer = if s.ccw { &mut front } else { &mut back };
            for y in s.bbox.y0..s.bbox.y1 {
                for x in s.bbox.x0..s.bbox.x1 {
                    if s.covers(x, y) {
                        layer[(y as u32 * size.width() + x as u32) as usize] += 1;
                    }
                }
            }
        }
        assert!(front.iter().all(|&h| h <= 1) && back.iter().all(|&h| h <= 1));
        assert_eq!(
            front, back,
            "front and back layers must cover the same silhouette"
        );
        assert!(front.iter().filter(|&&h| h == 1).count() > 500);
    }
}

/// Rows stay in scene order when triangles inside the frustum (appended in batches) alternate
/// with clipped ones (appended at once): 300 triangles, every fifth one crossing the near plane.
#[test]
fn rows_keep_scene_order_with_clipped_triangles_between() {
    let size = FrameSize::new(160, 120).unwrap();
    let camera = near_plane_camera(size);
    let mut mesh = Mesh {
        positions: Vec::new(),
        indices: Vec::new(),
    };
    for k in 0..300u32 {
        let x = (k % 20) as f32 * 0.3 - 3.0;
        let far = if k % 5 == 0 { 4.0 } else { -8.0 };
        mesh.positions.extend([
            Vec3::new(x, -1.0, -6.0),
            Vec3::new(x + 0.25, -1.0, -6.0),
            Vec3::new(x + 0.1, -0.5, far),
        ]);
        mesh.indices.push([3 * k, 3 * k + 1, 3 * k + 2]);
    }
    let scene = scene_of(&mesh);
    let mut screen = prism::ScreenTriangles::default();
    let stats = geometry::transform_into(&scene, &camera, &mut screen);
    assert_eq!(
        stats.clipped, 60,
        "every fifth triangle crosses the near plane"
    );
    assert!(
        screen.len() > 300,
        "the clipped ones give two rows each: {}",
        screen.len()
    );
    let sources: Vec<u32> = screen.source.iter().map(|s| s.0).collect();
    assert!(
        sources.windows(2).all(|w| w[0] <= w[1]),
        "rows out of scene order"
    );
    // The weights: the identity's for the unclipped rows, written up to the last clipped row
    // only (the rows after it read as the identity).
    let last_clipped = sources.iter().rposition(|s| s % 5 == 0).unwrap();
    assert_eq!(screen.bary.len(), last_clipped + 1);
    assert!(
        last_clipped + 1 < screen.len(),
        "unclipped rows end the table"
    );
    for (row, s) in sources.iter().enumerate() {
        let w = screen.barycentrics(row);
        if s % 5 == 0 {
            assert_ne!(w, geometry::IDENTITY_WEIGHTS, "clipped row {row}");
        } else {
            assert_eq!(w, geometry::IDENTITY_WEIGHTS, "unclipped row {row}");
        }
    }
    // A frame with nothing to clip writes no weights.
    let mut inside = Mesh {
        positions: Vec::new(),
        indices: Vec::new(),
    };
    for (_, p) in mesh
        .positions
        .chunks(3)
        .enumerate()
        .filter(|(k, _)| k % 5 != 0)
    {
        inside.positions.extend_from_slice(p);
    }
    inside.indices = (0..inside.positions.len() as u32 / 3)
        .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    let scene = scene_of(&inside);
    let stats = geometry::transform_into(&scene, &camera, &mut screen);
    assert_eq!((stats.clipped, stats.output), (0, 240));
    assert!(screen.bary.is_empty());
}
