//! The simulated door leaf against its stated model,
//! `I·θ″ + c·θ′ + k·θ + F·sgn θ′ = 0` with stiction and an inelastic stop at θ = 0,
//! solved independently here (closed form where one exists, otherwise a fine RK4 with exact
//! handling of the friction's sign changes and of the stop). Every case must agree to 0.5°
//! over the whole swing.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use doorsim_msgs::{DoorEntry, DoorGeometry, OpeningDirection, Point2, Pose2};
use doorsim_sim::{DoorDynamics, DoorSpec, Footprint, RobotSpec, Sim, WallSpec, WorldSpec};

const DT_S: f64 = 0.01;
const TOLERANCE_DEG: f64 = 0.5;

/// The hinge model's coefficients: inertia (kg·m²), damping c (N·m·s/rad), closer k
/// (N·m/rad), friction F (N·m).
#[derive(Debug, Clone, Copy)]
struct Model {
    inertia: f64,
    c: f64,
    k: f64,
    f: f64,
}

impl Model {
    /// θ″ at (θ, θ′) while moving (θ′ ≠ 0), friction opposing `moving_sign`.
    fn accel(&self, angle: f64, rate: f64, moving_sign: f64) -> f64 {
        (-self.c * rate - self.k * angle - self.f * moving_sign) / self.inertia
    }

    /// θ(t) sampled every `dt_s` for `steps` steps, from rest or a given rate.
    fn solve(&self, angle0: f64, rate0: f64, dt_s: f64, steps: usize) -> Vec<f64> {
        const SUB: usize = 200;
        let h = dt_s / SUB as f64;
        let (mut angle, mut rate) = (angle0, rate0);
        let mut out = Vec::with_capacity(steps);
        for _ in 0..steps {
            for _ in 0..SUB {
                (angle, rate) = self.rk4_with_events(angle, rate, h);
            }
            out.push(angle);
        }
        out
    }

    fn rk4_with_events(&self, angle: f64, rate: f64, h: f64) -> (f64, f64) {
        let sign = if rate != 0.0 {
            rate.signum()
        } else if (self.k * angle).abs() > self.f {
            // Breaking away: friction opposes the spring's direction of motion.
            -(self.k * angle).signum()
        } else {
            return (angle, 0.0); // stiction holds
        };
        let a = |th: f64, w: f64| self.accel(th, w, sign);
        let k1 = (rate, a(angle, rate));
        let k2 = (
            rate + 0.5 * h * k1.1,
            a(angle + 0.5 * h * k1.0, rate + 0.5 * h * k1.1),
        );
        let k3 = (
            rate + 0.5 * h * k2.1,
            a(angle + 0.5 * h * k2.0, rate + 0.5 * h * k2.1),
        );
        let k4 = (rate + h * k3.1, a(angle + h * k3.0, rate + h * k3.1));
        let mut next_angle = angle + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        let mut next_rate = rate + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        if next_rate.signum() != sign && self.f > 0.0 {
            next_rate = 0.0; // friction brings the leaf to rest; it cannot reverse it
        }
        if next_angle <= 0.0 {
            (next_angle, next_rate) = (0.0, 0.0); // the stop is inelastic
        }
        (next_angle, next_rate)
    }
}

fn robot() -> RobotSpec {
    RobotSpec {
        footprint: Footprint::Circle { radius_m: 0.3 },
        mass_kg: 60.0,
        track_m: 0.5,
        max_wheel_speed_mps: 0.6,
        max_wheel_accel_mps2: 1.0,
        traction: 0.8,
    }
}

fn geometry() -> DoorGeometry {
    DoorGeometry {
        width_inside: 0.942,
        width_outside: 0.902,
        hinge_offset: 0.004,
        depth_inside: 0.0,
        depth_outside: 0.02,
        leaf_thickness: 0.045,
        jamb_width: 0.05,
        casing_width: 0.0,
        casing_thickness: 0.0,
        frame_wall_gap: 0.004,
        handle_offset: 0.06,
        handle_height: 1.05,
    }
}

/// A world with one door in a long wall on the x axis and the robot far from it.
fn sim_with(dynamics: DoorDynamics, angle_deg: f64, direction: OpeningDirection) -> Sim {
    let door = DoorSpec {
        entry: DoorEntry {
            id: "d0".into(),
            hinge: Point2::new(-0.475, 0.0),
            lock: Point2::new(0.475, 0.0),
            direction,
            geometry: geometry(),
        },
        dynamics,
        opening_angle_rad: angle_deg.to_radians(),
        latched: false,
    };
    let world = WorldSpec {
        walls: vec![WallSpec {
            points: vec![Point2::new(-6.0, 0.0), Point2::new(6.0, 0.0)],
            thickness_m: 0.1,
            closed: false,
        }],
        doors: vec![door],
        obstacles: vec![],
    };
    Sim::new(&world, &robot(), Pose2::new(4.0, 3.0, 0.0), DT_S).unwrap()
}

fn dynamics(c: f64, k: f64, f: f64) -> DoorDynamics {
    DoorDynamics {
        leaf_mass_kg: 30.0,
        hinge_damping_nms_per_rad: c,
        hinge_friction_nm: f,
        closer_stiffness_nm_per_rad: k,
        max_opening_deg: 100.0,
        has_latch: false,
        handle: Default::default(),
    }
}

/// Runs the simulated leaf and the reference side by side; returns the worst gap, degrees.
fn worst_gap_deg(
    d: DoorDynamics,
    angle0_deg: f64,
    rate0: f64,
    seconds: f64,
    direction: OpeningDirection,
) -> f64 {
    let mut sim = sim_with(d.clone(), angle0_deg, direction);
    if rate0 != 0.0 {
        assert!(sim.set_leaf_rate(0, rate0));
    }
    let model = Model {
        inertia: sim.leaf_inertia_about_hinge_kgm2(0).unwrap(),
        c: d.hinge_damping_nms_per_rad,
        k: d.closer_stiffness_nm_per_rad,
        f: d.hinge_friction_nm,
    };
    let steps = (seconds / DT_S).round() as usize;
    let reference = model.solve(angle0_deg.to_radians(), rate0, DT_S, steps);
    reference
        .iter()
        .map(|expected| {
            sim.step();
            let got = sim.door_truth(0).unwrap().opening_angle_rad;
            (got - expected).abs().to_degrees()
        })
        .fold(0.0, f64::max)
}

fn assert_matches(name: &str, d: DoorDynamics, angle0_deg: f64, rate0: f64, seconds: f64) {
    for direction in [OpeningDirection::Left, OpeningDirection::Right] {
        let gap = worst_gap_deg(d.clone(), angle0_deg, rate0, seconds, direction);
        eprintln!("{name} ({direction:?}): worst gap {gap:.4}°");
        assert!(
            gap <= TOLERANCE_DEG,
            "{name} ({direction:?}): simulated leaf is {gap:.3}° from the model"
        );
    }
}

#[test]
fn leaf_inertia_is_the_cuboid_about_its_hinge() {
    let sim = sim_with(dynamics(0.0, 0.0, 0.0), 30.0, OpeningDirection::Left);
    let g = geometry();
    let (w, t, m) = (g.width_inside, g.leaf_thickness, 30.0);
    let about_centre = m * (w * w + t * t) / 12.0;
    let centre = (g.hinge_offset + 0.5 * w).powi(2) + (0.5 * t).powi(2);
    let expected = about_centre + m * centre;
    let got = sim.leaf_inertia_about_hinge_kgm2(0).unwrap();
    assert!(
        (got - expected).abs() < 1e-3 * expected,
        "{got} vs {expected}"
    );
}

#[test]
fn closer_alone_swings_the_leaf_shut_as_a_quarter_cosine() {
    assert_matches("spring only", dynamics(0.0, 6.0, 0.0), 80.0, 0.0, 6.0);
}

#[test]
fn light_damping_slows_the_closing_swing_by_its_stated_value() {
    assert_matches("light damping", dynamics(3.0, 6.0, 0.0), 80.0, 0.0, 10.0);
}

#[test]
fn regression_heavy_hinge_damping_acts_at_its_full_stated_value() {
    // Overdamped (c² > 4·k·I): the leaf creeps towards closed without reaching it.
    assert_matches("heavy damping", dynamics(40.0, 6.0, 0.0), 80.0, 0.0, 20.0);
}

#[test]
fn friction_alone_stops_a_pushed_leaf_at_constant_deceleration() {
    assert_matches("friction only", dynamics(0.0, 0.0, 2.0), 20.0, 0.5, 4.0);
}

#[test]
fn closer_against_friction_stops_where_the_spring_no_longer_beats_stiction() {
    assert_matches(
        "spring and friction",
        dynamics(0.0, 6.0, 2.0),
        80.0,
        0.0,
        8.0,
    );
}

/// The `[dynamics]` table of a door preset under `assets/doors/`.
fn preset_dynamics(name: &str) -> DoorDynamics {
    #[derive(serde::Deserialize)]
    struct Preset {
        dynamics: DoorDynamics,
    }
    let path = format!("{}/../assets/doors/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let preset: Preset = toml::from_str(&text).unwrap();
    preset.dynamics
}

#[test]
fn the_preset_doors_follow_the_model() {
    for name in ["flush_office", "private_home", "public_wide"] {
        let mut d = preset_dynamics(name);
        d.has_latch = false;
        d.max_opening_deg = 100.0;
        assert_matches(name, d.clone(), 70.0, 0.0, 10.0); // swinging shut under the closer
        assert_matches(name, d, 10.0, 0.8, 5.0); // pushed open and left to stop
    }
}

#[test]
fn regression_unlatched_door_under_its_closer_does_not_creep_shut() {
    // |k·θ| = 6 · 5° = 0.52 N·m < F = 0.8 N·m: stiction holds the leaf where it is.
    let mut sim = sim_with(dynamics(3.0, 6.0, 0.8), 5.0, OpeningDirection::Left);
    for _ in 0..3000 {
        sim.step();
    }
    let angle = sim.door_truth(0).unwrap().opening_angle_rad.to_degrees();
    assert!((angle - 5.0).abs() < 0.05, "leaf crept to {angle:.3}°");
}

#[test]
fn regression_door_closed_by_its_closer_latches_again() {
    let mut d = dynamics(3.0, 6.0, 0.8);
    d.has_latch = true;
    let mut sim = sim_with(d, 60.0, OpeningDirection::Right);
    for _ in 0..1500 {
        sim.step();
    }
    let truth = sim.door_truth(0).unwrap();
    assert!(truth.latched, "{truth:?}");
    assert_eq!(truth.opening_angle_rad, 0.0);
    assert!(!sim.set_leaf_rate(0, 1.0), "a latched leaf cannot be swung");
    assert!(sim.unlatch(0));
    assert!(sim.set_leaf_rate(0, 1.0));
    for _ in 0..50 {
        sim.step();
    }
    assert!(!sim.door_truth(0).unwrap().latched);
}

#[test]
fn door_without_a_latch_swings_shut_and_stays_free() {
    let mut sim = sim_with(dynamics(3.0, 6.0, 0.8), 60.0, OpeningDirection::Left);
    for _ in 0..1500 {
        sim.step();
    }
    let truth = sim.door_truth(0).unwrap();
    assert!(!truth.latched);
    assert!(truth.opening_angle_rad.to_degrees() < 1.0, "{truth:?}");
}
