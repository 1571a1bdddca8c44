//! Builds a small scene and camera from arbitrary bytes and renders it with every
//! hidden-surface algorithm. A scene the builder refuses must be refused with an error; one it
//! accepts must render without a panic, and every algorithm must keep its visibility contract
//! against the z-buffer (DESIGN.md), which must in turn match its reference scan exactly (ray
//! casting only on scenes of small fixed-point positions: see the loop).
//!
//! The bytes choose vertex positions (small fixed-point values, so most scenes are in view, or
//! raw `f32` bits: NaN, infinities, huge and subnormal numbers), triangles (indices a little
//! past the vertices at times), double-sided faces, a frame of 1 × 1 to 64 × 48 pixels, and a
//! camera: fitted to the scene, or placed anywhere (inside it, or with triangles behind it)
//! with either projection and its own planes.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use prism::hsr::{agreement, zbuffer};
use prism::pipeline::{self, Frame, FrameConfig, HsrAlgorithm};
use prism::procedural::Mesh;
use prism::{Camera, FrameSize, Projection, SceneBuilder, VisibilityBuffer};

/// The bytes, read front to back; zeros once they run out.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let Some((&b, rest)) = self.0.split_first() else {
            return 0;
        };
        self.0 = rest;
        b
    }

    fn f32_raw(&mut self) -> f32 {
        f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// A value in `[-4, 4)` in steps of 1/32.
    fn small(&mut self) -> f32 {
        f32::from(self.u8() as i8) / 32.0
    }

    fn vec3(&mut self, raw: bool) -> Vec3 {
        if raw {
            Vec3::new(self.f32_raw(), self.f32_raw(), self.f32_raw())
        } else {
            Vec3::new(self.small(), self.small(), self.small())
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let mode = b.u8();
    let raw = mode & 7 == 0;
    let n = 3 + usize::from(b.u8() % 30);
    let positions: Vec<Vec3> = (0..n).map(|_| b.vec3(raw)).collect();
    let m = 1 + usize::from(b.u8() % 40);
    // Indices up to two past the last vertex.
    let limit = n as u8 + 2;
    let indices: Vec<[u32; 3]> = (0..m)
        .map(|_| [0; 3].map(|_: u32| u32::from(b.u8() % limit)))
        .collect();
    let mut builder = SceneBuilder::new();
    let material = builder.material_diffuse(Vec3::new(0.8, 0.6, 0.4));
    builder.add_mesh(&Mesh { positions, indices }, material, mode & 8 != 0);
    builder
        .lights()
        .push_directional(Vec3::new(-0.3, -1.0, -0.5), Vec3::ONE);
    let Ok(scene) = builder.build() else { return };
    let Some(bounds) = scene.bounds() else { return };
    let size = FrameSize::new(1 + u32::from(b.u8() % 64), 1 + u32::from(b.u8() % 48))
        .expect("a small frame");
    let parallel = mode & 16 != 0;
    let camera = if mode & 32 == 0 {
        let projection = if parallel {
            Projection::parallel_default()
        } else {
            Projection::perspective_default()
        };
        Camera::fit_from(&bounds, b.vec3(false), projection, size)
    } else {
        let (near, far) = (f32::from(b.u8()) / 64.0, f32::from(b.u8()) / 8.0);
        let projection = if parallel {
            Projection::Parallel {
                height: f32::from(b.u8()) / 16.0,
                near: near - 2.0,
                far,
            }
        } else {
            Projection::Perspective {
                fov_y: f32::from(b.u8()) / 64.0,
                near,
                far,
            }
        };
        let (eye, target) = (b.vec3(false), b.vec3(false));
        Camera::look_at(eye, target, Vec3::Y, projection, size)
    };
    if !camera.is_valid() {
        return;
    }
    let config = FrameConfig::with_hsr(HsrAlgorithm::ZBuffer);
    let mut reference = Frame::new(&camera);
    pipeline::prepare(&scene, &camera, &config, &mut reference);
    pipeline::visibility(&scene, &camera, &config, &mut reference);
    let rows = &reference.selection.rows;
    let mut scan = VisibilityBuffer::new(size);
    zbuffer::render_reference(&reference.screen, rows, &mut scan);
    assert!(
        scan.id == reference.vis.id,
        "the z-buffer differs from its reference scan"
    );
    for hsr in HsrAlgorithm::ALL {
        // Ray casting intersects the world-space triangles in `f64`; the others draw the
        // geometry stage's pieces, clipped in `f32` clip space. With raw `f32` positions (up to
        // 1e38, one triangle spanning 1e38 and 1e-38) the clipped pieces can lie pixels away
        // from the exact ones, so ray casting's contract is checked on the fixed-point scenes
        // only; the screen-space algorithms share the pieces and must agree on every scene.
        // (The z-buffer is the reference, drawn above.)
        if hsr == HsrAlgorithm::ZBuffer || (raw && hsr == HsrAlgorithm::Raycast) {
            continue;
        }
        let config = FrameConfig::with_hsr(hsr);
        let mut frame = Frame::new(&camera);
        pipeline::prepare(&scene, &camera, &config, &mut frame);
        pipeline::visibility(&scene, &camera, &config, &mut frame);
        let a = agreement::compare(&frame.screen, &reference.vis, &frame.vis);
        if let Err(why) = agreement::check_contract(hsr.contract(), &a) {
            panic!("{}: {why}", hsr.name());
        }
    }
    // The whole frame, shaded, with the z-buffer.
    let mut frame = Frame::new(&camera);
    pipeline::render(&scene, &camera, &FrameConfig::new(), &mut frame);
    assert_eq!(frame.rgb8.len(), 3 * size.pixels());
});
