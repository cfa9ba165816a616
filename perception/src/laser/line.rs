//! Straight lines through 2D points: total-least-squares fits and the contiguous inlier
//! runs that seed 000 §5.1.2 calls "the longest line of points".

use doorsim_msgs::Point2;

/// An infinite line through `point` along the unit vector `direction`, in any 2D frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line2 {
    /// A point on the line, metres.
    pub point: Point2,
    /// Unit direction.
    pub direction: Point2,
}

impl Line2 {
    /// The line through `a` and `b`, or `None` when they coincide.
    pub fn through(a: Point2, b: Point2) -> Option<Self> {
        Some(Self {
            point: a,
            direction: (b - a).normalized()?,
        })
    }

    /// Signed distance of `p` from the line, positive on the left of `direction`, metres.
    pub fn offset(&self, p: Point2) -> f64 {
        (p - self.point).dot(self.direction.perp())
    }

    /// Coordinate of `p`'s foot along the line from `point`, metres.
    pub fn along(&self, p: Point2) -> f64 {
        (p - self.point).dot(self.direction)
    }

    /// The point at coordinate `s` along the line.
    pub fn at(&self, s: f64) -> Point2 {
        self.point + self.direction.scale(s)
    }

    /// The same line, pointing the other way.
    pub fn reversed(&self) -> Self {
        Self {
            point: self.point,
            direction: -self.direction,
        }
    }

    /// The same line with its reference point moved to the foot of `p`.
    pub fn anchored_at_foot_of(&self, p: Point2) -> Self {
        Self {
            point: self.at(self.along(p)),
            direction: self.direction,
        }
    }

    /// The total-least-squares line of `points` (the principal axis through the centroid),
    /// or `None` for fewer than two distinct points.
    pub fn fit(points: impl Iterator<Item = Point2> + Clone) -> Option<Self> {
        let (mut count, mut sum) = (0usize, Point2::ZERO);
        for p in points.clone() {
            count += 1;
            sum = sum + p;
        }
        if count < 2 {
            return None;
        }
        let centroid = sum.scale(1.0 / count as f64);
        let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
        for p in points {
            let d = p - centroid;
            sxx += d.x * d.x;
            syy += d.y * d.y;
            sxy += d.x * d.y;
        }
        if sxx + syy < 1e-18 {
            return None;
        }
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        Some(Self {
            point: centroid,
            direction: Point2::from_angle(angle),
        })
    }
}

/// A run of consecutive inliers of a line in scan order: indices into the point list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Index of the first inlier.
    pub first: usize,
    /// Index of the last inlier.
    pub last: usize,
    /// Number of inliers in the run.
    pub count: usize,
    /// Distance between the first and the last inlier, metres.
    pub length_m: f64,
}

/// The longest run of inliers (|offset| ≤ `tolerance_m`) of `line` among `points` taken
/// in scan order, where consecutive inliers are at most `max_gap_m` apart. Points off the
/// line between two inliers do not break a run. Points on one line seen from one origin
/// come in scan order sorted along the line, so no sort is needed.
pub fn longest_run(
    points: &[Point2],
    line: &Line2,
    tolerance_m: f64,
    max_gap_m: f64,
) -> Option<Run> {
    longest_run_in_scan(points, None, line, tolerance_m, max_gap_m)
}

/// [`longest_run`], where `beams` (each point's beam index) also joins inliers from
/// neighbouring beams however far apart: two adjacent rays that both end on the line saw
/// one unbroken surface, which at grazing incidence spaces its returns wider than
/// `max_gap_m` (a leaf seen nearly edge-on through its opening).
pub fn longest_run_in_scan(
    points: &[Point2],
    beams: Option<&[usize]>,
    line: &Line2,
    tolerance_m: f64,
    max_gap_m: f64,
) -> Option<Run> {
    let mut best: Option<Run> = None;
    let mut current: Option<Run> = None;
    let mut last = 0usize;
    let close = |run: Option<Run>, best: &mut Option<Run>| {
        if let Some(run) = run
            && best.is_none_or(|b| run.length_m > b.length_m)
        {
            *best = Some(run);
        }
    };
    let adjacent = |a: usize, b: usize| {
        beams.is_some_and(|beams| match (beams.get(a), beams.get(b)) {
            (Some(x), Some(y)) => x.abs_diff(*y) == 1 && b == a + 1,
            _ => false,
        })
    };
    for (k, &p) in points.iter().enumerate() {
        if line.offset(p).abs() > tolerance_m {
            continue;
        }
        current = match current {
            Some(mut run) if p.distance(points[last]) <= max_gap_m || adjacent(last, k) => {
                run.last = k;
                run.count += 1;
                run.length_m = p.distance(points[run.first]);
                Some(run)
            }
            other => {
                close(other, &mut best);
                Some(Run {
                    first: k,
                    last: k,
                    count: 1,
                    length_m: 0.0,
                })
            }
        };
        last = k;
    }
    close(current, &mut best);
    best
}

/// Running mean and variance (Welford), for seed 000 §5.1.2's incremental μ ± 3σ test.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunningStats {
    count: usize,
    mean: f64,
    m2: f64,
}

impl RunningStats {
    /// Adds one sample.
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        let delta = x - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (x - self.mean);
    }

    /// Number of samples.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Sample mean.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// Sample standard deviation (0 for fewer than two samples).
    pub fn std_dev(&self) -> f64 {
        if self.count < 2 {
            0.0
        } else {
            (self.m2 / (self.count - 1) as f64).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_a_sloped_line() {
        let points: Vec<Point2> = (0..10)
            .map(|k| Point2::new(f64::from(k) * 0.1, 0.5 + f64::from(k) * 0.05))
            .collect();
        let line = Line2::fit(points.iter().copied()).unwrap();
        assert!((line.direction.y / line.direction.x - 0.5).abs() < 1e-9);
        assert!(line.offset(Point2::new(0.0, 0.5)).abs() < 1e-9);
    }

    #[test]
    fn run_ignores_outliers_inside_but_stops_at_a_wide_gap() {
        let mut points: Vec<Point2> = (0..10)
            .map(|k| Point2::new(f64::from(k) * 0.02, 0.0))
            .collect();
        points.insert(5, Point2::new(0.09, 0.3));
        points.extend((0..3).map(|k| Point2::new(1.0 + f64::from(k) * 0.02, 0.0)));
        let line = Line2::through(Point2::ZERO, Point2::new(1.0, 0.0)).unwrap();
        let run = longest_run(&points, &line, 0.01, 0.05).unwrap();
        assert_eq!((run.first, run.last, run.count), (0, 10, 10));
        assert!((run.length_m - 0.18).abs() < 1e-12);
    }

    #[test]
    fn running_stats_match_the_closed_form() {
        let mut stats = RunningStats::default();
        for x in [1.0, 2.0, 3.0, 4.0] {
            stats.push(x);
        }
        assert!((stats.mean() - 2.5).abs() < 1e-12);
        assert!((stats.std_dev() - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
