//! A planar LiDAR that casts every beam of a scan against the live collider shapes.
//!
//! Rather than one query-pipeline ray cast per beam, a scan gathers each shape once,
//! moves it into the laser frame, keeps the edges that face the sensor, and tests each
//! edge only against the beams inside its angular interval. The cost is then about
//! (shapes) + (beams × depth complexity), independent of the number of shapes a beam misses.

use crate::convert::from_pose;
use crate::spec::{LidarSpec, MountSpec};
use crate::world::{Sim, Surface, SurfaceKind};
use doorsim_msgs::{BeamLabel, LaserScan, Point2, Pose2};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::{PI, TAU};

/// A simulated 2D LiDAR mounted on the robot base.
#[derive(Debug, Clone)]
pub struct Lidar {
    spec: LidarSpec,
    base_from_laser: Pose2,
    angle_min: f64,
    angle_increment: f64,
    /// Beam unit directions in the laser frame.
    directions: Vec<Point2>,
    best_range: Vec<f64>,
    best_label: Vec<BeamLabel>,
}

impl Lidar {
    /// A LiDAR of `spec` mounted at `mount` (`base_from_laser`).
    pub fn new(spec: LidarSpec, mount: MountSpec) -> Self {
        let n = spec.beam_count();
        let angle_min = spec.angle_min_rad();
        let angle_increment = spec.angle_increment_rad();
        let directions = (0..n)
            .map(|i| Point2::from_angle(angle_min + i as f64 * angle_increment))
            .collect();
        Self {
            spec,
            base_from_laser: mount.base_from_sensor(),
            angle_min,
            angle_increment,
            directions,
            best_range: vec![f64::INFINITY; n],
            best_label: vec![BeamLabel::Nothing; n],
        }
    }

    /// The sensor's parameters.
    pub fn spec(&self) -> &LidarSpec {
        &self.spec
    }

    /// `base_from_laser`: the mount pose.
    pub fn base_from_laser(&self) -> Pose2 {
        self.base_from_laser
    }

    /// Time between scans, seconds.
    pub fn period_s(&self) -> f64 {
        1.0 / self.spec.rate_hz
    }

    /// Takes one scan of the live world from the robot's current true pose.
    /// Range noise is Gaussian; averaging `k` scans divides its deviation by √k, which is
    /// exactly the distribution of the mean of `k` independent readings of a static scene.
    pub fn scan<R: Rng + ?Sized>(&mut self, sim: &Sim, rng: &mut R) -> LaserScan {
        let map_from_laser = sim.robot_pose() * self.base_from_laser;
        self.cast(sim, map_from_laser);
        let sigma = self.spec.noise_std_m / f64::from(self.spec.average_scans.max(1)).sqrt();
        let ranges = self
            .best_range
            .iter()
            .map(|&range| {
                if !range.is_finite() {
                    return f32::INFINITY;
                }
                let noisy = if sigma > 0.0 {
                    let n: f64 = StandardNormal.sample(rng);
                    range + sigma * n
                } else {
                    range
                };
                if noisy > self.spec.range_max_m {
                    f32::INFINITY
                } else if noisy < self.spec.range_min_m {
                    f32::NEG_INFINITY
                } else {
                    noisy as f32
                }
            })
            .collect();
        LaserScan {
            stamp_s: sim.time_s(),
            angle_min: self.angle_min,
            angle_increment: self.angle_increment,
            range_min: self.spec.range_min_m,
            range_max: self.spec.range_max_m,
            ranges,
            labels: self.best_label.clone(),
        }
    }

    /// Noise-free first-hit ranges (metres) and labels of every beam from `map_from_laser`.
    fn cast(&mut self, sim: &Sim, map_from_laser: Pose2) {
        self.best_range.fill(f64::INFINITY);
        self.best_label.fill(BeamLabel::Nothing);
        let laser_from_map = map_from_laser.inverse();
        let range_max = self.spec.range_max_m;
        for (collider, surface) in sim.sensed_colliders() {
            let label = beam_label(surface);
            let laser_from_shape = laser_from_map * from_pose(collider.position());
            let shape = collider.shape();
            if let Some(cuboid) = shape.as_cuboid() {
                let (hx, hy) = (
                    f64::from(cuboid.half_extents.x),
                    f64::from(cuboid.half_extents.y),
                );
                let center = laser_from_shape.translation();
                if center.norm() - hx.hypot(hy) > range_max {
                    continue;
                }
                // Counter-clockwise corners; the outward normal of edge k is its right normal.
                let corners = [
                    Point2::new(hx, hy),
                    Point2::new(-hx, hy),
                    Point2::new(-hx, -hy),
                    Point2::new(hx, -hy),
                ]
                .map(|c| laser_from_shape.transform_point(c));
                for k in 0..4 {
                    let (p0, p1) = (corners[k], corners[(k + 1) % 4]);
                    let edge = p1 - p0;
                    let outward = Point2::new(edge.y, -edge.x);
                    if p0.dot(outward) < 0.0 {
                        self.cast_segment(p0, p1, label);
                    }
                }
            } else if let Some(ball) = shape.as_ball() {
                let center = laser_from_shape.translation();
                let radius = f64::from(ball.radius);
                if center.norm() - radius <= range_max {
                    self.cast_circle(center, radius, label);
                }
            }
        }
    }

    /// Beam index range covering the angle interval `[lo, hi]` (radians, within [-π, π]).
    fn beams_between(&self, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let n = self.directions.len() as f64;
        let first = ((lo - self.angle_min) / self.angle_increment - 1e-9)
            .ceil()
            .max(0.0);
        let last = ((hi - self.angle_min) / self.angle_increment + 1e-9)
            .floor()
            .min(n - 1.0);
        if last < first {
            return 0..0;
        }
        (first as usize)..(last as usize + 1)
    }

    /// Calls `f` for the beam ranges covering the angular interval from `a` to `b`
    /// (radians, the shorter way round).
    fn for_interval(
        &mut self,
        a: f64,
        b: f64,
        mut f: impl FnMut(&mut Self, std::ops::Range<usize>),
    ) {
        let (lo, hi) = (a.min(b), a.max(b));
        if hi - lo <= PI {
            let r = self.beams_between(lo, hi);
            f(self, r);
        } else {
            // The interval crosses ±π behind the sensor.
            let r1 = self.beams_between(hi, PI);
            let r2 = self.beams_between(-PI, lo);
            f(self, r1);
            f(self, r2);
        }
    }

    fn cast_segment(&mut self, p0: Point2, p1: Point2, label: BeamLabel) {
        let edge = p1 - p0;
        let numerator = p0.cross(edge);
        self.for_interval(p0.angle(), p1.angle(), |lidar, beams| {
            for i in beams {
                let d = lidar.directions[i];
                let denominator = d.cross(edge);
                if denominator.abs() < 1e-15 {
                    continue;
                }
                let t = numerator / denominator;
                if t > 0.0 && t < lidar.best_range[i] {
                    lidar.best_range[i] = t;
                    lidar.best_label[i] = label;
                }
            }
        });
    }

    fn cast_circle(&mut self, center: Point2, radius: f64, label: BeamLabel) {
        let distance = center.norm();
        if distance <= radius {
            return;
        }
        let half = (radius / distance).asin();
        let phi = center.angle();
        let (mut lo, mut hi) = (phi - half, phi + half);
        if lo < -PI {
            lo += TAU;
        }
        if hi > PI {
            hi -= TAU;
        }
        let c2 = center.dot(center) - radius * radius;
        self.for_interval(lo, hi, |lidar, beams| {
            for i in beams {
                let b = lidar.directions[i].dot(center);
                let disc = b * b - c2;
                if disc < 0.0 {
                    continue;
                }
                let t = b - disc.sqrt();
                if t > 0.0 && t < lidar.best_range[i] {
                    lidar.best_range[i] = t;
                    lidar.best_label[i] = label;
                }
            }
        });
    }
}

fn beam_label(surface: Surface) -> BeamLabel {
    match surface.kind {
        SurfaceKind::Wall => BeamLabel::Wall,
        SurfaceKind::Frame => BeamLabel::Frame,
        SurfaceKind::DoorLeaf => BeamLabel::DoorLeaf,
        SurfaceKind::Obstacle | SurfaceKind::Robot | SurfaceKind::Person => BeamLabel::Obstacle,
    }
}
