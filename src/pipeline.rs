//! The frame pipeline: the only place that chains passes (DESIGN.md).
//!
//! ```text
//! Scene ─geometry─▶ ScreenTriangles ─backface─▶ selection ─hsr─▶ VisibilityBuffer
//!       ─shade + encode─▶ 8-bit sRGB (and, when asked, the linear Image)
//! ```
//!
//! With object-space culling (the default) the back-face pass runs first, over the scene's
//! triangles, and the geometry stage transforms only the kept ones
//! ([`FrameConfig::cull_before_geometry`]); the selection is then every row.
//!
//! The last stage shades and encodes to interleaved 8-bit sRGB ([`Frame::rgb8`], exact to the
//! code), so a frame ends with what a display or a PNG takes. The encode is fused into the
//! shading pass band by band ([`prism_shade::Target`]): each band's colours are encoded as they
//! are shaded, straight into [`Frame::rgb8`], so the linear planes (12 bytes a pixel) are
//! written only when [`FrameConfig::linear`] asks for them.
//!
//! A [`Frame`] owns every intermediate buffer, so rendering many frames allocates once. The
//! hidden-surface algorithm is picked with an enum matched once per frame, outside every loop.
//!
//! The geometry stage runs in parallel here ([`transform_parallel`]), since prism-core stays free
//! of rayon: the vertices are projected in chunks ([`geometry::project_vertices`]), the triangle
//! table is cut into one range per thread (at least [`GEOMETRY_CHUNK`] triangles each) run as
//! rayon tasks ([`geometry::transform_projected_into`]), and the ranges' tables are concatenated
//! in order (the first range is written in place) — so the screen table is identical, row for
//! row, to the sequential [`geometry::transform_into`] for any thread count.

use std::time::Instant;

use prism_core::geometry::{self, GeometryStats, ProjectedVertex};
use prism_core::{Camera, Image, Scene, ScreenTriangles, VisibilityBuffer};
use prism_hsr::backface::{self, BackfaceConfig, BackfaceMethod, BackfaceStats, Selection};
use prism_hsr::painter::{self, PainterConfig, PainterOutput};
use prism_hsr::raycast::{self, RaycastConfig};
use prism_hsr::warnock::{self, FinalWindow, WarnockConfig};
use prism_hsr::zbuffer;
use prism_shade::ShadeConfig;
use rayon::prelude::*;

/// The least scene triangles per task of the parallel geometry stage.
pub const GEOMETRY_CHUNK: usize = 8192;
/// Scene vertices per task of the parallel vertex projection.
const VERTEX_CHUNK: usize = 8192;

/// Buffers of the parallel geometry stage, reused across frames.
#[derive(Clone, Debug, Default)]
pub struct GeometryScratch {
    projected: Vec<ProjectedVertex>,
    parts: Vec<ScreenTriangles>,
}

/// The geometry stage on rayon's current pool into `out` (cleared first): exactly the table and
/// statistics of [`geometry::transform_into`], whatever the thread count.
///
/// # Panics
/// If the scene is not valid.
pub fn transform_parallel(
    scene: &Scene,
    camera: &Camera,
    scratch: &mut GeometryScratch,
    out: &mut ScreenTriangles,
) -> GeometryStats {
    transform_parallel_kept(scene, camera, None, scratch, out)
}

/// [`transform_parallel`] for the scene triangles listed in `keep` (ascending; all when
/// `None`): exactly the table of [`geometry::transform_projected_list_into`] over the list,
/// whatever the thread count, with the unlisted triangles counted as skipped.
///
/// # Panics
/// If the scene is not valid, or a listed triangle is out of range.
pub fn transform_parallel_kept(
    scene: &Scene,
    camera: &Camera,
    keep: Option<&[u32]>,
    scratch: &mut GeometryScratch,
    out: &mut ScreenTriangles,
) -> GeometryStats {
    project_parallel(scene, camera, scratch);
    transform_projected_kept(scene, camera, keep, scratch, out)
}

/// The first step of [`transform_parallel_kept`]: every scene vertex projected into `scratch`,
/// in parallel. It needs no selection, so [`prepare`] runs it beside back-face culling.
fn project_parallel(scene: &Scene, camera: &Camera, scratch: &mut GeometryScratch) {
    let positions = &scene.vertices.position;
    let projected = &mut scratch.projected;
    projected.resize(positions.len(), ProjectedVertex::default());
    projected
        .par_chunks_mut(VERTEX_CHUNK)
        .zip(positions.par_chunks(VERTEX_CHUNK))
        .for_each(|(o, p)| geometry::project_vertices(p, camera, o));
}

/// The rest of [`transform_parallel_kept`], after [`project_parallel`] filled `scratch`.
fn transform_projected_kept(
    scene: &Scene,
    camera: &Camera,
    keep: Option<&[u32]>,
    scratch: &mut GeometryScratch,
    out: &mut ScreenTriangles,
) -> GeometryStats {
    let projected = &scratch.projected;
    // Ranges of the scene's triangles, or of the list.
    let run = |range: std::ops::Range<usize>, out: &mut ScreenTriangles| match keep {
        Some(keep) => {
            geometry::transform_projected_list_into(scene, camera, projected, &keep[range], out)
        }
        None => geometry::transform_projected_into(scene, camera, projected, range, out),
    };
    // One range per thread (the table does not depend on the split: ranges concatenate to the
    // whole), the first written straight into `out` so only the others are copied.
    let count = keep.map_or(scene.triangles.len(), <[u32]>::len);
    let n = rayon::current_num_threads()
        .min(count.div_ceil(GEOMETRY_CHUNK))
        .max(1);
    let len = count.div_ceil(n);
    if scratch.parts.len() < n - 1 {
        scratch.parts.resize_with(n - 1, ScreenTriangles::default);
    }
    let parts = &mut scratch.parts[..n - 1];
    let first = || run(0..len.min(count), out);
    let rest = || {
        let mut v = Vec::with_capacity(n - 1);
        parts
            .par_iter_mut()
            .enumerate()
            .map(|(k, part)| run((k + 1) * len..((k + 2) * len).min(count), part))
            .collect_into_vec(&mut v);
        v
    };
    let (mut stats, others) = rayon::join(first, rest);
    for s in &others {
        stats.add(s);
    }
    stats.skipped = scene.triangles.len() - count;
    // Append the other ranges, the columns copied in parallel (the copy is memory-bound).
    let parts = &*parts;
    let base = out.len();
    let ScreenTriangles {
        source,
        xy,
        z,
        inv_w,
        bary,
        ..
    } = out;
    rayon::join(
        || {
            // Only the parts with clipped rows have weights; the rows before theirs get the
            // identity's.
            let mut start = base;
            for p in parts {
                geometry::append_bary(bary, start, &p.bary);
                start += p.len();
            }
        },
        || {
            rayon::join(
                || append(xy, parts, |p| &p.xy),
                || {
                    append(z, parts, |p| &p.z);
                    append(inv_w, parts, |p| &p.inv_w);
                    append(source, parts, |p| &p.source);
                },
            )
        },
    );
    stats
}

/// Appends column `col` of every part to `dst`, in order.
fn append<T: Copy>(
    dst: &mut Vec<T>,
    parts: &[ScreenTriangles],
    col: impl Fn(&ScreenTriangles) -> &Vec<T>,
) {
    dst.reserve(parts.iter().map(|p| col(p).len()).sum());
    for p in parts {
        dst.extend_from_slice(col(p));
    }
}

/// The hidden-surface algorithm a frame uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HsrAlgorithm {
    /// The depth buffer (the reference).
    #[default]
    ZBuffer,
    /// Depth sort with Newell's tests and splitting.
    Painter,
    /// Warnock's area subdivision with BVH candidate queries.
    Warnock,
    /// Warnock's area subdivision passing candidate lists down (the classic form).
    WarnockList,
    /// One primary ray per pixel against a world-space BVH.
    Raycast,
}

impl HsrAlgorithm {
    /// Every algorithm, the reference first.
    pub const ALL: [HsrAlgorithm; 5] = [
        HsrAlgorithm::ZBuffer,
        HsrAlgorithm::Painter,
        HsrAlgorithm::Warnock,
        HsrAlgorithm::WarnockList,
        HsrAlgorithm::Raycast,
    ];

    /// The name used on the command line and in statistics.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            HsrAlgorithm::ZBuffer => "zbuffer",
            HsrAlgorithm::Painter => "painter",
            HsrAlgorithm::Warnock => "warnock",
            HsrAlgorithm::WarnockList => "warnock-list",
            HsrAlgorithm::Raycast => "raycast",
        }
    }

    /// The visibility contract this algorithm is held to against the z-buffer.
    #[must_use]
    pub fn contract(self) -> prism_hsr::agreement::ContractKind {
        use prism_hsr::agreement::ContractKind;
        match self {
            HsrAlgorithm::ZBuffer | HsrAlgorithm::Warnock | HsrAlgorithm::WarnockList => {
                ContractKind::Exact
            }
            HsrAlgorithm::Painter => ContractKind::Painter,
            HsrAlgorithm::Raycast => ContractKind::Raycast,
        }
    }
}

/// How to render a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameConfig {
    /// The hidden-surface algorithm.
    pub hsr: HsrAlgorithm,
    /// Back-face selection (double-sided materials are always kept).
    pub backface: BackfaceConfig,
    /// Shading options.
    pub shade: ShadeConfig,
    /// Keep what overlays need: Warnock's final windows, the painter's order, the culled rows.
    pub record_overlay: bool,
    /// Cull back faces before the geometry stage when that gives the same rows to hidden-surface
    /// removal: object-space culling ([`BackfaceConfig::method`]) on, and no overlay recorded
    /// (the culled-rows overlay draws the culled triangles, so they must be transformed). The
    /// geometry stage then skips the culled triangles instead of transforming them and the
    /// selection is every row. The picture, the visible triangle and the depth of every pixel
    /// are the same either way (the rows are the same triangles in the same order, so ties break
    /// the same); the row numbers, and the back-face statistics (over scene triangles instead of
    /// screen rows), differ.
    pub cull_before_geometry: bool,
    /// Also write the linear image into [`Frame::image`] (for halftoning, overlays or colour
    /// measurements); without it the frame writes only [`Frame::rgb8`], which is faster.
    pub linear: bool,
    /// Keep the pool's other rayon workers from sleeping between the frame's parallel steps
    /// ([`crate::awake::keep_awake`]: they wait in a steal loop until the frame ends, or until
    /// they have found nothing to do for [`crate::awake::IDLE_LIMIT`]). Frames are faster
    /// where waking a sleeping worker is slow; turn it off to leave the cores idle between
    /// steps. The output is the same either way.
    pub keep_awake: bool,
    /// Also keep the depth of every pixel in [`Frame::vis`] (for a depth image, or to compare
    /// the algorithms' buffers). Without it (the default) the z-buffer tests depths in
    /// per-thread band buffers that stay in the cache (on one thread, in one frame-sized buffer
    /// it keeps) and leaves `vis.depth` empty, which is faster (the picture and the ids are the
    /// same bits); the other algorithms fill the depths either way.
    pub keep_depth: bool,
}

impl Default for FrameConfig {
    fn default() -> Self {
        FrameConfig {
            hsr: HsrAlgorithm::ZBuffer,
            backface: BackfaceConfig::default(),
            shade: ShadeConfig::default(),
            record_overlay: false,
            cull_before_geometry: true,
            linear: false,
            keep_awake: true,
            keep_depth: false,
        }
    }
}

impl FrameConfig {
    /// The default: z-buffer, back faces culled in object space, default shading.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The default with another hidden-surface algorithm.
    #[must_use]
    pub fn with_hsr(hsr: HsrAlgorithm) -> Self {
        FrameConfig {
            hsr,
            ..Self::default()
        }
    }
}

/// Milliseconds spent in each pass of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassTimes {
    /// Geometry stage. When back faces are culled before it, its vertex projection runs beside
    /// the culling, in a `rayon::join`: `backface` and the projection's part of `geometry` are
    /// then the wall times of the join's two sides, which overlap (and either side may run
    /// some of the other's chunks while it waits), so `geometry + backface` exceeds the wall
    /// time the two took; `frame` is the figure to trust for the whole.
    pub geometry: f64,
    /// Back-face selection.
    pub backface: f64,
    /// Hidden-surface removal.
    pub hsr: f64,
    /// Shading, and the 8-bit sRGB encode fused into it.
    pub shade: f64,
    /// The whole frame.
    pub frame: f64,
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
    /// Geometry stage statistics. When back faces were culled before the stage
    /// ([`FrameConfig::cull_before_geometry`]) they count only the kept triangles (`input`),
    /// with the culled ones in `skipped`; otherwise every scene triangle.
    pub geometry: GeometryStats,
    /// Back-face statistics: over the scene triangles when they were culled before the geometry
    /// stage ([`FrameConfig::cull_before_geometry`]), else over the screen rows.
    pub backface: BackfaceStats,
    /// Pixels some triangle covers.
    pub pixels_covered: usize,
    /// Per-pass times.
    pub ms: PassTimes,
    /// The algorithm's own statistics as one JSON object.
    pub hsr_json: String,
}

/// Data for the overlays, filled when [`FrameConfig::record_overlay`] is set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OverlayData {
    /// Warnock's final windows and their decisions.
    pub windows: Vec<FinalWindow>,
    /// The painter's paint order.
    pub order: PainterOutput,
    /// Screen rows that back-face removal dropped.
    pub culled: Vec<u32>,
}

/// Every buffer of a frame, reused across frames.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The geometry stage's output.
    pub screen: ScreenTriangles,
    /// Rows of `screen` that hidden-surface removal sees.
    pub selection: Selection,
    /// The visibility buffer; its depths only where [`FrameConfig::keep_depth`] asked for them
    /// or the algorithm is not the z-buffer ([`VisibilityBuffer::has_depth`]).
    pub vis: VisibilityBuffer,
    /// The shaded image in linear RGB, written only by frames rendered with
    /// [`FrameConfig::linear`] (otherwise it keeps what an earlier frame left, 1 × 1 at first).
    pub image: Image,
    /// The shaded image as interleaved 8-bit sRGB (`3 · width · height` bytes), written by the
    /// last stage of [`render`].
    pub rgb8: Vec<u8>,
    /// Overlay data (empty unless recorded).
    pub overlay: OverlayData,
    /// Buffers of the parallel geometry stage.
    geometry: GeometryScratch,
    /// Object-space facing flags per scene triangle and the kept triangles (culling before
    /// geometry).
    facing: Vec<u8>,
    keep: Vec<u32>,
    /// Whether the last [`prepare`] culled before the geometry stage.
    culled_early: bool,
}

impl Frame {
    /// Buffers for a camera's frame size.
    #[must_use]
    pub fn new(camera: &Camera) -> Self {
        Frame {
            screen: ScreenTriangles::default(),
            selection: Selection::default(),
            vis: VisibilityBuffer::new(camera.size),
            image: Image::new(prism_core::FrameSize::MIN, glam::Vec3::ZERO),
            rgb8: Vec::new(),
            overlay: OverlayData::default(),
            geometry: GeometryScratch::default(),
            facing: Vec::new(),
            keep: Vec::new(),
            culled_early: false,
        }
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Runs the geometry stage and back-face selection into `frame` (the part every algorithm
/// shares): back faces culled in object space before the geometry stage when
/// [`FrameConfig::cull_before_geometry`] allows it, else selected from the screen rows after it.
/// Returns the geometry statistics and the two stages' milliseconds.
pub fn prepare(
    scene: &Scene,
    camera: &Camera,
    config: &FrameConfig,
    frame: &mut Frame,
) -> (GeometryStats, f64, f64) {
    let early = config.cull_before_geometry
        && config.backface.cull
        && config.backface.method == BackfaceMethod::ObjectSpace
        && !config.record_overlay;
    frame.culled_early = early;
    if early {
        // The vertex projection needs no selection: it runs beside the culling, filling the
        // threads' gaps between the culling's steps. Each side's wall time is kept (they
        // overlap: see `PassTimes::geometry`).
        let ((stats, backface_ms), project_ms) = rayon::join(
            || {
                let t = Instant::now();
                let s =
                    backface::keep_scene_into(scene, camera, &mut frame.facing, &mut frame.keep);
                (s, ms_since(t))
            },
            || {
                let t = Instant::now();
                project_parallel(scene, camera, &mut frame.geometry);
                ms_since(t)
            },
        );
        let t = Instant::now();
        let geometry = transform_projected_kept(
            scene,
            camera,
            Some(&frame.keep),
            &mut frame.geometry,
            &mut frame.screen,
        );
        let rows = &mut frame.selection.rows;
        rows.clear();
        rows.extend(0..frame.screen.len() as u32);
        frame.selection.stats = stats;
        return (geometry, project_ms + ms_since(t), backface_ms);
    }
    let t = Instant::now();
    let geometry = transform_parallel(scene, camera, &mut frame.geometry, &mut frame.screen);
    let geometry_ms = ms_since(t);
    let t = Instant::now();
    backface::select_into(
        scene,
        camera,
        &frame.screen,
        &config.backface,
        &mut frame.selection,
    );
    let backface_ms = ms_since(t);
    (geometry, geometry_ms, backface_ms)
}

/// Runs one hidden-surface algorithm over the prepared frame; returns its statistics as JSON.
pub fn visibility(
    scene: &Scene,
    camera: &Camera,
    config: &FrameConfig,
    frame: &mut Frame,
) -> String {
    let rows = &frame.selection.rows;
    let screen = &frame.screen;
    let vis = &mut frame.vis;
    match config.hsr {
        HsrAlgorithm::ZBuffer => {
            let zc = zbuffer::ZBufferConfig {
                keep_depth: config.keep_depth,
                ..zbuffer::ZBufferConfig::default()
            };
            zbuffer::render_with(screen, rows, vis, &zc).json()
        }
        HsrAlgorithm::Painter => {
            let stats = painter::render_ordered_into(
                screen,
                rows,
                vis,
                &PainterConfig::default(),
                &mut frame.overlay.order,
            );
            stats.json()
        }
        HsrAlgorithm::Warnock | HsrAlgorithm::WarnockList => {
            let mut wc = if config.hsr == HsrAlgorithm::Warnock {
                WarnockConfig::default()
            } else {
                WarnockConfig::list()
            };
            wc.record_windows = config.record_overlay;
            let mut stats = warnock::render_into(screen, rows, vis, &wc);
            frame.overlay.windows = std::mem::take(&mut stats.windows);
            stats.json()
        }
        HsrAlgorithm::Raycast => {
            raycast::render_into(scene, camera, screen, rows, vis, &RaycastConfig::default()).json()
        }
    }
}

/// Renders one frame of a validated scene into `frame`, on rayon's current pool (the global
/// one when called from outside every pool; the frame then runs on one of its workers).
pub fn render(
    scene: &Scene,
    camera: &Camera,
    config: &FrameConfig,
    frame: &mut Frame,
) -> FrameStats {
    // The frame runs on a worker of the current pool (`rayon::scope` moves it there when called
    // from outside one, and runs it in place on a worker): from another thread, each of the
    // frame's parallel steps would be handed to the pool and waited for on its own.
    rayon::scope(|_| {
        if config.keep_awake {
            crate::awake::keep_awake(|| render_frame(scene, camera, config, frame))
        } else {
            render_frame(scene, camera, config, frame)
        }
    })
}

/// [`render`] without [`FrameConfig::keep_awake`].
fn render_frame(
    scene: &Scene,
    camera: &Camera,
    config: &FrameConfig,
    frame: &mut Frame,
) -> FrameStats {
    let start = Instant::now();
    let mut ms = PassTimes::default();
    let (geometry, geometry_ms, backface_ms) = prepare(scene, camera, config, frame);
    ms.geometry = geometry_ms;
    ms.backface = backface_ms;

    let t = Instant::now();
    let hsr_json = visibility(scene, camera, config, frame);
    ms.hsr = ms_since(t);

    let t = Instant::now();
    frame.rgb8.resize(3 * frame.vis.id.len(), 0);
    let target = if config.linear {
        prism_shade::Target::Both(&mut frame.image, &mut frame.rgb8)
    } else {
        prism_shade::Target::Srgb8(&mut frame.rgb8)
    };
    let covered = prism_shade::shade_to(
        scene,
        &frame.screen,
        &frame.vis,
        camera,
        &config.shade,
        target,
    );
    ms.shade = ms_since(t);
    ms.frame = ms_since(start);

    if config.record_overlay {
        let kept = &frame.selection.rows;
        frame.overlay.culled.clear();
        let mut k = 0;
        for row in 0..frame.screen.len() as u32 {
            if k < kept.len() && kept[k] == row {
                k += 1;
            } else {
                frame.overlay.culled.push(row);
            }
        }
    }

    // Culled early, the selection's statistics are already over the scene triangles.
    let front = if frame.culled_early {
        frame.selection.stats
    } else {
        backface::scene_stats(scene, camera)
    };
    FrameStats {
        triangles: scene.triangles.len(),
        triangles_front: front.front + front.double_sided_kept,
        triangles_clipped: frame.selection.rows.len(),
        geometry,
        backface: frame.selection.stats,
        pixels_covered: covered,
        ms,
        hsr_json,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use prism_core::procedural;
    use prism_core::{FrameSize, Projection, SceneBuilder};

    fn scene() -> Scene {
        let mut b = SceneBuilder::new();
        let m = b.material_diffuse(Vec3::ONE);
        // 2·120² = 28 800 triangles: several geometry chunks.
        b.add_mesh(&procedural::wavy_field(120, 4.0, 0.3), m, false);
        b.add_mesh(&procedural::sphere_cloud(20, 2.0, 0.5, 8, 16, 3), m, false);
        b.build().unwrap()
    }

    /// A camera fitted to the scene, and one inside the field looking across it (near-plane and
    /// guard-band clipping).
    fn cameras(scene: &Scene, size: FrameSize) -> [Camera; 2] {
        [
            Camera::fit(
                &scene.bounds().unwrap(),
                Projection::perspective_default(),
                size,
            ),
            Camera::look_at(
                Vec3::new(0.3, 0.2, 0.4),
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::Y,
                Projection::perspective_default(),
                size,
            ),
        ]
    }

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    /// The parallel geometry stage and range concatenation give the sequential table exactly,
    /// with cameras that clip against the near plane and the guard band.
    #[test]
    fn parallel_geometry_is_the_sequential_table() {
        let scene = scene();
        let size = FrameSize::new(301, 199).unwrap();
        let cameras = cameras(&scene, size);
        for camera in &cameras {
            let mut reference = ScreenTriangles::default();
            let rs = geometry::transform_into(&scene, camera, &mut reference);
            assert!(rs.clipped > 0 || camera == &cameras[0]);
            // (Three and four threads: more ranges, some with clipped rows and some without.)
            for threads in [1, 2, 3, 4] {
                let mut scratch = GeometryScratch::default();
                let mut out = ScreenTriangles::default();
                for _ in 0..2 {
                    let s = pool(threads)
                        .install(|| transform_parallel(&scene, camera, &mut scratch, &mut out));
                    assert_eq!(s, rs, "{threads} threads: stats");
                    assert_eq!(out, reference, "{threads} threads: table");
                    // The weights column too, as written (up to the last clipped row).
                    assert_eq!(out.bary, reference.bary, "{threads} threads: weights");
                }
            }
            // Uneven ranges, concatenated in order.
            let mut whole = ScreenTriangles::default();
            whole.clear(camera.size);
            let mut stats = GeometryStats::default();
            let n = scene.triangles.len();
            let mut start = 0;
            for len in [1, 999, 7000, 13, n] {
                let end = (start + len).min(n);
                let mut part = ScreenTriangles::default();
                stats.add(&geometry::transform_range_into(
                    &scene,
                    camera,
                    start..end,
                    &mut part,
                ));
                whole.extend_from(&part);
                start = end;
            }
            assert_eq!(stats, rs);
            assert_eq!(whole, reference);
            assert_eq!(whole.bary, reference.bary);
        }
    }

    /// The threads' ranges joined when only a middle one has clipped rows: the weights column
    /// is padded with the identity between the parts, exactly the sequential table's.
    #[test]
    fn clipped_rows_in_one_range_only() {
        let mut b = SceneBuilder::new();
        let m = b.material_diffuse(Vec3::ONE);
        let sphere = procedural::uv_sphere(Vec3::new(0.0, 0.0, -6.0), 1.0, 60, 120);
        b.add_mesh(&sphere, m, false);
        // A small field through the eye (crossing the near plane), between two spheres.
        b.add_mesh(&procedural::wavy_field(8, 4.0, 0.1), m, false);
        b.add_mesh(&sphere, m, false);
        let scene = b.build().unwrap();
        let size = FrameSize::new(160, 120).unwrap();
        let camera = Camera::look_at(
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -6.0),
            Vec3::Y,
            Projection::perspective_default(),
            size,
        );
        let mut reference = ScreenTriangles::default();
        let rs = geometry::transform_into(&scene, &camera, &mut reference);
        let field = 2 * 8 * 8;
        assert!(rs.clipped > 0 && rs.clipped <= field, "{rs:?}");
        assert!(!reference.bary.is_empty() && reference.bary.len() < reference.len());
        for threads in [2, 3, 4] {
            let mut scratch = GeometryScratch::default();
            let mut out = ScreenTriangles::default();
            let s = pool(threads)
                .install(|| transform_parallel(&scene, &camera, &mut scratch, &mut out));
            assert_eq!(s, rs, "{threads} threads: stats");
            assert_eq!(out.bary, reference.bary, "{threads} threads: weights");
            assert_eq!(out, reference, "{threads} threads: table");
            if threads == 3 {
                // The first and last ranges are spheres; only the middle one clips.
                let parts = &scratch.parts;
                assert_eq!(parts.len(), 2);
                assert!(!parts[0].bary.is_empty() && parts[1].bary.is_empty());
            }
        }
    }

    /// Holding the workers awake ([`FrameConfig::keep_awake`]) changes only timing: the picture
    /// and the visibility buffer are the same bits on one thread without it and on two and
    /// three threads with it, for every algorithm.
    #[test]
    fn keeping_workers_awake_changes_no_pixel() {
        let scene = scene();
        let size = FrameSize::new(173, 111).unwrap();
        let camera = &cameras(&scene, size)[0];
        for hsr in HsrAlgorithm::ALL {
            let config = FrameConfig {
                keep_awake: false,
                keep_depth: true,
                ..FrameConfig::with_hsr(hsr)
            };
            let mut reference = Frame::new(camera);
            pool(1).install(|| render(&scene, camera, &config, &mut reference));
            let config = FrameConfig {
                keep_awake: true,
                ..config
            };
            for threads in [2, 3] {
                let mut frame = Frame::new(camera);
                pool(threads).install(|| render(&scene, camera, &config, &mut frame));
                assert_eq!(frame.rgb8, reference.rgb8, "{hsr:?}, {threads} threads");
                assert_eq!(frame.vis, reference.vis, "{hsr:?}, {threads} threads");
            }
        }
    }

    /// A frame rendered from a thread outside every pool (as `prism render` calls it), with the
    /// workers held awake and without, is the frame rendered inside a pool of one.
    #[test]
    fn rendering_from_outside_a_pool_changes_no_pixel() {
        let scene = scene();
        let size = FrameSize::new(173, 111).unwrap();
        let camera = &cameras(&scene, size)[1];
        let config = FrameConfig {
            keep_depth: true,
            ..FrameConfig::new()
        };
        let mut reference = Frame::new(camera);
        pool(1).install(|| render(&scene, camera, &config, &mut reference));
        assert!(reference.vis.covered() > 0);
        for keep_awake in [false, true] {
            let config = FrameConfig {
                keep_awake,
                ..config
            };
            let frame = std::thread::scope(|s| {
                s.spawn(|| {
                    assert!(rayon::current_thread_index().is_none());
                    let mut frame = Frame::new(camera);
                    render(&scene, camera, &config, &mut frame);
                    frame
                })
                .join()
                .unwrap()
            });
            assert_eq!(frame.rgb8, reference.rgb8, "keep_awake {keep_awake}");
            assert_eq!(frame.vis, reference.vis, "keep_awake {keep_awake}");
        }
    }

    /// Keeping no depth ([`FrameConfig::keep_depth`] off, the default) changes only the depth
    /// column: the picture and the ids are the same bits as with it, on 1, 2 and 3 threads (the
    /// z-buffer's bands one after another and in parallel), frame after frame in one [`Frame`], switching
    /// back and forth; the depths are the z-buffer's and the reference scan's when kept and
    /// empty when not, for the z-buffer, while the other algorithms fill them either way.
    #[test]
    fn keeping_no_depth_changes_no_pixel() {
        let scene = scene();
        let size = FrameSize::new(173, 111).unwrap();
        for camera in &cameras(&scene, size) {
            for hsr in HsrAlgorithm::ALL {
                let keep = FrameConfig {
                    keep_depth: true,
                    ..FrameConfig::with_hsr(hsr)
                };
                let mut reference = Frame::new(camera);
                pool(1).install(|| render(&scene, camera, &keep, &mut reference));
                assert!(reference.vis.has_depth());
                if hsr == HsrAlgorithm::ZBuffer {
                    let mut scan = VisibilityBuffer::new(size);
                    zbuffer::render_reference(
                        &reference.screen,
                        &reference.selection.rows,
                        &mut scan,
                    );
                    assert_eq!(reference.vis, scan);
                }
                let drop = FrameConfig {
                    keep_depth: false,
                    ..keep
                };
                for threads in [1, 2, 3] {
                    let mut frame = Frame::new(camera);
                    for (round, config) in [drop, keep, drop, drop].iter().enumerate() {
                        pool(threads).install(|| render(&scene, camera, config, &mut frame));
                        let what = format!("{hsr:?}, {threads} threads, frame {round}");
                        assert_eq!(frame.rgb8, reference.rgb8, "{what}");
                        assert_eq!(frame.vis.id, reference.vis.id, "{what}");
                        if config.keep_depth || hsr != HsrAlgorithm::ZBuffer {
                            assert_eq!(frame.vis.depth, reference.vis.depth, "{what}");
                        } else {
                            assert!(frame.vis.depth.is_empty(), "{what}");
                        }
                    }
                }
            }
        }
    }

    /// A frame reused across algorithms, a z-buffer frame without depths between the others:
    /// each algorithm's picture, ids and depths are those of a fresh frame (the others rebuild
    /// the depths the z-buffer dropped), on 1 and 2 threads.
    #[test]
    fn algorithms_after_a_frame_without_depth() {
        let scene = scene();
        let size = FrameSize::new(131, 97).unwrap();
        let camera = &cameras(&scene, size)[0];
        for threads in [1, 2] {
            let pool = pool(threads);
            let mut shared = Frame::new(camera);
            for hsr in HsrAlgorithm::ALL {
                let config = FrameConfig::with_hsr(hsr);
                let zbuffer = FrameConfig::new();
                pool.install(|| render(&scene, camera, &zbuffer, &mut shared));
                assert!(shared.vis.depth.is_empty());
                pool.install(|| render(&scene, camera, &config, &mut shared));
                let mut fresh = Frame::new(camera);
                pool.install(|| render(&scene, camera, &config, &mut fresh));
                assert_eq!(shared.rgb8, fresh.rgb8, "{hsr:?}, {threads} threads");
                assert_eq!(shared.vis, fresh.vis, "{hsr:?}, {threads} threads");
                assert_eq!(
                    shared.vis.has_depth(),
                    hsr != HsrAlgorithm::ZBuffer,
                    "{hsr:?}"
                );
            }
        }
    }

    /// Culling back faces before the geometry stage gives every algorithm the same picture,
    /// the same visible triangle and depth bits per pixel, the same triangles at
    /// hidden-surface removal and the same front-face count as selecting rows after it, with
    /// near-plane clipping and double-sided back faces in view.
    #[test]
    fn culling_before_geometry_changes_no_pixel() {
        let mut b = SceneBuilder::new();
        let m = b.material_diffuse(Vec3::ONE);
        b.add_mesh(&procedural::wavy_field(60, 4.0, 0.3), m, false);
        b.add_mesh(&procedural::sphere_cloud(12, 2.0, 0.5, 8, 16, 3), m, false);
        // Double-sided: its back faces stay.
        b.add_mesh(
            &procedural::uv_sphere(Vec3::new(0.5, 0.8, 0.0), 0.6, 8, 16),
            m,
            true,
        );
        let scene = b.build().unwrap();
        let size = FrameSize::new(211, 143).unwrap();
        let [fitted, inside] = cameras(&scene, size);
        let cameras = [
            fitted,
            inside,
            Camera::fit(
                &scene.bounds().unwrap(),
                Projection::parallel_default(),
                size,
            ),
        ];
        let pools = [1, 3].map(pool);
        for (c, camera) in cameras.iter().enumerate() {
            for (hsr, pool) in HsrAlgorithm::ALL.into_iter().zip(pools.iter().cycle()) {
                let mut config = FrameConfig::with_hsr(hsr);
                config.cull_before_geometry = false;
                config.keep_depth = true;
                let mut late = Frame::new(camera);
                let ls = render(&scene, camera, &config, &mut late);
                config.cull_before_geometry = true;
                let mut early = Frame::new(camera);
                let es = pool.install(|| render(&scene, camera, &config, &mut early));
                assert!(early.culled_early && !late.culled_early);
                assert!(es.geometry.skipped > 0, "{hsr:?}: nothing culled early");
                assert!(c != 1 || es.geometry.clipped > 0, "{hsr:?}: no clipping");
                assert!(es.geometry.clipped <= ls.geometry.clipped);
                assert_eq!(es.backface, backface::scene_stats(&scene, camera));
                assert!(es.backface.double_sided_kept > 0);
                assert_eq!(es.triangles_clipped, ls.triangles_clipped, "{hsr:?}");
                assert_eq!(es.triangles_front, ls.triangles_front, "{hsr:?}");
                assert_eq!(es.geometry.output, ls.triangles_clipped, "{hsr:?}");
                assert_eq!(early.selection.rows.len(), early.screen.len());
                let source = |f: &Frame, i: usize| {
                    let id = f.vis.id[i];
                    (id != VisibilityBuffer::NONE).then(|| f.screen.source[id as usize])
                };
                for i in 0..size.pixels() {
                    assert_eq!(source(&early, i), source(&late, i), "{hsr:?} pixel {i}");
                    assert_eq!(
                        early.vis.depth[i].to_bits(),
                        late.vis.depth[i].to_bits(),
                        "{hsr:?} pixel {i}"
                    );
                }
                assert!(early.rgb8 == late.rgb8, "{hsr:?}: pictures differ");
            }
        }
    }

    /// The frame ends with its image encoded: every byte is the exact code of its linear
    /// sample, at two frame sizes, and the 8-bit-only frame (fused encode, no linear image)
    /// writes the same bytes.
    #[test]
    fn frame_ends_with_the_exact_srgb8_encoding() {
        let scene = scene();
        for (w, h) in [(160, 120), (97, 31)] {
            let camera = Camera::fit(
                &scene.bounds().unwrap(),
                Projection::perspective_default(),
                FrameSize::new(w, h).unwrap(),
            );
            let mut config = FrameConfig::new();
            config.linear = true;
            let mut frame = Frame::new(&camera);
            let stats = render(&scene, &camera, &config, &mut frame);
            assert!(stats.pixels_covered > 0);
            assert_eq!(stats.pixels_covered, frame.vis.covered());
            let image = &frame.image;
            assert_eq!(image.size(), camera.size);
            assert_eq!(frame.rgb8.len(), 3 * image.r.len());
            for (i, px) in frame.rgb8.chunks_exact(3).enumerate() {
                let want =
                    [image.r[i], image.g[i], image.b[i]].map(prism_color::rgb::linear_to_srgb8);
                assert_eq!(px, want, "pixel {i}");
            }
            assert!(stats.ms.shade >= 0.0 && stats.ms.shade <= stats.ms.frame);
            let mut fast = Frame::new(&camera);
            render(&scene, &camera, &FrameConfig::new(), &mut fast);
            assert_eq!(fast.rgb8, frame.rgb8);
            assert_eq!(
                fast.image.size(),
                FrameSize::MIN,
                "no linear image was written"
            );
        }
    }
}
