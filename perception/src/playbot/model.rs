//! Seed 002 §3.2's door model: two concentric rectangles standing on the floor, of which
//! the search uses the four upper corners c1…c4 and six lines l1…l6 (Fig. 3(a)).

use doorsim_msgs::{DoorEntry, Point2};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The door frame as two concentric upright rectangles on the floor, metres.
///
/// Model frame: origin on the floor below the opening's centre, in the frame's face; x
/// across the door (to the right as the robot sees it), y the face's normal away from the
/// robot, z up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameModel {
    /// Width of the outer rectangle (the frame's outer edges), metres.
    pub outer_width_m: f64,
    /// Height of the outer rectangle (the frame head's top edge), metres.
    pub outer_height_m: f64,
    /// Width of the inner rectangle (the opening's edges), metres.
    pub inner_width_m: f64,
    /// Height of the inner rectangle (the opening's top edge), metres.
    pub inner_height_m: f64,
}

impl Default for FrameModel {
    /// Seed 002 §3.2's door: outer 100.1 × 219.3 cm, inner 88.5 × 213.5 cm.
    fn default() -> Self {
        Self {
            outer_width_m: 1.001,
            outer_height_m: 2.193,
            inner_width_m: 0.885,
            inner_height_m: 2.135,
        }
    }
}

/// Which face of a door's frame a robot looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameFace {
    /// The face on the side the leaf swings to.
    Inside,
    /// The face on the other side, where a closed leaf sits against its stops.
    Outside,
}

impl FrameFace {
    /// Canonical x of the opening's two upright edges seen from this face, metres: the
    /// stops' from outside, the jambs' from inside.
    pub fn opening_edges_x(self, door: &DoorEntry) -> [f64; 2] {
        match self {
            FrameFace::Outside => door.outside_edges_x(),
            FrameFace::Inside => [0.0, door.width()],
        }
    }

    /// Canonical y of this face of the frame, metres.
    pub fn face_y(self, door: &DoorEntry) -> f64 {
        match self {
            FrameFace::Outside => door.geometry.frame_outside_y(),
            FrameFace::Inside => door.geometry.frame_inside_y(),
        }
    }

    /// The door centre of [`FrameModel::for_door`] (the mean of its four corners: midway
    /// between the outer rectangle's centre and the inner's) on this face, canonical
    /// door frame, metres.
    pub fn centre_in_door(self, door: &DoorEntry) -> Point2 {
        let [a, b] = self.opening_edges_x(door);
        Point2::new(
            0.5 * (0.5 * door.width() + 0.5 * (a + b)),
            self.face_y(door),
        )
    }
}

impl FrameModel {
    /// The model of `door`'s frame seen from `face`: the outer rectangle at the jambs' (and
    /// casings') outer edges up to the head's top, `head_m` above the `opening_height_m`
    /// opening; the inner one at the opening's edges seen from that face (the stops' from
    /// outside) up to the opening's top, metres.
    pub fn for_door(door: &DoorEntry, face: FrameFace, opening_height_m: f64, head_m: f64) -> Self {
        let g = &door.geometry;
        let w = door.width();
        let [a, b] = face.opening_edges_x(door);
        Self {
            outer_width_m: w + 2.0 * (g.jamb_width + g.casing_width),
            outer_height_m: opening_height_m + head_m,
            inner_width_m: b - a,
            inner_height_m: opening_height_m,
        }
    }

    /// The four corners the search uses (Fig. 3(a)): the outer rectangle's upper left,
    /// the inner's upper left, the inner's upper right, the outer's upper right, in the
    /// model frame, metres.
    pub fn corners(&self) -> [Point3<f64>; 4] {
        let (wo, wi) = (0.5 * self.outer_width_m, 0.5 * self.inner_width_m);
        let (ho, hi) = (self.outer_height_m, self.inner_height_m);
        [
            Point3::new(-wo, 0.0, ho),
            Point3::new(-wi, 0.0, hi),
            Point3::new(wi, 0.0, hi),
            Point3::new(wo, 0.0, ho),
        ]
    }

    /// The six lines (Fig. 3(a)): both upper edges and the four uprights from the upper
    /// corners down to the floor, in the model frame, metres.
    pub fn lines(&self) -> [[Point3<f64>; 2]; 6] {
        let [c1, c2, c3, c4] = self.corners();
        let floor = |c: Point3<f64>| Point3::new(c.x, 0.0, 0.0);
        [
            [c1, c4],
            [c2, c3],
            [c1, floor(c1)],
            [c2, floor(c2)],
            [c3, floor(c3)],
            [c4, floor(c4)],
        ]
    }

    /// The door centre: the mean of the four corners (§3.3), in the model frame, metres.
    pub fn centre(&self) -> Point3<f64> {
        let sum = self
            .corners()
            .iter()
            .fold(Vector3::zeros(), |acc, c| acc + c.coords);
        Point3::from(sum / 4.0)
    }

    /// Checks that both rectangles have positive finite sides and the inner one fits
    /// inside the outer one; names the bad field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, value) in [
            ("outer_width_m", self.outer_width_m),
            ("outer_height_m", self.outer_height_m),
            ("inner_width_m", self.inner_width_m),
            ("inner_height_m", self.inner_height_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("{name} must be positive, got {value}"));
            }
        }
        if self.inner_width_m >= self.outer_width_m || self.inner_height_m >= self.outer_height_m {
            return Err("the inner rectangle must fit inside the outer one".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_door_centre_is_the_mean_of_its_upper_corners() {
        let m = FrameModel::default();
        let c = m.centre();
        assert!(c.x.abs() < 1e-12 && c.y.abs() < 1e-12);
        assert!((c.z - 0.5 * (2.193 + 2.135)).abs() < 1e-12);
        assert!(m.validate().is_ok());
        // Every upright ends on the floor below its corner.
        for [top, bottom] in &m.lines()[2..] {
            assert_eq!((top.x, bottom.z), (bottom.x, 0.0));
        }
    }

    #[test]
    fn an_inner_rectangle_wider_than_the_outer_is_refused() {
        let m = FrameModel {
            inner_width_m: 1.2,
            ..FrameModel::default()
        };
        assert!(m.validate().is_err());
    }
}
