//! Velocity commands for a differential-drive base.

use serde::{Deserialize, Serialize};

/// A planar body twist in the base frame: forward speed (m/s) and yaw rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist2 {
    /// Forward speed along base +x, metres per second.
    pub v_mps: f64,
    /// Yaw rate about base +z, radians per second.
    pub omega_radps: f64,
}

/// Wheel rim speeds of a differential-drive base, metres per second (positive drives forward).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelSpeeds {
    /// Left wheel rim speed, m/s.
    pub left_mps: f64,
    /// Right wheel rim speed, m/s.
    pub right_mps: f64,
}
