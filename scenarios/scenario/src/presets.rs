//! Presets shipped as data files under `assets/`, embedded in the binary.

use crate::error::{InputError, parse_toml};
use doorsim_msgs::{DoorGeometry, SonarSpec};
use doorsim_sim::{DoorDynamics, LidarSpec, MountSpec, RobotSpec, SonarModel};
use serde::Deserialize;

/// A robot preset file (`assets/robots/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotPreset {
    /// One line for `doorsim list`.
    pub description: String,
    /// Name of the LiDAR preset it carries.
    pub lidar: String,
    /// Name of the sonar-ring preset it carries (`assets/sonars/`), if it has a ring.
    #[serde(default)]
    pub sonar: Option<String>,
    /// Name of the arm preset it carries (`assets/arms/`), if it has an arm.
    #[serde(default)]
    pub arm: Option<String>,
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

/// A sonar-ring preset file (`assets/sonars/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SonarPreset {
    /// One line for `doorsim list`.
    pub description: String,
    /// The ring: mounts about the base origin (metres), beam cone and specular threshold
    /// (radians), ranges (metres), firing groups and group period (seconds).
    pub ring: SonarSpec,
    /// How the simulated ring departs from it: range noise (metres), rays per beam,
    /// corner echoes.
    #[serde(default)]
    pub model: SonarModel,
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

/// A materials preset file (`assets/materials/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialsPreset {
    /// One line for `doorsim list`.
    pub description: String,
    /// Materials per kind of surface.
    pub materials: doorsim_render::Materials,
}

/// A lighting preset file (`assets/lighting/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightingPreset {
    /// One line for `doorsim list`.
    pub description: String,
    /// Ambient, directional and point lights.
    pub lighting: doorsim_render::Lighting,
}

macro_rules! embedded {
    ($dir:literal, [$($name:literal),* $(,)?]) => {
        &[$(($name, include_str!(concat!("../../../assets/", $dir, "/", $name, ".toml")))),*]
    };
}

const ROBOTS: &[(&str, &str)] = embedded!(
    "robots",
    [
        "nomad200",
        "playbot",
        "scitos_g5",
        "tiago",
        "tiago_base",
        "turtlebot2"
    ]
);
const ARMS: &[(&str, &str)] = embedded!("arms", ["playbot_manus", "tiago"]);
const LIDARS: &[(&str, &str)] = embedded!("sensors", ["sick_s300", "tim571"]);
const SONARS: &[(&str, &str)] = embedded!("sonars", ["nomad200"]);
const DOORS: &[(&str, &str)] = embedded!("doors", ["flush_office", "private_home", "public_wide"]);
const MATERIALS: &[(&str, &str)] = embedded!("materials", ["low_contrast", "office"]);
const LIGHTING: &[(&str, &str)] = embedded!("lighting", ["evening", "office", "sunlit"]);

/// All presets, parsed.
#[derive(Debug, Clone)]
pub struct Presets {
    /// Robots by name, sorted.
    pub robots: Vec<(String, RobotPreset)>,
    /// LiDARs by name, sorted.
    pub lidars: Vec<(String, LidarPreset)>,
    /// Sonar rings by name, sorted.
    pub sonars: Vec<(String, SonarPreset)>,
    /// Arms by name, sorted.
    pub arms: Vec<(String, doorsim_msgs::ArmSpec)>,
    /// Doors by name, sorted.
    pub doors: Vec<(String, DoorPreset)>,
    /// Materials by name, sorted.
    pub materials: Vec<(String, MaterialsPreset)>,
    /// Lighting by name, sorted.
    pub lighting: Vec<(String, LightingPreset)>,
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
            sonars: parse_all("sonars", SONARS)?,
            arms: parse_all("arms", ARMS)?,
            doors: parse_all("doors", DOORS)?,
            materials: parse_all("materials", MATERIALS)?,
            lighting: parse_all("lighting", LIGHTING)?,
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

    /// A sonar-ring preset by name.
    pub fn sonar(&self, name: &str) -> Option<&SonarPreset> {
        find(&self.sonars, name)
    }

    /// An arm preset by name.
    pub fn arm(&self, name: &str) -> Option<&doorsim_msgs::ArmSpec> {
        find(&self.arms, name)
    }

    /// A door preset by name.
    pub fn door(&self, name: &str) -> Option<&DoorPreset> {
        find(&self.doors, name)
    }
}

impl Presets {
    /// A materials preset by name.
    pub fn materials(&self, name: &str) -> Option<&MaterialsPreset> {
        find(&self.materials, name)
    }

    /// A lighting preset by name.
    pub fn lighting(&self, name: &str) -> Option<&LightingPreset> {
        find(&self.lighting, name)
    }
}

/// The entry of `list` named `name`.
pub(crate) fn find<'a, T>(list: &'a [(String, T)], name: &str) -> Option<&'a T> {
    list.iter().find(|(n, _)| n == name).map(|(_, v)| v)
}

/// The preset `name` of `list`, or an error at `field` of file `origin` naming the known
/// ones ("unknown {kind} preset …"; `kind` may be empty).
pub fn lookup<'a, T>(
    origin: &str,
    field: &str,
    kind: &str,
    list: &'a [(String, T)],
    name: &str,
) -> Result<&'a T, InputError> {
    find(list, name).ok_or_else(|| {
        let what = if kind.is_empty() {
            "preset".to_string()
        } else {
            format!("{kind} preset")
        };
        InputError::field(
            origin,
            field,
            format!("unknown {what} '{name}' (known: {})", names(list)),
        )
    })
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
        for (name, m) in &presets.materials {
            assert!(m.materials.validate().is_ok(), "{name}");
        }
        for (name, l) in &presets.lighting {
            assert!(l.lighting.validate().is_ok(), "{name}");
        }
        // The built-in defaults are the office presets.
        assert_eq!(
            presets.materials("office").unwrap().materials,
            doorsim_render::Materials::default()
        );
        assert_eq!(
            presets.lighting("office").unwrap().lighting,
            doorsim_render::Lighting::default()
        );
        for (name, robot) in &presets.robots {
            assert!(
                presets.lidar(&robot.lidar).is_some(),
                "{name} carries an unknown lidar"
            );
            if let Some(sonar) = &robot.sonar {
                let ring = presets.sonar(sonar).map(|s| s.ring.check());
                assert_eq!(ring, Some(Ok(())), "{name}'s sonar ring {sonar}");
            }
            if let Some(arm) = &robot.arm {
                assert!(
                    presets.arm(arm).is_some(),
                    "{name} carries an unknown arm {arm}"
                );
            }
        }
        // Every arm rests within its limits, tucked within 0.3 m of its shoulder, and
        // reaches out to a handle 0.6 m ahead at 1.05 m.
        for (name, arm) in &presets.arms {
            assert_eq!(arm.outside_limits(arm.rest()), None, "{name}");
            let [x, y, _] = arm.forward(arm.rest());
            let [sx, sy, _] = arm.shoulder_in_base_m;
            assert!((x - sx).hypot(y - sy) < 0.3, "{name} rests at ({x}, {y})");
            assert!(arm.inverse([0.6, 0.0, 1.05]).is_ok(), "{name}");
        }
        // The Nomad 200 file is the ring the code describes.
        assert_eq!(
            presets.sonar("nomad200").unwrap().ring,
            SonarSpec::nomad200()
        );
        // The default model with corner echoes on: a real ring hears a jamb's corner.
        assert_eq!(
            presets.sonar("nomad200").unwrap().model,
            SonarModel {
                corner_radius_m: 0.02,
                ..SonarModel::default()
            }
        );
        assert_eq!(
            presets.robot("nomad200").unwrap().sonar.as_deref(),
            Some("nomad200")
        );
    }
}
