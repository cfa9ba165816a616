//! Beyond seed 001: the door's full planar pose (position and orientation) from the
//! bearings of every matched edge over the frames of the approach, with the
//! uncalibrated camera's bearing bias and focal scale estimated alongside.
//!
//! Seed 001 §3.4 freezes the orientation of the initial estimate because a single view
//! of upright edges at nearly one depth cannot fix it; an orientation error then rotates
//! the estimate about the door's centre and the robot approaches at that angle (§3.4,
//! item 3). But the robot moves, and consistency over time (§3.5) can be asked of the
//! whole pose: every confirmed frame's verification pairs model edges with image
//! columns, i.e. bearing rays from known camera positions (odometry) to known points of
//! the door frame.
//!
//! The camera is uncalibrated (§3.4 (b)): a mount turned by a degree or a principal
//! point a few pixels off adds one constant angle to every bearing, and on a straight
//! approach that angle moves the two jambs' triangulated depths in opposite directions:
//! in this module's test approach, 1.5° with a 5 % focal error turns the door by 3.5°
//! and moves it 16 cm in depth. So the bias `ε` and the focal scale error `s`
//! are unknowns too. On an approach they separate from the pose by how they change with
//! the distance `D`: a bias is constant in `D`, a lateral offset falls as `1/D`, the
//! door's turn as `1/D²`. The five-parameter least-squares problem is solved by
//! Gauss–Newton with Huber weights (nalgebra), with weak priors on `ε` and `s` that only
//! hold them where the bearings leave them free. The pose is fitted first with the camera
//! terms held at zero, and a fit whose terms end beyond [`MAX_BIAS_RAD`] or
//! [`MAX_SCALE_ERROR`] is refused: bearings that no pose explains had run a free focal
//! scale to −1 (every ray on the optical axis). The VDT takes the orientation once its
//! standard error, marginalised over `ε` and `s`, is small, and turns its estimate to it
//! about the tracked centre (`super::VdtConfig::estimate_orientation`).

use doorsim_msgs::{Point2, Pose2};
use nalgebra::{SMatrix, SVector};

/// One matched edge seen in one frame: a bearing ray in the odometry frame to a model
/// edge's floor point in the door frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeBearing {
    /// The model edge, door frame, metres.
    pub point_in_door: Point2,
    /// The camera, odometry frame, metres.
    pub origin: Point2,
    /// The ray's direction through the nominal intrinsics, odometry frame (unit).
    pub direction: Point2,
    /// The image column's tangent against the optical axis through the nominal
    /// intrinsics, `(u − c_x) / f_x` (positive to the image's right).
    pub tangent: f64,
}

/// The refined pose and how well it is determined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refined {
    /// `odom_from_door`, metres and radians.
    pub odom_from_door: Pose2,
    /// Standard error of its orientation, radians.
    pub theta_std_rad: f64,
    /// Root-mean-square bearing residual, radians.
    pub rms_rad: f64,
    /// The camera's estimated bearing bias, radians (left positive).
    pub bias_rad: f64,
    /// The nominal focal length's estimated scale error: true tangents are the nominal
    /// ones times `1 + focal_scale_error`.
    pub focal_scale_error: f64,
}

/// Bearings kept, the newest.
const MAX_BEARINGS: usize = 600;
/// Huber threshold of the bearing residual, radians.
const HUBER_RAD: f64 = 0.004;
/// Gauss–Newton iterations.
const ITERATIONS: usize = 12;
/// Prior standard deviation of the bearing bias, radians (a mount turned by a few
/// degrees, a principal point some pixels off).
const BIAS_PRIOR_RAD: f64 = 0.05;
/// Prior standard deviation of the focal scale error.
const SCALE_PRIOR: f64 = 0.1;
/// The bearing noise the priors are weighed against, radians.
const BEARING_NOISE_RAD: f64 = 0.002;

/// Unknowns of the refinement: the door pose `[x, y, θ]` (metres, radians), the bearing
/// bias `ε` (radians) and the focal scale error `s`.
type Params = SVector<f64, 5>;
/// The normal matrix of [`Params`].
type Normal = SMatrix<f64, 5, 5>;

/// The bearing residual of one ray against the parameters `p`, radians: the angle from
/// the ray, its tangent corrected to `t·(1 + s)` and turned by `ε`, to the model edge.
fn residual(b: &EdgeBearing, p: &Params) -> f64 {
    let pose = Pose2::new(p[0], p[1], p[2]);
    let v = pose.transform_point(b.point_in_door) - b.origin;
    // Image right is clockwise, so a larger tangent turns the ray clockwise.
    let rescaled = b.tangent.atan() - (b.tangent * (1.0 + p[4])).atan();
    let direction = Pose2::new(0.0, 0.0, p[3] + rescaled).transform_vector(b.direction);
    direction.cross(v).atan2(direction.dot(v))
}

/// The stored bearings of the approach.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseRefiner {
    bearings: Vec<EdgeBearing>,
}

impl PoseRefiner {
    /// Adds one frame's bearings.
    pub fn extend(&mut self, bearings: impl IntoIterator<Item = EdgeBearing>) {
        self.bearings.extend(bearings);
        let excess = self.bearings.len().saturating_sub(MAX_BEARINGS);
        self.bearings.drain(..excess);
    }

    /// Forgets every bearing (the estimate moved to another hypothesis: the stored
    /// matches belong to the old one).
    pub fn clear(&mut self) {
        self.bearings.clear();
    }

    /// Number of stored bearings.
    pub fn len(&self) -> usize {
        self.bearings.len()
    }

    /// Whether none are stored.
    pub fn is_empty(&self) -> bool {
        self.bearings.is_empty()
    }

    /// The least-squares pose from `initial` (bias and scale from zero), then again over
    /// the bearings within three median residuals (at least [`MIN_INLIER_RAD`]) of it,
    /// so that edges the verification paired with a neighbouring line drop out; `None`
    /// when the normal equations are singular.
    pub fn refine(&self, initial: Pose2) -> Option<Refined> {
        let start = Params::from([initial.x, initial.y, initial.theta, 0.0, 0.0]);
        // The pose alone first, with the camera's terms held at zero: from a start
        // 15° off, a free focal scale can run to the degenerate −1 (every ray on the
        // optical axis) before the pose has come near.
        let (pose_only, _) = gauss_newton(&self.bearings, start, false)?;
        let (first, _) = gauss_newton(&self.bearings, pose_only, true)?;
        let mut residuals: Vec<f64> = self
            .bearings
            .iter()
            .map(|b| residual(b, &first).abs())
            .collect();
        residuals.sort_by(f64::total_cmp);
        let median = residuals.get(residuals.len() / 2).copied().unwrap_or(0.0);
        let limit = (3.0 * median).max(MIN_INLIER_RAD);
        let inliers: Vec<EdgeBearing> = self
            .bearings
            .iter()
            .filter(|b| residual(b, &first).abs() <= limit)
            .copied()
            .collect();
        let (p, normal) = gauss_newton(&inliers, first, true)?;
        let plausible = p[3].abs() <= MAX_BIAS_RAD && p[4].abs() <= MAX_SCALE_ERROR;
        summarise(&inliers, &p, &normal).filter(|_| plausible)
    }
}

/// Largest bearing bias a fit may end at, radians: four prior standard deviations.
pub const MAX_BIAS_RAD: f64 = 4.0 * BIAS_PRIOR_RAD;
/// Largest focal scale error a fit may end at.
pub const MAX_SCALE_ERROR: f64 = 2.0 * SCALE_PRIOR;

/// Bearing residuals below this always count as inliers, radians.
pub const MIN_INLIER_RAD: f64 = 0.002;

/// The fit's pose, its uncertainty and the camera's errors.
fn summarise(bearings: &[EdgeBearing], p: &Params, normal: &Normal) -> Option<Refined> {
    let count = bearings.len() as f64;
    let sum_sq: f64 = bearings.iter().map(|b| residual(b, p).powi(2)).sum();
    let rms_rad = (sum_sq / count).sqrt();
    let covariance = normal.try_inverse()? * rms_rad.powi(2).max(1e-12);
    Some(Refined {
        odom_from_door: Pose2::new(p[0], p[1], p[2]),
        theta_std_rad: covariance[(2, 2)].max(0.0).sqrt(),
        rms_rad,
        bias_rad: p[3],
        focal_scale_error: p[4],
    })
}

/// Gauss–Newton over `bearings` from `start`, the camera's terms free or held: the
/// parameters and their normal matrix.
fn gauss_newton(
    bearings: &[EdgeBearing],
    start: Params,
    camera_free: bool,
) -> Option<(Params, Normal)> {
    if bearings.len() < 6 {
        return None;
    }
    let mut p = start;
    let mut normal = Normal::zeros();
    for _ in 0..ITERATIONS {
        let (n, step) = gauss_newton_step(bearings, &p, camera_free)?;
        normal = n;
        p += step;
        if step.norm() < 1e-9 {
            break;
        }
    }
    Some((p, normal))
}

/// One Huber-weighted Gauss–Newton step with a numeric Jacobian and the priors on the
/// camera's errors: the normal matrix and the step.
fn gauss_newton_step(
    bearings: &[EdgeBearing],
    p: &Params,
    camera_free: bool,
) -> Option<(Normal, Params)> {
    const H: f64 = 1e-7;
    let mut normal = Normal::zeros();
    let mut gradient = Params::zeros();
    for b in bearings {
        let r = residual(b, p);
        let mut j = Params::zeros();
        for k in 0..5 {
            let mut q = *p;
            q[k] += H;
            j[k] = (residual(b, &q) - r) / H;
        }
        let w = if r.abs() <= HUBER_RAD {
            1.0
        } else {
            HUBER_RAD / r.abs()
        };
        normal += j * j.transpose() * w;
        gradient += j * (r * w);
    }
    for (k, sigma) in [(3, BIAS_PRIOR_RAD), (4, SCALE_PRIOR)] {
        // Held terms get a prior a million bearings strong.
        let held = if camera_free {
            1.0
        } else {
            1e6 * bearings.len() as f64
        };
        let weight = held * (BEARING_NOISE_RAD / sigma).powi(2);
        normal[(k, k)] += weight;
        gradient[k] += weight * p[k];
    }
    // Levenberg–Marquardt damping and a bounded step keep a far-off start from
    // overshooting: at most 0.2 m and 0.1 rad per iteration.
    let damped = normal + Normal::from_diagonal(&normal.diagonal()) * 1e-3;
    let mut step = damped.try_inverse()? * (-gradient);
    let translation = (step[0].powi(2) + step[1].powi(2)).sqrt();
    let angles = step[2].abs().max(step[3].abs());
    let scale = (translation / 0.2).max(angles / 0.1).max(1.0);
    step /= scale;
    step.iter().all(|v| v.is_finite()).then_some((normal, step))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The camera's errors in a simulated approach.
    #[derive(Clone, Copy)]
    struct Camera {
        bias_rad: f64,
        focal_scale_error: f64,
    }

    const CALIBRATED: Camera = Camera {
        bias_rad: 0.0,
        focal_scale_error: 0.0,
    };

    /// Bearings from a camera driving from 4 m to 1.5 m before the door, its optical
    /// axis on the door's centre, measured through a camera with `camera`'s errors.
    fn approach(truth: Pose2, edges: &[Point2], camera: Camera) -> PoseRefiner {
        let mut refiner = PoseRefiner::default();
        let centre = truth.transform_point(Point2::new(0.43, 0.0));
        for i in 0..20 {
            let origin = Point2::new(0.3 - 0.02 * i as f64, -4.0 + 0.125 * i as f64);
            let axis = (centre - origin).angle();
            refiner.extend(edges.iter().map(|&e| {
                let true_angle = (truth.transform_point(e) - origin).angle() - axis;
                let tangent = -true_angle.tan() / (1.0 + camera.focal_scale_error);
                let measured = axis - tangent.atan() - camera.bias_rad;
                EdgeBearing {
                    point_in_door: e,
                    origin,
                    direction: Point2::new(measured.cos(), measured.sin()),
                    tangent,
                }
            }));
        }
        refiner
    }

    fn jambs_and_casings() -> Vec<Point2> {
        vec![
            Point2::new(0.03, -0.065),
            Point2::new(0.83, -0.065),
            Point2::new(-0.115, -0.08),
            Point2::new(0.975, -0.08),
            Point2::new(0.0, 0.005),
        ]
    }

    #[test]
    fn bearings_over_the_approach_recover_a_door_rotated_away_from_the_prior() {
        let truth = Pose2::new(-0.4, 0.05, 10f64.to_radians());
        let refiner = approach(truth, &jambs_and_casings(), CALIBRATED);
        let r = refiner.refine(Pose2::new(-0.2, -0.2, 0.0)).unwrap();
        let p = r.odom_from_door;
        assert!(
            p.translation().distance(truth.translation()) < 1e-5,
            "{r:?}"
        );
        assert!((p.theta - truth.theta).abs() < 1e-5, "{r:?}");
        assert!(r.rms_rad < 1e-5, "{r:?}");
    }

    #[test]
    fn an_uncalibrated_camera_does_not_turn_the_door() {
        // Regression: with the pose alone unknown, a mount turned by 1.5° and a focal
        // length 5 % long put this door 3.5° too far round and 16 cm too deep.
        let truth = Pose2::new(-0.4, 0.05, 8f64.to_radians());
        let camera = Camera {
            bias_rad: 1.5f64.to_radians(),
            focal_scale_error: -0.05,
        };
        let refiner = approach(truth, &jambs_and_casings(), camera);
        let r = refiner.refine(Pose2::new(-0.2, -0.2, 0.0)).unwrap();
        let p = r.odom_from_door;
        assert!((p.theta - truth.theta).abs() < 0.2f64.to_radians(), "{r:?}");
        assert!(
            p.translation().distance(truth.translation()) < 0.01,
            "{r:?}"
        );
        assert!(
            (r.bias_rad - camera.bias_rad).abs() < 0.1f64.to_radians(),
            "{r:?}"
        );
        assert!(
            (r.focal_scale_error - camera.focal_scale_error).abs() < 0.01,
            "{r:?}"
        );
    }

    /// Regression (`seed001_short_range` trial 5): bearings that no door pose explains
    /// (here every ray turned by its own 5–15°) ran the free focal scale to −0.94, every
    /// ray onto the optical axis, and the door 60° round. A fit whose camera terms end
    /// far outside their priors is no fit.
    #[test]
    fn regression_a_fit_whose_focal_scale_ran_to_minus_one_is_refused() {
        let truth = Pose2::new(-0.4, 0.05, 0.0);
        let mut refiner = PoseRefiner::default();
        let scrambled = approach(truth, &jambs_and_casings(), CALIBRATED);
        refiner.extend(scrambled.bearings.iter().enumerate().map(|(i, b)| {
            let turn =
                (5.0 + (i * 7 % 11) as f64).to_radians() * if i % 2 == 0 { 1.0 } else { -1.0 };
            EdgeBearing {
                direction: Pose2::new(0.0, 0.0, turn).transform_vector(b.direction),
                ..*b
            }
        }));
        let start = Pose2::new(-0.4, 0.05, -15f64.to_radians());
        if let Some(r) = refiner.refine(start) {
            assert!(r.focal_scale_error.abs() <= MAX_SCALE_ERROR, "{r:?}");
            assert!(r.bias_rad.abs() <= MAX_BIAS_RAD, "{r:?}");
        }
        // The clean approach from the same start is still refined.
        let clean = approach(truth, &jambs_and_casings(), CALIBRATED);
        let r = clean.refine(start).unwrap();
        assert!(r.odom_from_door.theta.abs() < 1e-4, "{r:?}");
    }

    #[test]
    fn a_few_mismatched_edges_barely_move_the_pose() {
        let edges = &jambs_and_casings()[..4];
        let truth = Pose2::new(-0.4, 0.05, 5f64.to_radians());
        let mut refiner = approach(truth, edges, CALIBRATED);
        // Three rays that hit the neighbouring edge, 0.1 m off.
        let origin = Point2::new(0.0, -2.0);
        let wrong = truth.transform_point(Point2::new(0.93, -0.065));
        refiner.extend((0..3).map(|_| EdgeBearing {
            point_in_door: edges[1],
            origin,
            direction: (wrong - origin).normalized().unwrap(),
            tangent: 0.0,
        }));
        let r = refiner.refine(truth).unwrap();
        let p = r.odom_from_door;
        assert!(
            p.translation().distance(truth.translation()) < 0.01,
            "{r:?}"
        );
        assert!((p.theta - truth.theta).abs() < 1f64.to_radians(), "{r:?}");
    }
}
