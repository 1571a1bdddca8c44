//! Prism against euc, measured in rounds: the frame bench's FlightHelmet frame (1920×1080, the
//! benches' camera, back faces culled, one directional light, per-pixel Blinn-Phong, sRGB
//! encode) rendered by Prism on a pool of every core and on a pool of one, and by the `euc`
//! crate with its Blinn-Phong shader (`benches/common/peer.rs`, the bench's own peer), the
//! three in turn, the order rotating each round; each is timed over a batch of frames (about
//! 40 ms) after one untimed frame. A round takes about a quarter of a second, so a burst of
//! noise from a shared host (which moves criterion's separate measurements apart by ±20 %)
//! mostly hits all three; the report is the median of the rounds' ratios of euc's time over
//! Prism's, with their interquartile range.
//!
//! `cargo run --release --example peer [ROUNDS]` (100 rounds by default; needs `../shared`).

// The benches' shared set-ups (the same scene, camera and frame configuration) and their euc peer.
#[path = "../benches/common/mod.rs"]
mod common;

use std::time::Instant;

use common::peer::EucFrame;
use prism::pipeline::{self, Frame};

/// Sorts `values` and prints their median and interquartile range.
fn report(name: &str, unit: &str, values: &mut [f64]) {
    let (median, low, high) = common::median_and_quartiles(values);
    println!("{name:34} median {median:8.3}{unit}  (IQR {low:.3}–{high:.3})");
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rounds: usize = match std::env::args().nth(1) {
        Some(r) => r.parse().map_err(|e| format!("ROUNDS {r:?}: {e}"))?,
        None => 100,
    };
    if rounds == 0 {
        return Err("ROUNDS must be at least 1".into());
    }
    let mut case = common::flight_helmet().ok_or("FlightHelmet is needed (../shared/models)")?;
    common::one_directional_light(&mut case.scene);
    let scene = &case.scene;
    let camera = common::camera(scene, (1920, 1080));
    let config = common::blinn_phong_frame();
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let pools = [common::pool(cores), common::pool(1)];
    let mut frames = [Frame::new(&camera), Frame::new(&camera)];
    let mut euc = EucFrame::new(scene, &camera);

    // times[0], times[1]: Prism on the pools; times[2]: euc. Each measurement is the mean of a
    // batch of frames (about 40 ms of work) after one untimed frame, so every renderer is timed
    // in its steady state, as criterion times it, and not just after the others' frames have
    // taken its buffers out of the cache. One warm-up round first.
    let batch = [8, 4, 1];
    let mut times: [Vec<f64>; 3] = Default::default();
    for round in 0..=rounds {
        let mut took = [0.0; 3];
        for k in 0..3 {
            let which = (round + k) % 3;
            let mut run = || {
                if which == 2 {
                    euc.draw();
                } else {
                    pools[which].install(|| {
                        pipeline::render(scene, &camera, &config, &mut frames[which]);
                    });
                }
            };
            run();
            let t = Instant::now();
            for _ in 0..batch[which] {
                run();
            }
            took[which] = t.elapsed().as_secs_f64() * 1e3 / f64::from(batch[which]);
        }
        if round > 0 {
            for (all, t) in times.iter_mut().zip(took) {
                all.push(t);
            }
        }
    }
    println!(
        "FlightHelmet 1920×1080, {rounds} rounds; covered pixels: Prism {}, euc {}",
        frames[0].vis.covered(),
        euc.covered()
    );
    let ratio =
        |k: usize| -> Vec<f64> { times[2].iter().zip(&times[k]).map(|(e, p)| e / p).collect() };
    let (mut many, mut one) = (ratio(0), ratio(1));
    report(&format!("euc / Prism, {cores} threads"), "×", &mut many);
    report("euc / Prism, 1 thread", "×", &mut one);
    let names = [
        format!("Prism, {cores} threads"),
        "Prism, 1 thread".to_string(),
        "euc".to_string(),
    ];
    for (name, all) in names.iter().zip(&mut times) {
        report(name, " ms", all);
    }
    Ok(())
}
