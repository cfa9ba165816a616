//! A ring of ultrasonic range sensors (seed 001 §4: the Nomad 200's 16 Polaroid
//! transducers) and the readings it gives.
//!
//! Frames: transducer `i` has its own frame `sonar_i` (x along the beam axis, y left), at
//! `base_from_sonar[i]` on the base (REP-103, metres and radians). Ranges are metres along
//! the beam from the transducer face; the echo may come from anywhere inside the beam
//! cone, so a range says "the nearest reflecting surface in the cone is this far", not
//! where in the cone it is.

use crate::{Point2, Pose2};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Why a [`SonarSpec`] is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SonarSpecError {
    /// A length, angle or period is out of its range.
    #[error("sonar spec: {0}")]
    Invalid(&'static str),
    /// A firing group names a transducer the ring does not have.
    #[error("sonar spec: firing group {group} names transducer {index} of {count}")]
    UnknownTransducer {
        /// Index of the group in `firing_groups`.
        group: usize,
        /// The transducer index it names.
        index: usize,
        /// Number of transducers on the ring.
        count: usize,
    },
    /// A transducer is in no group or in more than one.
    #[error("sonar spec: transducer {index} fires {times} times per cycle (must be once)")]
    NotFiredOnce {
        /// The transducer index.
        index: usize,
        /// How many groups name it.
        times: usize,
    },
    /// Two transducers within cross-talk reach would fire together.
    #[error("sonar spec: transducers {a} and {b} fire together within cross-talk reach")]
    CrossTalk {
        /// One transducer of the pair.
        a: usize,
        /// The other.
        b: usize,
    },
}

/// A ring of ultrasonic transducers in the base's horizontal plane (seed 001 §4).
///
/// Transducer `i` sits on a circle of `ring_radius_m` about the base origin at bearing
/// `i · 2π / transducer_count` (radians, counter-clockwise from base +x; transducer 0
/// looks forward) and looks radially outwards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SonarSpec {
    /// Number of transducers around the ring.
    pub transducer_count: usize,
    /// Radius of the ring about the base origin, metres.
    pub ring_radius_m: f64,
    /// Full opening angle of each beam's cone, radians.
    pub beam_cone_rad: f64,
    /// Nearest measurable range, metres (the blanking time after the transducer rings).
    /// A closer echo reads as this range.
    pub range_min_m: f64,
    /// Farthest measurable range, metres; no echo within it reads as `+inf`.
    pub range_max_m: f64,
    /// Incidence angle (between the ray and the surface normal, radians) beyond which a
    /// smooth surface reflects the pulse away and returns no echo (specular reflection).
    pub specular_threshold_rad: f64,
    /// Transducers up to this many places apart around the ring hear each other's echoes
    /// (cross-talk): no firing group holds two such.
    pub crosstalk_reach: usize,
    /// Transducer indices fired together, in firing order; each transducer once per cycle.
    pub firing_groups: Vec<Vec<usize>>,
    /// Time one group takes (fire and listen), seconds; a full ring takes
    /// `firing_groups.len()` periods.
    pub group_period_s: f64,
}

impl SonarSpec {
    /// A Nomad 200's ring as seed 001 §4 used it: 16 Polaroid 6500-series transducers on
    /// the turret (ring radius ≈ 0.23 m), 25° beams, 0.15–6.0 m, smooth surfaces silent
    /// beyond 10° of incidence (so a wall is heard while its normal is within
    /// 12.5° + 10° = 22.5° — one ring spacing — of a beam axis). Four groups
    /// `{0,4,8,12}, {1,5,9,13}, …` keep simultaneous transducers 90° apart; each group gets
    /// 40 ms (the 35 ms round trip of sound to 6 m and back, plus margin), 160 ms per ring.
    pub fn nomad200() -> Self {
        Self {
            transducer_count: 16,
            ring_radius_m: 0.23,
            beam_cone_rad: 25f64.to_radians(),
            range_min_m: 0.15,
            range_max_m: 6.0,
            specular_threshold_rad: 10f64.to_radians(),
            crosstalk_reach: 3,
            firing_groups: Self::interleaved_groups(16, 4),
            group_period_s: 0.04,
        }
    }

    /// `group_count` groups of transducers spaced `group_count` apart around a ring of
    /// `count`: `{0, g, 2g, …}, {1, g+1, …}, …`.
    pub fn interleaved_groups(count: usize, group_count: usize) -> Vec<Vec<usize>> {
        let g = group_count.max(1);
        (0..g.min(count))
            .map(|first| (first..count).step_by(g).collect())
            .collect()
    }

    /// Bearing of transducer `index`'s beam axis in the base frame, radians.
    pub fn bearing_rad(&self, index: usize) -> f64 {
        crate::normalize_angle(index as f64 * TAU / self.transducer_count.max(1) as f64)
    }

    /// `base_from_sonar` of transducer `index`: on the ring, x along its beam axis
    /// (metres, radians).
    pub fn base_from_sonar(&self, index: usize) -> Pose2 {
        let bearing = self.bearing_rad(index);
        Pose2::from_parts(
            Point2::from_angle(bearing).scale(self.ring_radius_m),
            bearing,
        )
    }

    /// Every transducer's `base_from_sonar`, in index order.
    pub fn mounts(&self) -> Vec<Pose2> {
        (0..self.transducer_count)
            .map(|i| self.base_from_sonar(i))
            .collect()
    }

    /// Places between transducers `a` and `b` around the ring (the shorter way).
    pub fn ring_separation(&self, a: usize, b: usize) -> usize {
        let n = self.transducer_count.max(1);
        let d = a.abs_diff(b) % n;
        d.min(n - d)
    }

    /// A full ring's cycle time, seconds.
    pub fn cycle_s(&self) -> f64 {
        self.group_period_s * self.firing_groups.len() as f64
    }

    /// Checks lengths, angles, period, and that every transducer fires once per cycle and
    /// never together with one within `crosstalk_reach`.
    pub fn check(&self) -> Result<(), SonarSpecError> {
        self.check_scalars()?;
        self.check_groups()
    }

    fn check_scalars(&self) -> Result<(), SonarSpecError> {
        let invalid = |what| Err(SonarSpecError::Invalid(what));
        if self.transducer_count == 0 {
            return invalid("transducer_count must be positive");
        }
        if !(self.ring_radius_m >= 0.0 && self.ring_radius_m.is_finite()) {
            return invalid("ring_radius_m must be finite and ≥ 0");
        }
        if !(self.beam_cone_rad > 0.0 && self.beam_cone_rad < std::f64::consts::PI) {
            return invalid("beam_cone_rad must be in (0, π)");
        }
        if !(self.range_min_m >= 0.0 && self.range_min_m < self.range_max_m) {
            return invalid("need 0 ≤ range_min_m < range_max_m");
        }
        if !(self.range_max_m.is_finite()) {
            return invalid("range_max_m must be finite");
        }
        if !(0.0..=std::f64::consts::FRAC_PI_2).contains(&self.specular_threshold_rad) {
            return invalid("specular_threshold_rad must be in [0, π/2]");
        }
        if !(self.group_period_s > 0.0 && self.group_period_s.is_finite()) {
            return invalid("group_period_s must be positive");
        }
        Ok(())
    }

    fn check_groups(&self) -> Result<(), SonarSpecError> {
        let count = self.transducer_count;
        let mut times = vec![0usize; count];
        for (group, members) in self.firing_groups.iter().enumerate() {
            for (k, &index) in members.iter().enumerate() {
                let slot = times
                    .get_mut(index)
                    .ok_or(SonarSpecError::UnknownTransducer {
                        group,
                        index,
                        count,
                    })?;
                *slot += 1;
                if let Some(&b) = members[..k]
                    .iter()
                    .find(|&&b| self.ring_separation(index, b) <= self.crosstalk_reach)
                {
                    return Err(SonarSpecError::CrossTalk { a: b, b: index });
                }
            }
        }
        match times.iter().position(|&t| t != 1) {
            Some(index) => Err(SonarSpecError::NotFiredOnce {
                index,
                times: times[index],
            }),
            None => Ok(()),
        }
    }
}

/// The latest range of every transducer of a ring (seed 001 §4).
///
/// Transducers fire in groups, so the ranges are of different ages: `stamps_s[i]` says
/// when transducer `i` last fired. The simulated ring's ranges are float32 values (as
/// `sensor_msgs/Range` carries them). Ranges are metres along each beam axis from the
/// transducer, in `[range_min_m, range_max_m]`, or `+inf` for no echo (nothing within
/// range, or every surface in the cone too oblique) and for a transducer not fired yet.
/// JSON writes `+inf` as `null`; MessagePack keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SonarReading {
    /// Time of the latest firing, seconds since the trial start.
    pub stamp_s: f64,
    /// Range of each transducer, metres (see the type docs).
    pub ranges_m: Vec<f64>,
    /// When each transducer last fired, seconds; `None` before its first firing.
    pub stamps_s: Vec<Option<f64>>,
    /// Each transducer's mount, `base_from_sonar` (metres, radians).
    pub base_from_sonar: Vec<Pose2>,
    /// Full opening angle of each beam's cone, radians.
    pub beam_cone_rad: f64,
    /// Nearest measurable range, metres.
    pub range_min_m: f64,
    /// Farthest measurable range, metres.
    pub range_max_m: f64,
}

impl SonarReading {
    /// A reading of `spec`'s ring with no transducer fired yet (every range `+inf`).
    pub fn unfired(spec: &SonarSpec) -> Self {
        let n = spec.transducer_count;
        Self {
            stamp_s: 0.0,
            ranges_m: vec![f64::INFINITY; n],
            stamps_s: vec![None; n],
            base_from_sonar: spec.mounts(),
            beam_cone_rad: spec.beam_cone_rad,
            range_min_m: spec.range_min_m,
            range_max_m: spec.range_max_m,
        }
    }

    /// A reading of `spec`'s ring with these `(transducer, range in metres)` echoes, all
    /// stamped at 0 s, and the other transducers unfired: a scripted reading for fakes.
    pub fn with_echoes(spec: &SonarSpec, echoes: &[(usize, f64)]) -> Self {
        let mut r = Self::unfired(spec);
        for &(i, range_m) in echoes {
            if let (Some(range), Some(stamp)) = (r.ranges_m.get_mut(i), r.stamps_s.get_mut(i)) {
                *range = range_m;
                *stamp = Some(0.0);
            }
        }
        r
    }

    /// Whether `range_m` is an echo (finite and within the measurable ranges).
    pub fn is_echo(&self, range_m: f64) -> bool {
        range_m.is_finite() && range_m >= self.range_min_m && range_m <= self.range_max_m
    }

    /// Each echo as the point on its transducer's beam axis, in the base frame (metres),
    /// with the transducer index, in index order.
    pub fn points_in_base(&self) -> impl Iterator<Item = (usize, Point2)> + '_ {
        self.ranges_m
            .iter()
            .zip(&self.base_from_sonar)
            .enumerate()
            .filter(|(_, (r, _))| self.is_echo(**r))
            .map(|(i, (r, mount))| (i, mount.transform_point(Point2::new(*r, 0.0))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nomad200_ring_is_valid_and_fires_each_transducer_once_per_cycle() {
        let spec = SonarSpec::nomad200();
        assert_eq!(spec.check(), Ok(()));
        assert_eq!(spec.firing_groups.len(), 4);
        assert_eq!(spec.firing_groups[1], [1, 5, 9, 13]);
        assert!((spec.cycle_s() - 0.16).abs() < 1e-12);
    }

    #[test]
    fn no_group_fires_two_neighbours_together() {
        let spec = SonarSpec::nomad200();
        for group in &spec.firing_groups {
            for (k, &a) in group.iter().enumerate() {
                for &b in &group[k + 1..] {
                    assert!(spec.ring_separation(a, b) > spec.crosstalk_reach, "{a} {b}");
                    assert!(spec.ring_separation(a, b) > 1, "{a} {b} are neighbours");
                }
            }
        }
    }

    #[test]
    fn bad_groups_are_refused() {
        let mut spec = SonarSpec::nomad200();
        spec.firing_groups = SonarSpec::interleaved_groups(16, 2);
        assert!(matches!(
            spec.check(),
            Err(SonarSpecError::CrossTalk { .. })
        ));
        spec.firing_groups = vec![(0..15).step_by(4).collect()];
        spec.crosstalk_reach = 0;
        assert!(matches!(
            spec.check(),
            Err(SonarSpecError::NotFiredOnce { index: 1, times: 0 })
        ));
        spec.firing_groups = vec![vec![16]];
        assert!(matches!(
            spec.check(),
            Err(SonarSpecError::UnknownTransducer { index: 16, .. })
        ));
        let mut spec = SonarSpec::nomad200();
        spec.range_min_m = 7.0;
        assert!(matches!(spec.check(), Err(SonarSpecError::Invalid(_))));
    }

    #[test]
    fn mounts_sit_on_the_ring_looking_outwards() {
        let spec = SonarSpec::nomad200();
        let left = spec.base_from_sonar(4);
        assert!(left.x.abs() < 1e-12 && (left.y - 0.23).abs() < 1e-12);
        assert!((left.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(spec.ring_separation(15, 0), 1);
        assert_eq!(spec.ring_separation(2, 14), 4);
    }

    #[test]
    fn echoes_become_base_frame_points_and_no_echo_is_skipped() {
        let spec = SonarSpec::nomad200();
        let mut reading = SonarReading::unfired(&spec);
        reading.ranges_m[0] = 1.0;
        reading.ranges_m[4] = 0.5;
        reading.ranges_m[8] = 0.01; // below range_min: not an echo
        let points: Vec<(usize, Point2)> = reading.points_in_base().collect();
        assert_eq!(points.len(), 2);
        assert_eq!(points[0].0, 0);
        assert!((points[0].1.x - 1.23).abs() < 1e-12 && points[0].1.y.abs() < 1e-12);
        assert!(points[1].1.x.abs() < 1e-12 && (points[1].1.y - 0.73).abs() < 1e-12);
    }
}
