//! Fixtures shared by the simulator's integration tests.
#![allow(dead_code)] // each test binary uses its own part

use doorsim_msgs::{DoorEntry, DoorGeometry, OpeningDirection, Point2};
use doorsim_sim::{DoorDynamics, DoorSpec, WallSpec, WorldSpec};

/// A 0.9 m door on the x axis (hinge at x = −0.45), its leaf `angle_deg` open.
pub fn door(direction: OpeningDirection, angle_deg: f64, latched: bool) -> DoorSpec {
    DoorSpec {
        entry: DoorEntry {
            id: "d0".into(),
            hinge: Point2::new(-0.45, 0.0),
            lock: Point2::new(0.45, 0.0),
            direction,
            geometry: DoorGeometry {
                width_inside: 0.88,
                width_outside: 0.84,
                hinge_offset: 0.01,
                depth_inside: 0.0,
                depth_outside: 0.03,
                leaf_thickness: 0.04,
                jamb_width: 0.06,
                casing_width: 0.0,
                casing_thickness: 0.0,
                frame_wall_gap: 0.0,
                handle_offset: 0.06,
                handle_height: 1.05,
            },
        },
        dynamics: DoorDynamics {
            leaf_mass_kg: 20.0,
            hinge_damping_nms_per_rad: 2.0,
            hinge_friction_nm: 0.5,
            closer_stiffness_nm_per_rad: 0.0,
            max_opening_deg: 100.0,
            has_latch: true,
            handle: Default::default(),
        },
        opening_angle_rad: angle_deg.to_radians(),
        latched,
    }
}

/// A straight wall along the x axis holding `d`.
pub fn door_world(d: DoorSpec) -> WorldSpec {
    WorldSpec {
        walls: vec![WallSpec {
            points: vec![Point2::new(-4.0, 0.0), Point2::new(4.0, 0.0)],
            thickness_m: 0.1,
            closed: false,
        }],
        doors: vec![d],
        obstacles: vec![],
    }
}
