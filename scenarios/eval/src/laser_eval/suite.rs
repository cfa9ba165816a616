//! The LaserDoors-like evaluation suite: door catalogue and augmentation settings
//! (seed 000 §4), from the embedded catalogue or a user's TOML file.

use doorsim_msgs::DoorGeometry;
use doorsim_perception::laser::LaserDoorParams;
use doorsim_scenario::error::{InputError, parse_toml};
use serde::{Deserialize, Serialize};

/// The embedded catalogue, `assets/laserdoors.toml`.
const CATALOGUE: &str = include_str!("../../../../assets/laserdoors.toml");

/// Door families of seed 000 §4 and §6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DoorClass {
    /// Public buildings: wider doors, simple frames.
    Public,
    /// Private homes: narrower doors, casings, more complex frames.
    Private,
    /// Leaf flush with frame and wall, 4 mm gaps.
    Flush,
}

impl DoorClass {
    /// snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            DoorClass::Public => "public",
            DoorClass::Private => "private",
            DoorClass::Flush => "flush",
        }
    }
}

/// One door type of the catalogue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorType {
    /// Unique name.
    pub name: String,
    /// Family.
    pub class: DoorClass,
    /// Hinge→lock distance, metres.
    pub opening_width_m: f64,
    /// Leaf and frame geometry.
    pub geometry: DoorGeometry,
}

/// Augmentation and sampling settings (seed 000 §4 "Augmented Data").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalSettings {
    /// Samples to evaluate.
    pub samples: usize,
    /// Seed of the whole set: sample `i` is a pure function of (settings, catalogue, i).
    pub seed: u64,
    /// Recording distance in front of the door plane, metres (§4: about 1 m).
    pub distance_m: f64,
    /// When set, the distance is drawn uniformly from `distance_m` to this, metres: the
    /// views of a robot approaching the door, beyond §4's protocol (the rooms grow to
    /// fit).
    pub distance_max_m: Option<f64>,
    /// Virtual scanner origin offset, uniform in ± this per axis, metres (§4: 0.2).
    pub origin_offset_m: f64,
    /// Virtual scanner heading offset, uniform in ± this, degrees (§4: 10).
    pub origin_yaw_deg: f64,
    /// Door-prior (map) error, uniform in ± this per axis, metres (§2, §4: 0.1).
    pub prior_offset_m: f64,
    /// Door-prior rotation error about the door centre, uniform in ± this, degrees (§4: 10).
    pub prior_yaw_deg: f64,
    /// Angular resolutions to draw from, degrees (§4: 0.5, S300; §6: 0.33, TIM571).
    pub resolutions_deg: Vec<f64>,
    /// Gaussian range noise σ, uniform in this interval, metres.
    pub noise_std_m: [f64; 2],
    /// Scan counts to draw from for averaging (§4 averaged 30 scans).
    pub average_scans: Vec<u32>,
    /// Draw mirrored doors (DIN left and right) as well (§4: "flipping the scan direction").
    pub mirror: bool,
    /// Opening angle ranges per state, degrees: unlatched, partly open, fully open.
    pub unlatched_deg: [f64; 2],
    /// Partly-open angle range, degrees.
    pub partly_open_deg: [f64; 2],
    /// Fully-open angle range, degrees.
    pub fully_open_deg: [f64; 2],
}

impl Default for EvalSettings {
    fn default() -> Self {
        Self {
            samples: 5000,
            seed: 0,
            distance_m: 1.0,
            distance_max_m: None,
            origin_offset_m: 0.2,
            origin_yaw_deg: 10.0,
            prior_offset_m: 0.1,
            prior_yaw_deg: 10.0,
            resolutions_deg: vec![0.5, 1.0 / 3.0],
            noise_std_m: [0.0, 0.01],
            average_scans: vec![1, 30],
            mirror: true,
            unlatched_deg: [3.0, 10.0],
            partly_open_deg: [20.0, 65.0],
            fully_open_deg: [80.0, 95.0],
        }
    }
}

/// A whole evaluation suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalSuite {
    /// Where it came from (a path, or `assets/laserdoors.toml`).
    pub origin: String,
    /// Settings.
    pub settings: EvalSettings,
    /// Door types.
    pub doors: Vec<DoorType>,
    /// Detector parameters (`[detector]`; defaults: seed 000's values).
    pub detector: LaserDoorParams,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    #[serde(default)]
    eval: EvalSettings,
    #[serde(default)]
    door: Vec<DoorType>,
    #[serde(default)]
    detector: LaserDoorParams,
}

impl EvalSuite {
    /// The built-in suite: the embedded catalogue with default settings.
    pub fn builtin() -> Result<Self, InputError> {
        Self::from_text("assets/laserdoors.toml", CATALOGUE)
    }

    /// Parses and checks a suite file's text; a file without doors uses the built-in
    /// catalogue. Errors name `origin` and the line/column or field.
    pub fn from_text(origin: &str, text: &str) -> Result<Self, InputError> {
        let file: SuiteFile = parse_toml(origin, text)?;
        let doors = if file.door.is_empty() {
            let builtin: SuiteFile = parse_toml("assets/laserdoors.toml", CATALOGUE)?;
            builtin.door
        } else {
            file.door
        };
        let suite = Self {
            origin: origin.to_string(),
            settings: file.eval,
            doors,
            detector: file.detector,
        };
        suite.validate()?;
        Ok(suite)
    }

    /// Reads a suite file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, InputError> {
        let bytes = std::fs::read(path).map_err(|e| InputError::io(path, &e))?;
        let origin = path.display().to_string();
        let text = doorsim_scenario::error::decode_utf8(&origin, bytes)?;
        Self::from_text(&origin, &text)
    }

    fn validate(&self) -> Result<(), InputError> {
        let o = &self.origin;
        let s = &self.settings;
        let bad = |path: &str, message: String| Err(InputError::field(o, path, message));
        if s.samples == 0 {
            return bad("eval.samples", "must be at least 1".into());
        }
        for (path, value) in [
            ("eval.distance_m", s.distance_m),
            ("eval.origin_offset_m", s.origin_offset_m),
            ("eval.origin_yaw_deg", s.origin_yaw_deg),
            ("eval.prior_offset_m", s.prior_offset_m),
            ("eval.prior_yaw_deg", s.prior_yaw_deg),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return bad(
                    path,
                    format!("must be a finite non-negative number, got {value}"),
                );
            }
        }
        if s.distance_m < 0.3 {
            return bad(
                "eval.distance_m",
                format!("must be at least 0.3 m, got {}", s.distance_m),
            );
        }
        if let Some(hi) = s.distance_max_m
            && !(hi.is_finite() && hi >= s.distance_m && hi <= 10.0)
        {
            return bad(
                "eval.distance_max_m",
                format!(
                    "must lie between eval.distance_m ({}) and 10 m, got {hi}",
                    s.distance_m
                ),
            );
        }
        if s.resolutions_deg.is_empty() {
            return bad(
                "eval.resolutions_deg",
                "needs at least one resolution".into(),
            );
        }
        for (i, r) in s.resolutions_deg.iter().enumerate() {
            if !(r.is_finite() && *r > 0.01 && *r <= 5.0) {
                return bad(
                    &format!("eval.resolutions_deg[{i}]"),
                    format!("must lie in (0.01, 5] degrees, got {r}"),
                );
            }
        }
        let [lo, hi] = s.noise_std_m;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 0.1) {
            return bad(
                "eval.noise_std_m",
                format!("must be [lo, hi] with 0 ≤ lo ≤ hi ≤ 0.1 m, got [{lo}, {hi}]"),
            );
        }
        if s.average_scans.is_empty() || s.average_scans.contains(&0) {
            return bad(
                "eval.average_scans",
                "needs scan counts of at least 1".into(),
            );
        }
        for (path, [lo, hi]) in [
            ("eval.unlatched_deg", s.unlatched_deg),
            ("eval.partly_open_deg", s.partly_open_deg),
            ("eval.fully_open_deg", s.fully_open_deg),
        ] {
            if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi && hi <= 100.0) {
                return bad(
                    path,
                    format!("must be [lo, hi] in (0, 100] degrees, got [{lo}, {hi}]"),
                );
            }
        }
        if self.doors.is_empty() {
            return bad("door", "needs at least one door type".into());
        }
        let mut names: Vec<&str> = Vec::new();
        for (i, d) in self.doors.iter().enumerate() {
            let path = format!("door[{i}]");
            if names.contains(&d.name.as_str()) {
                return bad(
                    &format!("{path}.name"),
                    format!("'{}' is used twice", d.name),
                );
            }
            names.push(&d.name);
            if !(d.opening_width_m.is_finite() && (0.5..=2.5).contains(&d.opening_width_m)) {
                return bad(
                    &format!("{path}.opening_width_m"),
                    format!("must lie in [0.5, 2.5] m, got {}", d.opening_width_m),
                );
            }
            d.geometry
                .validate(d.opening_width_m)
                .map_err(|e| InputError::field(o, &format!("{path}.geometry"), e.to_string()))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_catalogue_has_twenty_door_types_of_every_class() {
        let suite = EvalSuite::builtin().unwrap();
        assert!(suite.doors.len() >= 20, "{}", suite.doors.len());
        for class in [DoorClass::Public, DoorClass::Private, DoorClass::Flush] {
            assert!(suite.doors.iter().any(|d| d.class == class));
        }
    }

    #[test]
    fn bad_settings_name_their_field() {
        let err = EvalSuite::from_text("x.toml", "[eval]\nresolutions_deg = [0.5, -1.0]\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("x.toml") && err.contains("eval.resolutions_deg[1]"),
            "{err}"
        );
        let err = EvalSuite::from_text("x.toml", "[eval]\nsampels = 3\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("x.toml:2:1"), "{err}");
        let err =
            EvalSuite::from_text("x.toml", "[eval]\ndistance_m = 1.0\ndistance_max_m = 0.5\n")
                .unwrap_err()
                .to_string();
        assert!(err.contains("eval.distance_max_m"), "{err}");
    }
}
