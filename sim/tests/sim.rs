//! Integration tests of the simulator: physics, LiDAR and contacts on small worlds.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;
use common::{door, door_world};

use doorsim_msgs::{BeamLabel, OpeningDirection, Point2, Pose2, WheelSpeeds};
use doorsim_sim::{
    Footprint, Lidar, LidarSpec, MountSpec, ObstacleShape, ObstacleSpec, RobotSpec, Sim, SimError,
    SurfaceKind, WallSpec, WorldSpec,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn robot() -> RobotSpec {
    RobotSpec {
        footprint: Footprint::Circle { radius_m: 0.325 },
        mass_kg: 60.0,
        track_m: 0.5,
        max_wheel_speed_mps: 0.6,
        max_wheel_accel_mps2: 1.0,
        traction: 0.8,
    }
}

fn s300() -> LidarSpec {
    LidarSpec {
        fov_deg: 270.0,
        resolution_deg: 0.5,
        range_min_m: 0.05,
        range_max_m: 30.0,
        noise_std_m: 0.0,
        rate_hz: 12.5,
        average_scans: 1,
    }
}

/// A straight wall whose near face is at x = `face_x`.
fn wall_facing_robot(face_x: f64) -> WallSpec {
    WallSpec {
        points: vec![
            Point2::new(face_x + 0.05, -5.0),
            Point2::new(face_x + 0.05, 5.0),
        ],
        thickness_m: 0.1,
        closed: false,
    }
}

#[test]
fn central_beam_reads_the_distance_to_a_wall() {
    let world = WorldSpec {
        walls: vec![wall_facing_robot(2.0)],
        ..WorldSpec::default()
    };
    let sim = Sim::new(&world, &robot(), Pose2::IDENTITY, 0.01).unwrap();
    let mut lidar = Lidar::new(s300(), MountSpec::default());
    let scan = lidar.scan(&sim, &mut ChaCha8Rng::seed_from_u64(0));
    assert_eq!(scan.ranges.len(), 541);
    let centre = scan.ranges[270];
    assert!(
        (f64::from(centre) - 2.0).abs() < 1e-4,
        "centre beam {centre}"
    );
    assert_eq!(scan.labels[270], BeamLabel::Wall);
    // A beam at angle a hits the plane x = 2 at 2 / cos a.
    let a = scan.angle(300);
    assert!((f64::from(scan.ranges[300]) - 2.0 / a.cos()).abs() < 1e-4);
    // Beams pointing backwards see nothing.
    assert_eq!(scan.ranges[0], f32::INFINITY);
    assert_eq!(scan.labels[0], BeamLabel::Nothing);
}

#[test]
fn mounted_laser_measures_from_its_mount() {
    let world = WorldSpec {
        walls: vec![wall_facing_robot(2.0)],
        ..WorldSpec::default()
    };
    let sim = Sim::new(&world, &robot(), Pose2::IDENTITY, 0.01).unwrap();
    let mount = MountSpec {
        x_m: 0.2,
        y_m: 0.0,
        yaw_deg: 0.0,
    };
    let mut lidar = Lidar::new(s300(), mount);
    let scan = lidar.scan(&sim, &mut ChaCha8Rng::seed_from_u64(0));
    assert!((f64::from(scan.ranges[270]) - 1.8).abs() < 1e-4);
}

#[test]
fn beam_geometry_follows_the_spec() {
    let tim = LidarSpec {
        resolution_deg: 1.0 / 3.0,
        ..s300()
    };
    assert_eq!(tim.beam_count(), 811);
    assert_eq!(s300().beam_count(), 541);
    assert!((s300().angle_min_rad() + 135f64.to_radians()).abs() < 1e-12);
    assert!((s300().angle_increment_rad() - 0.5f64.to_radians()).abs() < 1e-12);
}

#[test]
fn cylinder_obstacle_is_seen_at_its_near_surface() {
    let world = WorldSpec {
        obstacles: vec![ObstacleSpec {
            map_from_obstacle: Pose2::new(0.0, 1.5, 0.0),
            shape: ObstacleShape::Cylinder { radius_m: 0.25 },
        }],
        ..WorldSpec::default()
    };
    let sim = Sim::new(&world, &robot(), Pose2::IDENTITY, 0.01).unwrap();
    let mut lidar = Lidar::new(s300(), MountSpec::default());
    let scan = lidar.scan(&sim, &mut ChaCha8Rng::seed_from_u64(0));
    let left = 270 + 180; // +90°
    assert!((f64::from(scan.ranges[left]) - 1.25).abs() < 1e-4);
    assert_eq!(scan.labels[left], BeamLabel::Obstacle);
}

#[test]
fn noise_is_seeded() {
    let world = WorldSpec {
        walls: vec![wall_facing_robot(2.0)],
        ..WorldSpec::default()
    };
    let sim = Sim::new(&world, &robot(), Pose2::IDENTITY, 0.01).unwrap();
    let noisy = LidarSpec {
        noise_std_m: 0.01,
        ..s300()
    };
    let mut lidar = Lidar::new(noisy, MountSpec::default());
    let a = lidar.scan(&sim, &mut ChaCha8Rng::seed_from_u64(3));
    let b = lidar.scan(&sim, &mut ChaCha8Rng::seed_from_u64(3));
    let c = lidar.scan(&sim, &mut ChaCha8Rng::seed_from_u64(4));
    assert_eq!(a, b);
    assert_ne!(a.ranges, c.ranges);
}

#[test]
fn wheels_accelerate_within_their_limit() {
    let sim_world = WorldSpec::default();
    let mut sim = Sim::new(&sim_world, &robot(), Pose2::IDENTITY, 0.01).unwrap();
    sim.command_wheels(WheelSpeeds {
        left_mps: 0.5,
        right_mps: 0.5,
    });
    for _ in 0..20 {
        sim.step();
    }
    // 1 m/s² for 0.2 s.
    assert!(
        (sim.robot_twist().v_mps - 0.2).abs() < 0.01,
        "{:?}",
        sim.robot_twist()
    );
    for _ in 0..100 {
        sim.step();
    }
    assert!((sim.robot_twist().v_mps - 0.5).abs() < 0.01);
    assert!(sim.robot_pose().y.abs() < 1e-4);
}

#[test]
fn driving_into_a_wall_is_a_contact_with_the_wall() {
    let world = WorldSpec {
        walls: vec![wall_facing_robot(1.0)],
        ..WorldSpec::default()
    };
    let mut sim = Sim::new(&world, &robot(), Pose2::IDENTITY, 0.01).unwrap();
    sim.command_wheels(WheelSpeeds {
        left_mps: 0.4,
        right_mps: 0.4,
    });
    let mut contacts = Vec::new();
    for _ in 0..400 {
        contacts.extend_from_slice(sim.step());
    }
    assert_eq!(contacts.len(), 1, "{contacts:?}");
    assert_eq!(contacts[0].surface.kind, SurfaceKind::Wall);
    assert!((contacts[0].point_in_map.x - 1.0).abs() < 0.03);
    // The wall stops the robot.
    assert!(sim.robot_pose().x < 1.0 - 0.3);
}

#[test]
fn robot_pushes_an_unlatched_door_open() {
    // Left door on the x axis swings to -y; the robot comes from +y (outside), pushing.
    let world = door_world(door(OpeningDirection::Left, 3.0, false));
    let start = Pose2::new(0.0, 1.2, -std::f64::consts::FRAC_PI_2);
    let mut sim = Sim::new(&world, &robot(), start, 0.01).unwrap();
    sim.command_wheels(WheelSpeeds {
        left_mps: 0.3,
        right_mps: 0.3,
    });
    let mut hit_leaf = false;
    for _ in 0..800 {
        hit_leaf |= sim
            .step()
            .iter()
            .any(|c| c.surface.kind == SurfaceKind::DoorLeaf);
    }
    let truth = sim.door_truth(0).unwrap();
    assert!(hit_leaf);
    assert!(truth.opening_angle_rad > 45f64.to_radians(), "{truth:?}");
    assert!(sim.robot_pose().y < -0.5, "robot at {:?}", sim.robot_pose());
}

#[test]
fn latched_door_holds_until_unlatched() {
    let world = door_world(door(OpeningDirection::Left, 0.0, true));
    let start = Pose2::new(0.1, 0.8, -std::f64::consts::FRAC_PI_2);
    let mut sim = Sim::new(&world, &robot(), start, 0.01).unwrap();
    sim.command_wheels(WheelSpeeds {
        left_mps: 0.3,
        right_mps: 0.3,
    });
    for _ in 0..300 {
        sim.step();
    }
    assert!(sim.door_truth(0).unwrap().opening_angle_rad.abs() < 1e-6);
    assert!(sim.robot_pose().y > 0.3);
    assert!(sim.unlatch(0));
    for _ in 0..500 {
        sim.step();
    }
    assert!(sim.door_truth(0).unwrap().opening_angle_rad > 20f64.to_radians());
}

#[test]
fn door_leaf_and_frame_are_labelled_in_the_scan() {
    let world = door_world(door(OpeningDirection::Left, 90.0, false));
    // Outside of a left door on +x baseline is +y; look at the doorway from there.
    let start = Pose2::new(0.0, 1.5, -std::f64::consts::FRAC_PI_2);
    let sim = Sim::new(&world, &robot(), start, 0.01).unwrap();
    let mut lidar = Lidar::new(s300(), MountSpec::default());
    let scan = lidar.scan(&sim, &mut ChaCha8Rng::seed_from_u64(0));
    for label in [BeamLabel::Wall, BeamLabel::Frame, BeamLabel::DoorLeaf] {
        assert!(scan.labels.contains(&label), "no {label:?}");
    }
    let truth = sim.door_truth(0).unwrap();
    assert!((truth.opening_angle_rad - 90f64.to_radians()).abs() < 1e-3);
}

#[test]
fn regression_robot_starting_inside_a_wall_is_refused() {
    let world = WorldSpec {
        walls: vec![wall_facing_robot(0.1)],
        ..WorldSpec::default()
    };
    let err = Sim::new(&world, &robot(), Pose2::IDENTITY, 0.01).err();
    assert!(
        matches!(err, Some(SimError::StartInCollision { .. })),
        "{err:?}"
    );
}

#[test]
fn a_walking_person_is_seen_where_it_is_moved_and_touching_it_is_a_person_contact() {
    let world = WorldSpec::default();
    let mut sim = Sim::new(&world, &robot(), Pose2::new(0.0, 0.0, 0.0), 0.01).unwrap();
    let person = sim.add_person(Point2::new(3.0, 0.0), 0.25);
    let mut lidar = Lidar::new(s300(), MountSpec::default());
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let ahead = |scan: &doorsim_msgs::LaserScan| f64::from(scan.ranges[270]);
    assert!((ahead(&lidar.scan(&sim, &mut rng)) - 2.75).abs() < 1e-4);
    // Walk the person towards the standing robot at 1 m/s until they touch.
    let mut touched = None;
    for step in 1..=300 {
        let x = 3.0 - 0.01 * f64::from(step);
        assert!(sim.move_person(person, Point2::new(x, 0.0)));
        if let Some(c) = sim.step().first() {
            touched = Some((x, c.surface.kind));
            break;
        }
    }
    let (x, kind) = touched.unwrap();
    assert_eq!(kind, SurfaceKind::Person);
    assert!((x - 0.575).abs() < 0.03, "touched at x = {x}");
    assert!(!sim.move_person(person + 1, Point2::new(0.0, 0.0)));
}
