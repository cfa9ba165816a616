//! Beyond seed 001: the door's orientation from the motion of the robot.
//!
//! Seed 001 §3.4 freezes the orientation of the initial estimate, since a single view of
//! upright edges cannot fix it; an orientation error then rotates the estimate about the
//! door's centre (§3.4 item 3) and the robot approaches at that angle. But the robot
//! moves: every confirmed frame gives a bearing ray (odometry frame) to each edge of the
//! opening, and rays from positions metres apart intersect. The least-squares
//! intersection of each edge's rays places both edges, and the line through them is the
//! door's baseline. It is used once the rays of both edges span enough angle to be well
//! conditioned.

use doorsim_msgs::Point2;
use nalgebra::{Matrix2, Vector2};

/// One bearing ray in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where it starts (the camera), metres.
    pub origin: Point2,
    /// Its direction (unit).
    pub direction: Point2,
    /// Its weight (the hypothesis's probability).
    pub weight: f64,
}

/// The rays of one edge.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EdgeRays {
    rays: Vec<Ray>,
}

/// Most rays kept per edge (the oldest are dropped).
const MAX_RAYS: usize = 400;

impl EdgeRays {
    /// Adds a ray.
    pub fn push(&mut self, ray: Ray) {
        if self.rays.len() == MAX_RAYS {
            self.rays.remove(0);
        }
        self.rays.push(ray);
    }

    /// Number of rays.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// Largest angle between two rays' directions, radians.
    pub fn spread_rad(&self) -> f64 {
        let angles = self.rays.iter().map(|r| r.direction.angle());
        let (lo, hi) = angles.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(a), hi.max(a))
        });
        (hi - lo).max(0.0)
    }

    /// The robust intersection: the least-squares one of all rays, then again of the rays
    /// that pass within three times the median miss distance (at least
    /// [`MIN_INLIER_MISS_M`]) of it, metres; `None` when the rays are (nearly) parallel.
    pub fn intersection(&self) -> Option<Point2> {
        let first = least_squares(self.rays.iter())?;
        let miss = |r: &Ray| (first - r.origin).cross(r.direction).abs();
        let mut misses: Vec<f64> = self.rays.iter().map(miss).collect();
        misses.sort_by(f64::total_cmp);
        let median = misses.get(misses.len() / 2).copied().unwrap_or(0.0);
        let limit = (3.0 * median).max(MIN_INLIER_MISS_M);
        least_squares(self.rays.iter().filter(|r| miss(r) <= limit))
    }
}

/// Rays missing the first intersection by less than this always count as inliers, metres.
pub const MIN_INLIER_MISS_M: f64 = 0.01;

/// The weighted least-squares intersection: the point minimising `Σ wᵢ·(nᵢ·(X − Cᵢ))²`
/// over the rays' normals `nᵢ`, metres.
fn least_squares<'a>(rays: impl Iterator<Item = &'a Ray>) -> Option<Point2> {
    {
        let mut a = Matrix2::zeros();
        let mut b = Vector2::zeros();
        for r in rays {
            let d = Vector2::new(r.direction.x, r.direction.y);
            let projector = Matrix2::identity() - d * d.transpose();
            let c = Vector2::new(r.origin.x, r.origin.y);
            a += projector * r.weight;
            b += projector * c * r.weight;
        }
        let x = a.try_inverse()? * b;
        (x.x.is_finite() && x.y.is_finite()).then(|| Point2::new(x.x, x.y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_from_a_moving_camera_meet_at_the_edge() {
        let edge = Point2::new(0.4, 0.0);
        let mut rays = EdgeRays::default();
        for i in 0..10 {
            let origin = Point2::new(0.1 * i as f64 - 0.3, -4.0 + 0.25 * i as f64);
            let direction = (edge - origin).normalized().unwrap();
            rays.push(Ray {
                origin,
                direction,
                weight: 1.0 + i as f64,
            });
        }
        let at = rays.intersection().unwrap();
        assert!(at.distance(edge) < 1e-9, "{at:?}");
        assert!(rays.spread_rad() > 0.1);
    }

    #[test]
    fn parallel_rays_do_not_intersect() {
        let mut rays = EdgeRays::default();
        for y in [0.0, 1.0] {
            rays.push(Ray {
                origin: Point2::new(0.0, y),
                direction: Point2::new(0.0, 1.0),
                weight: 1.0,
            });
        }
        assert!(rays.intersection().is_none());
    }
}
