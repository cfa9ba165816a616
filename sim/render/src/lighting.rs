//! Lights of a scene: ambient, directional and point lights.

use crate::fixtures::PointLight;
use serde::{Deserialize, Serialize};

/// Most point lights a scene may hold.
pub const MAX_POINT_LIGHTS: usize = 8;

/// Lights of the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Lighting {
    /// Ambient strength.
    pub ambient: f32,
    /// Directional light strength.
    pub directional: f32,
    /// Direction the directional light travels, map frame (need not be unit).
    pub direction: [f32; 3],
    /// Point lights (lamps; windows add theirs), at most [`MAX_POINT_LIGHTS`].
    pub points: Vec<PointLight>,
}

impl Lighting {
    /// Checks the ranges and the light count; names the bad field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("ambient", self.ambient), ("directional", self.directional)] {
            if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
                return Err(format!("{name} must be within 0..=100, got {v}"));
            }
        }
        if self.direction.iter().any(|d| !d.is_finite()) {
            return Err("direction must be finite".into());
        }
        if self.points.len() > MAX_POINT_LIGHTS {
            return Err(format!(
                "at most {MAX_POINT_LIGHTS} point lights (windows count one each), got {}",
                self.points.len()
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            p.validate().map_err(|e| format!("points[{i}].{e}"))?;
        }
        Ok(())
    }
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            ambient: 0.45,
            directional: 0.6,
            direction: [0.4, 0.3, -1.0],
            points: Vec::new(),
        }
    }
}
