//! The built-in scene, built in code: several closed objects that interpenetrate, a ground plane,
//! two point lights and a Warn spotlight whose flaps cut a rectangle of light on the ground.
//!
//! Every pass has work to do in it: the closed objects have back faces to cull, the sphere and
//! the box, and the torus and the column that pierces it, interpenetrate (intersection lines for the
//! depth sort to split along), the objects overlap in depth (Warnock must subdivide), and the spot
//! shows Warn's cone and flaps.

use glam::{Mat4, Quat, Vec3};
use prism_core::procedural::{cuboid, quad, torus, uv_sphere};
use prism_core::{
    Attenuation, Camera, Cone, FlapFrame, Flaps, FrameSize, Projection, Scene, SceneBuilder,
};

/// Builds the built-in scene (world units: metres; the ground is y = 0).
#[must_use]
pub fn scene() -> Scene {
    let mut b = SceneBuilder::new();
    let ground = b.material(Vec3::splat(0.55), Vec3::splat(0.55), Vec3::splat(0.05), 8.0);
    let red = b.material(
        Vec3::new(0.7, 0.12, 0.1),
        Vec3::new(0.7, 0.12, 0.1),
        Vec3::splat(0.6),
        64.0,
    );
    let blue = b.material(
        Vec3::new(0.12, 0.25, 0.75),
        Vec3::new(0.12, 0.25, 0.75),
        Vec3::splat(0.3),
        24.0,
    );
    let gold = b.material(
        Vec3::new(0.8, 0.6, 0.15),
        Vec3::new(0.8, 0.6, 0.15),
        Vec3::splat(0.8),
        96.0,
    );
    let green = b.material(
        Vec3::new(0.15, 0.6, 0.25),
        Vec3::new(0.15, 0.6, 0.25),
        Vec3::splat(0.2),
        16.0,
    );

    // The ground: a large quad facing +Y, made of a grid of quads so shading has vertices to
    // interpolate between.
    let n = 8;
    let size = 12.0;
    let cell = size / n as f32;
    for i in 0..n {
        for j in 0..n {
            let o = Vec3::new(
                -size / 2.0 + j as f32 * cell,
                0.0,
                -size / 2.0 + i as f32 * cell,
            );
            b.add_mesh(&quad(o, Vec3::Z * cell, Vec3::X * cell), ground, false);
        }
    }
    // A red sphere sunk into a blue box: their surfaces intersect in a closed curve.
    b.add_mesh(
        &uv_sphere(Vec3::new(-1.1, 1.0, 0.3), 1.0, 24, 48),
        red,
        false,
    );
    b.add_mesh_transformed(
        &cuboid(Vec3::splat(-0.75), Vec3::splat(0.75)),
        Mat4::from_rotation_translation(Quat::from_rotation_y(0.5), Vec3::new(-0.1, 0.75, 0.9)),
        blue,
        false,
    );
    // A gold torus tilted towards the viewer, pierced by a green column that cuts its tube.
    b.add_mesh_transformed(
        &torus(Vec3::ZERO, 0.9, 0.28, 48, 24),
        Mat4::from_rotation_translation(Quat::from_rotation_x(0.6), Vec3::new(1.7, 1.4, -0.6)),
        gold,
        false,
    );
    b.add_mesh_transformed(
        &cuboid(Vec3::new(-0.22, 0.0, -0.22), Vec3::new(0.22, 2.8, 0.22)),
        Mat4::from_rotation_translation(Quat::from_rotation_z(-0.12), Vec3::new(2.05, 0.0, -0.7)),
        green,
        false,
    );

    let lights = b.lights();
    lights.ambient = Vec3::splat(0.08);
    lights.push_point(
        Vec3::new(-4.0, 5.0, 4.0),
        Vec3::new(14.0, 13.0, 12.0),
        Attenuation::InverseSquare,
    );
    lights.push_point(
        Vec3::new(4.0, 3.0, 5.0),
        Vec3::new(3.0, 4.0, 6.0),
        Attenuation::InverseSquare,
    );
    // Warn's studio light above the front right of the stage, aimed down at the ground; its flaps
    // (in the light's own frame) cut a sharp rectangle out of the cone of light.
    let spot_pos = Vec3::new(2.5, 5.0, 2.5);
    let spot_target = Vec3::new(2.2, 0.0, 2.0);
    lights.push_spot(
        spot_pos,
        spot_target - spot_pos,
        Vec3::splat(16.0),
        Attenuation::InverseSquare,
        4.0,
        Some(Cone {
            inner: 0.40,
            outer: 0.45,
        }),
        Some(Flaps {
            frame: FlapFrame::Light,
            min: Vec3::new(-0.8, -0.5, 0.0),
            max: Vec3::new(0.8, 0.5, 100.0),
            enabled: [true, true, false],
        }),
    );
    b.camera(camera(FrameSize::default()));
    b.build().expect("the built-in scene is valid")
}

/// The built-in scene's camera for a frame size.
#[must_use]
pub fn camera(size: FrameSize) -> Camera {
    Camera::look_at(
        Vec3::new(2.5, 4.2, 8.5),
        Vec3::new(0.3, 0.8, 0.0),
        Vec3::Y,
        Projection::Perspective {
            fov_y: 45f32.to_radians(),
            near: 1.0,
            far: 30.0,
        },
        size,
    )
}
