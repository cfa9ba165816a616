//! Seed 003 on rendered Kinect-v1 frames: what the recogniser holds today (see the
//! README's seed 003 section for every class).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use doorsim_eval::rgbd::{Landmark, RgbdConfig, frame_with_stages};
use doorsim_render::{Backend, Frame, Renderer};

/// Stairs seen square on: recognised, the nosings' centroid within a few centimetres.
#[test]
fn rendered_stairs_at_0_degrees_are_recognised_with_their_centroid() {
    let mut renderer = Renderer::new(Backend::Auto).expect("a renderer");
    let mut frame = Frame::default();
    let config = RgbdConfig::default();
    let (mut hits, mut z_error) = (0, 0.0);
    for i in 0..20 {
        let (r, _) = frame_with_stages(
            11,
            (Landmark::Stairs, 0, i),
            &mut renderer,
            &mut frame,
            &config,
        )
        .unwrap();
        if r.predicted == Some(Landmark::Stairs) {
            hits += 1;
            z_error += (r.centroid_m.unwrap()[1] - r.centroid_truth_m[1]).abs();
        }
    }
    assert!(hits >= 18, "{hits} of 20");
    assert!(
        z_error / f64::from(hits) < 0.05,
        "{}",
        z_error / f64::from(hits)
    );
}
