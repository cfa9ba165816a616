//! Unicycle ↔ wheel-speed kinematics of a differential-drive base with speed and
//! acceleration limits.

use doorsim_msgs::{Twist2, WheelSpeeds};
use serde::{Deserialize, Serialize};

/// Geometry and limits of a differential-drive base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiffDriveKinematics {
    /// Distance between the wheels, metres.
    pub track_m: f64,
    /// Largest wheel rim speed, m/s.
    pub max_wheel_speed_mps: f64,
    /// Largest wheel rim acceleration, m/s².
    pub max_wheel_accel_mps2: f64,
}

impl DiffDriveKinematics {
    /// Wheel speeds that realise `twist` exactly (no limits), m/s.
    pub fn wheels_from_twist(&self, twist: Twist2) -> WheelSpeeds {
        let half = 0.5 * self.track_m * twist.omega_radps;
        WheelSpeeds {
            left_mps: twist.v_mps - half,
            right_mps: twist.v_mps + half,
        }
    }

    /// The body twist that wheel speeds produce.
    pub fn twist_from_wheels(&self, wheels: WheelSpeeds) -> Twist2 {
        Twist2 {
            v_mps: 0.5 * (wheels.left_mps + wheels.right_mps),
            omega_radps: (wheels.right_mps - wheels.left_mps) / self.track_m,
        }
    }

    /// Wheel speeds for `twist`, scaled down uniformly when a wheel would exceed the
    /// speed limit, so the path curvature is kept.
    pub fn saturated_wheels(&self, twist: Twist2) -> WheelSpeeds {
        let wheels = self.wheels_from_twist(twist);
        let peak = wheels.left_mps.abs().max(wheels.right_mps.abs());
        if peak <= self.max_wheel_speed_mps || peak == 0.0 {
            return wheels;
        }
        let scale = self.max_wheel_speed_mps / peak;
        WheelSpeeds {
            left_mps: wheels.left_mps * scale,
            right_mps: wheels.right_mps * scale,
        }
    }
}

/// Limits the change of wheel-speed commands between control ticks to the base's
/// acceleration limit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelRateLimiter {
    last: WheelSpeeds,
}

impl WheelRateLimiter {
    /// The command closest to `wanted` reachable from the last one within `dt_s` seconds.
    pub fn limit(
        &mut self,
        wanted: WheelSpeeds,
        kinematics: &DiffDriveKinematics,
        dt_s: f64,
    ) -> WheelSpeeds {
        let dv = kinematics.max_wheel_accel_mps2 * dt_s;
        let step = |last: f64, want: f64| last + (want - last).clamp(-dv, dv);
        self.last = WheelSpeeds {
            left_mps: step(self.last.left_mps, wanted.left_mps),
            right_mps: step(self.last.right_mps, wanted.right_mps),
        };
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: DiffDriveKinematics = DiffDriveKinematics {
        track_m: 0.5,
        max_wheel_speed_mps: 0.6,
        max_wheel_accel_mps2: 1.0,
    };

    #[test]
    fn twist_and_wheels_round_trip() {
        let twist = Twist2 {
            v_mps: 0.3,
            omega_radps: 0.4,
        };
        let back = BASE.twist_from_wheels(BASE.wheels_from_twist(twist));
        assert!((back.v_mps - 0.3).abs() < 1e-12 && (back.omega_radps - 0.4).abs() < 1e-12);
    }

    #[test]
    fn saturation_keeps_curvature() {
        let twist = Twist2 {
            v_mps: 1.0,
            omega_radps: 1.0,
        };
        let w = BASE.saturated_wheels(twist);
        assert!(w.right_mps <= 0.6 + 1e-12);
        let t = BASE.twist_from_wheels(w);
        assert!((t.omega_radps / t.v_mps - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rate_limiter_ramps() {
        let mut limiter = WheelRateLimiter::default();
        let want = WheelSpeeds {
            left_mps: 0.5,
            right_mps: -0.5,
        };
        let first = limiter.limit(want, &BASE, 0.1);
        assert!((first.left_mps - 0.1).abs() < 1e-12 && (first.right_mps + 0.1).abs() < 1e-12);
    }
}
