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

/// Every class at both of §4's angles, 30 rendered frames each: at least 24 right (the
/// table's recall is 86–100 % on 250 frames, and 30 frames vary; the paper's is
/// 99.5–100 %), the median centroid within 2 cm in depth (the required error);
/// the stairs' too, now that their ends are read from the union of the nosings and the
/// flight's side (it was 2–4 cm at 45°).
#[test]
fn rendered_doors_and_stairs_at_0_and_45_degrees_are_recognised_with_their_centroids() {
    let mut renderer = Renderer::new(Backend::Auto).expect("a renderer");
    let mut frame = Frame::default();
    let config = RgbdConfig::default();
    for angle in [0, 45] {
        for class in Landmark::ALL {
            let mut z_errors = Vec::new();
            for i in 0..30 {
                let (r, _) =
                    frame_with_stages(5, (class, angle, i), &mut renderer, &mut frame, &config)
                        .unwrap();
                if r.predicted == Some(class) {
                    z_errors.push((r.centroid_m.unwrap()[1] - r.centroid_truth_m[1]).abs());
                }
            }
            assert!(
                z_errors.len() >= 24,
                "{class:?} at {angle}°: {} of 30",
                z_errors.len()
            );
            z_errors.sort_by(f64::total_cmp);
            let median = z_errors[z_errors.len() / 2];
            assert!(
                median < 0.02,
                "{class:?} at {angle}°: median z error {median}"
            );
        }
    }
}
