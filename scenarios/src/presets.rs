//! Presets shipped as data files under `assets/`, embedded in the binary.

use crate::error::{InputError, parse_toml};
use doorsim_msgs::DoorGeometry;
use doorsim_sim::{DoorDynamics, LidarSpec, MountSpec, RobotSpec};
use serde::Deserialize;

/// A robot preset file (`assets/robots/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotPreset {
    /// One line for `doorsim list`.
    pub description: String,
    /// Name of the LiDAR preset it carries.
    pub lidar: String,
    /// The body.
    pub body: RobotSpec,
    /// `base_from_laser`.
    #[serde(default)]
    pub lidar_mount: MountSpec,
}

/// A LiDAR preset file (`assets/sensors/*.toml`); unknown keys are caught by [`LidarSpec`].
#[derive(Debug, Clone, Deserialize)]
pub struct LidarPreset {
    /// One line for `doorsim list`.
    pub description: String,
    /// The sensor.
    #[serde(flatten)]
    pub spec: LidarSpec,
}

/// A door preset file (`assets/doors/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorPreset {
    /// One line for `doorsim list`.
    pub description: String,
    /// The hinge→lock distance the geometry is made for, metres.
    pub opening_width_m: f64,
    /// Leaf and frame geometry.
    pub geometry: DoorGeometry,
    /// Hinge dynamics.
    pub dynamics: DoorDynamics,
}

macro_rules! embedded {
    ($dir:literal, [$($name:literal),* $(,)?]) => {
        &[$(($name, include_str!(concat!("../../assets/", $dir, "/", $name, ".toml")))),*]
    };
}

const ROBOTS: &[(&str, &str)] = embedded!("robots", ["nomad200", "scitos_g5", "tiago_base"]);
const LIDARS: &[(&str, &str)] = embedded!("sensors", ["sick_s300", "tim571"]);
const DOORS: &[(&str, &str)] = embedded!("doors", ["flush_office", "private_home", "public_wide"]);

/// All presets, parsed.
#[derive(Debug, Clone)]
pub struct Presets {
    /// Robots by name, sorted.
    pub robots: Vec<(String, RobotPreset)>,
    /// LiDARs by name, sorted.
    pub lidars: Vec<(String, LidarPreset)>,
    /// Doors by name, sorted.
    pub doors: Vec<(String, DoorPreset)>,
}

fn parse_all<T: serde::de::DeserializeOwned>(
    dir: &str,
    files: &[(&str, &str)],
) -> Result<Vec<(String, T)>, InputError> {
    files
        .iter()
        .map(|(name, text)| {
            Ok((
                name.to_string(),
                parse_toml(&format!("assets/{dir}/{name}.toml"), text)?,
            ))
        })
        .collect()
}

impl Presets {
    /// The built-in presets.
    pub fn builtin() -> Result<Self, InputError> {
        Ok(Self {
            robots: parse_all("robots", ROBOTS)?,
            lidars: parse_all("sensors", LIDARS)?,
            doors: parse_all("doors", DOORS)?,
        })
    }

    /// A robot preset by name.
    pub fn robot(&self, name: &str) -> Option<&RobotPreset> {
        find(&self.robots, name)
    }

    /// A LiDAR preset by name.
    pub fn lidar(&self, name: &str) -> Option<&LidarPreset> {
        find(&self.lidars, name)
    }

    /// A door preset by name.
    pub fn door(&self, name: &str) -> Option<&DoorPreset> {
        find(&self.doors, name)
    }
}

fn find<'a, T>(list: &'a [(String, T)], name: &str) -> Option<&'a T> {
    list.iter().find(|(n, _)| n == name).map(|(_, v)| v)
}

/// "a, b, c": the names of a preset list, for error messages.
pub fn names<T>(list: &[(String, T)]) -> String {
    list.iter()
        .map(|(n, _)| n.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_preset_parses_and_door_presets_fit_their_opening() {
        let presets = Presets::builtin().unwrap();
        assert_eq!(presets.lidar("sick_s300").unwrap().spec.beam_count(), 541);
        assert_eq!(presets.lidar("tim571").unwrap().spec.beam_count(), 811);
        for (name, door) in &presets.doors {
            assert!(
                door.geometry.validate(door.opening_width_m).is_ok(),
                "{name}"
            );
        }
        for (name, robot) in &presets.robots {
            assert!(
                presets.lidar(&robot.lidar).is_some(),
                "{name} carries an unknown lidar"
            );
        }
    }
}
