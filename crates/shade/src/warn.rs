//! Warn's studio light (Warn 1983, "Lighting controls for synthetic images"): a point source aimed
//! along a direction whose intensity falls off as `cosᶜγ`, with `γ` the angle between the aim and
//! the direction from the light to the lit point and `c` the concentration (0 = flood, large =
//! narrow spot). Two optional controls shape it further, each a hard limit outside which the light
//! contributes nothing:
//!
//! - a **cone** of half-angle `outer`: nothing outside, full `cosᶜγ` inside `inner`, and between
//!   the two a smooth edge `smoothstep(cos outer, cos inner, cos γ)` (in cosine space). Equal
//!   angles give a hard cut-off.
//! - **flaps**: min/max limits along each axis of the light's frame (`right`, `up`, `aim`, origin at
//!   the light) or of the world, each axis on or off, like barn doors.
//!
//! For `c > 0` the light only shines into the half-space in front of it (`cos γ ≤ 0` → 0); with
//! `c = 0` and no cone it is a point light.
//!
//! # glTF spot lights
//! A `KHR_lights_punctual` spot with `innerConeAngle` and `outerConeAngle` is a Warn light with
//! `c = 0` and `Cone { inner, outer }`: the importer stores exactly that. glTF's reference
//! fall-off is `t²` with `t = clamp((cos γ − cos outer)/(cos inner − cos outer), 0, 1)`; Prism's
//! soft edge is `smoothstep(t) = t²(3 − 2t)`. Both are 0 at the outer angle and 1 at the inner one,
//! so the lit region is the same; only the shape of the ramp between differs (smoothstep has no
//! kink at the inner angle).

use glam::Vec3;
use prism_core::{Cone, FlapFrame, Flaps, Lights};

/// Warn's concentration factor `cosᶜγ`, `cos γ` clamped to `[0, 1]` (so `c > 0` gives 0 behind the
/// light, and `c = 0` gives 1 everywhere).
#[inline]
#[must_use]
pub fn warn_factor(cos_gamma: f32, c: f32) -> f32 {
    if c == 0.0 {
        return 1.0;
    }
    cos_gamma.clamp(0.0, 1.0).powf(c)
}

/// Hermite smoothstep of `x` between `e0` and `e1` (`e0 < e1`): 0 below, 1 above.
#[inline]
#[must_use]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The cone factor for a point at angle `γ` from the aim (given as `cos γ`): 1 inside `inner`, 0
/// outside `outer`, smoothstep in cosine space between; a hard cut-off when the angles are equal.
#[inline]
#[must_use]
pub fn cone_factor(cone: &Cone, cos_gamma: f32) -> f32 {
    let cos_outer = cone.outer.cos();
    let cos_inner = cone.inner.cos();
    if cos_gamma < cos_outer {
        0.0
    } else if cos_gamma >= cos_inner || cos_inner <= cos_outer {
        1.0
    } else {
        smoothstep(cos_outer, cos_inner, cos_gamma)
    }
}

/// Whether point `p` lies inside the flaps of a light at `light_position` with frame
/// `(right, up, aim)`: on every enabled axis, `min ≤ coordinate ≤ max`.
#[inline]
#[must_use]
pub fn flaps_contain(
    flaps: &Flaps,
    light_position: Vec3,
    frame: (Vec3, Vec3, Vec3),
    p: Vec3,
) -> bool {
    let q = match flaps.frame {
        FlapFrame::Light => {
            let d = p - light_position;
            Vec3::new(d.dot(frame.0), d.dot(frame.1), d.dot(frame.2))
        }
        FlapFrame::World => p,
    };
    let q = q.to_array();
    let (lo, hi) = (flaps.min.to_array(), flaps.max.to_array());
    (0..3).all(|a| !flaps.enabled[a] || (q[a] >= lo[a] && q[a] <= hi[a]))
}

/// The complete spot factor of light `i` at point `p`: flaps, then cone, then `cosᶜγ`.
/// `from_light` is the unit direction from the light to `p`.
///
/// # Panics
/// If `i` is out of range.
#[inline]
#[must_use]
pub fn spot_factor(lights: &Lights, i: usize, p: Vec3, from_light: Vec3) -> f32 {
    if let Some(f) = &lights.flaps[i]
        && !flaps_contain(f, lights.position[i], lights.frame(i), p)
    {
        return 0.0;
    }
    let cos_gamma = lights.direction[i].dot(from_light);
    let cone = match &lights.cone[i] {
        Some(c) => cone_factor(c, cos_gamma),
        None => 1.0,
    };
    if cone <= 0.0 {
        return 0.0;
    }
    cone * warn_factor(cos_gamma, lights.warn_exponent[i])
}
