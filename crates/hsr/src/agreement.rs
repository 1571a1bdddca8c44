//! Agreement between two visibility buffers, measured: every pixel where the visible rows differ
//! is sorted into the reason the visibility contract (DESIGN.md) allows, or `unexplained`.
//!
//! The classes, tried in this order:
//! - **near tie** — both rows cover the pixel centre and their depths there
//!   ([`TriangleSetup::depth_at`]) differ by less than [`NEAR_TIE`] plus what snapping the
//!   vertices to the sub-pixel grid can move each depth plane (half a sub-pixel, √2/512 px, times
//!   each plane's depth gradient): two triangles coplanar in the world have screen planes that
//!   differ by that much, and an algorithm that works in world space (ray casting) may see either
//!   in front. For algorithms that use the shared planes this adds nothing but ~1e-7 on ordinary
//!   slopes. A row against the background is a near tie too where the row's depth at the centre
//!   is that close (with the one plane's snapping term) to a clip plane, 0 or 1: a surface lying
//!   on the near or far plane, which clipping keeps and a ray's parameter range may round away;
//! - **intersection** — both rows cover the centre and it lies within √2 pixels of the line where
//!   the two depth planes are equal, or the sign of the depth difference changes within its 3×3
//!   neighbourhood: an intersection (or split) line, where depth sort may disagree;
//! - **edge** — the centre lies within one pixel of an edge of either triangle: where a ray caster's
//!   floating-point test and the fixed-point fill rule may disagree (this includes a row drawn
//!   where it does not cover the pixel at all, near its edge). The edges of a clipped triangle
//!   are those of all its pieces (the rows of one source next to each other in the table): a
//!   ray that grazes the source triangle's edge where no piece covers the centre is written as
//!   the source's lowest row, which may be another piece than the one whose edge it grazed;
//! - **unexplained** — anything else (also ids that are not rows of the table).
//!
//! [`check_contract`] then says whether an algorithm stayed within its contract. [`cases`] holds
//! the built test scenes every hidden-surface algorithm is checked on.

pub mod cases;

use prism_core::raster::{SUBPIXEL_ONE, TriangleSetup};
use prism_core::{ScreenTriangles, VisibilityBuffer};

/// Depths closer than this are a near tie (the contract's allowance).
pub const NEAR_TIE: f32 = 1e-5;

/// Per-pixel agreement of two visibility buffers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Agreement {
    /// Pixels compared.
    pub pixels: u64,
    /// Pixels with equal ids (or both background).
    pub equal: u64,
    /// Mismatches where the two rows' depths differ by less than [`NEAR_TIE`].
    pub near_tie: u64,
    /// Mismatches within a pixel of a line where the two depth planes cross.
    pub intersection: u64,
    /// Mismatches within a pixel of a triangle edge.
    pub edge: u64,
    /// Mismatches the contract does not explain.
    pub unexplained: u64,
}

impl Agreement {
    /// All mismatches.
    #[must_use]
    pub fn mismatches(&self) -> u64 {
        self.pixels - self.equal
    }

    /// Share of pixels with equal ids (1.0 for an empty comparison).
    #[must_use]
    pub fn rate(&self) -> f64 {
        if self.pixels == 0 {
            1.0
        } else {
            self.equal as f64 / self.pixels as f64
        }
    }

    /// The agreement as one JSON object.
    #[must_use]
    pub fn json(&self) -> String {
        format!(
            "{{\"pixels\":{},\"equal\":{},\"near_tie\":{},\"intersection\":{},\"edge\":{},\"unexplained\":{},\"rate\":{}}}",
            self.pixels,
            self.equal,
            self.near_tie,
            self.intersection,
            self.edge,
            self.unexplained,
            self.rate()
        )
    }
}

/// Which differences an algorithm's contract allows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ContractKind {
    /// Warnock (both variants): near ties only.
    Exact,
    /// Depth sort: near ties and intersection or split lines.
    Painter,
    /// Ray casting: near ties, intersection lines and triangle edges.
    Raycast,
}

/// Whether `agreement` is within the contract of `kind`.
///
/// # Errors
/// A message naming the disallowed mismatch counts.
pub fn check_contract(kind: ContractKind, agreement: &Agreement) -> Result<(), String> {
    let a = agreement;
    let (intersection_ok, edge_ok) = match kind {
        ContractKind::Exact => (false, false),
        ContractKind::Painter => (true, false),
        ContractKind::Raycast => (true, true),
    };
    let mut bad = Vec::new();
    if a.unexplained > 0 {
        bad.push(format!("{} unexplained", a.unexplained));
    }
    if !intersection_ok && a.intersection > 0 {
        bad.push(format!("{} at intersection lines", a.intersection));
    }
    if !edge_ok && a.edge > 0 {
        bad.push(format!("{} at edges", a.edge));
    }
    if bad.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{kind:?} contract broken: {} mismatching pixels ({}); {}",
            a.mismatches(),
            bad.join(", "),
            a.json()
        ))
    }
}

/// The class of one mismatching pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mismatch {
    /// See [`Agreement::near_tie`].
    NearTie,
    /// See [`Agreement::intersection`].
    Intersection,
    /// See [`Agreement::edge`].
    Edge,
    /// See [`Agreement::unexplained`].
    Unexplained,
}

/// Compares `other` against `reference` pixel by pixel (both for the frame of `tris`).
///
/// # Panics
/// If the buffers' sizes differ from each other.
#[must_use]
pub fn compare(
    tris: &ScreenTriangles,
    reference: &VisibilityBuffer,
    other: &VisibilityBuffer,
) -> Agreement {
    assert_eq!(
        reference.size(),
        other.size(),
        "visibility buffers of different sizes"
    );
    let width = reference.width() as usize;
    let mut a = Agreement {
        pixels: reference.id.len() as u64,
        ..Agreement::default()
    };
    for (i, (&r, &o)) in reference.id.iter().zip(&other.id).enumerate() {
        if r == o {
            a.equal += 1;
            continue;
        }
        let (x, y) = ((i % width) as i32, (i / width) as i32);
        match classify(tris, r, o, x, y) {
            Mismatch::NearTie => a.near_tie += 1,
            Mismatch::Intersection => a.intersection += 1,
            Mismatch::Edge => a.edge += 1,
            Mismatch::Unexplained => a.unexplained += 1,
        }
    }
    a
}

/// Classifies a mismatch at pixel `(x, y)` between rows `r` and `o` (either may be
/// [`VisibilityBuffer::NONE`]).
#[must_use]
pub fn classify(tris: &ScreenTriangles, r: u32, o: u32, x: i32, y: i32) -> Mismatch {
    let setup = |id: u32| -> Result<Option<TriangleSetup>, ()> {
        if id == VisibilityBuffer::NONE {
            Ok(None)
        } else if (id as usize) < tris.len() {
            Ok(TriangleSetup::new(tris, id as usize))
        } else {
            Err(())
        }
    };
    let (Ok(sr), Ok(so)) = (setup(r), setup(o)) else {
        return Mismatch::Unexplained;
    };
    let covers = |s: &Option<TriangleSetup>| s.as_ref().is_some_and(|s| s.covers(x, y));
    if let (Some(a), Some(b)) = (&sr, &so)
        && covers(&sr)
        && covers(&so)
    {
        let (da, db) = (a.depth_at(x, y), b.depth_at(x, y));
        if f64::from((da - db).abs()) < near_tie_tolerance(a, b) {
            return Mismatch::NearTie;
        }
        if near_plane_crossing(a, b, x, y) {
            return Mismatch::Intersection;
        }
    }
    // One side background: a surface on the near or far plane (see the module's near ties).
    if let (Some(a), None) | (None, Some(a)) = (&sr, &so)
        && a.covers(x, y)
    {
        let d = f64::from(a.depth_at(x, y));
        if d.abs().min((d - f64::from(VisibilityBuffer::FAR)).abs()) < plane_tolerance(a) {
            return Mismatch::NearTie;
        }
    }
    let near_edge = |id: u32| {
        id != VisibilityBuffer::NONE && source_edge_distance(tris, id as usize, x, y) <= 1.0
    };
    if near_edge(r) || near_edge(o) {
        return Mismatch::Edge;
    }
    Mismatch::Unexplained
}

/// [`NEAR_TIE`] plus the depth change of each plane under a vertex displacement of √2/512 px.
fn near_tie_tolerance(a: &TriangleSetup, b: &TriangleSetup) -> f64 {
    finite_or_tie(f64::from(NEAR_TIE) + (snap_change(a) + snap_change(b)))
}

/// [`NEAR_TIE`] plus the depth change of one plane under a vertex displacement of √2/512 px
/// (a row against a clip plane).
fn plane_tolerance(a: &TriangleSetup) -> f64 {
    finite_or_tie(f64::from(NEAR_TIE) + snap_change(a))
}

/// The depth change of a plane under a vertex displacement of √2/512 px.
fn snap_change(s: &TriangleSetup) -> f64 {
    let slope = f64::from(s.depth.dzdx).hypot(f64::from(s.depth.dzdy));
    slope * std::f64::consts::SQRT_2 / (2.0 * f64::from(SUBPIXEL_ONE))
}

/// `t`, or [`NEAR_TIE`] where `t` is not finite.
fn finite_or_tie(t: f64) -> f64 {
    if t.is_finite() {
        t
    } else {
        f64::from(NEAR_TIE)
    }
}

/// Whether pixel `(x, y)` is within √2 pixels of the line where the depth planes of `a` and `b`
/// are equal, or the sign of their depth difference changes in its 3×3 neighbourhood.
fn near_plane_crossing(a: &TriangleSetup, b: &TriangleSetup, x: i32, y: i32) -> bool {
    let plane = |s: &TriangleSetup, x: f64, y: f64| {
        let d = s.depth;
        f64::from(d.z0)
            + f64::from(d.dzdx) * (x - f64::from(d.x0))
            + f64::from(d.dzdy) * (y - f64::from(d.y0))
    };
    let (fx, fy) = (f64::from(x), f64::from(y));
    let diff = plane(a, fx, fy) - plane(b, fx, fy);
    let ga = f64::from(a.depth.dzdx) - f64::from(b.depth.dzdx);
    let gb = f64::from(a.depth.dzdy) - f64::from(b.depth.dzdy);
    let g = ga.hypot(gb);
    if g > 0.0 && diff.abs() <= std::f64::consts::SQRT_2 * g {
        return true;
    }
    let sign = |x: i32, y: i32| (a.depth_at(x, y) - b.depth_at(x, y)).partial_cmp(&0.0);
    let s0 = sign(x, y);
    (-1..=1).any(|dy| (-1..=1).any(|dx| sign(x + dx, y + dy) != s0))
}

/// Distance in pixels from pixel `(x, y)`'s centre to the nearest edge segment of row `row` or
/// of a row next to it with the same source triangle (the pieces of a clipped triangle).
fn source_edge_distance(tris: &ScreenTriangles, row: usize, x: i32, y: i32) -> f64 {
    let source = tris.source[row];
    let first = (0..row)
        .rev()
        .take_while(|&r| tris.source[r] == source)
        .last()
        .unwrap_or(row);
    let end = (row + 1..tris.len())
        .find(|&r| tris.source[r] != source)
        .unwrap_or(tris.len());
    (first..end)
        .map(|r| edge_distance(tris, r, x, y))
        .fold(f64::INFINITY, f64::min)
}

/// Distance in pixels from pixel `(x, y)`'s centre to the nearest edge segment of row `row`.
fn edge_distance(tris: &ScreenTriangles, row: usize, x: i32, y: i32) -> f64 {
    let one = f64::from(SUBPIXEL_ONE);
    let v = tris.xy[row].map(|p| (f64::from(p.x) / one, f64::from(p.y) / one));
    let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
    (0..3)
        .map(|i| {
            let (ax, ay) = v[i];
            let (bx, by) = v[(i + 1) % 3];
            let (dx, dy) = (bx - ax, by - ay);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((px - ax) * dx + (py - ay) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (px - (ax + t * dx)).hypot(py - (ay + t * dy))
        })
        .fold(f64::INFINITY, f64::min)
}
