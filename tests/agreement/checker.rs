//! The agreement classifier on hand-built mismatches.

use glam::{IVec2, Vec3};
use prism_core::raster::SUBPIXEL_ONE;
use prism_core::{FrameSize, ScreenTriangles, TriangleId, VisibilityBuffer};
use prism_hsr::agreement::{self, Agreement, ContractKind, Mismatch};
use prism_hsr::zbuffer;

fn px(x: f32, y: f32) -> IVec2 {
    IVec2::new(
        (x * SUBPIXEL_ONE as f32) as i32,
        (y * SUBPIXEL_ONE as f32) as i32,
    )
}

fn screen_of(size: FrameSize, tris: &[([IVec2; 3], [f32; 3])]) -> ScreenTriangles {
    let mut t = ScreenTriangles {
        size,
        ..ScreenTriangles::default()
    };
    for (k, (xy, z)) in tris.iter().enumerate() {
        t.source.push(TriangleId(k as u32));
        t.xy.push(*xy);
        t.z.push(*z);
        t.inv_w.push([1.0; 3]);
        t.bary.push([Vec3::X, Vec3::Y, Vec3::Z]);
    }
    t
}

const W: u32 = 40;
const H: u32 = 30;

/// Row 0: a big triangle near; row 1: the same shape far behind (parallel planes); row 2: an exact
/// copy of row 0 (a tie); row 3: a triangle that pierces row 0.
fn scene() -> ScreenTriangles {
    let big = [px(-10.0, -10.0), px(90.0, -5.0), px(5.0, 70.0)];
    screen_of(
        FrameSize::new(W, H).unwrap(),
        &[
            (big, [0.2; 3]),
            (big, [0.8; 3]),
            (big, [0.2; 3]),
            (
                [px(2.0, 2.0), px(38.0, 4.0), px(20.0, 28.0)],
                [0.1, 0.3, 0.2],
            ),
        ],
    )
}

fn swapped(vis: &VisibilityBuffer, x: u32, y: u32, id: u32) -> VisibilityBuffer {
    let mut v = vis.clone();
    v.id[(y * W + x) as usize] = id;
    v
}

#[test]
fn identical_buffers_agree_fully() {
    let tris = scene();
    let sel: Vec<u32> = (0..tris.len() as u32).collect();
    let z = zbuffer::render(&tris, &sel);
    let a = agreement::compare(&tris, &z, &z);
    assert_eq!(
        a,
        Agreement {
            pixels: u64::from(W * H),
            equal: u64::from(W * H),
            ..Agreement::default()
        }
    );
    assert_eq!(a.rate(), 1.0);
    agreement::check_contract(ContractKind::Exact, &a).unwrap();
    assert!(a.json().contains("\"rate\":1"));
}

#[test]
fn a_row_far_behind_is_unexplained() {
    let tris = scene();
    let z = zbuffer::render(&tris, &[0, 1]);
    // Pixel (30, 25) is inside rows 0 and 1, far from their edges; row 1 is 0.6 behind.
    assert_eq!(z.id[(25 * W + 30) as usize], 0);
    let other = swapped(&z, 30, 25, 1);
    let a = agreement::compare(&tris, &z, &other);
    assert_eq!(
        (a.equal, a.unexplained),
        (u64::from(W * H) - 1, 1),
        "{}",
        a.json()
    );
    for kind in [
        ContractKind::Exact,
        ContractKind::Painter,
        ContractKind::Raycast,
    ] {
        assert!(agreement::check_contract(kind, &a).is_err());
    }
    // An id that is no row at all.
    let a = agreement::compare(&tris, &z, &swapped(&z, 30, 25, 99));
    assert_eq!(a.unexplained, 1);
}

#[test]
fn an_exact_copy_is_a_near_tie() {
    let tris = scene();
    let z = zbuffer::render(&tris, &[0, 2]);
    let a = agreement::compare(&tris, &z, &swapped(&z, 30, 25, 2));
    assert_eq!(a.near_tie, 1, "{}", a.json());
    agreement::check_contract(ContractKind::Exact, &a).unwrap();
}

#[test]
fn background_beside_an_edge_is_an_edge_mismatch() {
    let tris = scene();
    let z = zbuffer::render(&tris, &[3]);
    // Find a covered pixel next to an uncovered one: on the triangle's boundary.
    let (x, y) = (0..H)
        .flat_map(|y| (1..W).map(move |x| (x, y)))
        .find(|&(x, y)| {
            z.id[(y * W + x) as usize] == 3
                && z.id[(y * W + x - 1) as usize] == VisibilityBuffer::NONE
        })
        .unwrap();
    let a = agreement::compare(&tris, &z, &swapped(&z, x, y, VisibilityBuffer::NONE));
    assert_eq!(a.edge, 1, "{}", a.json());
    assert!(agreement::check_contract(ContractKind::Painter, &a).is_err());
    agreement::check_contract(ContractKind::Raycast, &a).unwrap();
    // Background in the middle of the triangle is not explained.
    let a = agreement::compare(&tris, &z, &swapped(&z, 20, 10, VisibilityBuffer::NONE));
    assert_eq!(a.unexplained, 1, "{}", a.json());
}

#[test]
fn a_swap_at_the_crossing_line_is_an_intersection() {
    let tris = scene();
    let z = zbuffer::render(&tris, &[0, 3]);
    // Along row y = 12, find where row 3 stops being in front of row 0 (the crossing line).
    let y = 12;
    let s3 = prism_core::TriangleSetup::new(&tris, 3).unwrap();
    let x = (3..W - 2).find(|&x| {
        z.id[(y * W + x - 1) as usize] != z.id[(y * W + x) as usize]
            && (x - 3..x + 3).all(|k| s3.covers(k as i32, y as i32))
    });
    let x = x.expect("a crossing on row 12");
    let cur = z.id[(y * W + x) as usize];
    let flip = if cur == 0 { 3 } else { 0 };
    assert_eq!(
        agreement::classify(&tris, cur, flip, x as i32, y as i32),
        Mismatch::Intersection
    );
    let a = agreement::compare(&tris, &z, &swapped(&z, x, y, flip));
    assert_eq!(a.intersection, 1, "{}", a.json());
    assert!(agreement::check_contract(ContractKind::Exact, &a).is_err());
    agreement::check_contract(ContractKind::Painter, &a).unwrap();
}

/// A surface on a clip plane against the background is a near tie: the z-buffer keeps a
/// fragment at depth 1.0 (the tie with the cleared buffer goes to the row), where a ray's
/// parameter may round past the far plane (found by the `render` fuzz target: triangles on the
/// far plane of a parallel camera). Background against a surface between the planes is not.
#[test]
fn background_against_a_surface_on_a_clip_plane_is_a_near_tie() {
    let big = [px(-10.0, -10.0), px(90.0, -5.0), px(5.0, 70.0)];
    let size = FrameSize::new(W, H).unwrap();
    for (depth, class) in [
        (1.0, Mismatch::NearTie),
        (1.0 - 2e-6, Mismatch::NearTie),
        (0.0, Mismatch::NearTie),
        (0.5, Mismatch::Unexplained),
        (1.0 - 1e-3, Mismatch::Unexplained),
    ] {
        let tris = screen_of(size, &[(big, [depth; 3])]);
        let z = zbuffer::render(&tris, &[0]);
        assert_eq!(z.id[(25 * W + 30) as usize], 0, "depth {depth}");
        for (r, o) in [(0, VisibilityBuffer::NONE), (VisibilityBuffer::NONE, 0)] {
            assert_eq!(
                agreement::classify(&tris, r, o, 30, 25),
                class,
                "depth {depth}"
            );
        }
    }
}
