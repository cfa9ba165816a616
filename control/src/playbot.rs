//! Seed 002 §3.5's active approach (Playbot): N phases, each a sweep of pan-tilt views
//! and a door search, then a move that brings the next phase's views closer.
//!
//! Phase I (of the first N − 3): five views at (−20…20°, 20° up); turn to the door
//! centre and cover 1/(N − n − 2) of the distance to the visibility horizon (2 m).
//! Phase N − 2: three tilts (26°, 10°, −6° up) at the pan that centres the expected door;
//! turn, drive to the horizon's point on the door's normal, turn to face the door.
//! Phase N − 1: the same three tilts; a small turn puts the door centre straight ahead.
//! Phase N, the handle and the arm, belongs to the traversal stage machine.
//!
//! The behaviour asks its stack to capture a view or to search ([`PlaybotRequest`]);
//! the stack answers with [`PlaybotBehaviour::found`]. Poses are in the odometry frame.

use crate::stages::{StageFailure, StageName, StageStatus, StageTimeouts};
use doorsim_msgs::{HeadCommand, HeadState, Point2, Pose2, Twist2, normalize_angle};
use serde::{Deserialize, Serialize};

/// The approach's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaybotGains {
    /// N, phases in all (the last one opens the door); at least 4.
    pub phases: u32,
    /// Radius of the visibility horizon about the door centre, metres (§3.5: 2 m).
    pub visibility_horizon_m: f64,
    /// Phase I's views: (pan left, tilt up), degrees (§5).
    pub first_views_deg: [[f64; 2]; 5],
    /// Later phases' tilts up, degrees (§5: 26, 10, −6).
    pub later_tilts_up_deg: [f64; 3],
    /// A view is taken once the head is within this of its target, radians.
    pub head_settled_rad: f64,
    /// Searches of one phase before the approach fails.
    pub max_looks: u32,
    /// Largest speed between phases, m/s.
    pub max_speed_mps: f64,
    /// Largest yaw rate between phases, rad/s.
    pub max_yaw_rate_radps: f64,
    /// A turn ends within this of its heading, radians.
    pub heading_tolerance_rad: f64,
    /// A drive ends within this of its point, metres.
    pub position_tolerance_m: f64,
}

impl Default for PlaybotGains {
    fn default() -> Self {
        Self {
            phases: 4,
            visibility_horizon_m: 2.0,
            first_views_deg: [
                [-20.0, 20.0],
                [-10.0, 20.0],
                [0.0, 20.0],
                [10.0, 20.0],
                [20.0, 20.0],
            ],
            later_tilts_up_deg: [26.0, 10.0, -6.0],
            head_settled_rad: 0.3f64.to_radians(),
            max_looks: 2,
            max_speed_mps: 0.3,
            max_yaw_rate_radps: 0.5,
            heading_tolerance_rad: 0.5f64.to_radians(),
            position_tolerance_m: 0.02,
        }
    }
}

/// Time limits of the approach's stages when the scenario sets none, seconds.
pub const PLAYBOT_TIMEOUTS: StageTimeouts = StageTimeouts {
    look: Some(30.0),
    approach: Some(60.0),
    ..crate::vdt::VDT_TIMEOUTS
};

/// A localised door in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DoorInOdom {
    /// The door centre's floor point, odometry frame, metres.
    pub centre_m: Point2,
    /// Direction of the door's normal pointing away from the robot's side, odometry
    /// frame, radians.
    pub normal_rad: f64,
}

impl DoorInOdom {
    /// The point `distance_m` before the door centre on its normal, odometry frame.
    pub fn before(&self, distance_m: f64) -> Point2 {
        self.centre_m - Point2::from_angle(self.normal_rad).scale(distance_m)
    }
}

/// What the behaviour wants of its stack this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaybotRequest {
    /// Nothing.
    None,
    /// Keep this tick's camera frame as the current phase's next view.
    Capture,
    /// Search the door in the views kept, for phase `phase` (1-based), and answer with
    /// [`PlaybotBehaviour::found`].
    Search {
        /// Phase, 1-based.
        phase: u32,
    },
}

/// One tick's input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaybotInput {
    /// Time, seconds.
    pub stamp_s: f64,
    /// Wheel odometry, `odom_from_base`.
    pub odom_from_base: Pose2,
    /// The head's measured joints.
    pub head: Option<HeadState>,
    /// Whether a camera frame arrived this tick.
    pub new_frame: bool,
    /// The pan axis on the base, metres (to point the head at the door).
    pub pan_axis_in_base_m: Point2,
}

/// One tick's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaybotOutput {
    /// Base command.
    pub twist: Twist2,
    /// Head target.
    pub head: Option<HeadCommand>,
    /// What the stack is to do.
    pub request: PlaybotRequest,
}

/// One leg of a move between phases, odometry frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Leg {
    /// Turn on the spot to this heading, radians.
    Turn(f64),
    /// Turn on the spot to face this point.
    Face(Point2),
    /// Drive straight to this point.
    Drive(Point2),
}

#[derive(Debug, Clone, PartialEq)]
enum Stage {
    Look { phase: u32, view: usize, looks: u32 },
    Approach { phase: u32, legs: Vec<Leg> },
    Done,
    Failed(StageFailure),
}

/// Seed 002 §3.5's phases I to N − 1.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaybotBehaviour {
    gains: PlaybotGains,
    timeouts: StageTimeouts,
    stage: Stage,
    entered_s: Option<f64>,
    door: Option<DoorInOdom>,
}

impl PlaybotBehaviour {
    /// A behaviour in phase I's first view; stages without a limit in `timeouts` get
    /// [`PLAYBOT_TIMEOUTS`].
    pub fn new(gains: PlaybotGains, timeouts: StageTimeouts) -> Self {
        let pick = |stage: StageName| timeouts.of(stage).or(PLAYBOT_TIMEOUTS.of(stage));
        Self {
            gains,
            timeouts: StageTimeouts {
                look: pick(StageName::Look),
                approach: pick(StageName::Approach),
                ..timeouts
            },
            stage: Stage::Look {
                phase: 1,
                view: 0,
                looks: 1,
            },
            entered_s: None,
            door: None,
        }
    }

    /// The stage it is in (a failed behaviour stays in the stage that failed).
    pub fn stage(&self) -> StageName {
        match self.stage {
            Stage::Look { .. } | Stage::Done => StageName::Look,
            Stage::Approach { .. } => StageName::Approach,
            Stage::Failed(failure) => failure.stage(),
        }
    }

    /// Running, failed, or done (phase N − 1 over: the stage machine takes over).
    pub fn status(&self) -> StageStatus {
        match self.stage {
            Stage::Failed(f) => StageStatus::Failed(f),
            Stage::Done => StageStatus::Done,
            _ => StageStatus::Running,
        }
    }

    /// One tick.
    pub fn tick(&mut self, input: &PlaybotInput) -> PlaybotOutput {
        let entered = *self.entered_s.get_or_insert(input.stamp_s);
        if let Some(failure) = self.timeouts.expired(self.stage(), entered, input.stamp_s)
            && matches!(self.stage, Stage::Look { .. } | Stage::Approach { .. })
        {
            self.stage = Stage::Failed(failure);
        }
        match self.stage.clone() {
            Stage::Look { phase, view, looks } => self.look(input, phase, view, looks),
            Stage::Approach { phase, legs } => self.approach(input, phase, legs),
            Stage::Done | Stage::Failed(_) => PlaybotOutput {
                twist: Twist2::default(),
                head: None,
                request: PlaybotRequest::None,
            },
        }
    }

    /// The views of `phase`: (pan left, tilt down), radians.
    fn views(&self, phase: u32, input: &PlaybotInput) -> Vec<[f64; 2]> {
        let Some(door) = self.door.filter(|_| phase > 1) else {
            return self
                .gains
                .first_views_deg
                .iter()
                .map(|[pan, up]| [pan.to_radians(), -up.to_radians()])
                .collect();
        };
        let centre = input
            .odom_from_base
            .inverse()
            .transform_point(door.centre_m);
        let pan = (centre - input.pan_axis_in_base_m).angle();
        let tilts = self.gains.later_tilts_up_deg;
        tilts.iter().map(|up| [pan, -up.to_radians()]).collect()
    }

    fn look(&mut self, input: &PlaybotInput, phase: u32, view: usize, looks: u32) -> PlaybotOutput {
        let views = self.views(phase, input);
        let Some(&[pan, tilt]) = views.get(view) else {
            return PlaybotOutput {
                twist: Twist2::default(),
                head: None,
                request: PlaybotRequest::Search { phase },
            };
        };
        let settled = input.head.is_some_and(|h| {
            (h.pan_rad - pan).abs() <= self.gains.head_settled_rad
                && (h.tilt_rad - tilt).abs() <= self.gains.head_settled_rad
        });
        let capture = settled && input.new_frame;
        if capture {
            self.stage = Stage::Look {
                phase,
                view: view + 1,
                looks,
            };
        }
        PlaybotOutput {
            twist: Twist2::default(),
            head: Some(HeadCommand {
                pan_rad: pan,
                tilt_rad: tilt,
                max_rate_radps: None,
            }),
            request: if capture {
                PlaybotRequest::Capture
            } else {
                PlaybotRequest::None
            },
        }
    }

    /// The stack's answer to [`PlaybotRequest::Search`]: the door it found (odometry
    /// frame), if any, with the base at `odom_from_base` and the time `stamp_s`.
    pub fn found(&mut self, door: Option<DoorInOdom>, odom_from_base: Pose2, stamp_s: f64) {
        let Stage::Look { phase, looks, .. } = self.stage else {
            return;
        };
        let Some(door) = door else {
            self.stage = if looks >= self.gains.max_looks {
                Stage::Failed(StageFailure::RetriesExhausted(StageName::Look))
            } else {
                Stage::Look {
                    phase,
                    view: 0,
                    looks: looks + 1,
                }
            };
            return;
        };
        self.door = Some(door);
        self.stage = Stage::Approach {
            phase,
            legs: self.legs_after(phase, &door, odom_from_base),
        };
        self.entered_s = Some(stamp_s);
    }

    /// The move after phase `phase` found `door` (§3.5).
    fn legs_after(&self, phase: u32, door: &DoorInOdom, odom_from_base: Pose2) -> Vec<Leg> {
        let n = self.gains.phases.max(4);
        let horizon = self.gains.visibility_horizon_m;
        let here = odom_from_base.translation();
        if phase + 3 <= n {
            let distance = here.distance(door.centre_m);
            let travel = (distance - horizon).max(0.0) / f64::from(n - phase - 2);
            let toward = (door.centre_m - here).normalized().unwrap_or_default();
            vec![
                Leg::Face(door.centre_m),
                Leg::Drive(here + toward.scale(travel)),
            ]
        } else if phase + 2 == n {
            let front = door.before(horizon);
            vec![
                Leg::Face(front),
                Leg::Drive(front),
                Leg::Turn(door.normal_rad),
            ]
        } else {
            vec![Leg::Face(door.centre_m)]
        }
    }

    fn approach(&mut self, input: &PlaybotInput, phase: u32, mut legs: Vec<Leg>) -> PlaybotOutput {
        let twist = loop {
            let Some(leg) = legs.first().copied() else {
                self.next_phase(phase, input.stamp_s);
                break Twist2::default();
            };
            match self.drive(leg, input.odom_from_base) {
                Some(twist) => break twist,
                None => {
                    legs.remove(0);
                }
            }
        };
        if let Stage::Approach { legs: kept, .. } = &mut self.stage {
            *kept = legs;
        }
        PlaybotOutput {
            twist,
            head: None,
            request: PlaybotRequest::None,
        }
    }

    fn next_phase(&mut self, phase: u32, stamp_s: f64) {
        self.stage = if phase + 1 >= self.gains.phases.max(4) {
            Stage::Done
        } else {
            Stage::Look {
                phase: phase + 1,
                view: 0,
                looks: 1,
            }
        };
        self.entered_s = Some(stamp_s);
    }

    /// The twist for `leg` from `odom_from_base`, or `None` once it is done.
    fn drive(&self, leg: Leg, odom_from_base: Pose2) -> Option<Twist2> {
        let g = &self.gains;
        let here = odom_from_base.translation();
        let turn = |heading: f64| {
            let error = normalize_angle(heading - odom_from_base.theta);
            (error.abs() > g.heading_tolerance_rad).then(|| Twist2 {
                v_mps: 0.0,
                omega_radps: (1.5 * error).clamp(-g.max_yaw_rate_radps, g.max_yaw_rate_radps),
            })
        };
        match leg {
            Leg::Turn(heading) => turn(heading),
            Leg::Face(point) if here.distance(point) > g.position_tolerance_m => {
                turn((point - here).angle())
            }
            Leg::Face(_) => None,
            Leg::Drive(point) => {
                let ahead = odom_from_base.inverse().transform_point(point);
                if ahead.x <= g.position_tolerance_m {
                    return None;
                }
                let v = (0.8 * ahead.x).clamp(0.05, g.max_speed_mps);
                let omega = (2.0 * ahead.y.atan2(ahead.x.max(0.3)))
                    .clamp(-g.max_yaw_rate_radps, g.max_yaw_rate_radps);
                Some(Twist2 {
                    v_mps: v,
                    omega_radps: omega,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests;
