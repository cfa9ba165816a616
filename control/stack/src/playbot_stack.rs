//! Seed 002's Playbot as a robot stack: the active approach of §3.5 (phases I to
//! N − 1: pan-tilt sweeps, the multiscale door search of §3.3–3.4 on each sweep, moves
//! on odometry between them), then the traversal stage machine on the last
//! localisation for phase N (§4.2: align at the working distance, turn the handle, push
//! the leaf open, drive through).
//!
//! The handle is placed from the door database's offsets on the localised frame, then
//! found in a close view at the working distance (§4.1, [`crate::playbot_handle`]): the
//! keyslot's bearing met with the face the arm's probes feel places the lever (the paper
//! takes the keyslot's depth from its stereo pair; this stack has one camera).

use crate::door_stack::{Aim, goal_in_door};
use crate::pipeline::{Pipeline, SensorNeeds};
use crate::playbot_handle::HandleLook;
use crate::stack::{RobotStack, StackConfig, StackStatus};
use doorsim_control::{
    DoorInOdom, PlaybotBehaviour, PlaybotGains, PlaybotInput, PlaybotRequest, StageName,
    StageStatus, TraversalMachine,
};
use doorsim_msgs::draw::{Canvas, DrawFrame, Rgba, Shape};
use doorsim_msgs::{Commands, Observations, Point2, Pose2};
use doorsim_perception::DoorEstimate;
use doorsim_perception::playbot::{
    FeatureConfig, FrameHypothesis, FrameModel, PhaseSearch, SearchStats, View, door_estimate,
    face_seen, search,
};

/// Door heights the stack assumes (the door database's): the opening's top above the
/// floor and the frame head above it, metres (the renderer's doors).
const OPENING_HEIGHT_M: f64 = 2.05;
const HEAD_M: f64 = 0.05;

/// What a captured view shows in a recording, pixels.
#[derive(Debug, Clone, PartialEq)]
struct Overlay {
    corners: Vec<Point2>,
    model_lines: Vec<Vec<Point2>>,
}

/// A localisation the approach keeps: the door in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Localised {
    /// The door model searched for.
    model: FrameModel,
    /// The door frame's pose seen from odometry, `door_from_odom`.
    door_from_odom: Pose2,
    /// The found centre's height, metres.
    centre_height_m: f64,
    /// The door as the approach steers by.
    door: DoorInOdom,
}

impl Localised {
    /// The localised door seen from a base at `odom_from_base` (its p unknown: 1).
    fn in_base(&self, odom_from_base: Pose2) -> FrameHypothesis {
        let c = odom_from_base.inverse().transform_point(self.door.centre_m);
        FrameHypothesis {
            centre_in_base_m: [c.x, c.y, self.centre_height_m],
            yaw_rad: self.door.normal_rad - odom_from_base.theta,
            p: 1.0,
        }
    }
}

/// The Playbot stack.
pub struct PlaybotStack {
    behaviour: PlaybotBehaviour,
    machine: TraversalMachine,
    aim: Aim,
    features: FeatureConfig,
    views: Vec<View>,
    localised: Option<Localised>,
    estimate: Option<DoorEstimate>,
    /// The latest search's corners, hypotheses and best p(h), for recordings.
    last_search: Option<(SearchStats, Option<FrameHypothesis>)>,
    /// What this tick's captured view shows, for recordings: its corners and the latest
    /// door model projected into it, pixels.
    overlay: Option<Overlay>,
    pan_axis_in_base_m: Point2,
    /// The camera's height above the floor, metres (from the latest frame).
    camera_height_m: f64,
    handle: HandleLook,
}

impl PlaybotStack {
    /// The stack `config` describes, with seed 002's settings.
    pub fn new(config: &StackConfig) -> Self {
        Self {
            behaviour: PlaybotBehaviour::new(PlaybotGains::default(), config.timeouts),
            machine: TraversalMachine::new(config.gains, config.timeouts, config.has_arm)
                .with_arm(config.arm.clone()),
            aim: Aim::of(config),
            features: FeatureConfig::default(),
            views: Vec::new(),
            localised: None,
            estimate: None,
            last_search: None,
            overlay: None,
            pan_axis_in_base_m: Point2::new(0.0, 0.0),
            camera_height_m: 1.0,
            handle: HandleLook::new(),
        }
    }

    /// The stage machine's tick (phase N), the head on the handle while the arm unlatches
    /// and the look wants it.
    fn open_and_pass(&mut self, obs: &Observations) -> Commands {
        let view = self
            .estimate
            .map(|e| self.aim.view(&obs.door, goal_in_door(obs), &e));
        let head = view
            .as_ref()
            .filter(|_| self.handle.looking() && self.machine.stage() == StageName::Unlatch)
            .map(|v| {
                self.handle
                    .head(&v.leaf, self.pan_axis_in_base_m, self.camera_height_m)
            });
        self.handle.fix = None;
        if let (Some(cmd), Some(frame), Some(v)) = (&head, &obs.camera, &view) {
            self.handle
                .observe(frame, obs.head, cmd, &v.leaf, obs.odom_from_base);
        }
        self.machine
            .set_handle_bearing(self.handle.bearing(obs.odom_from_base));
        let out = self
            .machine
            .tick(obs.stamp_s, view.as_ref(), obs.arm.as_ref());
        Commands {
            base: out.twist,
            head,
            arm: out.arm,
        }
    }

    /// The overlay of a view captured now: its corners, and the latest localisation's
    /// model lines projected into it (moved by odometry since).
    fn overlay(&self, view: &View, obs: &Observations) -> Overlay {
        let corners = view
            .corners
            .iter()
            .map(|c| Point2::new(c.u as f64, c.v as f64))
            .collect();
        let model_lines = self
            .localised
            .map(|l| {
                let model = l.model;
                let base_from_model = l
                    .in_base(obs.odom_from_base)
                    .base_from_model(&model.centre());
                model
                    .lines()
                    .iter()
                    .filter_map(|[a, b]| {
                        view.clip_segment(&(base_from_model * a), &(base_from_model * b))
                    })
                    .map(|[a, b]| vec![Point2::new(a[0], a[1]), Point2::new(b[0], b[1])])
                    .collect()
            })
            .unwrap_or_default();
        Overlay {
            corners,
            model_lines,
        }
    }

    /// Searches the kept views for `phase` and hands the result to the behaviour.
    fn search(&mut self, obs: &Observations, phase: u32) {
        let believed = obs.believed_map_from_base();
        let face = face_seen(&obs.door, believed);
        let model = FrameModel::for_door(&obs.door, face, OPENING_HEIGHT_M, HEAD_M);
        let settings = PhaseSearch::of_phase(phase);
        let region = match self.localised {
            Some(l) if phase > 1 => {
                let expected = l.in_base(obs.odom_from_base);
                settings.region_about(expected.centre_in_base_m, expected.yaw_rad)
            }
            _ => settings.first_region(&model),
        };
        let (found, stats) = search(&self.views, &model, &region, &settings.params);
        self.views.clear();
        self.last_search = Some((stats, found));
        let localised = found.map(|h| {
            let e = door_estimate(obs.stamp_s, &obs.door, believed, face, &h);
            let [x, y, z] = h.centre_in_base_m;
            Localised {
                model,
                door_from_odom: e.door_from_base * obs.odom_from_base.inverse(),
                centre_height_m: z,
                door: DoorInOdom {
                    centre_m: obs.odom_from_base.transform_point(Point2::new(x, y)),
                    normal_rad: h.yaw_rad + obs.odom_from_base.theta,
                },
            }
        });
        if localised.is_some() {
            self.localised = localised;
        }
        self.behaviour
            .found(localised.map(|l| l.door), obs.odom_from_base, obs.stamp_s);
    }

    /// The latest localisation seen from the base now, as a door estimate (closed leaf).
    fn current_estimate(&self, obs: &Observations) -> Option<DoorEstimate> {
        let l = self.localised?;
        let door_from_base = l.door_from_odom * obs.odom_from_base;
        let map_from_base = obs.door.map_from_door() * door_from_base;
        Some(DoorEstimate::from_map_pose(
            obs.stamp_s,
            &obs.door,
            map_from_base,
            0.0,
        ))
    }

    fn approach(&mut self, obs: &Observations) -> Commands {
        self.overlay = None;
        let out = self.behaviour.tick(&PlaybotInput {
            stamp_s: obs.stamp_s,
            odom_from_base: obs.odom_from_base,
            head: obs.head,
            new_frame: obs.camera.is_some(),
            pan_axis_in_base_m: self.pan_axis_in_base_m,
        });
        match out.request {
            PlaybotRequest::Capture => {
                if let Some(view) = obs
                    .camera
                    .as_ref()
                    .and_then(|f| View::from_frame(f, &self.features))
                {
                    self.overlay = Some(self.overlay(&view, obs));
                    self.views.push(view);
                }
            }
            PlaybotRequest::Search { phase } => self.search(obs, phase),
            PlaybotRequest::None => {}
        }
        Commands {
            base: out.twist,
            head: out.head,
            arm: None,
        }
    }
}

impl RobotStack for PlaybotStack {
    fn name(&self) -> &'static str {
        Pipeline::Playbot.name()
    }

    fn sensors(&self) -> SensorNeeds {
        Pipeline::Playbot.needs()
    }

    fn tick(&mut self, obs: &Observations) -> Commands {
        if let Some(frame) = &obs.camera {
            let [x, y, z] = frame.base_from_optical.translation_m;
            self.pan_axis_in_base_m = Point2::new(x, y);
            self.camera_height_m = z;
        }
        let commands = if self.behaviour.status() == StageStatus::Done {
            self.open_and_pass(obs)
        } else {
            self.approach(obs)
        };
        self.estimate = self.current_estimate(obs);
        commands
    }

    fn status(&self) -> StackStatus {
        if self.behaviour.status() == StageStatus::Done {
            StackStatus {
                stage: self.machine.stage(),
                status: self.machine.status(),
                estimate: self.estimate,
                retries: self.machine.retries(),
            }
        } else {
            StackStatus {
                stage: self.behaviour.stage(),
                status: self.behaviour.status(),
                estimate: self.estimate,
                retries: 0,
            }
        }
    }

    fn draw(&self, canvas: &mut dyn Canvas) {
        if let Some(fix) = &self.handle.fix {
            draw_handle(canvas, fix);
        }
        if let Some(o) = &self.overlay {
            canvas.draw(
                DrawFrame::Image,
                "perception/playbot/corners",
                Shape::Points {
                    points: o.corners.clone(),
                    colour: Rgba::ORANGE,
                    radius_m: 2.0,
                    labels: Vec::new(),
                },
            );
            canvas.draw(
                DrawFrame::Image,
                "perception/playbot/door_model",
                Shape::Lines {
                    strips: o.model_lines.clone(),
                    colour: Rgba::GREEN,
                },
            );
        }
        let Some((stats, found)) = &self.last_search else {
            return;
        };
        canvas.draw(
            DrawFrame::Base,
            "perception/playbot/corners",
            Shape::Scalar(stats.corners as f64),
        );
        canvas.draw(
            DrawFrame::Base,
            "perception/playbot/best_p",
            Shape::Scalar(found.map_or(0.0, |h| h.p)),
        );
        if let Some(e) = &self.estimate {
            let k = e.keypoints_in_base;
            canvas.draw(
                DrawFrame::Base,
                "perception/playbot/door",
                Shape::Lines {
                    strips: vec![vec![k.hinge, k.lock]],
                    colour: Rgba::GREEN,
                },
            );
        }
    }
}

/// The handle box, its medial line and keyslot on the image.
fn draw_handle(canvas: &mut dyn Canvas, fix: &doorsim_perception::playbot::HandleFix) {
    let b = fix.bbox;
    let corner = |du: f64, dv: f64| Point2::new(b.u + du * b.width, b.v + dv * b.height);
    let mut strips = vec![vec![
        corner(0.0, 0.0),
        corner(1.0, 0.0),
        corner(1.0, 1.0),
        corner(0.0, 1.0),
        corner(0.0, 0.0),
    ]];
    if let Some([a, c]) = fix.medial_px {
        strips.push(vec![Point2::new(a[0], a[1]), Point2::new(c[0], c[1])]);
    }
    canvas.draw(
        DrawFrame::Image,
        "perception/playbot/handle",
        Shape::Lines {
            strips,
            colour: Rgba::ORANGE,
        },
    );
    if let Some([u, v]) = fix.keyslot_px {
        canvas.draw(
            DrawFrame::Image,
            "perception/playbot/keyslot",
            Shape::Points {
                points: vec![Point2::new(u, v)],
                colour: Rgba::GREEN,
                radius_m: 3.0,
                labels: Vec::new(),
            },
        );
    }
}
