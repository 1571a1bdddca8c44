//! The fill rule is the contract every raster algorithm relies on: triangles that share edges
//! cover each pixel centre of their union exactly once.

use glam::{IVec2, Vec2};
use prism::FrameSize;
use prism::procedural::Rng;
use prism::raster::{SUBPIXEL_ONE, TriangleSetup};

const W: u32 = 64;
const H: u32 = 48;

fn size() -> FrameSize {
    FrameSize::new(W, H).unwrap()
}

fn hits(tris: &[[IVec2; 3]]) -> Vec<u32> {
    let mut count = vec![0u32; (W * H) as usize];
    for t in tris {
        let Some(s) = TriangleSetup::from_vertices(*t, [0.5; 3], [1.0; 3], size()) else {
            continue;
        };
        for y in s.bbox.y0..s.bbox.y1 {
            for x in s.bbox.x0..s.bbox.x1 {
                if s.covers(x, y) {
                    count[(y as u32 * W + x as u32) as usize] += 1;
                }
            }
        }
    }
    count
}

fn fixed(p: Vec2) -> IVec2 {
    (p * SUBPIXEL_ONE as f32).round().as_ivec2()
}

/// Twice the signed area, in f64, of a pixel centre against an edge (for the reference test).
fn side(a: IVec2, b: IVec2, px: f64, py: f64) -> f64 {
    (f64::from(b.x - a.x)) * (py - f64::from(a.y)) - (f64::from(b.y - a.y)) * (px - f64::from(a.x))
}

#[test]
fn closed_random_fans_cover_every_inner_centre_exactly_once() {
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        // A star-shaped polygon around a centre: sorted random angles, random radii.
        let c = rng.vec2(Vec2::new(16.0, 12.0), Vec2::new(48.0, 36.0));
        // Jittered angles keep every gap below π, so the fan does not fold over itself.
        let n = 4 + (rng.next_u64() % 12) as usize;
        let step = std::f32::consts::TAU / n as f32;
        let angles: Vec<f32> = (0..n)
            .map(|i| (i as f32 + rng.range(0.0, 0.9)) * step)
            .collect();
        let rim: Vec<IVec2> = angles
            .iter()
            .map(|&a| fixed(c + Vec2::new(a.cos(), a.sin()) * rng.range(3.0, 30.0)))
            .collect();
        let centre = fixed(c);
        let tris: Vec<[IVec2; 3]> = (0..n).map(|i| [centre, rim[i], rim[(i + 1) % n]]).collect();
        let count = hits(&tris);
        assert!(
            count.iter().all(|&k| k <= 1),
            "a pixel centre was covered twice"
        );
        // Every centre strictly inside one fan triangle (not on any edge) is covered.
        for t in &tris {
            let area = side(t[0], t[1], f64::from(t[2].x), f64::from(t[2].y));
            if area.abs() < 1.0 {
                continue;
            }
            for y in 0..H {
                for x in 0..W {
                    let (px, py) = (f64::from(x * 256 + 128), f64::from(y * 256 + 128));
                    let s = [
                        side(t[1], t[2], px, py),
                        side(t[2], t[0], px, py),
                        side(t[0], t[1], px, py),
                    ];
                    if s.iter().all(|&v| v * area.signum() > 0.0) {
                        assert_eq!(
                            count[(y * W + x) as usize],
                            1,
                            "inner centre ({x},{y}) missed"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn two_triangulations_of_a_convex_polygon_cover_the_same_centres() {
    let mut rng = Rng::new(11);
    for _ in 0..300 {
        // A convex polygon: points on an ellipse at sorted angles.
        let c = rng.vec2(Vec2::new(10.0, 10.0), Vec2::new(54.0, 38.0));
        let r = rng.vec2(Vec2::new(2.0, 2.0), Vec2::new(40.0, 30.0));
        let n = 3 + (rng.next_u64() % 10) as usize;
        let mut angles: Vec<f32> = (0..n)
            .map(|_| rng.range(0.0, std::f32::consts::TAU))
            .collect();
        angles.sort_by(f32::total_cmp);
        let mut p: Vec<IVec2> = angles
            .iter()
            .map(|&a| fixed(c + Vec2::new(a.cos(), a.sin()) * r))
            .collect();
        p.dedup();
        if p.len() < 3 {
            continue;
        }
        let m = p.len();
        let fan_a: Vec<[IVec2; 3]> = (1..m - 1).map(|i| [p[0], p[i], p[i + 1]]).collect();
        let fan_b: Vec<[IVec2; 3]> = (1..m - 1)
            .map(|i| [p[1], p[(i + 1) % m], p[(i + 2) % m]])
            .collect();
        let (ha, hb) = (hits(&fan_a), hits(&fan_b));
        assert!(
            ha.iter().all(|&k| k <= 1) && hb.iter().all(|&k| k <= 1),
            "double hit"
        );
        assert_eq!(ha, hb, "the two triangulations disagree on some pixel");
    }
}

#[test]
fn both_windings_cover_the_same_centres() {
    let mut rng = Rng::new(3);
    for _ in 0..500 {
        let t = [0; 3].map(|_| fixed(rng.vec2(Vec2::new(-8.0, -8.0), Vec2::new(72.0, 56.0))));
        let r = [t[0], t[2], t[1]];
        assert_eq!(hits(&[t]), hits(&[r]));
    }
}

#[test]
fn pixel_grid_squares_cover_exactly_their_pixels() {
    // A square with corners on pixel corners covers exactly the pixels inside; its diagonal
    // passes through pixel centres only where the fill rule decides.
    let a = IVec2::new(4 * 256, 4 * 256);
    let b = IVec2::new(12 * 256, 4 * 256);
    let c = IVec2::new(12 * 256, 12 * 256);
    let d = IVec2::new(4 * 256, 12 * 256);
    let count = hits(&[[a, b, c], [a, c, d]]);
    for y in 0..H {
        for x in 0..W {
            let inside = (4..12).contains(&x) && (4..12).contains(&y);
            assert_eq!(
                count[(y * W + x) as usize],
                u32::from(inside),
                "pixel ({x},{y})"
            );
        }
    }
}

#[test]
fn depth_plane_interpolates_vertex_depths() {
    let t = [
        IVec2::new(0, 0),
        IVec2::new(64 * 256, 0),
        IVec2::new(0, 48 * 256),
    ];
    let s = TriangleSetup::from_vertices(t, [0.0, 1.0, 0.5], [1.0; 3], size()).unwrap();
    // z = x/64 + 0.5·y/48 at pixel centres.
    for (x, y) in [(0, 0), (10, 5), (30, 10)] {
        let expect = (x as f32 + 0.5) / 64.0 + 0.5 * (y as f32 + 0.5) / 48.0;
        assert!((s.depth_at(x, y) - expect).abs() < 1e-6);
    }
}
