//! A ring of ultrasonic range sensors on the live world (seed 001 §4: the Nomad 200's 16
//! Polaroid transducers).
//!
//! Each firing transducer casts a fan of rays across its beam cone against the collider
//! shapes. A ray's first hit echoes only if the surface faces it within the specular
//! threshold (a smooth surface at a grazing angle reflects the pulse away), or, when
//! enabled, if the hit is at a box corner (corners scatter). The transducer reads the
//! nearest echo of its fan (the first echo to come back), with seeded Gaussian noise.
//! Transducers fire group by group, one group per [`SimSonar::fire`].

use crate::convert::{from_vector, to_vector};
use crate::world::Sim;
use doorsim_msgs::{Point2, Pose2, SonarReading, SonarSpec, SonarSpecError};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier2d::parry::query::Ray;
use rapier2d::prelude::Collider;
use serde::{Deserialize, Serialize};

/// How the simulated ring departs from its ideal spec: noise, ray sampling, corners.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SonarModel {
    /// Standard deviation of the Gaussian range noise, metres.
    pub noise_std_m: f64,
    /// Rays cast across each beam cone, evenly from one edge to the other (at least 1:
    /// one ray along the axis).
    pub rays_per_beam: usize,
    /// A hit within this distance (metres) of a box corner echoes at any incidence; 0
    /// turns corner echoes off. Boxes abutting one another (a wall piece meeting a frame)
    /// have corners on a flat face too, so keep it small.
    pub corner_radius_m: f64,
}

impl Default for SonarModel {
    /// 1 cm noise, 9 rays per beam, no corner echoes.
    fn default() -> Self {
        Self {
            noise_std_m: 0.01,
            rays_per_beam: 9,
            corner_radius_m: 0.0,
        }
    }
}

/// A simulated ring of ultrasonic transducers on the robot base (seed 001 §4).
#[derive(Debug, Clone)]
pub struct SimSonar {
    spec: SonarSpec,
    model: SonarModel,
    /// Ray directions relative to a beam axis, radians, one edge to the other.
    ray_offsets_rad: Vec<f64>,
    next_group: usize,
    reading: SonarReading,
}

/// A ray's first hit: distance along it (metres), and whether it echoes.
struct Hit {
    distance_m: f64,
    echoes: bool,
}

impl SimSonar {
    /// A ring of `spec` simulated per `model`; fails when the spec does not
    /// [check](SonarSpec::check).
    pub fn new(spec: SonarSpec, model: SonarModel) -> Result<Self, SonarSpecError> {
        spec.check()?;
        let n = model.rays_per_beam.max(1);
        let half = 0.5 * spec.beam_cone_rad;
        let ray_offsets_rad = if n == 1 {
            vec![0.0]
        } else {
            (0..n)
                .map(|k| -half + spec.beam_cone_rad * k as f64 / (n - 1) as f64)
                .collect()
        };
        Ok(Self {
            reading: SonarReading::unfired(&spec),
            spec,
            model,
            ray_offsets_rad,
            next_group: 0,
        })
    }

    /// The ring's parameters.
    pub fn spec(&self) -> &SonarSpec {
        &self.spec
    }

    /// Time between firings (one group each), seconds.
    pub fn period_s(&self) -> f64 {
        self.spec.group_period_s
    }

    /// Index into the spec's firing groups of the group the next [`Self::fire`] fires.
    pub fn next_group(&self) -> usize {
        self.next_group
    }

    /// The latest range of every transducer, without firing.
    pub fn reading(&self) -> &SonarReading {
        &self.reading
    }

    /// Fires the next group from the robot's current true pose at the sim's time and
    /// returns the latest reading. With noise on, draws one standard normal per fired
    /// transducer (echo or not), so the stream advances the same in every world.
    pub fn fire<R: Rng + ?Sized>(&mut self, sim: &Sim, rng: &mut R) -> SonarReading {
        let group = self.next_group % self.spec.firing_groups.len().max(1);
        let members = self
            .spec
            .firing_groups
            .get(group)
            .cloned()
            .unwrap_or_default();
        let map_from_base = sim.robot_pose();
        for index in members {
            let true_range = self.echo_range_m(sim, map_from_base, index);
            let noise = self.noise_sample(rng);
            self.reading.ranges_m[index] = self.measured(true_range, noise);
            self.reading.stamps_s[index] = Some(sim.time_s());
        }
        self.reading.stamp_s = sim.time_s();
        self.next_group = (group + 1) % self.spec.firing_groups.len().max(1);
        self.reading.clone()
    }

    /// Noise-free distance (metres) from transducer `index` to the nearest echoing
    /// surface in its cone, with the base at `map_from_base`; `+inf` when none is within
    /// `range_max_m` (or `index` is not on the ring).
    pub fn echo_range_m(&self, sim: &Sim, map_from_base: Pose2, index: usize) -> f64 {
        if index >= self.spec.transducer_count {
            return f64::INFINITY;
        }
        let map_from_sonar = map_from_base * self.spec.base_from_sonar(index);
        let origin = map_from_sonar.translation();
        self.ray_offsets_rad
            .iter()
            .filter_map(|offset| {
                let direction = Point2::from_angle(map_from_sonar.theta + offset);
                self.first_hit(sim, origin, direction)
            })
            .filter(|hit| hit.echoes)
            .map(|hit| hit.distance_m)
            .fold(f64::INFINITY, f64::min)
    }

    /// The first surface the ray from `origin` along unit `direction` (map frame) meets
    /// within `range_max_m`, and whether it sends an echo back.
    fn first_hit(&self, sim: &Sim, origin: Point2, direction: Point2) -> Option<Hit> {
        let ray = Ray::new(to_vector(origin), to_vector(direction));
        let max = self.spec.range_max_m as f32;
        let (collider, hit) = sim
            .sensed_colliders()
            .filter_map(|(c, _)| {
                c.shape()
                    .cast_ray_and_get_normal(c.position(), &ray, max, true)
                    .map(|hit| (c, hit))
            })
            .min_by(|a, b| a.1.time_of_impact.total_cmp(&b.1.time_of_impact))?;
        let distance_m = f64::from(hit.time_of_impact);
        let normal = from_vector(hit.normal);
        let cos_incidence = -direction.dot(normal);
        let facing = cos_incidence >= self.spec.specular_threshold_rad.cos();
        let point = origin + direction.scale(distance_m);
        let echoes = distance_m <= 0.0 || facing || self.is_corner(collider, point);
        Some(Hit { distance_m, echoes })
    }

    /// Whether `point_in_map` lies within the corner radius of a corner of `collider`'s box.
    fn is_corner(&self, collider: &Collider, point_in_map: Point2) -> bool {
        let r = self.model.corner_radius_m;
        let Some(cuboid) = collider.shape().as_cuboid() else {
            return false;
        };
        if r <= 0.0 {
            return false;
        }
        let map_from_shape = crate::convert::from_pose(collider.position());
        let local = map_from_shape.inverse().transform_point(point_in_map);
        let (hx, hy) = (
            f64::from(cuboid.half_extents.x),
            f64::from(cuboid.half_extents.y),
        );
        local.x.abs() >= hx - r && local.y.abs() >= hy - r
    }

    /// One standard normal draw scaled by the noise deviation, metres (0 with no noise,
    /// drawing nothing).
    fn noise_sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if self.model.noise_std_m > 0.0 {
            let n: f64 = StandardNormal.sample(rng);
            self.model.noise_std_m * n
        } else {
            0.0
        }
    }

    /// The reported range for a true range and a noise sample, metres: `+inf` past
    /// `range_max_m`, at least `range_min_m`.
    fn measured(&self, true_range_m: f64, noise_m: f64) -> f64 {
        if !true_range_m.is_finite() {
            return f64::INFINITY;
        }
        let noisy = true_range_m + noise_m;
        if noisy > self.spec.range_max_m {
            f64::INFINITY
        } else {
            // A float32 value, as `sensor_msgs/Range` carries it (0.1 µm steps at 1 m, far
            // under any sonar's resolution): a ROS 2 bag of the trial holds it exactly.
            f64::from(noisy.max(self.spec.range_min_m) as f32)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{Footprint, RobotSpec, WallSpec, WorldSpec};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const RING_M: f64 = 0.23;

    fn robot() -> RobotSpec {
        RobotSpec {
            footprint: Footprint::Circle { radius_m: 0.25 },
            mass_kg: 60.0,
            track_m: 0.5,
            max_wheel_speed_mps: 0.6,
            max_wheel_accel_mps2: 1.0,
            traction: 0.8,
        }
    }

    /// A sim with one long straight wall whose near face is the line x = `face_x`, and the
    /// robot at `map_from_base`.
    fn wall_sim(face_x: f64, map_from_base: Pose2) -> Sim {
        let world = WorldSpec {
            walls: vec![WallSpec {
                points: vec![
                    Point2::new(face_x + 0.05, -20.0),
                    Point2::new(face_x + 0.05, 20.0),
                ],
                thickness_m: 0.1,
                closed: false,
            }],
            ..WorldSpec::default()
        };
        Sim::new(&world, &robot(), map_from_base, 0.01).unwrap()
    }

    fn sonar(noise_std_m: f64) -> SimSonar {
        let model = SonarModel {
            noise_std_m,
            ..SonarModel::default()
        };
        SimSonar::new(SonarSpec::nomad200(), model).unwrap()
    }

    /// Perpendicular distance from transducer 0 to the wall x = `face_x` when the base at
    /// the origin is turned by `yaw` (its axis then makes the angle |yaw| with the wall
    /// normal).
    fn perpendicular_m(face_x: f64, yaw: f64) -> f64 {
        face_x - RING_M * yaw.cos()
    }

    #[test]
    fn facing_a_wall_reads_its_distance_less_the_ring_radius() {
        let sim = wall_sim(2.0, Pose2::IDENTITY);
        let exact = sonar(0.0).echo_range_m(&sim, Pose2::IDENTITY, 0);
        assert!((exact - (2.0 - RING_M)).abs() < 1e-5, "{exact}");
        let mut noisy = sonar(0.01);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let reading = noisy.fire(&sim, &mut rng);
        assert!((reading.ranges_m[0] - (2.0 - RING_M)).abs() < 0.04);
        assert_eq!(reading.stamps_s[0], Some(0.0));
        assert_eq!(reading.stamps_s[1], None);
    }

    /// The wall's normal makes the angle α with the beam axis. A ray at angle φ from the
    /// axis meets the wall at d / cos(α − φ) with incidence |α − φ|, d the perpendicular
    /// distance. The nearest point of the wall in the cone |φ| ≤ h is the foot of the
    /// perpendicular (range d) while α ≤ h, else on the cone's edge φ = h: range
    /// d / cos(α − h), incidence α − h, an echo only while α − h is below the threshold.
    #[test]
    fn an_oblique_wall_echoes_from_the_nearest_point_in_the_cone() {
        let spec = SonarSpec::nomad200();
        let h = 0.5 * spec.beam_cone_rad;
        for alpha in [0.1, h + 0.05, h + spec.specular_threshold_rad - 0.01] {
            let pose = Pose2::new(0.0, 0.0, -alpha);
            let sim = wall_sim(2.0, pose);
            let d = perpendicular_m(2.0, alpha);
            let expected = if alpha <= h { d } else { d / (alpha - h).cos() };
            let range = sonar(0.0).echo_range_m(&sim, pose, 0);
            // Inside the cone the nearest ray is within half a ray spacing of the normal.
            let spacing = spec.beam_cone_rad / 8.0;
            let tolerance = d * (1.0 / (0.5 * spacing).cos() - 1.0) + 1e-5;
            assert!(
                (range - expected).abs() <= tolerance,
                "α {alpha}: {range} vs {expected}"
            );
        }
    }

    #[test]
    fn beyond_the_specular_threshold_a_smooth_wall_is_silent() {
        let spec = SonarSpec::nomad200();
        let alpha = 0.5 * spec.beam_cone_rad + spec.specular_threshold_rad + 0.02;
        let pose = Pose2::new(0.0, 0.0, -alpha);
        let sim = wall_sim(2.0, pose);
        assert_eq!(
            sonar(0.0).echo_range_m(&sim, pose, 0),
            f64::INFINITY,
            "grazing wall echoed"
        );
        // A corner-echo model hears the same wall only at a box corner, not on its face.
        let model = SonarModel {
            corner_radius_m: 0.02,
            ..SonarModel::default()
        };
        let corners = SimSonar::new(spec, model).unwrap();
        assert_eq!(corners.echo_range_m(&sim, pose, 0), f64::INFINITY);
    }

    #[test]
    fn a_corner_echoes_at_any_incidence_when_corner_echoes_are_on() {
        // A wall face x = 2.0 from y = 1.0 on; the beam, turned 0.55 rad left, sees its
        // face only beyond the specular threshold but has the free end's corner in its cone.
        let world = WorldSpec {
            walls: vec![WallSpec {
                points: vec![Point2::new(2.05, 1.0), Point2::new(2.05, 20.0)],
                thickness_m: 0.1,
                closed: false,
            }],
            ..WorldSpec::default()
        };
        let pose = Pose2::new(0.0, 0.0, 0.55);
        let sim = Sim::new(&world, &robot(), pose, 0.01).unwrap();
        assert_eq!(sonar(0.0).echo_range_m(&sim, pose, 0), f64::INFINITY);
        let model = SonarModel {
            noise_std_m: 0.0,
            corner_radius_m: 0.1,
            ..SonarModel::default()
        };
        let corners = SimSonar::new(SonarSpec::nomad200(), model).unwrap();
        let range = corners.echo_range_m(&sim, pose, 0);
        let corner = Point2::new(2.0, 1.0).distance(pose.transform_point(Point2::new(RING_M, 0.0)));
        assert!(
            (range - corner).abs() < 0.1,
            "{range} vs corner at {corner}"
        );
    }

    #[test]
    fn nothing_within_max_range_reads_infinity() {
        let sim = wall_sim(7.0, Pose2::IDENTITY);
        let mut ring = sonar(0.01);
        let reading = ring.fire(&sim, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(reading.ranges_m[0], f64::INFINITY);
        let near = wall_sim(5.9, Pose2::IDENTITY);
        assert!(
            sonar(0.0)
                .echo_range_m(&near, Pose2::IDENTITY, 0)
                .is_finite()
        );
    }

    #[test]
    fn groups_fire_in_order_and_never_fire_neighbours_together() {
        let sim = wall_sim(2.0, Pose2::IDENTITY);
        let mut ring = sonar(0.0);
        let spec = ring.spec().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut fired_before = [false; 16];
        for step in 0..4 {
            assert_eq!(ring.next_group(), step);
            let reading = ring.fire(&sim, &mut rng);
            let fired: Vec<usize> = (0..16)
                .filter(|&i| reading.stamps_s[i].is_some() && !fired_before[i])
                .collect();
            assert_eq!(fired, spec.firing_groups[step]);
            for (k, &a) in fired.iter().enumerate() {
                for &b in &fired[k + 1..] {
                    assert!(spec.ring_separation(a, b) > 1, "{a} and {b} fired together");
                }
            }
            for i in fired {
                fired_before[i] = true;
            }
        }
        assert!(fired_before.iter().all(|&f| f));
        assert_eq!(ring.next_group(), 0);
    }

    #[test]
    fn the_same_world_pose_and_stream_give_the_same_reading() {
        let pose = Pose2::new(0.0, 0.3, 0.2);
        let sim = wall_sim(1.5, pose);
        let run = || {
            let mut ring = sonar(0.02);
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            (0..4).map(|_| ring.fire(&sim, &mut rng)).last()
        };
        assert_eq!(run(), run());
    }
}
