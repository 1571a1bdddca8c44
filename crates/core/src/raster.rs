//! Triangle setup shared by every raster algorithm: exact integer edge functions, the top-left fill
//! rule, the depth plane and perspective-correct barycentrics.
//!
//! Positions are fixed point with [`SUBPIXEL_BITS`] fractional bits. Pixel `(x, y)` is sampled at
//! its centre, `(x + ½, y + ½)`. Edge `i` is the edge opposite vertex `i`; its function is
//! `E_i(x, y) = a·x + b·y + c` over integer pixel coordinates, exact in `i64`, oriented so that the
//! inside of the triangle is positive whichever the winding. A sample exactly on an edge belongs to
//! the triangle only if the edge is a *top* edge (horizontal, inside below it) or a *left* edge
//! (inside to its right): two triangles sharing an edge see it with opposite gradients, so exactly
//! one of them owns each sample on it. No cracks, no double hits.
//!
//! The depth at a pixel is the depth plane evaluated by [`TriangleSetup::depth_at`]; every
//! algorithm calls that one function (or reproduces its exact `f32` expression), so depths — and
//! therefore visibility — agree bit for bit.

use glam::{IVec2, Vec3};

use crate::buffer::FrameSize;
use crate::geometry::ScreenTriangles;

/// Fractional bits of snapped screen coordinates.
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in fixed-point units.
pub const SUBPIXEL_ONE: i32 = 1 << SUBPIXEL_BITS;
const HALF: i64 = (SUBPIXEL_ONE / 2) as i64;

/// The bound on snapped coordinates ([`ScreenTriangles::xy`]) within which every raster setup's
/// integer arithmetic is exact: `orient2d` and the edge functions' offsets stay below 2^61 in
/// `i64`, the box bounds below `i32::MAX`. The geometry stage snaps within
/// `±(GUARD_BAND + 1) · MAX_SIDE · SUBPIXEL_ONE`, below 2^24; hand-made tables must stay within
/// this bound too.
pub const COORD_LIMIT: i32 = 1 << 29;

/// Twice the signed area of triangle `a b c` (positive when `c` is left of `a→b` in a y-up frame,
/// i.e. clockwise on a y-down screen).
#[inline]
#[must_use]
pub fn orient2d(a: IVec2, b: IVec2, c: IVec2) -> i64 {
    let (ax, ay) = (i64::from(a.x), i64::from(a.y));
    (i64::from(b.x) - ax) * (i64::from(c.y) - ay) - (i64::from(b.y) - ay) * (i64::from(c.x) - ax)
}

/// An edge function over integer pixel coordinates, evaluated at pixel centres.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeFn {
    /// Change per pixel step in x.
    pub a: i64,
    /// Change per pixel step in y.
    pub b: i64,
    /// Value at pixel (0, 0)'s centre.
    pub c: i64,
    /// 0 for a top or left edge, 1 otherwise: a sample is inside when `E − bias ≥ 0`.
    pub bias: i64,
}

impl EdgeFn {
    /// The exact value at the centre of pixel `(x, y)`.
    #[inline]
    #[must_use]
    pub fn eval(&self, x: i32, y: i32) -> i64 {
        self.a * i64::from(x) + self.b * i64::from(y) + self.c
    }

    /// Whether the centre of pixel `(x, y)` is on the inside of this edge under the fill rule.
    #[inline]
    #[must_use]
    pub fn inside(&self, x: i32, y: i32) -> bool {
        self.eval(x, y) >= self.bias
    }

    /// Whether the edge owns samples that lie exactly on it (top-left rule).
    #[inline]
    #[must_use]
    pub fn is_top_left(&self) -> bool {
        self.bias == 0
    }
}

/// A pixel rectangle `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct PixelRect {
    /// First column.
    pub x0: i32,
    /// First row.
    pub y0: i32,
    /// One past the last column.
    pub x1: i32,
    /// One past the last row.
    pub y1: i32,
}

impl PixelRect {
    /// The whole frame.
    #[inline]
    #[must_use]
    pub fn frame(size: FrameSize) -> Self {
        PixelRect {
            x0: 0,
            y0: 0,
            x1: size.width() as i32,
            y1: size.height() as i32,
        }
    }

    /// True when the rectangle holds no pixel.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.x1 <= self.x0 || self.y1 <= self.y0
    }

    /// The overlap of two rectangles (possibly empty).
    #[inline]
    #[must_use]
    pub fn intersect(&self, other: &PixelRect) -> PixelRect {
        PixelRect {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        }
    }

    /// Width in pixels (0 if empty).
    #[inline]
    #[must_use]
    pub fn width(&self) -> i32 {
        (self.x1 - self.x0).max(0)
    }

    /// Height in pixels (0 if empty).
    #[inline]
    #[must_use]
    pub fn height(&self) -> i32 {
        (self.y1 - self.y0).max(0)
    }
}

/// The screen-space depth plane `z(x, y)` over pixel centres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthPlane {
    /// Pixel column of the reference point.
    pub x0: i32,
    /// Pixel row of the reference point.
    pub y0: i32,
    /// Depth at the centre of pixel `(x0, y0)`.
    pub z0: f32,
    /// Change per pixel in x.
    pub dzdx: f32,
    /// Change per pixel in y.
    pub dzdy: f32,
}

impl DepthPlane {
    /// The depth at the centre of pixel `(x, y)`: exactly
    /// `(z0 + dzdx·(x − x0)) + dzdy·(y − y0)` in `f32`, the expression every algorithm shares.
    #[inline]
    #[must_use]
    pub fn at(&self, x: i32, y: i32) -> f32 {
        (self.z0 + self.dzdx * (x - self.x0) as f32) + self.dzdy * (y - self.y0) as f32
    }
}

/// Everything a raster algorithm needs about one screen triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleSetup {
    /// Edge functions; edge `i` is opposite vertex `i` and is positive inside.
    pub edge: [EdgeFn; 3],
    /// Twice the area in fixed-point units, positive.
    pub area2: i64,
    /// The pixels whose centres may be covered, clamped to the frame (may be empty).
    pub bbox: PixelRect,
    /// The depth plane.
    pub depth: DepthPlane,
    /// `1 / w` at the vertices.
    pub inv_w: [f32; 3],
    /// True when the screen winding is counter-clockwise (y down), which is a glTF front face.
    pub ccw: bool,
}

impl TriangleSetup {
    /// Sets up row `row` of `tris`; `None` when it has zero area or covers no pixel centre
    /// of the frame's bounding box.
    #[must_use]
    pub fn new(tris: &ScreenTriangles, row: usize) -> Option<Self> {
        Self::from_vertices(tris.xy[row], tris.z[row], tris.inv_w[row], tris.size)
    }

    /// Sets up a triangle from snapped vertices, their depths and `1 / w`.
    #[must_use]
    pub fn from_vertices(
        xy: [IVec2; 3],
        z: [f32; 3],
        inv_w: [f32; 3],
        size: FrameSize,
    ) -> Option<Self> {
        let raw = orient2d(xy[0], xy[1], xy[2]);
        if raw == 0 {
            return None;
        }
        // orient2d > 0 is clockwise on a y-down screen; flip the edges so the inside is positive.
        let sign: i64 = if raw > 0 { 1 } else { -1 };
        let area2 = raw * sign;
        let edge = [0usize, 1, 2].map(|i| {
            let pj = xy[(i + 1) % 3];
            let pk = xy[(i + 2) % 3];
            let dx = i64::from(pk.x) - i64::from(pj.x);
            let dy = i64::from(pk.y) - i64::from(pj.y);
            // E(p) = dx·(p.y − pj.y) − dy·(p.x − pj.x) with p = 256·(x, y) + 128.
            let one = i64::from(SUBPIXEL_ONE);
            let a = -dy * one * sign;
            let b = dx * one * sign;
            let c = (dx * (HALF - i64::from(pj.y)) - dy * (HALF - i64::from(pj.x))) * sign;
            // Top edge: horizontal with the inside below (gradient +y); left edge: inside to the
            // right (gradient +x).
            let top_left = a > 0 || (a == 0 && b > 0);
            EdgeFn {
                a,
                b,
                c,
                bias: i64::from(!top_left),
            }
        });

        let one = SUBPIXEL_ONE;
        let min_x = xy.iter().map(|p| p.x).min().unwrap_or(0);
        let max_x = xy.iter().map(|p| p.x).max().unwrap_or(0);
        let min_y = xy.iter().map(|p| p.y).min().unwrap_or(0);
        let max_y = xy.iter().map(|p| p.y).max().unwrap_or(0);
        // Pixel x's centre is 256·x + 128; the first centre ≥ min is ceil((min − 128) / 256).
        let first = |m: i32| (m - one / 2 + one - 1).div_euclid(one);
        let last = |m: i32| (m - one / 2).div_euclid(one) + 1;
        let bbox = PixelRect {
            x0: first(min_x),
            y0: first(min_y),
            x1: last(max_x),
            y1: last(max_y),
        }
        .intersect(&PixelRect::frame(size));

        let (x0, y0) = (bbox.x0, bbox.y0);
        let af = area2 as f64;
        let e = edge.map(|e| e.eval(x0, y0) as f64 / af);
        let (z0f, z1f, z2f) = (f64::from(z[0]), f64::from(z[1]), f64::from(z[2]));
        let depth0 = e[0] * z0f + e[1] * z1f + e[2] * z2f;
        let dzdx = (edge[0].a as f64 * z0f + edge[1].a as f64 * z1f + edge[2].a as f64 * z2f) / af;
        let dzdy = (edge[0].b as f64 * z0f + edge[1].b as f64 * z1f + edge[2].b as f64 * z2f) / af;
        let depth = DepthPlane {
            x0,
            y0,
            z0: depth0 as f32,
            dzdx: dzdx as f32,
            dzdy: dzdy as f32,
        };
        Some(TriangleSetup {
            edge,
            area2,
            bbox,
            depth,
            inv_w,
            ccw: raw < 0,
        })
    }

    /// Whether the centre of pixel `(x, y)` is covered under the top-left rule.
    #[inline]
    #[must_use]
    pub fn covers(&self, x: i32, y: i32) -> bool {
        self.edge[0].inside(x, y) && self.edge[1].inside(x, y) && self.edge[2].inside(x, y)
    }

    /// The depth at the centre of pixel `(x, y)` (see [`DepthPlane::at`]).
    #[inline]
    #[must_use]
    pub fn depth_at(&self, x: i32, y: i32) -> f32 {
        self.depth.at(x, y)
    }

    /// Screen-space (linear) barycentric weights of the three vertices at pixel `(x, y)`'s centre.
    #[inline]
    #[must_use]
    pub fn screen_barycentrics(&self, x: i32, y: i32) -> Vec3 {
        let inv = 1.0 / self.area2 as f64;
        Vec3::new(
            (self.edge[0].eval(x, y) as f64 * inv) as f32,
            (self.edge[1].eval(x, y) as f64 * inv) as f32,
            (self.edge[2].eval(x, y) as f64 * inv) as f32,
        )
    }

    /// Perspective-correct barycentric weights of the three vertices at pixel `(x, y)`'s centre.
    #[inline]
    #[must_use]
    pub fn perspective_barycentrics(&self, x: i32, y: i32) -> Vec3 {
        let l = self.screen_barycentrics(x, y) * Vec3::from(self.inv_w);
        let sum = l.x + l.y + l.z;
        if sum != 0.0 && sum.is_finite() {
            l / sum
        } else {
            self.screen_barycentrics(x, y)
        }
    }
}

/// Perspective-correct weights of the *source* scene triangle's three vertices at pixel `(x, y)`
/// of screen row `row`: what shading uses to interpolate vertex attributes, identical for a
/// clipped piece and the whole triangle.
#[inline]
#[must_use]
pub fn source_barycentrics(
    tris: &ScreenTriangles,
    row: usize,
    setup: &TriangleSetup,
    x: i32,
    y: i32,
) -> Vec3 {
    let l = setup.perspective_barycentrics(x, y);
    let [b0, b1, b2] = tris.barycentrics(row);
    b0 * l.x + b1 * l.y + b2 * l.z
}
