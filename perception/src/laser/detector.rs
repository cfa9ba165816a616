//! The heuristic door-keypoint detector of seed 000 §5.1.
//!
//! All reasoning happens in the *prior's canonical door frame* (see `doorsim_msgs::door`):
//! origin at the database hinge, +x along the database hinge→lock baseline, +y into the
//! swing side. Results are returned in the laser frame.

use super::line::{Line2, Run, RunningStats, longest_run_in_scan};
use super::profile;
use doorsim_msgs::{DoorEntry, DoorKeypoints, DoorState, LaserScan, Point2, Pose2, ViewSide};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Leaf angles this far below the baseline still count as closed (noise), radians.
const NEGATIVE_ANGLE_SLACK_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// Door lines tried per scan before the detector gives up.
const LINE_ATTEMPTS: usize = 4;
/// Returns seen through a located door's frame that refute it.
const SEE_THROUGH_RAYS: usize = 2;
/// How far beyond the baseline a return must end to have passed through it, metres (more
/// than a frame's depth and a leaf's thickness together).
const SEE_THROUGH_DEPTH_M: f64 = 0.15;
/// Margin kept from each end of a jamb, for rays grazing its corners and for the located
/// hinge's own error, metres.
const SEE_THROUGH_EDGE_M: f64 = 0.015;

/// Parameters of the heuristic detector. Defaults are seed 000's values where it states
/// them (§5.1.1 crop, §5.1.2 μ ± 3σ) and tuned choices elsewhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LaserDoorParams {
    /// Crop margin beyond the hinge and beyond the lock along the baseline, metres
    /// (§5.1.1: "the door's width plus 0.3 m", so 0.15 m each side).
    pub crop_margin_along_m: f64,
    /// Crop depth against the opening direction, metres (§5.1.1: −0.35 m).
    pub crop_behind_m: f64,
    /// Crop depth in the opening direction, in door widths (§5.1.1: 1.1).
    pub crop_ahead_widths: f64,
    /// The baseline (wall line) also uses returns up to this far beyond the hinge and the
    /// lock along the baseline, within `crop_behind_m` of it, metres. Equal to
    /// `crop_margin_along_m` it adds nothing (seed 000's crop); wider, it steadies the
    /// opening angle seen from further away.
    pub baseline_margin_m: f64,
    /// Fewest cropped points worth a detection.
    pub min_points: usize,
    /// RANSAC stops once an all-inlier sample has been drawn with this probability,
    /// given the best hypothesis's inlier share.
    pub ransac_confidence: f64,
    /// Most RANSAC hypotheses for the door-panel line.
    pub ransac_iterations: u32,
    /// Most RANSAC hypotheses for the wall/frame baseline.
    pub baseline_iterations: u32,
    /// Inlier distance for hypotheses, metres; refits narrow it to 3 σ of the residuals.
    pub line_tolerance_m: f64,
    /// Smallest inlier distance after refits, metres.
    pub min_line_tolerance_m: f64,
    /// Largest gap between consecutive inliers of one line, metres.
    pub max_run_gap_m: f64,
    /// Shortest accepted door line, as a fraction of the leaf width.
    pub min_leaf_fraction: f64,
    /// Largest distance of the door line from the prior hinge, metres: the localisation
    /// error the detector tolerates (seed 000 §2 assumes ±10 cm, ±10°).
    pub max_prior_offset_m: f64,
    /// Largest angle of the baseline line from the prior baseline, radians.
    pub max_baseline_deviation_rad: f64,
    /// The outlier test's width in standard deviations (§5.1.2: 3).
    pub outlier_sigmas: f64,
    /// Accept an outlier as a leaf edge only when it is gross (beyond 2kσ) or followed by
    /// another; `false` is §5.1.2's plain first-outlier rule.
    pub confirm_outliers: bool,
    /// Floor on the outlier test's standard deviation, metres.
    pub min_sigma_m: f64,
    /// Skipped beams after which a leaf edge counts as an end of returns.
    pub max_beam_gap: usize,
    /// Place a closed leaf along its line by the frame's whole depth profile (a matched
    /// filter, [`super::profile`]) instead of §5.1.2's first outliers, wherever that
    /// profile has relief on the side seen; `false` is §5.1.2's rule.
    pub closed_profile_fit: bool,
    /// Below this angle to the baseline the leaf counts as closed: both leaf edges are
    /// used and the opening angle is reported as measured, radians.
    pub closed_max_rad: f64,
    /// Below this angle the leaf is ajar: seen from outside, the lock-side stop still
    /// hides the leaf end, so only the hinge side locates it, radians.
    pub ajar_max_rad: f64,
}

impl Default for LaserDoorParams {
    fn default() -> Self {
        Self {
            crop_margin_along_m: 0.15,
            crop_behind_m: 0.35,
            crop_ahead_widths: 1.1,
            baseline_margin_m: 0.15,
            min_points: 8,
            ransac_confidence: 0.999,
            ransac_iterations: 96,
            baseline_iterations: 48,
            line_tolerance_m: 0.015,
            min_line_tolerance_m: 0.004,
            max_run_gap_m: 0.10,
            min_leaf_fraction: 0.3,
            max_prior_offset_m: 0.30,
            max_baseline_deviation_rad: 20f64.to_radians(),
            outlier_sigmas: 3.0,
            confirm_outliers: true,
            min_sigma_m: 0.0015,
            max_beam_gap: 3,
            closed_profile_fit: false,
            closed_max_rad: 2f64.to_radians(),
            ajar_max_rad: 15f64.to_radians(),
        }
    }
}

/// Where the detected hinge→lock baseline direction came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BaselineSource {
    /// A line fitted to the wall and frame beside the leaf.
    WallLine,
    /// The door line itself (a closed leaf flush with its wall).
    DoorLine,
    /// The database prior (nothing else was visible).
    Prior,
    /// A learned detector's hinge and lock (seed 000 §5.2, §5.3).
    Learned,
}

/// A door found in one scan, in the laser frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserDoorDetection {
    /// Hinge, lock and leaf-corner keypoints in the laser frame, metres.
    pub keypoints_in_laser: DoorKeypoints,
    /// Opening angle of the leaf against the detected baseline, radians, ≥ 0 towards the inside.
    pub opening_angle_rad: f64,
    /// State classified from the opening angle.
    pub state: DoorState,
    /// From which side the laser sees the door.
    pub side: ViewSide,
    /// 0 to 1: the share of expected leaf-edge cues found, times how much of the leaf the
    /// door line covers.
    pub confidence: f64,
    /// The fitted door-panel line's end points in the laser frame, metres.
    pub door_line_in_laser: [Point2; 2],
    /// Where the baseline direction came from.
    pub baseline: BaselineSource,
    /// Points inside the crop polygon.
    pub cropped_points: usize,
}

/// Why no door was found in a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum LaserNotFound {
    /// Too few returns inside the crop polygon.
    #[error("only {points} scan points inside the door's crop polygon")]
    TooFewPoints {
        /// Points found in the crop.
        points: usize,
    },
    /// No line long enough and near enough to the prior hinge to be the leaf.
    #[error("no door-panel line near the expected hinge")]
    NoDoorLine,
    /// A line was found but neither end of the leaf could be located on it.
    #[error("door line found but no leaf edge on it")]
    NoLeafEdge,
    /// The door found lies further from the database prior than the localisation error
    /// the detector allows.
    #[error("door found too far from the database prior")]
    FarFromPrior,
    /// The only doors found would need returns seen through a solid jamb (or a closed
    /// leaf): a wall beside the opening posing as a door.
    #[error("the door found would have the scan see through its frame")]
    SeenThroughFrame,
    /// A learned detector's network could not be evaluated.
    #[error("the learned detector's network failed to run")]
    ModelFailed,
}

/// The crop polygon of §5.1.1 in the prior's canonical door frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropRegion {
    /// Range of canonical x, metres.
    pub along_m: [f64; 2],
    /// Range of canonical y, metres.
    pub across_m: [f64; 2],
}

impl CropRegion {
    /// The crop for a door of hinge→lock `width_m`.
    pub fn new(params: &LaserDoorParams, width_m: f64) -> Self {
        Self {
            along_m: [
                -params.crop_margin_along_m,
                width_m + params.crop_margin_along_m,
            ],
            across_m: [-params.crop_behind_m, params.crop_ahead_widths * width_m],
        }
    }

    /// Whether a canonical point lies inside.
    pub fn contains(&self, p: Point2) -> bool {
        (self.along_m[0]..=self.along_m[1]).contains(&p.x)
            && (self.across_m[0]..=self.across_m[1]).contains(&p.y)
    }

    /// Distance of an inside point to the nearest edge, metres.
    pub fn depth_inside(&self, p: Point2) -> f64 {
        (p.x - self.along_m[0])
            .min(self.along_m[1] - p.x)
            .min(p.y - self.across_m[0])
            .min(self.across_m[1] - p.y)
    }
}

/// A located door in the prior's canonical frame.
#[derive(Debug, Clone, Copy)]
struct Located {
    hinge: Point2,
    lock: Point2,
    corner: Point2,
    opening: f64,
    confidence: f64,
    ends: [Point2; 2],
    baseline: BaselineSource,
}

/// One end of the leaf located on the door line.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Edge {
    /// Coordinate along the door line, metres.
    s_m: f64,
}

/// Returns within this distance of the door line take part in the profile fit, metres:
/// more than a frame's relief.
const PROFILE_BAND_M: f64 = 0.1;

/// The heuristic detector, with scratch buffers reused across scans.
#[derive(Debug, Clone, Default)]
pub struct HeuristicDoorDetector {
    params: LaserDoorParams,
    /// Cropped points in the canonical frame, scan order.
    points: Vec<Point2>,
    /// Beam index of each cropped point.
    beams: Vec<usize>,
    /// Measured range of each cropped point, metres.
    ranges: Vec<f64>,
    /// Returns beside the crop along the wall, for the baseline only.
    wall_points: Vec<Point2>,
    /// Scratch: the baseline's candidate points.
    baseline_points: Vec<Point2>,
    /// Beam unit vectors in the laser frame for the scan layout in `layout`.
    directions: Vec<Point2>,
    /// (angle_min, angle_increment, beams) the directions were computed for.
    layout: (f64, f64, usize),
    /// Scratch: residuals.
    residuals: Vec<f64>,
    /// Every valid return in the canonical frame, scan order, for the see-through test.
    all_points: Vec<Point2>,
    /// The door line the last [`Self::locate`] fitted, to drop when it gives no door.
    last_line: Option<(Line2, Run, f64)>,
}

impl HeuristicDoorDetector {
    /// A detector with `params`.
    pub fn new(params: LaserDoorParams) -> Self {
        Self {
            params,
            ..Self::default()
        }
    }

    /// Its parameters.
    pub fn params(&self) -> &LaserDoorParams {
        &self.params
    }

    /// Finds `door` in `scan`, given the believed `map_from_laser` and the door-database
    /// entry (seed 000 §2). `rng` drives RANSAC, so a fixed seed gives a fixed result.
    pub fn detect<R: Rng + ?Sized>(
        &mut self,
        scan: &LaserScan,
        door: &DoorEntry,
        map_from_laser: Pose2,
        rng: &mut R,
    ) -> Result<LaserDoorDetection, LaserNotFound> {
        let width = door.width();
        let crop = CropRegion::new(&self.params, width);
        self.points.clear();
        self.beams.clear();
        self.ranges.clear();
        self.wall_points.clear();
        self.all_points.clear();
        self.cache_directions(scan);
        // laser → canonical door frame is affine (a reflection for DIN-left doors).
        let to_door = |p: Point2| door.from_map(map_from_laser.transform_point(p));
        let origin = to_door(Point2::ZERO);
        let (ex, ey) = (
            to_door(Point2::new(1.0, 0.0)) - origin,
            to_door(Point2::new(0.0, 1.0)) - origin,
        );
        for (beam, (&range, direction)) in scan.ranges.iter().zip(&self.directions).enumerate() {
            if !scan.is_valid(range) {
                continue;
            }
            let r = f64::from(range);
            let p = origin + ex.scale(r * direction.x) + ey.scale(r * direction.y);
            self.all_points.push(p);
            if crop.contains(p) {
                self.points.push(p);
                self.beams.push(beam);
                self.ranges.push(r);
            } else if p.y.abs() <= self.params.crop_behind_m
                && (-self.params.baseline_margin_m..=width + self.params.baseline_margin_m)
                    .contains(&p.x)
            {
                self.wall_points.push(p);
            }
        }
        let cropped_points = self.points.len();
        if cropped_points < self.params.min_points {
            return Err(LaserNotFound::TooFewPoints {
                points: cropped_points,
            });
        }
        let laser_in_door = door.from_map(map_from_laser.translation());
        let side = if laser_in_door.y >= 0.0 {
            ViewSide::Inside
        } else {
            ViewSide::Outside
        };

        let located = self.locate_among_lines(door, laser_in_door, side, &crop, rng)?;
        let laser_from_map = map_from_laser.inverse();
        let to_laser = |p: Point2| laser_from_map.transform_point(door.to_map(p));
        Ok(LaserDoorDetection {
            keypoints_in_laser: DoorKeypoints {
                hinge: to_laser(located.hinge),
                lock: to_laser(located.lock),
                corner: to_laser(located.corner),
            },
            opening_angle_rad: located.opening,
            state: DoorState::from_angle(located.opening, false),
            side,
            confidence: located.confidence,
            door_line_in_laser: located.ends.map(to_laser),
            baseline: located.baseline,
            cropped_points,
        })
    }

    /// [`Self::locate`] on the best line, and while that gives no plausible door, again with
    /// its inliers dropped (up to [`LINE_ATTEMPTS`] lines). A wall beside the opening can
    /// outscore a leaf seen at grazing incidence: its end then poses as a leaf edge, or it
    /// poses as a closed leaf whose jamb the scan sees through. The first failure is the
    /// one reported.
    fn locate_among_lines<R: Rng + ?Sized>(
        &mut self,
        door: &DoorEntry,
        laser_in_door: Point2,
        side: ViewSide,
        crop: &CropRegion,
        rng: &mut R,
    ) -> Result<Located, LaserNotFound> {
        let mut first_failure = None;
        for _ in 0..LINE_ATTEMPTS {
            self.last_line = None;
            let located = self
                .locate(door, laser_in_door, side, crop, rng)
                .and_then(|l| self.plausible(door, laser_in_door, l));
            match located {
                Ok(l) => return Ok(l),
                Err(e) => {
                    first_failure.get_or_insert(e);
                }
            }
            let Some((line, run, tolerance)) = self.last_line.take() else {
                break;
            };
            self.drop_inliers(&line, &run, tolerance);
            if self.points.len() < self.params.min_points {
                break;
            }
        }
        Err(first_failure.unwrap_or(LaserNotFound::NoDoorLine))
    }

    /// Refuses a door too far from the prior, or one the scan sees through.
    fn plausible(
        &self,
        door: &DoorEntry,
        laser_in_door: Point2,
        located: Located,
    ) -> Result<Located, LaserNotFound> {
        if located.hinge.norm() > self.params.max_prior_offset_m {
            return Err(LaserNotFound::FarFromPrior);
        }
        if self.rays_through_frame(door, laser_in_door, &located) >= SEE_THROUGH_RAYS {
            return Err(LaserNotFound::SeenThroughFrame);
        }
        Ok(located)
    }

    /// Returns whose rays cross the located door's baseline where something solid must
    /// stand — the jambs beside the opening, and the leaf's middle when it is closed — and end well
    /// beyond it. A door cannot be seen through; a gap in a wall can.
    fn rays_through_frame(&self, door: &DoorEntry, laser: Point2, located: &Located) -> usize {
        let g = &door.geometry;
        let Some(along) = (located.lock - located.hinge).normalized() else {
            return 0;
        };
        let mut normal = along.perp();
        if (laser - located.hinge).dot(normal) > 0.0 {
            normal = normal.scale(-1.0);
        }
        let (w, m) = (door.width(), SEE_THROUGH_EDGE_M);
        let mut solid = vec![[-g.jamb_width + m, -m], [w + m, w + g.jamb_width - m]];
        if located.opening < self.params.closed_max_rad {
            solid.push([g.leaf_reach().min(w) * 0.1, w * 0.9]);
        }
        let laser_depth = (laser - located.hinge).dot(normal);
        self.all_points
            .iter()
            .filter(|&&q| {
                let depth = (q - located.hinge).dot(normal);
                if depth < SEE_THROUGH_DEPTH_M {
                    return false;
                }
                // Where the ray laser → q crosses the baseline (depth 0).
                let t = laser_depth / (laser_depth - depth);
                let u = (laser + (q - laser).scale(t) - located.hinge).dot(along);
                solid.iter().any(|[lo, hi]| (*lo..=*hi).contains(&u))
            })
            .count()
    }

    /// Door line, baseline, leaf edges and keypoints in the canonical frame (§5.1.2).
    fn locate<R: Rng + ?Sized>(
        &mut self,
        door: &DoorEntry,
        laser_in_door: Point2,
        side: ViewSide,
        crop: &CropRegion,
        rng: &mut R,
    ) -> Result<Located, LaserNotFound> {
        let (line, run, tolerance) = self.door_line(door, rng)?;
        self.last_line = Some((line, run, tolerance));
        let (baseline_dir, baseline) = self.baseline(&line, &run, tolerance, rng);
        let angle = doorsim_msgs::normalize_angle(
            baseline_dir
                .cross(line.direction)
                .atan2(baseline_dir.dot(line.direction)),
        );
        // A leaf cannot swing against its stops: a line leaning that way is not the leaf.
        if angle < -NEGATIVE_ANGLE_SLACK_RAD {
            return Err(LaserNotFound::NoDoorLine);
        }
        let opening = angle.max(0.0);

        let g = &door.geometry;
        let reach = g.leaf_reach();
        // Which face of the leaf the laser sees: the inside face lies on the hinge line,
        // the outside face `leaf_thickness` behind it.
        let face_shift = if line.offset(laser_in_door) >= 0.0 {
            0.0
        } else {
            g.leaf_thickness
        };
        let stop_offset = g.hinge_offset + 0.5 * (g.width_inside - g.width_outside);
        // Seen from outside, a leaf edge is where a stop's inner face (perpendicular to the
        // baseline at canonical x = u) cuts the leaf's outside face, which the opening
        // turns and `leaf_thickness` offsets: at s = (u − t·sin θ) / cos θ along it.
        let (sin, cos) = opening.sin_cos();
        let at_stop = |u: f64| (u - g.leaf_thickness * sin) / cos.max(0.1);
        let (hinge_known, lock_known, frame_depth) = match side {
            ViewSide::Inside => (g.hinge_offset, reach, g.depth_inside),
            ViewSide::Outside => (
                at_stop(stop_offset),
                at_stop(stop_offset + g.width_outside),
                g.depth_outside,
            ),
        };
        let closed = opening < self.params.closed_max_rad;
        let ajar = opening < self.params.ajar_max_rad;
        // Which leaf edges locate the hinge, and at which distance from it they lie.
        let (use_hinge_side, lock_side_known) = match side {
            ViewSide::Inside => (closed, Some(reach)),
            ViewSide::Outside if closed => (true, Some(lock_known)),
            ViewSide::Outside if ajar => (true, None),
            ViewSide::Outside => (false, Some(reach)),
        };
        // Only a closed leaf has the frame's faces right beside its edges.
        let face_offset = if closed {
            line.offset(laser_in_door).signum() * frame_depth
        } else {
            0.0
        };
        let ends = [run.first, run.last].map(|k| line.at(line.along(self.points[k])));
        let located = |hinge: Point2, corner: Point2, confidence: f64| Located {
            hinge,
            lock: hinge + baseline_dir.scale(door.width()),
            corner,
            opening,
            confidence,
            ends,
            baseline,
        };
        let profiled = (closed && self.params.closed_profile_fit)
            .then(|| self.closed_by_profile(door, &line, laser_in_door, side))
            .flatten();
        if let Some(hinge) = profiled {
            return hinge.map(|hinge| {
                let corner = hinge + line.direction.scale(reach * line.direction.x.signum());
                located(hinge, corner, 1.0)
            });
        }
        let edges = self.leaf_edges(&line, &run, tolerance, crop, face_offset);
        let mut estimates = Vec::with_capacity(2);
        let mut expected = 0;
        if use_hinge_side {
            expected += 1;
            if let Some(edge) = edges.0 {
                estimates.push(edge.s_m - hinge_known);
            }
        }
        if let Some(known) = lock_side_known {
            expected += 1;
            if let Some(edge) = edges.1 {
                estimates.push(edge.s_m - known);
            }
        }
        if estimates.is_empty() {
            return Err(LaserNotFound::NoLeafEdge);
        }
        let hinge_s = estimates.iter().sum::<f64>() / estimates.len() as f64;
        let inside_face = |s: f64| line.at(s) + line.direction.perp().scale(face_shift);
        let hinge = inside_face(hinge_s);
        let coverage = (run.length_m / (0.5 * g.width_inside)).min(1.0);
        let confidence = coverage * estimates.len() as f64 / f64::from(expected);
        Ok(located(hinge, inside_face(hinge_s + reach), confidence))
    }

    /// The closed leaf's hinge placed by the frame's depth profile: `None` where the profile
    /// seen from `side` is flat (then §5.1.2's walk decides), else the hinge, or
    /// [`LaserNotFound::NoLeafEdge`] when the returns do not show the profile clearly.
    fn closed_by_profile(
        &mut self,
        door: &DoorEntry,
        line: &Line2,
        laser_in_door: Point2,
        side: ViewSide,
    ) -> Option<Result<Point2, LaserNotFound>> {
        let pieces = profile::profile(&door.geometry, &door.frame_rects(), side);
        if !profile::has_relief(&pieces) {
            return None;
        }
        let near: Vec<Point2> = self
            .points
            .iter()
            .copied()
            .filter(|&p| line.offset(p).abs() <= PROFILE_BAND_M)
            .collect();
        let noise = self.range_noise();
        let fit = profile::fit_closed_profile(
            &near,
            line,
            laser_in_door,
            &pieces,
            noise,
            &profile::ProfileSettings::default(),
        );
        Some(fit.map(|f| f.hinge).ok_or(LaserNotFound::NoLeafEdge))
    }

    /// Removes the inliers of `line` within `run` from the cropped points.
    fn drop_inliers(&mut self, line: &Line2, run: &Run, tolerance: f64) {
        let mut keep = 0;
        for k in 0..self.points.len() {
            let inlier = (run.first..=run.last).contains(&k)
                && line.offset(self.points[k]).abs() <= tolerance;
            if !inlier {
                self.points[keep] = self.points[k];
                self.beams[keep] = self.beams[k];
                self.ranges[keep] = self.ranges[k];
                keep += 1;
            }
        }
        self.points.truncate(keep);
        self.beams.truncate(keep);
        self.ranges.truncate(keep);
    }

    /// §5.1.2: RANSAC for the longest line of points that passes near the prior hinge
    /// ("longest" as the best-supported contiguous run, scored MSAC-style: by extent or by
    /// count, a line slanted across the leaf and a wall face a few centimetres behind it
    /// would win),
    /// refitted by total least squares with a tolerance from the residuals. The returned
    /// line is anchored at the foot of the prior hinge and points from it along the leaf.
    fn door_line<R: Rng + ?Sized>(
        &mut self,
        door: &DoorEntry,
        rng: &mut R,
    ) -> Result<(Line2, Run, f64), LaserNotFound> {
        let noise = self.range_noise();
        let p = &self.params;
        let points = &self.points;
        let n = points.len();
        // Hypotheses are scored at 3σ of the measured range noise: a tolerance much wider
        // than the noise lets a line slanted across the leaf and a wall face a few
        // centimetres behind it outscore the leaf.
        let hypothesis_tolerance = (3.0 * noise).clamp(p.min_line_tolerance_m, p.line_tolerance_m);
        let mut best: Option<(Line2, Run, f64)> = None;
        let mut needed = p.ransac_iterations;
        let mut iteration = 0;
        while iteration < needed {
            iteration += 1;
            let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
            if i.abs_diff(j) < 2 {
                continue;
            }
            let Some(line) = Line2::through(points[i], points[j]) else {
                continue;
            };
            if line.offset(Point2::ZERO).abs() > p.max_prior_offset_m {
                continue;
            }
            let Some(run) = longest_run_in_scan(
                points,
                Some(&self.beams),
                &line,
                hypothesis_tolerance,
                p.max_run_gap_m,
            ) else {
                continue;
            };
            let score = msac_score(&points[run.first..=run.last], &line, hypothesis_tolerance);
            if best.is_none_or(|(_, _, b)| score > b) {
                needed = needed.min(iterations_for(p.ransac_confidence, run.count, n));
                best = Some((line, run, score));
            }
        }
        let (mut line, mut run, _) = best.ok_or(LaserNotFound::NoDoorLine)?;
        let mut tolerance = hypothesis_tolerance;
        for _ in 0..2 {
            let inliers = (run.first..=run.last)
                .map(|k| points[k])
                .filter(|&q| line.offset(q).abs() <= tolerance);
            line = Line2::fit(inliers).ok_or(LaserNotFound::NoDoorLine)?;
            self.residuals.clear();
            self.residuals.extend(
                (run.first..=run.last)
                    .map(|k| line.offset(points[k]).abs())
                    .filter(|r| *r <= tolerance),
            );
            let sigma = 1.4826 * median(&mut self.residuals);
            tolerance = (3.0 * sigma).clamp(p.min_line_tolerance_m, p.line_tolerance_m);
            run = longest_run_in_scan(points, Some(&self.beams), &line, tolerance, p.max_run_gap_m)
                .ok_or(LaserNotFound::NoDoorLine)?;
        }
        if run.length_m < p.min_leaf_fraction * door.geometry.width_inside
            || line.offset(Point2::ZERO).abs() > p.max_prior_offset_m
        {
            return Err(LaserNotFound::NoDoorLine);
        }
        let middle = (points[run.first] + points[run.last]).scale(0.5);
        let line = if line.along(middle) < line.along(Point2::ZERO) {
            line.reversed()
        } else {
            line
        };
        Ok((line.anchored_at_foot_of(Point2::ZERO), run, tolerance))
    }

    fn cache_directions(&mut self, scan: &LaserScan) {
        let layout = (scan.angle_min, scan.angle_increment, scan.ranges.len());
        if self.layout != layout || self.directions.len() != scan.ranges.len() {
            self.directions.clear();
            self.directions
                .extend((0..scan.ranges.len()).map(|i| Point2::from_angle(scan.angle(i))));
            self.layout = layout;
        }
    }

    /// Range noise σ of the cropped returns, metres, from the second differences of
    /// consecutive ranges (σ(r₋ − 2r + r₊) = √6 σ on smooth surfaces; edges are outliers
    /// of the median).
    fn range_noise(&mut self) -> f64 {
        self.residuals.clear();
        for k in 1..self.ranges.len().saturating_sub(1) {
            if self.beams[k + 1] - self.beams[k - 1] == 2 {
                let d2 = self.ranges[k - 1] - 2.0 * self.ranges[k] + self.ranges[k + 1];
                self.residuals.push(d2.abs());
            }
        }
        1.4826 * median(&mut self.residuals) / 6f64.sqrt()
    }

    /// The hinge→lock baseline direction in the canonical frame: RANSAC for the wall and
    /// frame line among the points off the door line, near the prior's direction.
    fn baseline<R: Rng + ?Sized>(
        &mut self,
        door_line: &Line2,
        run: &Run,
        tolerance: f64,
        rng: &mut R,
    ) -> (Point2, BaselineSource) {
        let p = &self.params;
        let points = &self.points;
        self.baseline_points.clear();
        self.baseline_points.extend(
            (0..points.len())
                .filter(|&k| {
                    k < run.first || k > run.last || door_line.offset(points[k]).abs() > tolerance
                })
                .map(|k| points[k]),
        );
        self.baseline_points.extend_from_slice(&self.wall_points);
        let candidates = &self.baseline_points;
        let max_sin = p.max_baseline_deviation_rad.sin();
        let mut best: Option<(Line2, usize, f64)> = None;
        let support = |line: &Line2| {
            let (mut count, mut score) = (0, 0.0);
            for &q in candidates {
                let r = line.offset(q) / tolerance;
                if r.abs() <= 1.0 {
                    count += 1;
                    score += 1.0 - r * r;
                }
            }
            (count, score)
        };
        if candidates.len() >= 4 {
            let mut needed = p.baseline_iterations;
            let mut iteration = 0;
            while iteration < needed {
                iteration += 1;
                let a = rng.random_range(0..candidates.len());
                let b = rng.random_range(0..candidates.len());
                if a.abs_diff(b) < 2 {
                    continue;
                }
                let Some(line) = Line2::through(candidates[a], candidates[b]) else {
                    continue;
                };
                if line.direction.y.abs() > max_sin {
                    continue;
                }
                let (count, score) = support(&line);
                if best.is_none_or(|(_, _, s)| score > s) {
                    needed =
                        needed.min(iterations_for(p.ransac_confidence, count, candidates.len()));
                    best = Some((line, count, score));
                }
            }
        }
        // Local optimisation: refit on the inliers twice, so a hypothesis through one wall
        // point and one frame-edge point settles on the wall.
        let mut refined = best
            .filter(|(_, count, _)| *count >= 4)
            .map(|(line, _, _)| line);
        for _ in 0..2 {
            refined = refined.and_then(|line| {
                Line2::fit(
                    candidates
                        .iter()
                        .copied()
                        .filter(|&q| line.offset(q).abs() <= tolerance),
                )
            });
        }
        let forward = |d: Point2| if d.x < 0.0 { -d } else { d };
        match refined {
            Some(line) if line.direction.y.abs() <= max_sin => {
                (forward(line.direction), BaselineSource::WallLine)
            }
            _ if door_line.direction.y.abs() <= max_sin => {
                (forward(door_line.direction), BaselineSource::DoorLine)
            }
            _ => (Point2::new(1.0, 0.0), BaselineSource::Prior),
        }
    }

    /// §5.1.2's outlier search: the perpendicular distances of the points in the central
    /// part of the door line seed a Gaussian; walking outwards in scan order, inliers join
    /// it and the first point beyond μ ± kσ marks a leaf edge. Returns the hinge-side and
    /// the lock-side edge. `face_offset_m` is where a frame face standing proud of the leaf
    /// lies (signed, canonical metres); points on the frame's edge face between the two
    /// refine the edge (the orthogonal frame line of §5.1.2).
    fn leaf_edges(
        &self,
        line: &Line2,
        run: &Run,
        tolerance: f64,
        crop: &CropRegion,
        face_offset_m: f64,
    ) -> (Option<Edge>, Option<Edge>) {
        let points = &self.points;
        let s = |k: usize| line.along(points[k]);
        let (s_a, s_b) = (s(run.first), s(run.last));
        let middle = 0.5 * (s_a + s_b);
        let half = 0.15 * (s_b - s_a).abs();
        // The seed: inliers within the middle 30 % of the run, or at least the three nearest
        // its middle (a leaf seen at grazing incidence has few returns).
        let mut seed: Vec<(f64, usize)> = (run.first..=run.last)
            .filter(|&k| line.offset(points[k]).abs() <= 3.0 * tolerance)
            .map(|k| ((line.along(points[k]) - middle).abs(), k))
            .collect();
        seed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let within = seed.iter().filter(|(d, _)| *d <= half).count().max(3);
        if seed.len() < 3 {
            return (None, None);
        }
        seed.truncate(within);
        let mut stats = RunningStats::default();
        let (mut lo, mut hi) = (usize::MAX, 0);
        for &(_, k) in &seed {
            stats.push(line.offset(points[k]));
            lo = lo.min(k);
            hi = hi.max(k);
        }
        // Scan order runs along +s when the run's last point lies further along.
        let ascending = s_b >= s_a;
        let up = hi + 1..points.len();
        let down = (0..lo).rev();
        let (towards_lock, towards_hinge): (Vec<usize>, Vec<usize>) = if ascending {
            (up.collect(), down.collect())
        } else {
            (down.collect(), up.collect())
        };
        let lock_start = if ascending { hi } else { lo };
        let hinge_start = if ascending { lo } else { hi };
        let lock = self.walk(
            line,
            stats,
            lock_start,
            &towards_lock,
            crop,
            face_offset_m,
            1.0,
        );
        let hinge = self.walk(
            line,
            stats,
            hinge_start,
            &towards_hinge,
            crop,
            face_offset_m,
            -1.0,
        );
        (hinge, lock)
    }

    /// Walks `order` from point `start`; `sign` is +1 when s grows along the walk.
    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        line: &Line2,
        mut stats: RunningStats,
        start: usize,
        order: &[usize],
        crop: &CropRegion,
        face_offset_m: f64,
        sign: f64,
    ) -> Option<Edge> {
        let p = &self.params;
        let points = &self.points;
        let s = |k: usize| line.along(points[k]);
        let mut last = start;
        let mut spacing = 0.0_f64;
        // The first lone outlier, used when no confirmed edge follows (§5.1.2's rule).
        let mut first_lone: Option<Edge> = None;
        for (position, &k) in order.iter().enumerate() {
            if self.beams[k].abs_diff(self.beams[last]) > p.max_beam_gap + 1 {
                // Returns stop: the leaf ends between its last point and the missing beams.
                return Some(Edge {
                    s_m: s(last) + sign * 0.5 * spacing,
                });
            }
            let offset = line.offset(points[k]);
            let sigma = stats.std_dev().max(p.min_sigma_m);
            let threshold = p.outlier_sigmas * sigma;
            let deviation = (offset - stats.mean()).abs();
            if deviation <= threshold {
                stats.push(offset);
                spacing = (s(k) - s(last)).abs();
                last = k;
                continue;
            }
            let step = (sign * (s(k) - s(last))).clamp(0.0, spacing.max(1e-3));
            let mut edge = Edge {
                s_m: s(last) + sign * 0.5 * step,
            };
            // Points on the frame's edge face (between the leaf and the proud frame face,
            // at about one s) give that face's position along the line.
            if face_offset_m.abs() > 2.0 * sigma {
                let face: Vec<f64> = order[position..]
                    .iter()
                    .take_while(|&&q| {
                        let o = line.offset(points[q]) * face_offset_m.signum();
                        o > 0.5 * threshold && o < face_offset_m.abs() - threshold
                    })
                    .map(|&q| s(q))
                    .filter(|sq| (sq - s(k)).abs() < 0.01)
                    .collect();
                if !face.is_empty() {
                    edge.s_m = face.iter().sum::<f64>() / face.len() as f64;
                }
            }
            if p.confirm_outliers {
                // One point just past μ ± kσ with an inlier after it is likely noise (3σ
                // alone fires on 1 in 370 points); a leaf edge is a gross jump or two
                // outliers in a row.
                let next_is_outlier = order
                    .get(position + 1)
                    .is_none_or(|&q| (line.offset(points[q]) - stats.mean()).abs() > threshold);
                if deviation <= 2.0 * threshold && !next_is_outlier {
                    first_lone.get_or_insert(edge);
                    continue;
                }
            }
            return Some(edge);
        }
        // No confirmed edge and no end of returns: the line runs out of the crop (take the
        // first lone outlier if there was one), or the leaf ends right at the last return.
        if crop.depth_inside(points[last]) < 0.03 {
            first_lone
        } else {
            Some(Edge {
                s_m: s(last) + sign * 0.5 * spacing,
            })
        }
    }
}

/// RANSAC iterations after which a two-point sample of all inliers has been drawn with
/// probability `confidence`, given `inliers` of `points` (at least [`MIN_ITERATIONS`]).
fn iterations_for(confidence: f64, inliers: usize, points: usize) -> u32 {
    let w = inliers as f64 / points.max(1) as f64;
    let miss = (1.0 - w * w).clamp(1e-12, 1.0 - 1e-12);
    let k = ((1.0 - confidence).ln() / miss.ln()).ceil();
    (k.min(f64::from(u32::MAX)) as u32).max(MIN_ITERATIONS)
}

/// Fewest RANSAC iterations, however good the first hypothesis looks.
const MIN_ITERATIONS: u32 = 16;

/// MSAC support of `line` on `points`: Σ max(0, 1 − (r / tolerance)²) over residuals r.
fn msac_score(points: &[Point2], line: &Line2, tolerance: f64) -> f64 {
    points
        .iter()
        .map(|&p| {
            let r = line.offset(p) / tolerance;
            (1.0 - r * r).max(0.0)
        })
        .sum()
}

/// Median of `values` (reordered), 0 for none.
fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser::test_support::{closed_door_world, door, scan_of_boxes};
    use rand::SeedableRng;

    #[test]
    fn closed_door_from_outside_is_localised_within_a_centimetre() {
        let door = door();
        let map_from_laser = Pose2::new(0.45, -1.0, 90f64.to_radians());
        let scan = scan_of_boxes(&closed_door_world(), map_from_laser);
        // The database believes the door 6 cm to the left and turned by 4°.
        let prior = DoorEntry {
            hinge: Point2::new(-0.06, 0.0),
            lock: Point2::new(
                -0.06 + 0.9 * 4f64.to_radians().cos(),
                0.9 * 4f64.to_radians().sin(),
            ),
            ..door.clone()
        };
        let mut detector = HeuristicDoorDetector::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let found = detector
            .detect(&scan, &prior, map_from_laser, &mut rng)
            .unwrap();
        let truth = door
            .keypoints_in_map(0.0)
            .transformed(&map_from_laser.inverse());
        let error = found.keypoints_in_laser.mean_distance(&truth);
        assert!(error < 0.01, "mean keypoint error {error} m: {found:?}");
        assert_eq!(found.side, ViewSide::Outside);
        assert_eq!(found.state, DoorState::Closed);
    }

    #[test]
    fn regression_a_closed_leaf_recessed_behind_its_stops_slid_along_the_wall_in_noise() {
        // Seen from the stops' side, the leaf lies 2.5 cm behind the frame's faces; with
        // 1 cm range noise §5.1.2's first outlier was often noise, and the door slid along
        // the wall by up to a leaf's width (seed002_laser_tiago: 7 of 25 unlatches
        // failed). The profile fit places it by all returns together.
        use crate::laser::test_support::gaussian;
        let door = door();
        let map_from_laser = Pose2::new(1.3, -1.4, 110f64.to_radians());
        // The believed pose puts the database door 0.35 m along and 2° off.
        let prior = DoorEntry {
            hinge: Point2::new(0.35, 0.0),
            lock: Point2::new(
                0.35 + 0.9 * 2f64.to_radians().cos(),
                0.9 * 2f64.to_radians().sin(),
            ),
            ..door.clone()
        };
        let live = crate::laser::LaserEstimatorConfig::default().detector;
        assert!(live.closed_profile_fit);
        let truth = door
            .keypoints_in_map(0.0)
            .transformed(&map_from_laser.inverse());
        let clean = scan_of_boxes(&closed_door_world(), map_from_laser);
        // Hinge errors over 20 noisy scans, metres.
        let errors = |closed_profile_fit: bool| -> Vec<f64> {
            let params = LaserDoorParams {
                closed_profile_fit,
                ..live.clone()
            };
            let mut detector = HeuristicDoorDetector::new(params);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            let mut errors = Vec::new();
            for _ in 0..20 {
                let mut scan = clean.clone();
                for r in &mut scan.ranges {
                    *r += gaussian(&mut rng, 0.01) as f32;
                }
                if let Ok(d) = detector.detect(&scan, &prior, map_from_laser, &mut rng) {
                    errors.push(d.keypoints_in_laser.hinge.distance(truth.hinge));
                }
            }
            errors
        };
        let fitted = errors(true);
        let mean = fitted.iter().sum::<f64>() / fitted.len().max(1) as f64;
        let worst = fitted.iter().copied().fold(0.0, f64::max);
        assert!(fitted.len() >= 18, "found in {} of 20 scans", fitted.len());
        assert!(
            mean < 0.02 && worst < 0.06,
            "mean {mean} m, worst {worst} m"
        );
        // §5.1.2's first outliers on the same scans: many doors a decimetre or more off.
        let walked = errors(false);
        let slid = walked.iter().filter(|&&e| e > 0.1).count();
        assert!(4 * slid >= walked.len(), "{walked:?}");
    }

    #[test]
    fn scan_with_no_door_is_not_found_rather_than_guessed() {
        let door = door();
        let map_from_laser = Pose2::new(0.45, -1.0, 90f64.to_radians());
        let mut detector = HeuristicDoorDetector::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let empty = scan_of_boxes(&[], map_from_laser);
        assert_eq!(
            detector.detect(&empty, &door, map_from_laser, &mut rng),
            Err(LaserNotFound::TooFewPoints { points: 0 })
        );
        // A plain wall where the database has a door: a line, but no leaf edge on it.
        let wall = scan_of_boxes(&[[-3.0, 4.0, -0.065, 0.0]], map_from_laser);
        assert_eq!(
            detector.detect(&wall, &door, map_from_laser, &mut rng),
            Err(LaserNotFound::NoLeafEdge)
        );
    }
}

#[cfg(test)]
mod swing_away_tests {
    use super::*;
    use crate::laser::test_support::{closed_door_world, door, scan_of_boxes};
    use rand::SeedableRng;

    /// `door()` fully open (90°) and swung away from a laser 1.8 m in front of it, the room
    /// beyond closed by a far wall.
    fn fully_open_away_world() -> Vec<[f64; 4]> {
        let mut world = closed_door_world();
        world.pop(); // the closed leaf
        world.push([0.0, 0.04, 0.0, 0.89]); // the leaf, standing beyond the opening
        world.push([-3.0, 4.0, 2.5, 2.6]);
        world
    }

    #[test]
    fn regression_wall_beside_a_fully_open_leaf_swung_away_is_not_taken_for_the_door() {
        let door = door();
        let mut detector =
            HeuristicDoorDetector::new(crate::laser::LaserEstimatorConfig::default().detector);
        let truth = Pose2::new(0.5, -1.8, 90f64.to_radians());
        let scan = scan_of_boxes(&fully_open_away_world(), truth);
        let (mut found, mut tried) = (0, 0);
        for yaw_deg in [-10.0f64, -6.0, -3.0, 0.0, 3.0, 6.0, 10.0] {
            for dx in [-0.1, 0.0, 0.1] {
                tried += 1;
                let believed = truth * Pose2::new(0.0, dx, yaw_deg.to_radians());
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
                if let Ok(d) = detector.detect(&scan, &door, believed, &mut rng) {
                    found += 1;
                    let hinge_in_map = truth.transform_point(d.keypoints_in_laser.hinge);
                    let error = hinge_in_map.distance(door.hinge);
                    assert!(
                        error < 0.2,
                        "yaw {yaw_deg}°, dx {dx} m: hinge {error:.2} m off (a gross misfix)"
                    );
                    assert!(d.opening_angle_rad > 80f64.to_radians(), "{d:?}");
                }
            }
        }
        assert!(
            2 * found >= tried,
            "found the door in only {found} of {tried} scans"
        );
    }
}
