//! Differential-drive actuation: wheel-speed commands with speed and acceleration limits,
//! turned into traction-limited forces on the rapier body so the robot can push a leaf
//! and stalls against a wall like a real base.

use crate::spec::RobotSpec;
use doorsim_msgs::{Twist2, WheelSpeeds};
use rapier2d::prelude::RigidBody;

/// Standard gravity, m/s².
const GRAVITY_MPS2: f64 = 9.81;

/// The drive train state of one robot.
#[derive(Debug, Clone)]
pub(crate) struct DiffDrive {
    spec: RobotSpec,
    commanded: WheelSpeeds,
    wheels: WheelSpeeds,
}

impl DiffDrive {
    pub(crate) fn new(spec: RobotSpec) -> Self {
        Self {
            spec,
            commanded: WheelSpeeds::default(),
            wheels: WheelSpeeds::default(),
        }
    }

    pub(crate) fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// Sets the wheel-speed set point, m/s; clamped to the maximum wheel speed.
    pub(crate) fn command(&mut self, wheels: WheelSpeeds) {
        let max = self.spec.max_wheel_speed_mps;
        let clamp = |v: f64| {
            if v.is_finite() {
                v.clamp(-max, max)
            } else {
                0.0
            }
        };
        self.commanded = WheelSpeeds {
            left_mps: clamp(wheels.left_mps),
            right_mps: clamp(wheels.right_mps),
        };
    }

    /// The wheel speeds the motors currently turn at, m/s.
    pub(crate) fn wheels(&self) -> WheelSpeeds {
        self.wheels
    }

    /// Advances the wheels towards the set point (acceleration-limited) and sets the
    /// body's drive force and torque for the coming step of `dt_s` seconds.
    pub(crate) fn actuate(&mut self, body: &mut RigidBody, dt_s: f64) {
        let dv = self.spec.max_wheel_accel_mps2 * dt_s;
        let ramp = |current: f64, target: f64| current + (target - current).clamp(-dv, dv);
        self.wheels = WheelSpeeds {
            left_mps: ramp(self.wheels.left_mps, self.commanded.left_mps),
            right_mps: ramp(self.wheels.right_mps, self.commanded.right_mps),
        };
        let wanted = Twist2 {
            v_mps: 0.5 * (self.wheels.left_mps + self.wheels.right_mps),
            omega_radps: (self.wheels.right_mps - self.wheels.left_mps) / self.spec.track_m,
        };

        let heading = f64::from(body.rotation().angle());
        let (sin, cos) = heading.sin_cos();
        let linvel = body.linvel();
        let (vx, vy) = (f64::from(linvel.x), f64::from(linvel.y));
        let v_forward = cos * vx + sin * vy;
        let v_lateral = -sin * vx + cos * vy;
        let omega = f64::from(body.angvel());

        let mass = f64::from(body.mass());
        let inertia = f64::from(body.mass_properties().effective_angular_inertia());
        let max_force = self.spec.traction * mass * GRAVITY_MPS2;
        let max_torque = max_force * 0.5 * self.spec.track_m;
        let force_forward = (mass * (wanted.v_mps - v_forward) / dt_s).clamp(-max_force, max_force);
        // Wheels do not slide sideways until the tyres' friction is exceeded.
        let force_lateral = (-mass * v_lateral / dt_s).clamp(-max_force, max_force);
        let torque = (inertia * (wanted.omega_radps - omega) / dt_s).clamp(-max_torque, max_torque);

        let fx = cos * force_forward - sin * force_lateral;
        let fy = sin * force_forward + cos * force_lateral;
        body.reset_forces(true);
        body.reset_torques(true);
        body.add_force(rapier2d::math::Vector::new(fx as f32, fy as f32), true);
        body.add_torque(torque as f32, true);
    }
}
