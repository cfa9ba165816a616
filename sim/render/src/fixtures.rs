//! Scene fixtures beyond the 2D world's shapes: windows, point lights and stairs.

use doorsim_msgs::Point2;
use serde::{Deserialize, Serialize};

/// A window in a wall face: an emissive pane between sill and head (daylight, seed 001
/// §2.3's strong illumination changes), lighting the room like a point light set back
/// from it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// One end of the pane on the wall's room-side face, map frame, metres.
    pub a: Point2,
    /// The other end; the room is on the left of a → b (a pane given the other way round
    /// faces into the wall, is culled and lights the wall's far side).
    pub b: Point2,
    /// Sill height above the floor, metres.
    pub sill_m: f32,
    /// Head height above the floor, metres.
    pub head_m: f32,
    /// Intensity of the light the window casts into the room, as a point light 1 m in
    /// front of the pane's centre (irradiance at 1 m from it, in units of the
    /// directional light).
    pub light: f32,
}

impl Window {
    /// Unit normal into the room, map frame.
    pub(crate) fn inward(&self) -> Option<Point2> {
        let d = (self.b - self.a).normalized()?;
        Some(Point2::new(-d.y, d.x))
    }

    /// The point light standing for the daylight the window lets in.
    pub fn point_light(&self) -> Option<PointLight> {
        let n = self.inward()?;
        let c = (self.a + self.b).scale(0.5) + n;
        Some(PointLight {
            position_m: [c.x as f32, c.y as f32, 0.5 * (self.sill_m + self.head_m)],
            intensity: self.light,
        })
    }

    /// Checks the geometry.
    pub fn validate(&self) -> Result<(), String> {
        if ![self.a.x, self.a.y, self.b.x, self.b.y]
            .iter()
            .all(|c| c.is_finite())
        {
            return Err("a and b must be finite points".into());
        }
        if self.inward().is_none() {
            return Err("a and b must differ".into());
        }
        if !(self.sill_m.is_finite() && self.head_m.is_finite() && 0.0 <= self.sill_m)
            || self.head_m <= self.sill_m
        {
            return Err(format!(
                "need 0 ≤ sill_m < head_m, got {} and {}",
                self.sill_m, self.head_m
            ));
        }
        if !(self.light.is_finite() && (0.0..=1000.0).contains(&self.light)) {
            return Err(format!(
                "light must lie within 0..=1000, got {}",
                self.light
            ));
        }
        Ok(())
    }
}

/// A point light: Lambertian, inverse-square falloff, no shadows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLight {
    /// Position, map frame (z up), metres.
    pub position_m: [f32; 3],
    /// Irradiance on a facing surface 1 m away, in units of the directional light.
    pub intensity: f32,
}

impl PointLight {
    /// Checks for a finite position and an intensity in 0..=1000.
    pub fn validate(&self) -> Result<(), String> {
        if self.position_m.iter().any(|c| !c.is_finite()) {
            return Err(format!(
                "position_m must be finite, got {:?}",
                self.position_m
            ));
        }
        if !(self.intensity.is_finite() && (0.0..=1000.0).contains(&self.intensity)) {
            return Err(format!(
                "intensity must lie within 0..=1000, got {}",
                self.intensity
            ));
        }
        Ok(())
    }
}

/// A straight flight of stairs going up from the floor (seed 003 §4: steps about 0.2 m
/// high and 0.3 m deep).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stairs {
    /// Middle of the first riser's foot, map frame, metres.
    pub start: Point2,
    /// Direction of ascent, map frame, radians.
    pub heading_rad: f64,
    /// Width across the flight, metres.
    pub width_m: f64,
    /// Number of steps.
    pub steps: u32,
    /// Rise per step, metres.
    pub rise_m: f64,
    /// Run (tread depth) per step, metres.
    pub run_m: f64,
}

impl Stairs {
    /// Outline (counter-clockwise, map frame) of the part from `u0` to `u1` metres along
    /// the flight.
    pub(crate) fn outline(&self, u0: f64, u1: f64) -> Vec<Point2> {
        let along = Point2::from_angle(self.heading_rad);
        let across = Point2::new(-along.y, along.x);
        let h = 0.5 * self.width_m;
        [(u0, -h), (u1, -h), (u1, h), (u0, h)]
            .into_iter()
            .map(|(u, v)| self.start + along.scale(u) + across.scale(v))
            .collect()
    }

    /// The flight's footprint, map frame (what a 2D world holds as an obstacle).
    pub fn footprint(&self) -> Vec<Point2> {
        self.outline(0.0, f64::from(self.steps) * self.run_m)
    }

    /// Checks the geometry.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("width_m", self.width_m),
            ("rise_m", self.rise_m),
            ("run_m", self.run_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                return Err(format!("{name} must be within 0..10 m, got {v}"));
            }
        }
        if !(1..=100).contains(&self.steps) {
            return Err(format!("steps must be 1 to 100, got {}", self.steps));
        }
        if !self.heading_rad.is_finite() {
            return Err("heading must be finite".into());
        }
        Ok(())
    }
}

/// Scene fixtures beyond the 2D world's shapes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Fixtures {
    /// Windows.
    pub windows: Vec<Window>,
    /// Flights of stairs.
    pub stairs: Vec<Stairs>,
}
