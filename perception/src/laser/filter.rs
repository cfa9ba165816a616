//! Temporal filtering of keypoint estimates by their geometric median (seed 000 §6).

use doorsim_msgs::{DoorKeypoints, Point2};
use std::collections::VecDeque;

/// Iterations of Weiszfeld's algorithm at most.
const WEISZFELD_ITERATIONS: usize = 64;
/// Weiszfeld stops when a step is shorter than this, metres.
const WEISZFELD_TOLERANCE_M: f64 = 1e-6;

/// The geometric median of `points`: the point minimising the sum of Euclidean distances
/// (Weiszfeld's algorithm, started at the centroid). `None` for no points.
pub fn geometric_median(points: &[Point2]) -> Option<Point2> {
    let first = *points.first()?;
    let mut estimate = points
        .iter()
        .fold(Point2::ZERO, |acc, &p| acc + p)
        .scale(1.0 / points.len() as f64);
    for _ in 0..WEISZFELD_ITERATIONS {
        let (mut weighted, mut weights) = (Point2::ZERO, 0.0);
        for &p in points {
            let d = p.distance(estimate);
            if d < 1e-12 {
                // The estimate sits on a sample: Weiszfeld's weight is undefined there; a
                // sample is a valid median candidate, so stop.
                return Some(estimate);
            }
            weighted = weighted + p.scale(1.0 / d);
            weights += 1.0 / d;
        }
        let next = weighted.scale(1.0 / weights);
        let step = next.distance(estimate);
        estimate = next;
        if step < WEISZFELD_TOLERANCE_M {
            break;
        }
    }
    Some(if estimate.is_finite() {
        estimate
    } else {
        first
    })
}

/// A sliding window of the last `window` keypoint estimates, all in one fixed frame (the
/// map or the odometry frame, not a moving sensor frame), reduced to their per-keypoint
/// geometric median, and the median opening angle.
#[derive(Debug, Clone)]
pub struct GeometricMedianFilter {
    window: usize,
    history: VecDeque<(DoorKeypoints, f64)>,
    scratch: Vec<Point2>,
}

impl GeometricMedianFilter {
    /// A filter over the last `window` estimates (at least one).
    pub fn new(window: usize) -> Self {
        Self {
            window: window.max(1),
            history: VecDeque::with_capacity(window.max(1)),
            scratch: Vec::with_capacity(window.max(1)),
        }
    }

    /// Forgets every estimate.
    pub fn clear(&mut self) {
        self.history.clear();
    }

    /// Number of estimates held.
    pub fn len(&self) -> usize {
        self.history.len()
    }

    /// Whether no estimate is held.
    pub fn is_empty(&self) -> bool {
        self.history.is_empty()
    }

    /// Adds an estimate (keypoints in the filter's frame, opening angle in radians).
    pub fn push(&mut self, keypoints: DoorKeypoints, opening_angle_rad: f64) {
        if self.history.len() == self.window {
            self.history.pop_front();
        }
        self.history.push_back((keypoints, opening_angle_rad));
    }

    /// The filtered keypoints and opening angle, or `None` when empty.
    pub fn estimate(&mut self) -> Option<(DoorKeypoints, f64)> {
        let mut median_of = |pick: fn(&DoorKeypoints) -> Point2| {
            self.scratch.clear();
            self.scratch
                .extend(self.history.iter().map(|(k, _)| pick(k)));
            geometric_median(&self.scratch)
        };
        let keypoints = DoorKeypoints {
            hinge: median_of(|k| k.hinge)?,
            lock: median_of(|k| k.lock)?,
            corner: median_of(|k| k.corner)?,
        };
        let mut angles: Vec<f64> = self.history.iter().map(|(_, a)| *a).collect();
        angles.sort_by(f64::total_cmp);
        let angle = angles[angles.len() / 2];
        Some((keypoints, angle))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_a_square_with_one_outlier_stays_near_the_square() {
        let points = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(50.0, 50.0),
        ];
        let median = geometric_median(&points).unwrap();
        assert!(median.distance(Point2::new(0.5, 0.5)) < 0.45, "{median:?}");
        let mean = Point2::new(10.4, 10.4);
        assert!(median.distance(mean) > 9.0);
    }

    #[test]
    fn filter_rejects_a_single_jump_and_forgets_old_estimates() {
        let at = |x: f64| DoorKeypoints {
            hinge: Point2::new(x, 0.0),
            lock: Point2::new(x + 0.9, 0.0),
            corner: Point2::new(x + 0.9, 0.0),
        };
        let mut filter = GeometricMedianFilter::new(5);
        for x in [0.0, 0.001, -0.001, 0.3, 0.0] {
            filter.push(at(x), 0.0);
        }
        let (k, _) = filter.estimate().unwrap();
        assert!(k.hinge.x.abs() < 0.002, "{k:?}");
        for _ in 0..5 {
            filter.push(at(1.0), 0.1);
        }
        let (k, angle) = filter.estimate().unwrap();
        assert!((k.hinge.x - 1.0).abs() < 1e-9 && (angle - 0.1).abs() < 1e-12);
        assert_eq!(filter.len(), 5);
    }
}
