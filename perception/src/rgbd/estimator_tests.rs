//! The in-loop estimator on ray-cast depth frames (the boxes of `rgbd::tests`): a wall
//! 1.5 m ahead of the base with a 0.9 m opening centred on the base's x axis.

use super::*;
use crate::odometry_drift::DriftConfig;
use crate::rgbd::tests::{Box3, depth_of, leaf, mount, stairs, wall_with_opening};
use doorsim_msgs::image::Intrinsics;
use doorsim_msgs::{DoorGeometry, OpeningDirection};

/// The opening of `wall_with_opening(0.9)` as a database entry, the base at the map's
/// origin: the wall's face towards the base at x = 1.5, the leaf swinging away (+x).
fn door() -> DoorEntry {
    DoorEntry {
        id: "d".into(),
        hinge: Point2::new(1.54, 0.45),
        lock: Point2::new(1.54, -0.45),
        direction: OpeningDirection::Right,
        geometry: DoorGeometry {
            width_inside: 0.88,
            // The jambs' distance on the face towards the base: the boxes' opening.
            width_outside: 0.90,
            hinge_offset: 0.01,
            depth_inside: 0.16,
            depth_outside: 0.0,
            leaf_thickness: 0.04,
            jamb_width: 0.05,
            casing_width: 0.0,
            casing_thickness: 0.0,
            frame_wall_gap: 0.0,
            handle_offset: 0.06,
            handle_height: 1.05,
        },
    }
}

fn frame(boxes: &[Box3], stamp_s: f64) -> CameraFrame {
    CameraFrame {
        stamp_s,
        intrinsics: Intrinsics::KINECT_V1,
        base_from_optical: mount(),
        grey: None,
        depth: Some(depth_of(boxes)),
        right: None,
        colour: None,
    }
}

/// One tick at the true base pose (the map's origin) believed at `map_from_odom`.
fn tick(
    estimator: &mut RgbdDoorEstimator,
    door: &DoorEntry,
    map_from_odom: Pose2,
    camera: Option<&CameraFrame>,
    stamp_s: f64,
) -> DoorEstimate {
    let input = EstimatorInput {
        stamp_s,
        door,
        believed_map_from_base: map_from_odom,
        odom_from_base: Pose2::IDENTITY,
        map_from_odom,
        scan: None,
        base_from_laser: Pose2::IDENTITY,
        camera,
        truth: None,
    };
    match estimator.estimate(&input) {
        Ok(e) => e,
        Err(e) => panic!("the estimator always answers: {e}"),
    }
}

fn closed_door() -> Vec<Box3> {
    let mut boxes = wall_with_opening(0.9);
    boxes.push(leaf(0.86, 0.0));
    boxes
}

#[test]
fn a_recognised_closed_door_corrects_a_localisation_error_and_votes_closed() {
    let door = door();
    let truth = door.map_from_door().inverse();
    // Believed 0.2 m to the left and turned 5°: the prior is that far off.
    let believed = Pose2::new(0.0, 0.2, 5f64.to_radians());
    let mut estimator = RgbdDoorEstimator::new(RgbdEstimatorConfig::default());
    let prior = tick(&mut estimator, &door, believed, None, 0.0);
    assert!(
        prior
            .door_from_base
            .translation()
            .distance(truth.translation())
            > 0.1
    );
    let boxes = closed_door();
    let mut estimate = prior;
    for k in 0..3 {
        let f = frame(&boxes, 0.2 * f64::from(k + 1));
        estimate = tick(&mut estimator, &door, believed, Some(&f), f.stamp_s);
    }
    let e = estimate.door_from_base;
    assert!(
        (e.x - truth.x).abs() < 0.02 && (e.y - truth.y).abs() < 0.02,
        "{e:?} vs {truth:?}"
    );
    assert!(normalize(e.theta - truth.theta).abs() < 1.5f64.to_radians());
    assert_eq!(estimator.gate().door, Some(Landmark::ClosedDoor));
    assert_eq!(estimate.opening_angle_rad, 0.0);
}

fn normalize(a: f64) -> f64 {
    doorsim_msgs::normalize_angle(a)
}

#[test]
fn a_door_far_from_where_the_prior_puts_it_is_not_the_database_door() {
    let mut door = door();
    // The database puts the door a metre to the side of the one in view.
    door.hinge.y += 1.0;
    door.lock.y += 1.0;
    let mut estimator = RgbdDoorEstimator::new(RgbdEstimatorConfig::default());
    let boxes = closed_door();
    let mut estimate = None;
    for k in 0..3 {
        let f = frame(&boxes, 0.2 * f64::from(k + 1));
        estimate = Some(tick(
            &mut estimator,
            &door,
            Pose2::IDENTITY,
            Some(&f),
            f.stamp_s,
        ));
    }
    let prior = door.map_from_door().inverse();
    let e = estimate.map(|e| e.door_from_base);
    assert_eq!(e, Some(prior));
    assert_eq!(estimator.gate().door, None);
}

#[test]
fn stairs_ahead_are_remembered_and_move_with_the_base() {
    let boxes = stairs();
    let door = door();
    let mut estimator = RgbdDoorEstimator::new(RgbdEstimatorConfig::default());
    let f = frame(&boxes, 0.1);
    tick(&mut estimator, &door, Pose2::IDENTITY, Some(&f), 0.1);
    let near = |gate: &RgbdGate| {
        gate.stairs_in_base
            .iter()
            .flat_map(|s| s.iter())
            .map(|p| p.x)
            .fold(f64::INFINITY, f64::min)
    };
    let first = near(&estimator.gate());
    // The nosings in the filter's band (0.25–1.05 m up) start at the second step's, 1.5 m.
    assert!((1.45..1.6).contains(&first), "{first}");
    // Half a metre further on, with no new frame, they are half a metre nearer.
    let input = EstimatorInput {
        stamp_s: 0.2,
        door: &door,
        believed_map_from_base: Pose2::new(0.5, 0.0, 0.0),
        odom_from_base: Pose2::new(0.5, 0.0, 0.0),
        map_from_odom: Pose2::IDENTITY,
        scan: None,
        base_from_laser: Pose2::IDENTITY,
        camera: None,
        truth: None,
    };
    assert!(estimator.estimate(&input).is_ok());
    let moved = near(&estimator.gate());
    assert!((moved - (first - 0.5)).abs() < 1e-9, "{moved} vs {first}");
}

/// Drives the base from 1.7 m before the wall's face to 0.9 m before it (frames every
/// 4 cm, weaving) and on, blind, to the door plane, its odometry turning `drift_rad_per_m`
/// less than the base per metre; answers the estimate at the end and the true
/// `door_from_base` there.
fn drive_past_the_jambs(config: RgbdEstimatorConfig, drift_rad_per_m: f64) -> (Pose2, Pose2) {
    let door = door();
    let boxes = wall_with_opening(0.9);
    let mut estimator = RgbdDoorEstimator::new(config);
    let (mut truth, mut odom) = (Pose2::new(-0.2, 0.0, 0.0), Pose2::IDENTITY);
    let map_from_odom = truth;
    let mut estimate = None;
    for k in 0..80u32 {
        let (ds, dtheta) = (0.02, 0.02 * (0.25 * f64::from(k)).sin());
        truth = truth * Pose2::new(ds, 0.0, dtheta);
        odom = odom * Pose2::new(ds, 0.0, dtheta - drift_rad_per_m * ds);
        let stamp_s = 0.05 * f64::from(k + 1);
        let seen: Vec<Box3> = boxes.iter().map(|b| b.seen_from(truth)).collect();
        let f = (k % 2 == 0 && truth.x < 0.6).then(|| frame(&seen, stamp_s));
        let input = EstimatorInput {
            stamp_s,
            door: &door,
            believed_map_from_base: map_from_odom * odom,
            odom_from_base: odom,
            map_from_odom,
            scan: None,
            base_from_laser: Pose2::IDENTITY,
            camera: f.as_ref(),
            truth: None,
        };
        estimate = estimator.estimate(&input).ok();
    }
    let estimated = estimate.map_or(Pose2::IDENTITY, |e| e.door_from_base);
    (estimated, door.map_from_door().inverse() * truth)
}

#[test]
fn regression_a_drifting_odometry_carried_the_blind_base_off_the_door_centre() {
    // A 4 % wheel-scale difference on a 0.23 m track: 0.17 rad per metre.
    let drift = 0.17;
    let off = |config| {
        let (estimated, truth) = drive_past_the_jambs(config, drift);
        (
            estimated.translation().distance(truth.translation()),
            normalize(estimated.theta - truth.theta).abs(),
        )
    };
    let uncalibrated = off(RgbdEstimatorConfig {
        drift: DriftConfig {
            max_rad_per_m: 0.0,
            ..DriftConfig::default()
        },
        ..RgbdEstimatorConfig::default()
    });
    assert!(uncalibrated.1 > 3f64.to_radians(), "{uncalibrated:?}");
    let (distance_m, yaw_rad) = off(RgbdEstimatorConfig::default());
    assert!(
        distance_m < 0.02,
        "{distance_m} m off (uncalibrated: {uncalibrated:?})"
    );
    assert!(yaw_rad < 1f64.to_radians(), "{yaw_rad} rad off");
}

#[test]
fn a_door_cut_by_the_box_is_placed_with_the_databases_width() {
    let door = door();
    // Turned 0.2 rad to either side, one jamb lies beyond Table 1's box.
    for turn in [0.2, -0.2] {
        let pose = Pose2::new(0.2, 0.0, turn);
        let seen: Vec<Box3> = wall_with_opening(0.9)
            .iter()
            .map(|b| b.seen_from(pose))
            .collect();
        let f = frame(&seen, 0.0);
        let Some(depth) = f.depth.as_ref() else {
            panic!("the frame has depth")
        };
        let result = recognise_depth(depth, &f.base_from_optical, &RgbdConfig::default());
        let cut = result.recognition.door.and_then(|d| d.cut);
        assert!(cut.is_some(), "{turn}: {:?}", result.recognition.door);
        let sensor = f.base_from_optical.optical_axis_on_floor();
        let to_base = |c: [f64; 2]| sensor.transform_point(Point2::new(c[1], -c[0]));
        let placed = |width_m| {
            sighting(&result, &to_base, width_m).map(|s| pose.transform_point(s.centroid_in_base))
        };
        let truth = Point2::new(1.5, 0.0);
        let assumed = cut.map_or(0.0, |c| c.assumed_width_m);
        let guessed = placed(assumed).map_or(f64::INFINITY, |c| c.distance(truth));
        // The database's opening on the face towards the base: its outside, 0.90 m.
        let width = face_opening_width(&door, door.map_from_door().inverse() * pose);
        assert_eq!(width, 0.90);
        let known = placed(width).map_or(f64::INFINITY, |c| c.distance(truth));
        assert!(guessed > 0.02, "{turn}: {guessed}");
        assert!(
            known < 0.005,
            "{turn}: {known} (with the assumed width: {guessed})"
        );
    }
}
