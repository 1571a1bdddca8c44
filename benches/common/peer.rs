//! The `euc` crate as a peer: the same triangles, camera and one light as a Prism frame, drawn
//! by euc's rasterizer (back faces culled, a depth buffer) with a Blinn-Phong fragment shader
//! that clamps and packs its colour. Shared by the frame bench and `examples/peer.rs`.

use euc::buffer::Buffer2d;
use euc::rasterizer::{BackfaceCullingEnabled, Triangles};
use euc::{Interpolate, Pipeline};
use glam::{Mat4, Vec3};
use prism::{Camera, LightKind, Lights, Scene};

/// World position and normal, interpolated by euc.
#[derive(Clone, Copy)]
struct Varyings([f32; 6]);

impl Interpolate for Varyings {
    #[inline(always)]
    fn lerp2(a: Self, b: Self, x: f32, y: f32) -> Self {
        Varyings(std::array::from_fn(|i| a.0[i] * x + b.0[i] * y))
    }
    #[inline(always)]
    fn lerp3(a: Self, b: Self, c: Self, x: f32, y: f32, z: f32) -> Self {
        Varyings(std::array::from_fn(|i| {
            a.0[i] * x + b.0[i] * y + c.0[i] * z
        }))
    }
}

/// The one light of a bench scene, as euc's shader sums it.
#[derive(Clone, Copy)]
enum EucLight {
    /// A point light at this position (no attenuation, as the common scenes' one).
    Point(Vec3),
    /// A directional light: the unit direction towards it.
    Towards(Vec3),
}

impl EucLight {
    /// The scene's light.
    ///
    /// # Panics
    /// Unless the scene has exactly one light, a point or a directional one: a bench scene.
    fn of(lights: &Lights) -> Self {
        assert_eq!(lights.len(), 1, "euc's shader matches one light");
        match lights.kind[0] {
            LightKind::Point => EucLight::Point(lights.position[0]),
            LightKind::Directional => EucLight::Towards(-lights.direction[0]),
            LightKind::Spot => panic!("euc's shader has no spot light"),
        }
    }
}

/// Blinn-Phong with the scene's one light.
struct EucBlinn<'a> {
    view_projection: Mat4,
    positions: &'a [Vec3],
    normals: &'a [Vec3],
    eye: Vec3,
    light: EucLight,
}

impl Pipeline for EucBlinn<'_> {
    type Vertex = u32;
    type VsOut = Varyings;
    type Pixel = u32;

    #[inline(always)]
    fn vert(&self, v: &u32) -> ([f32; 4], Varyings) {
        let p = self.positions[*v as usize];
        let n = self.normals[*v as usize];
        let clip = self.view_projection * p.extend(1.0);
        (clip.to_array(), Varyings([p.x, p.y, p.z, n.x, n.y, n.z]))
    }

    #[inline(always)]
    fn frag(&self, v: &Varyings) -> u32 {
        let p = Vec3::new(v.0[0], v.0[1], v.0[2]);
        let n = Vec3::new(v.0[3], v.0[4], v.0[5]).normalize_or_zero();
        let l = match self.light {
            EucLight::Point(q) => (q - p).normalize_or_zero(),
            EucLight::Towards(l) => l,
        };
        let h = (l + (self.eye - p).normalize_or_zero()).normalize_or_zero();
        let c = Vec3::new(0.1, 0.1, 0.12)
            + Vec3::new(0.7, 0.5, 0.3) * n.dot(l).max(0.0)
            + Vec3::splat(0.5) * n.dot(h).max(0.0).powf(32.0);
        let c = (c.clamp(Vec3::ZERO, Vec3::ONE) * 255.0).as_uvec3();
        c.x << 16 | c.y << 8 | c.z
    }
}

/// A scene drawn by euc: its pipeline, index list and buffers.
pub struct EucFrame<'a> {
    pipeline: EucBlinn<'a>,
    indices: Vec<u32>,
    color: Buffer2d<u32>,
    depth: Buffer2d<f32>,
}

impl<'a> EucFrame<'a> {
    /// The scene's triangles seen by `camera`, lit by its one light.
    ///
    /// # Panics
    /// Unless the scene has exactly one light, a point or a directional one ([`EucLight::of`]).
    pub fn new(scene: &'a Scene, camera: &Camera) -> Self {
        let size = [camera.size.width() as usize, camera.size.height() as usize];
        EucFrame {
            pipeline: EucBlinn {
                view_projection: camera.view_projection(),
                positions: &scene.vertices.position,
                normals: &scene.vertices.normal,
                eye: camera.eye(),
                light: EucLight::of(&scene.lights),
            },
            indices: scene.triangles.vertices.iter().flatten().copied().collect(),
            color: Buffer2d::new(size, 0u32),
            depth: Buffer2d::new(size, 1.0f32),
        }
    }

    /// One frame: both buffers cleared, then every triangle drawn.
    pub fn draw(&mut self) {
        euc::Target::clear(&mut self.color, 0);
        euc::Target::clear(&mut self.depth, 1.0);
        self.pipeline
            .draw::<Triangles<_, BackfaceCullingEnabled>, _>(
                &self.indices,
                &mut self.color,
                Some(&mut self.depth),
            );
    }

    /// Pixels the last frame covered (a depth below the cleared 1.0).
    pub fn covered(&self) -> usize {
        self.depth.as_ref().iter().filter(|&&d| d < 1.0).count()
    }
}
