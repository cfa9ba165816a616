//! Where the arm presses to open a closed door (seed 002 §4.2): along the circle that
//! turns the lever handle about its pivot, then into the face through the held lever,
//! then on the leaf's face as it swings.
//!
//! All points are in the base frame (metres, z above the floor). The leaf is known
//! from the door estimate: the handle pivot on the robot's face, and the leaf's
//! direction from that pivot towards the hinge; the face normal is the one towards the
//! robot.

use doorsim_msgs::Point2;
use serde::{Deserialize, Serialize};

/// The robot's model of a lever handle and how it opens a door with it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OpeningGains {
    /// Distance of the base centre from the door plane while unlatching, metres (seed
    /// 002 §4.2 approaches to about 55 cm).
    pub working_distance_m: f64,
    /// Where on the lever the tip presses, from the pivot, metres.
    pub lever_contact_m: f64,
    /// The lever's centre line off the leaf face, metres.
    pub lever_standoff_m: f64,
    /// The circle starts this far above the lever, degrees (negative: above rest).
    pub start_deg: f64,
    /// … and turns the lever this far below rest, degrees.
    pub turn_deg: f64,
    /// Speed along the circle, degrees per second.
    pub turn_rate_degps: f64,
    /// The reach comes down onto the lever from this far above the circle's start,
    /// metres.
    pub approach_height_m: f64,
    /// The tip counts as at the start of the circle this close, metres.
    pub reach_tolerance_m: f64,
    /// The reach gives up (and turns from where it is) after this, seconds.
    pub reach_timeout_s: f64,
    /// The leaf counts as moving off its latch at this opening, degrees.
    pub cracked_deg: f64,
    /// A leaf not cracked this long after the push through the handle is still latched,
    /// seconds.
    pub crack_timeout_s: f64,
    /// How fast the face push sweeps on when it has lost the leaf, degrees per second.
    pub sweep_rate_degps: f64,
    /// Farthest face point the tip is sent to, from the base centre, metres.
    pub push_reach_m: f64,
    /// Nearest face point to the hinge the tip pushes at, metres.
    pub min_push_radius_m: f64,
    /// Retries of the unlatch before the traversal fails.
    pub max_retries: u32,
    /// How far each retry moves the lever it seeks towards the robot (negative: into
    /// the face), metres, in turn.
    pub retry_offsets_m: [f64; 3],
    /// How far each retry slides the lever it seeks along the face towards the hinge
    /// (negative: towards the free edge), metres, in turn: the probes find the face's
    /// depth, not where along it the handle is.
    pub retry_slides_m: [f64; 3],
    /// The face probe before the first reach (the force feedback seed 002 §5 wishes
    /// for): the tip touches the leaf this far above the handle pivot, metres, clear of
    /// the lever …
    pub probe_height_m: f64,
    /// … starting this far off the estimated face, metres …
    pub probe_start_m: f64,
    /// … moving in at this speed, metres per second …
    pub probe_speed_mps: f64,
    /// … to at most this far behind the estimated face, metres; no touch by then
    /// leaves the estimate as it is. A second touch this far from the first towards the
    /// hinge gives the face's direction, metres.
    pub probe_spacing_m: f64,
    /// See [`Self::probe_spacing_m`].
    pub probe_depth_m: f64,
}

impl Default for OpeningGains {
    fn default() -> Self {
        Self {
            working_distance_m: 0.55,
            lever_contact_m: 0.09,
            lever_standoff_m: 0.055,
            start_deg: -12.0,
            turn_deg: 42.0,
            turn_rate_degps: 25.0,
            approach_height_m: 0.05,
            reach_tolerance_m: 0.025,
            reach_timeout_s: 6.0,
            cracked_deg: 2.0,
            crack_timeout_s: 3.0,
            sweep_rate_degps: 15.0,
            push_reach_m: 0.72,
            min_push_radius_m: 0.15,
            max_retries: 3,
            retry_offsets_m: [0.0, 0.0, 0.015],
            retry_slides_m: [0.02, -0.02, 0.0],
            probe_height_m: 0.10,
            probe_start_m: 0.08,
            probe_speed_mps: 0.04,
            probe_depth_m: 0.06,
            probe_spacing_m: 0.15,
        }
    }
}

/// A point to press at and the direction to press along, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Press {
    /// Contact point, metres.
    pub point_m: [f64; 3],
    /// Unit direction.
    pub direction: [f64; 3],
}

/// A camera's bearing to a mark on the handle (seed 002 §4.1: the keyslot), base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandleBearing {
    /// The camera's optical centre, metres.
    pub origin_m: [f64; 3],
    /// Unit direction of the ray through the mark.
    pub direction: [f64; 3],
    /// How far below the pivot the mark is, metres (the keyslot under the lever).
    pub below_pivot_m: f64,
    /// How far the mark stands off the face, metres (the keyslot on its key plate).
    pub off_face_m: f64,
    /// The mark's distance along the ray from stereo, metres, if the camera has a pair
    /// (seed 002 §4.2).
    pub range_m: Option<f64>,
}

/// How far a bearing's mark may lie from the pivot's expected height, and along the face
/// from where the estimate has the pivot, metres, to be taken.
const BEARING_HEIGHT_TOLERANCE_M: f64 = 0.06;
const BEARING_ALONG_LIMIT_M: f64 = 0.10;
/// How far the stereo range may differ from where the ray meets the face, metres: a
/// larger gap is a mark not on this face.
const BEARING_RANGE_TOLERANCE_M: f64 = 0.05;

/// The leaf as the arm needs it, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeafInBase {
    /// The handle pivot on the leaf's face line (its free-corner side), metres; z is
    /// the handle height.
    pub handle_m: [f64; 3],
    /// Unit direction along the leaf from the handle towards the hinge.
    pub toward_hinge: Point2,
    /// Distance from the handle to the hinge, metres.
    pub handle_radius_m: f64,
}

impl LeafInBase {
    /// The face normal towards the base origin (unit).
    pub fn normal_to_robot(&self) -> Point2 {
        let n = self.toward_hinge.perp();
        let to_robot = Point2::new(-self.handle_m[0], -self.handle_m[1]);
        if n.dot(to_robot) >= 0.0 {
            n
        } else {
            n.scale(-1.0)
        }
    }

    /// The point of the lever's circle `deg` below rest (base frame) and the tangent
    /// that turns the lever down.
    pub fn on_lever_circle(&self, g: &OpeningGains, deg: f64) -> Press {
        let a = deg.to_radians();
        let n = self.normal_to_robot().scale(g.lever_standoff_m);
        let u = self.toward_hinge;
        let r = g.lever_contact_m;
        let [x, y, z] = self.handle_m;
        Press {
            point_m: [
                x + n.x + r * a.cos() * u.x,
                y + n.y + r * a.cos() * u.y,
                z - r * a.sin(),
            ],
            direction: [-a.sin() * u.x, -a.sin() * u.y, -a.cos()],
        }
    }

    /// Above the circle's start by `approach_height_m`: where the reach goes first, so
    /// that the tip comes down onto the lever.
    /// The face probe's target `travelled_m` after it started moving in: above the
    /// pivot (`second`: [`OpeningGains::probe_spacing_m`] from it towards the hinge),
    /// [`OpeningGains::probe_start_m`] off the face less the distance travelled (to
    /// [`OpeningGains::probe_depth_m`] behind it), pressing into the face.
    pub fn probe(&self, g: &OpeningGains, travelled_m: f64, second: bool) -> Press {
        let normal = self.normal_to_robot();
        let along = self
            .toward_hinge
            .scale(if second { g.probe_spacing_m } else { 0.0 });
        let off = normal.scale((g.probe_start_m - travelled_m).max(-g.probe_depth_m)) + along;
        let [x, y, z] = self.handle_m;
        Press {
            point_m: [x + off.x, y + off.y, z + g.probe_height_m],
            direction: [-normal.x, -normal.y, 0.0],
        }
    }

    /// How far the face lies towards the robot from where this leaf has it, metres,
    /// from a tip of `tip_radius_m` at `tip_m` touching it.
    pub fn face_offset(&self, tip_m: [f64; 3], tip_radius_m: f64) -> f64 {
        let from_handle = Point2::new(tip_m[0] - self.handle_m[0], tip_m[1] - self.handle_m[1]);
        from_handle.dot(self.normal_to_robot()) - tip_radius_m
    }

    /// This leaf moved to the face two probes felt: `offsets_m` nearer the robot at the
    /// pivot and `spacing_m` towards the hinge from it, metres.
    pub fn probed(&self, offsets_m: [f64; 2], spacing_m: f64) -> LeafInBase {
        let normal = self.normal_to_robot();
        let turn = (offsets_m[1] - offsets_m[0]) / spacing_m.max(1e-6);
        let toward_hinge = (self.toward_hinge + normal.scale(turn))
            .normalized()
            .unwrap_or(self.toward_hinge);
        LeafInBase {
            toward_hinge,
            ..self.shifted(offsets_m[0])
        }
    }

    /// The start of the reach: the lever circle's start, [`OpeningGains::approach_height_m`]
    /// higher.
    pub fn above_lever(&self, g: &OpeningGains) -> Press {
        let mut press = self.on_lever_circle(g, g.start_deg);
        press.point_m[2] += g.approach_height_m;
        press
    }

    /// The leaf's opening angle (radians) told by the arm's tip at `tip_m` (base frame)
    /// when it touches the leaf `standoff_m` off its robot-side face (the lever's
    /// standoff through the handle, the tip's radius on the face), from the tip's depth
    /// behind the closed face and its distance from the hinge. The arm senses the leaf
    /// where the LiDAR, this close, may not.
    pub fn opening_at_tip(&self, tip_m: [f64; 3], standoff_m: f64) -> f64 {
        let handle = Point2::new(self.handle_m[0], self.handle_m[1]);
        let hinge = handle + self.toward_hinge.scale(self.handle_radius_m);
        let from_hinge = Point2::new(tip_m[0], tip_m[1]) - hinge;
        // The tip is `standoff_m` off the face at `along` from the hinge: it is `radius`
        // from the hinge, at `depth = along·sin α − standoff·cos α` behind the closed face.
        let radius = from_hinge.norm().max(standoff_m + 1e-3);
        let along = (radius * radius - standoff_m * standoff_m).sqrt();
        let depth = -from_hinge.dot(self.normal_to_robot());
        (depth / radius).clamp(-1.0, 1.0).asin() + standoff_m.atan2(along)
    }

    /// Where along the face (towards the hinge, metres from this leaf's pivot) the handle
    /// `bearing` sees lies: its ray met with this leaf's face. `None` when the ray misses
    /// the face, meets it at a height the mark cannot have, too far from the pivot, or
    /// (with a stereo range) where the stereo pair does not see the mark.
    pub fn along_of(&self, bearing: &HandleBearing) -> Option<f64> {
        let n = self.normal_to_robot();
        let [ox, oy, oz] = bearing.origin_m;
        let [dx, dy, dz] = bearing.direction;
        let towards = dx * n.x + dy * n.y;
        if towards > -1e-3 {
            return None;
        }
        let [hx, hy, hz] = self.handle_m;
        // The plane the mark lies in: the face moved towards the robot by its standoff.
        let (px, py) = (hx + bearing.off_face_m * n.x, hy + bearing.off_face_m * n.y);
        let t = ((px - ox) * n.x + (py - oy) * n.y) / towards;
        let p = [ox + t * dx, oy + t * dy, oz + t * dz];
        let along = (p[0] - px) * self.toward_hinge.x + (p[1] - py) * self.toward_hinge.y;
        let height_ok = (p[2] - (hz - bearing.below_pivot_m)).abs() <= BEARING_HEIGHT_TOLERANCE_M;
        let range_ok = bearing
            .range_m
            .is_none_or(|r| (r - t).abs() <= BEARING_RANGE_TOLERANCE_M);
        (t > 0.0 && height_ok && range_ok && along.abs() <= BEARING_ALONG_LIMIT_M).then_some(along)
    }

    /// This leaf with its handle slid `along_m` along the face towards the hinge.
    pub fn slid(&self, along_m: f64) -> LeafInBase {
        let d = self.toward_hinge.scale(along_m);
        LeafInBase {
            handle_m: [
                self.handle_m[0] + d.x,
                self.handle_m[1] + d.y,
                self.handle_m[2],
            ],
            handle_radius_m: self.handle_radius_m - along_m,
            ..*self
        }
    }

    /// The same leaf with its face `offset_m` nearer the robot (metres).
    pub fn shifted(&self, offset_m: f64) -> LeafInBase {
        let n = self.normal_to_robot().scale(offset_m);
        LeafInBase {
            handle_m: [
                self.handle_m[0] + n.x,
                self.handle_m[1] + n.y,
                self.handle_m[2],
            ],
            ..*self
        }
    }

    /// Holding the lever turned, pressing into the face and down at once.
    pub fn through_handle(&self, g: &OpeningGains) -> Press {
        let held = self.on_lever_circle(g, g.turn_deg);
        let into = self.normal_to_robot().scale(-1.0);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        Press {
            direction: [s * into.x, s * into.y, -s],
            ..held
        }
    }

    /// A point on the face to push the leaf open at: as far from the hinge as the arm
    /// reaches (`reaches` says whether a contact point, pressed along the direction,
    /// is within reach; at least `min_push_radius_m` from the hinge), pressing into the
    /// face.
    pub fn face_push(
        &self,
        g: &OpeningGains,
        tip_radius_m: f64,
        reaches: impl Fn(&Press) -> bool,
    ) -> Press {
        let normal = self.normal_to_robot();
        let off = normal.scale(tip_radius_m);
        let handle = Point2::new(self.handle_m[0], self.handle_m[1]);
        let hinge = handle + self.toward_hinge.scale(self.handle_radius_m);
        let into = normal.scale(-1.0);
        let at = |radius: f64| {
            let p = hinge - self.toward_hinge.scale(radius) + off;
            Press {
                point_m: [p.x, p.y, self.handle_m[2] - 0.05],
                direction: [into.x, into.y, 0.0],
            }
        };
        // Radii from the hinge, largest first, in 1 cm steps.
        let steps = (self.handle_radius_m / 0.01).floor() as i32;
        (0..=steps)
            .map(|k| self.handle_radius_m - 0.01 * f64::from(k))
            .take_while(|&r| r >= g.min_push_radius_m)
            .map(at)
            .find(|p| reaches(p))
            .unwrap_or_else(|| at(g.min_push_radius_m))
    }

    /// Whether `press` lies within `push_reach_m` of the base centre (for an arm whose
    /// kinematics the stack does not know).
    pub fn within_reach(g: &OpeningGains, press: &Press) -> bool {
        press.point_m[0].hypot(press.point_m[1]) <= g.push_reach_m
    }

    /// The same leaf swung open by `angle_rad` about its hinge, away from the robot.
    pub fn swung(&self, angle_rad: f64) -> LeafInBase {
        let handle = Point2::new(self.handle_m[0], self.handle_m[1]);
        let hinge = handle + self.toward_hinge.scale(self.handle_radius_m);
        // Away from the robot: the handle turns towards −normal.
        let away = self.normal_to_robot().scale(-1.0);
        let sign = if self.toward_hinge.scale(-1.0).cross(away) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let rotate = doorsim_msgs::Pose2::new(0.0, 0.0, sign * angle_rad);
        let from_hinge = rotate.transform_vector(handle - hinge);
        let swung = hinge + from_hinge;
        LeafInBase {
            handle_m: [swung.x, swung.y, self.handle_m[2]],
            toward_hinge: from_hinge.scale(-1.0 / from_hinge.norm().max(1e-9)),
            handle_radius_m: self.handle_radius_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed leaf 0.55 m ahead of the base: handle 0.3 m to the left, hinge 0.83 m
    /// further right (along −y).
    fn leaf() -> LeafInBase {
        LeafInBase {
            handle_m: [0.55, 0.3, 1.05],
            toward_hinge: Point2::new(0.0, -1.0),
            handle_radius_m: 0.83,
        }
    }

    #[test]
    fn two_probes_move_the_face_and_turn_it_to_where_they_touched() {
        let g = OpeningGains::default();
        let l = leaf();
        // Touched 1 cm nearer the robot at the pivot and 3 cm nearer 15 cm towards the
        // hinge: the face is shifted 1 cm and turned atan(2/15).
        let p = l.probed([0.01, 0.03], g.probe_spacing_m);
        assert!((p.handle_m[0] - 0.54).abs() < 1e-12 && p.handle_m[1] == 0.3);
        let turned = p
            .toward_hinge
            .cross(l.toward_hinge)
            .atan2(p.toward_hinge.dot(l.toward_hinge));
        assert!(
            (turned.abs() - (0.02f64 / 0.15).atan()).abs() < 1e-12,
            "{turned}"
        );
        // The second probe's point lies on the moved face.
        let second = l.probe(&g, g.probe_start_m - 0.02 - 0.03, true).point_m;
        let on_face = p.face_offset(second, 0.02);
        assert!(on_face.abs() < 2e-3, "{on_face}");
        // A probe that felt nothing moves nothing.
        assert_eq!(l.probed([0.0, 0.0], g.probe_spacing_m), l);
    }

    #[test]
    fn a_bearing_to_the_keyslot_tells_how_far_along_the_face_the_pivot_is() {
        let l = leaf();
        let origin_m = [0.1, 0.0, 1.2];
        let towards = |p: [f64; 3]| {
            let d = [0, 1, 2].map(|i| p[i] - origin_m[i]);
            let n = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            HandleBearing {
                origin_m,
                direction: d.map(|x| x / n),
                below_pivot_m: 0.15,
                off_face_m: 0.0,
                range_m: None,
            }
        };
        // The keyslot 2 cm nearer the hinge than the estimate has the pivot, 15 cm below.
        let along = l.along_of(&towards([0.55, 0.28, 0.90]));
        assert!(along.is_some_and(|a| (a - 0.02).abs() < 1e-12), "{along:?}");
        let slid = l.slid(0.02);
        assert!(
            slid.along_of(&towards([0.55, 0.28, 0.90]))
                .is_some_and(|a| a.abs() < 1e-12)
        );
        // A mark 20 cm from the expected height, or a ray away from the face: not taken.
        assert_eq!(l.along_of(&towards([0.55, 0.28, 1.10])), None);
        assert_eq!(l.along_of(&towards([-0.55, 0.28, 0.90])), None);
        // A stereo range that agrees is taken; one 10 cm short (a mark off the face) is not.
        let seen = towards([0.55, 0.28, 0.90]);
        let range = (0..3)
            .map(|i| ([0.55, 0.28, 0.90][i] - origin_m[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let agrees = HandleBearing {
            range_m: Some(range + 0.01),
            ..seen
        };
        assert!(l.along_of(&agrees).is_some());
        let short = HandleBearing {
            range_m: Some(range - 0.10),
            ..seen
        };
        assert_eq!(l.along_of(&short), None);
        // A mark standing 7 mm off the face (a keyslot on its plate) is met in its own plane.
        let proud = HandleBearing {
            off_face_m: 0.007,
            ..towards([0.543, 0.28, 0.90])
        };
        assert!(l.along_of(&proud).is_some_and(|a| (a - 0.02).abs() < 1e-12));
    }

    #[test]
    fn the_lever_circle_keeps_its_radius_about_the_pivot_and_turns_down() {
        let g = OpeningGains::default();
        let l = leaf();
        assert_eq!(l.normal_to_robot(), Point2::new(-1.0, 0.0));
        for deg in [-12.0, 0.0, 20.0, 42.0] {
            let p = l.on_lever_circle(&g, deg);
            let pivot = [0.55 - 0.055, 0.3, 1.05];
            let d: Vec<f64> = (0..3).map(|i| p.point_m[i] - pivot[i]).collect();
            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            assert!((r - 0.09).abs() < 1e-12, "{deg}: {r}");
            // The tangent is perpendicular to the radius and has a downward part.
            let dot: f64 = (0..3).map(|i| d[i] * p.direction[i]).sum();
            assert!(dot.abs() < 1e-12 && p.direction[2] < 0.0);
        }
        // Rest: 9 cm from the pivot towards the hinge, at handle height.
        let rest = l.on_lever_circle(&g, 0.0).point_m;
        assert!((rest[1] - 0.21).abs() < 1e-12 && (rest[2] - 1.05).abs() < 1e-12);
    }

    #[test]
    fn the_tip_on_a_swung_leaf_tells_its_opening_angle() {
        let l = leaf();
        // Hinge at (0.55, −0.53); the face swings away from the robot (+x).
        let hinge = Point2::new(0.55, -0.53);
        for deg in [0.0f64, 2.0, 30.0, 70.0] {
            let a = deg.to_radians();
            // A point on the face 0.6 m from the hinge, the tip 2 cm off it.
            let on_face = hinge + Point2::new(a.sin(), a.cos()).scale(0.6);
            let tip = on_face + Point2::new(-a.cos(), a.sin()).scale(0.02);
            let told = l.opening_at_tip([tip.x, tip.y, 1.0], 0.02);
            assert!((told - a).abs() < 1e-9, "{deg}: {}", told.to_degrees());
        }
    }

    #[test]
    fn a_swung_leaf_turns_its_handle_about_the_hinge_away_from_the_robot() {
        let l = leaf().swung(30f64.to_radians());
        let hinge = Point2::new(0.55, -0.53);
        let handle = Point2::new(l.handle_m[0], l.handle_m[1]);
        assert!((handle.distance(hinge) - 0.83).abs() < 1e-12);
        // Away from the robot is +x.
        assert!((handle.x - (0.55 + 0.83 * 0.5)).abs() < 1e-12, "{handle:?}");
        // Its opening, felt at its own face, is the swing.
        let p = l.face_push(&OpeningGains::default(), 0.02, |_| true);
        let told = leaf().opening_at_tip(p.point_m, 0.02);
        assert!(
            (told - 30f64.to_radians()).abs() < 1e-9,
            "{}",
            told.to_degrees()
        );
    }

    #[test]
    fn the_face_push_point_is_the_farthest_from_the_hinge_within_reach() {
        let g = OpeningGains::default();
        // Within reach: at the handle, the tip's radius off the face.
        let reach = |p: &Press| LeafInBase::within_reach(&g, p);
        let p = leaf().face_push(&g, 0.02, reach);
        assert!((p.point_m[0] - 0.53).abs() < 1e-12 && (p.point_m[1] - 0.3).abs() < 1e-12);
        assert_eq!(p.direction, [1.0, 0.0, 0.0]);
        // Further away the point moves towards the hinge until it is within reach.
        let far = LeafInBase {
            handle_m: [0.68, 0.3, 1.05],
            ..leaf()
        };
        let p = far.face_push(&g, 0.02, reach);
        assert!((p.point_m[1] - 0.28).abs() < 1e-9, "{:?}", p.point_m);
        assert!(p.point_m[0].hypot(p.point_m[1]) <= g.push_reach_m);
    }
}
