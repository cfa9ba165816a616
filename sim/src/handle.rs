//! The door handle as a spring-loaded lever (seed 002 §4.2 turns it by pushing its
//! contact point along a circle about the pivot).
//!
//! The lever turns about the pivot axis, the leaf's face normal; at rest it points from
//! the pivot towards the hinge. Everything here is in the lever frame: `u` along the
//! lever at rest (from the pivot to its free end), `n` out of the leaf face measured from
//! the lever's centre line, `z` up from the pivot, metres. The lever's angle `θ` is
//! measured downwards from rest (the way a handle is pressed), radians.
//!
//! Quasi-static: the return spring's torque `τ_s(θ) = preload + k·θ` balances whatever
//! torque the arm's tip applies, the lever stops at `max`, and a tip that presses past
//! the balance is held on the lever's surface. The latch is released while `θ` is at
//! least `release` (the world acts on that). A tip off the lever's centre line by more
//! than the slip tolerance, or beyond its free end, loses it: the lever springs back
//! (seed 002 §5 reports the handle twice "not pushed far enough" this way).

use serde::{Deserialize, Serialize};

/// A lever handle's geometry and spring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandleSpec {
    /// Pivot to free end, metres.
    pub lever_length_m: f64,
    /// Distance of the lever's centre line from the leaf face, metres.
    pub standoff_m: f64,
    /// Angle past which the latch is released, degrees.
    pub release_deg: f64,
    /// Stop of the lever, degrees.
    pub max_deg: f64,
    /// Return-spring torque at rest, N·m.
    pub preload_nm: f64,
    /// Return-spring stiffness, N·m/rad.
    pub stiffness_nm_per_rad: f64,
    /// A tip further than this from the lever's centre line (across it) slips off, metres.
    pub slip_tolerance_m: f64,
}

impl Default for HandleSpec {
    /// The lever the renderer draws: 0.13 m long, 0.055 m off the face; released at 30°
    /// of a 45° throw; about 14 N at 9 cm from the pivot to release.
    fn default() -> Self {
        Self {
            lever_length_m: 0.13,
            standoff_m: 0.055,
            release_deg: 30.0,
            max_deg: 45.0,
            preload_nm: 0.5,
            stiffness_nm_per_rad: 1.5,
            slip_tolerance_m: 0.02,
        }
    }
}

/// What the tip does to the lever in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Touch {
    /// Not on the lever.
    Free,
    /// On the lever: the tip rests on it at `tip_in_lever_m` (held there if the arm would
    /// go further), pressing with `force_n`.
    Holding {
        /// Where the lever holds the tip, lever frame, metres.
        tip_in_lever_m: [f64; 3],
        /// Contact force between tip and lever, newtons.
        force_n: f64,
    },
    /// It was on the lever and lost it this step.
    Slipped,
}

/// A lever handle's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeverHandle {
    spec: HandleSpec,
    angle_rad: f64,
    holding: bool,
    /// Whether the tip was last seen over the lever and above it: only a tip that comes
    /// down onto the lever catches it (one arriving beside or below passes it).
    above: bool,
}

impl LeverHandle {
    /// A handle at rest.
    pub fn new(spec: HandleSpec) -> Self {
        Self {
            spec,
            angle_rad: 0.0,
            holding: false,
            above: false,
        }
    }

    /// The lever's angle below rest, radians.
    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// Whether the lever is turned far enough to release the latch.
    pub fn releases_latch(&self) -> bool {
        self.angle_rad >= self.spec.release_deg.to_radians()
    }

    /// The spec.
    pub fn spec(&self) -> &HandleSpec {
        &self.spec
    }

    /// The return spring's torque at `angle_rad`, N·m.
    fn spring_nm(&self, angle_rad: f64) -> f64 {
        self.spec.preload_nm + self.spec.stiffness_nm_per_rad * angle_rad
    }

    /// One step with the arm's tip at `tip_in_lever_m` pressing with `force_in_lever_n`
    /// (the force the arm would apply where it is blocked; zero for none).
    pub fn step(&mut self, tip_in_lever_m: [f64; 3], force_in_lever_n: [f64; 3]) -> Touch {
        let [u, n, z] = tip_in_lever_m;
        let reach = u.hypot(z);
        // The tip's angle about the pivot below the rest direction.
        let phi = (-z).atan2(u);
        let over_lever = n.abs() <= self.spec.slip_tolerance_m
            && u > 0.0
            && reach <= self.spec.lever_length_m
            && phi >= -0.5 * std::f64::consts::FRAC_PI_2;
        if !over_lever || phi < 0.0 || !(self.above || self.holding) {
            let slipped = self.holding && !over_lever;
            self.angle_rad = 0.0;
            self.holding = false;
            self.above = over_lever && phi < 0.0;
            return if slipped { Touch::Slipped } else { Touch::Free };
        }
        // The torque the arm's force turns the lever down with.
        let tangent = [-phi.sin(), -phi.cos()];
        let torque = reach * (force_in_lever_n[0] * tangent[0] + force_in_lever_n[2] * tangent[1]);
        let max = self.spec.max_deg.to_radians();
        let balance =
            ((torque - self.spec.preload_nm) / self.spec.stiffness_nm_per_rad).clamp(0.0, max);
        // The lever follows the tip down as far as the arm's torque holds it.
        let angle = phi.min(balance).min(max);
        self.angle_rad = angle;
        self.holding = true;
        Touch::Holding {
            tip_in_lever_m: [reach * angle.cos(), n, -reach * angle.sin()],
            force_n: self.spring_nm(angle) / reach.max(1e-3),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tip `r` from the pivot at `deg` below rest, `n` off the centre line.
    fn tip(r: f64, deg: f64, n: f64) -> [f64; 3] {
        let a = deg.to_radians();
        [r * a.cos(), n, -r * a.sin()]
    }

    /// A downward force of `f` newtons.
    fn down(f: f64) -> [f64; 3] {
        [0.0, 0.0, -f]
    }

    /// A handle the tip has come down onto from above.
    fn approached() -> LeverHandle {
        let mut h = LeverHandle::new(HandleSpec::default());
        assert_eq!(h.step(tip(0.09, -10.0, 0.0), [0.0; 3]), Touch::Free);
        h
    }

    #[test]
    fn a_tip_arriving_below_the_lever_does_not_catch_it() {
        let mut h = LeverHandle::new(HandleSpec::default());
        assert_eq!(h.step(tip(0.09, 20.0, 0.0), down(40.0)), Touch::Free);
        assert_eq!(h.angle_rad(), 0.0);
        // From above it does.
        let mut h = approached();
        assert!(matches!(
            h.step(tip(0.09, 20.0, 0.0), down(40.0)),
            Touch::Holding { .. }
        ));
    }

    #[test]
    fn the_latch_is_released_only_past_the_release_angle() {
        let mut h = approached();
        // 25° with ample force: turned, not released.
        h.step(tip(0.09, 25.0, 0.0), down(40.0));
        assert!((h.angle_rad() - 25f64.to_radians()).abs() < 1e-9);
        assert!(!h.releases_latch());
        h.step(tip(0.09, 32.0, 0.0), down(40.0));
        assert!(h.releases_latch());
    }

    #[test]
    fn a_weak_push_stops_where_the_spring_balances_it() {
        let mut h = approached();
        // 10 N along the circle at 9 cm: 0.9 N·m against 0.5 + 1.5·θ → θ = 0.267 rad.
        let a = 40f64.to_radians();
        let along_circle = [-10.0 * a.sin(), 0.0, -10.0 * a.cos()];
        let touch = h.step(tip(0.09, 40.0, 0.0), along_circle);
        assert!(
            (h.angle_rad() - 0.4 / 1.5).abs() < 1e-9,
            "{}",
            h.angle_rad()
        );
        assert!(!h.releases_latch());
        let Touch::Holding {
            tip_in_lever_m,
            force_n,
        } = touch
        else {
            panic!("{touch:?}");
        };
        // Held on the lever's surface, pressing with the spring's force.
        assert!((tip_in_lever_m[2] + 0.09 * (0.4f64 / 1.5).sin()).abs() < 1e-9);
        assert!((force_n - 10.0).abs() < 1e-9, "{force_n}");
    }

    #[test]
    fn a_straight_down_push_turns_the_lever_by_its_moment_only() {
        let mut h = approached();
        // 10 N down at 40°: the moment arm is 0.09·cos 40°.
        h.step(tip(0.09, 40.0, 0.0), down(10.0));
        let expected = (0.9 * 40f64.to_radians().cos() - 0.5) / 1.5;
        assert!((h.angle_rad() - expected).abs() < 1e-9, "{}", h.angle_rad());
    }

    #[test]
    fn the_lever_springs_back_when_the_tip_lifts() {
        let mut h = approached();
        h.step(tip(0.09, 35.0, 0.0), down(40.0));
        assert!(h.releases_latch());
        assert_eq!(h.step(tip(0.09, -10.0, 0.0), [0.0; 3]), Touch::Free);
        assert_eq!(h.angle_rad(), 0.0);
    }

    #[test]
    fn a_contact_3_cm_off_the_lever_slips() {
        let mut h = approached();
        assert!(matches!(
            h.step(tip(0.09, 20.0, 0.01), down(40.0)),
            Touch::Holding { .. }
        ));
        assert_eq!(h.step(tip(0.09, 35.0, 0.03), down(40.0)), Touch::Slipped);
        assert!(!h.releases_latch());
        // A straight-down press slides off the free end as the lever turns.
        let mut h = LeverHandle::new(HandleSpec::default());
        h.step(tip(0.12, -5.0, 0.0), [0.0; 3]);
        h.step(tip(0.12, 10.0, 0.0), down(40.0));
        let straight_down = [0.12 * 10f64.to_radians().cos(), 0.0, -0.07];
        assert_eq!(h.step(straight_down, down(40.0)), Touch::Slipped);
    }
}
