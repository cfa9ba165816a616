//! The one place where doorsim's f64 message types meet rapier's f32 glam types.

use doorsim_msgs::{Point2, Pose2};
use rapier2d::math::{Pose, Rotation, Vector};

/// Message point (f64, metres) to a rapier vector.
pub(crate) fn to_vector(p: Point2) -> Vector {
    Vector::new(p.x as f32, p.y as f32)
}

/// Rapier vector to a message point (f64, metres).
pub(crate) fn from_vector(v: Vector) -> Point2 {
    Point2::new(f64::from(v.x), f64::from(v.y))
}

/// Message pose to a rapier pose.
pub(crate) fn to_pose(p: Pose2) -> Pose {
    Pose::from_parts(
        Vector::new(p.x as f32, p.y as f32),
        Rotation::new(p.theta as f32),
    )
}

/// Rapier pose to a message pose.
pub(crate) fn from_pose(p: &Pose) -> Pose2 {
    Pose2::new(
        f64::from(p.translation.x),
        f64::from(p.translation.y),
        f64::from(p.rotation.angle()),
    )
}
