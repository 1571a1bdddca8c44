//! Illumination models as pure functions: ambient, Lambert diffuse, Phong and Blinn-Phong
//! specular, distance attenuation, and the sum over a scene's lights.
//!
//! The model, per RGB channel (all colours linear RGB):
//!
//! ```text
//! I = Ka·Ia + Σ_l f_att(d_l) · S_l(P) · I_l · [ Kd·(N·L) + Ks·spec ]
//! spec = (R·V)ⁿ            (Phong,       R = 2(N·L)N − L)
//! spec = (N·H)ⁿ            (Blinn-Phong, H = (L + V)/|L + V|)
//! ```
//!
//! `S_l` is 1 for directional and point lights and Warn's spot factor for spot lights (see
//! [`crate::warn`]). Negative dot products clamp to zero, and a light with `N·L ≤ 0` contributes
//! nothing at all — in particular no highlight on the unlit side.
//!
//! The specular law is chosen by [`Lighting`]; the sum over lights is compiled once per law
//! (a const generic), so the choice is matched once per call and never inside the light loop.

use glam::Vec3;
use prism_core::{Attenuation, Flaps, LightKind, Lights, Materials};

use crate::warn;

/// The specular law of the illumination model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Lighting {
    /// Phong's `(R·V)ⁿ` with `R` the mirror direction of `L` about `N`.
    #[default]
    Phong,
    /// Blinn-Phong's `(N·H)ⁿ` with `H` the half-way vector of `L` and `V`.
    Blinn,
}

/// A surface's reflection coefficients at a point (linear RGB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reflectance {
    /// Ambient coefficient `Ka`.
    pub ambient: Vec3,
    /// Diffuse coefficient `Kd` (already multiplied by the vertex colour where there is one).
    pub diffuse: Vec3,
    /// Specular coefficient `Ks`.
    pub specular: Vec3,
    /// Phong exponent `n`.
    pub shininess: f32,
}

impl Reflectance {
    /// Row `m` of the material table with its diffuse colour multiplied by `vertex_color`.
    ///
    /// # Panics
    /// If `m` is out of range.
    #[must_use]
    pub fn from_material(materials: &Materials, m: usize, vertex_color: Vec3) -> Self {
        Reflectance {
            ambient: materials.ambient[m],
            diffuse: materials.diffuse[m] * vertex_color,
            specular: materials.specular[m],
            shininess: materials.shininess[m],
        }
    }
}

/// Lambert's cosine `max(N·L, 0)` for unit `n` and `l`.
#[inline]
#[must_use]
pub fn diffuse(n: Vec3, l: Vec3) -> f32 {
    n.dot(l).max(0.0)
}

/// Phong's specular term `max(R·V, 0)ⁿ`, `R = 2(N·L)N − L`; zero when `N·L ≤ 0`.
/// All vectors unit length.
#[inline]
#[must_use]
pub fn phong_specular(n: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    let ndotl = n.dot(l);
    if ndotl <= 0.0 {
        return 0.0;
    }
    let r = n * (2.0 * ndotl) - l;
    r.dot(v).max(0.0).powf(shininess)
}

/// Blinn-Phong's specular term `max(N·H, 0)ⁿ`, `H = normalize(L + V)`; zero when `N·L ≤ 0`.
/// All vectors unit length.
#[inline]
#[must_use]
pub fn blinn_specular(n: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    if n.dot(l) <= 0.0 {
        return 0.0;
    }
    let h = (l + v).normalize_or_zero();
    n.dot(h).max(0.0).powf(shininess)
}

/// The distance fall-off factor `f_att(d)` of a positional light.
///
/// - `Attenuation::None`: 1.
/// - `Attenuation::InverseSquare`: `1/d²`.
/// - `Attenuation::Range(r)`: glTF `KHR_lights_punctual`, `clamp(1 − (d/r)⁴, 0, 1)/d²`; a range
///   that is not positive and finite is treated as infinite (plain `1/d²`), as glTF does for an
///   absent range.
///
/// `d²` is clamped below at `1e-8` so a light on the surface gives a large finite value, never
/// infinity or NaN.
#[inline]
#[must_use]
pub fn attenuation(att: Attenuation, d: f32) -> f32 {
    let d2 = (d * d).max(1e-8);
    match att {
        Attenuation::None => 1.0,
        Attenuation::InverseSquare => 1.0 / d2,
        Attenuation::Range(r) if r > 0.0 && r.is_finite() => {
            let q = d / r;
            let q2 = q * q;
            (1.0 - q2 * q2).clamp(0.0, 1.0) / d2
        }
        Attenuation::Range(_) => 1.0 / d2,
    }
}

/// Light arriving at a point from one light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incident {
    /// Unit vector from the point towards the light (`L`).
    pub to_light: Vec3,
    /// Intensity arriving: colour × intensity × attenuation × spot factor (linear RGB).
    pub intensity: Vec3,
}

/// What light `i` of `lights` delivers at world point `p`; `None` when it delivers nothing
/// (outside a spot's cone or flaps, beyond its range, or at the light's own position).
///
/// # Panics
/// If `i` is out of range.
#[inline]
#[must_use]
pub fn incident(lights: &Lights, i: usize, p: Vec3) -> Option<Incident> {
    let color = lights.color[i];
    match lights.kind[i] {
        LightKind::Directional => Some(Incident {
            to_light: -lights.direction[i],
            intensity: color,
        }),
        LightKind::Point => {
            let (l, d) = towards(lights.position[i], p)?;
            let f = attenuation(lights.attenuation[i], d);
            (f > 0.0).then_some(Incident {
                to_light: l,
                intensity: color * f,
            })
        }
        LightKind::Spot => {
            let (l, d) = towards(lights.position[i], p)?;
            let s = warn::spot_factor(lights, i, p, -l);
            if s <= 0.0 {
                return None;
            }
            let f = attenuation(lights.attenuation[i], d) * s;
            (f > 0.0).then_some(Incident {
                to_light: l,
                intensity: color * f,
            })
        }
    }
}

#[inline]
fn towards(light: Vec3, p: Vec3) -> Option<(Vec3, f32)> {
    let v = light - p;
    let d = v.length();
    (d > 0.0 && d.is_finite()).then(|| (v / d, d))
}

/// The full illumination model at a point: ambient plus the sum over every light of `lights`.
///
/// `n` is the unit shading normal (flip it towards the viewer first for double-sided surfaces),
/// `v` the unit direction to the viewer, `p` the world position.
#[must_use]
pub fn illuminate(
    lights: &Lights,
    r: &Reflectance,
    p: Vec3,
    n: Vec3,
    v: Vec3,
    lighting: Lighting,
) -> Vec3 {
    match lighting {
        Lighting::Phong => illuminate_with::<false>(lights, r, p, n, v),
        Lighting::Blinn => illuminate_with::<true>(lights, r, p, n, v),
    }
}

/// [`illuminate`] with the specular law fixed at compile time (`BLINN`): what the shading loops
/// call after matching [`Lighting`] once.
#[inline]
pub(crate) fn illuminate_with<const BLINN: bool>(
    lights: &Lights,
    r: &Reflectance,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let mut sum = r.ambient * lights.ambient;
    for i in 0..lights.len() {
        let Some(inc) = incident(lights, i, p) else {
            continue;
        };
        let l = inc.to_light;
        let ndotl = n.dot(l);
        if ndotl <= 0.0 {
            continue;
        }
        let spec = if BLINN {
            blinn_specular(n, l, v, r.shininess)
        } else {
            phong_specular(n, l, v, r.shininess)
        };
        sum += inc.intensity * (r.diffuse * ndotl + r.specular * spec);
    }
    sum
}

/// The largest exponent [`Exponent`] raises by repeated squaring; above it (or for a fractional
/// one), `powf`.
const MAX_INT_EXPONENT: f32 = 65_536.0;

/// An exponent (specular shininess, Warn concentration), classified once so the per-pixel power
/// avoids `powf` for the usual integer values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Exponent {
    /// A non-negative integer: repeated squaring.
    Int(u32),
    /// Anything else: `powf`.
    Real(f32),
}

impl Exponent {
    pub(crate) fn new(n: f32) -> Self {
        if (0.0..=MAX_INT_EXPONENT).contains(&n) && n.fract() == 0.0 {
            Exponent::Int(n as u32)
        } else {
            Exponent::Real(n)
        }
    }

    /// `x^n` for `x ≥ 0` (within a few ulps of `powf` for an integer `n`; `x^0 = 1`).
    #[inline]
    pub(crate) fn pow(self, x: f32) -> f32 {
        match self {
            Exponent::Int(mut n) => {
                let mut base = x;
                let mut acc = 1.0f32;
                while n > 0 {
                    if n & 1 == 1 {
                        acc *= base;
                    }
                    n >>= 1;
                    if n > 0 {
                        base *= base;
                    }
                }
                acc
            }
            Exponent::Real(n) => x.powf(n),
        }
    }

    /// [`Exponent::pow`] of every value of `x`, in place: the same products in the same order
    /// per value (so bit-identical to it), with the loop over the exponent's bits outside the
    /// loop over the values so the compiler vectorises the latter.
    #[inline(always)]
    pub(crate) fn pow_slice(self, x: &mut [f32]) {
        match self {
            Exponent::Int(1) => {
                // `1 · x`, exactly `x`.
            }
            Exponent::Int(n) => {
                let mut base = [0.0f32; 64];
                for x in x.chunks_mut(64) {
                    let base = &mut base[..x.len()];
                    base.copy_from_slice(x);
                    x.fill(1.0);
                    let mut n = n;
                    while n > 0 {
                        if n & 1 == 1 {
                            for (a, b) in x.iter_mut().zip(&*base) {
                                *a *= *b;
                            }
                        }
                        n >>= 1;
                        if n > 0 {
                            for b in base.iter_mut() {
                                *b *= *b;
                            }
                        }
                    }
                }
            }
            Exponent::Real(n) => {
                for x in x {
                    *x = x.powf(n);
                }
            }
        }
    }
}

/// A spot light's constants: cone cosines, flap frame, concentration.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Spot {
    aim: Vec3,
    /// `(cos outer, cos inner)`.
    cone: Option<(f32, f32)>,
    flaps: Option<(Flaps, (Vec3, Vec3, Vec3))>,
    /// `c`; `None` for `c = 0` (factor 1).
    concentration: Option<Exponent>,
}

/// One light of a frame with its per-frame constants computed once (what [`incident`] would
/// recompute per point): the same model, evaluated per pixel by the shading passes.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Prepared {
    /// Constant direction and intensity.
    Directional {
        /// `L`.
        to_light: Vec3,
        /// Colour × intensity.
        intensity: Vec3,
    },
    /// A point light, or a spot with its constants.
    Positional {
        position: Vec3,
        color: Vec3,
        attenuation: Attenuation,
        spot: Option<Spot>,
    },
}

impl Prepared {
    /// The lights of `lights`, prepared.
    pub(crate) fn all(lights: &Lights) -> Vec<Prepared> {
        (0..lights.len())
            .map(|i| match lights.kind[i] {
                LightKind::Directional => Prepared::Directional {
                    to_light: -lights.direction[i],
                    intensity: lights.color[i],
                },
                kind => Prepared::Positional {
                    position: lights.position[i],
                    color: lights.color[i],
                    attenuation: lights.attenuation[i],
                    spot: (kind == LightKind::Spot).then(|| Spot {
                        aim: lights.direction[i],
                        cone: lights.cone[i].map(|c| (c.outer.cos(), c.inner.cos())),
                        flaps: lights.flaps[i].map(|f| (f, lights.frame(i))),
                        concentration: (lights.warn_exponent[i] != 0.0)
                            .then(|| Exponent::new(lights.warn_exponent[i])),
                    }),
                },
            })
            .collect()
    }

    /// As [`incident`]: `(L, intensity)` arriving at `p`, with a zero intensity where
    /// [`incident`] gives `None` (such a light adds exactly nothing, so callers may skip it).
    /// The directional case is inlined into the pixel loop; the positional one is a call that
    /// returns in registers.
    #[inline(always)]
    pub(crate) fn incident(&self, p: Vec3) -> (Vec3, Vec3) {
        match self {
            Prepared::Directional {
                to_light,
                intensity,
            } => (*to_light, *intensity),
            Prepared::Positional { .. } => self.positional(p).unwrap_or((Vec3::ZERO, Vec3::ZERO)),
        }
    }

    #[inline(never)]
    fn positional(&self, p: Vec3) -> Option<(Vec3, Vec3)> {
        match *self {
            Prepared::Directional { .. } => None,
            Prepared::Positional {
                position,
                color,
                attenuation: att,
                spot,
            } => {
                let (l, d) = towards(position, p)?;
                let s = match &spot {
                    None => 1.0,
                    Some(s) => {
                        let f = s.factor(position, p, -l);
                        if f <= 0.0 {
                            return None;
                        }
                        f
                    }
                };
                let f = attenuation(att, d) * s;
                (f > 0.0).then_some((l, color * f))
            }
        }
    }
}

impl Spot {
    /// As [`warn::spot_factor`].
    #[inline]
    fn factor(&self, position: Vec3, p: Vec3, from_light: Vec3) -> f32 {
        if let Some((f, frame)) = &self.flaps
            && !warn::flaps_contain(f, position, *frame, p)
        {
            return 0.0;
        }
        let cos_gamma = self.aim.dot(from_light);
        let cone = match self.cone {
            Some((cos_outer, cos_inner)) => {
                if cos_gamma < cos_outer {
                    0.0
                } else if cos_gamma >= cos_inner || cos_inner <= cos_outer {
                    1.0
                } else {
                    warn::smoothstep(cos_outer, cos_inner, cos_gamma)
                }
            }
            None => 1.0,
        };
        if cone <= 0.0 {
            return 0.0;
        }
        match self.concentration {
            None => cone,
            Some(c) => cone * c.pow(cos_gamma.clamp(0.0, 1.0)),
        }
    }
}
