//! Built scenes on which every hidden-surface algorithm is checked against the z-buffer: the hard
//! cases of the visibility contract (interpenetration, cyclic overlap, coplanar overlap, clipping,
//! slivers, full-screen triangles, depth complexity) with cameras and frame sizes to view them by.

use glam::Vec3;
use prism_core::procedural::{self, Mesh};
use prism_core::{Camera, FrameSize, Projection, Scene, SceneBuilder};

/// A named scene and the cameras it is viewed with.
#[derive(Clone, Debug)]
pub struct Case {
    /// A short name for messages.
    pub name: &'static str,
    /// The scene (every triangle double sided, so all of them reach the raster).
    pub scene: Scene,
    /// Cameras (perspective and parallel, several frame sizes).
    pub cameras: Vec<Camera>,
}

fn scene(meshes: &[Mesh]) -> Scene {
    let mut b = SceneBuilder::new();
    for (k, m) in meshes.iter().enumerate() {
        let t = k as f32 * 0.37;
        let mat = b.material_diffuse(Vec3::new(
            0.3 + 0.5 * t.sin().abs(),
            0.5,
            0.8 - 0.3 * t.cos().abs(),
        ));
        b.add_mesh(m, mat, true);
    }
    b.build().expect("built cases are valid scenes")
}

fn tri(a: Vec3, b: Vec3, c: Vec3) -> Mesh {
    Mesh {
        positions: vec![a, b, c],
        indices: vec![[0, 1, 2]],
    }
}

fn size(w: u32, h: u32) -> FrameSize {
    FrameSize::new(w, h).expect("valid size")
}

/// Fitted perspective and parallel cameras at the given sizes.
#[must_use]
pub fn fitted_cameras(scene: &Scene, sizes: &[(u32, u32)]) -> Vec<Camera> {
    let Some(bounds) = scene.bounds() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for &(w, h) in sizes {
        out.push(Camera::fit(
            &bounds,
            Projection::perspective_default(),
            size(w, h),
        ));
        out.push(Camera::fit(
            &bounds,
            Projection::parallel_default(),
            size(w, h),
        ));
    }
    out
}

/// The standard sizes: odd, non-power-of-two and one pixel.
pub const SIZES: [(u32, u32); 4] = [(64, 48), (3, 7), (1, 1), (97, 61)];

/// The built cases. `large` adds 640×480 views and bigger sphere clouds.
#[must_use]
pub fn all(large: bool) -> Vec<Case> {
    let mut sizes = SIZES.to_vec();
    if large {
        sizes.push((640, 480));
    }
    let mut cases = Vec::new();
    let mut push = |name: &'static str, scene: Scene, extra: Vec<Camera>| {
        let mut cameras = fitted_cameras(&scene, &sizes);
        cameras.extend(extra);
        cases.push(Case {
            name,
            scene,
            cameras,
        });
    };

    // Two triangles that pierce each other along a line.
    push(
        "interpenetrating",
        scene(&[
            tri(
                Vec3::new(-1.0, -1.0, -0.5),
                Vec3::new(1.0, -1.0, 0.5),
                Vec3::new(0.0, 1.0, 0.0),
            ),
            tri(
                Vec3::new(-1.0, 0.8, 0.6),
                Vec3::new(1.0, 0.8, -0.6),
                Vec3::new(0.0, -0.9, 0.0),
            ),
        ]),
        Vec::new(),
    );

    // Three long triangles, each over the next and under the previous: no depth order exists.
    let mut cyc = Vec::new();
    for k in 0..3 {
        let a = std::f32::consts::TAU * k as f32 / 3.0;
        let (d, n) = (
            Vec3::new(a.cos(), a.sin(), 0.0),
            Vec3::new(-a.sin(), a.cos(), 0.0),
        );
        let z = |s: f32| 0.2 * s;
        cyc.push(tri(
            d * -1.2 + n * 0.25 + Vec3::Z * z(1.0),
            d * -1.2 - n * 0.25 + Vec3::Z * z(1.0),
            d * 1.2 + Vec3::Z * z(-1.0),
        ));
    }
    push("cyclic", scene(&cyc), Vec::new());

    // Two overlapping triangles in one plane: equal depths, the lower row wins.
    push(
        "coplanar",
        scene(&[
            tri(
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ),
            tri(
                Vec3::new(-0.5, -0.8, 0.0),
                Vec3::new(1.2, 0.2, 0.0),
                Vec3::new(-0.8, 0.9, 0.0),
            ),
            tri(
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ),
        ]),
        Vec::new(),
    );

    // Boxes inside boxes.
    push(
        "nested_boxes",
        scene(&[
            procedural::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0)),
            procedural::cuboid(Vec3::splat(-0.6), Vec3::splat(0.6)),
            procedural::cuboid(Vec3::new(-0.2, -0.3, -0.25), Vec3::new(0.3, 0.2, 0.25)),
        ]),
        Vec::new(),
    );

    // A big triangle through the eye's plane (clipped at near) in front of a small one.
    let near_scene = scene(&[
        tri(
            Vec3::new(-3.0, -1.0, 2.0),
            Vec3::new(3.0, -1.0, 2.0),
            Vec3::new(0.0, 0.5, -6.0),
        ),
        tri(
            Vec3::new(-0.5, -0.5, -3.0),
            Vec3::new(0.5, -0.5, -3.0),
            Vec3::new(0.0, 0.6, -3.0),
        ),
    ]);
    let persp = Projection::Perspective {
        fov_y: 1.0,
        near: 0.5,
        far: 20.0,
    };
    let near_cams = vec![
        Camera::look_at(
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -3.0),
            Vec3::Y,
            persp,
            size(64, 48),
        ),
        Camera::look_at(
            Vec3::new(0.2, 0.1, 1.0),
            Vec3::new(0.0, -0.2, -3.0),
            Vec3::Y,
            persp,
            size(97, 61),
        ),
    ];
    push("near_clipped", near_scene, near_cams);

    // Slivers: long and thin, over a plain triangle.
    push(
        "sliver",
        scene(&[
            tri(
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ),
            tri(
                Vec3::new(-1.5, -0.2, 0.1),
                Vec3::new(1.5, 0.21, 0.1),
                Vec3::new(1.5, 0.205, -0.2),
            ),
            tri(
                Vec3::new(-1.2, 0.9, 0.3),
                Vec3::new(1.2, -0.9, -0.4),
                Vec3::new(1.2, -0.899, 0.35),
            ),
        ]),
        Vec::new(),
    );

    // One triangle covering the whole screen, with something in front and something behind.
    let full_scene = scene(&[
        tri(
            Vec3::new(-50.0, -50.0, -2.0),
            Vec3::new(50.0, -50.0, -2.0),
            Vec3::new(0.0, 60.0, -2.0),
        ),
        tri(
            Vec3::new(-0.4, -0.4, -1.0),
            Vec3::new(0.4, -0.4, -1.0),
            Vec3::new(0.0, 0.4, -1.0),
        ),
        tri(
            Vec3::new(-0.9, -0.4, -3.0),
            Vec3::new(0.4, -0.9, -3.0),
            Vec3::new(0.0, 0.9, -3.0),
        ),
    ]);
    let mut full_cams = Vec::new();
    for &(w, h) in &sizes {
        full_cams.push(Camera::look_at(
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -2.0),
            Vec3::Y,
            persp,
            size(w, h),
        ));
        let par = Projection::Parallel {
            height: 3.0,
            near: 0.5,
            far: 10.0,
        };
        full_cams.push(Camera::look_at(
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -2.0),
            Vec3::Y,
            par,
            size(w, h),
        ));
    }
    cases.push(Case {
        name: "full_screen",
        scene: full_scene,
        cameras: full_cams,
    });

    let mut push = |name: &'static str, scene: Scene| {
        let cameras = fitted_cameras(&scene, &sizes);
        cases.push(Case {
            name,
            scene,
            cameras,
        });
    };
    push(
        "sphere_cloud_small",
        scene(&[procedural::sphere_cloud(4, 2.0, 0.6, 6, 8, 1)]),
    );
    push(
        "sphere_cloud_medium",
        scene(&[procedural::sphere_cloud(40, 3.0, 0.5, 8, 12, 2)]),
    );
    if large {
        push(
            "sphere_cloud_large",
            scene(&[procedural::sphere_cloud(300, 4.0, 0.4, 10, 16, 3)]),
        );
    }
    cases
}
