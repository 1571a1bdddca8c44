//! Seeded scene builders and camera set-ups shared by the benches.
//!
//! Every scene is built from `prism_core::procedural` with fixed seeds, so a bench measures the
//! same triangles on every run. `PRISM_BENCH_FULL=1` adds the huge cases (1M triangles, 4K).

#![allow(dead_code)]

pub mod peer;

use std::path::PathBuf;

use glam::Vec3;
use prism::{Aabb, Camera, FrameSize, Projection, Scene, ScreenTriangles, geometry, procedural};

/// True when the huge cases are asked for (`PRISM_BENCH_FULL=1`).
pub fn full() -> bool {
    std::env::var("PRISM_BENCH_FULL").is_ok_and(|v| v == "1")
}

/// Frame sizes: 640×480 and 1920×1080, plus 3840×2160 in the full matrix.
pub fn resolutions() -> Vec<(u32, u32)> {
    let mut r = vec![(640, 480), (1920, 1080)];
    if full() {
        r.push((3840, 2160));
    }
    r
}

/// A named scene.
pub struct Case {
    /// Shown in the bench id.
    pub name: String,
    /// The scene.
    pub scene: Scene,
}

fn build(mesh: &procedural::Mesh) -> Scene {
    procedural::lit_mesh_scene(mesh)
}

/// A UV sphere of about `triangles` triangles (one layer of depth).
pub fn sphere(triangles: usize) -> Case {
    let stacks = ((triangles as f64 / 4.0).sqrt() as u32).max(2) + 1;
    let mesh = procedural::uv_sphere(Vec3::ZERO, 1.0, stacks, 2 * (stacks - 1));
    Case {
        name: format!("sphere-{}", short(mesh.triangle_count())),
        scene: build(&mesh),
    }
}

/// A wavy terrain of about `triangles` triangles (seen from above at an angle).
pub fn field(triangles: usize) -> Case {
    let n = ((triangles as f64 / 2.0).sqrt() as u32).max(1);
    let mesh = procedural::wavy_field(n, 4.0, 0.25);
    Case {
        name: format!("field-{}", short(mesh.triangle_count())),
        scene: build(&mesh),
    }
}

/// `count` overlapping spheres of 512 triangles each in a cube (depth complexity grows with it).
pub fn cloud(count: u32) -> Case {
    let mesh = procedural::sphere_cloud(count, 4.0, 0.7, 9, 32, 0x5eed);
    Case {
        name: format!("cloud{count}-{}", short(mesh.triangle_count())),
        scene: build(&mesh),
    }
}

/// The procedural matrix: 1k to 100k (1M in the full matrix) plus depth-complex clouds.
pub fn procedural_cases() -> Vec<Case> {
    let mut v = vec![sphere(1_000), sphere(10_000), field(100_000), cloud(64)];
    if full() {
        v.push(sphere(100_000));
        v.push(field(1_000_000));
        v.push(cloud(512));
    }
    v
}

/// "1k", "98k", "1.0M".
pub fn short(n: usize) -> String {
    if n >= 1_000_000 {
        format!("{:.1}M", n as f64 / 1e6)
    } else if n >= 1000 {
        format!("{}k", n / 1000)
    } else {
        n.to_string()
    }
}

/// The shared glTF models folder, if present.
pub fn shared_models() -> Option<PathBuf> {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared").join("models"))
        .find(|m| m.is_dir())
}

/// The real models of ../shared/models with enough triangles to time (name, file), smallest
/// first.
pub const REAL_MODELS: [(&str, &str); 7] = [
    ("Duck", "Duck/glTF-Binary/Duck.glb"),
    (
        "LightsPunctualLamp",
        "LightsPunctualLamp/glTF/LightsPunctualLamp.gltf",
    ),
    ("UtahTeapot", "UtahTeapot/teapot.obj"),
    (
        "DamagedHelmet",
        "DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
    ),
    ("BrainStem", "BrainStem/glTF-Binary/BrainStem.glb"),
    ("StanfordBunny", "StanfordBunny/stanford-bunny.obj"),
    ("FlightHelmet", "FlightHelmet/glTF/FlightHelmet.gltf"),
];

/// One real model, or `None` (with a message) when ../shared is absent or it does not load.
pub fn real_model(name: &str, file: &str) -> Option<Case> {
    let Some(models) = shared_models() else {
        eprintln!("skipping {name}: ../shared not found");
        return None;
    };
    match prism::io::load(&models.join(file)) {
        Ok(loaded) => Some(Case {
            name: name.into(),
            scene: loaded.scene,
        }),
        Err(e) => {
            eprintln!("skipping {name}: {e}");
            None
        }
    }
}

/// Every model of [`REAL_MODELS`] that loads (none, with a message, without ../shared).
pub fn real_models() -> Vec<Case> {
    if shared_models().is_none() {
        eprintln!("skipping the real models: ../shared not found");
        return Vec::new();
    }
    REAL_MODELS
        .iter()
        .filter_map(|&(name, file)| real_model(name, file))
        .collect()
}

/// FlightHelmet, or `None` (with a message) when ../shared is absent or it does not load.
pub fn flight_helmet() -> Option<Case> {
    let &(name, file) = REAL_MODELS.last().expect("FlightHelmet is listed");
    real_model(name, file)
}

/// The camera every bench uses: the scene fitted in a perspective view.
pub fn camera(scene: &Scene, (w, h): (u32, u32)) -> Camera {
    let size = FrameSize::new(w, h).expect("bench sizes are valid");
    let bounds = scene.bounds().expect("bench scenes are not empty");
    Camera::fit(&bounds, Projection::perspective_default(), size)
}

/// The direction `prism render` fits its camera from, looking at the model: the speed
/// targets' view.
pub const TARGET_VIEW: Vec3 = Vec3::new(0.45, 0.35, 1.0);

/// The speed targets' camera: `bounds` fitted in the default perspective view from
/// [`TARGET_VIEW`], as `prism render` frames a model.
pub fn target_camera(bounds: &Aabb, size: FrameSize) -> Camera {
    Camera::fit_from(bounds, TARGET_VIEW, Projection::perspective_default(), size)
}

/// Sorts the non-empty `v` and returns its median (the mean of the middle two for an even
/// count) and its quartiles (the values a quarter of the way in from each end).
pub fn median_and_quartiles(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    };
    (median, v[n / 4], v[n - 1 - n / 4])
}

/// The screen table and the front-facing selection (counter-clockwise on screen), as the
/// pipeline would hand them to hidden-surface removal.
pub fn screen(scene: &Scene, camera: &Camera) -> (ScreenTriangles, Vec<u32>) {
    let tris = geometry::transform(scene, camera);
    let selection = (0..tris.len() as u32)
        .filter(|&r| {
            let src = tris.source[r as usize].index();
            scene.triangles.double_sided[src] || tris.signed_area2(r as usize) < 0
        })
        .collect();
    (tris, selection)
}

/// The light of the speed targets (`prism render --light dir:-0.3,-1,-0.5`): a white
/// directional light travelling along this.
pub const TARGET_LIGHT: Vec3 = Vec3::new(-0.3, -1.0, -0.5);

/// Replaces the lights of `scene` by one white directional light along [`TARGET_LIGHT`], as
/// `prism render --light` does ([`prism::lighting::light_along`]): the lighting of the speed
/// targets, and one light that a peer renderer can match. A model that brings no lights
/// (FlightHelmet brings none) would otherwise be shaded black, with no light to sum.
pub fn one_directional_light(scene: &mut Scene) {
    prism::lighting::light_along(scene, TARGET_LIGHT);
}

/// The frame the frame benches time: per-pixel (Phong) shading with Blinn-Phong lighting, the
/// other options at their defaults (z-buffer, back faces culled, sRGB output).
pub fn blinn_phong_frame() -> prism::pipeline::FrameConfig {
    use prism::shade::{Lighting, ShadeConfig, Shading};
    prism::pipeline::FrameConfig {
        shade: ShadeConfig {
            shading: Shading::Phong,
            lighting: Lighting::Blinn,
            ..ShadeConfig::default()
        },
        ..prism::pipeline::FrameConfig::new()
    }
}

/// A rayon pool of `threads` threads.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}
