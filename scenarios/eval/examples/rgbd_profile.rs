//! Runs seed 003's recogniser over the bench's 32 rendered frames (8 per class, 0°) for
//! `SECONDS` (default 20) on one thread, for a profiler:
//! `perf record -g target/release/examples/rgbd_profile`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a tool may panic

use doorsim_eval::rgbd::{Landmark, RgbdConfig, render_frame, sensor_mount};
use doorsim_perception::rgbd::recognise_depth;
use std::time::Instant;

fn main() {
    let seconds: f64 = std::env::var("SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20.0);
    let mut renderer =
        doorsim_render::Renderer::new(doorsim_render::Backend::Auto).expect("a renderer");
    let mut frame = doorsim_render::Frame::default();
    let mut depths = Vec::new();
    for class in Landmark::ALL {
        for i in 0..8 {
            depths.push(
                render_frame(3, (class, 0, i), &mut renderer, &mut frame)
                    .expect("a frame")
                    .depth,
            );
        }
    }
    let (config, mount) = (RgbdConfig::default(), sensor_mount());
    let started = Instant::now();
    let mut frames = 0usize;
    while started.elapsed().as_secs_f64() < seconds {
        for d in &depths {
            std::hint::black_box(recognise_depth(d, &mount, &config));
            frames += 1;
        }
    }
    println!(
        "{:.1} frames/s",
        frames as f64 / started.elapsed().as_secs_f64()
    );
}
