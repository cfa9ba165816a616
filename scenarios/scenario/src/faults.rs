//! Fault injection, the `[faults]` section: LiDAR dropouts (whole scans and sectors), a
//! localisation jump mid-trial, wheel slip, and a person stepping into the doorway.
//!
//! The file's distributions are validated once ([`faults_from_file`]) and drawn per trial
//! from the trial's own fault stream ([`Faults::plan`]), so adding faults to a scenario
//! changes no other draw of its trials. What happens at run time (which scan drops, where a
//! sector falls) draws from a second stream the runner owns.

use crate::check::positive;
use crate::dist::Dist;
use crate::error::InputError;
use doorsim_msgs::{DoorEntry, Point2, Pose2, ViewSide};
use rand::Rng;
use serde::Deserialize;

/// The largest slip fraction: a wheel that slips entirely would leave the encoder rate
/// undefined from the ground speed.
pub const MAX_SLIP_FRACTION: f64 = 0.95;

/// `[faults]` as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultsFile {
    /// `[faults.lidar_dropout]`.
    pub lidar_dropout: Option<LidarDropoutFile>,
    /// `[faults.localisation_jump]`.
    pub localisation_jump: Option<LocalisationJumpFile>,
    /// `[faults.wheel_slip]`.
    pub wheel_slip: Option<WheelSlipFile>,
    /// `[faults.person]`.
    pub person: Option<PersonFile>,
}

/// Lost LiDAR data: each scan is lost whole with `scan_probability`; each scan kept loses
/// a sector of `sector_width_deg` (placed uniformly) with `sector_probability`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LidarDropoutFile {
    /// Probability that a scan is lost, in [0, 1].
    #[serde(default)]
    pub scan_probability: f64,
    /// Probability that a kept scan loses a sector, in [0, 1].
    #[serde(default)]
    pub sector_probability: f64,
    /// Width of a lost sector, degrees (drawn per trial).
    #[serde(default = "default_sector_width")]
    pub sector_width_deg: Dist,
}

fn default_sector_width() -> Dist {
    Dist::Fixed(30.0)
}

/// The localiser's estimate jumps once: at `at_s` the believed pose moves by
/// (`x_m`, `y_m`) in the map and turns by `yaw_deg` about itself.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocalisationJumpFile {
    /// When, seconds since the trial start.
    pub at_s: Dist,
    /// Jump along map x, metres.
    #[serde(default)]
    pub x_m: Dist,
    /// Jump along map y, metres.
    #[serde(default)]
    pub y_m: Dist,
    /// Jump in heading, degrees.
    #[serde(default)]
    pub yaw_deg: Dist,
}

/// Which wheels slip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlipWheel {
    /// The left wheel.
    Left,
    /// The right wheel.
    Right,
    /// Both wheels.
    #[default]
    Both,
}

/// Wheel slip: from `at_s` for `duration_s`, the slipping wheels move the ground by
/// `1 − fraction` of what their encoders count.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSlipFile {
    /// Onset, seconds since the trial start.
    pub at_s: Dist,
    /// Duration, seconds.
    pub duration_s: Dist,
    /// Fraction of the rim speed lost to slip, in [0, 0.95].
    pub fraction: Dist,
    /// Which wheels slip.
    #[serde(default)]
    pub wheel: SlipWheel,
}

/// Which side of the opening a person comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PersonSide {
    /// Beyond the hinge jamb.
    Hinge,
    /// Beyond the lock jamb.
    #[default]
    Lock,
}

/// A person on the task door's far side walks in front of the opening at `enter_s`,
/// stands there for `stay_s`, and walks back.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonFile {
    /// When the person starts walking in, seconds since the trial start.
    pub enter_s: Dist,
    /// How long the person stands in front of the opening, seconds.
    #[serde(default = "default_stay")]
    pub stay_s: Dist,
    /// Distance of the person's path from the door plane on the far side, metres.
    #[serde(default = "default_depth")]
    pub depth_m: Dist,
    /// Where the person waits before walking in: this far beyond the jamb on `from`'s
    /// side, along the door plane, metres.
    #[serde(default = "default_wait")]
    pub wait_m: f64,
    /// Which jamb the person comes from.
    #[serde(default)]
    pub from: PersonSide,
    /// Walking speed, metres per second.
    #[serde(default = "default_speed")]
    pub speed_mps: f64,
    /// Radius of the person's footprint, metres.
    #[serde(default = "default_radius")]
    pub radius_m: f64,
}

fn default_stay() -> Dist {
    Dist::Fixed(3.0)
}
fn default_depth() -> Dist {
    Dist::Fixed(0.5)
}
fn default_wait() -> f64 {
    1.0
}
fn default_speed() -> f64 {
    1.0
}
fn default_radius() -> f64 {
    0.25
}

/// The validated `[faults]` of a scenario.
#[derive(Debug, Clone, Default)]
pub struct Faults {
    lidar_dropout: Option<LidarDropoutFile>,
    localisation_jump: Option<LocalisationJumpFile>,
    wheel_slip: Option<WheelSlipFile>,
    person: Option<PersonFile>,
}

/// A probability in [0, 1] at `path`.
fn probability(o: &str, path: &str, p: f64) -> Result<(), InputError> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(InputError::field(
            o,
            path,
            format!("must be a probability in [0, 1], got {p}"),
        ))
    }
}

/// Every support point of `d` within `[lo, hi]`.
fn within(o: &str, path: &str, d: &Dist, lo: f64, hi: f64) -> Result<(), InputError> {
    d.validate(o, path)?;
    match d
        .support_points()
        .into_iter()
        .find(|v| !(lo..=hi).contains(v))
    {
        Some(v) => Err(InputError::field(
            o,
            path,
            format!("must lie in [{lo}, {hi}], got {v}"),
        )),
        None => Ok(()),
    }
}

/// Validates `[faults]`; `door` is the task door (the person walks on its far side).
pub fn faults_from_file(o: &str, file: &FaultsFile) -> Result<Faults, InputError> {
    if let Some(d) = &file.lidar_dropout {
        probability(
            o,
            "faults.lidar_dropout.scan_probability",
            d.scan_probability,
        )?;
        probability(
            o,
            "faults.lidar_dropout.sector_probability",
            d.sector_probability,
        )?;
        within(
            o,
            "faults.lidar_dropout.sector_width_deg",
            &d.sector_width_deg,
            0.0,
            360.0,
        )?;
    }
    if let Some(j) = &file.localisation_jump {
        within(o, "faults.localisation_jump.at_s", &j.at_s, 0.0, f64::MAX)?;
        within(o, "faults.localisation_jump.x_m", &j.x_m, -100.0, 100.0)?;
        within(o, "faults.localisation_jump.y_m", &j.y_m, -100.0, 100.0)?;
        within(
            o,
            "faults.localisation_jump.yaw_deg",
            &j.yaw_deg,
            -180.0,
            180.0,
        )?;
    }
    if let Some(s) = &file.wheel_slip {
        within(o, "faults.wheel_slip.at_s", &s.at_s, 0.0, f64::MAX)?;
        within(
            o,
            "faults.wheel_slip.duration_s",
            &s.duration_s,
            0.0,
            f64::MAX,
        )?;
        within(
            o,
            "faults.wheel_slip.fraction",
            &s.fraction,
            0.0,
            MAX_SLIP_FRACTION,
        )?;
    }
    if let Some(p) = &file.person {
        within(o, "faults.person.enter_s", &p.enter_s, 0.0, f64::MAX)?;
        within(o, "faults.person.stay_s", &p.stay_s, 0.0, f64::MAX)?;
        within(o, "faults.person.depth_m", &p.depth_m, 0.0, 100.0)?;
        within(
            o,
            "faults.person.wait_m",
            &Dist::Fixed(p.wait_m),
            0.0,
            100.0,
        )?;
        positive(o, "faults.person.speed_mps", p.speed_mps)?;
        positive(o, "faults.person.radius_m", p.radius_m)?;
        within(
            o,
            "faults.person.radius_m",
            &Dist::Fixed(p.radius_m),
            0.0,
            2.0,
        )?;
    }
    Ok(Faults {
        lidar_dropout: file.lidar_dropout.clone(),
        localisation_jump: file.localisation_jump.clone(),
        wheel_slip: file.wheel_slip.clone(),
        person: file.person.clone(),
    })
}

/// One trial's LiDAR dropouts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarDropout {
    /// Probability that a scan is lost.
    pub scan_probability: f64,
    /// Probability that a kept scan loses a sector.
    pub sector_probability: f64,
    /// Width of a lost sector, radians.
    pub sector_width_rad: f64,
}

/// One trial's localisation jump.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalisationJump {
    /// When, seconds since the trial start.
    pub at_s: f64,
    /// Shift of the believed position in the map, metres.
    pub shift_in_map: Point2,
    /// Turn of the believed heading, radians.
    pub turn_rad: f64,
}

/// One trial's wheel slip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSlip {
    /// Onset, seconds.
    pub from_s: f64,
    /// End, seconds.
    pub to_s: f64,
    /// Fraction of the left and right rim speeds lost to slip, each in [0, 0.95].
    pub fraction: [f64; 2],
}

/// One trial's person: a straight walk in the map from where it waits to where it stands
/// in front of the opening, and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonWalk {
    /// Where the person waits, in the map, metres.
    pub wait_in_map: Point2,
    /// Where the person stands in front of the opening, in the map, metres.
    pub stand_in_map: Point2,
    /// When the walk in starts, seconds.
    pub enter_s: f64,
    /// Time standing, seconds.
    pub stay_s: f64,
    /// Walking speed, metres per second.
    pub speed_mps: f64,
    /// Footprint radius, metres.
    pub radius_m: f64,
}

impl PersonWalk {
    /// Where the person is at `time_s`, in the map, metres.
    pub fn position(&self, time_s: f64) -> Point2 {
        let walk_s = self.wait_in_map.distance(self.stand_in_map) / self.speed_mps;
        let t = time_s - self.enter_s;
        let towards_stand = if t <= 0.0 {
            0.0
        } else if t < walk_s {
            t / walk_s
        } else if t < walk_s + self.stay_s {
            1.0
        } else {
            (1.0 - (t - walk_s - self.stay_s) / walk_s).max(0.0)
        };
        self.wait_in_map + (self.stand_in_map - self.wait_in_map).scale(towards_stand)
    }

    /// Whether the person stands in front of the opening at `time_s`.
    pub fn in_doorway(&self, time_s: f64) -> bool {
        self.position(time_s).distance(self.stand_in_map) < self.radius_m
    }
}

/// The faults of one trial, drawn.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultPlan {
    /// LiDAR dropouts.
    pub lidar_dropout: Option<LidarDropout>,
    /// A localisation jump.
    pub localisation_jump: Option<LocalisationJump>,
    /// Wheel slip.
    pub wheel_slip: Option<WheelSlip>,
    /// A person walking in front of the opening.
    pub person: Option<PersonWalk>,
}

impl Faults {
    /// Whether the scenario injects no fault.
    pub fn is_empty(&self) -> bool {
        self.lidar_dropout.is_none()
            && self.localisation_jump.is_none()
            && self.wheel_slip.is_none()
            && self.person.is_none()
    }

    /// Draws one trial's faults; the person walks on `door`'s side away from `start`.
    pub fn plan<R: Rng + ?Sized>(&self, rng: &mut R, door: &DoorEntry, start: Pose2) -> FaultPlan {
        FaultPlan {
            lidar_dropout: self.lidar_dropout.as_ref().map(|d| LidarDropout {
                scan_probability: d.scan_probability,
                sector_probability: d.sector_probability,
                sector_width_rad: d
                    .sector_width_deg
                    .sample(rng)
                    .clamp(0.0, 360.0)
                    .to_radians(),
            }),
            localisation_jump: self.localisation_jump.as_ref().map(|j| LocalisationJump {
                at_s: j.at_s.sample(rng).max(0.0),
                shift_in_map: Point2::new(j.x_m.sample(rng), j.y_m.sample(rng)),
                turn_rad: j.yaw_deg.sample(rng).to_radians(),
            }),
            wheel_slip: self.wheel_slip.as_ref().map(|s| {
                let from_s = s.at_s.sample(rng).max(0.0);
                let to_s = from_s + s.duration_s.sample(rng).max(0.0);
                let f = s.fraction.sample(rng).clamp(0.0, MAX_SLIP_FRACTION);
                let fraction = match s.wheel {
                    SlipWheel::Left => [f, 0.0],
                    SlipWheel::Right => [0.0, f],
                    SlipWheel::Both => [f, f],
                };
                WheelSlip {
                    from_s,
                    to_s,
                    fraction,
                }
            }),
            person: self
                .person
                .as_ref()
                .map(|p| person_walk(p, rng, door, start)),
        }
    }

    /// The person's two path ends for every support point of its depth, in the map, for a
    /// robot starting at `start` (for the static check that they lie in a room).
    pub fn person_path_points(&self, door: &DoorEntry, start: Pose2) -> Vec<Point2> {
        let Some(p) = &self.person else {
            return Vec::new();
        };
        p.depth_m
            .support_points()
            .into_iter()
            .flat_map(|depth| {
                let (wait, stand) = person_ends(p, depth, door, start);
                [wait, stand]
            })
            .collect()
    }
}

/// Where a person of `file` at `depth_m` beyond `door`'s plane (away from `start`) waits and
/// stands, in the map.
fn person_ends(
    file: &PersonFile,
    depth_m: f64,
    door: &DoorEntry,
    start: Pose2,
) -> (Point2, Point2) {
    let far_y = match door.side_of(start.translation()) {
        ViewSide::Outside => depth_m,
        ViewSide::Inside => -depth_m,
    };
    let w = door.width();
    let wait_x = match file.from {
        PersonSide::Lock => w + file.wait_m,
        PersonSide::Hinge => -file.wait_m,
    };
    (
        door.to_map(Point2::new(wait_x, far_y)),
        door.to_map(Point2::new(0.5 * w, far_y)),
    )
}

fn person_walk<R: Rng + ?Sized>(
    file: &PersonFile,
    rng: &mut R,
    door: &DoorEntry,
    start: Pose2,
) -> PersonWalk {
    let depth = file.depth_m.sample(rng).max(0.0);
    let (wait_in_map, stand_in_map) = person_ends(file, depth, door, start);
    PersonWalk {
        wait_in_map,
        stand_in_map,
        enter_s: file.enter_s.sample(rng).max(0.0),
        stay_s: file.stay_s.sample(rng).max(0.0),
        speed_mps: file.speed_mps,
        radius_m: file.radius_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk() -> PersonWalk {
        PersonWalk {
            wait_in_map: Point2::new(2.0, 0.5),
            stand_in_map: Point2::new(0.0, 0.5),
            enter_s: 1.0,
            stay_s: 3.0,
            speed_mps: 1.0,
            radius_m: 0.25,
        }
    }

    #[test]
    fn a_person_walks_in_stands_and_walks_back() {
        let w = walk();
        assert_eq!(w.position(0.0), w.wait_in_map);
        assert!((w.position(2.0).x - 1.0).abs() < 1e-12);
        assert_eq!(w.position(3.0), w.stand_in_map);
        assert!(w.in_doorway(4.5));
        assert!((w.position(7.0).x - 1.0).abs() < 1e-12);
        assert_eq!(w.position(100.0), w.wait_in_map);
        assert!(!w.in_doorway(100.0));
    }

    #[test]
    fn probabilities_outside_0_1_are_refused_with_their_field() {
        let file = FaultsFile {
            lidar_dropout: Some(LidarDropoutFile {
                scan_probability: 1.5,
                sector_probability: 0.0,
                sector_width_deg: Dist::Fixed(10.0),
            }),
            ..FaultsFile::default()
        };
        let err = faults_from_file("f.toml", &file).err();
        assert!(err.is_some_and(|e| e.place == "f.toml: faults.lidar_dropout.scan_probability"),);
    }

    #[test]
    fn a_slip_fraction_of_one_is_refused() {
        let file = FaultsFile {
            wheel_slip: Some(WheelSlipFile {
                at_s: Dist::Fixed(1.0),
                duration_s: Dist::Fixed(1.0),
                fraction: Dist::Uniform {
                    uniform: [0.5, 1.0],
                },
                wheel: SlipWheel::Left,
            }),
            ..FaultsFile::default()
        };
        let err = faults_from_file("f.toml", &file).err();
        assert!(err.is_some_and(|e| e.place.ends_with("faults.wheel_slip.fraction")));
    }
}
