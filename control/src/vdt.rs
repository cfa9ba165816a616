//! Seed 001's door-traversal behaviour (§3.1) as five stages — initialisation, initial
//! search, servo to the traverse point, final pose correction, blind traversal — and
//! the pan-tilt servo of §3.6, with one stage beyond the paper between the last two: the
//! near correction, where the head looks at each jamb from close by
//! (`doorsim_perception::vdt::near`).
//!
//! Everything is in the door frame of the current estimate (origin at the hinge, +x to
//! the lock, +y the baseline's left normal) and the base frame; the perception side
//! (`doorsim_perception::vdt`) keeps that estimate in local (odometry) coordinates.

use crate::stages::{
    DoorView, StageFailure, StageName, StageStatus, StageTimeouts, TraversalGains,
};
use crate::stages::{follow_line, goto};
use doorsim_msgs::{HeadCommand, HeadState, Point2, Pose2, Twist2};

/// Distances, speeds and head settings of the behaviour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdtGains {
    /// Shared traversal gains (speeds in the doorway, look-ahead, goal tolerance).
    pub traversal: TraversalGains,
    /// Distance of the traverse point before the door plane, metres (§3.1 state 3: far
    /// enough that both jambs still fit the 6 mm lens's 43° field of view).
    pub traverse_distance_m: f64,
    /// Largest speed while servoing, m/s; it falls off linearly within
    /// `slow_down_m` of the traverse point (§3.6: speed by stage and distance).
    pub servo_speed_mps: f64,
    /// Distance to the traverse point below which the servo slows down, metres.
    pub slow_down_m: f64,
    /// The traverse point counts as reached this close, metres.
    pub traverse_tolerance_m: f64,
    /// The cw/ccw search offset is this angle, radians (the tolerated orientation error
    /// of the initial estimate) …
    pub search_offset_rad: f64,
    /// … plus this over the distance to the door, rad·m (a position error subtends a
    /// larger angle closer to the door: §3.1 state 2) …
    pub search_offset_rad_m: f64,
    /// … at most this, radians.
    pub max_search_offset_rad: f64,
    /// Frames taken per search look, and in the final correction, once the head settled.
    pub frames_per_look: u32,
    /// The head counts as settled when its pan is this close to the target, radians.
    pub head_settled_rad: f64,
    /// Pan joint limits the servo keeps to, radians (left positive).
    pub pan_limits_rad: [f64; 2],
    /// Largest pan rate the servo asks for, rad/s (the head never exceeds its own).
    pub head_rate_radps: f64,
    /// Beyond seed 001, whose views are level: while it searches, the head tilts down
    /// until the floor under the estimated door centre lies this far below
    /// the optical axis, radians. The verification's ground-plane check
    /// (`doorsim_perception::vdt::indexing::verify`) needs the uprights' floor contacts
    /// in view, and level they lie below a 480-row image for any door nearer than
    /// `f·h / 240` (4 m for the 6 mm lens 1.2 m up): a person nearer than the door, whose
    /// silhouette is as wide as the door further away, then matches. `None`: level.
    pub floor_below_axis_rad: Option<f64>,
    /// Largest tilt down it asks for, radians (steeper, the uprights at the image's
    /// sides lean beyond what the edge detectors follow); where the floor would need
    /// more, the head stays level.
    pub max_tilt_rad: f64,
    /// Heading error at the traverse point that the final correction turns away,
    /// radians.
    pub final_heading_tolerance_rad: f64,
    /// Where the near correction stops, metres before the door plane (base origin);
    /// `None` drives blind from the traverse point, as seed 001 does.
    pub near_distance_m: Option<f64>,
    /// The near stop counts as reached this close, metres.
    pub near_tolerance_m: f64,
    /// The drive to the near stop ends where the base stands when it has not come
    /// `near_progress_m` closer for this long, seconds: the sonar stops the base for
    /// whatever is in its corridor, the frame itself where the estimate is off, and the
    /// looks are better taken from a little further than not at all.
    pub near_stall_s: f64,
    /// Progress towards the near stop that restarts the stall clock, metres.
    pub near_progress_m: f64,
}

impl Default for VdtGains {
    fn default() -> Self {
        Self {
            traversal: TraversalGains {
                pass_speed_mps: 0.3,
                ..TraversalGains::default()
            },
            traverse_distance_m: 1.4,
            servo_speed_mps: 0.4,
            slow_down_m: 0.8,
            traverse_tolerance_m: 0.05,
            search_offset_rad: 15f64.to_radians(),
            search_offset_rad_m: 0.3,
            max_search_offset_rad: 30f64.to_radians(),
            frames_per_look: 3,
            head_settled_rad: 1.5f64.to_radians(),
            pan_limits_rad: [-150f64.to_radians(), 150f64.to_radians()],
            head_rate_radps: 1.5,
            floor_below_axis_rad: Some(10f64.to_radians()),
            max_tilt_rad: 12f64.to_radians(),
            final_heading_tolerance_rad: 2f64.to_radians(),
            near_distance_m: Some(0.75),
            near_tolerance_m: 0.02,
            near_stall_s: 3.0,
            near_progress_m: 0.01,
        }
    }
}

/// Default per-stage limits, seconds, where a scenario sets none.
pub const VDT_TIMEOUTS: StageTimeouts = StageTimeouts {
    detect: None,
    align: None,
    unlatch: None,
    push: None,
    pass: None,
    clear: None,
    initialize: Some(1.0),
    initial_search: Some(20.0),
    servo: Some(60.0),
    final_correction: Some(10.0),
    near_correction: Some(20.0),
    blind_traversal: Some(30.0),
    look: None,
    approach: None,
};

/// The three looks of the initial search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Look {
    Straight,
    Clockwise,
    CounterClockwise,
}

/// Where the near correction stands: looking at each jamb from the traverse point
/// (`near: false`), driving on the corrected estimate to the near stop, looking at each
/// jamb again from there (`near: true`). A look is at the jamb at the passage's low
/// (`jamb` 0) or high x end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Near {
    Look {
        near: bool,
        jamb: usize,
        frames: u32,
    },
    Drive,
}

/// One initial-search look's progress: the frames taken in its direction, the most
/// probable hypothesis they gave, and whether the camera now focuses that hypothesis.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LookProgress {
    look: Look,
    frames: u32,
    /// The look's most probable frame hypothesis so far: its centre in the base frame,
    /// metres (the base stands still while it searches), and its `P(fin)`.
    best: Option<(Point2, f64)>,
    /// Whether the look's direction is done and the camera focuses `best`.
    focused: bool,
}

impl LookProgress {
    fn start(look: Look) -> Self {
        Self {
            look,
            frames: 0,
            best: None,
            focused: false,
        }
    }

    /// §3.1 state 2: "after each newly integrated pose estimate, the camera is
    /// controlled to focus the center of the object". A look takes its frames in its
    /// direction, then, if they gave a hypothesis, as many frames again with the camera on
    /// the most probable one's centre (which the offset looks close to the door see only
    /// in part); `None` once the look is done.
    fn after(self, frames: u32, hypothesis: Option<(Point2, f64)>, enough: bool) -> Option<Self> {
        // The focus, once taken, stays; until then the more probable one is kept.
        let best = match (self.best, hypothesis) {
            (Some(b), Some(h)) if !self.focused && h.1 > b.1 => Some(h),
            (None, h) if !self.focused => h,
            (b, _) => b,
        };
        match (enough, self.focused, best) {
            (false, _, _) => Some(Self {
                frames,
                best,
                ..self
            }),
            (true, false, Some(_)) => Some(Self {
                frames: 0,
                best,
                focused: true,
                ..self
            }),
            (true, _, _) => None,
        }
    }

    /// Where the camera looks, if on a hypothesis: its centre in the base frame, metres.
    fn focus_in_base(&self) -> Option<Point2> {
        self.focused.then_some(self.best.map(|b| b.0)).flatten()
    }
}

/// A stage and its own data.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    Initialize,
    InitialSearch(LookProgress),
    Servo,
    FinalCorrection { frames: u32 },
    NearCorrection(Near),
    BlindTraversal { beyond_plane: bool },
    Done,
}

impl Stage {
    fn name(&self) -> StageName {
        match self {
            Stage::Initialize => StageName::Initialize,
            Stage::InitialSearch(_) => StageName::InitialSearch,
            Stage::Servo => StageName::Servo,
            Stage::FinalCorrection { .. } => StageName::FinalCorrection,
            Stage::NearCorrection(_) => StageName::NearCorrection,
            Stage::BlindTraversal { .. } => StageName::BlindTraversal,
            Stage::Done => StageName::Done,
        }
    }
}

/// What the behaviour reads each tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdtInput {
    /// Time, seconds.
    pub stamp_s: f64,
    /// The door as the current estimate has it.
    pub view: DoorView,
    /// The head's measured joints.
    pub head: Option<HeadState>,
    /// Whether a new camera frame was processed this tick.
    pub new_frame: bool,
    /// Whether vision has found the door: it has corrected the prior estimate or, during
    /// the initial search, holds a hypothesis that replaces the prior when the search ends
    /// (the search repeats until it does).
    pub converged: bool,
    /// The camera's position in the base frame (its pan origin is close enough), metres.
    pub camera_in_base: Point2,
    /// The camera's height above the floor, metres.
    pub camera_height_m: f64,
    /// The new frame's most probable door hypothesis, if it gave one: the opening's
    /// centre in the base frame, metres, and its `P(fin)` (seed 001 eq. 5, fused).
    pub hypothesis_in_base: Option<(Point2, f64)>,
}

/// What vision is to do with the next frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VisionUse {
    /// The initial search: index them and fuse their hypotheses over the looks, but keep
    /// the prior until the search ends (§3.1 state 2: "the pose estimations from these
    /// three searches are fused afterwards").
    Search,
    /// Index and track them (§3.3–3.5).
    Track,
    /// Near correction: the head is on its way to a jamb; keep the looks' matches but
    /// take no frame.
    NearSettling,
    /// Near correction: match the frames edge by edge.
    NearLook,
    /// Blind: take no frame (§3.7). Leaving the near looks applies their shift.
    Frozen,
}

/// What the behaviour asks for in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdtOutput {
    /// Base twist.
    pub twist: Twist2,
    /// Head target.
    pub head: Option<HeadCommand>,
    /// What vision does with the next frames.
    pub vision: VisionUse,
    /// Where the behaviour stands.
    pub status: StageStatus,
}

/// Seed 001's five-state door-traversal behaviour.
#[derive(Debug, Clone, PartialEq)]
pub struct VdtBehaviour {
    gains: VdtGains,
    timeouts: StageTimeouts,
    stage: Stage,
    entered_s: f64,
    failure: Option<StageFailure>,
    side: Option<f64>,
    /// While driving to the near stop: the closest it came, metres, and when, seconds.
    near_progress: Option<(f64, f64)>,
    /// The head's tilt at the previous tick, radians: a tilt that stopped short of its
    /// target (a joint limit, a head without tilt) counts as settled.
    previous_tilt_rad: Option<f64>,
}

impl VdtBehaviour {
    /// A behaviour in its initialisation stage; `timeouts` given by a scenario replace
    /// [`VDT_TIMEOUTS`] stage by stage.
    pub fn new(gains: VdtGains, timeouts: StageTimeouts) -> Self {
        let pick = |stage: StageName| timeouts.of(stage).or(VDT_TIMEOUTS.of(stage));
        Self {
            gains,
            timeouts: StageTimeouts {
                initialize: pick(StageName::Initialize),
                initial_search: pick(StageName::InitialSearch),
                servo: pick(StageName::Servo),
                final_correction: pick(StageName::FinalCorrection),
                blind_traversal: pick(StageName::BlindTraversal),
                ..timeouts
            },
            stage: Stage::Initialize,
            entered_s: 0.0,
            failure: None,
            side: None,
            near_progress: None,
            previous_tilt_rad: None,
        }
    }

    /// The current stage.
    pub fn stage(&self) -> StageName {
        self.stage.name()
    }

    /// Sign of the door-frame y the robot started at (it travels towards −side·y), once
    /// it has seen the door.
    pub fn side(&self) -> Option<f64> {
        self.side
    }

    /// Where the traversal stands.
    pub fn status(&self) -> StageStatus {
        StageStatus::of(self.failure, self.stage == Stage::Done)
    }

    /// One tick.
    pub fn tick(&mut self, input: &VdtInput) -> VdtOutput {
        if self.failure.is_some() {
            return self.stopped(VisionUse::Track);
        }
        let side = *self
            .side
            .get_or_insert(if input.view.door_from_base.y >= 0.0 {
                1.0
            } else {
                -1.0
            });
        let geometry = Geometry::new(&input.view, side, &self.gains);
        self.track_near_progress(input.stamp_s, &geometry);
        if let Some(next) = self.transition(input, &geometry) {
            // A stage's own data changes every tick; its clock runs from its entry.
            if next.name() != self.stage.name() {
                self.entered_s = input.stamp_s;
            }
            self.stage = next;
        }
        let output = self.command(input, &geometry);
        self.previous_tilt_rad = input.head.map(|h| h.tilt_rad);
        self.check_timeout(input.stamp_s, output)
    }

    /// Records the drive's progress towards the near stop (cleared in any other stage).
    fn track_near_progress(&mut self, stamp_s: f64, g: &Geometry) {
        let driving = self.stage == Stage::NearCorrection(Near::Drive);
        let to_stop = g.to_near_stop_m();
        self.near_progress = match self.near_progress {
            _ if !driving => None,
            Some((best, at)) if to_stop > best - self.gains.near_progress_m => Some((best, at)),
            _ => Some((to_stop, stamp_s)),
        };
    }

    /// Whether the drive to the near stop has made no progress for
    /// [`VdtGains::near_stall_s`].
    fn near_stalled(&self, stamp_s: f64) -> bool {
        self.near_progress
            .is_some_and(|(_, at)| stamp_s - at >= self.gains.near_stall_s)
    }

    fn stopped(&self, vision: VisionUse) -> VdtOutput {
        VdtOutput {
            twist: Twist2::default(),
            head: None,
            vision,
            status: self.status(),
        }
    }

    fn check_timeout(&mut self, stamp_s: f64, output: VdtOutput) -> VdtOutput {
        let Some(failure) = self
            .timeouts
            .expired(self.stage.name(), self.entered_s, stamp_s)
        else {
            return output;
        };
        self.failure = Some(failure);
        self.stopped(output.vision)
    }

    /// The stage that follows this tick, if the current one hands over.
    fn transition(&self, input: &VdtInput, g: &Geometry) -> Option<Stage> {
        let counted = |frames: u32| frames + u32::from(input.new_frame && self.settled(input, g));
        let enough = |frames: u32| frames >= self.gains.frames_per_look;
        match self.stage {
            Stage::Initialize => Some(Stage::InitialSearch(LookProgress::start(Look::Straight))),
            Stage::InitialSearch(progress) => {
                let taken = input.new_frame && self.settled(input, g);
                let frames = progress.frames + u32::from(taken);
                let hypothesis = input.hypothesis_in_base.filter(|_| taken);
                Some(
                    match (
                        progress.after(frames, hypothesis, enough(frames)),
                        progress.look,
                    ) {
                        (Some(next), _) => Stage::InitialSearch(next),
                        (None, Look::Straight) => {
                            Stage::InitialSearch(LookProgress::start(Look::Clockwise))
                        }
                        (None, Look::Clockwise) => {
                            Stage::InitialSearch(LookProgress::start(Look::CounterClockwise))
                        }
                        (None, Look::CounterClockwise) if input.converged => Stage::Servo,
                        (None, Look::CounterClockwise) => {
                            Stage::InitialSearch(LookProgress::start(Look::Straight))
                        }
                    },
                )
            }
            Stage::Servo => (g.to_traverse_point_m() < self.gains.traverse_tolerance_m)
                .then_some(Stage::FinalCorrection { frames: 0 }),
            Stage::FinalCorrection { frames } => {
                let frames = counted(frames);
                let aligned = g.heading_error_rad().abs() < self.gains.final_heading_tolerance_rad;
                Some(
                    match (enough(frames) && aligned, self.gains.near_distance_m) {
                        (false, _) => Stage::FinalCorrection { frames },
                        (true, Some(_)) => Stage::NearCorrection(Near::Look {
                            near: false,
                            jamb: 0,
                            frames: 0,
                        }),
                        (true, None) => Stage::BlindTraversal {
                            beyond_plane: false,
                        },
                    },
                )
            }
            Stage::NearCorrection(near) => Some(self.near_transition(near, input, g)),
            Stage::BlindTraversal { beyond_plane } => {
                let exit = self.gains.traversal.exit_distance_m;
                let beyond = beyond_plane || -g.before_plane > exit;
                let at_goal = g.pose.translation().distance(input.view.goal_in_door)
                    < self.gains.traversal.goal_tolerance_m;
                Some(if beyond && at_goal {
                    Stage::Done
                } else {
                    Stage::BlindTraversal {
                        beyond_plane: beyond,
                    }
                })
            }
            Stage::Done => None,
        }
    }

    /// The near correction's next phase: each jamb's looks from the traverse point, the
    /// drive to the near stop, each jamb's looks from there, then the blind traversal.
    fn near_transition(&self, near: Near, input: &VdtInput, g: &Geometry) -> Stage {
        let settled = input.new_frame && self.settled(input, g);
        let look = |near, jamb| {
            Stage::NearCorrection(Near::Look {
                near,
                jamb,
                frames: 0,
            })
        };
        match near {
            Near::Drive
                if g.to_near_stop_m() > self.gains.near_tolerance_m
                    && !self.near_stalled(input.stamp_s) =>
            {
                Stage::NearCorrection(near)
            }
            Near::Drive => look(true, 0),
            Near::Look { near, jamb, frames } => {
                let frames = frames + u32::from(settled);
                match (frames >= self.gains.frames_per_look, jamb, near) {
                    (false, _, _) => Stage::NearCorrection(Near::Look { near, jamb, frames }),
                    (true, 0, _) => look(near, 1),
                    (true, _, false) => Stage::NearCorrection(Near::Drive),
                    (true, _, true) => Stage::BlindTraversal {
                        beyond_plane: false,
                    },
                }
            }
        }
    }

    /// Whether the head is on its target for this stage (its tilt on it or stopped).
    fn settled(&self, input: &VdtInput, g: &Geometry) -> bool {
        let (pan, tilt) = (self.pan_target(input, g), self.tilt_target(input, g));
        let tolerance = self.gains.head_settled_rad;
        let stopped = |t: f64| self.previous_tilt_rad.is_some_and(|p| (p - t).abs() < 1e-6);
        input.head.is_none_or(|h| {
            (h.pan_rad - pan).abs() < tolerance
                && ((h.tilt_rad - tilt).abs() < tolerance || stopped(h.tilt_rad))
        })
    }

    /// §3.6: the pan that puts the estimated door centre on the optical axis, with the
    /// search offset in the cw/ccw looks, and straight ahead in the blind traversal.
    fn pan_target(&self, input: &VdtInput, g: &Geometry) -> f64 {
        let [lo, hi] = self.gains.pan_limits_rad;
        let towards = (g.centre_in_base - input.camera_in_base).angle();
        let offset = self.search_offset_rad(g);
        let pan = match self.stage {
            Stage::InitialSearch(progress) => match (progress.focus_in_base(), progress.look) {
                (Some(focus), _) => (focus - input.camera_in_base).angle(),
                (None, Look::Straight) => towards,
                (None, Look::Clockwise) => towards - offset,
                (None, Look::CounterClockwise) => towards + offset,
            },
            Stage::NearCorrection(Near::Look { jamb, .. }) => g.jamb_bearing(input, jamb),
            Stage::NearCorrection(Near::Drive) => 0.0,
            Stage::BlindTraversal { .. } | Stage::Done => 0.0,
            _ => towards,
        };
        pan.clamp(lo, hi)
    }

    /// The tilt down that shows the floor under the estimated door centre
    /// [`VdtGains::floor_below_axis_rad`] below the optical axis while the initial search
    /// chooses the hypothesis, radians. Level where that would take more than
    /// [`VdtGains::max_tilt_rad`] (closer than about 3 m: the floor stays out of view
    /// anyway, and a level view keeps the frame above a low occluder in it), and in the
    /// other stages, as seed 001's.
    fn tilt_target(&self, input: &VdtInput, g: &Geometry) -> f64 {
        let Some(below) = self.gains.floor_below_axis_rad else {
            return 0.0;
        };
        if !matches!(self.stage, Stage::InitialSearch(_)) {
            return 0.0;
        }
        let distance = (g.centre_in_base - input.camera_in_base).norm().max(0.1);
        let wanted = input.camera_height_m.atan2(distance) - below;
        if wanted > self.gains.max_tilt_rad {
            0.0
        } else {
            wanted.max(0.0)
        }
    }

    /// The cw/ccw offset: larger the closer the door (§3.1 state 2), radians.
    fn search_offset_rad(&self, g: &Geometry) -> f64 {
        let g_ = &self.gains;
        (g_.search_offset_rad + g_.search_offset_rad_m / g.centre_in_base.norm().max(0.1))
            .min(g_.max_search_offset_rad)
    }

    fn command(&self, input: &VdtInput, g: &Geometry) -> VdtOutput {
        let head = Some(HeadCommand {
            pan_rad: self.pan_target(input, g),
            tilt_rad: self.tilt_target(input, g),
            max_rate_radps: Some(self.gains.head_rate_radps),
        });
        let t = &self.gains.traversal;
        let twist = match self.stage {
            Stage::Initialize | Stage::InitialSearch(_) | Stage::Done => Twist2::default(),
            Stage::Servo => self.drive_to(g, g.traverse_point()),
            Stage::FinalCorrection { .. } => turn_towards(t, g.heading_error_rad()),
            Stage::NearCorrection(Near::Drive) => self.drive_to(g, g.near_stop()),
            Stage::NearCorrection(Near::Look { .. }) => Twist2::default(),
            Stage::BlindTraversal { beyond_plane } => {
                if beyond_plane {
                    let goal = Pose2::from_parts(input.view.goal_in_door, g.toward_door);
                    goto(t, 0.5 * t.goal_tolerance_m, Some(0.0), g.pose, goal)
                } else {
                    follow_line(t, g.pose, g.center_x, g.side, t.pass_speed_mps)
                }
            }
        };
        VdtOutput {
            twist,
            head,
            vision: self.vision_use(input, g),
            status: self.status(),
        }
    }

    fn vision_use(&self, input: &VdtInput, g: &Geometry) -> VisionUse {
        match self.stage {
            Stage::NearCorrection(Near::Look { .. }) if self.settled(input, g) => {
                VisionUse::NearLook
            }
            Stage::NearCorrection(Near::Look { .. }) => VisionUse::NearSettling,
            Stage::NearCorrection(Near::Drive) => VisionUse::Frozen,
            Stage::BlindTraversal { .. } | Stage::Done => VisionUse::Frozen,
            Stage::InitialSearch(_) => VisionUse::Search,
            _ => VisionUse::Track,
        }
    }

    /// To `target` (door frame), slowing down within `slow_down_m` of it.
    fn drive_to(&self, g: &Geometry, target: Pose2) -> Twist2 {
        let gains = &self.gains;
        let distance = g.pose.translation().distance(target.translation());
        let speed = gains.servo_speed_mps * (distance / gains.slow_down_m).clamp(0.15, 1.0);
        let limited = TraversalGains {
            approach_speed_mps: speed,
            ..gains.traversal
        };
        goto(&limited, 0.0, None, g.pose, target)
    }
}

/// Turn on the spot by a heading error, radians.
fn turn_towards(t: &TraversalGains, error_rad: f64) -> Twist2 {
    Twist2 {
        v_mps: 0.0,
        omega_radps: (t.k_heading * error_rad).clamp(-t.max_yaw_rate_radps, t.max_yaw_rate_radps),
    }
}

/// One tick's geometry in the door frame of the estimate.
struct Geometry {
    pose: Pose2,
    side: f64,
    before_plane: f64,
    center_x: f64,
    toward_door: f64,
    traverse_distance_m: f64,
    near_distance_m: f64,
    centre_in_base: Point2,
    passage_x_m: [f64; 2],
}

impl Geometry {
    fn new(view: &DoorView, side: f64, gains: &VdtGains) -> Self {
        let pose = view.door_from_base;
        let center_x = 0.5 * (view.passage_x_m[0] + view.passage_x_m[1]);
        Self {
            pose,
            side,
            before_plane: side * pose.y,
            center_x,
            toward_door: -side * std::f64::consts::FRAC_PI_2,
            traverse_distance_m: gains.traverse_distance_m.max(view.approach_distance_m),
            near_distance_m: gains.near_distance_m.unwrap_or(0.0),
            centre_in_base: pose.inverse().transform_point(Point2::new(center_x, 0.0)),
            passage_x_m: view.passage_x_m,
        }
    }

    fn traverse_point(&self) -> Pose2 {
        Pose2::new(
            self.center_x,
            self.side * self.traverse_distance_m,
            self.toward_door,
        )
    }

    /// The pan that points the camera at the jamb at the passage's low (`jamb` 0) or
    /// high x end, radians.
    fn jamb_bearing(&self, input: &VdtInput, jamb: usize) -> f64 {
        let x = self.passage_x_m[jamb.min(1)];
        let jamb_in_base = self.pose.inverse().transform_point(Point2::new(x, 0.0));
        (jamb_in_base - input.camera_in_base).angle()
    }

    /// The near correction's stop on the centre line, facing the door.
    fn near_stop(&self) -> Pose2 {
        Pose2::new(
            self.center_x,
            self.side * self.near_distance_m,
            self.toward_door,
        )
    }

    fn to_near_stop_m(&self) -> f64 {
        self.pose
            .translation()
            .distance(self.near_stop().translation())
    }

    fn to_traverse_point_m(&self) -> f64 {
        self.pose
            .translation()
            .distance(self.traverse_point().translation())
    }

    fn heading_error_rad(&self) -> f64 {
        doorsim_msgs::normalize_angle(self.toward_door - self.pose.theta)
    }
}

#[cfg(test)]
mod tests;
