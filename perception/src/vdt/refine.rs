//! Beyond seed 001: the door's full planar pose (position and orientation) from the
//! bearings of every matched edge over the frames of the approach.
//!
//! Seed 001 §3.4 freezes the orientation of the initial estimate because a single view
//! of upright edges at nearly one depth cannot fix it; an orientation error then rotates
//! the estimate about the door's centre and the robot approaches at that angle (§3.4,
//! item 3). But the robot moves, and consistency over time (§3.5) can be asked of the
//! whole pose: every confirmed frame's verification pairs model edges with image
//! columns, i.e. bearing rays from known camera positions (odometry) to known points of
//! the door frame. The pose `odom_from_door` that makes all rays hit their edges is a
//! three-parameter least-squares problem (Gauss–Newton with Huber weights, nalgebra);
//! from positions a metre or more apart it is well conditioned. It is used once the
//! orientation's standard error is small.

use doorsim_msgs::{Point2, Pose2};
use nalgebra::{Matrix3, Vector3};

/// One matched edge seen in one frame: a bearing ray in the odometry frame to a model
/// edge's floor point in the door frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeBearing {
    /// The model edge, door frame, metres.
    pub point_in_door: Point2,
    /// The camera, odometry frame, metres.
    pub origin: Point2,
    /// The ray's direction, odometry frame (unit).
    pub direction: Point2,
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
}

/// Bearings kept, the newest.
const MAX_BEARINGS: usize = 600;
/// Huber threshold of the bearing residual, radians.
const HUBER_RAD: f64 = 0.004;
/// Gauss–Newton iterations.
const ITERATIONS: usize = 10;

/// The stored bearings of the approach.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseRefiner {
    bearings: Vec<EdgeBearing>,
}

/// The bearing residual of one ray against the pose `p = [x, y, θ]`, radians.
fn residual(b: &EdgeBearing, p: &Vector3<f64>) -> f64 {
    let pose = Pose2::new(p.x, p.y, p.z);
    let v = pose.transform_point(b.point_in_door) - b.origin;
    b.direction.cross(v).atan2(b.direction.dot(v))
}

impl PoseRefiner {
    /// Adds one frame's bearings.
    pub fn extend(&mut self, bearings: impl IntoIterator<Item = EdgeBearing>) {
        self.bearings.extend(bearings);
        let excess = self.bearings.len().saturating_sub(MAX_BEARINGS);
        self.bearings.drain(..excess);
    }

    /// Number of stored bearings.
    pub fn len(&self) -> usize {
        self.bearings.len()
    }

    /// Whether none are stored.
    pub fn is_empty(&self) -> bool {
        self.bearings.is_empty()
    }

    /// The least-squares pose from `initial`, then again over the bearings within
    /// three median residuals (at least [`MIN_INLIER_RAD`]) of it, so that edges the
    /// verification paired with a neighbouring line drop out; `None` when the normal
    /// equations are singular.
    pub fn refine(&self, initial: Pose2) -> Option<Refined> {
        let first = solve(&self.bearings, initial)?;
        let p = Vector3::new(
            first.odom_from_door.x,
            first.odom_from_door.y,
            first.odom_from_door.theta,
        );
        let mut residuals: Vec<f64> = self
            .bearings
            .iter()
            .map(|b| residual(b, &p).abs())
            .collect();
        residuals.sort_by(f64::total_cmp);
        let median = residuals.get(residuals.len() / 2).copied().unwrap_or(0.0);
        let limit = (3.0 * median).max(MIN_INLIER_RAD);
        let inliers: Vec<EdgeBearing> = self
            .bearings
            .iter()
            .filter(|b| residual(b, &p).abs() <= limit)
            .copied()
            .collect();
        solve(&inliers, first.odom_from_door)
    }
}

/// Bearing residuals below this always count as inliers, radians.
pub const MIN_INLIER_RAD: f64 = 0.002;

/// Gauss–Newton over `bearings` from `initial`.
fn solve(bearings: &[EdgeBearing], initial: Pose2) -> Option<Refined> {
    let refiner = PoseRefiner {
        bearings: bearings.to_vec(),
    };
    refiner.gauss_newton(initial)
}

impl PoseRefiner {
    fn gauss_newton(&self, initial: Pose2) -> Option<Refined> {
        if self.bearings.len() < 4 {
            return None;
        }
        let mut p = Vector3::new(initial.x, initial.y, initial.theta);
        let mut normal = Matrix3::zeros();
        for _ in 0..ITERATIONS {
            let (n, step) = self.gauss_newton_step(&p)?;
            normal = n;
            p += step;
            if step.norm() < 1e-9 {
                break;
            }
        }
        let count = self.bearings.len() as f64;
        let sum_sq: f64 = self.bearings.iter().map(|b| residual(b, &p).powi(2)).sum();
        let rms_rad = (sum_sq / count).sqrt();
        let covariance = normal.try_inverse()? * rms_rad.powi(2).max(1e-12);
        Some(Refined {
            odom_from_door: Pose2::new(p.x, p.y, p.z),
            theta_std_rad: covariance[(2, 2)].max(0.0).sqrt(),
            rms_rad,
        })
    }

    /// One Huber-weighted Gauss–Newton step with a numeric Jacobian: the normal matrix
    /// and the step.
    fn gauss_newton_step(&self, p: &Vector3<f64>) -> Option<(Matrix3<f64>, Vector3<f64>)> {
        const H: f64 = 1e-6;
        let mut normal = Matrix3::zeros();
        let mut gradient = Vector3::zeros();
        for b in &self.bearings {
            let r = residual(b, p);
            let mut j = Vector3::zeros();
            for k in 0..3 {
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
        // Levenberg–Marquardt damping and a bounded step keep a far-off start from
        // overshooting: at most 0.2 m and 0.1 rad per iteration.
        let damped = normal + Matrix3::from_diagonal(&normal.diagonal()) * 1e-3;
        let mut step = damped.try_inverse()? * (-gradient);
        let scale = (step.xy().norm() / 0.2).max(step.z.abs() / 0.1).max(1.0);
        step /= scale;
        step.iter().all(|v| v.is_finite()).then_some((normal, step))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bearings from a camera driving from 4 m to 1.5 m before a door rotated by 10°.
    fn approach(truth: Pose2, edges: &[Point2]) -> PoseRefiner {
        let mut refiner = PoseRefiner::default();
        for i in 0..20 {
            let origin = Point2::new(0.3 - 0.02 * i as f64, -4.0 + 0.125 * i as f64);
            refiner.extend(edges.iter().map(|&e| {
                let direction = (truth.transform_point(e) - origin).normalized().unwrap();
                EdgeBearing {
                    point_in_door: e,
                    origin,
                    direction,
                }
            }));
        }
        refiner
    }

    #[test]
    fn bearings_over_the_approach_recover_a_door_rotated_away_from_the_prior() {
        let edges = [
            Point2::new(0.03, -0.065),
            Point2::new(0.83, -0.065),
            Point2::new(-0.115, -0.08),
            Point2::new(0.975, -0.08),
            Point2::new(0.0, 0.005),
        ];
        let truth = Pose2::new(-0.4, 0.05, 10f64.to_radians());
        let refiner = approach(truth, &edges);
        let prior = Pose2::new(-0.2, -0.2, 0.0);
        let r = refiner.refine(prior).unwrap();
        let p = r.odom_from_door;
        assert!(
            (p.x - truth.x).abs() < 1e-6 && (p.y - truth.y).abs() < 1e-6,
            "{r:?}"
        );
        assert!((p.theta - truth.theta).abs() < 1e-6);
        assert!(r.rms_rad < 1e-6);
    }

    #[test]
    fn a_few_mismatched_edges_barely_move_the_pose() {
        let edges = [
            Point2::new(0.03, -0.065),
            Point2::new(0.83, -0.065),
            Point2::new(-0.115, -0.08),
            Point2::new(0.975, -0.08),
        ];
        let truth = Pose2::new(-0.4, 0.05, 5f64.to_radians());
        let mut refiner = approach(truth, &edges);
        // Three rays that hit the neighbouring edge, 0.1 m off.
        let origin = Point2::new(0.0, -2.0);
        let wrong = truth.transform_point(Point2::new(0.93, -0.065));
        refiner.extend((0..3).map(|_| EdgeBearing {
            point_in_door: edges[1],
            origin,
            direction: (wrong - origin).normalized().unwrap(),
        }));
        let r = refiner.refine(truth).unwrap();
        let p = r.odom_from_door;
        assert!(
            p.translation().distance(truth.translation()) < 0.01,
            "{r:?}"
        );
        assert!((p.theta - truth.theta).abs() < 1f64.to_radians());
    }
}
