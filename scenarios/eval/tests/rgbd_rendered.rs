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

/// Asserts that one `eval rgbd` frame of seed 3 is recognised as its own class.
fn assert_recognised(class: Landmark, angle: u32, index: usize) {
    let mut renderer = Renderer::new(Backend::Auto).expect("a renderer");
    let mut frame = Frame::default();
    let config = RgbdConfig::default();
    let (r, _) =
        frame_with_stages(3, (class, angle, index), &mut renderer, &mut frame, &config).unwrap();
    assert_eq!(
        r.predicted,
        Some(class),
        "{class:?} at {angle}°, frame {index}"
    );
}

/// Regression (`eval rgbd` closed door at 45°, frame 30: a 1.11 m door): after the leaf
/// and the wall, the best-scoring hypothesis was the depth layers the wall's quantised
/// returns leave beside its plane, too few of them connected to be a plane, and RANSAC
/// stopped there; the far jamb's reveal, seen at 45°, never became a plane, and with no
/// crease at that jamb there was no door.
#[test]
fn regression_ransac_stopped_at_a_scattered_hypothesis_before_a_reveal_seen_at_45_degrees() {
    assert_recognised(Landmark::ClosedDoor, 45, 30);
}

/// Regression (`eval rgbd` closed door at 45°, frame 66: a 1.13 m door): the near jamb
/// seen at 45° is the wall's own corner, a jamb's width outside the frame's, so the two
/// jamb edges lay 1.23 m apart, beyond the widest door the recogniser allowed (1.22 m).
/// All ten closed doors missed at 45° in 250 frames were wider than 1.10 m.
#[test]
fn regression_a_wide_door_seen_at_45_degrees_measured_wider_than_the_widest_door() {
    assert_recognised(Landmark::ClosedDoor, 45, 66);
}

/// Regression (`eval rgbd` semi-open door at 0°, frame 170: a 1.11 m door, its leaf at
/// 52°, the wall's face beside it outside Table 1's box): the leaf's plane, between its
/// hinge jamb and its free edge, was taken as the door's wall, because a few stray cells by
/// the hinge that fit it counted as the wall running on past the jamb; the door in it read
/// closed. Seven of the nine semi-open doors read as closed at 0° in 250 frames were this.
#[test]
fn regression_a_semi_open_leaf_was_taken_for_the_wall_of_a_closed_door() {
    assert_recognised(Landmark::SemiOpenDoor, 0, 170);
}

/// Regression (`eval rgbd` open door at 0°, frame 110: a 0.66 m door, its leaf at 87°):
/// an edge partway along the open leaf's own plane lay nearer its hinge than a leaf's
/// width, so it was measured from the other jamb and looked like a semi-open leaf's free
/// edge. A dot on a plane standing open across the wall in the opening is that leaf's.
/// Five of the seven open doors read as semi-open at 0° in 250 frames were this.
#[test]
fn regression_an_open_leafs_own_edge_was_taken_for_a_semi_open_leafs_free_edge() {
    assert_recognised(Landmark::OpenDoor, 0, 110);
}

/// Regression (`eval rgbd` closed door at 0°, frame 202: a 0.84 m door, a chair 0.5 m
/// before its left jamb): the chair's corner and the right jamb made a door jump nearer
/// the sensor than the door's own, in the chair's face; the door in it read semi-open.
/// The right jamb lay 8 cm off that face, the door's own jambs within millimetres of
/// their wall's. Four of the 21 frames wrong in 250 per class and angle were this.
#[test]
fn regression_a_chairs_corner_and_a_jamb_were_taken_for_a_door_nearer_than_the_real_one() {
    assert_recognised(Landmark::ClosedDoor, 0, 202);
}
