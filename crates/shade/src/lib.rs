//! `prism-shade`: illumination models, shading algorithms and halftoning for Prism.
//!
//! Shading runs after visibility, once per visible pixel (deferred), over a
//! [`prism_core::VisibilityBuffer`] filled by any hidden-surface algorithm, and writes linear RGB
//! into an [`Image`], its exact 8-bit sRGB encoding, or both ([`Target`], [`shade_to`]): with an
//! 8-bit target each band of rows is encoded as it is shaded, so a displayable frame never
//! writes its linear planes to memory.
//!
//! - [`light`]: the illumination model as pure functions — ambient, Lambert diffuse, Phong and
//!   Blinn-Phong specular, attenuation, the sum over lights ([`light::illuminate`]).
//! - [`warn`]: Warn's studio spotlight — `cosᶜγ` concentration, cone with a soft edge, flaps.
//! - [`shade_into`] with [`Shading`]: flat (face normal, once per triangle), Gouraud (model per
//!   vertex, colours interpolated) and Phong (normals interpolated, model per pixel).
//! - [`halftone`]: clustered-dot AM screens, Bayer ordered dither, error diffusion, blue noise;
//!   one ink or CMY/CMYK separations; a filtered-PSNR quality measure.
//!
//! # Shading algorithms
//! - **Flat**: the face normal (from the triangle's positions, not the vertex normals) and the
//!   model evaluated once at the centroid, with the vertex colours averaged; cached per screen
//!   row when the pixel pass first meets the row.
//! - **Gouraud**: the model is evaluated per *(vertex, material, side)* key — a vertex shared by
//!   triangles of different materials gets one evaluation per material, and a vertex of a
//!   double-sided triangle seen from its back one with the flipped normal. The distinct keys of
//!   the visible triangles' corners are numbered in one pass (for a one-material mesh: one
//!   evaluation per visible vertex; hidden vertices cost nothing), evaluated in parallel, and
//!   the colours interpolated per pixel with the source triangle's perspective-correct weights.
//! - **Phong**: positions, vertex normals and vertex colours interpolated perspective-correctly,
//!   the normal renormalised, the model evaluated per pixel.
//!
//! Double-sided triangles seen from the back have their normals flipped towards the viewer
//! before lighting (decided by the face normal against the view direction, which is exact for a
//! plane); single-sided ones are lit as they are (so a visible back face gets only ambient light).
//!
//! Shading is parallel over bands of rows with rayon and bit-identical for any thread count:
//! every pixel depends only on its own visibility entry and on per-row values that are pure
//! functions of the row (cached per thread, see `frame::RowCache`). Per pixel the
//! perspective-correct values come from planes set up once per screen row — for Gouraud the
//! source triangle's weights (three plane evaluations and a reciprocal), for Phong each
//! interpolated component's own numerator plane over a shared denominator — and runs of
//! background pixels are plain fills. Phong shading gathers each scanline's covered pixels into
//! columns and lights them with vectorised loops (see the `phong` module).
//!
//! ```
//! use glam::Vec3;
//! use prism_core::{geometry, procedural, Camera, FrameSize, Image, Projection, SceneBuilder};
//! use prism_core::raster::TriangleSetup;
//! use prism_core::VisibilityBuffer;
//! use prism_shade::{shade_into, Lighting, ShadeConfig, Shading};
//!
//! let mut builder = SceneBuilder::new();
//! let grey = builder.material(Vec3::ZERO, Vec3::splat(0.8), Vec3::ZERO, 1.0);
//! builder.add_mesh(&procedural::uv_sphere(Vec3::ZERO, 1.0, 16, 32), grey, false);
//! builder.lights().push_directional(Vec3::NEG_Z, Vec3::ONE);
//! let scene = builder.build().unwrap();
//!
//! let size = FrameSize::new(32, 32).unwrap();
//! let camera = Camera::fit_from(&scene.bounds().unwrap(), Vec3::Z, Projection::parallel_default(), size);
//! let screen = geometry::transform(&scene, &camera);
//!
//! // A tiny z-buffer (prism-hsr has the real ones).
//! let mut vis = VisibilityBuffer::new(size);
//! for row in 0..screen.len() {
//!     let Some(s) = TriangleSetup::new(&screen, row) else { continue };
//!     for y in s.bbox.y0..s.bbox.y1 {
//!         for x in s.bbox.x0..s.bbox.x1 {
//!             if s.covers(x, y) {
//!                 vis.test_and_set((y * 32 + x) as usize, row as u32, s.depth_at(x, y));
//!             }
//!         }
//!     }
//! }
//!
//! let config = ShadeConfig { shading: Shading::Phong, lighting: Lighting::Blinn, ..ShadeConfig::default() };
//! let mut image = Image::new(size, Vec3::ZERO);
//! shade_into(&scene, &screen, &vis, &camera, &config, &mut image);
//! // The sphere's centre faces the light head-on: Kd · I.
//! let centre = image.get(16 * 32 + 16);
//! assert!((centre.x - 0.8).abs() < 0.01);
//! ```
#![forbid(unsafe_code)]

mod flat;
mod frame;
mod gouraud;
pub mod halftone;
pub mod light;
mod phong;
pub mod warn;

use glam::Vec3;
use prism_core::{Camera, Image, Scene, ScreenTriangles, VisibilityBuffer};

pub use light::{Lighting, Reflectance, illuminate};

/// The shading algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Shading {
    /// One colour per triangle from its face normal, evaluated at the centroid.
    #[default]
    Flat,
    /// The model evaluated per vertex with the vertex normals; colours interpolated.
    Gouraud,
    /// Normals and positions interpolated and renormalised; the model evaluated per pixel.
    Phong,
}

/// Options for [`shade_into`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadeConfig {
    /// The shading algorithm.
    pub shading: Shading,
    /// The specular law of the illumination model.
    pub lighting: Lighting,
    /// Colour of pixels no triangle covers (linear RGB).
    pub background: Vec3,
    /// Use rayon's current thread pool (the result is bit-identical either way).
    pub parallel: bool,
}

impl Default for ShadeConfig {
    fn default() -> Self {
        ShadeConfig {
            shading: Shading::Flat,
            lighting: Lighting::Phong,
            background: Vec3::new(0.05, 0.06, 0.08),
            parallel: true,
        }
    }
}

/// Where a shading pass writes.
///
/// A displayable frame needs only the 8-bit picture: with [`Target::Srgb8`] each band of rows
/// is shaded and its colours encoded straight into the 8-bit buffer (the background as a
/// repeated code, covered pixels a scanline batch at a time), so no linear plane (12 bytes a
/// pixel) is ever written to memory or read back. Keep the linear image
/// ([`Target::Linear`] or [`Target::Both`]) for whatever works on it afterwards: halftoning,
/// overlays, colour measurements.
#[derive(Debug)]
pub enum Target<'a> {
    /// The linear image (resized to the visibility buffer first).
    Linear(&'a mut Image),
    /// Interleaved 8-bit sRGB only, `3 · width · height` bytes: each pixel the exact code of its
    /// linear colour ([`prism_color::rgb::linear_to_srgb8`]).
    Srgb8(&'a mut [u8]),
    /// The linear image and its 8-bit encoding.
    Both(&'a mut Image, &'a mut [u8]),
}

impl<'a> Target<'a> {
    fn into_parts(self) -> (Option<&'a mut Image>, Option<&'a mut [u8]>) {
        match self {
            Target::Linear(image) => (Some(image), None),
            Target::Srgb8(out) => (None, Some(out)),
            Target::Both(image, out) => (Some(image), Some(out)),
        }
    }
}

/// Shades every visible pixel of `vis` into `image` (resized to `vis` first); the background
/// where nothing is visible. [`shade_to`] with [`Target::Linear`].
///
/// `screen` must be the table `vis` was rendered from and `scene` the scene `screen` came from
/// (validated, see [`Scene::validate`]); `camera` is the camera of the frame.
///
/// # Panics
/// If a visibility id is not a row of `screen`, or a row's source is not a triangle of `scene`.
pub fn shade_into(
    scene: &Scene,
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    camera: &Camera,
    config: &ShadeConfig,
    image: &mut Image,
) {
    shade_to(scene, screen, vis, camera, config, Target::Linear(image));
}

/// Shades every pixel of `vis` into `target`: the linear image (resized to `vis` first), its
/// exact 8-bit sRGB encoding, or both. The pixels are the same whichever target and thread
/// count: an 8-bit target holds exactly the codes of the linear image [`shade_into`] writes.
///
/// Inputs as [`shade_into`]. Returns the number of pixels some triangle covers (those with a
/// visibility id: [`VisibilityBuffer::covered`], counted on the way).
///
/// # Panics
/// As [`shade_into`], and if an 8-bit target is not `3 · width · height` bytes.
pub fn shade_to(
    scene: &Scene,
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    camera: &Camera,
    config: &ShadeConfig,
    mut target: Target<'_>,
) -> usize {
    if let Target::Linear(image) | Target::Both(image, _) = &mut target
        && image.size() != vis.size()
    {
        image.clear(vis.size(), config.background);
    }
    // Every pass below writes every pixel (the background where nothing is visible), in parallel.
    match config.lighting {
        Lighting::Phong => shade_with::<false>(scene, screen, vis, camera, config, target),
        Lighting::Blinn => shade_with::<true>(scene, screen, vis, camera, config, target),
    }
}

/// [`shade_into`] into a new image.
#[must_use]
pub fn shade(
    scene: &Scene,
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    camera: &Camera,
    config: &ShadeConfig,
) -> Image {
    let mut image = Image::new(vis.size(), config.background);
    shade_into(scene, screen, vis, camera, config, &mut image);
    image
}

fn shade_with<const BLINN: bool>(
    scene: &Scene,
    screen: &ScreenTriangles,
    vis: &VisibilityBuffer,
    camera: &Camera,
    config: &ShadeConfig,
    target: Target<'_>,
) -> usize {
    let parallel = config.parallel;
    let viewer = frame::Viewer::new(camera);
    let bg = config.background;
    if config.shading == Shading::Phong {
        return phong::Pass::new(scene, screen, viewer).shade::<BLINN>(vis, target, parallel, bg);
    }
    match config.shading {
        Shading::Flat => frame::shade_rows(
            vis,
            target,
            parallel,
            bg,
            |row| {
                let xy = screen.xy[row];
                (prism_core::raster::orient2d(xy[0], xy[1], xy[2]) != 0).then(|| {
                    flat::triangle_color::<BLINN>(scene, &viewer, screen.source[row].index())
                })
            },
            |&c, _, _, _| c,
        ),
        Shading::Gouraud | Shading::Phong => {
            let triangles = frame::visible_triangles(screen, vis, parallel);
            let corners = gouraud::corner_colors::<BLINN>(scene, &triangles, &viewer, parallel);
            frame::shade_rows(
                vis,
                target,
                parallel,
                bg,
                |row| {
                    let w = frame::RowWeights::new(screen, row)?;
                    Some((w, corners[screen.source[row].index()]))
                },
                |(w, [a, b, c]), x, y, row| {
                    let w = w.at_or_reference(screen, row, x, y);
                    *a * w.x + *b * w.y + *c * w.z
                },
            )
        }
    }
}
