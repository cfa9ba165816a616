//! The near correction (beyond seed 001): close before the door, the head looks at each
//! jamb in turn, and the door estimate is shifted in the door plane so that the frame's
//! predicted upright edges fall on the extracted ones.
//!
//! Why: the uncalibrated camera of seed 001 §2.3 turns every bearing by the same unknown
//! angle (the mount's yaw, the principal point's offset). One view cannot tell that
//! angle from a lateral offset of the door, so the estimate at the traverse point is off
//! to the side by the angle times the distance (4–6 cm at 1.4 m for a 2° error), which is
//! most of the clearance a 0.65 m robot has in a 0.80 m passage. Read closer, the same
//! bearing error is a smaller offset: a jamb `x` to the side of a camera `D` before it
//! moves by `b·(D + x²/D)` along the door (0.87 m at the 0.75 m stop against 1.51 m at
//! the traverse point). The jambs no longer fit one view there, so no pair of parallel
//! edges (§3.3) spans the opening: each edge is matched alone, and only a move that
//! both jambs agree on is taken (or, with one jamb hidden, one that its own nested edges
//! agree on, the estimate's turn kept).
//!
//! Geometry: the door frame of the estimate (origin at the hinge, +x to the lock, +y the
//! baseline's left normal), metres. A predicted edge at model point `m` matches an
//! extracted segment whose column at the principal row gives the horizontal ray
//! `c + t·d` from the camera at `c` when the door, turned by `θ` about the opening's
//! centre `o` and moved by `s = (s_x, s_y)`, puts `m` on that ray:
//! `d × (o + R(θ)(m − o) + s − c) = 0`, one equation per match, linear in `(s, θ)` for
//! small `θ`. Edges of the two jambs lie on rays that cross at about twice the jamb's
//! bearing, so `s_x` (lateral) and `s_y` (depth) separate; a depth error alone would read
//! as opposite lateral shifts on the two sides. The turn matters as much: a door turned
//! by `θ` has one jamb `W·sin θ` deeper than the other, which a shift alone reads as
//! `(W/2)·tan α·sin θ` to the side (`α` the jamb's bearing from the door's normal: 3 cm
//! for 6° here). Each jamb's range is fixed by the spread of its nested edges (casing,
//! jamb, stop: about 60 pixels at 0.7 m), so the turn is fitted too.

use super::model::Prediction;
use super::segments::ImageSegment;
use doorsim_msgs::image::Intrinsics;
use doorsim_msgs::{Point2, Pose2};
use nalgebra::{Isometry3, Matrix2, Matrix3, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Gates and tolerances of the near correction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearConfig {
    /// Largest lateral shift considered, metres.
    pub max_shift_x_m: f64,
    /// Largest depth shift considered, metres.
    pub max_shift_y_m: f64,
    /// A moved edge counts as on its ray within this distance, metres (measured across
    /// the ray at the edge).
    pub inlier_m: f64,
    /// Largest tilt difference between a predicted edge and its segment, radians.
    pub tilt_tol_rad: f64,
    /// Shortest segment matched, pixels.
    pub min_length_px: f64,
    /// Matches needed on each jamb for a correction.
    pub min_per_side: usize,
    /// Largest turn considered, radians (searched in steps of `turn_step_rad`).
    pub max_turn_rad: f64,
    /// Step of the turns searched, radians.
    pub turn_step_rad: f64,
    /// Pairs of matches (one per jamb) drawn to propose shifts.
    pub proposals: usize,
    /// Matches needed on the one jamb seen for a correction from it alone.
    pub min_one_jamb: usize,
}

impl Default for NearConfig {
    fn default() -> Self {
        Self {
            max_shift_x_m: 0.25,
            max_shift_y_m: 0.45,
            inlier_m: 0.008,
            tilt_tol_rad: 4f64.to_radians(),
            min_length_px: 60.0,
            min_per_side: 3,
            max_turn_rad: 15f64.to_radians(),
            turn_step_rad: 1f64.to_radians(),
            proposals: 1500,
            min_one_jamb: 6,
        }
    }
}

/// One possible match: a predicted edge's model point and the ray of a segment near it,
/// as its linear equation in the door's move, `residual(m) = a·m + b`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Candidate {
    /// `a`: metres per metre of shift, metres per radian of turn.
    a: Vector3<f64>,
    /// `b`: the residual of the unmoved door, metres.
    b: f64,
    /// −1 on the hinge jamb, +1 on the lock jamb.
    side: f64,
}

/// A door move: shift `(x, y)` in metres, turn `z` in radians about the opening's
/// centre.
type Move = Vector3<f64>;

impl Candidate {
    /// The match of the model edge at `point_in_door` to the ray from the camera at
    /// `origin` along the unit `direction`, the turn about `centre` (door frame,
    /// metres).
    fn new(point_in_door: Point2, origin: Point2, direction: Point2, centre: Point2) -> Self {
        let arm = (point_in_door - centre).perp();
        Self {
            a: Vector3::new(-direction.y, direction.x, direction.cross(arm)),
            b: direction.cross(point_in_door - origin),
            side: (point_in_door.x - centre.x).signum(),
        }
    }

    /// Distance of the moved edge from the ray, across it, metres (signed), the turn
    /// linearised.
    fn residual(&self, m: &Move) -> f64 {
        self.a.dot(m) + self.b
    }
}

/// The shift the near looks agree on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearShift {
    /// How far the opening's centre lies from where the current estimate has it, door
    /// frame, metres: `x` lateral (along the door), `y` depth.
    pub shift_in_door: Point2,
    /// How far the door is turned from the estimate, about the opening's centre,
    /// radians (counter-clockwise).
    pub turn_rad: f64,
    /// Matches that agree, on the hinge and the lock jamb.
    pub inliers: [usize; 2],
}

impl NearShift {
    /// The door as the looks place it, in the current estimate's door frame: the move
    /// turned about the opening's `centre` (door frame, metres).
    pub fn door_in_estimate(&self, centre: Point2) -> Pose2 {
        let turned = Pose2::new(0.0, 0.0, self.turn_rad).transform_point(centre);
        Pose2::from_parts(centre + self.shift_in_door - turned, self.turn_rad)
    }
}

/// The matches collected over the near looks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NearCorrector {
    /// The candidates of each (frame, predicted edge): at most one of a group counts.
    groups: Vec<Vec<Candidate>>,
    centre: Option<Point2>,
}

impl NearCorrector {
    /// Adds one frame: the prediction from the current estimate, the frame's extracted
    /// segments (pixels), the camera pose in the door frame and the nominal intrinsics.
    /// `centre` is the opening's centre (door frame, metres): edges at lower x belong to
    /// the hinge jamb.
    pub fn add_frame(
        &mut self,
        prediction: &Prediction,
        extracted: &[ImageSegment],
        door_from_optical: &Isometry3<f64>,
        k: &Intrinsics,
        centre: Point2,
        cfg: &NearConfig,
    ) {
        self.centre.get_or_insert(centre);
        let cam = door_from_optical.translation.vector;
        let origin = Point2::new(cam.x, cam.y);
        for edge in &prediction.edges {
            let tilt = edge.segment.tilt_rad();
            let mut group = Vec::new();
            for s in extracted.iter().filter(|s| {
                s.length() >= cfg.min_length_px
                    && (s.tilt_rad() - tilt).abs() <= cfg.tilt_tol_rad
                    && s.row_overlap(&edge.segment) > 0.0
            }) {
                let u = s.u_at(k.cy);
                let d = door_from_optical.rotation * Vector3::new((u - k.cx) / k.fx, 0.0, 1.0);
                let Some(direction) = Point2::new(d.x, d.y).normalized() else {
                    continue;
                };
                let c = Candidate::new(edge.model_point_in_door, origin, direction, centre);
                if let Some(s) = solve_x_only(&c)
                    && s.abs() <= cfg.max_shift_x_m + cfg.max_shift_y_m
                {
                    group.push(c);
                }
            }
            if !group.is_empty() {
                self.groups.push(group);
            }
        }
    }

    /// The opening's centre the first frame gave, door frame, metres.
    pub fn centre(&self) -> Option<Point2> {
        self.centre
    }

    /// The move most matches agree on: for each turn searched, each pair of matches
    /// from opposite jambs proposes a shift; the proposal with most inliers is refitted
    /// on them by least squares (turn included), and taken if both jambs give at least
    /// [`NearConfig::min_per_side`] inliers. Where only one jamb shows (a panel in front
    /// of the other), its own nested edges fix its place and the door is shifted onto it
    /// with the estimate's turn kept, if that jamb gives at least
    /// [`NearConfig::min_one_jamb`] inliers.
    pub fn shift(&self, cfg: &NearConfig) -> Option<NearShift> {
        self.both_jambs(cfg).or_else(|| {
            [-1.0, 1.0]
                .iter()
                .filter_map(|&side| self.one_jamb(side, cfg))
                .max_by_key(|s| s.inliers[0] + s.inliers[1])
        })
    }

    fn both_jambs(&self, cfg: &NearConfig) -> Option<NearShift> {
        let (hinge, lock) = (self.on_side(-1.0), self.on_side(1.0));
        let turns = (cfg.max_turn_rad / cfg.turn_step_rad).round() as i32;
        let proposal = self.best_proposal(&hinge, &lock, turns, cfg)?;
        let (fitted, per_side) = self.refit(proposal, true, cfg)?;
        (per_side.iter().all(|&n| n >= cfg.min_per_side)).then_some(NearShift {
            shift_in_door: Point2::new(fitted.x, fitted.y),
            turn_rad: fitted.z,
            inliers: per_side,
        })
    }

    fn one_jamb(&self, side: f64, cfg: &NearConfig) -> Option<NearShift> {
        let jamb = self.on_side(side);
        let proposal = self.best_proposal(&jamb, &jamb, 0, cfg)?;
        let (fitted, per_side) = self.refit(proposal, false, cfg)?;
        let seen = if side < 0.0 { per_side[0] } else { per_side[1] };
        (seen >= cfg.min_one_jamb).then_some(NearShift {
            shift_in_door: Point2::new(fitted.x, fitted.y),
            turn_rad: 0.0,
            inliers: per_side,
        })
    }

    /// The candidates on the hinge (−1) or lock (+1) jamb.
    fn on_side(&self, side: f64) -> Vec<&Candidate> {
        self.groups
            .iter()
            .flatten()
            .filter(|c| c.side == side)
            .collect()
    }

    /// `proposal` refitted twice on its inliers (the turn too where `fit_turn`), and the
    /// inliers per jamb.
    fn refit(
        &self,
        proposal: Move,
        fit_turn: bool,
        cfg: &NearConfig,
    ) -> Option<(Move, [usize; 2])> {
        let mut fitted = proposal;
        for _ in 0..2 {
            fitted = solve(&self.inliers(&fitted, cfg), fit_turn).filter(|m| within(m, cfg))?;
        }
        let inliers = self.inliers(&fitted, cfg);
        let count = |side: f64| inliers.iter().filter(|c| c.side == side).count();
        Some((fitted, [count(-1.0), count(1.0)]))
    }

    /// The proposal with most inliers (ties: the smaller move), from
    /// [`NearConfig::proposals`] pairs drawn from `first` and `second` with a fixed seed,
    /// each at every turn of `-turns..=turns` steps.
    fn best_proposal(
        &self,
        first: &[&Candidate],
        second: &[&Candidate],
        turns: i32,
        cfg: &NearConfig,
    ) -> Option<Move> {
        if first.is_empty() || second.is_empty() {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(PROPOSAL_SEED);
        let mut best: Option<(usize, f64, Move)> = None;
        for _ in 0..cfg.proposals {
            let a = first[rng.random_range(0..first.len())];
            let b = second[rng.random_range(0..second.len())];
            for step in -turns..=turns {
                let turn = f64::from(step) * cfg.turn_step_rad;
                let Some(m) = solve_shift(a, b, turn).filter(|m| within(m, cfg)) else {
                    continue;
                };
                let n = self.support(&m, cfg);
                let size = -(m.x.hypot(m.y) + turn.abs());
                if best.is_none_or(|(bn, bs, _)| (n, size) > (bn, bs)) {
                    best = Some((n, size, m));
                }
            }
        }
        best.map(|(_, _, m)| m)
    }

    /// How many groups have a candidate within the inlier distance of `m`.
    fn support(&self, m: &Move, cfg: &NearConfig) -> usize {
        self.groups
            .iter()
            .filter(|g| g.iter().any(|c| c.residual(m).abs() <= cfg.inlier_m))
            .count()
    }

    /// The candidate nearest `m` in each group, where within the inlier distance.
    fn inliers(&self, m: &Move, cfg: &NearConfig) -> Vec<&Candidate> {
        self.groups
            .iter()
            .filter_map(|g| {
                g.iter()
                    .map(|c| (c, c.residual(m).abs()))
                    .filter(|(_, r)| *r <= cfg.inlier_m)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(c, _)| c)
            })
            .collect()
    }
}

/// The seed of the proposals' draws: the correction is a pure function of its frames.
const PROPOSAL_SEED: u64 = 0x6e65_6172;

/// Whether a move lies within the gates.
fn within(m: &Move, cfg: &NearConfig) -> bool {
    m.x.abs() <= cfg.max_shift_x_m
        && m.y.abs() <= cfg.max_shift_y_m
        && m.z.abs() <= cfg.max_turn_rad
}

/// The lateral shift alone that puts `c`'s edge on its ray, metres (`None` for a ray
/// along the door).
fn solve_x_only(c: &Candidate) -> Option<f64> {
    (c.a.x.abs() > 1e-6).then(|| -c.b / c.a.x)
}

/// The shift that puts both candidates' edges on their rays with the door turned by
/// `turn` radians (nalgebra's 2×2 solve).
fn solve_shift(a: &Candidate, b: &Candidate, turn: f64) -> Option<Move> {
    let (ra, ba) = (a.a, a.b);
    let (rb, bb) = (b.a, b.b);
    let m = Matrix2::new(ra.x, ra.y, rb.x, rb.y);
    let rhs = Vector2::new(-(ba + ra.z * turn), -(bb + rb.z * turn));
    let s = m.lu().solve(&rhs)?;
    Some(Move::new(s.x, s.y, turn))
}

/// Least squares of `a·m + b = 0` over the candidates' rows (nalgebra), the turn held at
/// 0 unless `fit_turn`; `None` when they do not fix the move.
fn solve(candidates: &[&Candidate], fit_turn: bool) -> Option<Move> {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for c in candidates {
        let (mut a, b) = (c.a, c.b);
        if !fit_turn {
            a.z = 0.0;
        }
        normal += a * a.transpose();
        rhs -= a * b;
    }
    if !fit_turn {
        normal[(2, 2)] = 1.0;
    }
    if normal.determinant().abs() < 1e-12 {
        return None;
    }
    normal.lu().solve(&rhs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vdt::model::{FrameModel, isometry, isometry_planar, predict, tests::door};
    use doorsim_msgs::Pose3;
    use doorsim_msgs::image::Intrinsics;

    fn k() -> Intrinsics {
        Intrinsics::LENS_6MM
    }

    /// The optical frame of a level camera 1.2 m up at `(x, y)` in the door frame,
    /// looking along `heading` (radians in the door frame).
    fn camera(x: f64, y: f64, heading: f64) -> Isometry3<f64> {
        let base_from_optical = Pose3 {
            rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
            translation_m: [0.0, 0.0, 1.2],
        };
        isometry_planar(Pose2::new(x, y, heading)) * isometry(&base_from_optical)
    }

    const CENTRE: Point2 = Point2 { x: 0.43, y: 0.0 };

    /// The door as it truly lies in the estimate's door frame: the opening's centre
    /// moved by `shift` and the door turned by `turn` radians about it.
    fn truth(shift: Point2, turn: f64) -> NearShift {
        NearShift {
            shift_in_door: shift,
            turn_rad: turn,
            inliers: [0, 0],
        }
    }

    /// The segments a camera sees of `model` when the true door lies at `truth`, each
    /// bearing turned by `bias` radians (a mount yaw).
    fn seen(
        model: &FrameModel,
        optical: &Isometry3<f64>,
        truth: &NearShift,
        bias: f64,
    ) -> Vec<ImageSegment> {
        let door_from_estimate = isometry_planar(truth.door_in_estimate(CENTRE).inverse());
        let turned = door_from_estimate
            * optical
            * nalgebra::UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -bias);
        predict(model, &turned, &k(), 0.0)
            .map(|p| p.edges.iter().map(|e| e.segment).collect())
            .unwrap_or_default()
    }

    /// Two looks from 0.6 m before the plane, one at each jamb.
    fn corrector(truth: &NearShift, bias: f64, occlude_hinge: bool) -> NearCorrector {
        let model = FrameModel::new(&door(), 2.05);
        let mut near = NearCorrector::default();
        for (jamb_x, side) in [(0.03, -1.0), (0.83, 1.0)] {
            let from = Point2::new(CENTRE.x, -0.6);
            let heading = (Point2::new(jamb_x, 0.0) - from).angle();
            let optical = camera(from.x, from.y, heading);
            let prediction = predict(&model, &optical, &k(), 0.0).expect("in view");
            let mut segments = seen(&model, &optical, truth, bias);
            if occlude_hinge && side < 0.0 {
                segments.clear();
            }
            near.add_frame(
                &prediction,
                &segments,
                &optical,
                &k(),
                CENTRE,
                &NearConfig::default(),
            );
        }
        near
    }

    #[test]
    fn a_door_off_to_the_side_and_in_depth_is_found_where_it_is() {
        let door = truth(Point2::new(0.05, -0.04), 0.0);
        let shift = corrector(&door, 0.0, false)
            .shift(&NearConfig::default())
            .expect("both jambs seen");
        assert!(
            (shift.shift_in_door - door.shift_in_door).norm() < 0.003,
            "{shift:?}"
        );
        assert!(shift.turn_rad.abs() < 0.5f64.to_radians(), "{shift:?}");
        assert!(shift.inliers.iter().all(|&n| n >= 3), "{shift:?}");
    }

    #[test]
    fn a_turned_door_is_not_read_as_a_door_to_the_side() {
        // Turned 6° and 2 cm to the side: a shift alone would put it 3 cm further.
        let door = truth(Point2::new(0.02, 0.01), 6f64.to_radians());
        let shift = corrector(&door, 0.0, false)
            .shift(&NearConfig::default())
            .expect("both jambs seen");
        assert!(
            (shift.shift_in_door - door.shift_in_door).norm() < 0.005,
            "{shift:?}"
        );
        assert!(
            (shift.turn_rad - door.turn_rad).abs() < 1f64.to_radians(),
            "{shift:?}"
        );
    }

    #[test]
    fn a_bearing_bias_leaves_only_its_share_at_the_near_distance() {
        // A turn b of every bearing moves a jamb at x beside the axis, D before the
        // camera, by b·(D + x²/D) along the door: 3.0 cm for 2° at D = 0.6 m, x = 0.4 m,
        // against 5.3 cm from the 1.4 m traverse point.
        let bias = 2f64.to_radians();
        let share = |d: f64| bias * (d + 0.4 * 0.4 / d);
        let shift = corrector(&truth(Point2::new(0.0, 0.0), 0.0), bias, false)
            .shift(&NearConfig::default())
            .expect("both jambs seen");
        assert!(shift.shift_in_door.x.abs() < 1.15 * share(0.6), "{shift:?}");
        assert!(shift.shift_in_door.x.abs() < 0.65 * share(1.4), "{shift:?}");
    }

    #[test]
    fn one_jamb_alone_places_the_door_by_that_jamb_with_the_turn_kept() {
        let door = truth(Point2::new(0.05, -0.03), 0.0);
        let shift = corrector(&door, 0.0, true)
            .shift(&NearConfig::default())
            .expect("the lock jamb seen");
        assert_eq!(shift.inliers[0], 0, "{shift:?}");
        assert_eq!(shift.turn_rad, 0.0);
        assert!(
            (shift.shift_in_door - door.shift_in_door).norm() < 0.005,
            "{shift:?}"
        );
    }

    #[test]
    fn no_jamb_gives_no_correction() {
        let near = NearCorrector::default();
        assert_eq!(near.shift(&NearConfig::default()), None);
    }
}
