//! Procedural meshes for the built-in scene, tests and benches (all seeded or exact, no files).

use glam::{Vec2, Vec3};

/// The most segments along each parameter of [`uv_sphere`], [`height_field`] and [`torus`]
/// (larger counts are clamped): 8192² cells are 2²⁷ triangles, as many as a loaded scene may
/// hold, and their vertex indices fit `u32`.
pub const MAX_SEGMENTS: u32 = 8192;

/// An indexed triangle mesh: positions and counter-clockwise (front-facing) index triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles as vertex index triples, counter-clockwise seen from outside.
    pub indices: Vec<[u32; 3]>,
}

impl Mesh {
    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Appends another mesh.
    ///
    /// # Panics
    /// If the two meshes' vertices together do not fit `u32` indices.
    pub fn append(&mut self, other: &Mesh) {
        let total = self.positions.len() + other.positions.len();
        assert!(
            u32::try_from(total).is_ok(),
            "more vertices than u32 indices can name"
        );
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.indices
            .extend(other.indices.iter().map(|t| t.map(|i| i + base)));
    }
}

/// A closed UV sphere with `stacks ≥ 2` latitude bands and `slices ≥ 3` longitude segments
/// (`2·slices·(stacks − 1)` triangles; both clamped to [`MAX_SEGMENTS`]).
#[must_use]
pub fn uv_sphere(center: Vec3, radius: f32, stacks: u32, slices: u32) -> Mesh {
    let stacks = stacks.clamp(2, MAX_SEGMENTS);
    let slices = slices.clamp(3, MAX_SEGMENTS);
    let mut positions = vec![center + Vec3::Y * radius];
    for i in 1..stacks {
        let theta = std::f32::consts::PI * i as f32 / stacks as f32;
        for j in 0..slices {
            let phi = std::f32::consts::TAU * j as f32 / slices as f32;
            let dir = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            positions.push(center + dir * radius);
        }
    }
    positions.push(center - Vec3::Y * radius);
    let bottom = positions.len() as u32 - 1;
    let ring = |i: u32, j: u32| 1 + (i - 1) * slices + (j % slices);
    let mut indices = Vec::new();
    for j in 0..slices {
        indices.push([0, ring(1, j), ring(1, j + 1)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i + 1, j),
                ring(i + 1, j + 1),
                ring(i, j + 1),
            );
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    for j in 0..slices {
        indices.push([ring(stacks - 1, j), bottom, ring(stacks - 1, j + 1)]);
    }
    Mesh { positions, indices }
}

/// A closed axis-aligned box (12 triangles, 24 vertices so each face has its own normals).
#[must_use]
pub fn cuboid(min: Vec3, max: Vec3) -> Mesh {
    let mut mesh = Mesh::default();
    // Each face: an origin corner and two edge vectors whose cross product points outwards.
    let d = max - min;
    let faces = [
        (Vec3::new(min.x, min.y, max.z), Vec3::X * d.x, Vec3::Y * d.y), // +Z
        (
            Vec3::new(max.x, min.y, min.z),
            Vec3::NEG_X * d.x,
            Vec3::Y * d.y,
        ), // −Z
        (
            Vec3::new(max.x, min.y, max.z),
            Vec3::NEG_Z * d.z,
            Vec3::Y * d.y,
        ), // +X
        (Vec3::new(min.x, min.y, min.z), Vec3::Z * d.z, Vec3::Y * d.y), // −X
        (
            Vec3::new(min.x, max.y, max.z),
            Vec3::X * d.x,
            Vec3::NEG_Z * d.z,
        ), // +Y
        (Vec3::new(min.x, min.y, min.z), Vec3::X * d.x, Vec3::Z * d.z), // −Y
    ];
    for (o, u, v) in faces {
        mesh.append(&quad(o, u, v));
    }
    mesh
}

/// A parallelogram `o, o+u, o+u+v, o+v` (2 triangles), front face towards `u × v`.
#[must_use]
pub fn quad(o: Vec3, u: Vec3, v: Vec3) -> Mesh {
    Mesh {
        positions: vec![o, o + u, o + u + v, o + v],
        indices: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// A grid of `n × n` cells over `[−size/2, size/2]²` in x–z at height `y = f(x, z)`, facing +Y
/// (`2·n²` triangles; `n` clamped to `1..=`[`MAX_SEGMENTS`]).
#[must_use]
pub fn height_field(n: u32, size: f32, f: impl Fn(f32, f32) -> f32) -> Mesh {
    let n = n.clamp(1, MAX_SEGMENTS);
    let mut positions = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for i in 0..=n {
        for j in 0..=n {
            let x = (j as f32 / n as f32 - 0.5) * size;
            let z = (i as f32 / n as f32 - 0.5) * size;
            positions.push(Vec3::new(x, f(x, z), z));
        }
    }
    let at = |i: u32, j: u32| i * (n + 1) + j;
    let mut indices = Vec::with_capacity((2 * n * n) as usize);
    for i in 0..n {
        for j in 0..n {
            // Rows run towards +z: (i, j) → (i+1, j) → (i+1, j+1) is counter-clockwise from +Y.
            indices.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            indices.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    Mesh { positions, indices }
}

/// A wavy height field (the benches' "terrain").
#[must_use]
pub fn wavy_field(n: u32, size: f32, amplitude: f32) -> Mesh {
    height_field(n, size, |x, z| {
        amplitude * ((x * 3.0).sin() * (z * 2.0).cos() + 0.5 * (x * 7.0 + z * 5.0).sin())
    })
}

/// A closed torus around the y axis (`2·rings·sides` triangles; both clamped to
/// `3..=`[`MAX_SEGMENTS`]).
#[must_use]
pub fn torus(center: Vec3, major: f32, minor: f32, rings: u32, sides: u32) -> Mesh {
    let rings = rings.clamp(3, MAX_SEGMENTS);
    let sides = sides.clamp(3, MAX_SEGMENTS);
    let mut positions = Vec::new();
    for i in 0..rings {
        let u = std::f32::consts::TAU * i as f32 / rings as f32;
        for j in 0..sides {
            let v = std::f32::consts::TAU * j as f32 / sides as f32;
            let r = major + minor * v.cos();
            positions.push(center + Vec3::new(r * u.cos(), minor * v.sin(), -r * u.sin()));
        }
    }
    let at = |i: u32, j: u32| (i % rings) * sides + (j % sides);
    let mut indices = Vec::new();
    for i in 0..rings {
        for j in 0..sides {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    Mesh { positions, indices }
}

/// A small, fast, seeded generator (SplitMix64) for reproducible procedural scenes.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform `f32` in `[0, 1)`.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A uniform `f32` in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }

    /// A uniform point in a 2D box.
    pub fn vec2(&mut self, lo: Vec2, hi: Vec2) -> Vec2 {
        Vec2::new(self.range(lo.x, hi.x), self.range(lo.y, hi.y))
    }
}

/// `count` UV spheres at seeded random places inside a cube of side `spread`, each with
/// `stacks × slices` resolution: depth complexity grows with `count`.
#[must_use]
pub fn sphere_cloud(
    count: u32,
    spread: f32,
    radius: f32,
    stacks: u32,
    slices: u32,
    seed: u64,
) -> Mesh {
    let mut rng = Rng::new(seed);
    let mut mesh = Mesh::default();
    for _ in 0..count {
        let c = Vec3::new(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
        ) * spread;
        mesh.append(&uv_sphere(c, radius, stacks, slices));
    }
    mesh
}

/// How detailed [`lit_cloud_scene`] is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudDetail {
    /// Number of spheres in the cloud.
    pub spheres: u32,
    /// Latitude bands per sphere.
    pub stacks: u32,
    /// Longitude segments per sphere.
    pub slices: u32,
    /// Sphere radius (the cloud spans a cube of side 2).
    pub radius: f32,
    /// Cells per side of the wavy field under the cloud.
    pub field_cells: u32,
}

impl CloudDetail {
    /// The benches' size: 60 spheres of 16 × 32 over a 128² field (about 88k triangles).
    pub const BENCH: CloudDetail = CloudDetail {
        spheres: 60,
        stacks: 16,
        slices: 32,
        radius: 0.25,
        field_cells: 128,
    };
    /// A small size for tests: 12 spheres of 10 × 20 over a 24² field (about 5.7k triangles).
    pub const TEST: CloudDetail = CloudDetail {
        spheres: 12,
        stacks: 10,
        slices: 20,
        radius: 0.3,
        field_cells: 24,
    };
}

/// A seeded scene that exercises every part of the illumination model: a cloud of red spheres
/// (single-sided, shiny) over a blue wavy field (double-sided), lit by ambient light, a directional
/// light, a point light with glTF range fall-off and a Warn spot with a soft cone and one pair of
/// flaps. The benches and the shading tests share it.
#[must_use]
pub fn lit_cloud_scene(detail: CloudDetail) -> crate::Scene {
    use crate::{Attenuation, Cone, FlapFrame, Flaps, SceneBuilder};
    let mut b = SceneBuilder::new();
    let red = b.material(
        Vec3::splat(0.1),
        Vec3::new(0.8, 0.2, 0.1),
        Vec3::splat(0.5),
        30.0,
    );
    let blue = b.material(
        Vec3::splat(0.1),
        Vec3::new(0.1, 0.3, 0.9),
        Vec3::splat(0.9),
        80.0,
    );
    b.add_mesh(
        &sphere_cloud(
            detail.spheres,
            2.0,
            detail.radius,
            detail.stacks,
            detail.slices,
            7,
        ),
        red,
        false,
    );
    b.add_mesh(&wavy_field(detail.field_cells, 3.0, 0.1), blue, true);
    let l = b.lights();
    l.ambient = Vec3::splat(0.2);
    l.push_directional(Vec3::new(-0.3, -1.0, -0.5), Vec3::splat(0.7));
    l.push_point(
        Vec3::new(1.0, 1.5, 1.0),
        Vec3::splat(3.0),
        Attenuation::Range(6.0),
    );
    let flaps = Flaps {
        frame: FlapFrame::Light,
        min: Vec3::splat(-0.6),
        max: Vec3::splat(0.6),
        enabled: [true, false, false],
    };
    l.push_spot(
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::NEG_Y,
        Vec3::splat(2.0),
        Attenuation::None,
        4.0,
        Some(Cone {
            inner: 0.3,
            outer: 0.5,
        }),
        Some(flaps),
    );
    b.build().expect("the lit cloud scene is valid")
}

/// A scene of one mesh with one warm, slightly shiny material, a little ambient light and one
/// white point light above and in front: what the benches put around a procedural mesh.
#[must_use]
pub fn lit_mesh_scene(mesh: &Mesh) -> crate::Scene {
    use crate::{Attenuation, SceneBuilder};
    let mut b = SceneBuilder::new();
    let m = b.material(
        Vec3::new(0.1, 0.1, 0.12),
        Vec3::new(0.7, 0.5, 0.3),
        Vec3::splat(0.5),
        32.0,
    );
    b.add_mesh(mesh, m, false);
    let lights = b.lights();
    lights.ambient = Vec3::splat(0.1);
    lights.push_point(Vec3::new(-4.0, 6.0, 8.0), Vec3::ONE, Attenuation::None);
    b.build().expect("a mesh scene is valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Absurd segment counts are clamped, not multiplied past `u32` (which overflowed the
    /// vertex count, or asked for gigabytes).
    #[test]
    fn segment_counts_are_clamped() {
        let m = MAX_SEGMENTS as usize;
        let torus = torus(Vec3::ZERO, 1.0, 0.25, u32::MAX, 3);
        assert_eq!(torus.triangle_count(), 2 * m * 3);
        let sphere = uv_sphere(Vec3::ZERO, 1.0, u32::MAX, 0);
        assert_eq!(sphere.triangle_count(), 2 * 3 * (m - 1));
        for mesh in [&torus, &sphere] {
            let n = mesh.positions.len() as u32;
            assert!(mesh.indices.iter().flatten().all(|&i| i < n));
        }
    }
}
