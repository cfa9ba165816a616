//! Planar points and rigid transforms (SE(2)), in metres and radians.

use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Neg, Sub};

/// Wraps an angle to (-π, π], radians.
pub fn normalize_angle(angle_rad: f64) -> f64 {
    let wrapped =
        (angle_rad + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if wrapped <= -std::f64::consts::PI {
        wrapped + std::f64::consts::TAU
    } else {
        wrapped
    }
}

/// A point or vector in the plane, metres. Serialised as `[x, y]`; reading refuses any
/// other number of coordinates (a third is an error, never silently dropped).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(into = "[f64; 2]")]
pub struct Point2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
}

impl<'de> Deserialize<'de> for Point2 {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_seq(Point2Visitor)
    }
}

struct Point2Visitor;

impl<'de> serde::de::Visitor<'de> for Point2Visitor {
    type Value = Point2;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a point [x, y] of two numbers, metres")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Point2, A::Error> {
        use serde::de::Error;
        let x = seq
            .next_element()?
            .ok_or_else(|| A::Error::invalid_length(0, &self))?;
        let y = seq
            .next_element()?
            .ok_or_else(|| A::Error::invalid_length(1, &self))?;
        let mut len = 2;
        while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
            len += 1;
        }
        if len != 2 {
            return Err(A::Error::invalid_length(len, &self));
        }
        Ok(Point2 { x, y })
    }
}

impl From<[f64; 2]> for Point2 {
    fn from([x, y]: [f64; 2]) -> Self {
        Self { x, y }
    }
}

impl From<Point2> for [f64; 2] {
    fn from(p: Point2) -> Self {
        [p.x, p.y]
    }
}

impl Point2 {
    /// The origin.
    pub const ZERO: Self = Self { x: 0.0, y: 0.0 };

    /// A point from its coordinates, metres.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The unit vector at `angle_rad` from +x.
    pub fn from_angle(angle_rad: f64) -> Self {
        let (sin, cos) = angle_rad.sin_cos();
        Self { x: cos, y: sin }
    }

    /// Dot product.
    pub fn dot(self, other: Self) -> f64 {
        self.x * other.x + self.y * other.y
    }

    /// z component of the 3D cross product.
    pub fn cross(self, other: Self) -> f64 {
        self.x * other.y - self.y * other.x
    }

    /// Euclidean length.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Distance to `other`, metres.
    pub fn distance(self, other: Self) -> f64 {
        (self - other).norm()
    }

    /// This vector scaled by `factor`.
    pub fn scale(self, factor: f64) -> Self {
        Self::new(self.x * factor, self.y * factor)
    }

    /// This vector rotated by +90° (counter-clockwise).
    pub fn perp(self) -> Self {
        Self::new(-self.y, self.x)
    }

    /// The unit vector along this one, or `None` for a (near) zero vector.
    pub fn normalized(self) -> Option<Self> {
        let n = self.norm();
        (n > 1e-12).then(|| self.scale(1.0 / n))
    }

    /// Angle from +x, radians.
    pub fn angle(self) -> f64 {
        self.y.atan2(self.x)
    }

    /// Whether both coordinates are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Add for Point2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}

impl Sub for Point2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}

impl Neg for Point2 {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

/// A rigid transform in the plane: `b` expressed in `a` for a value named `a_from_b`.
///
/// `x`, `y` in metres, `theta` in radians (counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// Translation x, metres.
    pub x: f64,
    /// Translation y, metres.
    pub y: f64,
    /// Rotation, radians, counter-clockwise.
    pub theta: f64,
}

impl Pose2 {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    /// A transform from translation (metres) and rotation (radians).
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// A transform from a translation and a rotation.
    pub fn from_parts(translation: Point2, theta: f64) -> Self {
        Self::new(translation.x, translation.y, theta)
    }

    /// The translation part.
    pub fn translation(&self) -> Point2 {
        Point2::new(self.x, self.y)
    }

    /// The unit x axis of the child frame, in the parent frame.
    pub fn x_axis(&self) -> Point2 {
        Point2::from_angle(self.theta)
    }

    /// Maps a point of the child frame into the parent frame.
    pub fn transform_point(&self, p: Point2) -> Point2 {
        self.transform_vector(p) + self.translation()
    }

    /// Rotates a vector of the child frame into the parent frame.
    pub fn transform_vector(&self, v: Point2) -> Point2 {
        let (s, c) = self.theta.sin_cos();
        Point2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }

    /// The inverse transform (`b_from_a` for `self = a_from_b`).
    pub fn inverse(&self) -> Self {
        let (s, c) = self.theta.sin_cos();
        Self::new(
            -(c * self.x + s * self.y),
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// Whether all components are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

impl Mul for Pose2 {
    type Output = Pose2;
    /// Composition: `a_from_b * b_from_c = a_from_c`.
    #[allow(clippy::suspicious_arithmetic_impl)] // rotations compose by adding angles
    fn mul(self, rhs: Pose2) -> Pose2 {
        let t = self.transform_point(rhs.translation());
        Pose2::new(t.x, t.y, normalize_angle(self.theta + rhs.theta))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_with_inverse_is_identity() {
        let a_from_b = Pose2::new(1.0, -2.0, 0.7);
        let id = a_from_b * a_from_b.inverse();
        assert!(id.x.abs() < 1e-12 && id.y.abs() < 1e-12 && id.theta.abs() < 1e-12);
    }

    #[test]
    fn transform_point_rotates_then_translates() {
        let a_from_b = Pose2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2);
        let p = a_from_b.transform_point(Point2::new(1.0, 0.0));
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn normalize_angle_wraps_into_half_open_interval() {
        assert!((normalize_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((normalize_angle(-0.5) + 0.5).abs() < 1e-12);
        assert!(normalize_angle(-std::f64::consts::PI) > 0.0);
    }
}
