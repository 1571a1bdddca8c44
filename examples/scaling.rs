//! The speed targets' scaling from 1 to 2 threads, measured in pairs: the FlightHelmet frame of
//! `cargo bench --bench targets` (1920×1080, the camera `prism render` fits, back faces culled,
//! one directional light, per-pixel Blinn-Phong, sRGB encode) rendered frame by frame on a pool
//! of one thread and on a pool of two, alternating which goes first. Each pair's two frames run
//! a few milliseconds apart, so a burst of noise from a shared host (which moves criterion's
//! separate measurements of the two pools apart by ±20 %) mostly hits both; the report is the
//! median of the pairs' ratios, per pass, with its interquartile range.
//!
//! `cargo run --release --example scaling [ROUNDS] [MODEL.gltf]` (200 rounds and
//! `../shared/models/FlightHelmet/glTF/FlightHelmet.gltf` by default).

// The benches' shared set-ups: the targets' light, camera, frame configuration and pools.
#[path = "../benches/common/mod.rs"]
mod common;

use std::path::PathBuf;

use prism::FrameSize;
use prism::pipeline::{self, Frame, PassTimes};

/// A pass's time in a frame's statistics.
type PassTime = fn(&PassTimes) -> f64;

/// The passes reported, by name, with their times in a frame's statistics. The geometry stage
/// and the back-face culling beside it are what the frame spends before visibility: their own
/// timers overlap on two threads, and one of them leaves the other out on one.
const PASSES: [(&str, PassTime); 4] = [
    ("frame", |t| t.frame),
    ("geometry and culling", |t| t.frame - t.hsr - t.shade),
    ("visibility", |t| t.hsr),
    ("shading", |t| t.shade),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let rounds: usize = match args.next() {
        Some(r) => r.parse().map_err(|e| format!("ROUNDS {r:?}: {e}"))?,
        None => 200,
    };
    if rounds == 0 {
        return Err("ROUNDS must be at least 1".into());
    }
    let path = args.next().map_or_else(
        || PathBuf::from("../shared/models/FlightHelmet/glTF/FlightHelmet.gltf"),
        PathBuf::from,
    );
    let mut scene = prism::io::load(&path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .scene;
    common::one_directional_light(&mut scene);
    let bounds = scene.bounds().ok_or("the model has no triangles")?;
    let camera = common::target_camera(&bounds, FrameSize::new(1920, 1080)?);
    let config = common::blinn_phong_frame();
    let pools = [1, 2].map(common::pool);
    // One frame buffer per pool, so each pool's frame finds its buffers as its last left them.
    let mut frames = [Frame::new(&camera), Frame::new(&camera)];
    let mut times: [Vec<PassTimes>; 2] = [Vec::new(), Vec::new()];
    // Warm-up: a few frames on each pool.
    for _ in 0..5 {
        for (pool, frame) in pools.iter().zip(&mut frames) {
            pool.install(|| pipeline::render(&scene, &camera, &config, frame));
        }
    }
    for round in 0..rounds {
        let order = if round % 2 == 0 { [0, 1] } else { [1, 0] };
        for k in order {
            let stats =
                pools[k].install(|| pipeline::render(&scene, &camera, &config, &mut frames[k]));
            times[k].push(stats.ms);
        }
    }
    println!(
        "{}, 1920x1080, {rounds} pairs of frames (1 thread / 2 threads)",
        path.display()
    );
    println!(
        "| pass | 1 thread, median | 2 threads, median | paired ratio, median | interquartile range |"
    );
    println!("|---|---:|---:|---:|---:|");
    for (name, of) in PASSES {
        let mut one: Vec<f64> = times[0].iter().map(of).collect();
        let mut two: Vec<f64> = times[1].iter().map(of).collect();
        let mut ratio: Vec<f64> = one.iter().zip(&two).map(|(a, b)| a / b).collect();
        let (mid, low, high) = common::median_and_quartiles(&mut ratio);
        println!(
            "| {name} | {:.3} ms | {:.3} ms | {mid:.3}× | {low:.3}–{high:.3}× |",
            common::median_and_quartiles(&mut one).0,
            common::median_and_quartiles(&mut two).0,
        );
    }
    Ok(())
}
