//! Overlays that show the algorithms at work, drawn over the shaded image (linear RGB).
//!
//! - `windows`: Warnock's final windows, outlined and tinted by the decision that closed them.
//! - `order`: the painter's paint order as a blue → red ramp, split pieces striped.
//! - `culled`: a magenta tint wherever a back face that culling dropped would have covered a pixel.

use glam::Vec3;
use prism_core::raster::TriangleSetup;
use prism_core::{Image, ScreenTriangles, VisibilityBuffer};
use prism_hsr::warnock::Decision;

use crate::pipeline::OverlayData;

/// Which overlay to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Overlay {
    /// Warnock's final windows by decision.
    Windows,
    /// The painter's paint order and split pieces.
    Order,
    /// What back-face removal dropped.
    Culled,
}

/// The colour of each Warnock decision (also the legend the CLI prints).
#[must_use]
pub fn decision_color(d: Decision) -> Vec3 {
    match d {
        Decision::Background => Vec3::new(0.2, 0.2, 0.2),
        Decision::Single => Vec3::new(0.1, 0.8, 0.1),
        Decision::SurroundFill => Vec3::new(0.1, 0.3, 1.0),
        Decision::InFrontFill => Vec3::new(1.0, 0.8, 0.0),
        Decision::Pixel => Vec3::new(1.0, 0.1, 0.1),
    }
}

fn blend(image: &mut Image, i: usize, c: Vec3, a: f32) {
    let old = image.get(i);
    image.set(i, old * (1.0 - a) + c * a);
}

/// Draws `overlay` over `image`.
pub fn draw(
    overlay: Overlay,
    data: &OverlayData,
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    image: &mut Image,
) {
    let w = image.width() as usize;
    match overlay {
        Overlay::Windows => {
            for win in &data.windows {
                let c = decision_color(win.decision);
                let r = win.rect;
                for y in r.y0..r.y1 {
                    for x in r.x0..r.x1 {
                        let border = x == r.x0 || y == r.y0 || x == r.x1 - 1 || y == r.y1 - 1;
                        let i = y as usize * w + x as usize;
                        blend(image, i, c, if border { 0.85 } else { 0.18 });
                    }
                }
            }
        }
        Overlay::Order => {
            let n = data.order.order.len().max(1);
            // The last piece painted for each row decides its colour.
            let mut rank = vec![None; screen.len()];
            for (k, piece) in data.order.order.iter().enumerate() {
                let slot: &mut Option<(usize, bool)> = &mut rank[piece.row as usize];
                let split = slot.is_some_and(|(_, s)| s) || piece.split;
                *slot = Some((k, split));
            }
            for (i, &row) in vis.id.iter().enumerate() {
                if row == VisibilityBuffer::NONE {
                    continue;
                }
                if let Some((k, split)) = rank[row as usize] {
                    let t = k as f32 / n as f32;
                    let mut c = Vec3::new(t, 0.15, 1.0 - t);
                    let (x, y) = (i % w, i / w);
                    if split && (x + y) % 6 < 2 {
                        c = Vec3::ONE;
                    }
                    blend(image, i, c, 0.7);
                }
            }
        }
        Overlay::Culled => {
            let mut hit = vec![false; vis.id.len()];
            for &row in &data.culled {
                let Some(s) = TriangleSetup::new(screen, row as usize) else {
                    continue;
                };
                for y in s.bbox.y0..s.bbox.y1 {
                    for x in s.bbox.x0..s.bbox.x1 {
                        if s.covers(x, y) {
                            hit[y as usize * w + x as usize] = true;
                        }
                    }
                }
            }
            for (i, &h) in hit.iter().enumerate() {
                if h {
                    blend(image, i, Vec3::new(1.0, 0.0, 1.0), 0.35);
                }
            }
        }
    }
}
