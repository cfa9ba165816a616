//! Seed 003 in the loop: the recogniser's door and centroid correct the door database's
//! pose seen through the believed pose, and its door state and stairs gate the traversal.
//!
//! Seed 003 recognises natural landmarks to localise a robot (§1: the purpose is the
//! correction of accumulated odometry error). Each depth frame is recognised (§2–3); a
//! door whose centroid lies within a gate of where the prior puts the database door's
//! opening, whose jambs run along the prior's wall and are the database's width apart, is
//! taken as that door. Its centroid (the mid-point of the opening's front, on the wall's
//! face towards the sensor, §3.3) and its jambs' direction place the door in the odometry
//! frame; the placements are averaged, weighted by the inverse square of their depth (the
//! Kinect's depth noise grows with z², seed 003 §4, Table 4), earlier ones forgotten
//! geometrically as odometry drifts. The door's state is the
//! majority of the latest accepted recognitions; stairs recognised anywhere are remembered
//! in the odometry frame as hazards (their nosings' segments).
//!
//! The odometry frame is calibrated by the door itself ([`crate::odometry_drift`]): the
//! accepted sightings of one fixed door give the heading drift of the wheel odometry
//! (radians per metre driven, from the wheels' scale difference), and both the sightings'
//! placements and the base are taken through the odometry re-integrated with it. Without
//! it, a TurtleBot's 0.23 m track turns a 2 % scale difference into 5° per metre, and the
//! base, blind past the jambs for the last metre before the door and beyond, met the
//! leaf.

use super::{Landmark, RgbdConfig, RgbdResult, recognise_depth};
use crate::estimator::{DoorEstimate, DoorEstimator, EstimatorInput, NotFound};
use crate::odometry_drift::{DriftConfig, LandmarkSighting, OdometryDrift};
use doorsim_msgs::draw::{Canvas, DrawFrame, Rgba, Shape};
use doorsim_msgs::{CameraFrame, DoorEntry, Point2, Pose2};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Settings of the in-loop RGB-D door estimator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RgbdEstimatorConfig {
    /// The recogniser.
    pub recogniser: RgbdConfig,
    /// Before the first sighting, a recognised door is the database's only with its
    /// centroid within this of where the prior puts it, metres.
    pub gate_m: f64,
    /// … and its wall within this of the prior's wall direction, radians.
    pub gate_rad: f64,
    /// Once sighted, a recognised door is the same only within this of the estimate,
    /// metres (the far room through an open door, a leaf's plane, are not the door)…
    pub tracking_gate_m: f64,
    /// … and its wall within this of the estimate's, radians.
    pub tracking_gate_rad: f64,
    /// … and its jambs within this of the database's opening width, metres (a door the
    /// box cut off: from its one jamb to the box's edge; accepting any narrower cut, the
    /// semi-open suite lost 4 of 20 passages to leaf collisions).
    pub width_tolerance_m: f64,
    /// The door's state is voted on by this many latest accepted recognitions.
    pub votes: usize,
    /// A state needs at least this many of those votes.
    pub quorum: usize,
    /// Each new placement of the door multiplies the weight of the earlier ones by this
    /// (odometry drifts as the base drives: later, nearer sightings count most).
    pub forget: f64,
    /// Stairs segments remembered, at most (the oldest are forgotten first).
    pub max_hazards: usize,
    /// Opening angle assumed for a door recognised open (or not yet recognised), radians.
    pub open_angle_rad: f64,
    /// Opening angle assumed for a semi-open door whose leaf plane was not seen, radians.
    pub semi_open_angle_rad: f64,
    /// The odometry's drift calibration from the door's sightings.
    pub drift: DriftConfig,
    /// Accepted sightings kept for the drift fit and the average, at most.
    pub history: usize,
}

impl Default for RgbdEstimatorConfig {
    fn default() -> Self {
        Self {
            recogniser: RgbdConfig::default(),
            gate_m: 0.6,
            gate_rad: 20f64.to_radians(),
            tracking_gate_m: 0.25,
            tracking_gate_rad: 8f64.to_radians(),
            width_tolerance_m: 0.15,
            votes: 5,
            quorum: 3,
            forget: 0.8,
            max_hazards: 64,
            open_angle_rad: std::f64::consts::FRAC_PI_2,
            semi_open_angle_rad: 45f64.to_radians(),
            drift: DriftConfig::default(),
            history: 50,
        }
    }
}

/// What the recogniser says the traversal must respect.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RgbdGate {
    /// The door's state by majority of the latest accepted recognitions (none before a
    /// quorum).
    pub door: Option<Landmark>,
    /// Stairs nosings recognised so far, as segments in the base frame, metres.
    pub stairs_in_base: Vec<[Point2; 2]>,
}

/// A door recognised in one frame, in the base frame at the frame's tick.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sighting {
    state: Landmark,
    /// The opening's front mid-point, base frame, metres.
    centroid_in_base: Point2,
    /// Unit direction of the jambs' line, base frame.
    wall_in_base: Point2,
    /// Jamb to jamb, metres.
    width_m: f64,
    /// The centroid's depth in the sensor frame, metres.
    depth_m: f64,
    /// Points of the wall plane the direction came from (0: from the jambs).
    wall_support: usize,
    leaf_angle_rad: Option<f64>,
}

/// A sighting replaces the latest in the history unless the base moved on from that one
/// by this, metres…
const HISTORY_SPACING_M: f64 = 0.02;

/// … or turned by this, radians.
const HISTORY_SPACING_RAD: f64 = 1.0 * std::f64::consts::PI / 180.0;

/// An accepted sighting as the drift fit and the average use it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Placed {
    /// The odometry tick it was made at.
    tick: u64,
    /// The opening's front mid-point, base frame, metres.
    centroid_in_base: Point2,
    /// The wall's direction along the prior's +x, base frame.
    axis_in_base: Point2,
    /// The centroid's depth in the sensor frame, metres.
    depth_m: f64,
    /// Points of the wall plane the direction came from (0: from the jambs).
    wall_support: usize,
}

impl Placed {
    /// Weights of the centroid and of the direction in the average: centroids by the
    /// inverse square of their depth (the Kinect's noise grows with z²), a wall
    /// direction by its plane's points (two jambs count as 50).
    fn weights(&self) -> [f64; 2] {
        [
            1.0 / self.depth_m.max(0.5).powi(2),
            (self.wall_support as f64).max(50.0),
        ]
    }

    /// As a landmark sighting for the drift fit: the centroid's noise grows with z² as
    /// the Kinect's depth noise does (1 cm at 1.4 m); a plane's direction is good to
    /// about half a degree, two jambs' to about two.
    fn as_landmark(&self) -> LandmarkSighting {
        LandmarkSighting {
            tick: self.tick,
            point_in_base: self.centroid_in_base,
            axis_in_base: self.axis_in_base,
            point_sigma_m: 0.005 + 0.0025 * self.depth_m.powi(2),
            axis_sigma_rad: if self.wall_support > 0 { 0.5f64 } else { 2.0 }.to_radians(),
        }
    }
}

/// Weighted sums of the door's sightings in the odometry frame: the centroids, and the
/// wall's direction apart (weighted by how many points its plane holds).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Fused {
    weight: f64,
    centroid: Point2,
    axis_weight: f64,
    axis: Point2,
    /// Where the centroid lies in the door frame.
    face_in_door: Point2,
}

impl Fused {
    /// Adds a centroid and a wall direction (odometry frame), the earlier sums scaled by
    /// `forget`.
    fn add(&mut self, centroid: Point2, axis: Point2, weights: [f64; 2], forget: f64) {
        self.weight = self.weight * forget + weights[0];
        self.centroid = self.centroid.scale(forget) + centroid.scale(weights[0]);
        self.axis_weight = self.axis_weight * forget + weights[1];
        self.axis = self.axis.scale(forget) + axis.scale(weights[1]);
    }

    fn odom_from_door(&self) -> Option<Pose2> {
        let axis = self.axis.normalized()?;
        (self.weight > 0.0).then(|| {
            let turn = Pose2::from_parts(Point2::ZERO, axis.angle());
            let centroid = self.centroid.scale(1.0 / self.weight);
            Pose2::from_parts(
                centroid - turn.transform_vector(self.face_in_door),
                axis.angle(),
            )
        })
    }
}

/// Seed 003's recogniser as a door estimator (see the module docs).
#[derive(Debug, Clone)]
pub struct RgbdDoorEstimator {
    config: RgbdEstimatorConfig,
    fused: Fused,
    votes: VecDeque<Landmark>,
    leaf_angle_rad: Option<f64>,
    hazards_in_odom: VecDeque<[Point2; 2]>,
    /// The raw odometry's latest `odom_from_base` (the stairs are kept in its frame).
    odom_from_base: Pose2,
    /// The odometry calibrated by the door's sightings: the frame the door is placed in.
    drift: OdometryDrift,
    /// The accepted sightings, oldest first.
    history: VecDeque<Placed>,
    latest: Option<Latest>,
}

/// The latest frame's stages, for recordings.
#[derive(Debug, Clone)]
struct Latest {
    stamp_s: f64,
    base_from_sensor: Pose2,
    result: RgbdResult,
    accepted: bool,
}

impl RgbdDoorEstimator {
    /// An estimator with nothing recognised yet.
    pub fn new(config: RgbdEstimatorConfig) -> Self {
        Self {
            config,
            fused: Fused::default(),
            votes: VecDeque::new(),
            leaf_angle_rad: None,
            hazards_in_odom: VecDeque::new(),
            odom_from_base: Pose2::IDENTITY,
            drift: OdometryDrift::new(config.drift),
            history: VecDeque::new(),
            latest: None,
        }
    }

    /// The door state and stairs, in the base frame of the latest tick.
    pub fn gate(&self) -> RgbdGate {
        let base_from_odom = self.odom_from_base.inverse();
        RgbdGate {
            door: self.door_state(),
            stairs_in_base: self
                .hazards_in_odom
                .iter()
                .map(|s| s.map(|p| base_from_odom.transform_point(p)))
                .collect(),
        }
    }

    /// The state at least a quorum of the latest votes agree on.
    fn door_state(&self) -> Option<Landmark> {
        Landmark::ALL
            .into_iter()
            .find(|l| self.votes.iter().filter(|v| *v == l).count() >= self.config.quorum.max(1))
    }

    /// Recognises a new frame: remembers its stairs and, when it shows the database door,
    /// fuses its placement and state.
    fn update(&mut self, frame: &CameraFrame, input: &EstimatorInput<'_>) {
        let Some(depth) = frame.depth.as_ref() else {
            return;
        };
        if self
            .latest
            .as_ref()
            .is_some_and(|l| l.stamp_s >= frame.stamp_s)
        {
            return;
        }
        let result = recognise_depth(depth, &frame.base_from_optical, &self.config.recogniser);
        let base_from_sensor = frame.base_from_optical.optical_axis_on_floor();
        let to_base = |c: [f64; 2]| base_from_sensor.transform_point(Point2::new(c[1], -c[0]));
        self.remember_stairs(&result, &to_base, input.odom_from_base);
        let face_width_m = face_opening_width(input.door, self.door_from_base(input));
        let sighting = sighting(&result, &to_base, face_width_m);
        let accepted = sighting.filter(|s| self.matches(s, input));
        if let Some(s) = accepted {
            let tick = self.drift.tick_at(frame.stamp_s);
            self.fuse(&s, tick, input);
        }
        self.latest = Some(Latest {
            stamp_s: frame.stamp_s,
            base_from_sensor,
            result,
            accepted: accepted.is_some(),
        });
    }

    fn remember_stairs(
        &mut self,
        result: &RgbdResult,
        to_base: &dyn Fn([f64; 2]) -> Point2,
        odom_from_base: Pose2,
    ) {
        let r = &result.recognition;
        if r.landmark != Some(Landmark::Stairs) {
            return;
        }
        let lines = r.jumps.iter().filter(|j| j.stairs).flat_map(|j| j.between);
        let mut seen: Vec<usize> = Vec::new();
        for i in lines {
            if seen.contains(&i) {
                continue;
            }
            seen.push(i);
            let c = &r.clusters[i];
            let half = [c.axis[0] * 0.5 * c.length_m, c.axis[1] * 0.5 * c.length_m];
            let ends = [
                [c.centre_m[0] - half[0], c.centre_m[1] - half[1]],
                [c.centre_m[0] + half[0], c.centre_m[1] + half[1]],
            ];
            self.hazards_in_odom
                .push_back(ends.map(|e| odom_from_base.transform_point(to_base(e))));
        }
        while self.hazards_in_odom.len() > self.config.max_hazards {
            self.hazards_in_odom.pop_front();
        }
    }

    /// The door estimate, `door_from_base`: the fused placements (in the calibrated
    /// odometry frame), else the prior.
    fn door_from_base(&self, input: &EstimatorInput<'_>) -> Pose2 {
        match self.fused.odom_from_door() {
            Some(odom_from_door) => odom_from_door.inverse() * self.drift.odom_from_base(),
            None => prior_door_from_base(input),
        }
    }

    /// Whether a sighting is the database door where the estimate puts it, ahead of the
    /// base: within the prior's gates before the first sighting, the tracking gates after.
    fn matches(&self, s: &Sighting, input: &EstimatorInput<'_>) -> bool {
        let door = input.door;
        let door_from_base = self.door_from_base(input);
        let (gate_m, gate_rad) = if self.fused.weight > 0.0 {
            (self.config.tracking_gate_m, self.config.tracking_gate_rad)
        } else {
            (self.config.gate_m, self.config.gate_rad)
        };
        let base_from_door = door_from_base.inverse();
        let predicted = base_from_door.transform_point(face_centre_in_door(door, door_from_base));
        let axis = base_from_door.transform_vector(Point2::new(1.0, 0.0));
        let misalignment = s.wall_in_base.cross(axis).abs().asin();
        predicted.x > 0.0
            && s.centroid_in_base.distance(predicted) <= gate_m
            && misalignment <= gate_rad
            && (s.width_m - door.width()).abs() <= self.config.width_tolerance_m
    }

    /// Adds a sighting made at odometry tick `tick` to the history, refits the odometry's
    /// drift to the history and averages its placements of the door; adds its state to
    /// the votes.
    fn fuse(&mut self, s: &Sighting, tick: u64, input: &EstimatorInput<'_>) {
        let prior = prior_door_from_base(input);
        let base_from_prior_door = prior.inverse();
        // The jambs' line points along the prior's +x.
        let prior_axis = base_from_prior_door.transform_vector(Point2::new(1.0, 0.0));
        let axis = if s.wall_in_base.dot(prior_axis) >= 0.0 {
            s.wall_in_base
        } else {
            s.wall_in_base.scale(-1.0)
        };
        self.keep_spread_out(tick);
        self.history.push_back(Placed {
            tick,
            centroid_in_base: s.centroid_in_base,
            axis_in_base: axis,
            depth_m: s.depth_m,
            wall_support: s.wall_support,
        });
        let oldest = self.drift.oldest_tick();
        while self.history.len() > self.config.history.max(1)
            || self.history.front().is_some_and(|p| p.tick < oldest)
        {
            self.history.pop_front();
        }
        let landmarks: Vec<LandmarkSighting> =
            self.history.iter().map(Placed::as_landmark).collect();
        self.drift.fit(&landmarks);
        let face_in_door = face_centre_in_door(input.door, self.door_from_base(input));
        self.fused = self.average(face_in_door);
        self.votes.push_back(s.state);
        while self.votes.len() > self.config.votes.max(1) {
            self.votes.pop_front();
        }
        if s.state == Landmark::SemiOpenDoor {
            self.leaf_angle_rad = s.leaf_angle_rad.or(self.leaf_angle_rad);
        }
    }

    /// Drops the latest sighting when the base has not moved on from it by
    /// [`HISTORY_SPACING_M`] or turned by [`HISTORY_SPACING_RAD`] by `tick`: a base that
    /// stands (waits, or opens the door with its arm) would otherwise fill the history
    /// with one view, and the drift fitted to it would fall back to the prior's.
    fn keep_spread_out(&mut self, tick: u64) {
        let Some(last) = self.history.back() else {
            return;
        };
        let [then, now] = self.drift.odom_from_base_at(&[last.tick, tick])[..] else {
            return;
        };
        let turned = doorsim_msgs::normalize_angle(now.theta - then.theta).abs();
        if then.translation().distance(now.translation()) < HISTORY_SPACING_M
            && turned < HISTORY_SPACING_RAD
        {
            self.history.pop_back();
        }
    }

    /// The history's placements of the door through the calibrated odometry, earlier ones
    /// forgotten by [`RgbdEstimatorConfig::forget`] per later one.
    fn average(&self, face_in_door: Point2) -> Fused {
        let ticks: Vec<u64> = self.history.iter().map(|p| p.tick).collect();
        let poses = self.drift.odom_from_base_at(&ticks);
        let mut fused = Fused {
            face_in_door,
            ..Fused::default()
        };
        for (p, odom) in self.history.iter().zip(poses) {
            fused.add(
                odom.transform_point(p.centroid_in_base),
                odom.transform_vector(p.axis_in_base),
                p.weights(),
                self.config.forget.clamp(0.0, 1.0),
            );
        }
        fused
    }

    /// The opening angle the estimate reports, from the voted state.
    fn opening_angle_rad(&self) -> f64 {
        match self.door_state() {
            Some(Landmark::ClosedDoor) => 0.0,
            Some(Landmark::SemiOpenDoor) => self
                .leaf_angle_rad
                .unwrap_or(self.config.semi_open_angle_rad),
            _ => self.config.open_angle_rad,
        }
    }
}

/// The door seen through the believed pose, `door_from_base` (the database entry's frame).
fn prior_door_from_base(input: &EstimatorInput<'_>) -> Pose2 {
    input.door.map_from_door().inverse() * input.believed_map_from_base
}

/// Where the recogniser's centroid lies on `door` seen from a base at `door_from_base`:
/// the opening's mid-point on the frame's face towards the base, door frame, metres.
pub fn face_centre_in_door(door: &DoorEntry, door_from_base: Pose2) -> Point2 {
    let g = &door.geometry;
    // The door frame's +y is the baseline's left normal; canonical +y the swing side.
    let swing_in_door = door.swing_sign();
    let canonical_y = if on_swing_side(door, door_from_base) {
        g.frame_inside_y()
    } else {
        g.frame_outside_y()
    };
    Point2::new(0.5 * door.width(), canonical_y * swing_in_door)
}

/// Whether a base at `door_from_base` stands on the side `door`'s leaf swings towards
/// (the frame's inside).
fn on_swing_side(door: &DoorEntry, door_from_base: Pose2) -> bool {
    door_from_base.y * door.swing_sign() > 0.0
}

/// The opening's width on `door`'s face towards a base at `door_from_base` (the jambs'
/// distance there), metres.
fn face_opening_width(door: &DoorEntry, door_from_base: Pose2) -> f64 {
    let g = &door.geometry;
    if on_swing_side(door, door_from_base) {
        g.width_inside
    } else {
        g.width_outside
    }
}

/// A frame's door, if it recognised one (also behind stairs), in the base frame. A door
/// the box cut off is placed with the database's opening width `face_width_m` instead of
/// the width the recogniser had to assume: its centroid moves along the wall by half the
/// difference.
fn sighting(
    result: &RgbdResult,
    to_base: &dyn Fn([f64; 2]) -> Point2,
    face_width_m: f64,
) -> Option<Sighting> {
    let door = result.recognition.door?;
    let [a, b] = door.jambs_m;
    let along = to_base(b) - to_base(a);
    // The wall's direction from its plane where one was found (its normal turned a
    // quarter towards b), else from the jambs.
    let wall = door
        .wall_normal
        .map(|n| {
            let origin = to_base([0.0, 0.0]);
            let normal = to_base(n) - origin;
            let tangent = normal.perp();
            if tangent.dot(along) >= 0.0 {
                tangent
            } else {
                tangent.scale(-1.0)
            }
        })
        .unwrap_or(along)
        .normalized()?;
    let mut centroid_in_base = to_base(door.centroid_m);
    if let Some(cut) = door.cut {
        let from_jamb = centroid_in_base - to_base(cut.seen_jamb_m);
        let towards = if wall.dot(from_jamb) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let shift = 0.5 * (face_width_m - cut.assumed_width_m) * towards;
        centroid_in_base = centroid_in_base + wall.scale(shift);
    }
    Some(Sighting {
        state: door.state,
        centroid_in_base,
        wall_in_base: wall,
        width_m: along.norm(),
        depth_m: door.centroid_m[1],
        wall_support: if door.wall_normal.is_some() {
            door.wall_inliers
        } else {
            0
        },
        leaf_angle_rad: door.leaf_angle_rad,
    })
}

impl DoorEstimator for RgbdDoorEstimator {
    fn name(&self) -> &'static str {
        "rgbd"
    }

    fn estimate(&mut self, input: &EstimatorInput<'_>) -> Result<DoorEstimate, NotFound> {
        self.odom_from_base = input.odom_from_base;
        self.drift.record(input.stamp_s, input.odom_from_base);
        if let Some(frame) = input.camera {
            self.update(frame, input);
        }
        let door_from_base = self.door_from_base(input);
        // The base pose in the map that puts the database door where it is estimated.
        let map_from_base = input.door.map_from_door() * door_from_base;
        Ok(DoorEstimate::from_map_pose(
            input.stamp_s,
            input.door,
            map_from_base,
            self.opening_angle_rad(),
        ))
    }

    fn draw(&self, canvas: &mut dyn Canvas) {
        if let Some(latest) = &self.latest {
            draw_stages(canvas, latest);
        }
        let hazards = self.gate().stairs_in_base;
        if !hazards.is_empty() {
            canvas.draw(
                DrawFrame::Base,
                "rgbd/stairs_hazards",
                Shape::Lines {
                    strips: hazards.into_iter().map(|s| s.to_vec()).collect(),
                    colour: Rgba::RED,
                },
            );
        }
        let state = self.door_state().map_or("none", Landmark::name);
        canvas.draw(
            DrawFrame::Base,
            "rgbd/door_state",
            Shape::Text(format!("door state (vote): {state}")),
        );
    }
}

/// The latest frame's stages on the floor plane, base frame: the cloud in the filter's
/// box, each plane's inliers, the edge points, the clusters, the jumps and the landmark.
fn draw_stages(canvas: &mut dyn Canvas, latest: &Latest) {
    let s = latest.base_from_sensor;
    let to_base = |p: [f64; 3]| s.transform_point(Point2::new(p[2], -p[0]));
    let r = &latest.result;
    let cloud: Vec<Point2> = r
        .cloud
        .cells
        .iter()
        .filter_map(|c| c.point())
        .step_by(7)
        .map(to_base)
        .collect();
    let points =
        |points: Vec<Point2>, colour: Rgba, radius_m: f64, labels: Vec<String>| Shape::Points {
            points,
            colour,
            radius_m,
            labels,
        };
    canvas.draw(
        DrawFrame::Base,
        "rgbd/cloud_ndf",
        points(cloud, Rgba::GREY, 0.004, Vec::new()),
    );
    for (k, plane) in r.planes.iter().enumerate() {
        let inliers = plane
            .inliers
            .iter()
            .step_by(5)
            .filter_map(|&i| r.cloud.cells[i].point())
            .map(to_base)
            .collect();
        let colour = [Rgba::BLUE, Rgba::GREEN, Rgba::CYAN, Rgba::MAGENTA][k % 4];
        canvas.draw(
            DrawFrame::Base,
            &format!("rgbd/planes/{k}"),
            points(inliers, colour, 0.006, Vec::new()),
        );
    }
    let edges = r.edges.iter().map(|e| to_base(e.p)).collect();
    canvas.draw(
        DrawFrame::Base,
        "rgbd/edge_points",
        points(edges, Rgba::ORANGE, 0.008, Vec::new()),
    );
    draw_recognition(canvas, latest, &to_base);
}

/// The clusters (labelled dot or line), the jumps and the recognised landmark.
fn draw_recognition(
    canvas: &mut dyn Canvas,
    latest: &Latest,
    to_base: &dyn Fn([f64; 3]) -> Point2,
) {
    let r = &latest.result.recognition;
    let on_floor = |c: [f64; 2]| to_base([c[0], 0.0, c[1]]);
    let centres = r.clusters.iter().map(|c| on_floor(c.centre_m)).collect();
    let labels = r
        .clusters
        .iter()
        .map(|c| format!("{:?}", c.shape).to_lowercase())
        .collect();
    canvas.draw(
        DrawFrame::Base,
        "rgbd/clusters",
        Shape::Points {
            points: centres,
            colour: Rgba::MAGENTA,
            radius_m: 0.03,
            labels,
        },
    );
    let jumps = r
        .jumps
        .iter()
        .map(|j| j.between.map(|i| on_floor(r.clusters[i].centre_m)).to_vec())
        .collect();
    canvas.draw(
        DrawFrame::Base,
        "rgbd/jumps",
        Shape::Lines {
            strips: jumps,
            colour: Rgba::MAGENTA,
        },
    );
    if let (Some(landmark), Some(c)) = (r.landmark, r.centroid_m) {
        let verdict = if latest.accepted {
            ""
        } else {
            " (not the door)"
        };
        canvas.draw(
            DrawFrame::Base,
            "rgbd/landmark",
            Shape::Points {
                points: vec![on_floor(c)],
                colour: Rgba::RED,
                radius_m: 0.05,
                labels: vec![format!("{}{verdict}", landmark.name())],
            },
        );
    }
}

#[cfg(test)]
#[path = "estimator_tests.rs"]
mod tests;
