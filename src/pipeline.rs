//! The frame pipeline: the only place that chains passes (DESIGN.md).
//!
//! ```text
//! Scene ─geometry─▶ ScreenTriangles ─backface─▶ selection ─hsr─▶ VisibilityBuffer ─shade─▶ Image
//! ```
//!
//! A [`Frame`] owns every intermediate buffer, so rendering many frames allocates once.

use std::time::Instant;

use prism_core::geometry::{self, GeometryStats};
use prism_core::{Camera, Image, Scene, ScreenTriangles, VisibilityBuffer};
use prism_hsr::zbuffer::{self, ZBufferStats};
use prism_shade::ShadeConfig;

/// The hidden-surface algorithm a frame uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HsrAlgorithm {
    /// The depth buffer.
    #[default]
    ZBuffer,
}

impl HsrAlgorithm {
    /// Every algorithm, the reference first.
    pub const ALL: [HsrAlgorithm; 1] = [HsrAlgorithm::ZBuffer];

    /// The name used on the command line and in statistics.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            HsrAlgorithm::ZBuffer => "zbuffer",
        }
    }
}

/// How to render a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameConfig {
    /// The hidden-surface algorithm.
    pub hsr: HsrAlgorithm,
    /// Remove back faces (double-sided materials are always kept).
    pub cull_backfaces: bool,
    /// Shading options.
    pub shade: ShadeConfig,
}

impl FrameConfig {
    /// The default: z-buffer, back faces culled, flat shading.
    #[must_use]
    pub fn new() -> Self {
        FrameConfig { cull_backfaces: true, ..Default::default() }
    }
}

/// Milliseconds spent in each pass of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassTimes {
    /// Geometry stage.
    pub geometry: f64,
    /// Back-face selection.
    pub backface: f64,
    /// Hidden-surface removal.
    pub hsr: f64,
    /// Shading.
    pub shade: f64,
    /// The whole frame.
    pub frame: f64,
}

/// The algorithm-specific statistics of a frame.
#[derive(Clone, Debug, PartialEq)]
pub enum HsrStats {
    /// From the z-buffer.
    ZBuffer(ZBufferStats),
}

impl HsrStats {
    /// One JSON object.
    #[must_use]
    pub fn json(&self) -> String {
        match self {
            HsrStats::ZBuffer(s) => format!(
                "{{\"triangles\":{},\"fragments\":{},\"writes\":{}}}",
                s.triangles, s.fragments, s.writes
            ),
        }
    }
}

/// What a frame did.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameStats {
    /// Scene triangles.
    pub triangles: usize,
    /// Scene triangles that face the viewer (or are double-sided).
    pub triangles_front: usize,
    /// Screen rows that reach hidden-surface removal (front-facing, after clipping).
    pub triangles_clipped: usize,
    /// Geometry stage statistics.
    pub geometry: GeometryStats,
    /// Pixels some triangle covers.
    pub pixels_covered: usize,
    /// Per-pass times.
    pub ms: PassTimes,
    /// The algorithm's own statistics.
    pub hsr: HsrStats,
}

/// Every buffer of a frame, reused across frames.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The geometry stage's output.
    pub screen: ScreenTriangles,
    /// Rows of `screen` that hidden-surface removal sees.
    pub selection: Vec<u32>,
    /// The visibility buffer.
    pub vis: VisibilityBuffer,
    /// The shaded image (linear RGB).
    pub image: Image,
}

impl Frame {
    /// Buffers for a camera's frame size.
    #[must_use]
    pub fn new(camera: &Camera) -> Self {
        Frame {
            screen: ScreenTriangles::default(),
            selection: Vec::new(),
            vis: VisibilityBuffer::new(camera.size),
            image: Image::new(camera.size, glam::Vec3::ZERO),
        }
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Renders one frame of a validated scene into `frame`.
pub fn render(scene: &Scene, camera: &Camera, config: &FrameConfig, frame: &mut Frame) -> FrameStats {
    let start = Instant::now();
    let mut ms = PassTimes::default();

    let t = Instant::now();
    let geometry = geometry::transform_into(scene, camera, &mut frame.screen);
    ms.geometry = ms_since(t);

    let t = Instant::now();
    let front = front_facing(scene, camera);
    let triangles_front = front.iter().filter(|&&f| f).count();
    frame.selection.clear();
    frame.selection.extend((0..frame.screen.len() as u32).filter(|&row| {
        !config.cull_backfaces || front[frame.screen.source[row as usize].index()]
    }));
    ms.backface = ms_since(t);

    let t = Instant::now();
    let hsr = match config.hsr {
        HsrAlgorithm::ZBuffer => {
            HsrStats::ZBuffer(zbuffer::render_into(&frame.screen, &frame.selection, &mut frame.vis))
        }
    };
    ms.hsr = ms_since(t);

    let t = Instant::now();
    prism_shade::shade_into(scene, &frame.screen, &frame.vis, camera, &config.shade, &mut frame.image);
    ms.shade = ms_since(t);
    ms.frame = ms_since(start);

    FrameStats {
        triangles: scene.triangles.len(),
        triangles_front,
        triangles_clipped: frame.selection.len(),
        geometry,
        pixels_covered: frame.vis.covered(),
        ms,
        hsr,
    }
}

/// Object-space facing of every scene triangle (placeholder until `prism_hsr::backface` lands).
fn front_facing(scene: &Scene, camera: &Camera) -> Vec<bool> {
    (0..scene.triangles.len())
        .map(|i| {
            if scene.triangles.double_sided[i] {
                return true;
            }
            let [a, b, c] = scene.triangle_positions(i);
            let n = (b - a).cross(c - b);
            n.dot(camera.to_viewer(a)) >= 0.0
        })
        .collect()
}
