//! The arm against a latched door: the lever handle turned along its circle releases
//! the latch only past its release angle, a contact off the lever slips, and the tip
//! pushes the leaf open through a real contact within its force limit.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use doorsim_msgs::{ArmCommand, ArmSpec, OpeningDirection, Point2, Pose2, WheelSpeeds};
use doorsim_sim::{Footprint, RobotSpec, Sim, WorldSpec};

const DT: f64 = 0.01;

fn robot() -> RobotSpec {
    RobotSpec {
        footprint: Footprint::Circle { radius_m: 0.27 },
        mass_kg: 60.0,
        track_m: 0.5,
        max_wheel_speed_mps: 0.6,
        max_wheel_accel_mps2: 1.0,
        traction: 0.8,
    }
}

fn arm() -> ArmSpec {
    let text = include_str!("../../assets/arms/tiago.toml");
    toml::from_str(text).unwrap()
}

/// A latched left door on the x axis (swings to −y) with a closer; the robot stands
/// outside (+y) facing it.
fn world() -> WorldSpec {
    let mut d = common::door(OpeningDirection::Left, 0.0, true);
    d.dynamics.closer_stiffness_nm_per_rad = 4.0;
    common::door_world(d)
}

/// The lever pivot on the robot's face, map frame (z above the floor): the leaf spans
/// y ∈ [0, 0.04], the lever stands 0.055 m off it, 0.06 m in from the free edge.
const PIVOT: [f64; 3] = [0.38, 0.095, 1.05];

fn sim() -> Sim {
    let start = Pose2::new(0.25, 0.75, -std::f64::consts::FRAC_PI_2);
    let mut sim = Sim::new(&world(), &robot(), start, DT).unwrap();
    sim.attach_arm(arm());
    sim
}

/// A contact command at `point_in_map` pressing along `direction_in_map`.
fn contact(sim: &Sim, point_in_map: [f64; 3], direction_in_map: [f64; 3]) -> ArmCommand {
    let base_from_map = sim.robot_pose().inverse();
    let p = base_from_map.transform_point(Point2::new(point_in_map[0], point_in_map[1]));
    let d = base_from_map.transform_vector(Point2::new(direction_in_map[0], direction_in_map[1]));
    ArmCommand::Contact {
        point_in_base_m: [p.x, p.y, point_in_map[2]],
        push_direction_in_base: [d.x, d.y, direction_in_map[2]],
        max_force_n: 40.0,
    }
}

/// The lever's circle: `r` from the pivot (towards the hinge, −x), `deg` below rest,
/// `off_m` further out of the face; the point and the tangent pressing it down.
fn on_circle(r: f64, deg: f64, off_m: f64) -> ([f64; 3], [f64; 3]) {
    let a = deg.to_radians();
    let point = [
        PIVOT[0] - r * a.cos(),
        PIVOT[1] + off_m,
        PIVOT[2] - r * a.sin(),
    ];
    let tangent = [r * a.sin() / r, 0.0, -a.cos()];
    (point, tangent)
}

/// Runs the circular press from −10° to `to_deg` over `seconds` after a 4 s reach to
/// 5 cm above its start;
/// returns the handle angles seen while still latched, and whether it unlatched.
fn turn_handle(sim: &mut Sim, off_m: f64, to_deg: f64, seconds: f64) -> (f64, bool) {
    let steps = (seconds / DT) as usize;
    let reach = (4.0 / DT) as usize;
    let mut latched_max = 0.0f64;
    for k in 0..reach + steps {
        let deg = -10.0 + (to_deg + 10.0) * (k.saturating_sub(reach) as f64 / steps as f64);
        let (mut point, tangent) = on_circle(0.09, deg, off_m);
        if k < reach {
            // Come down onto the lever from above.
            point[2] += 0.05;
        }
        let command = contact(sim, point, tangent);
        sim.command_arm(&command);
        sim.step();
        let latched = sim.door_truth(0).unwrap().latched;
        if latched {
            latched_max = latched_max.max(sim.handle_angle_rad(0).unwrap());
        }
    }
    (latched_max, !sim.door_truth(0).unwrap().latched)
}

#[test]
fn the_latch_releases_only_past_the_handles_release_angle() {
    let mut sim = sim();
    let (latched_max, unlatched) = turn_handle(&mut sim, 0.0, 40.0, 3.0);
    assert!(
        unlatched,
        "handle at {:.1}°",
        sim.handle_angle_rad(0).unwrap().to_degrees()
    );
    assert!(
        latched_max < 30f64.to_radians(),
        "latched up to {latched_max}"
    );
    assert!(
        latched_max > 25f64.to_radians(),
        "the lever turned only to {latched_max}"
    );
    let state = sim.arm_state().unwrap();
    assert!(
        state.force_n > 5.0 && state.force_n <= 40.0 + 1e-9,
        "{state:?}"
    );
}

#[test]
fn a_press_3_cm_off_the_lever_slips_and_the_door_stays_latched() {
    let mut sim = sim();
    let (latched_max, unlatched) = turn_handle(&mut sim, 0.03, 40.0, 3.0);
    assert!(!unlatched);
    assert_eq!(latched_max, 0.0);
}

#[test]
fn letting_go_of_the_lever_before_the_leaf_moves_latches_again() {
    let mut sim = sim();
    assert!(turn_handle(&mut sim, 0.0, 40.0, 3.0).1);
    let (point, _) = on_circle(0.09, -20.0, 0.0);
    for _ in 0..100 {
        let command = contact(&sim, point, [0.0, 0.0, 1.0]);
        sim.command_arm(&command);
        sim.step();
    }
    assert!(sim.door_truth(0).unwrap().latched);
}

#[test]
fn the_tip_pushes_the_unlatched_leaf_open_within_its_force_limit() {
    let mut sim = sim();
    assert!(turn_handle(&mut sim, 0.0, 40.0, 3.0).1);
    // Keep the lever down and push into the face through it, then push the face.
    let (point, _) = on_circle(0.09, 40.0, 0.0);
    let mut peak_n = 0.0f64;
    for k in 0..400 {
        let command = if k < 100 {
            contact(&sim, point, [0.0, -0.5, -0.87])
        } else {
            let angle = sim.door_truth(0).unwrap().opening_angle_rad;
            // A point on the face 0.6 m from the hinge, moving with the leaf.
            let on_face = [-0.45 + 0.6 * angle.cos(), 0.04 - 0.6 * angle.sin(), 1.0];
            contact(&sim, on_face, [angle.sin(), -angle.cos(), 0.0])
        };
        sim.command_arm(&command);
        if k >= 100 {
            // The base creeps after the leaf, as the push stage does.
            sim.command_wheels(WheelSpeeds {
                left_mps: 0.12,
                right_mps: 0.12,
            });
        }
        sim.step();
        peak_n = peak_n.max(sim.arm_state().unwrap().force_n);
    }
    let angle = sim.door_truth(0).unwrap().opening_angle_rad;
    assert!(
        angle > 20f64.to_radians(),
        "opened to {:.1}°",
        angle.to_degrees()
    );
    // Impulses of a step can exceed the motor's cap briefly at first contact.
    assert!(peak_n > 5.0 && peak_n < 1.5 * 40.0, "peak {peak_n} N");
}
