//! Door traversal as a stage machine: detect → align → (unlatch → push, for a closed
//! door and a robot with an arm) → pass → clear → done.
//!
//! Each stage carries its own data and, each tick, either keeps running with commands,
//! hands over to the next stage, or fails with a reason (its timeout). Everything is in
//! the door frame (origin at the hinge, +x towards the lock, +y the baseline's left
//! normal; the door plane is `y = 0`). The machine learns the start side from its first
//! door view and always drives to the other side.

use crate::go_to_pose::{GoToPose, GoToPoseGains};
use doorsim_msgs::{ArmCommand, ArmState, Point2, Pose2, Twist2, normalize_angle};
use serde::{Deserialize, Serialize};

/// What the stage machine needs to know of the door each tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoorView {
    /// Estimated pose of the base in the door frame.
    pub door_from_base: Pose2,
    /// The clear passage along the door's x axis, `[lo, hi]` metres.
    pub passage_x_m: [f64; 2],
    /// The goal position in the door frame, metres.
    pub goal_in_door: Point2,
    /// How far before the door plane the robot must be on the centre line, metres
    /// (longer when an open leaf reaches into the start side); at least the gains' pass
    /// distance.
    pub approach_distance_m: f64,
    /// Estimated opening angle, radians (≥ 0 towards the inside).
    pub opening_angle_rad: f64,
    /// The handle in the base frame, metres (for the unlatch stage).
    pub handle_in_base_m: [f64; 3],
}

/// The stages, by name (serialised as their snake-case names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageName {
    /// No door estimate yet; standing still.
    Detect,
    /// Going to the pre-door pose on the centre line, facing the door.
    Align,
    /// Pressing the handle down with the arm.
    Unlatch,
    /// Pushing the leaf open with the arm while creeping forward.
    Push,
    /// In the doorway, on the centre line, slowly.
    Pass,
    /// Beyond the door, heading for the goal.
    Clear,
    /// At the goal; commands are zero.
    Done,
    /// Seed 001 §3.1 state 1: the VDT takes the head, stops, reads the localiser once.
    Initialize,
    /// Seed 001 §3.1 state 2: looks straight, clockwise and counter-clockwise at the door.
    InitialSearch,
    /// Seed 001 §3.1 state 3: drives to the traverse point, the camera on the door.
    Servo,
    /// Seed 001 §3.1 state 4: at the traverse point, a last estimate and correction.
    FinalCorrection,
    /// Seed 001 §3.1 state 5 / §3.7: through the door on dead reckoning alone.
    BlindTraversal,
}

impl StageName {
    /// Every stage, in traversal order.
    pub const ALL: [StageName; 12] = [
        StageName::Detect,
        StageName::Align,
        StageName::Unlatch,
        StageName::Push,
        StageName::Pass,
        StageName::Clear,
        StageName::Done,
        StageName::Initialize,
        StageName::InitialSearch,
        StageName::Servo,
        StageName::FinalCorrection,
        StageName::BlindTraversal,
    ];

    /// The snake-case name, as in `results.jsonl`.
    pub const fn as_str(self) -> &'static str {
        match self {
            StageName::Detect => "detect",
            StageName::Align => "align",
            StageName::Unlatch => "unlatch",
            StageName::Push => "push",
            StageName::Pass => "pass",
            StageName::Clear => "clear",
            StageName::Done => "done",
            StageName::Initialize => "initialize",
            StageName::InitialSearch => "initial_search",
            StageName::Servo => "servo",
            StageName::FinalCorrection => "final_correction",
            StageName::BlindTraversal => "blind_traversal",
        }
    }
}

impl std::fmt::Display for StageName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Longest time each stage may run before the traversal fails, seconds (`None`: no limit).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StageTimeouts {
    /// Detect.
    pub detect: Option<f64>,
    /// Align.
    pub align: Option<f64>,
    /// Unlatch.
    pub unlatch: Option<f64>,
    /// Push.
    pub push: Option<f64>,
    /// Pass.
    pub pass: Option<f64>,
    /// Clear.
    pub clear: Option<f64>,
    /// VDT initialisation.
    pub initialize: Option<f64>,
    /// VDT initial search.
    pub initial_search: Option<f64>,
    /// VDT servo to the traverse point.
    pub servo: Option<f64>,
    /// VDT final pose correction.
    pub final_correction: Option<f64>,
    /// VDT blind traversal.
    pub blind_traversal: Option<f64>,
}

impl StageTimeouts {
    /// The failure of `stage`, entered at `entered_s`, if at `stamp_s` (seconds) it has
    /// run past its limit.
    pub fn expired(&self, stage: StageName, entered_s: f64, stamp_s: f64) -> Option<StageFailure> {
        self.of(stage)
            .filter(|limit| stamp_s - entered_s > *limit)
            .map(|_| StageFailure::Timeout(stage))
    }

    /// The limit of `stage`, seconds.
    pub fn of(&self, stage: StageName) -> Option<f64> {
        match stage {
            StageName::Detect => self.detect,
            StageName::Align => self.align,
            StageName::Unlatch => self.unlatch,
            StageName::Push => self.push,
            StageName::Pass => self.pass,
            StageName::Clear => self.clear,
            StageName::Done => None,
            StageName::Initialize => self.initialize,
            StageName::InitialSearch => self.initial_search,
            StageName::Servo => self.servo,
            StageName::FinalCorrection => self.final_correction,
            StageName::BlindTraversal => self.blind_traversal,
        }
    }
}

/// Why a traversal failed.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    thiserror::Error,
)]
pub enum StageFailure {
    /// A stage ran past its timeout.
    #[error("stage_timeout:{0}")]
    Timeout(StageName),
}

/// Where the traversal stands after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StageStatus {
    /// A stage is running.
    Running,
    /// Done: at the goal.
    Done,
    /// Failed; the machine stays in the failed stage with zero commands.
    Failed(StageFailure),
}

impl StageStatus {
    /// The status of a machine that failed (`failure`) or reached its done stage (`done`).
    pub fn of(failure: Option<StageFailure>, done: bool) -> Self {
        match (failure, done) {
            (Some(f), _) => StageStatus::Failed(f),
            (None, true) => StageStatus::Done,
            (None, false) => StageStatus::Running,
        }
    }
}

/// Gains and distances of the traversal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraversalGains {
    /// Cruise speed while aligning and clearing, m/s.
    pub approach_speed_mps: f64,
    /// Speed in the doorway, m/s.
    pub pass_speed_mps: f64,
    /// Shortest distance from the door plane where the pass begins, metres.
    pub pass_distance_m: f64,
    /// Distance beyond the door plane where the pass ends, metres.
    pub exit_distance_m: f64,
    /// Distance from the pre-door pose at which the pass begins, metres.
    pub pre_door_tolerance_m: f64,
    /// Look-ahead in the doorway, metres.
    pub pass_lookahead_m: f64,
    /// Proportional gain from heading error to yaw rate, 1/s.
    pub k_heading: f64,
    /// Largest yaw rate, rad/s.
    pub max_yaw_rate_radps: f64,
    /// Heading error beyond which the base turns on the spot, radians.
    pub turn_in_place_rad: f64,
    /// Distance to the goal at which the traversal is done, metres.
    pub goal_tolerance_m: f64,
    /// A door estimated less open than this is closed: unlatch and push it, radians.
    pub closed_below_rad: f64,
    /// Largest force the arm may apply to the handle or leaf, newtons.
    pub arm_force_n: f64,
    /// How long the handle must be held down before pushing, seconds.
    pub unlatch_hold_s: f64,
    /// The push ends when the leaf is this open, radians.
    pub pushed_open_rad: f64,
    /// Base speed while the arm pushes, m/s.
    pub push_speed_mps: f64,
}

impl Default for TraversalGains {
    fn default() -> Self {
        Self {
            approach_speed_mps: 0.5,
            pass_speed_mps: 0.35,
            pass_distance_m: 0.9,
            exit_distance_m: 0.6,
            pre_door_tolerance_m: 0.08,
            pass_lookahead_m: 0.5,
            k_heading: 2.5,
            max_yaw_rate_radps: 1.2,
            turn_in_place_rad: 1.0,
            goal_tolerance_m: 0.08,
            closed_below_rad: 0.05,
            arm_force_n: 40.0,
            unlatch_hold_s: 0.5,
            pushed_open_rad: 1.2,
            push_speed_mps: 0.05,
        }
    }
}

/// A stage and its own data. `side` is +1 when the robot started on the door's +y side.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    Detect,
    Align {
        side: f64,
    },
    Unlatch {
        side: f64,
        pressed_since_s: Option<f64>,
    },
    Push {
        side: f64,
    },
    Pass {
        side: f64,
    },
    Clear {
        side: f64,
    },
    Done,
}

impl Stage {
    fn name(&self) -> StageName {
        match self {
            Stage::Detect => StageName::Detect,
            Stage::Align { .. } => StageName::Align,
            Stage::Unlatch { .. } => StageName::Unlatch,
            Stage::Push { .. } => StageName::Push,
            Stage::Pass { .. } => StageName::Pass,
            Stage::Clear { .. } => StageName::Clear,
            Stage::Done => StageName::Done,
        }
    }
}

/// What the machine asks for in one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct StageOutput {
    /// Body twist of the base.
    pub twist: Twist2,
    /// Arm command, in the unlatch and push stages.
    pub arm: Option<ArmCommand>,
    /// Where the traversal stands.
    pub status: StageStatus,
}

/// The door-traversal stage machine.
#[derive(Debug, Clone, PartialEq)]
pub struct TraversalMachine {
    gains: TraversalGains,
    timeouts: StageTimeouts,
    has_arm: bool,
    stage: Stage,
    entered_s: f64,
    failure: Option<StageFailure>,
    /// The approach side, fixed when the door is first seen, and the latest door view.
    side: Option<f64>,
    last_view: Option<DoorView>,
}

/// Where the machine steers, in the door frame (origin at the hinge, +x to the lock):
/// the pre-door pose it aligns to and the centre line it then tracks, for drawing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedTargets {
    /// The estimated `door_from_base` the targets were computed with.
    pub door_from_base: Pose2,
    /// The pre-door pose on the centre line, facing the door, door frame.
    pub pre_door_in_door: Pose2,
    /// The centre line `x = center_x_m` (door frame, metres) from the pre-door pose to the
    /// goal's side, as its two ends.
    pub line_in_door: [Point2; 2],
}

/// Geometry of one tick in the door frame.
struct Frame {
    pose: Pose2,
    /// Signed distance still to go to the door plane (negative once past it).
    before_plane: f64,
    center_x: f64,
    toward_door: f64,
    approach_distance: f64,
}

impl Frame {
    fn new(view: &DoorView, side: f64, g: &TraversalGains) -> Self {
        let pose = view.door_from_base;
        Self {
            pose,
            before_plane: side * pose.y,
            center_x: 0.5 * (view.passage_x_m[0] + view.passage_x_m[1]),
            toward_door: if side > 0.0 {
                -std::f64::consts::FRAC_PI_2
            } else {
                std::f64::consts::FRAC_PI_2
            },
            approach_distance: view.approach_distance_m.max(g.pass_distance_m),
        }
    }

    fn pre_door(&self, side: f64) -> Pose2 {
        Pose2::new(
            self.center_x,
            side * self.approach_distance,
            self.toward_door,
        )
    }
}

impl TraversalMachine {
    /// A machine in the detect stage at time 0; `has_arm` enables unlatch → push.
    pub fn new(gains: TraversalGains, timeouts: StageTimeouts, has_arm: bool) -> Self {
        Self {
            gains,
            timeouts,
            has_arm,
            stage: Stage::Detect,
            entered_s: 0.0,
            failure: None,
            side: None,
            last_view: None,
        }
    }

    /// The pre-door pose and tracked line of the latest tick with a door view.
    pub fn targets(&self) -> Option<TrackedTargets> {
        let (view, side) = (self.last_view?, self.side?);
        let frame = Frame::new(&view, side, &self.gains);
        let pre_door = frame.pre_door(side);
        Some(TrackedTargets {
            door_from_base: view.door_from_base,
            pre_door_in_door: pre_door,
            line_in_door: [
                Point2::new(frame.center_x, pre_door.y),
                Point2::new(frame.center_x, view.goal_in_door.y),
            ],
        })
    }

    /// The current stage.
    pub fn stage(&self) -> StageName {
        self.stage.name()
    }

    /// Where the traversal stands.
    pub fn status(&self) -> StageStatus {
        StageStatus::of(self.failure, self.stage == Stage::Done)
    }

    /// Advances the machine at time `stamp_s` (seconds) on this tick's door view (`None`
    /// when there is no estimate) and arm state; returns its commands.
    pub fn tick(
        &mut self,
        stamp_s: f64,
        view: Option<&DoorView>,
        arm: Option<&ArmState>,
    ) -> StageOutput {
        let stopped = |status| StageOutput {
            twist: Twist2::default(),
            arm: None,
            status,
        };
        if let Some(failure) = self.failure {
            return stopped(StageStatus::Failed(failure));
        }
        let Some(view) = view else {
            return self.check_timeout(stamp_s, stopped(self.status()));
        };
        if self.stage == Stage::Detect {
            let side = if view.door_from_base.y >= 0.0 {
                1.0
            } else {
                -1.0
            };
            self.side = Some(side);
            self.enter(Stage::Align { side }, stamp_s);
        }
        self.last_view = Some(*view);
        if let Some(next) = self.transition(stamp_s, view, arm) {
            self.enter(next, stamp_s);
        }
        let (twist, arm) = self.command(view);
        let output = StageOutput {
            twist,
            arm,
            status: self.status(),
        };
        self.check_timeout(stamp_s, output)
    }

    fn enter(&mut self, stage: Stage, stamp_s: f64) {
        self.stage = stage;
        self.entered_s = stamp_s;
    }

    fn check_timeout(&mut self, stamp_s: f64, output: StageOutput) -> StageOutput {
        let Some(failure) = self
            .timeouts
            .expired(self.stage.name(), self.entered_s, stamp_s)
        else {
            return output;
        };
        self.failure = Some(failure);
        StageOutput {
            twist: Twist2::default(),
            arm: None,
            status: StageStatus::Failed(failure),
        }
    }

    /// The stage that follows the current one this tick, if it hands over.
    fn transition(
        &mut self,
        stamp_s: f64,
        view: &DoorView,
        arm: Option<&ArmState>,
    ) -> Option<Stage> {
        let g = &self.gains;
        match self.stage {
            Stage::Detect | Stage::Done => None,
            Stage::Align { side } => {
                let f = Frame::new(view, side, g);
                let at_pre_door = f
                    .pose
                    .translation()
                    .distance(f.pre_door(side).translation())
                    < g.pre_door_tolerance_m;
                let ready =
                    at_pre_door || f.before_plane < f.approach_distance - g.pre_door_tolerance_m;
                let closed = view.opening_angle_rad < g.closed_below_rad;
                match (ready, closed && self.has_arm) {
                    (false, _) => None,
                    (true, true) => Some(Stage::Unlatch {
                        side,
                        pressed_since_s: None,
                    }),
                    (true, false) => Some(Stage::Pass { side }),
                }
            }
            Stage::Unlatch { side, .. } => self.unlatch_transition(stamp_s, side, arm),
            Stage::Push { side } => {
                (view.opening_angle_rad >= g.pushed_open_rad).then_some(Stage::Pass { side })
            }
            Stage::Pass { side } => (-Frame::new(view, side, g).before_plane > g.exit_distance_m)
                .then_some(Stage::Clear { side }),
            Stage::Clear { side } => {
                let f = Frame::new(view, side, g);
                (f.pose.translation().distance(view.goal_in_door) < g.goal_tolerance_m)
                    .then_some(Stage::Done)
            }
        }
    }

    /// Unlatch: the handle counts as pressed once the arm feels half its force limit; after
    /// holding it for `unlatch_hold_s` the push begins. Releasing it restarts the hold
    /// (the stage's own data; its timeout keeps running).
    fn unlatch_transition(
        &mut self,
        stamp_s: f64,
        side: f64,
        arm: Option<&ArmState>,
    ) -> Option<Stage> {
        let g = self.gains;
        let pressing = arm.is_some_and(|a| a.force_n >= 0.5 * g.arm_force_n);
        let Stage::Unlatch {
            pressed_since_s, ..
        } = &mut self.stage
        else {
            return None;
        };
        match (pressing, *pressed_since_s) {
            (false, _) => *pressed_since_s = None,
            (true, None) => *pressed_since_s = Some(stamp_s),
            (true, Some(t0)) if stamp_s - t0 >= g.unlatch_hold_s => {
                return Some(Stage::Push { side });
            }
            (true, Some(_)) => {}
        }
        None
    }

    fn command(&self, view: &DoorView) -> (Twist2, Option<ArmCommand>) {
        let g = self.gains;
        match self.stage {
            Stage::Detect | Stage::Done => (Twist2::default(), None),
            Stage::Align { side } => {
                let f = Frame::new(view, side, &g);
                (goto(&g, 0.0, None, f.pose, f.pre_door(side)), None)
            }
            Stage::Unlatch { .. } => (Twist2::default(), Some(self.press_handle(view))),
            Stage::Push { side } => {
                let f = Frame::new(view, side, &g);
                let creep = follow_line(&g, f.pose, f.center_x, side, g.push_speed_mps);
                (creep, Some(self.push_leaf(view)))
            }
            Stage::Pass { side } => {
                let f = Frame::new(view, side, &g);
                (
                    follow_line(&g, f.pose, f.center_x, side, g.pass_speed_mps),
                    None,
                )
            }
            Stage::Clear { side } => {
                let f = Frame::new(view, side, &g);
                let goal = Pose2::from_parts(view.goal_in_door, f.toward_door);
                (
                    goto(&g, 0.5 * g.goal_tolerance_m, Some(0.0), f.pose, goal),
                    None,
                )
            }
        }
    }

    /// Press the handle straight down (−z of the base).
    fn press_handle(&self, view: &DoorView) -> ArmCommand {
        ArmCommand::Contact {
            point_in_base_m: view.handle_in_base_m,
            push_direction_in_base: [0.0, 0.0, -1.0],
            max_force_n: self.gains.arm_force_n,
        }
    }

    /// Push the leaf at the handle along the base's forward axis.
    fn push_leaf(&self, view: &DoorView) -> ArmCommand {
        ArmCommand::Contact {
            point_in_base_m: view.handle_in_base_m,
            push_direction_in_base: [1.0, 0.0, 0.0],
            max_force_n: self.gains.arm_force_n,
        }
    }
}

/// Go-to-pose with the traversal's speed limits.
pub(crate) fn goto(
    g: &TraversalGains,
    tolerance_m: f64,
    k_beta: Option<f64>,
    pose: Pose2,
    target: Pose2,
) -> Twist2 {
    let defaults = GoToPoseGains::default();
    let goto = GoToPose {
        gains: GoToPoseGains {
            max_speed_mps: g.approach_speed_mps,
            max_yaw_rate_radps: g.max_yaw_rate_radps,
            position_tolerance_m: tolerance_m,
            k_beta: k_beta.unwrap_or(defaults.k_beta),
            ..defaults
        },
    };
    goto.command(pose, target)
}

/// Pure pursuit of the line `x = center_x`, travelling towards `-side · y`.
pub(crate) fn follow_line(
    g: &TraversalGains,
    pose: Pose2,
    center_x: f64,
    side: f64,
    speed_mps: f64,
) -> Twist2 {
    let carrot = Point2::new(center_x, pose.y - side * g.pass_lookahead_m);
    let heading = (carrot - pose.translation()).angle();
    let error = normalize_angle(heading - pose.theta);
    let omega = (g.k_heading * error).clamp(-g.max_yaw_rate_radps, g.max_yaw_rate_radps);
    let v = if error.abs() > g.turn_in_place_rad {
        0.0
    } else {
        speed_mps * error.cos().powi(2)
    };
    Twist2 {
        v_mps: v,
        omega_radps: omega,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_targets_are_the_pre_door_pose_and_the_passage_centre_line() {
        let mut m =
            TraversalMachine::new(TraversalGains::default(), StageTimeouts::default(), false);
        assert!(m.targets().is_none());
        // Seen from y < 0 (side −1): the pre-door pose is 1.2 m before the plane, facing +y.
        m.tick(0.0, Some(&view(Pose2::new(0.3, -2.0, 1.0), 1.5)), None);
        let t = m
            .targets()
            .unwrap_or_else(|| panic!("targets after a view"));
        let centre = 0.5 * (0.04 + 0.9);
        assert!((t.pre_door_in_door.x - centre).abs() < 1e-12);
        assert!((t.pre_door_in_door.y + 1.2).abs() < 1e-12);
        assert!((t.pre_door_in_door.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(t.line_in_door[1], Point2::new(centre, 1.5));
    }

    fn view(pose: Pose2, opening_angle_rad: f64) -> DoorView {
        DoorView {
            door_from_base: pose,
            passage_x_m: [0.04, 0.9],
            goal_in_door: Point2::new(0.47, 1.5),
            approach_distance_m: 1.2,
            opening_angle_rad,
            handle_in_base_m: [0.8, 0.3, 1.05],
        }
    }

    fn machine(has_arm: bool, timeouts: StageTimeouts) -> TraversalMachine {
        TraversalMachine::new(TraversalGains::default(), timeouts, has_arm)
    }

    fn pressing(force_n: f64) -> ArmState {
        ArmState {
            joints: vec![],
            contact_in_base_m: Some([0.8, 0.3, 1.05]),
            force_n,
            tip_in_base_m: [0.8, 0.3, 1.05],
        }
    }

    #[test]
    fn unicycle_passes_the_door_on_its_centre_line_and_stops_at_the_goal() {
        let mut m = machine(false, StageTimeouts::default());
        let mut pose = Pose2::new(0.2, -2.0, 0.9);
        let dt = 0.02;
        let mut crossing_x = None;
        let mut seen = vec![];
        for i in 0..2000 {
            let out = m.tick(i as f64 * dt, Some(&view(pose, 1.5)), None);
            if seen.last() != Some(&m.stage()) {
                seen.push(m.stage());
            }
            let twist = out.twist;
            let next = Pose2::new(
                pose.x + twist.v_mps * pose.theta.cos() * dt,
                pose.y + twist.v_mps * pose.theta.sin() * dt,
                normalize_angle(pose.theta + twist.omega_radps * dt),
            );
            if pose.y < 0.0 && next.y >= 0.0 {
                crossing_x = Some(next.x);
            }
            pose = next;
        }
        use StageName::*;
        assert_eq!(seen, [Align, Pass, Clear, Done]);
        assert_eq!(m.status(), StageStatus::Done);
        let crossing_x = crossing_x.unwrap_or(f64::NAN);
        assert!((crossing_x - 0.47).abs() < 0.02, "crossed at {crossing_x}");
        assert!(
            pose.translation().distance(Point2::new(0.47, 1.5)) < 0.08,
            "{pose:?}"
        );
    }

    #[test]
    fn detect_waits_without_an_estimate_and_moves_nothing() {
        let mut m = machine(false, StageTimeouts::default());
        let out = m.tick(0.0, None, None);
        assert_eq!(
            (m.stage(), out.twist, out.status),
            (StageName::Detect, Twist2::default(), StageStatus::Running)
        );
    }

    #[test]
    fn the_first_estimate_hands_detect_over_to_align_in_the_same_tick() {
        let mut m = machine(false, StageTimeouts::default());
        let out = m.tick(0.0, Some(&view(Pose2::new(0.2, -2.0, 0.9), 1.5)), None);
        assert_eq!(m.stage(), StageName::Align);
        assert!(out.twist.v_mps > 0.0 || out.twist.omega_radps != 0.0);
    }

    #[test]
    fn align_hands_over_to_pass_at_the_pre_door_pose() {
        let mut m = machine(false, StageTimeouts::default());
        let at_pre_door = Pose2::new(0.47, -1.2, std::f64::consts::FRAC_PI_2);
        m.tick(0.0, Some(&view(at_pre_door, 1.5)), None);
        assert_eq!(m.stage(), StageName::Pass);
    }

    #[test]
    fn pass_hands_over_to_clear_past_the_exit_distance_and_clear_to_done_at_the_goal() {
        let mut m = machine(false, StageTimeouts::default());
        let up = std::f64::consts::FRAC_PI_2;
        m.tick(0.0, Some(&view(Pose2::new(0.47, -1.2, up), 1.5)), None);
        m.tick(0.1, Some(&view(Pose2::new(0.47, 0.3, up), 1.5)), None);
        assert_eq!(m.stage(), StageName::Pass);
        m.tick(0.2, Some(&view(Pose2::new(0.47, 0.61, up), 1.5)), None);
        assert_eq!(m.stage(), StageName::Clear);
        let out = m.tick(0.3, Some(&view(Pose2::new(0.47, 1.49, up), 1.5)), None);
        assert_eq!(
            (m.stage(), out.status),
            (StageName::Done, StageStatus::Done)
        );
        assert_eq!(out.twist, Twist2::default());
    }

    #[test]
    fn a_closed_door_is_unlatched_then_pushed_by_a_robot_with_an_arm() {
        let mut m = machine(true, StageTimeouts::default());
        let up = std::f64::consts::FRAC_PI_2;
        let at = Pose2::new(0.47, -1.2, up);
        let out = m.tick(0.0, Some(&view(at, 0.0)), None);
        assert_eq!(m.stage(), StageName::Unlatch);
        assert!(
            matches!(out.arm, Some(ArmCommand::Contact { push_direction_in_base: [_, _, z], .. }) if z < 0.0)
        );
        m.tick(0.1, Some(&view(at, 0.0)), Some(&pressing(30.0)));
        m.tick(0.4, Some(&view(at, 0.0)), Some(&pressing(30.0)));
        assert_eq!(m.stage(), StageName::Unlatch, "held 0.3 s of 0.5 s");
        m.tick(0.7, Some(&view(at, 0.0)), Some(&pressing(30.0)));
        assert_eq!(m.stage(), StageName::Push);
        m.tick(0.8, Some(&view(at, 0.6)), None);
        assert_eq!(m.stage(), StageName::Push);
        m.tick(0.9, Some(&view(at, 1.3)), None);
        assert_eq!(m.stage(), StageName::Pass);
    }

    #[test]
    fn releasing_the_handle_restarts_the_unlatch_hold() {
        let mut m = machine(true, StageTimeouts::default());
        let at = Pose2::new(0.47, -1.2, std::f64::consts::FRAC_PI_2);
        m.tick(0.0, Some(&view(at, 0.0)), None);
        m.tick(0.1, Some(&view(at, 0.0)), Some(&pressing(30.0)));
        m.tick(0.5, Some(&view(at, 0.0)), Some(&pressing(5.0)));
        m.tick(0.7, Some(&view(at, 0.0)), Some(&pressing(30.0)));
        m.tick(1.0, Some(&view(at, 0.0)), Some(&pressing(30.0)));
        assert_eq!(m.stage(), StageName::Unlatch);
    }

    #[test]
    fn a_closed_door_without_an_arm_goes_straight_to_pass() {
        let mut m = machine(false, StageTimeouts::default());
        m.tick(0.0, Some(&view(Pose2::new(0.47, -1.2, 1.57), 0.0)), None);
        assert_eq!(m.stage(), StageName::Pass);
    }

    #[test]
    fn a_stage_past_its_timeout_fails_naming_itself_and_stops() {
        let timeouts = StageTimeouts {
            detect: Some(1.0),
            ..StageTimeouts::default()
        };
        let mut m = machine(false, timeouts);
        assert_eq!(m.tick(1.0, None, None).status, StageStatus::Running);
        let out = m.tick(1.1, None, None);
        assert_eq!(
            out.status,
            StageStatus::Failed(StageFailure::Timeout(StageName::Detect))
        );
        let later = m.tick(1.2, Some(&view(Pose2::new(0.2, -2.0, 0.9), 1.5)), None);
        assert_eq!(
            (later.twist, m.stage()),
            (Twist2::default(), StageName::Detect)
        );
        assert_eq!(
            StageFailure::Timeout(StageName::Detect).to_string(),
            "stage_timeout:detect"
        );
    }
}
