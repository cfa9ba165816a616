//! The VDT estimator on synthetic grey images: upright world lines drawn as intensity
//! steps through a pinhole camera, so that LSD, the indexing and the fusion run as on a
//! rendered frame but with exact ground truth.

use super::*;
use crate::vdt::model::tests::door;
use doorsim_msgs::image::GreyImage;
use doorsim_msgs::{CameraFrame, Pose3};
use rand::{Rng, SeedableRng};

const FACING: f64 = std::f64::consts::FRAC_PI_2;

/// Base → optical for a level camera 1.2 m up, 0.15 m ahead of the base.
fn base_from_optical() -> Pose3 {
    panned(0.0)
}

/// The same camera panned by `pan` radians (left positive) about its own vertical.
fn panned(pan: f64) -> Pose3 {
    let (s, c) = pan.sin_cos();
    Pose3 {
        rotation: [[s, 0.0, c], [-c, 0.0, s], [0.0, -1.0, 0.0]],
        translation_m: [0.15, 0.0, 1.2],
    }
}

/// A grey image, from a camera at `base_from_optical`, of upright lines at `lines_in_map`
/// (2.05 m tall): the columns between successive lines alternate between two grey
/// levels, with pixel noise.
fn image_from(
    map_from_base: Pose2,
    base_from_optical: &Pose3,
    lines_in_map: &[Point2],
    seed: u64,
) -> GreyImage {
    let k = Intrinsics::LENS_6MM;
    let optical_from_map = (isometry_planar(map_from_base) * isometry(base_from_optical)).inverse();
    let mut columns: Vec<(f64, f64, f64)> = lines_in_map
        .iter()
        .filter_map(|p| {
            let lo = optical_from_map * Point3::new(p.x, p.y, 0.0);
            let hi = optical_from_map * Point3::new(p.x, p.y, 2.05);
            (lo.z > 0.2).then(|| {
                let u = k.fx * lo.x / lo.z + k.cx;
                let v = |q: Point3<f64>| k.fy * q.y / q.z + k.cy;
                (u, v(hi), v(lo))
            })
        })
        .collect();
    columns.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (w, h) = (k.width as usize, k.height as usize);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut grey = vec![0u8; w * h];
    for (row, line) in grey.chunks_mut(w).enumerate() {
        for (col, px) in line.iter_mut().enumerate() {
            let (u, v) = (col as f64, row as f64);
            let band = columns
                .iter()
                .filter(|(cu, top, bottom)| *cu <= u && v >= *top && v <= *bottom)
                .count();
            let level = if band % 2 == 0 { 120.0 } else { 165.0 };
            *px = (level + rng.random_range(-6.0..6.0)) as u8;
        }
    }
    GreyImage {
        stamp_s: 0.0,
        intrinsics: k,
        grey,
    }
}

/// The door's model edges that face a viewer on −y, in the map.
fn door_lines(entry: &DoorEntry) -> Vec<Point2> {
    let model = FrameModel::new(entry, 2.05);
    let viewer = Point2::new(0.43, -3.0);
    model
        .edges
        .iter()
        .filter(|e| e.visible_from(viewer))
        .map(|e| entry.map_from_door().transform_point(e.at_in_door))
        .collect()
}

struct Run {
    estimator: VdtEstimator,
    entry: DoorEntry,
    /// The localisation error: believed map = `map_from_odom` · odom, truth is odom.
    map_from_odom: Pose2,
}

impl Run {
    fn new(map_from_odom: Pose2) -> Self {
        Self {
            estimator: VdtEstimator::new(VdtConfig::default()),
            entry: door(),
            map_from_odom,
        }
    }

    /// One frame with the base truly at `map_from_base` (odometry exact).
    fn frame(&mut self, map_from_base: Pose2, lines: &[Point2], seed: u64) -> DoorEstimate {
        self.frame_panned(map_from_base, 0.0, lines, seed)
    }

    /// [`Self::frame`] with the head panned by `pan` radians.
    fn frame_panned(
        &mut self,
        map_from_base: Pose2,
        pan: f64,
        lines: &[Point2],
        seed: u64,
    ) -> DoorEstimate {
        let optical = panned(pan);
        let frame = CameraFrame {
            stamp_s: seed as f64 * 0.2,
            intrinsics: Intrinsics::LENS_6MM,
            grey: Some(image_from(map_from_base, &optical, lines, seed)),
            base_from_optical: optical,
            depth: None,
            right: None,
            colour: None,
        };
        let input = EstimatorInput {
            stamp_s: frame.stamp_s,
            door: &self.entry,
            believed_map_from_base: self.map_from_odom * map_from_base,
            odom_from_base: map_from_base,
            map_from_odom: self.map_from_odom,
            scan: None,
            base_from_laser: Pose2::IDENTITY,
            camera: Some(&frame),
            truth: None,
        };
        self.estimator.estimate(&input).unwrap()
    }

    /// How far the estimated opening centre is from the true one, metres (base frame).
    fn centre_error_m(&self, e: &DoorEstimate, map_from_base: Pose2) -> f64 {
        let c = Point2::new(0.43, 0.0);
        let truth = self.entry.map_from_door().inverse() * map_from_base;
        e.door_from_base
            .inverse()
            .transform_point(c)
            .distance(truth.inverse().transform_point(c))
    }
}

#[test]
fn a_door_seen_from_a_mislocalised_pose_is_found_within_a_few_centimetres() {
    // Believed 0.3 m to the right and 0.4 m short, 5° off.
    let mut run = Run::new(Pose2::new(0.3, -0.4, 5f64.to_radians()));
    let at = Pose2::new(0.0, -3.0, FACING);
    let lines = door_lines(&run.entry);
    let before = {
        let e = run.frame(at, &lines, 1);
        run.centre_error_m(&e, at)
    };
    let mut e = run.frame(at, &lines, 2);
    for seed in 3..8 {
        e = run.frame(at, &lines, seed);
    }
    let after = run.centre_error_m(&e, at);
    assert!(before > 0.3, "{before}");
    assert!(after < 0.04, "the estimate is {after} m off");
    assert!(run.estimator.converged());
}

#[test]
fn the_initial_search_keeps_the_prior_until_it_ends_then_takes_the_door() {
    let mut run = Run::new(Pose2::new(0.3, -0.4, 5f64.to_radians()));
    let at = Pose2::new(0.0, -3.0, FACING);
    let lines = door_lines(&run.entry);
    run.estimator.search(true);
    let errors: Vec<f64> = (1..8)
        .map(|seed| {
            let e = run.frame(at, &lines, seed);
            run.centre_error_m(&e, at)
        })
        .collect();
    assert!(errors.iter().all(|m| *m > 0.3), "{errors:?}");
    assert!(!run.estimator.converged());
    assert!(run.estimator.door_found());
    run.estimator.search(false);
    run.estimator.freeze(true);
    let e = run.frame(at, &lines, 8);
    assert!(run.estimator.converged());
    let after = run.centre_error_m(&e, at);
    assert!(after < 0.04, "the estimate is {after} m off");
}

#[test]
fn a_shelf_of_upright_lines_beside_the_door_does_not_pull_the_estimate_once_the_robot_moves() {
    let mut run = Run::new(Pose2::new(-0.2, 0.3, -4f64.to_radians()));
    let mut lines = door_lines(&run.entry);
    // A shelf 0.6–1.5 m left of the door: uprights every 0.15 m, 0.3 m before the wall.
    lines.extend((0..7).map(|i| Point2::new(-1.5 + 0.15 * i as f64, -0.3)));
    let mut e = None;
    let mut at = Pose2::new(0.0, -3.5, FACING);
    for seed in 0..14 {
        at = Pose2::new(
            0.1 * (seed as f64 * 0.3).sin(),
            -3.5 + 0.12 * seed as f64,
            FACING,
        );
        e = Some(run.frame(at, &lines, 100 + seed));
    }
    let error = e.map(|e| run.centre_error_m(&e, at));
    assert!(error.is_some_and(|m| m < 0.05), "{error:?}");
}

#[test]
fn a_permanently_occluded_frame_side_still_gives_the_door() {
    let mut run = Run::new(Pose2::new(0.25, -0.3, 3f64.to_radians()));
    // Only the lock side's edges (x > 0 in the map) are visible.
    let lines: Vec<Point2> = door_lines(&run.entry)
        .into_iter()
        .filter(|p| p.x > 0.0)
        .collect();
    let mut e = None;
    let mut at = Pose2::new(0.0, -3.0, FACING);
    for seed in 0..12 {
        at = Pose2::new(0.0, -3.0 + 0.1 * seed as f64, FACING);
        e = Some(run.frame(at, &lines, 200 + seed));
    }
    let error = e.map(|e| run.centre_error_m(&e, at));
    assert!(error.is_some_and(|m| m < 0.08), "{error:?}");
}

/// How far the estimated door is turned from the true one, radians.
fn yaw_error_rad(run: &Run, e: &DoorEstimate, map_from_base: Pose2) -> f64 {
    let truth = run.entry.map_from_door().inverse() * map_from_base;
    doorsim_msgs::normalize_angle(e.door_from_base.theta - truth.theta)
}

#[test]
fn the_near_looks_move_the_estimate_onto_both_jambs() {
    // The estimate 6 cm to the side, 4 cm deep and 4° turned, 0.75 m before the plane.
    let mut run = Run::new(Pose2::new(0.06, -0.04, 4f64.to_radians()));
    let lines = door_lines(&run.entry);
    let at = Pose2::new(0.0, -0.75, FACING);
    let pan = 0.43f64.atan2(0.6);
    run.estimator.near_look(true);
    let before = run.frame_panned(at, pan, &lines, 400);
    for (seed, pan) in [
        (401, pan),
        (402, pan),
        (403, -pan),
        (404, -pan),
        (405, -pan),
    ] {
        run.frame_panned(at, pan, &lines, seed);
    }
    run.estimator.near_look(false);
    run.estimator.freeze(true);
    let after = run.frame(at, &lines, 406);
    assert!(run.centre_error_m(&before, at) > 0.06);
    let (centre, yaw) = (
        run.centre_error_m(&after, at),
        yaw_error_rad(&run, &after, at),
    );
    assert!(
        centre < 0.01 && yaw.abs() < 1f64.to_radians(),
        "{centre} m, {yaw} rad"
    );
    assert!(run.estimator.near_shift().is_some());
}

#[test]
fn no_door_in_view_leaves_the_prior_and_does_not_converge() {
    let prior = Pose2::new(0.2, -0.2, 0.0);
    let mut run = Run::new(prior);
    let at = Pose2::new(0.0, -3.0, FACING);
    let mut e = None;
    for seed in 0..6 {
        e = Some(run.frame(at, &[], 300 + seed));
    }
    assert!(!run.estimator.converged());
    let expected = run.entry.map_from_door().inverse() * prior * at;
    assert_eq!(e.map(|e| e.door_from_base), Some(expected));
}

/// Regression (`seed001_long_range` trial 2): the initial search's offset view showed one
/// jamb, and the tracker halved the right hypothesis because its centre was in view.
#[test]
fn an_opening_with_one_edge_out_of_the_image_is_not_in_view() {
    let k = Intrinsics::LENS_6MM;
    let odom_from_optical = isometry(&base_from_optical());
    let half = Point2::new(0.0, 0.43);
    // 2 m ahead, on the optical axis: both edges inside the 43° field of view.
    assert!(opening_in_image(
        &odom_from_optical,
        &k,
        Point2::new(2.0, 0.0),
        half
    ));
    // Its centre 18° to the left: the centre images, the left edge does not.
    let centre = Point2::new(2.0, 2.0 * 18f64.to_radians().tan());
    assert!(in_image(&odom_from_optical, &k, centre));
    assert!(!opening_in_image(&odom_from_optical, &k, centre, half));
}

/// Regression (`seed001_short_range` trial 3): in the stationary initial search the true
/// opening (P 5.3, three frames) and one 0.8 m over (P 6.0, three frames) grew together;
/// the first to three confirmations replaced the prior, the gates shrank around it and
/// the robot drove into the wall. A rival door position holds the first correction back
/// until one outweighs the other; a hypothesis of the same opening does not.
#[test]
fn regression_a_rival_opening_a_door_width_over_held_back_the_first_correction() {
    let cfg = VdtConfig::default();
    let at = |x: f64, p: f64| temporal::TrackedHypothesis {
        centre_in_odom: Point2::new(x, 1.6),
        p,
        confirmations: 3,
    };
    let camera = Point2::new(0.4, 0.0);
    let wrong = at(0.82, 6.0);
    let truth = at(0.0, 5.3);
    assert!(!dominates(&[wrong, truth], &wrong, camera, &cfg));
    let later = at(0.0, 13.0);
    assert!(dominates(&[later, wrong], &later, camera, &cfg));
    // A hypothesis of the same opening 5 cm over (its casing's edges) is no rival, and
    // nor is one on the line of sight, 0.5 m deeper (one side read at another scale).
    assert!(dominates(&[wrong, at(0.87, 5.9)], &wrong, camera, &cfg));
    let deeper = wrong.centre_in_odom + (wrong.centre_in_odom - camera).scale(0.5 / 1.65);
    let on_sight = temporal::TrackedHypothesis {
        centre_in_odom: deeper,
        ..wrong
    };
    assert!(dominates(&[wrong, on_sight], &wrong, camera, &cfg));
}
