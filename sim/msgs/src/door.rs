//! Door geometry and door-database entries, after seed 000 §2 and its Fig. 2.
//!
//! Geometry is written in the door's *canonical* frame: origin at the hinge pivot,
//! +x along the hinge→lock baseline, +y towards the side the leaf swings into
//! (seed 000's "inside"; the other side, where the leaf closes against the stops and
//! lies recessed, is "outside"). [`DoorEntry::to_map`] places canonical points in the map;
//! for a DIN 107 *left* door that mapping is a reflection of the right-handed
//! [`DoorEntry::map_from_door`] frame, whose +y is the left normal of the baseline.
//!
//! Closed, the leaf occupies `x ∈ [hinge_offset, hinge_offset + width_inside]`,
//! `y ∈ [-leaf_thickness, 0]`; opened by `θ` it is rotated by `θ` about the hinge.

use crate::{Point2, Pose2};
use serde::{Deserialize, Serialize};

/// Air gap between the closed leaf and its stops, metres.
pub const STOP_GAP_M: f64 = 0.002;
/// Frame pieces (stops, casings) thinner than this are not modelled, metres.
pub const MIN_FRAME_PIECE_M: f64 = 1e-3;
/// Clearance kept between the swinging leaf and the casing edge, metres.
pub const CASING_REVEAL_M: f64 = 0.01;

/// Which way a door opens, DIN 107: seen from the side the leaf swings towards,
/// the hinges are on the left (`Left`) or on the right (`Right`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OpeningDirection {
    /// Hinges on the left, seen from the opening side.
    Left,
    /// Hinges on the right, seen from the opening side.
    Right,
}

/// The four door states of the LaserDoors data set (seed 000 §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DoorState {
    /// Closed and latched: the leaf cannot move until unlatched.
    Closed,
    /// Unlatched and ajar by a few degrees; pushing opens it.
    Unlatched,
    /// Opened part way.
    PartlyOpen,
    /// Opened about 90°.
    FullyOpen,
}

impl DoorState {
    /// All states, in opening order.
    pub const ALL: [DoorState; 4] = [
        DoorState::Closed,
        DoorState::Unlatched,
        DoorState::PartlyOpen,
        DoorState::FullyOpen,
    ];

    /// The state a leaf at `opening_angle_rad` is in: up to 1° closed, up to 15° unlatched,
    /// up to 70° partly open, beyond that fully open. `latched` forces `Closed`.
    pub fn from_angle(opening_angle_rad: f64, latched: bool) -> Self {
        let deg = opening_angle_rad.abs().to_degrees();
        if latched || deg <= 1.0 {
            DoorState::Closed
        } else if deg <= 15.0 {
            DoorState::Unlatched
        } else if deg <= 70.0 {
            DoorState::PartlyOpen
        } else {
            DoorState::FullyOpen
        }
    }

    /// snake_case name, as in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            DoorState::Closed => "closed",
            DoorState::Unlatched => "unlatched",
            DoorState::PartlyOpen => "partly_open",
            DoorState::FullyOpen => "fully_open",
        }
    }
}

/// From which side a door is seen (seed 000 §5.1.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViewSide {
    /// The side the leaf swings into (canonical +y).
    Inside,
    /// The side of the stops (canonical −y).
    Outside,
}

/// A door's appearance in a laser scan (seed 000 §2, Fig. 2) and its frame profile.
/// All lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorGeometry {
    /// Width of the leaf seen from inside: the whole board, metres.
    pub width_inside: f64,
    /// Width of the leaf seen from outside, between the stops, metres.
    pub width_outside: f64,
    /// Distance along the baseline from the hinge pivot to the leaf's hinge-side edge, metres.
    pub hinge_offset: f64,
    /// Depth of the leaf's inside face behind the inside face of the frame, metres.
    pub depth_inside: f64,
    /// Depth of the leaf's outside face behind the outside face of the frame, metres.
    pub depth_outside: f64,
    /// Thickness of the leaf, metres.
    pub leaf_thickness: f64,
    /// Width of each jamb along the baseline, metres.
    pub jamb_width: f64,
    /// Width of the casing (architrave) beyond each jamb on both wall faces; 0 for none, metres.
    #[serde(default)]
    pub casing_width: f64,
    /// How far the casing stands proud of the frame faces, metres.
    #[serde(default)]
    pub casing_thickness: f64,
    /// Gap between each jamb's outer edge and the wall, metres (seed 000 §6: 4 mm on flush
    /// office doors); 0 for a frame set tight into the wall.
    #[serde(default)]
    pub frame_wall_gap: f64,
    /// Handle pivot distance from the leaf's lock-side corner along the leaf, metres (seed 000 §2).
    #[serde(default = "default_handle_offset")]
    pub handle_offset: f64,
    /// Handle height above the floor, metres.
    #[serde(default = "default_handle_height")]
    pub handle_height: f64,
}

fn default_handle_offset() -> f64 {
    0.06
}

fn default_handle_height() -> f64 {
    1.05
}

/// A door geometry that cannot be built, naming the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DoorGeometryError {
    /// A length that must be finite and positive (or non-negative) is not.
    #[error("{field}: must be a finite {kind} length in metres, got {value}")]
    BadLength {
        /// Field name.
        field: &'static str,
        /// "positive" or "non-negative".
        kind: &'static str,
        /// The value found.
        value: f64,
    },
    /// The leaf does not fit between the hinge and the lock.
    #[error(
        "leaf wider than its opening: hinge_offset + width_inside = {leaf:.4} m but hinge→lock is {opening:.4} m"
    )]
    LeafWiderThanOpening {
        /// hinge_offset + width_inside, metres.
        leaf: f64,
        /// |lock − hinge|, metres.
        opening: f64,
    },
    /// The visible outside width exceeds the board.
    #[error("width_outside ({outside} m) is larger than width_inside ({inside} m)")]
    OutsideWiderThanInside {
        /// width_outside, metres.
        outside: f64,
        /// width_inside, metres.
        inside: f64,
    },
}

impl DoorGeometry {
    /// Checks every length, given the hinge→lock opening width in metres.
    pub fn validate(&self, opening_width: f64) -> Result<(), DoorGeometryError> {
        let positive = [
            ("width_inside", self.width_inside),
            ("width_outside", self.width_outside),
            ("leaf_thickness", self.leaf_thickness),
            ("jamb_width", self.jamb_width),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(DoorGeometryError::BadLength {
                    field,
                    kind: "positive",
                    value,
                });
            }
        }
        let non_negative = [
            ("hinge_offset", self.hinge_offset),
            ("depth_inside", self.depth_inside),
            ("depth_outside", self.depth_outside),
            ("casing_width", self.casing_width),
            ("casing_thickness", self.casing_thickness),
            ("frame_wall_gap", self.frame_wall_gap),
            ("handle_offset", self.handle_offset),
            ("handle_height", self.handle_height),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(DoorGeometryError::BadLength {
                    field,
                    kind: "non-negative",
                    value,
                });
            }
        }
        if self.width_outside > self.width_inside {
            return Err(DoorGeometryError::OutsideWiderThanInside {
                outside: self.width_outside,
                inside: self.width_inside,
            });
        }
        let leaf = self.hinge_offset + self.width_inside;
        if leaf > opening_width + 1e-9 {
            return Err(DoorGeometryError::LeafWiderThanOpening {
                leaf,
                opening: opening_width,
            });
        }
        Ok(())
    }

    /// Canonical y of the frame's inside face, metres.
    pub fn frame_inside_y(&self) -> f64 {
        self.depth_inside
    }

    /// Canonical y of the frame's outside face, metres.
    pub fn frame_outside_y(&self) -> f64 {
        -(self.leaf_thickness + self.depth_outside)
    }

    /// Canonical y of the stops' face towards the closed leaf, metres: the leaf's outside
    /// face less an air gap of [`STOP_GAP_M`].
    pub fn stop_face_y(&self) -> f64 {
        -self.leaf_thickness - STOP_GAP_M
    }

    /// Whether the frame is deep enough outside the leaf to carry stops (more than
    /// [`MIN_FRAME_PIECE_M`] beyond the air gap).
    pub fn has_stops(&self) -> bool {
        self.stop_face_y() - self.frame_outside_y() > MIN_FRAME_PIECE_M
    }

    /// Distance from the hinge pivot to the leaf's lock-side corner, metres.
    pub fn leaf_reach(&self) -> f64 {
        self.hinge_offset + self.width_inside
    }
}

/// One door of the door database (seed 000 §2): what a robot knows before it arrives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoorEntry {
    /// Door name, unique in a world.
    pub id: String,
    /// Hinge pivot in the map, metres.
    pub hinge: Point2,
    /// Lock point (lock-side frame corner on the baseline) in the map, metres.
    pub lock: Point2,
    /// DIN 107 opening direction.
    pub direction: OpeningDirection,
    /// Leaf and frame geometry.
    pub geometry: DoorGeometry,
}

/// Hinge, lock and leaf-corner keypoints (seed 000 Fig. 1), in one frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DoorKeypoints {
    /// Hinge pivot.
    pub hinge: Point2,
    /// Lock point on the frame.
    pub lock: Point2,
    /// The leaf's lock-side corner on its inside face.
    pub corner: Point2,
}

impl DoorKeypoints {
    /// These keypoints mapped through `a_from_b` (self in frame b).
    pub fn transformed(&self, a_from_b: &Pose2) -> Self {
        Self {
            hinge: a_from_b.transform_point(self.hinge),
            lock: a_from_b.transform_point(self.lock),
            corner: a_from_b.transform_point(self.corner),
        }
    }

    /// Mean Euclidean distance of the three keypoints to `other`'s, metres (seed 000 §5.1.3).
    pub fn mean_distance(&self, other: &Self) -> f64 {
        (self.hinge.distance(other.hinge)
            + self.lock.distance(other.lock)
            + self.corner.distance(other.corner))
            / 3.0
    }
}

/// Ground truth of one door at one instant (simulation only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoorTruth {
    /// Door name.
    pub id: String,
    /// Opening angle, radians, ≥ 0 towards the inside.
    pub opening_angle_rad: f64,
    /// Whether the latch holds the leaf.
    pub latched: bool,
    /// State derived from angle and latch.
    pub state: DoorState,
    /// Keypoints in the map, metres.
    pub keypoints_in_map: DoorKeypoints,
}

impl DoorEntry {
    /// Hinge→lock distance, metres.
    pub fn width(&self) -> f64 {
        self.hinge.distance(self.lock)
    }

    /// Unit vector from hinge to lock, in the map.
    pub fn axis(&self) -> Point2 {
        (self.lock - self.hinge)
            .normalized()
            .unwrap_or(Point2::new(1.0, 0.0))
    }

    /// +1 when the leaf swings towards the left normal of the baseline, −1 otherwise.
    pub fn swing_sign(&self) -> f64 {
        match self.direction {
            OpeningDirection::Right => 1.0,
            OpeningDirection::Left => -1.0,
        }
    }

    /// Unit normal of the baseline pointing to the inside (the swing side), in the map.
    pub fn swing_normal(&self) -> Point2 {
        self.axis().perp().scale(self.swing_sign())
    }

    /// The right-handed door frame: origin at the hinge, +x towards the lock, +y the left normal.
    pub fn map_from_door(&self) -> Pose2 {
        Pose2::from_parts(self.hinge, self.axis().angle())
    }

    /// Maps a canonical door point (see module docs) into the map, metres.
    pub fn to_map(&self, p_canonical: Point2) -> Point2 {
        self.hinge + self.axis().scale(p_canonical.x) + self.swing_normal().scale(p_canonical.y)
    }

    /// Maps a map point into the canonical door frame, metres.
    pub fn from_map(&self, p_in_map: Point2) -> Point2 {
        let d = p_in_map - self.hinge;
        Point2::new(d.dot(self.axis()), d.dot(self.swing_normal()))
    }

    /// Keypoints in the map for a leaf opened by `opening_angle_rad`.
    pub fn keypoints_in_map(&self, opening_angle_rad: f64) -> DoorKeypoints {
        let corner = Point2::from_angle(opening_angle_rad).scale(self.geometry.leaf_reach());
        DoorKeypoints {
            hinge: self.hinge,
            lock: self.lock,
            corner: self.to_map(corner),
        }
    }

    /// Centre of the opening on the baseline, in the map.
    pub fn center(&self) -> Point2 {
        (self.hinge + self.lock).scale(0.5)
    }

    /// The clear passage through the opening along the baseline, `[lo, hi]` in canonical
    /// x, metres, for a leaf opened by `opening_angle_rad`: bounded by the jambs, the
    /// outside stops and the opened leaf's footprint along the baseline.
    pub fn clear_passage_x(&self, opening_angle_rad: f64) -> [f64; 2] {
        let g = &self.geometry;
        let w = self.width();
        let stop = g.hinge_offset + 0.5 * (g.width_inside - g.width_outside);
        let (sin, cos) = opening_angle_rad.sin_cos();
        let leaf_x = [g.hinge_offset, g.leaf_reach()]
            .into_iter()
            .flat_map(|u| [u * cos, u * cos + g.leaf_thickness * sin])
            .fold(0.0_f64, f64::max);
        let lock_stop = w - (stop + g.width_outside);
        [stop.max(leaf_x).min(w), (w - lock_stop.max(0.0)).max(0.0)]
    }

    /// The frame's pieces as canonical rectangles `[x0, x1, y0, y1]`, metres: the two
    /// jambs, the outside stops the closed leaf rests on (where the frame is deep enough),
    /// and the casings on both faces (where the geometry has them). The simulator builds
    /// its colliders from these; perception builds its wire-frame model from them.
    pub fn frame_rects(&self) -> Vec<[f64; 4]> {
        let g = &self.geometry;
        let w = self.width();
        let (y_in, y_out) = (g.frame_inside_y(), g.frame_outside_y());
        let mut rects = vec![
            [-g.jamb_width, 0.0, y_out, y_in],
            [w, w + g.jamb_width, y_out, y_in],
        ];
        // Stops on the outside: the leaf closes against them, so from outside only
        // `width_outside` of the board shows (seed 000 §5.1.2).
        if g.has_stops() {
            let stop_top = g.stop_face_y();
            let a = g.hinge_offset + 0.5 * (g.width_inside - g.width_outside);
            if a > MIN_FRAME_PIECE_M {
                rects.push([0.0, a, y_out, stop_top]);
            }
            if w - (a + g.width_outside) > MIN_FRAME_PIECE_M {
                rects.push([a + g.width_outside, w, y_out, stop_top]);
            }
        }
        if g.casing_width > MIN_FRAME_PIECE_M && g.casing_thickness > MIN_FRAME_PIECE_M {
            let (cw, ct, jw) = (g.casing_width, g.casing_thickness, g.jamb_width);
            for (y0, y1) in [(y_in, y_in + ct), (y_out - ct, y_out)] {
                rects.push([-jw - cw, -CASING_REVEAL_M, y0, y1]);
                rects.push([w + CASING_REVEAL_M, w + jw + cw, y0, y1]);
            }
        }
        rects
    }

    /// Canonical x of the opening's two vertical edges that a sensor outside sees,
    /// `[hinge side, lock side]`, metres: the stops' inner corners where the frame has
    /// stops (they cover the jambs' corners from outside), else the jambs' faces.
    pub fn outside_edges_x(&self) -> [f64; 2] {
        let g = &self.geometry;
        let w = self.width();
        if !g.has_stops() {
            return [0.0, w];
        }
        let stop = g.hinge_offset + 0.5 * (g.width_inside - g.width_outside);
        [stop.clamp(0.0, w), (stop + g.width_outside).clamp(0.0, w)]
    }

    /// From which side a map point sees the door.
    pub fn side_of(&self, p_in_map: Point2) -> ViewSide {
        if self.from_map(p_in_map).y >= 0.0 {
            ViewSide::Inside
        } else {
            ViewSide::Outside
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(direction: OpeningDirection) -> DoorEntry {
        DoorEntry {
            id: "d".into(),
            hinge: Point2::new(0.0, 0.0),
            lock: Point2::new(0.9, 0.0),
            direction,
            geometry: DoorGeometry {
                width_inside: 0.88,
                width_outside: 0.84,
                hinge_offset: 0.01,
                depth_inside: 0.0,
                depth_outside: 0.02,
                leaf_thickness: 0.04,
                jamb_width: 0.05,
                casing_width: 0.0,
                casing_thickness: 0.0,
                frame_wall_gap: 0.0,
                handle_offset: 0.06,
                handle_height: 1.05,
            },
        }
    }

    #[test]
    fn din_right_door_swings_to_the_left_normal_of_the_baseline() {
        let right = entry(OpeningDirection::Right);
        assert!((right.swing_normal().y - 1.0).abs() < 1e-12);
        let left = entry(OpeningDirection::Left);
        assert!((left.swing_normal().y + 1.0).abs() < 1e-12);
    }

    #[test]
    fn corner_of_a_quarter_open_leaf_lies_on_the_swing_normal() {
        let door = entry(OpeningDirection::Left);
        let k = door.keypoints_in_map(std::f64::consts::FRAC_PI_2);
        assert!(k.corner.x.abs() < 1e-12);
        assert!((k.corner.y + 0.89).abs() < 1e-12);
    }

    #[test]
    fn leaf_wider_than_opening_is_rejected() {
        let door = entry(OpeningDirection::Left);
        let err = door.geometry.validate(0.85);
        assert!(matches!(
            err,
            Err(DoorGeometryError::LeafWiderThanOpening { .. })
        ));
        assert!(door.geometry.validate(door.width()).is_ok());
    }

    #[test]
    fn fully_open_leaf_leaves_the_opening_but_its_thickness() {
        let door = entry(OpeningDirection::Left);
        let [lo, hi] = door.clear_passage_x(std::f64::consts::FRAC_PI_2);
        assert!((lo - 0.04).abs() < 1e-9, "lo {lo}");
        assert!((hi - 0.87).abs() < 1e-9, "hi {hi}");
        let [lo_half, _] = door.clear_passage_x(std::f64::consts::FRAC_PI_4);
        assert!(lo_half > 0.6);
    }

    #[test]
    fn outside_edges_are_the_stops_inner_corners_or_the_jambs_without_stops() {
        let mut door = entry(OpeningDirection::Left);
        // Stops reach from the jambs to 0.01 + 0.02 = 0.03 and 0.03 + 0.84 = 0.87.
        let [h, l] = door.outside_edges_x();
        assert!(
            (h - 0.03).abs() < 1e-12 && (l - 0.87).abs() < 1e-12,
            "{h} {l}"
        );
        door.geometry.depth_outside = 0.0;
        assert!(!door.geometry.has_stops());
        assert_eq!(door.outside_edges_x(), [0.0, door.width()]);
    }

    #[test]
    fn state_from_angle_thresholds() {
        assert_eq!(
            DoorState::from_angle(0.3_f64.to_radians(), false),
            DoorState::Closed
        );
        assert_eq!(
            DoorState::from_angle(5f64.to_radians(), false),
            DoorState::Unlatched
        );
        assert_eq!(
            DoorState::from_angle(40f64.to_radians(), false),
            DoorState::PartlyOpen
        );
        assert_eq!(
            DoorState::from_angle(90f64.to_radians(), false),
            DoorState::FullyOpen
        );
        assert_eq!(
            DoorState::from_angle(90f64.to_radians(), true),
            DoorState::Closed
        );
    }
}
