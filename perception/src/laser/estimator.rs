//! The `laser` pipeline's door estimator: the heuristic detector on each new scan, its
//! keypoints filtered by their geometric median in the believed map frame.

use super::detector::{HeuristicDoorDetector, LaserDoorDetection, LaserDoorParams, LaserNotFound};
use super::filter::GeometricMedianFilter;
use super::keypoint_detector::DoorKeypointDetector;
use crate::estimator::{DoorEstimate, DoorEstimator, EstimatorInput, NotFound};
use crate::map_prior::MapPriorEstimator;
use doorsim_msgs::draw::{Canvas, DrawFrame, Rgba, Shape};
use doorsim_msgs::{DoorKeypoints, Point2, Pose2};
use rand::RngCore;
use serde::{Deserialize, Serialize};

/// Settings of the live laser estimator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LaserEstimatorConfig {
    /// Detector parameters.
    pub detector: LaserDoorParams,
    /// Estimates in the geometric-median window (seed 000 §6).
    pub window: usize,
    /// Detection passes per scan: each later pass crops around the previous pass's door,
    /// which recovers doors that the database prior's crop cut.
    pub passes: usize,
    /// Once the filter holds estimates, a detection whose hinge lies further than this from
    /// the filtered hinge is rejected as an outlier, metres.
    pub max_jump_m: f64,
    /// Once the filter is steady, crop each scan around the filtered door instead of the
    /// database prior (the believed pose's heading error and odometry drift move the door
    /// away from the prior by more than the crop's margin on a long approach).
    pub track_estimate: bool,
    /// The detector runs only while the laser is at least this far from the door plane;
    /// closer, the leaf and frame are seen edge-on and the last estimate is kept, metres.
    pub min_plane_distance_m: f64,
}

impl Default for LaserEstimatorConfig {
    fn default() -> Self {
        Self {
            detector: LaserDoorParams {
                // Live use starts further away than the data set's 1 m, so the believed
                // pose's heading error moves the door further: allow more, and steady the
                // baseline with a metre of wall each side.
                max_prior_offset_m: 0.7,
                crop_margin_along_m: 0.75,
                crop_behind_m: 0.6,
                baseline_margin_m: 1.0,
                closed_profile_fit: true,
                ..LaserDoorParams::default()
            },
            window: 5,
            passes: 2,
            max_jump_m: 0.2,
            track_estimate: true,
            min_plane_distance_m: 0.6,
        }
    }
}

impl LaserEstimatorConfig {
    /// The settings for a learned detector: crops around the database prior only, the
    /// input distribution the networks were trained on (seed 000 §5.2–5.4); tracking the
    /// estimate measured worse with them (the regression suite's laser-cnn rows).
    pub fn learned() -> Self {
        Self {
            track_estimate: false,
            ..Self::default()
        }
    }
}

/// Counts of what the estimator did, for reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LaserEstimatorStats {
    /// Scans given to the detector.
    pub scans: u32,
    /// Scans with a detection accepted into the filter.
    pub accepted: u32,
    /// Detections rejected as jumps away from the filtered estimate.
    pub rejected: u32,
    /// Scans where no door was found.
    pub not_found: u32,
}

/// Door estimator from a 2D LiDAR and the door database (seed 000 §5.1 and §6): any
/// keypoint detector `D` (the heuristic by default, or a learned one) on each new scan,
/// filtered by the geometric median.
#[derive(Debug, Clone)]
pub struct LaserEstimator<R, D = HeuristicDoorDetector> {
    name: &'static str,
    config: LaserEstimatorConfig,
    detector: D,
    filter: GeometricMedianFilter,
    rng: R,
    last_scan_stamp_s: Option<f64>,
    /// Filtered keypoints in the believed map frame, and the opening angle.
    filtered: Option<(DoorKeypoints, f64)>,
    last_detection: Option<Result<LaserDoorDetection, LaserNotFound>>,
    stats: LaserEstimatorStats,
    near_plane: bool,
    /// The last filtered keypoints in the base frame.
    last_in_base: Option<DoorKeypoints>,
    /// The latest scan's detection in the believed map frame (keypoints, door line), when
    /// that scan found a door, and the scan's time, seconds: drawn while fresh.
    detection_in_map: Option<(DoorKeypoints, [Point2; 2], f64)>,
    /// Time of the latest observations, seconds.
    now_s: f64,
}

/// Detections in the filter after which it is steady: a later detection further than
/// [`LaserEstimatorConfig::max_jump_m`] is rejected.
const STEADY_DETECTIONS: usize = 3;

/// A detection older than this is not drawn: the overlay shows what the latest scans see,
/// not what one saw before the door was passed, seconds.
const DRAW_FRESH_S: f64 = 0.3;

impl<R: RngCore> LaserEstimator<R> {
    /// The heuristic estimator with `config`, drawing RANSAC samples from `rng`.
    pub fn new(config: LaserEstimatorConfig, rng: R) -> Self {
        let detector = HeuristicDoorDetector::new(config.detector.clone());
        Self::with_detector("laser", config, detector, rng)
    }
}

impl<R: RngCore, D: DoorKeypointDetector> LaserEstimator<R, D> {
    /// An estimator called `name` running `detector` (`config.detector` is the
    /// heuristic's and unused by others), drawing any random samples from `rng`.
    pub fn with_detector(
        name: &'static str,
        config: LaserEstimatorConfig,
        detector: D,
        rng: R,
    ) -> Self {
        Self {
            name,
            detector,
            filter: GeometricMedianFilter::new(config.window),
            config,
            rng,
            last_scan_stamp_s: None,
            filtered: None,
            last_detection: None,
            stats: LaserEstimatorStats::default(),
            near_plane: false,
            last_in_base: None,
            detection_in_map: None,
            now_s: 0.0,
        }
    }

    /// The outcome of the latest detector run, if any.
    pub fn last_detection(&self) -> Option<&Result<LaserDoorDetection, LaserNotFound>> {
        self.last_detection.as_ref()
    }

    /// What the estimator did so far.
    pub fn stats(&self) -> LaserEstimatorStats {
        self.stats
    }

    /// The filtered estimate once the filter holds enough detections to reject a jump.
    fn steady(&self) -> Option<(DoorKeypoints, f64)> {
        self.filtered
            .filter(|_| self.filter.len() >= STEADY_DETECTIONS)
    }

    fn detect(&mut self, input: &EstimatorInput<'_>, map_from_laser: Pose2) {
        let Some(scan) = input.scan else { return };
        self.stats.scans += 1;
        // Crop around the database door seen through the believed pose, or, with
        // `track_estimate`, around the filtered door once the filter is steady: the
        // believed pose drifts with odometry while the door stays put.
        let mut prior = input.door.clone();
        if let (true, Some((k, _))) = (self.config.track_estimate, self.steady()) {
            prior.hinge = k.hinge;
            prior.lock = k.lock;
        }
        let mut result = Err(LaserNotFound::NoDoorLine);
        for _ in 0..self.config.passes.max(1) {
            result = self
                .detector
                .detect_door(scan, &prior, map_from_laser, &mut self.rng);
            match &result {
                Ok(d) => {
                    let k = d.keypoints_in_laser.transformed(&map_from_laser);
                    prior.hinge = k.hinge;
                    prior.lock = k.lock;
                }
                Err(_) => break,
            }
        }
        self.detection_in_map = result.as_ref().ok().map(|d| {
            (
                d.keypoints_in_laser.transformed(&map_from_laser),
                d.door_line_in_laser
                    .map(|p| map_from_laser.transform_point(p)),
                scan.stamp_s,
            )
        });
        match &result {
            Ok(detection) => {
                let in_map = detection.keypoints_in_laser.transformed(&map_from_laser);
                let jump = self.steady().map(|(k, _)| k.hinge.distance(in_map.hinge));
                if jump.is_some_and(|j| j > self.config.max_jump_m) {
                    self.stats.rejected += 1;
                } else {
                    self.stats.accepted += 1;
                    self.filter.push(in_map, detection.opening_angle_rad);
                    self.filtered = self.filter.estimate();
                }
            }
            Err(_) => self.stats.not_found += 1,
        }
        self.last_detection = Some(result);
    }
}

impl<R: RngCore, D: DoorKeypointDetector> DoorEstimator for LaserEstimator<R, D> {
    fn name(&self) -> &'static str {
        self.name
    }

    /// Draws the latest scan's detection in the map while it is fresh (cleared once scans
    /// stop finding the door, e.g. after it is passed), why the latest scan found none, and
    /// the filtered estimate in the map.
    fn draw(&self, canvas: &mut dyn Canvas) {
        let fresh = self
            .detection_in_map
            .filter(|(_, _, stamp_s)| self.now_s - stamp_s <= DRAW_FRESH_S);
        if let (Some((k, line, _)), Some(Ok(d))) = (fresh, &self.last_detection) {
            draw_detection(canvas, &k, line, d);
        }
        if let Some(Err(e)) = &self.last_detection {
            canvas.draw(
                DrawFrame::Map,
                "estimate/detection",
                Shape::Text(format!("not found: {e}")),
            );
        }
        if let Some((k, _)) = self.filtered {
            canvas.draw(
                DrawFrame::Map,
                "estimate/filtered/keypoints",
                Shape::Points {
                    points: vec![k.hinge, k.lock, k.corner],
                    colour: Rgba::GREEN,
                    radius_m: 0.02,
                    labels: vec![],
                },
            );
        }
    }

    fn estimate(&mut self, input: &EstimatorInput<'_>) -> Result<DoorEstimate, NotFound> {
        self.now_s = input.stamp_s;
        let map_from_laser = input.believed_map_from_base * input.base_from_laser;
        // Distance of the laser from the door plane: the line through the filtered (or the
        // database) hinge and lock.
        let (hinge, lock) = match self.filtered {
            Some((k, _)) => (k.hinge, k.lock),
            None => (input.door.hinge, input.door.lock),
        };
        let plane_distance = match (lock - hinge).normalized() {
            Some(axis) => (map_from_laser.translation() - hinge).cross(axis).abs(),
            None => f64::INFINITY,
        };
        self.near_plane |= plane_distance < self.config.min_plane_distance_m;
        let new_scan = input
            .scan
            .is_some_and(|s| self.last_scan_stamp_s != Some(s.stamp_s));
        if new_scan && !self.near_plane {
            self.last_scan_stamp_s = input.scan.map(|s| s.stamp_s);
            self.detect(input, map_from_laser);
        }
        let Some((keypoints_in_map, opening_angle_rad)) = self.filtered else {
            return MapPriorEstimator::default().estimate(input);
        };
        let map_from_door = Pose2::from_parts(
            keypoints_in_map.hinge,
            (keypoints_in_map.lock - keypoints_in_map.hinge).angle(),
        );
        let base_from_map = input.believed_map_from_base.inverse();
        let keypoints_in_base = keypoints_in_map.transformed(&base_from_map);
        self.last_in_base = Some(keypoints_in_base);
        Ok(DoorEstimate {
            stamp_s: input.stamp_s,
            door_from_base: map_from_door.inverse() * input.believed_map_from_base,
            opening_angle_rad,
            keypoints_in_base,
        })
    }
}

/// One detection in the believed map frame: keypoints, door line, leaf, and its opening
/// angle and confidence as plots.
fn draw_detection(
    canvas: &mut dyn Canvas,
    k: &DoorKeypoints,
    door_line: [Point2; 2],
    d: &LaserDoorDetection,
) {
    canvas.draw(
        DrawFrame::Map,
        "estimate/detection/keypoints",
        Shape::Points {
            points: vec![k.hinge, k.lock, k.corner],
            colour: Rgba::ORANGE,
            radius_m: 0.025,
            labels: vec!["hinge".into(), "lock".into(), "corner".into()],
        },
    );
    canvas.draw(
        DrawFrame::Map,
        "estimate/detection/door_line",
        Shape::Lines {
            strips: vec![door_line.to_vec()],
            colour: Rgba::MAGENTA,
        },
    );
    canvas.draw(
        DrawFrame::Map,
        "estimate/detection/leaf",
        Shape::Lines {
            strips: vec![vec![k.hinge, k.corner], vec![k.hinge, k.lock]],
            colour: Rgba::ORANGE,
        },
    );
    canvas.draw(
        DrawFrame::Map,
        "detection/opening_angle_deg",
        Shape::Scalar(d.opening_angle_rad.to_degrees()),
    );
    canvas.draw(
        DrawFrame::Map,
        "detection/confidence",
        Shape::Scalar(d.confidence),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser::test_support::{closed_door_world, door, scan_of_boxes};
    use rand::SeedableRng;

    #[test]
    fn regression_the_last_detection_was_drawn_riding_with_the_robot_after_the_door() {
        use doorsim_msgs::draw::CollectingCanvas;
        let door = door();
        let map_from_base = Pose2::new(0.45, -1.2, 90f64.to_radians());
        let base_from_laser = Pose2::new(0.2, 0.0, 0.0);
        let mut estimator = LaserEstimator::new(
            LaserEstimatorConfig::default(),
            rand_chacha::ChaCha8Rng::seed_from_u64(1),
        );
        let scan = scan_of_boxes(&closed_door_world(), map_from_base * base_from_laser);
        let input = |stamp_s: f64, with_scan: bool| EstimatorInput {
            stamp_s,
            door: &door,
            believed_map_from_base: map_from_base,
            odom_from_base: map_from_base,
            map_from_odom: Pose2::IDENTITY,
            scan: with_scan.then_some(&scan),
            base_from_laser,
            camera: None,
            truth: None,
        };
        let drawn = |e: &LaserEstimator<_>| {
            let mut canvas = CollectingCanvas::default();
            e.draw(&mut canvas);
            canvas.drawn
        };
        assert!(estimator.estimate(&input(0.0, true)).is_ok());
        let now = drawn(&estimator);
        let keypoints = now
            .iter()
            .find(|(_, p, _)| p == "estimate/detection/keypoints")
            .map(|(frame, _, _)| *frame);
        // Drawn in the map, where the door is, not in the moving laser frame.
        assert_eq!(keypoints, Some(DrawFrame::Map));
        // A second later with no new scan the detection is stale: not drawn.
        assert!(estimator.estimate(&input(1.0, false)).is_ok());
        let later = drawn(&estimator);
        assert!(
            later
                .iter()
                .all(|(_, p, _)| !p.starts_with("estimate/detection/"))
        );
        assert!(
            later
                .iter()
                .any(|(_, p, _)| p == "estimate/filtered/keypoints")
        );
    }

    #[test]
    fn scans_correct_a_mislocalised_door_estimate_and_the_filter_keeps_it() {
        let door = door();
        let true_map_from_base = Pose2::new(0.45, -1.2, 90f64.to_radians());
        let base_from_laser = Pose2::new(0.2, 0.0, 0.0);
        // The robot believes itself 8 cm right, 5 cm back and turned by 6°.
        let believed = true_map_from_base * Pose2::new(-0.05, -0.08, 6f64.to_radians());
        let mut estimator = LaserEstimator::new(
            LaserEstimatorConfig::default(),
            rand_chacha::ChaCha8Rng::seed_from_u64(1),
        );
        let truth = DoorEstimate::from_map_pose(0.0, &door, true_map_from_base, 0.0);
        let dead_reckoning = DoorEstimate::from_map_pose(0.0, &door, believed, 0.0);
        let mut last = None;
        for k in 0..6 {
            let mut scan =
                scan_of_boxes(&closed_door_world(), true_map_from_base * base_from_laser);
            scan.stamp_s = f64::from(k) * 0.1;
            let input = EstimatorInput {
                stamp_s: scan.stamp_s,
                door: &door,
                believed_map_from_base: believed,
                odom_from_base: believed,
                map_from_odom: Pose2::IDENTITY,
                scan: Some(&scan),
                base_from_laser,
                camera: None,
                truth: None,
            };
            last = Some(estimator.estimate(&input).unwrap());
        }
        let estimate = last.unwrap();
        let error = estimate
            .keypoints_in_base
            .mean_distance(&truth.keypoints_in_base);
        let prior_error = dead_reckoning
            .keypoints_in_base
            .mean_distance(&truth.keypoints_in_base);
        assert!(prior_error > 0.05, "{prior_error}");
        assert!(error < 0.01, "keypoints off by {error} m");
        let d = estimate.door_from_base;
        let t = truth.door_from_base;
        assert!(
            d.translation().distance(t.translation()) < 0.01,
            "{d:?} vs {t:?}"
        );
        assert!((d.theta - t.theta).abs() < 1f64.to_radians());
        assert_eq!(estimator.stats().accepted, 6);
    }
}
