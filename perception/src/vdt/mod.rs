//! Seed 001's vision-based door traversal (VDT), perception side: the door localised in a
//! monocular grey image with a minimalistic model, by indexing on pairs of upright line
//! segments and consistency over time.
//!
//! One frame runs, in order: line segments ([`segments`], LSD), scene prediction from
//! the current estimate ([`model`], §3.2), preselection, the indexing table and the
//! hypotheses in image coordinates ([`indexing`], §3.3–3.4, eqs. 4–8), the door position
//! with the orientation frozen ([`pose`], eqs. 9–10), and fusion over time in the
//! odometry frame ([`temporal`], §3.5). Only the nominal intrinsics and the head's
//! measured joints are used: the lens's calibration error stays uncorrected, as seed 001
//! §2.3 runs uncalibrated.
//!
//! All work is in local (odometry) coordinates after the one request to the localiser at
//! initialisation (§3.1 state 1): later corrections of the global pose never move the
//! door estimate.

pub mod indexing;
pub mod model;
pub mod near;
pub mod pose;
pub mod refine;
pub mod segments;
pub mod temporal;
pub mod upright;

use crate::estimator::{DoorEstimate, DoorEstimator, EstimatorInput, NotFound};
use doorsim_msgs::draw::{Canvas, DrawFrame, Rgba, Shape};
use doorsim_msgs::image::Intrinsics;
use doorsim_msgs::{CameraFrame, DoorEntry, Point2, Pose2};
use indexing::{ImageHypothesis, IndexTable, IndexingConfig, ViewGeometry};
use model::{FrameModel, Prediction, isometry, isometry_planar, predict};
use nalgebra::{Isometry3, Point3};
use segments::ImageSegment;
use temporal::{TemporalConfig, Tracker};

/// Everything the VDT's perception can be tuned by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdtConfig {
    /// Height of the door frame's upright edges in the model, metres.
    pub model_height_m: f64,
    /// Position uncertainty the sensor cone is widened by, metres (§3.2: the margin in
    /// pixels grows as the door gets closer).
    pub cone_widening_m: f64,
    /// Pieces of one edge are joined when their tilts differ by less than this, radians …
    pub join_tilt_rad: f64,
    /// … their lines by less than this, pixels …
    pub join_offset_px: f64,
    /// … and the gap between them is at most this, pixels.
    pub join_gap_px: f64,
    /// §3.3–3.4.
    pub indexing: IndexingConfig,
    /// §3.5.
    pub temporal: TemporalConfig,
    /// The tracked hypothesis replaces the prior once its probability reaches this …
    pub accept_p: f64,
    /// … and this many frames confirmed it (consistency over time, §3.5).
    pub accept_confirmations: u32,
    /// Hypotheses further from the prior than this fraction of the distance to the door
    /// (plus [`Self::prior_error_m`], plus what the tolerated orientation error of eq. 4
    /// moves the door by: [`VdtConfig::tolerated_prior_error_m`]) are outside the
    /// tolerated initial error (seed 001 §4: up to 15° and 25 % of the distance) and are
    /// not accepted.
    pub prior_error_fraction: f64,
    /// Absolute part of the tolerated prior error, metres.
    pub prior_error_m: f64,
    /// `ε_par` of eq. 4 (fraction of the distance) once vision has corrected the prior.
    pub converged_eps_par_fraction: f64,
    /// `ε_φ` of eq. 4 once vision has corrected the prior, radians.
    pub converged_eps_phi_rad: f64,
    /// Whether the door's orientation is refined from the bearings of the approach
    /// ([`refine`]) and the estimate turned to it about the tracked centre (beyond seed
    /// 001, which freezes the orientation: §3.4).
    pub estimate_orientation: bool,
    /// Bearings needed before the refined pose is used.
    pub min_bearings: usize,
    /// Largest standard error of the refined orientation that is used, radians.
    pub max_theta_std_rad: f64,
    /// Largest orientation correction taken, radians (the tolerated initial error).
    pub max_orientation_correction_rad: f64,
    /// Largest distance between the refined and the tracked door centre, metres.
    pub max_refined_shift_m: f64,
    /// Before vision first corrects the prior, the accepted hypothesis must have this
    /// many times the probability of each rival …
    pub dominance: f64,
    /// … a hypothesis further than this to the side of the line of sight through it,
    /// metres.
    pub rival_distance_m: f64,
    /// A frame's matches are kept for the refinement when its top hypothesis lies this
    /// close to the estimate, metres …
    pub bearing_gate_m: f64,
    /// … plus this fraction of the distance from the camera.
    pub bearing_gate_fraction: f64,
    /// The near correction's gates ([`near`]).
    pub near: near::NearConfig,
    /// Once the initial search has run this long without a hypothesis that replaces the
    /// prior, seconds (the three looks take 2.4–2.8 s; the first round's focused frames,
    /// which the looks that found a hypothesis add, end 3.0–4.4 s in, so these are
    /// indexed relaxed: 4.5 s, after the whole first round, gave the same 148/150 on the
    /// seed001 suite) …
    pub relax_search_after_s: f64,
    /// … eq. 5's displacement counts beyond this fraction of the object's width at the
    /// gate's widening ([`IndexingConfig::shift_knee_fraction`]): the search first
    /// trusts eq. 5 as the paper has it, then the tolerated initial error it widened its
    /// gates for.
    pub relaxed_shift_knee_fraction: f64,
}

impl Default for VdtConfig {
    fn default() -> Self {
        Self {
            model_height_m: 2.05,
            cone_widening_m: 0.4,
            join_tilt_rad: 2f64.to_radians(),
            join_offset_px: 2.5,
            join_gap_px: 25.0,
            indexing: IndexingConfig::default(),
            temporal: TemporalConfig::default(),
            accept_p: 6.0,
            accept_confirmations: 3,
            prior_error_fraction: 0.3,
            prior_error_m: 0.3,
            converged_eps_par_fraction: 0.08,
            converged_eps_phi_rad: 6f64.to_radians(),
            estimate_orientation: true,
            min_bearings: 40,
            max_theta_std_rad: 2.5f64.to_radians(),
            max_orientation_correction_rad: 25f64.to_radians(),
            max_refined_shift_m: 0.25,
            dominance: 2.0,
            rival_distance_m: 0.25,
            bearing_gate_m: 0.03,
            bearing_gate_fraction: 0.015,
            near: near::NearConfig::default(),
            relax_search_after_s: 3.0,
            relaxed_shift_knee_fraction: 0.8,
        }
    }
}

impl VdtConfig {
    /// A frame's line segments, pieces of one edge joined, pixels.
    fn segments(&self, grey: &doorsim_msgs::image::GreyImage) -> Vec<ImageSegment> {
        segments::join_collinear(
            &segments::extract(grey),
            self.join_tilt_rad,
            self.join_offset_px,
            self.join_gap_px,
        )
    }

    /// How far from the prior's door centre, `distance_m` from the camera, the true one
    /// may lie, metres: the position error ([`Self::prior_error_m`] plus
    /// [`Self::prior_error_fraction`] of the distance) plus the chord `2 d sin(ε_φ / 2)`
    /// that the tolerated orientation error `ε_φ` of eq. 4 swings the door through about
    /// the robot (seed 001 §4 deteriorates both at once).
    fn tolerated_prior_error_m(&self, distance_m: f64) -> f64 {
        let swing = 2.0 * (0.5 * self.indexing.eps_phi_rad).sin();
        self.prior_error_m + (self.prior_error_fraction + swing) * distance_m
    }

    /// How close a frame's top hypothesis must lie to the estimate for its matches to be
    /// kept, at `range_m` from the camera, metres.
    fn bearing_gate_at(&self, range_m: f64) -> f64 {
        self.bearing_gate_m + self.bearing_gate_fraction * range_m
    }

    /// §3.3's gates for this frame. Until vision has corrected the prior the region of
    /// interest and the centre-shift gate widen by the tolerated initial error
    /// (`search_fraction` of the predicted object's width); once it has, the tolerated pose
    /// error of eq. 4 is the estimate's, not the localiser's (§4: the processed region
    /// shrinks as the hypothesis becomes reliable). `relaxed`: eq. 5's knee
    /// ([`Self::relaxed_shift_knee_fraction`]) once the search has run long.
    fn gates(&self, corrected: bool, search_fraction: f64, relaxed: bool) -> IndexingConfig {
        let (eps_par_fraction, eps_phi_rad) = if corrected {
            (self.converged_eps_par_fraction, self.converged_eps_phi_rad)
        } else {
            (self.indexing.eps_par_fraction, self.indexing.eps_phi_rad)
        };
        IndexingConfig {
            eps_par_fraction,
            eps_phi_rad,
            roi_margin_fraction: self.indexing.roi_margin_fraction.max(search_fraction),
            max_center_shift_fraction: self.indexing.max_center_shift_fraction.max(search_fraction),
            shift_knee_fraction: relaxed.then_some(self.relaxed_shift_knee_fraction),
            ..self.indexing
        }
    }
}

/// Where one frame was taken: the camera against the door estimate and the odometry
/// frame, and its nominal intrinsics.
struct FramePoses<'a> {
    door_from_optical: &'a Isometry3<f64>,
    odom_from_optical: &'a Isometry3<f64>,
    k: &'a Intrinsics,
}

/// What one frame gave, kept for drawing and tests.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameReport {
    /// When the frame was exposed, seconds.
    pub stamp_s: f64,
    /// All extracted segments (joined), pixels.
    pub extracted: Vec<ImageSegment>,
    /// The preselected ones, pixels.
    pub preselected: Vec<ImageSegment>,
    /// The predicted upright edges, pixels.
    pub predicted: Vec<ImageSegment>,
    /// Entries in the indexing table.
    pub table_entries: usize,
    /// Fused image hypotheses that passed the rejection, most probable first.
    pub hypotheses: Vec<ImageHypothesis>,
    /// Their door centres, odometry frame, metres.
    pub centres_in_odom: Vec<Point2>,
}

/// Seed 001's VDT perception as a door estimator.
#[derive(Debug, Clone)]
pub struct VdtEstimator {
    cfg: VdtConfig,
    state: Option<Local>,
    report: FrameReport,
    frozen: bool,
    /// Whether the initial search is under way: hypotheses are gathered over its looks
    /// but none replaces the prior until it ends (§3.1 state 2).
    searching: bool,
    /// When the search's first frame was exposed, seconds.
    search_since_s: Option<f64>,
    /// The near looks' matches while they last ([`near`]).
    near: Option<near::NearCorrector>,
    /// The latest near correction taken, if any.
    near_shift: Option<near::NearShift>,
}

/// The local frame fixed at initialisation.
#[derive(Debug, Clone)]
struct Local {
    door_id: String,
    model: FrameModel,
    /// The prior: the door through the one localiser reading, odometry frame.
    odom_from_door_prior: Pose2,
    /// The current estimate: the prior's orientation, corrected position.
    odom_from_door: Pose2,
    tracker: Tracker,
    /// Whether vision has corrected the prior.
    corrected: bool,
    /// The camera at the latest frame, odometry frame, metres.
    camera_in_odom: Point2,
    /// The bearings of the matched edges over the approach.
    refiner: refine::PoseRefiner,
    /// The base at the latest call, for drawing in the base frame.
    base_from_odom: Pose2,
}

impl VdtEstimator {
    /// An estimator that initialises on its first call.
    pub fn new(cfg: VdtConfig) -> Self {
        Self {
            cfg,
            state: None,
            report: FrameReport::default(),
            frozen: false,
            searching: false,
            search_since_s: None,
            near: None,
            near_shift: None,
        }
    }

    /// Starts (`true`) or ends the near looks ([`near`]): while they last, frames are
    /// matched edge by edge instead of indexed; when they end, the estimate moves by the
    /// shift both jambs agree on, if they agree.
    pub fn near_look(&mut self, on: bool) {
        match (on, self.near.take()) {
            (true, corrector) => self.near = Some(corrector.unwrap_or_default()),
            (false, Some(corrector)) => self.apply_near(&corrector),
            (false, None) => {}
        }
    }

    /// Starts (`true`) or ends the initial search (§3.1 state 2): while it lasts, every
    /// frame is indexed with the gates of the uncorrected prior and its hypotheses fused
    /// over time, but none replaces the prior — "the pose estimations from these three
    /// searches are fused afterwards". When it ends, the best tracked hypothesis replaces
    /// the prior if [`Self::door_found`] would say so.
    pub fn search(&mut self, on: bool) {
        let ended = self.searching && !on;
        self.searching = on;
        if !on {
            self.search_since_s = None;
        }
        if let (true, Some(local)) = (ended, self.state.as_mut()) {
            local.correct(local.camera_in_odom, &self.cfg);
        }
    }

    /// Whether vision has corrected the prior or, during the initial search, holds a
    /// hypothesis that would replace it when the search ends.
    pub fn door_found(&self) -> bool {
        self.state
            .as_ref()
            .is_some_and(|s| s.corrected || s.accepted(s.camera_in_odom, &self.cfg).is_some())
    }

    /// The latest near correction taken: the door's shift in the door frame, metres.
    pub fn near_shift(&self) -> Option<near::NearShift> {
        self.near_shift
    }

    fn apply_near(&mut self, corrector: &near::NearCorrector) {
        let Some(local) = self.state.as_mut() else {
            return;
        };
        let Some(shift) = corrector.shift(&self.cfg.near) else {
            return;
        };
        let Some(centre) = corrector.centre() else {
            return;
        };
        local.odom_from_door = local.odom_from_door * shift.door_in_estimate(centre);
        self.near_shift = Some(shift);
    }

    /// Stops (`true`) or resumes vision updates: the blind traversal of §3.7 drives on
    /// dead reckoning alone.
    pub fn freeze(&mut self, frozen: bool) {
        self.frozen = frozen;
    }

    /// The current door estimate in the odometry frame, if initialised.
    pub fn odom_from_door(&self) -> Option<Pose2> {
        self.state.as_ref().map(|s| s.odom_from_door)
    }

    /// The stored hypotheses over time, most probable first.
    pub fn tracked(&self) -> &[temporal::TrackedHypothesis] {
        self.state.as_ref().map_or(&[], |s| s.tracker.hypotheses())
    }

    /// Whether vision has replaced the prior.
    pub fn converged(&self) -> bool {
        self.state.as_ref().is_some_and(|s| s.corrected)
    }

    /// The latest frame's most probable hypothesis, if it gave one: the opening's centre
    /// in the odometry frame, metres, and its `P(fin)`.
    pub fn latest_hypothesis(&self) -> Option<(Point2, f64)> {
        let r = &self.report;
        r.centres_in_odom
            .first()
            .copied()
            .zip(r.hypotheses.first().map(|h| h.p))
    }

    /// The latest frame's report.
    pub fn report(&self) -> &FrameReport {
        &self.report
    }

    /// §3.1 state 1: the one localiser request; the door is fixed in the odometry frame
    /// (again only for a new door).
    fn initialise(&mut self, input: &EstimatorInput<'_>) -> &mut Local {
        if self
            .state
            .as_ref()
            .is_some_and(|s| s.door_id != input.door.id)
        {
            self.state = None;
        }
        let height_m = self.cfg.model_height_m;
        self.state
            .get_or_insert_with(|| Local::new(input, height_m))
    }

    /// Adds one near look's frame ([`near`]) with the base at `odom_from_base`.
    fn process_near(&mut self, frame: &CameraFrame, odom_from_base: Pose2) {
        let (Some(local), Some(corrector), Some(grey)) =
            (self.state.as_ref(), self.near.as_mut(), frame.grey.as_ref())
        else {
            return;
        };
        let k = frame.intrinsics;
        let (_, door_from_optical, camera_in_odom) = local.camera_poses(frame, odom_from_base);
        let centre = local.model_centre(camera_in_odom);
        let Some(prediction) = predict(&local.model, &door_from_optical, &k, 0.0) else {
            return;
        };
        let extracted = self.cfg.segments(grey);
        corrector.add_frame(
            &prediction,
            &extracted,
            &door_from_optical,
            &k,
            centre,
            &self.cfg.near,
        );
        self.report = FrameReport {
            stamp_s: frame.stamp_s,
            predicted: prediction.edges.iter().map(|e| e.segment).collect(),
            extracted,
            ..FrameReport::default()
        };
    }

    /// Whether the frame exposed at `stamp_s` is indexed with the relaxed eq. 5: the
    /// search has run [`VdtConfig::relax_search_after_s`] since its first frame.
    fn search_relaxed(&mut self, stamp_s: f64) -> bool {
        self.searching && {
            let since = *self.search_since_s.get_or_insert(stamp_s);
            stamp_s - since >= self.cfg.relax_search_after_s
        }
    }

    /// Runs one frame (§3.2–3.5) with the base at `odom_from_base`.
    fn process(&mut self, frame: &CameraFrame, odom_from_base: Pose2, door: &DoorEntry) {
        let cfg = self.cfg;
        let Some(grey) = frame.grey.as_ref() else {
            return;
        };
        let relaxed = self.search_relaxed(frame.stamp_s);
        let Some(local) = self.state.as_mut() else {
            return;
        };
        let k = frame.intrinsics;
        let (odom_from_optical, door_from_optical, camera_in_odom) =
            local.camera_poses(frame, odom_from_base);
        local.camera_in_odom = camera_in_odom;
        let distance = local
            .odom_from_door
            .transform_point(door_centre(door))
            .distance(camera_in_odom)
            .max(0.3);
        // Until vision has corrected the prior, the door may be anywhere within the
        // tolerated initial error: the cone and the gates widen by its image offset.
        let search_px = if local.corrected {
            0.0
        } else {
            k.fx * (cfg.indexing.eps_phi_rad.tan()
                + cfg.prior_error_fraction
                + cfg.prior_error_m / distance)
        };
        let margin = k.fx * cfg.cone_widening_m / distance + search_px;
        let mut report = FrameReport {
            stamp_s: frame.stamp_s,
            ..FrameReport::default()
        };
        report.extracted = cfg.segments(grey);
        let mut bearings = Vec::new();
        if let Some(prediction) = predict(&local.model, &door_from_optical, &k, margin) {
            let gates = cfg.gates(
                local.corrected,
                search_px / prediction.object_w_px.max(1.0),
                relaxed,
            );
            let poses = FramePoses {
                door_from_optical: &door_from_optical,
                odom_from_optical: &odom_from_optical,
                k: &k,
            };
            bearings = local.interpret(&prediction, &poses, &gates, &mut report);
        }
        let poses = FramePoses {
            door_from_optical: &door_from_optical,
            odom_from_optical: &odom_from_optical,
            k: &k,
        };
        local.integrate(&report, bearings, &poses, &cfg, !self.searching);
        self.report = report;
    }
}

impl Local {
    /// Where `frame`'s camera was with the base at `odom_from_base`: `odom_from_optical`,
    /// `door_from_optical` (the current estimate's door) and the camera in the odometry
    /// frame, metres.
    fn camera_poses(
        &self,
        frame: &CameraFrame,
        odom_from_base: Pose2,
    ) -> (Isometry3<f64>, Isometry3<f64>, Point2) {
        let odom_from_optical =
            isometry_planar(odom_from_base) * isometry(&frame.base_from_optical);
        let door_from_optical = isometry_planar(self.odom_from_door).inverse() * odom_from_optical;
        let cam = odom_from_optical.translation.vector;
        (
            odom_from_optical,
            door_from_optical,
            Point2::new(cam.x, cam.y),
        )
    }

    /// §3.3–3.4 on one frame against its prediction: fills `report` with the segments,
    /// the hypotheses and their door centres (eqs. 9–10, odometry frame); returns the
    /// bearings of the edges matched to the top hypothesis.
    fn interpret(
        &self,
        prediction: &Prediction,
        poses: &FramePoses<'_>,
        gates: &IndexingConfig,
        report: &mut FrameReport,
    ) -> Vec<refine::EdgeBearing> {
        let k = poses.k;
        let found = image_hypotheses(prediction, &report.extracted, k.cy, gates);
        report.predicted = prediction.edges.iter().map(|e| e.segment).collect();
        report.preselected = found.preselected;
        report.table_entries = found.table_entries;
        let [a, b] = self.model.opening_facing(prediction.camera_in_door);
        let width_m = a.distance(b);
        report.centres_in_odom = found
            .hypotheses
            .iter()
            .map(|h| {
                let c = pose::object_centre_in_door(h, width_m, poses.door_from_optical, k);
                self.odom_from_door.transform_point(c)
            })
            .collect();
        let bearings = found.hypotheses.first().map_or_else(Vec::new, |top| {
            edge_bearings(
                top,
                prediction,
                &report.preselected,
                poses.odom_from_optical,
                k,
                gates,
            )
        });
        report.hypotheses = found.hypotheses;
        bearings
    }

    /// §3.5 and the refinement: the frame's hypotheses into the tracker, the bearings into
    /// the refiner when the frame confirmed the best hypothesis, then the estimate.
    /// While `commit` is false (the initial search) the estimate keeps the prior.
    fn integrate(
        &mut self,
        report: &FrameReport,
        bearings: Vec<refine::EdgeBearing>,
        poses: &FramePoses<'_>,
        cfg: &VdtConfig,
        commit: bool,
    ) {
        let (odom_from_optical, k) = (poses.odom_from_optical, poses.k);
        let camera_in_odom = self.camera_in_odom;
        let new: Vec<(Point2, f64)> = report
            .centres_in_odom
            .iter()
            .zip(&report.hypotheses)
            .map(|(c, h)| (*c, h.p))
            .collect();
        // A stored hypothesis can only be refuted by a frame that shows its whole opening:
        // the offset views of the initial search show one side (§3.1 state 2).
        let along = Pose2::new(0.0, 0.0, self.odom_from_door.theta)
            .transform_vector(Point2::new(0.5 * self.opening_width_m(camera_in_odom), 0.0));
        let in_view = |c: Point2| opening_in_image(odom_from_optical, k, c, along);
        let temporal = if self.corrected {
            cfg.temporal
        } else {
            TemporalConfig {
                decay_out_of_view: 1.0,
                ..cfg.temporal
            }
        };
        self.tracker
            .update(&new, camera_in_odom, in_view, &temporal);
        // The bearings are the frame's top hypothesis's matches: they are kept only once
        // vision has corrected the prior and where that hypothesis is the estimate.
        let estimate = self.centre_in_odom(camera_in_odom);
        let confirmed = self.corrected
            && report.centres_in_odom.first().is_some_and(|c| {
                estimate.distance(*c) < cfg.bearing_gate_at(c.distance(camera_in_odom))
            });
        if confirmed {
            self.refiner.extend(bearings);
        }
        if !commit && !self.corrected {
            return;
        }
        self.correct(camera_in_odom, cfg);
        let moved = self.centre_in_odom(camera_in_odom).distance(estimate);
        if moved > cfg.bearing_gate_at(estimate.distance(camera_in_odom)) {
            // Another hypothesis won: the stored matches were the old one's.
            self.refiner.clear();
        }
    }

    /// The estimate from the tracked hypothesis (its centre, the prior's frozen
    /// orientation: §3.4), or from the refined pose once the approach has fixed the
    /// orientation ([`refine`]).
    fn correct(&mut self, camera_in_odom: Point2, cfg: &VdtConfig) {
        let Some(best) = self.accepted(camera_in_odom, cfg).copied() else {
            return;
        };
        let centre_in_door = self.model_centre(camera_in_odom);
        let about_centre = |theta: f64| {
            let rotated = Pose2::new(0.0, 0.0, theta).transform_vector(centre_in_door);
            Pose2::from_parts(best.centre_in_odom - rotated, theta)
        };
        // The latest well-determined orientation (the prior's until one is), turned
        // about the tracked centre: the image hypotheses fix the centre's bearing better
        // than the refinement, which trades it against the orientation.
        let tracked = about_centre(self.odom_from_door.theta);
        self.odom_from_door = self
            .refined(tracked, centre_in_door, cfg)
            .map_or(tracked, |r| about_centre(r.theta));
        self.corrected = true;
    }

    /// The tracked hypothesis the estimate takes: of those probable and confirmed enough
    /// and within the tolerated error of the prior, the most probable. Before vision first
    /// corrects the prior, it must dominate its rivals; after, it replaces the hypothesis
    /// the estimate follows (within [`VdtConfig::rival_distance_m`]) only if it dominates
    /// that one — the search's wide gates leave rivals in the tracker.
    fn accepted(
        &self,
        camera_in_odom: Point2,
        cfg: &VdtConfig,
    ) -> Option<&temporal::TrackedHypothesis> {
        let prior_centre = self
            .odom_from_door_prior
            .transform_point(self.model_centre(camera_in_odom));
        let tolerated = cfg.tolerated_prior_error_m(prior_centre.distance(camera_in_odom));
        let hypotheses = self.tracker.hypotheses();
        let mut candidates = hypotheses.iter().filter(|h| {
            h.p >= cfg.accept_p
                && h.confirmations >= cfg.accept_confirmations
                && h.centre_in_odom.distance(prior_centre) <= tolerated
        });
        let best = candidates.next()?;
        if !self.corrected {
            return dominates(hypotheses, best, camera_in_odom, cfg).then_some(best);
        }
        let estimate = self.centre_in_odom(camera_in_odom);
        let followed = std::iter::once(best)
            .chain(candidates)
            .find(|h| h.centre_in_odom.distance(estimate) <= cfg.rival_distance_m);
        match followed {
            Some(f) if best.p < cfg.dominance * f.p => Some(f),
            _ => Some(best),
        }
    }

    /// The refined pose, if its orientation is well determined, within the tolerated
    /// orientation error of the prior, and its door centre near the tracked hypothesis.
    fn refined(&self, tracked: Pose2, centre_in_door: Point2, cfg: &VdtConfig) -> Option<Pose2> {
        if !cfg.estimate_orientation || self.refiner.len() < cfg.min_bearings {
            return None;
        }
        let r = self.refiner.refine(self.odom_from_door)?;
        let correction =
            doorsim_msgs::normalize_angle(r.odom_from_door.theta - self.odom_from_door_prior.theta);
        let moved = r
            .odom_from_door
            .transform_point(centre_in_door)
            .distance(tracked.transform_point(centre_in_door));
        let ok = r.theta_std_rad <= cfg.max_theta_std_rad
            && correction.abs() <= cfg.max_orientation_correction_rad
            && moved <= cfg.max_refined_shift_m;
        ok.then_some(r.odom_from_door)
    }

    /// The opening's two edges on the face the camera at `camera_in_odom` looks at, door
    /// frame, metres.
    fn opening_seen_from(&self, camera_in_odom: Point2) -> [Point2; 2] {
        let viewer = self
            .odom_from_door
            .inverse()
            .transform_point(camera_in_odom);
        self.model.opening_facing(viewer)
    }

    /// The width of the opening the camera at `camera_in_odom` faces, metres.
    fn opening_width_m(&self, camera_in_odom: Point2) -> f64 {
        let [a, b] = self.opening_seen_from(camera_in_odom);
        a.distance(b)
    }

    /// The estimated centre of the opening the camera at `camera_in_odom` faces, odometry
    /// frame, metres.
    fn centre_in_odom(&self, camera_in_odom: Point2) -> Point2 {
        self.odom_from_door
            .transform_point(self.model_centre(camera_in_odom))
    }

    /// The centre of the opening the camera at `camera_in_odom` faces, door frame.
    fn model_centre(&self, camera_in_odom: Point2) -> Point2 {
        let [a, b] = self.opening_seen_from(camera_in_odom);
        (a + b).scale(0.5)
    }

    fn new(input: &EstimatorInput<'_>, height_m: f64) -> Self {
        let odom_from_door = input.map_from_odom.inverse() * input.door.map_from_door();
        Self {
            door_id: input.door.id.clone(),
            model: FrameModel::new(input.door, height_m),
            odom_from_door_prior: odom_from_door,
            odom_from_door,
            tracker: Tracker::default(),
            refiner: refine::PoseRefiner::default(),
            corrected: false,
            camera_in_odom: input.odom_from_base.translation(),
            base_from_odom: input.odom_from_base.inverse(),
        }
    }
}

/// Whether `best` outweighs every rival door position in `tracked` by
/// [`VdtConfig::dominance`]: §3.4's rejection by relative probability, asked of the
/// hypotheses over time before the first one replaces the prior. In the stationary
/// initial search a second opening a door's width over (a jamb paired with the next
/// upright) collects confirmations as fast as the true one, and the first to three
/// confirmations had won. A rival lies more than [`VdtConfig::rival_distance_m`] to the
/// side of the line from the camera (`camera_in_odom`) through `best`: hypotheses along
/// that line read one frame side at different scales (seed 001 §4's occluded side), steer
/// the robot the same way and are told apart by the motion (§3.5).
fn dominates(
    tracked: &[temporal::TrackedHypothesis],
    best: &temporal::TrackedHypothesis,
    camera_in_odom: Point2,
    cfg: &VdtConfig,
) -> bool {
    let Some(sight) = (best.centre_in_odom - camera_in_odom).normalized() else {
        return true;
    };
    tracked
        .iter()
        .filter(|h| sight.cross(h.centre_in_odom - camera_in_odom).abs() > cfg.rival_distance_m)
        .all(|h| best.p >= cfg.dominance * h.p)
}

/// The opening's centre on the baseline, door frame, metres.
fn door_centre(door: &DoorEntry) -> Point2 {
    Point2::new(0.5 * door.width(), 0.0)
}

/// The bearing rays (odometry frame) of the model edges the verification matches to the
/// top hypothesis.
fn edge_bearings(
    top: &ImageHypothesis,
    prediction: &Prediction,
    preselected: &[ImageSegment],
    odom_from_optical: &Isometry3<f64>,
    k: &Intrinsics,
    cfg: &IndexingConfig,
) -> Vec<refine::EdgeBearing> {
    let tolerance = cfg.verify_tolerance_px + cfg.verify_tolerance_fraction * top.w_px;
    let v = indexing::verify(
        top,
        prediction,
        preselected,
        k.cy,
        tolerance,
        cfg.floor_tolerance_fraction,
    );
    let cam = odom_from_optical.translation.vector;
    let origin = Point2::new(cam.x, cam.y);
    v.matches
        .iter()
        .filter_map(|&(i, u)| {
            let edge = prediction.edges.get(i)?;
            let d =
                odom_from_optical.rotation * nalgebra::Vector3::new((u - k.cx) / k.fx, 0.0, 1.0);
            let direction = Point2::new(d.x, d.y).normalized()?;
            Some(refine::EdgeBearing {
                point_in_door: edge.model_point_in_door,
                origin,
                direction,
                tangent: (u - k.cx) / k.fx,
            })
        })
        .collect()
}

/// Whether a floor point at camera height images inside the frame.
fn in_image(odom_from_optical: &Isometry3<f64>, k: &Intrinsics, p: Point2) -> bool {
    let cam_z = odom_from_optical.translation.vector.z;
    let q = odom_from_optical.inverse() * Point3::new(p.x, p.y, cam_z);
    q.z > 0.1 && {
        let u = k.fx * q.x / q.z + k.cx;
        u >= 0.0 && u < k.width as f64
    }
}

/// Whether both edges of an opening centred at `centre_in_odom`, its half-width vector
/// `half_in_odom` along the door (metres), image inside the frame.
fn opening_in_image(
    odom_from_optical: &Isometry3<f64>,
    k: &Intrinsics,
    centre_in_odom: Point2,
    half_in_odom: Point2,
) -> bool {
    in_image(odom_from_optical, k, centre_in_odom + half_in_odom)
        && in_image(odom_from_optical, k, centre_in_odom - half_in_odom)
}

/// The image-side outcome of one frame.
struct Found {
    preselected: Vec<ImageSegment>,
    table_entries: usize,
    hypotheses: Vec<ImageHypothesis>,
}

/// §3.3–3.4 on one frame: preselection, table, assignments, fusion and rejection.
fn image_hypotheses(
    prediction: &Prediction,
    extracted: &[ImageSegment],
    cy: f64,
    cfg: &IndexingConfig,
) -> Found {
    let preselected = indexing::preselect(extracted, prediction, cy, cfg);
    let table = IndexTable::build(prediction, cy, cfg);
    let view = view_geometry(prediction);
    let mut hypotheses = Vec::new();
    for pair in indexing::extracted_pairs(&preselected, &prediction.verticals, cy, cfg) {
        table.hypotheses(&pair, view, cfg, &mut hypotheses);
    }
    let fused = indexing::fuse_image_hypotheses(&hypotheses, cfg);
    Found {
        hypotheses: verified(&fused, prediction, &preselected, cy, cfg),
        preselected,
        table_entries: table.len(),
    }
}

/// The fused hypotheses that the verification confirms: refitted on every matched edge,
/// at least [`IndexingConfig::min_verified_edges`] of them and within one edge of the
/// best-supported hypothesis; duplicates the refit made are fused again.
fn verified(
    fused: &[ImageHypothesis],
    prediction: &Prediction,
    preselected: &[ImageSegment],
    cy: f64,
    cfg: &IndexingConfig,
) -> Vec<ImageHypothesis> {
    let checked: Vec<indexing::Verified> = fused
        .iter()
        .take(cfg.max_verified)
        .map(|h| {
            let tolerance = cfg.verify_tolerance_px + cfg.verify_tolerance_fraction * h.w_px;
            indexing::verify(
                h,
                prediction,
                preselected,
                cy,
                tolerance,
                cfg.floor_tolerance_fraction,
            )
        })
        .collect();
    let best = checked.iter().map(|v| v.matched).max().unwrap_or(0);
    let kept: Vec<ImageHypothesis> = checked
        .iter()
        .filter(|v| v.matched >= cfg.min_verified_edges && v.matched + 1 >= best)
        .map(|v| v.hypothesis)
        .collect();
    indexing::fuse_image_hypotheses(
        &kept,
        &IndexingConfig {
            min_p_fin: 0.0,
            ..*cfg
        },
    )
}

/// Eq. 4's view geometry from the prediction: distance from the door plane and the angle
/// of the line of sight to the opening's centre against the plane.
fn view_geometry(prediction: &Prediction) -> ViewGeometry {
    let c = prediction.camera_in_door;
    let d_par_m = c.y.abs();
    ViewGeometry {
        d_par_m,
        phi_rad: d_par_m.atan2(c.x.abs().min(1e3)).max(1e-3),
    }
}

impl DoorEstimator for VdtEstimator {
    fn name(&self) -> &'static str {
        "vdt"
    }

    fn estimate(&mut self, input: &EstimatorInput<'_>) -> Result<DoorEstimate, NotFound> {
        self.initialise(input).base_from_odom = input.odom_from_base.inverse();
        match (input.camera, self.frozen, self.near.is_some()) {
            (Some(frame), false, true) => self.process_near(frame, input.odom_from_base),
            (Some(frame), false, false) => self.process(frame, input.odom_from_base, input.door),
            _ => {}
        }
        let odom_from_door = self.initialise(input).odom_from_door;
        // The door as the estimate places it: its database entry moved rigidly.
        let map_from_door = input.door.map_from_door();
        let door_from_base = odom_from_door.inverse() * input.odom_from_base;
        let angle = std::f64::consts::FRAC_PI_2;
        let base_from_map = (map_from_door * door_from_base).inverse();
        Ok(DoorEstimate {
            stamp_s: input.stamp_s,
            door_from_base,
            opening_angle_rad: angle,
            keypoints_in_base: input
                .door
                .keypoints_in_map(angle)
                .transformed(&base_from_map),
        })
    }

    fn draw(&self, canvas: &mut dyn Canvas) {
        let Some(local) = self.state.as_ref() else {
            return;
        };
        let to_base = |p: Point2| local.base_from_odom.transform_point(p);
        let points: Vec<Point2> = self
            .tracked()
            .iter()
            .map(|h| to_base(h.centre_in_odom))
            .collect();
        let labels = self
            .tracked()
            .iter()
            .map(|h| format!("P={:.1}", h.p))
            .collect();
        canvas.draw(
            DrawFrame::Base,
            "perception/vdt/hypotheses",
            Shape::Points {
                points,
                colour: Rgba::ORANGE,
                radius_m: 0.03,
                labels,
            },
        );
        let base_from_door = local.base_from_odom * local.odom_from_door;
        let ends = [local.model.opening_minus_y, local.model.opening_plus_y].map(|[a, b]| {
            vec![
                base_from_door.transform_point(a),
                base_from_door.transform_point(b),
            ]
        });
        canvas.draw(
            DrawFrame::Base,
            "perception/vdt/estimate",
            Shape::Lines {
                strips: ends.to_vec(),
                colour: Rgba::GREEN,
            },
        );
        draw_image(canvas, &self.report);
    }
}

/// Extracted (grey), preselected (cyan) and predicted (magenta) segments over the image.
fn draw_image(canvas: &mut dyn Canvas, r: &FrameReport) {
    let strips = |s: &[ImageSegment]| -> Vec<Vec<Point2>> {
        s.iter()
            .map(|s| {
                vec![
                    Point2::new(s.top[0], s.top[1]),
                    Point2::new(s.bottom[0], s.bottom[1]),
                ]
            })
            .collect()
    };
    for (name, segments, colour) in [
        ("perception/vdt/extracted", &r.extracted, Rgba::GREY),
        ("perception/vdt/preselected", &r.preselected, Rgba::CYAN),
        ("perception/vdt/predicted", &r.predicted, Rgba::MAGENTA),
    ] {
        canvas.draw(
            DrawFrame::Image,
            name,
            Shape::Lines {
                strips: strips(segments),
                colour,
            },
        );
    }
}

#[cfg(test)]
mod tests;
