//! Wheel odometry's heading drift, calibrated online from sightings of one fixed landmark.
//!
//! A differential drive whose wheels roll with slightly different scale errors `e_l`,
//! `e_r` turns its odometry by the difference: to first order, with the odometry's own
//! increments `(ds', dθ')`,
//!
//! ```text
//! dθ = dθ' · (1 − (e_l + e_r)/2) − ds' · (e_r − e_l)/T
//! ```
//!
//! (`T` the track). The second term is a heading drift of `drift = −(e_r − e_l)/T` radians
//! per metre driven: on a 0.23 m track a 2 % difference is 5° per metre, and a base that
//! drives a metre past its last landmark sighting is 4 cm and 5° off where its odometry
//! says. The common scale term is 2 % of each turn and left out.
//!
//! A landmark that stands still gives the drift: every sighting, placed in the odometry
//! frame through the odometry re-integrated with the right drift, puts the landmark in
//! the same place and at the same angle. [`OdometryDrift::fit`] finds the drift that makes
//! the sightings agree best (the maximum a posteriori estimate under Gaussian sighting
//! noise and a Gaussian prior on the drift); [`OdometryDrift::odom_from_base`] is then the
//! odometry re-integrated with it. This is beyond seed 003, whose purpose (§1) it serves:
//! the correction of accumulated odometric error by natural landmarks.

use doorsim_msgs::{Point2, Pose2, normalize_angle};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Settings of the drift calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriftConfig {
    /// Standard deviation of the drift's prior (mean 0), radians per metre.
    pub prior_sigma_rad_per_m: f64,
    /// Largest drift searched, radians per metre (0: no calibration).
    pub max_rad_per_m: f64,
    /// Odometry ticks kept, at most (the oldest are forgotten first).
    pub max_ticks: usize,
}

impl Default for DriftConfig {
    fn default() -> Self {
        Self {
            prior_sigma_rad_per_m: 0.1,
            max_rad_per_m: 0.5,
            max_ticks: 4000,
        }
    }
}

/// One sighting of the landmark, in the base frame of the tick it was made at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandmarkSighting {
    /// The tick ([`OdometryDrift::record`]'s answer) the sighting belongs to.
    pub tick: u64,
    /// A point of the landmark, base frame, metres.
    pub point_in_base: Point2,
    /// A direction of the landmark (unit), base frame.
    pub axis_in_base: Point2,
    /// Standard deviation of the point, metres.
    pub point_sigma_m: f64,
    /// Standard deviation of the direction, radians.
    pub axis_sigma_rad: f64,
}

/// One odometry increment: the step `prev_from_next` and its forward distance (metres,
/// signed).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Increment {
    step: Pose2,
    ds_m: f64,
}

/// Least standard deviation a sighting is taken with (metres or radians): a zero would
/// make its weight infinite.
const MIN_SIGMA: f64 = 1e-6;

/// The odometry's ticks and its calibrated heading drift.
#[derive(Debug, Clone)]
pub struct OdometryDrift {
    config: DriftConfig,
    /// The calibrated `odom_from_base` at the oldest kept tick: the raw one at the first
    /// tick, moved on through each forgotten increment with the drift calibrated when it
    /// was forgotten (so that forgetting moves no later pose).
    anchor: Pose2,
    /// The tick number of the anchor.
    anchor_tick: u64,
    /// The increment into each later tick, oldest first.
    increments: VecDeque<Increment>,
    /// The time of each kept tick from the anchor's on, seconds.
    stamps_s: VecDeque<f64>,
    last_raw: Option<Pose2>,
    drift_rad_per_m: f64,
    /// The calibrated `odom_from_base` at the latest tick.
    latest: Pose2,
}

impl OdometryDrift {
    /// No ticks yet, no drift.
    pub fn new(config: DriftConfig) -> Self {
        Self {
            config,
            anchor: Pose2::IDENTITY,
            anchor_tick: 0,
            increments: VecDeque::new(),
            stamps_s: VecDeque::new(),
            last_raw: None,
            drift_rad_per_m: 0.0,
            latest: Pose2::IDENTITY,
        }
    }

    /// The calibrated drift, radians of heading per metre driven forward.
    pub fn drift_rad_per_m(&self) -> f64 {
        self.drift_rad_per_m
    }

    /// Records the raw `odom_from_base` of the tick at `stamp_s` (seconds, ascending);
    /// answers the tick's number.
    pub fn record(&mut self, stamp_s: f64, odom_from_base: Pose2) -> u64 {
        match self.last_raw {
            None => {
                self.anchor = odom_from_base;
                self.latest = odom_from_base;
            }
            Some(last) => {
                let step = last.inverse() * odom_from_base;
                let inc = Increment {
                    step,
                    ds_m: step.translation().norm().copysign(step.x),
                };
                self.increments.push_back(inc);
                self.latest = integrate(self.latest, inc, self.drift_rad_per_m);
            }
        }
        self.stamps_s.push_back(stamp_s);
        self.last_raw = Some(odom_from_base);
        while self.increments.len() > self.config.max_ticks.max(1) {
            let Some(first) = self.increments.pop_front() else {
                break;
            };
            self.stamps_s.pop_front();
            self.anchor = integrate(self.anchor, first, self.drift_rad_per_m);
            self.anchor_tick += 1;
        }
        self.latest_tick()
    }

    /// The latest tick's number.
    pub fn latest_tick(&self) -> u64 {
        self.anchor_tick + self.increments.len() as u64
    }

    /// The oldest tick still kept (sightings before it cannot be placed).
    pub fn oldest_tick(&self) -> u64 {
        self.anchor_tick
    }

    /// The kept tick nearest in time to `stamp_s` (seconds): the tick whose odometry a
    /// sensor frame taken then belongs to.
    pub fn tick_at(&self, stamp_s: f64) -> u64 {
        let after = self.stamps_s.partition_point(|&t| t < stamp_s);
        let nearest = match (after.checked_sub(1), self.stamps_s.get(after)) {
            (Some(before), Some(&t_after)) => {
                if stamp_s - self.stamps_s[before] <= t_after - stamp_s {
                    before
                } else {
                    after
                }
            }
            (Some(before), None) => before,
            (None, _) => 0,
        };
        self.anchor_tick + nearest as u64
    }

    /// The calibrated `odom_from_base` at the latest tick (the odometry frame anchored at
    /// the first tick).
    pub fn odom_from_base(&self) -> Pose2 {
        self.latest
    }

    /// The calibrated `odom_from_base` at each of `ticks` (any order; a tick outside the
    /// kept ones answers the nearest kept one's).
    pub fn odom_from_base_at(&self, ticks: &[u64]) -> Vec<Pose2> {
        self.poses(self.drift_rad_per_m, ticks)
    }

    /// Fits the drift to `sightings` of one fixed landmark (see the module docs) and keeps
    /// it; answers it. Fewer than two sightings of kept ticks keep the drift as it was.
    pub fn fit(&mut self, sightings: &[LandmarkSighting]) -> f64 {
        let kept: Vec<LandmarkSighting> = sightings
            .iter()
            .copied()
            .filter(|s| s.tick >= self.anchor_tick && s.tick <= self.latest_tick())
            .collect();
        let limit = self.config.max_rad_per_m.abs();
        if kept.len() < 2 || !(limit > 0.0 && limit.is_finite()) {
            return self.drift_rad_per_m;
        }
        let cost = |drift: f64| self.cost(drift, &kept);
        if let Some(drift) = minimise(cost, limit) {
            self.drift_rad_per_m = drift;
            self.latest = self.poses(drift, &[self.latest_tick()])[0];
        }
        self.drift_rad_per_m
    }

    /// The negative log posterior of `drift` (up to a constant and a factor 2): the
    /// sightings' scatter in the odometry frame re-integrated with it, and the prior.
    fn cost(&self, drift: f64, sightings: &[LandmarkSighting]) -> f64 {
        let ticks: Vec<u64> = sightings.iter().map(|s| s.tick).collect();
        let poses = self.poses(drift, &ticks);
        let placed: Vec<(Point2, f64)> = sightings
            .iter()
            .zip(&poses)
            .map(|(s, p)| {
                (
                    p.transform_point(s.point_in_base),
                    p.theta + s.axis_in_base.angle(),
                )
            })
            .collect();
        let weight = |sigma: f64| sigma.max(MIN_SIGMA).powi(-2);
        let point_w: Vec<f64> = sightings.iter().map(|s| weight(s.point_sigma_m)).collect();
        let axis_w: Vec<f64> = sightings.iter().map(|s| weight(s.axis_sigma_rad)).collect();
        let total_w: f64 = point_w.iter().sum();
        let mean = placed
            .iter()
            .zip(&point_w)
            .fold(Point2::ZERO, |acc, ((p, _), w)| acc + p.scale(*w))
            .scale(1.0 / total_w);
        let mean_axis = placed
            .iter()
            .zip(&axis_w)
            .fold(Point2::ZERO, |acc, ((_, a), w)| {
                acc + Point2::from_angle(*a).scale(*w)
            })
            .angle();
        let scatter: f64 = placed
            .iter()
            .zip(point_w.iter().zip(&axis_w))
            .map(|((p, a), (wp, wa))| {
                wp * (*p - mean).dot(*p - mean) + wa * normalize_angle(a - mean_axis).powi(2)
            })
            .sum();
        let prior = (drift / self.config.prior_sigma_rad_per_m.max(MIN_SIGMA)).powi(2);
        scatter + prior
    }

    /// `odom_from_base` at each of `ticks` (any order), re-integrated with `drift` from
    /// the anchor.
    fn poses(&self, drift: f64, ticks: &[u64]) -> Vec<Pose2> {
        let mut order: Vec<usize> = (0..ticks.len()).collect();
        order.sort_by_key(|&i| ticks[i]);
        let mut out = vec![self.anchor; ticks.len()];
        let mut pose = self.anchor;
        let mut at = self.anchor_tick;
        for i in order {
            let tick = ticks[i].clamp(self.anchor_tick, self.latest_tick());
            while at < tick {
                if let Some(inc) = self.increments.get((at - self.anchor_tick) as usize) {
                    pose = integrate(pose, *inc, drift);
                }
                at += 1;
            }
            out[i] = pose;
        }
        out
    }
}

/// `pose` moved by one increment, its turn corrected by `drift · ds` (and its translation
/// by half that turn, as a unicycle integrated at its mid-point heading moves).
fn integrate(pose: Pose2, inc: Increment, drift: f64) -> Pose2 {
    let turn = drift * inc.ds_m;
    let half_turn = Pose2::new(0.0, 0.0, 0.5 * turn);
    let translation = half_turn.transform_vector(inc.step.translation());
    pose * Pose2::from_parts(translation, inc.step.theta + turn)
}

/// The minimum of `cost` over `[-limit, limit]` (`limit` > 0): a grid, then golden
/// sections around the grid's best; none when no cost is finite.
fn minimise(cost: impl Fn(f64) -> f64, limit: f64) -> Option<f64> {
    const GRID: usize = 40;
    let finite = |x: f64| Some(cost(x)).filter(|c| c.is_finite());
    let step = 2.0 * limit / GRID as f64;
    let (best, _) = (0..=GRID)
        .map(|i| -limit + step * i as f64)
        .filter_map(|x| finite(x).map(|c| (x, c)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let (mut lo, mut hi) = ((best - step).max(-limit), (best + step).min(limit));
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let value = |x: f64| finite(x).unwrap_or(f64::INFINITY);
    for _ in 0..30 {
        let a = hi - ratio * (hi - lo);
        let b = lo + ratio * (hi - lo);
        if value(a) < value(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unicycle moved `ds` forward while it turns by `dtheta`, at its mid-point heading
    /// (as the simulator's odometry integrates its wheels).
    fn unicycle(pose: Pose2, ds: f64, dtheta: f64) -> Pose2 {
        let heading = pose.theta + 0.5 * dtheta;
        Pose2::new(
            pose.x + ds * heading.cos(),
            pose.y + ds * heading.sin(),
            normalize_angle(pose.theta + dtheta),
        )
    }

    /// Asserts that two poses agree within `tolerance` metres and radians.
    fn assert_near(a: Pose2, b: Pose2, tolerance: f64) {
        assert!(
            a.translation().distance(b.translation()) < tolerance
                && normalize_angle(a.theta - b.theta).abs() < tolerance,
            "{a:?} vs {b:?}"
        );
    }

    /// Drives a base 2 m along a weaving path in 200 ticks of 0.05 s, its odometry
    /// drifting by `drift` per metre; sights a fixed landmark every tenth tick.
    fn drive(
        config: DriftConfig,
        drift: f64,
        turn: f64,
    ) -> (OdometryDrift, Vec<LandmarkSighting>, Pose2) {
        let mut calib = OdometryDrift::new(config);
        let landmark = Point2::new(3.0, 0.5);
        let landmark_axis = 1.2;
        let mut truth = Pose2::IDENTITY;
        let mut raw = Pose2::IDENTITY;
        let mut sightings = Vec::new();
        calib.record(0.0, raw);
        for k in 0..200 {
            let (ds, dtheta) = (0.01, turn * (f64::from(k) * 0.05).sin());
            // The odometry reports the true turn minus the drift.
            raw = unicycle(raw, ds, dtheta - drift * ds);
            truth = unicycle(truth, ds, dtheta);
            let tick = calib.record(0.05 * f64::from(k + 1), raw);
            if k % 10 == 0 {
                let base_from_odom = truth.inverse();
                sightings.push(LandmarkSighting {
                    tick,
                    point_in_base: base_from_odom.transform_point(landmark),
                    axis_in_base: Point2::from_angle(landmark_axis - truth.theta),
                    point_sigma_m: 0.01,
                    axis_sigma_rad: 0.01,
                });
            }
        }
        (calib, sightings, truth)
    }

    #[test]
    fn the_drift_of_a_base_driving_past_a_landmark_is_recovered() {
        for drift in [-0.17, -0.05, 0.0, 0.08, 0.17] {
            let (mut calib, sightings, truth) = drive(DriftConfig::default(), drift, 0.01);
            let fitted = calib.fit(&sightings);
            assert!(
                (fitted - drift).abs() < 1e-3,
                "drift {drift}: fitted {fitted}"
            );
            assert_near(calib.odom_from_base(), truth, 1e-3);
        }
    }

    #[test]
    fn without_drift_the_calibrated_odometry_is_the_raw_one() {
        let (mut calib, sightings, _) = drive(DriftConfig::default(), 0.0, 0.02);
        calib.fit(&sightings);
        let raw = calib.last_raw.unwrap_or_default();
        assert_near(calib.odom_from_base(), raw, 1e-3);
    }

    #[test]
    fn one_sighting_keeps_the_drift_fitted_before() {
        let (mut calib, sightings, _) = drive(DriftConfig::default(), 0.1, 0.0);
        let fitted = calib.fit(&sightings);
        assert!((fitted - 0.1).abs() < 1e-3, "{fitted}");
        assert_eq!(calib.fit(&sightings[..1]), fitted);
    }

    #[test]
    fn a_standing_base_learns_nothing_and_keeps_the_prior() {
        let mut calib = OdometryDrift::new(DriftConfig::default());
        let sightings: Vec<LandmarkSighting> = (0..5)
            .map(|k| LandmarkSighting {
                tick: calib.record(f64::from(k), Pose2::IDENTITY),
                point_in_base: Point2::new(2.0, 0.01 * f64::from(k)),
                axis_in_base: Point2::new(0.0, 1.0),
                point_sigma_m: 0.01,
                axis_sigma_rad: 0.01,
            })
            .collect();
        assert!(calib.fit(&sightings).abs() < 1e-6);
    }

    #[test]
    fn forgotten_ticks_move_the_anchor_but_no_later_pose() {
        let config = DriftConfig {
            max_ticks: 100,
            ..DriftConfig::default()
        };
        let (mut calib, sightings, _) = drive(config, 0.15, 0.01);
        // Ticks 100 to 200 are kept (100 increments); their sightings give the drift.
        assert_eq!(calib.oldest_tick(), 100);
        assert!((calib.fit(&sightings) - 0.15).abs() < 2e-3);
        let kept = [150, 200];
        let before = calib.odom_from_base_at(&kept);
        let mut raw = calib.last_raw.unwrap_or_default();
        for k in 0..40 {
            raw = raw * Pose2::new(0.01, 0.0, 0.0);
            calib.record(10.05 + 0.05 * f64::from(k), raw);
        }
        assert_eq!(calib.oldest_tick(), 140);
        let after = calib.odom_from_base_at(&kept);
        for (b, a) in before.iter().zip(&after) {
            assert_near(*a, *b, 1e-9);
        }
    }

    #[test]
    fn a_frame_belongs_to_the_tick_nearest_its_stamp() {
        let mut calib = OdometryDrift::new(DriftConfig::default());
        for k in 0..5 {
            calib.record(
                0.05 * f64::from(k),
                Pose2::new(0.1 * f64::from(k), 0.0, 0.0),
            );
        }
        assert_eq!(calib.tick_at(0.11), 2);
        assert_eq!(calib.tick_at(0.14), 3);
        assert_eq!(calib.tick_at(-1.0), 0);
        assert_eq!(calib.tick_at(9.0), 4);
    }

    #[test]
    fn degenerate_settings_and_sightings_give_no_nan() {
        let (mut calib, mut sightings, _) = drive(
            DriftConfig {
                prior_sigma_rad_per_m: 0.0,
                ..DriftConfig::default()
            },
            0.1,
            0.0,
        );
        sightings[0].point_sigma_m = 0.0;
        assert!(calib.fit(&sightings).is_finite());
        let (mut off, sightings, _) = drive(
            DriftConfig {
                max_rad_per_m: f64::NAN,
                ..DriftConfig::default()
            },
            0.1,
            0.0,
        );
        assert_eq!(off.fit(&sightings), 0.0);
        assert!(off.odom_from_base().is_finite());
    }
}
