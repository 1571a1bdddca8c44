//! The z-buffer: analytic intersections, ties and determinism.

use glam::Vec3;
use prism::hsr::zbuffer;
use prism::procedural::quad;
use prism::{Camera, FrameSize, Projection, SceneBuilder, VisibilityBuffer, geometry};

#[test]
fn interpenetrating_quads_meet_on_the_analytic_line() {
    // Under a parallel camera looking down −Z, quad A is the plane z = 0 and quad B the plane
    // z = 0.5·x (tilted about the y axis): B is in front (larger z, nearer the eye) where x > 0.
    let size = FrameSize::new(128, 96).unwrap();
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    b.add_mesh(
        &quad(Vec3::new(-2.0, -1.5, 0.0), Vec3::X * 4.0, Vec3::Y * 3.0),
        m,
        false,
    );
    b.add_mesh(
        &quad(
            Vec3::new(-2.0, -1.5, -1.0),
            Vec3::new(4.0, 0.0, 2.0),
            Vec3::Y * 3.0,
        ),
        m,
        false,
    );
    let scene = b.build().unwrap();
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Parallel {
            height: 3.0,
            near: 1.0,
            far: 20.0,
        },
        size,
    );
    let screen = geometry::transform(&scene, &camera);
    let rows: Vec<u32> = (0..screen.len() as u32).collect();
    let vis = zbuffer::render(&screen, &rows);
    // World x = 0 is the screen's middle column boundary (x_pixel = 64).
    let world_per_pixel = 4.0 / 128.0;
    let mut checked = 0;
    for y in 0..96u32 {
        for x in 0..128u32 {
            let id = vis.id[(y * 128 + x) as usize];
            assert_ne!(id, VisibilityBuffer::NONE);
            let source = screen.source[id as usize].get();
            let wx = (x as f32 + 0.5 - 64.0) * world_per_pixel;
            if wx.abs() <= world_per_pixel {
                continue; // within one pixel of the intersection line
            }
            let expect_b = wx > 0.0;
            assert_eq!(source >= 2, expect_b, "pixel ({x},{y})");
            checked += 1;
        }
    }
    assert!(checked > 11_000);
}

#[test]
fn equal_depth_goes_to_the_lower_row_in_any_order() {
    let size = FrameSize::new(40, 30).unwrap();
    let mut b = SceneBuilder::new();
    let m = b.material_diffuse(Vec3::ONE);
    // Two coplanar overlapping quads.
    b.add_mesh(
        &quad(Vec3::new(-1.0, -1.0, 0.0), Vec3::X * 2.0, Vec3::Y * 2.0),
        m,
        false,
    );
    b.add_mesh(
        &quad(Vec3::new(-0.5, -0.5, 0.0), Vec3::X * 2.0, Vec3::Y * 2.0),
        m,
        false,
    );
    let scene = b.build().unwrap();
    let camera = Camera::fit(
        &scene.bounds().unwrap(),
        Projection::parallel_default(),
        size,
    );
    let screen = geometry::transform(&scene, &camera);
    let forward: Vec<u32> = (0..screen.len() as u32).collect();
    let backward: Vec<u32> = forward.iter().rev().copied().collect();
    let a = zbuffer::render(&screen, &forward);
    let b = zbuffer::render(&screen, &backward);
    assert_eq!(a, b, "submission order must not matter");
    // Where both cover a pixel at equal depth, the lower row wins.
    for (i, &id) in a.id.iter().enumerate() {
        let x = (i % 40) as i32;
        let y = (i / 40) as i32;
        for row in 0..screen.len() {
            let s = prism::TriangleSetup::new(&screen, row).unwrap();
            if s.covers(x, y) && s.depth_at(x, y) == a.depth[i] {
                assert!(id as usize <= row);
            }
        }
    }
}

#[test]
fn builtin_scene_renders_identically_twice() {
    let scene = prism::builtin::scene();
    let camera = prism::builtin::camera(FrameSize::new(200, 120).unwrap());
    let screen = geometry::transform(&scene, &camera);
    let rows: Vec<u32> = (0..screen.len() as u32).collect();
    let a = zbuffer::render(&screen, &rows);
    let b = zbuffer::render(&screen, &rows);
    assert_eq!(a, b);
    assert!(a.covered() > 200 * 120 / 2);
}
