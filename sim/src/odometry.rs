//! Wheel odometry: integrates the distance each wheel rolled, with per-wheel scale error
//! (calibration) and white noise (slip), into `odom_from_base`.

use crate::spec::OdometrySpec;
use doorsim_msgs::{Pose2, Twist2, normalize_angle};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Dead-reckoned pose of the base in the odometry frame.
#[derive(Debug, Clone)]
pub struct Odometry {
    spec: OdometrySpec,
    track_m: f64,
    odom_from_base: Pose2,
}

impl Odometry {
    /// Odometry starting at the identity, for a base with wheel separation `track_m`.
    pub fn new(spec: OdometrySpec, track_m: f64) -> Self {
        Self {
            spec,
            track_m,
            odom_from_base: Pose2::IDENTITY,
        }
    }

    /// Integrates the body's true motion `twist` over `dt_s` seconds as the wheels report it.
    pub fn integrate<R: Rng + ?Sized>(&mut self, twist: Twist2, dt_s: f64, rng: &mut R) {
        let half_track = 0.5 * self.track_m;
        let left = (twist.v_mps - half_track * twist.omega_radps) * dt_s;
        let right = (twist.v_mps + half_track * twist.omega_radps) * dt_s;
        let mut noisy = |distance: f64, scale_error: f64| {
            let noise: f64 = StandardNormal.sample(rng);
            distance * (1.0 + scale_error) + noise * self.spec.noise_fraction * distance.abs()
        };
        let left = noisy(left, self.spec.left_scale_error);
        let right = noisy(right, self.spec.right_scale_error);
        let ds = 0.5 * (left + right);
        let dtheta = (right - left) / self.track_m;
        // Midpoint integration of the unicycle.
        let heading = self.odom_from_base.theta + 0.5 * dtheta;
        self.odom_from_base = Pose2::new(
            self.odom_from_base.x + ds * heading.cos(),
            self.odom_from_base.y + ds * heading.sin(),
            normalize_angle(self.odom_from_base.theta + dtheta),
        );
    }

    /// The current `odom_from_base`.
    pub fn odom_from_base(&self) -> Pose2 {
        self.odom_from_base
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn perfect_odometry_integrates_a_straight_line() {
        let mut odom = Odometry::new(OdometrySpec::default(), 0.5);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            let twist = Twist2 {
                v_mps: 0.5,
                omega_radps: 0.0,
            };
            odom.integrate(twist, 0.01, &mut rng);
        }
        assert!((odom.odom_from_base().x - 0.5).abs() < 1e-12);
    }

    #[test]
    fn scale_error_on_one_wheel_bends_the_path() {
        let spec = OdometrySpec {
            left_scale_error: 0.02,
            ..OdometrySpec::default()
        };
        let mut odom = Odometry::new(spec, 0.5);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            odom.integrate(
                Twist2 {
                    v_mps: 0.5,
                    omega_radps: 0.0,
                },
                0.01,
                &mut rng,
            );
        }
        assert!(odom.odom_from_base().theta < -0.01);
    }
}
