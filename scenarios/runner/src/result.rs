//! What a trial produced: one line of `results.jsonl`.

use doorsim_control::StageFailure;
use doorsim_msgs::{Point2, Pose2};
use doorsim_sim::SurfaceKind;
use doorsim_stack::Pipeline;
use serde::{Deserialize, Serialize};

/// Seed 001 §4's safety distance to the frame, metres.
pub const SAFETY_DISTANCE_M: f64 = 0.06;
/// Seed 001 §4's centring tolerance at the door plane, metres.
pub const CENTERING_TOLERANCE_M: f64 = 0.05;

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Through the door and in the goal region without collision.
    Success,
    /// Anything else; see the reason.
    Failure,
}

/// Why a trial failed; serialised as `collision:<surface>`, `timeout`, `stuck`,
/// `goal_missed`, `camera_failed`, `stage_timeout:<stage>`,
/// `unfinished`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FailureReason {
    /// The robot touched something it must not.
    Collision(SurfaceKind),
    /// The trial's time limit passed.
    Timeout,
    /// The robot stopped moving before the goal.
    Stuck,
    /// The stack believed it was done, but the robot is not in the goal region.
    GoalMissed,
    /// The camera a camera-only pipeline needs could not render.
    CameraFailed,
    /// The stack's traversal failed (a stage timed out).
    Stage(StageFailure),
    /// The trial was stopped before its end.
    Unfinished,
}

impl std::fmt::Display for FailureReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Collision(kind) => write!(f, "collision:{}", kind.name()),
            Self::Timeout => f.write_str("timeout"),
            Self::Stuck => f.write_str("stuck"),
            Self::GoalMissed => f.write_str("goal_missed"),
            Self::CameraFailed => f.write_str("camera_failed"),
            Self::Stage(failure) => write!(f, "{failure}"),
            Self::Unfinished => f.write_str("unfinished"),
        }
    }
}

impl std::str::FromStr for FailureReason {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let simple = [
            Self::Timeout,
            Self::Stuck,
            Self::GoalMissed,
            Self::CameraFailed,
            Self::Unfinished,
        ];
        let surfaces = SurfaceKind::ALL.map(Self::Collision);
        simple
            .into_iter()
            .chain(surfaces)
            .chain(StageFailure::all().map(Self::Stage))
            .find(|r| r.to_string() == text)
            .ok_or_else(|| format!("unknown failure reason '{text}'"))
    }
}

impl Serialize for FailureReason {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for FailureReason {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// The collision that ended a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionReport {
    /// When, seconds.
    pub time_s: f64,
    /// Where on the robot, map frame, metres.
    pub point_in_map: Point2,
    /// What was hit: wall, frame, door_leaf, obstacle.
    pub surface: SurfaceKind,
    /// Index of that wall, door or obstacle in the scenario.
    pub index: u32,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// Time spent in one traversal stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTime {
    /// Stage name (`detect`, `align`, `unlatch`, `push`, `pass`, `clear`, `done`).
    pub stage: String,
    /// When the stage was entered, seconds.
    pub entered_s: f64,
    /// How long it lasted (to the next stage or the trial's end), seconds.
    pub duration_s: f64,
    /// How far the stack's door estimate was off when it entered the stage (absent when
    /// it had none): what the stage started from, for triage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_error: Option<EstimateError>,
}

/// Error of an estimated `door_from_base` against the truth, in the door frame (origin
/// at the hinge, +x to the lock, +y the baseline's left normal).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EstimateError {
    /// Estimated minus true base position along the door plane, metres.
    pub along_m: f64,
    /// Estimated minus true base position along the door normal (depth), metres.
    pub across_m: f64,
    /// Estimated minus true base heading, radians in (−π, π].
    pub yaw_rad: f64,
    /// Distance between the estimated and the true opening centre as the robot sees them
    /// (base frame), metres: the door's own position error. `along_m` and `across_m` are
    /// the robot's position in the door's frame, so they add the yaw error times the
    /// distance to the door (1° from 2 m is 3.5 cm). Absent in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub door_centre_m: Option<f64>,
    /// The estimated opening centre's error along the true door plane (+x to the lock),
    /// metres: where the robot steering on the estimate crosses the plane, against the
    /// middle of the opening. Absent in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub door_centre_lateral_m: Option<f64>,
    /// The estimated opening centre's error along the true door normal (+y), metres: a
    /// depth error, which moves where the robot stops but not where it crosses. Absent
    /// in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub door_centre_depth_m: Option<f64>,
}

impl EstimateError {
    /// The error of `estimated` against `truth`, both `door_from_base`, with the opening's
    /// centre at `centre_in_door` (door frame, metres).
    pub fn of(estimated: Pose2, truth: Pose2, centre_in_door: Point2) -> Self {
        let seen = |door_from_base: Pose2| door_from_base.inverse().transform_point(centre_in_door);
        let (believed, actual) = (seen(estimated), seen(truth));
        // The estimated centre, as the robot sees it, put into the true door frame.
        let in_true_door = truth.transform_point(believed) - centre_in_door;
        Self {
            along_m: estimated.x - truth.x,
            across_m: estimated.y - truth.y,
            yaw_rad: doorsim_msgs::normalize_angle(estimated.theta - truth.theta),
            door_centre_m: Some(believed.distance(actual)),
            door_centre_lateral_m: Some(in_true_door.x),
            door_centre_depth_m: Some(in_true_door.y),
        }
    }
}

/// One trial's result: a line of `results.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Scenario name.
    pub scenario: String,
    /// Pipeline name.
    pub pipeline: Pipeline,
    /// Trial index within the scenario.
    pub trial: u64,
    /// Trial seed (derived from the scenario seed and the trial index).
    pub seed: u64,
    /// Outcome.
    pub outcome: Outcome,
    /// Failure reason.
    pub reason: Option<FailureReason>,
    /// Simulated time at the end, seconds.
    pub time_s: f64,
    /// Length of the true path, metres.
    pub path_length_m: f64,
    /// Whether the robot centre crossed the door plane inside the opening, away from its
    /// start: the trials whose clearance and deviation the summary aggregates.
    #[serde(default)]
    pub passed_door: bool,
    /// Smallest footprint-to-frame distance while within 1 m of the door plane, metres
    /// (measured for every trial; meaningful as a passing clearance when `passed_door`).
    pub min_clearance_m: Option<f64>,
    /// |x − x_centre| of the robot centre where it first crossed the door plane, metres;
    /// `x_centre` is the middle of the clear passage then (see `Scorer`).
    pub lateral_deviation_m: Option<f64>,
    /// Contacts that began during the trial (allowed leaf pushes included).
    pub contacts: u32,
    /// The ending collision, if any.
    pub collision: Option<CollisionReport>,
    /// True start pose, map.
    pub start: Pose2,
    /// Believed start pose, map.
    pub believed_start: Pose2,
    /// Initial opening angle of the task door, degrees.
    pub door_angle_deg: f64,
    /// The traversal stage the trial ended in.
    pub stage: String,
    /// Time in each stage, in the order they ran.
    #[serde(default)]
    pub stage_times: Vec<StageTime>,
    /// The task door's opening width (hinge to lock), metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub door_width_m: Option<f64>,
    /// Distance from the true start to the task door's centre, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_distance_m: Option<f64>,
    /// Retries the stack made of a failed stage (absent when none): each unlatch that
    /// slipped off the handle, found the leaf still latched or saw it swung back shut.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub retries: u32,
    /// The injected faults that fired, in the order they first did (absent when none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<crate::faults::FaultEvent>,
    /// Wall-clock time of the trial, seconds (the only non-deterministic field).
    pub wall_time_s: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_door_turned_about_its_centre_is_off_along_by_the_distance_but_not_in_its_centre() {
        let centre = Point2::new(0.45, 0.0);
        // The robot 2 m before the opening's centre, facing it.
        let truth = Pose2::new(0.45, -2.0, std::f64::consts::FRAC_PI_2);
        // The estimate turns the door by 1° about its centre: in the door frame the robot
        // turns by −1° about the centre.
        let turn = Pose2::from_parts(centre, 0.0)
            * Pose2::new(0.0, 0.0, -1f64.to_radians())
            * Pose2::from_parts(-centre, 0.0);
        let e = EstimateError::of(turn * truth, truth, centre);
        assert!(
            (e.along_m.abs() - 2.0 * 1f64.to_radians()).abs() < 1e-3,
            "{e:?}"
        );
        assert!(e.door_centre_m.is_some_and(|d| d < 1e-9), "{e:?}");
        // Turned about the robot instead, the door's centre moves by the same 3.5 cm.
        let turned = truth * Pose2::new(0.0, 0.0, 1f64.to_radians());
        let e = EstimateError::of(turned, truth, centre);
        assert!(e.along_m.abs() < 1e-9, "{e:?}");
        let d = e.door_centre_m.unwrap_or(f64::NAN);
        assert!((d - 2.0 * 1f64.to_radians()).abs() < 1e-3, "{e:?}");
        // Facing the door from 2 m, that is along the plane, not in depth.
        let lateral = e.door_centre_lateral_m.unwrap_or(f64::NAN);
        assert!((lateral.abs() - d).abs() < 1e-4, "{e:?}");
        assert!(
            e.door_centre_depth_m.is_some_and(|y| y.abs() < 1e-3),
            "{e:?}"
        );
    }

    #[test]
    fn the_centre_error_splits_into_lateral_and_depth_in_the_true_door_frame() {
        let centre = Point2::new(0.45, 0.0);
        let truth = Pose2::new(0.45, -2.0, std::f64::consts::FRAC_PI_2);
        // The robot believes itself 3 cm nearer the lock and 10 cm nearer the door: it
        // sees the opening 3 cm further towards the hinge and 10 cm nearer.
        let estimated = Pose2::new(0.48, -1.9, std::f64::consts::FRAC_PI_2);
        let e = EstimateError::of(estimated, truth, centre);
        let lateral = e.door_centre_lateral_m.unwrap_or(f64::NAN);
        let depth = e.door_centre_depth_m.unwrap_or(f64::NAN);
        assert!((lateral + 0.03).abs() < 1e-9, "{e:?}");
        assert!((depth + 0.10).abs() < 1e-9, "{e:?}");
        let d = e.door_centre_m.unwrap_or(f64::NAN);
        assert!((d - lateral.hypot(depth)).abs() < 1e-9, "{e:?}");
    }
}
