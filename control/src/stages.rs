//! Door traversal as a stage machine: detect → align → (unlatch → push, for a closed
//! door and a robot with an arm) → pass → clear → done.
//!
//! Each stage carries its own data and, each tick, either keeps running with commands,
//! hands over to the next stage, or fails with a reason (its timeout). Everything is in
//! the door frame (origin at the hinge, +x towards the lock, +y the baseline's left
//! normal; the door plane is `y = 0`). The machine learns the start side from its first
//! door view and always drives to the other side.

use crate::go_to_pose::{GoToPose, GoToPoseGains};
use crate::opening::{HandleBearing, LeafInBase, OpeningGains, Press};
use doorsim_msgs::{ArmCommand, ArmSpec, ArmState, Point2, Pose2, Twist2, normalize_angle};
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
    /// The leaf and its handle in the base frame (for the unlatch and push stages).
    pub leaf: LeafInBase,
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
    /// Beyond seed 001: close before the door, the head looks at each jamb and the
    /// estimate is shifted onto them (the uncalibrated camera's bearing error, read at
    /// about half the distance), then the base turns to face the passage.
    NearCorrection,
    /// Seed 001 §3.1 state 5 / §3.7: through the door on dead reckoning alone.
    BlindTraversal,
    /// Seed 002 §3.5: standing still, the pan-tilt head takes a phase's views and the
    /// door frame is searched for in them.
    Look,
    /// Seed 002 §3.5: between phases, turning and driving on odometry towards the next
    /// phase's viewpoint.
    Approach,
}

impl StageName {
    /// Every stage, in traversal order.
    pub const ALL: [StageName; 15] = [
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
        StageName::NearCorrection,
        StageName::BlindTraversal,
        StageName::Look,
        StageName::Approach,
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
            StageName::NearCorrection => "near_correction",
            StageName::BlindTraversal => "blind_traversal",
            StageName::Look => "look",
            StageName::Approach => "approach",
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
    /// VDT near correction.
    pub near_correction: Option<f64>,
    /// VDT blind traversal.
    pub blind_traversal: Option<f64>,
    /// Playbot: one phase's views and search.
    pub look: Option<f64>,
    /// Playbot: driving between phases.
    pub approach: Option<f64>,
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
            StageName::NearCorrection => self.near_correction,
            StageName::BlindTraversal => self.blind_traversal,
            StageName::Look => self.look,
            StageName::Approach => self.approach,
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
    /// A stage was retried as often as allowed and failed again.
    #[error("retries_exhausted:{0}")]
    RetriesExhausted(StageName),
    /// The controller itself failed in this stage (a hosted controller raised, answered
    /// nonsense or exited); its message is on stderr.
    #[error("controller_failed:{0}")]
    ControllerFailed(StageName),
    /// The door was recognised closed and the robot, with no arm to open it, stopped
    /// before it in this stage (seed 003's gating).
    #[error("door_closed:{0}")]
    DoorClosed(StageName),
    /// A flight of stairs was recognised in the way and the robot stopped short of it in
    /// this stage (seed 003's gating: stairs are a hazard the base must not approach).
    #[error("stairs_ahead:{0}")]
    StairsAhead(StageName),
}

impl StageFailure {
    /// Every failure of every stage, for parsing names back.
    pub fn all() -> impl Iterator<Item = StageFailure> {
        StageName::ALL.into_iter().flat_map(|s| {
            [
                StageFailure::Timeout(s),
                StageFailure::RetriesExhausted(s),
                StageFailure::ControllerFailed(s),
                StageFailure::DoorClosed(s),
                StageFailure::StairsAhead(s),
            ]
        })
    }

    /// The stage that failed.
    pub fn stage(self) -> StageName {
        match self {
            StageFailure::Timeout(s)
            | StageFailure::RetriesExhausted(s)
            | StageFailure::ControllerFailed(s)
            | StageFailure::DoorClosed(s)
            | StageFailure::StairsAhead(s) => s,
        }
    }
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
    /// How the arm opens a closed door (absent in older logs: the defaults).
    #[serde(default)]
    pub opening: OpeningGains,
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
            opening: OpeningGains::default(),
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
        phase: UnlatchPhase,
        since_s: f64,
    },
    Push {
        side: f64,
        phase: PushPhase,
        since_s: f64,
    },
    Pass {
        side: f64,
    },
    Clear {
        side: f64,
    },
    Done,
}

/// The unlatch stage's steps (seed 002 §4.2): probe the face once, reach above the
/// lever, then turn it along its circle and hold it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum UnlatchPhase {
    /// Touching the face above the handle (`second`: nearer the hinge) to find how deep
    /// it really is; moving in since the time given once the tip reached the probe's
    /// start.
    Probe {
        second: bool,
        moving_since_s: Option<f64>,
    },
    Reach,
    Turn,
}

/// The push stage's steps: into the face through the held lever until the leaf moves
/// off its latch, then on the face as it swings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PushPhase {
    ThroughHandle,
    Face,
}

/// Radius of the arm's contact tip the face push allows for, metres.
const TIP_RADIUS_M: f64 = 0.02;
/// Contact force below which the tip is taken to have lost the lever, newtons.
const LOST_CONTACT_N: f64 = 1.0;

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
    /// Unlatch attempts that failed and were retried.
    retries: u32,
    /// The arm's kinematics, when known (for what its tip can reach).
    arm: Option<ArmSpec>,
    /// The leaf's opening the face push works at, radians.
    pushed_rad: f64,
    /// Time of the previous tick with a door view, seconds.
    last_tick_s: Option<f64>,
    /// How far the probed face lies towards the robot from the estimate's at the pivot
    /// and nearer the hinge, metres: the first once touched, both once probed.
    face_offsets_m: [Option<f64>; 2],
    /// A camera's bearing to the handle's keyslot, if the stack has one.
    handle_bearing: Option<HandleBearing>,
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
            retries: 0,
            arm: None,
            pushed_rad: 0.0,
            last_tick_s: None,
            face_offsets_m: [None; 2],
            handle_bearing: None,
        }
    }

    /// A camera's bearing to the handle's keyslot, base frame, from now on (`None`: the
    /// estimate's handle as it is). The lever is sought where the bearing meets the
    /// face the probes felt (seed 002 §4.2 takes the keyslot's depth from stereo).
    pub fn set_handle_bearing(&mut self, bearing: Option<HandleBearing>) {
        self.handle_bearing = bearing;
    }

    /// The same machine told its arm's kinematics, so that it pushes only where the
    /// tip reaches.
    pub fn with_arm(mut self, arm: Option<ArmSpec>) -> Self {
        self.arm = arm;
        self
    }

    /// How many times the unlatch was retried (after a slip, a leaf still latched, or
    /// one the closer swung back).
    pub fn retries(&self) -> u32 {
        self.retries
    }

    /// The pre-door pose and tracked line of the latest tick with a door view.
    pub fn targets(&self) -> Option<TrackedTargets> {
        let (view, side) = (self.last_view?, self.side?);
        let frame = self.frame(&view, side);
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
        self.last_tick_s = Some(stamp_s);
        if let Some(failure) = self.failure {
            return stopped(StageStatus::Failed(failure));
        }
        let (twist, arm) = self.command(view, stamp_s);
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
                let f = self.frame(view, side);
                let at_pre_door = f
                    .pose
                    .translation()
                    .distance(f.pre_door(side).translation())
                    < g.pre_door_tolerance_m;
                let ready =
                    at_pre_door || f.before_plane < f.approach_distance - g.pre_door_tolerance_m;
                match (ready, self.opens(view)) {
                    (false, _) => None,
                    (true, true) => Some(Stage::Unlatch {
                        side,
                        phase: if self.face_offsets_m[1].is_some() {
                            UnlatchPhase::Reach
                        } else {
                            UnlatchPhase::Probe {
                                second: false,
                                moving_since_s: None,
                            }
                        },
                        since_s: stamp_s,
                    }),
                    (true, false) => Some(Stage::Pass { side }),
                }
            }
            Stage::Unlatch {
                side,
                phase,
                since_s,
            } => self.unlatch_transition(stamp_s, side, phase, since_s, view, arm),
            Stage::Push {
                side,
                phase,
                since_s,
            } => self.push_transition(stamp_s, side, phase, since_s, view, arm),
            Stage::Pass { side } => (-Frame::new(view, side, g).before_plane > g.exit_distance_m)
                .then_some(Stage::Clear { side }),
            Stage::Clear { side } => {
                let f = Frame::new(view, side, g);
                (f.pose.translation().distance(view.goal_in_door) < g.goal_tolerance_m)
                    .then_some(Stage::Done)
            }
        }
    }

    /// Whether the robot opens this door with its arm: it has one and the door is closed.
    fn opens(&self, view: &DoorView) -> bool {
        self.has_arm && view.opening_angle_rad < self.gains.closed_below_rad
    }

    /// The tick's geometry; a door the arm opens is approached to its working distance.
    fn frame(&self, view: &DoorView, side: f64) -> Frame {
        let mut f = Frame::new(view, side, &self.gains);
        if self.opens(view) {
            f.approach_distance = self.gains.opening.working_distance_m;
        }
        f
    }

    /// Unlatch: reach above the lever (or give up reaching after a while and turn from
    /// where the tip is), then turn along the circle to `turn_deg` and hold it
    /// `unlatch_hold_s`; a tip that loses the lever on the way has slipped: retry.
    fn unlatch_transition(
        &mut self,
        stamp_s: f64,
        side: f64,
        phase: UnlatchPhase,
        since_s: f64,
        view: &DoorView,
        arm: Option<&ArmState>,
    ) -> Option<Stage> {
        let o = self.gains.opening;
        let elapsed = stamp_s - since_s;
        match phase {
            UnlatchPhase::Probe {
                second,
                moving_since_s,
            } => self.probe_transition(stamp_s, side, (second, moving_since_s), since_s, view, arm),
            UnlatchPhase::Reach => {
                let start = self.lever_leaf(view).above_lever(&o).point_m;
                let there =
                    arm.is_some_and(|a| distance3(a.tip_in_base_m, start) < o.reach_tolerance_m);
                (there || elapsed > o.reach_timeout_s).then_some(Stage::Unlatch {
                    side,
                    phase: UnlatchPhase::Turn,
                    since_s: stamp_s,
                })
            }
            UnlatchPhase::Turn => {
                let deg = self.turn_deg(since_s, stamp_s);
                let pressing = arm.is_some_and(|a| a.force_n >= LOST_CONTACT_N);
                if deg > 0.5 * o.turn_deg && !pressing {
                    return self.retry(stamp_s, side);
                }
                let held = elapsed - (o.turn_deg - o.start_deg) / o.turn_rate_degps;
                (held >= self.gains.unlatch_hold_s).then_some(Stage::Push {
                    side,
                    phase: PushPhase::ThroughHandle,
                    since_s: stamp_s,
                })
            }
        }
    }

    /// Probe: to the probe's start, then in towards the face until the tip touches it
    /// or the probe has gone its whole depth (no correction there); the first probe
    /// above the pivot, the second nearer the hinge, then the reach above the lever,
    /// the estimate's face moved to the one felt.
    fn probe_transition(
        &mut self,
        stamp_s: f64,
        side: f64,
        (second, moving_since_s): (bool, Option<f64>),
        since_s: f64,
        view: &DoorView,
        arm: Option<&ArmState>,
    ) -> Option<Stage> {
        let o = self.gains.opening;
        let next = |phase| Stage::Unlatch {
            side,
            phase,
            since_s: stamp_s,
        };
        let Some(moving) = moving_since_s else {
            let start = view.leaf.probe(&o, 0.0, second).point_m;
            let there =
                arm.is_some_and(|a| distance3(a.tip_in_base_m, start) < o.reach_tolerance_m);
            return (there || stamp_s - since_s > o.reach_timeout_s).then(|| {
                next(UnlatchPhase::Probe {
                    second,
                    moving_since_s: Some(stamp_s),
                })
            });
        };
        let full = (o.probe_start_m + o.probe_depth_m) / o.probe_speed_mps.max(1e-6);
        let felt = match arm.filter(|a| a.force_n >= LOST_CONTACT_N) {
            Some(a) => Some(view.leaf.face_offset(a.tip_in_base_m, TIP_RADIUS_M)),
            None if stamp_s - moving > full + 1.0 => None,
            None => return None,
        };
        let i = usize::from(second);
        self.face_offsets_m[i] = Some(felt.or(self.face_offsets_m[0]).unwrap_or(0.0));
        Some(if second {
            next(UnlatchPhase::Reach)
        } else {
            next(UnlatchPhase::Probe {
                second: true,
                moving_since_s: None,
            })
        })
    }

    /// Push: through the held lever until the leaf cracks open (else it is still
    /// latched: retry), then on the face until it is open enough to pass (a leaf the
    /// closer swings back shut: retry). The opening is the estimate's or, when larger,
    /// the one the arm's tip feels.
    fn push_transition(
        &mut self,
        stamp_s: f64,
        side: f64,
        phase: PushPhase,
        since_s: f64,
        view: &DoorView,
        arm: Option<&ArmState>,
    ) -> Option<Stage> {
        let g = self.gains;
        let cracked = g.opening.cracked_deg.to_radians();
        let elapsed = stamp_s - since_s;
        let standoff = match phase {
            PushPhase::ThroughHandle => g.opening.lever_standoff_m,
            PushPhase::Face => TIP_RADIUS_M,
        };
        let felt = arm
            .filter(|a| a.force_n >= LOST_CONTACT_N)
            .map_or(0.0, |a| {
                self.probed_leaf(view)
                    .opening_at_tip(a.tip_in_base_m, standoff)
            });
        let opening = view.opening_angle_rad.max(felt);
        // The tip presses on a leaf back at its latch.
        let touching = arm.is_some_and(|a| a.force_n >= LOST_CONTACT_N);
        let felt_closed = touching && opening < 0.5 * cracked;
        if phase == PushPhase::Face {
            self.follow_leaf(stamp_s, touching, opening);
        }
        // The tip let go of the lever: the leaf moved off it (or it slipped, which the
        // face push then finds shut).
        let let_go = !touching && elapsed > 0.3;
        match phase {
            PushPhase::ThroughHandle if opening >= cracked || let_go => {
                self.pushed_rad = opening.max(cracked);
                Some(Stage::Push {
                    side,
                    phase: PushPhase::Face,
                    since_s: stamp_s,
                })
            }
            PushPhase::ThroughHandle if elapsed > g.opening.crack_timeout_s => {
                self.retry(stamp_s, side)
            }
            PushPhase::ThroughHandle => None,
            PushPhase::Face if opening >= g.pushed_open_rad => Some(Stage::Pass { side }),
            PushPhase::Face if felt_closed && elapsed > 1.0 => self.retry(stamp_s, side),
            PushPhase::Face => None,
        }
    }

    /// The face push follows the leaf: at the opening the tip feels while it touches,
    /// else sweeping on at `sweep_rate_degps` until it meets the leaf again (seed 002
    /// §4.2's waist rotation).
    fn follow_leaf(&mut self, stamp_s: f64, touching: bool, opening_rad: f64) {
        let dt = self.last_tick_s.map_or(0.0, |t| (stamp_s - t).max(0.0));
        self.pushed_rad = if touching {
            opening_rad
        } else {
            self.pushed_rad.max(opening_rad) + self.gains.opening.sweep_rate_degps.to_radians() * dt
        }
        .min(self.gains.pushed_open_rad + 0.2);
    }

    /// Starts the unlatch again, or fails once the retries are spent.
    fn retry(&mut self, stamp_s: f64, side: f64) -> Option<Stage> {
        if self.retries >= self.gains.opening.max_retries {
            self.failure = Some(StageFailure::RetriesExhausted(self.stage.name()));
            return None;
        }
        self.retries += 1;
        self.pushed_rad = 0.0;
        Some(Stage::Unlatch {
            side,
            phase: UnlatchPhase::Reach,
            since_s: stamp_s,
        })
    }

    /// How far along the lever's circle the turn is at `stamp_s`, degrees.
    fn turn_deg(&self, since_s: f64, stamp_s: f64) -> f64 {
        let o = &self.gains.opening;
        (o.start_deg + o.turn_rate_degps * (stamp_s - since_s)).min(o.turn_deg)
    }

    fn command(&self, view: &DoorView, stamp_s: f64) -> (Twist2, Option<ArmCommand>) {
        let g = self.gains;
        let o = &g.opening;
        match self.stage {
            Stage::Detect | Stage::Done => (Twist2::default(), None),
            Stage::Align { side } => {
                let f = self.frame(view, side);
                (goto(&g, 0.0, None, f.pose, f.pre_door(side)), None)
            }
            Stage::Unlatch { phase, since_s, .. } => {
                let press = match phase {
                    UnlatchPhase::Probe {
                        second,
                        moving_since_s,
                    } => {
                        let moving = moving_since_s.map_or(0.0, |t| stamp_s - t);
                        view.leaf.probe(o, moving * o.probe_speed_mps, second)
                    }
                    UnlatchPhase::Reach => self.lever_leaf(view).above_lever(o),
                    UnlatchPhase::Turn => self
                        .lever_leaf(view)
                        .on_lever_circle(o, self.turn_deg(since_s, stamp_s)),
                };
                (Twist2::default(), Some(self.press(press)))
            }
            Stage::Push {
                phase: PushPhase::ThroughHandle,
                ..
            } => (
                Twist2::default(),
                Some(self.press(self.lever_leaf(view).through_handle(o))),
            ),
            Stage::Push { side, .. } => {
                let f = Frame::new(view, side, &g);
                let creep = follow_line(&g, f.pose, f.center_x, side, g.push_speed_mps);
                (creep, Some(self.press(self.face_push(view))))
            }
            Stage::Pass { side } => {
                let f = Frame::new(view, side, &g);
                let twist = follow_line(&g, f.pose, f.center_x, side, g.pass_speed_mps);
                // An arm keeps the leaf it opened from swinging back onto the base.
                let hold = self.has_arm.then(|| self.press(self.face_push(view)));
                (twist, hold)
            }
            Stage::Clear { side } => {
                let f = Frame::new(view, side, &g);
                let goal = Pose2::from_parts(view.goal_in_door, f.toward_door);
                let hold = self.has_arm.then_some(ArmCommand::Hold);
                (
                    goto(&g, 0.5 * g.goal_tolerance_m, Some(0.0), f.pose, goal),
                    hold,
                )
            }
        }
    }

    /// The leaf where the probes felt its face (the estimate's until probed), its handle
    /// slid to where the camera's bearing meets that face.
    fn probed_leaf(&self, view: &DoorView) -> LeafInBase {
        let leaf = match self.face_offsets_m {
            [Some(pivot), Some(nearer_hinge)] => view
                .leaf
                .probed([pivot, nearer_hinge], self.gains.opening.probe_spacing_m),
            _ => view.leaf,
        };
        match self.handle_bearing.and_then(|b| leaf.along_of(&b)) {
            Some(along) => leaf.slid(along),
            None => leaf,
        }
    }

    /// The leaf the lever is sought on: the probed one, and on each retry slid along
    /// the face by the next of `retry_slides_m` and moved off or onto it by the next of
    /// `retry_offsets_m` (a handle missed by a few centimetres is found on a later try).
    fn lever_leaf(&self, view: &DoorView) -> LeafInBase {
        let o = &self.gains.opening;
        let Some(i) = self.retries.checked_sub(1) else {
            return self.probed_leaf(view);
        };
        let pick = |values: &[f64; 3]| values[i as usize % values.len()];
        self.probed_leaf(view)
            .slid(pick(&o.retry_slides_m))
            .shifted(pick(&o.retry_offsets_m))
    }

    /// Where to push the leaf, swung as far as the push has opened it, within the
    /// arm's reach.
    fn face_push(&self, view: &DoorView) -> Press {
        let o = &self.gains.opening;
        let leaf = view.leaf.swung(self.pushed_rad);
        leaf.face_push(o, TIP_RADIUS_M, |p| match &self.arm {
            Some(arm) => arm.reaches_contact(p.point_m, p.direction),
            None => LeafInBase::within_reach(o, p),
        })
    }

    /// A contact command at the arm's force limit.
    fn press(&self, press: Press) -> ArmCommand {
        ArmCommand::Contact {
            point_in_base_m: press.point_m,
            push_direction_in_base: press.direction,
            max_force_n: self.gains.arm_force_n,
        }
    }
}

/// Distance between two points, metres.
fn distance3(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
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
            leaf: LeafInBase {
                handle_m: [0.55, 0.3, 1.05],
                toward_hinge: Point2::new(0.0, -1.0),
                handle_radius_m: 0.83,
            },
        }
    }

    fn machine(has_arm: bool, timeouts: StageTimeouts) -> TraversalMachine {
        TraversalMachine::new(TraversalGains::default(), timeouts, has_arm)
    }

    /// The arm with its tip at `tip` pressing with `force_n`.
    fn arm_at(tip: [f64; 3], force_n: f64) -> ArmState {
        ArmState {
            joints: vec![],
            contact_in_base_m: (force_n > 0.0).then_some(tip),
            force_n,
            tip_in_base_m: tip,
        }
    }

    /// The start of the lever's circle for the test view's leaf.
    fn circle_start() -> [f64; 3] {
        let g = OpeningGains::default();
        view(Pose2::IDENTITY, 0.0).leaf.above_lever(&g).point_m
    }

    /// Seconds the turn along the circle takes with the default gains.
    fn turn_s() -> f64 {
        let g = OpeningGains::default();
        (g.turn_deg - g.start_deg) / g.turn_rate_degps
    }

    /// The face probe of a machine that just entered the unlatch at `at`: the tip at the
    /// probe's start at 0.01 s, touching a face `offset_m` nearer the robot than the
    /// estimate's at 0.02 s.
    fn probe(m: &mut TraversalMachine, at: Pose2, offset_m: f64) {
        let o = OpeningGains::default();
        let leaf = view(at, 0.0).leaf;
        for (second, t) in [(false, 0.01), (true, 0.03)] {
            let start = leaf.probe(&o, 0.0, second).point_m;
            m.tick(t, Some(&view(at, 0.0)), Some(&arm_at(start, 0.0)));
            let travel = o.probe_start_m - TIP_RADIUS_M - offset_m;
            let touching = leaf.probe(&o, travel, second).point_m;
            m.tick(t + 0.01, Some(&view(at, 0.0)), Some(&arm_at(touching, 5.0)));
        }
    }

    #[test]
    fn the_face_probe_moves_the_lever_sought_by_where_it_felt_the_face() {
        let mut m = machine(true, StageTimeouts::default());
        let at = Pose2::new(0.47, -0.55, std::f64::consts::FRAC_PI_2);
        m.tick(0.0, Some(&view(at, 0.0)), None);
        // The probe is sent in above the pivot, pressing into the face.
        let out = m.tick(0.005, Some(&view(at, 0.0)), None);
        let Some(ArmCommand::Contact {
            point_in_base_m: p,
            push_direction_in_base: d,
            ..
        }) = out.arm
        else {
            panic!("{out:?}");
        };
        let o = OpeningGains::default();
        assert!(
            (p[2] - (1.05 + o.probe_height_m)).abs() < 1e-12 && d[2] == 0.0,
            "{p:?}"
        );
        // The face is 2 cm nearer than estimated: the reach goes for a lever 2 cm nearer.
        probe(&mut m, at, 0.02);
        let out = m.tick(0.05, Some(&view(at, 0.0)), None);
        let Some(ArmCommand::Contact {
            point_in_base_m, ..
        }) = out.arm
        else {
            panic!("{out:?}");
        };
        let expected = view(at, 0.0).leaf.shifted(0.02).above_lever(&o).point_m;
        for (got, want) in point_in_base_m.iter().zip(expected) {
            assert!(
                (got - want).abs() < 1e-9,
                "{point_in_base_m:?} vs {expected:?}"
            );
        }
    }

    /// A machine at the working distance of a closed door, its tip at the circle's start
    /// and turning from time 0.1 s.
    fn turning() -> (TraversalMachine, Pose2) {
        let mut m = machine(true, StageTimeouts::default());
        let at = Pose2::new(0.47, -0.55, std::f64::consts::FRAC_PI_2);
        m.tick(0.0, Some(&view(at, 0.0)), None);
        probe(&mut m, at, 0.0);
        m.tick(
            0.1,
            Some(&view(at, 0.0)),
            Some(&arm_at(circle_start(), 0.0)),
        );
        (m, at)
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
    fn a_closed_door_is_unlatched_along_the_lever_circle_then_pushed_open() {
        let mut m = machine(true, StageTimeouts::default());
        let up = std::f64::consts::FRAC_PI_2;
        // Aligning to a closed door stops at the arm's working distance.
        m.tick(0.0, Some(&view(Pose2::new(0.47, -2.0, up), 0.0)), None);
        let pre_door = m.targets().unwrap().pre_door_in_door;
        assert!((pre_door.y + OpeningGains::default().working_distance_m).abs() < 1e-12);
        let (mut m, at) = turning();
        assert_eq!(m.stage(), StageName::Unlatch);
        // Mid-turn the tip is sent along the circle, pressing down.
        let out = m.tick(
            1.0,
            Some(&view(at, 0.0)),
            Some(&arm_at(circle_start(), 20.0)),
        );
        let Some(ArmCommand::Contact {
            push_direction_in_base: d,
            ..
        }) = out.arm
        else {
            panic!("{out:?}");
        };
        assert!(d[2] < 0.0, "{d:?}");
        let done = 0.1 + turn_s() + TraversalGains::default().unlatch_hold_s;
        m.tick(
            done + 0.01,
            Some(&view(at, 0.0)),
            Some(&arm_at(circle_start(), 20.0)),
        );
        assert_eq!(m.stage(), StageName::Push);
        assert_eq!(out.twist, Twist2::default());
        // Cracked open: the face push, creeping forward; open enough: pass.
        let out = m.tick(done + 0.5, Some(&view(at, 0.05)), None);
        let out = if out.twist.v_mps > 0.0 {
            out
        } else {
            m.tick(done + 0.6, Some(&view(at, 0.06)), None)
        };
        assert!(out.twist.v_mps > 0.0, "{out:?}");
        m.tick(done + 0.7, Some(&view(at, 1.3)), None);
        assert_eq!(m.stage(), StageName::Pass);
        assert_eq!(m.retries(), 0);
    }

    /// A turning machine whose tip pressed the lever, then lost it 80 % into the turn.
    fn slipped_mid_turn() -> (TraversalMachine, Pose2) {
        let (mut m, at) = turning();
        m.tick(
            1.0,
            Some(&view(at, 0.0)),
            Some(&arm_at(circle_start(), 20.0)),
        );
        m.tick(
            0.1 + 0.8 * turn_s(),
            Some(&view(at, 0.0)),
            Some(&arm_at(circle_start(), 0.0)),
        );
        (m, at)
    }

    #[test]
    fn a_tip_that_loses_the_lever_during_the_turn_retries_the_unlatch() {
        let (mut m, at) = slipped_mid_turn();
        assert_eq!((m.stage(), m.retries()), (StageName::Unlatch, 1));
        // The retry seeks the lever slid and moved by the first retry's offsets.
        let out = m.tick(3.0, Some(&view(at, 0.0)), None);
        let Some(ArmCommand::Contact {
            point_in_base_m, ..
        }) = out.arm
        else {
            panic!("{out:?}");
        };
        let o = OpeningGains::default();
        let leaf = view(at, 0.0).leaf;
        let moved = leaf.slid(o.retry_slides_m[0]).shifted(o.retry_offsets_m[0]);
        let expected = moved.above_lever(&o).point_m;
        assert!(o.retry_slides_m[0] != 0.0);
        for (got, want) in point_in_base_m.iter().zip(expected) {
            assert!(
                (got - want).abs() < 1e-12,
                "{point_in_base_m:?} vs {expected:?}"
            );
        }
    }

    #[test]
    fn regression_a_retry_turned_the_first_lever_it_sought_not_the_shifted_one() {
        let (mut m, at) = slipped_mid_turn();
        assert_eq!(m.retries(), 1);
        // The tip reaches the shifted lever's start; the turn follows that lever's circle.
        let o = OpeningGains::default();
        let shifted = view(at, 0.0)
            .leaf
            .slid(o.retry_slides_m[0])
            .shifted(o.retry_offsets_m[0]);
        let start = shifted.above_lever(&o).point_m;
        m.tick(3.0, Some(&view(at, 0.0)), Some(&arm_at(start, 0.0)));
        let out = m.tick(4.0, Some(&view(at, 0.0)), Some(&arm_at(start, 20.0)));
        let Some(ArmCommand::Contact {
            point_in_base_m, ..
        }) = out.arm
        else {
            panic!("{out:?}");
        };
        let expected = shifted
            .on_lever_circle(&o, o.start_deg + o.turn_rate_degps)
            .point_m;
        for (got, want) in point_in_base_m.iter().zip(expected) {
            assert!(
                (got - want).abs() < 1e-9,
                "{point_in_base_m:?} vs {expected:?}"
            );
        }
    }

    #[test]
    fn a_leaf_still_latched_after_the_push_through_the_handle_retries_the_unlatch() {
        let (mut m, at) = turning();
        let done = 0.1 + turn_s() + TraversalGains::default().unlatch_hold_s;
        m.tick(
            done + 0.01,
            Some(&view(at, 0.0)),
            Some(&arm_at(circle_start(), 20.0)),
        );
        assert_eq!(m.stage(), StageName::Push);
        // The tip still holds the lever: the leaf did not move off it.
        let holding = arm_at(circle_start(), 20.0);
        let timeout = OpeningGains::default().crack_timeout_s;
        m.tick(done + 1.0, Some(&view(at, 0.0)), Some(&holding));
        assert_eq!(m.stage(), StageName::Push);
        m.tick(done + timeout + 0.1, Some(&view(at, 0.0)), Some(&holding));
        assert_eq!((m.stage(), m.retries()), (StageName::Unlatch, 1));
    }

    #[test]
    fn a_leaf_the_closer_swings_back_shut_retries_and_retries_run_out() {
        let (mut m, at) = turning();
        let mut t = 0.1;
        for attempt in 0..=OpeningGains::default().max_retries {
            // Reach (where this retry seeks the lever), turn and hold, crack the leaf
            // open, then it swings back shut.
            let g = OpeningGains::default();
            let above = m.lever_leaf(&view(at, 0.0)).above_lever(&g).point_m;
            m.tick(t + 0.01, Some(&view(at, 0.0)), Some(&arm_at(above, 20.0)));
            t += turn_s() + TraversalGains::default().unlatch_hold_s + 0.02;
            m.tick(t, Some(&view(at, 0.0)), Some(&arm_at(circle_start(), 20.0)));
            m.tick(t + 0.1, Some(&view(at, 0.05)), None);
            // The tip presses on the leaf back at its latch.
            let pressing = arm_at(circle_start(), 20.0);
            let out = m.tick(t + 1.5, Some(&view(at, 0.0)), Some(&pressing));
            t += 1.6;
            if attempt < OpeningGains::default().max_retries {
                assert_eq!((m.stage(), m.retries()), (StageName::Unlatch, attempt + 1));
                m.tick(t, Some(&view(at, 0.0)), Some(&arm_at(circle_start(), 0.0)));
            } else {
                let failure = StageFailure::RetriesExhausted(StageName::Push);
                assert_eq!(out.status, StageStatus::Failed(failure));
                assert_eq!(failure.to_string(), "retries_exhausted:push");
            }
        }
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
