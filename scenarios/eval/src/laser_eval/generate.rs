//! Samples of the LaserDoors-like set, rendered in the simulator: seed 000 §4's recording
//! protocol (door types, both sides, three positions, four states) with its augmentation
//! (virtual scanner origin, map-prior error, angular resolution, noise, averaging, mirroring).

use super::suite::{DoorClass, EvalSuite};
use doorsim_msgs::{
    DoorEntry, DoorKeypoints, DoorState, LaserScan, OpeningDirection, Point2, Pose2, ViewSide,
};
use doorsim_sim::{
    DoorDynamics, DoorSpec, Footprint, Lidar, LidarSpec, MountSpec, ObstacleShape, ObstacleSpec,
    RobotSpec, Sim, WallSpec, WorldSpec,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Recording positions of §4: about 1 m in front of the hinge-side frame, the middle of
/// the door, and the lock-side frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordingPosition {
    /// In front of the hinge-side frame.
    HingeFrame,
    /// In front of the middle of the door.
    Middle,
    /// In front of the lock-side frame.
    LockFrame,
}

/// Placement attempts before a sample whose scanner would sit inside the leaf gives up.
const PLACEMENT_ATTEMPTS: usize = 32;
/// How much further back each new placement attempt starts, metres.
const PLACEMENT_BACKOFF_M: f64 = 0.05;
/// Half size of the room on each side of the door wall, metres (at least: it grows with
/// `distance_max_m`).
const ROOM_HALF_M: f64 = 3.0;
/// Room left behind the farthest scanner position, metres.
const ROOM_BEHIND_SCANNER_M: f64 = 1.5;

/// Everything drawn for one sample, and its label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserSample {
    /// Index in the set.
    pub index: usize,
    /// Door type name.
    pub door_type: String,
    /// Door family.
    pub class: DoorClass,
    /// DIN 107 direction (mirrored doors are the other one).
    pub direction: OpeningDirection,
    /// Side the scanner sees the door from.
    pub side: ViewSide,
    /// Nominal recording position.
    pub position: RecordingPosition,
    /// True state.
    pub state: DoorState,
    /// True opening angle, radians.
    pub opening_angle_rad: f64,
    /// Angular resolution, degrees.
    pub resolution_deg: f64,
    /// Range noise σ of one scan, metres.
    pub noise_std_m: f64,
    /// Scans averaged.
    pub averaged_scans: u32,
    /// True scanner pose in the map.
    pub map_from_laser: Pose2,
    /// The door database entry the detector gets (true door moved by the prior error).
    pub prior: DoorEntry,
    /// The true door.
    pub door: DoorEntry,
    /// Ground-truth keypoints in the laser frame, metres.
    pub keypoints_in_laser: DoorKeypoints,
    /// The scan.
    pub scan: LaserScan,
}

/// Why a sample could not be drawn (a suite whose settings leave no room for the scanner).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "sample {index}: no collision-free scanner pose found in {PLACEMENT_ATTEMPTS} draws ({why})"
)]
pub struct SampleError {
    /// Sample index.
    pub index: usize,
    /// The last reason.
    pub why: String,
}

fn uniform<R: Rng>(rng: &mut R, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

fn symmetric<R: Rng>(rng: &mut R, half: f64) -> f64 {
    uniform(rng, [-half, half])
}

fn pick<'a, R: Rng, T>(rng: &mut R, items: &'a [T]) -> &'a T {
    &items[rng.random_range(0..items.len())]
}

/// The RNG of sample `index`: a pure function of the suite seed and the index.
fn sample_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ChaCha8Rng::seed_from_u64(z ^ (z >> 31))
}

/// The RANSAC RNG for sample `index`, independent of the drawing RNG.
pub fn detector_rng(seed: u64, index: usize) -> ChaCha8Rng {
    sample_rng(seed ^ 0x5EED_DE7E_C702, index)
}

/// A closed rectangular room pair split by the door wall, the wall flush with the frame
/// faces on both sides (so a flush leaf is flush with the wall too), in canonical door
/// coordinates mapped to the map.
fn world_for(
    door: &DoorEntry,
    angle_rad: f64,
    obstacles: Vec<ObstacleSpec>,
    room_half_m: f64,
) -> WorldSpec {
    let g = &door.geometry;
    let w = door.width();
    let (y_in, y_out) = (g.frame_inside_y(), g.frame_outside_y());
    let wall_v = 0.5 * (y_in + y_out);
    let c = |u: f64, v: f64| door.to_map(Point2::new(u, v));
    let (u0, u1) = (-room_half_m, w + room_half_m);
    WorldSpec {
        walls: vec![
            WallSpec {
                points: vec![c(u0, wall_v), c(u1, wall_v)],
                thickness_m: y_in - y_out,
                closed: false,
            },
            WallSpec {
                points: vec![
                    c(u0, -room_half_m),
                    c(u1, -room_half_m),
                    c(u1, room_half_m),
                    c(u0, room_half_m),
                ],
                thickness_m: 0.15,
                closed: true,
            },
        ],
        doors: vec![DoorSpec {
            entry: door.clone(),
            dynamics: DoorDynamics {
                leaf_mass_kg: 25.0,
                hinge_damping_nms_per_rad: 0.0,
                hinge_friction_nm: 0.0,
                closer_stiffness_nm_per_rad: 0.0,
                max_opening_deg: 100.0,
                has_latch: true,
                handle: Default::default(),
            },
            opening_angle_rad: angle_rad,
            latched: angle_rad == 0.0,
        }],
        obstacles,
    }
}

/// Half size of each room: [`ROOM_HALF_M`], or more to hold the farthest scanner.
fn room_half_m(s: &super::suite::EvalSettings) -> f64 {
    s.distance_max_m.map_or(ROOM_HALF_M, |d| {
        (d + ROOM_BEHIND_SCANNER_M).max(ROOM_HALF_M)
    })
}

/// The scanner's nominal distance in front of the door plane, metres. Only a suite with
/// a distance range draws one, so §4's samples stay as they were.
fn scanner_distance_m<R: Rng>(s: &super::suite::EvalSettings, rng: &mut R) -> f64 {
    match s.distance_max_m {
        Some(hi) => uniform(rng, [s.distance_m, hi]),
        None => s.distance_m,
    }
}

/// Draws and renders sample `index` of `suite`.
pub fn generate(suite: &EvalSuite, index: usize) -> Result<LaserSample, SampleError> {
    generate_with_sim(suite, index).map(|(sample, _)| sample)
}

/// [`generate`], with the simulated world the sample was scanned in (for other sensors
/// at the same pose).
pub fn generate_with_sim(
    suite: &EvalSuite,
    index: usize,
) -> Result<(LaserSample, Sim), SampleError> {
    let s = &suite.settings;
    let mut rng = sample_rng(s.seed, index);
    // Stratify the protocol's discrete factors so every door, side, position and state
    // appears in even shares; the continuous augmentation is random.
    let door_type = &suite.doors[index % suite.doors.len()];
    let rest = index / suite.doors.len();
    let side = [ViewSide::Outside, ViewSide::Inside][rest % 2];
    let state = DoorState::ALL[(rest / 2) % 4];
    let position = [
        RecordingPosition::HingeFrame,
        RecordingPosition::Middle,
        RecordingPosition::LockFrame,
    ][(rest / 8) % 3];
    let direction = if s.mirror && rng.random_bool(0.5) {
        OpeningDirection::Left
    } else {
        OpeningDirection::Right
    };
    let door = DoorEntry {
        id: door_type.name.clone(),
        hinge: Point2::ZERO,
        lock: Point2::new(door_type.opening_width_m, 0.0),
        direction,
        geometry: door_type.geometry.clone(),
    };
    let angle_deg = match state {
        DoorState::Closed => 0.0,
        DoorState::Unlatched => uniform(&mut rng, s.unlatched_deg),
        DoorState::PartlyOpen => uniform(&mut rng, s.partly_open_deg),
        DoorState::FullyOpen => uniform(&mut rng, s.fully_open_deg),
    };
    let angle_rad = angle_deg.to_radians();
    let resolution_deg = *pick(&mut rng, &s.resolutions_deg);
    let noise_std_m = uniform(&mut rng, s.noise_std_m);
    let averaged_scans = *pick(&mut rng, &s.average_scans);

    let w = door.width();
    let u_nominal = match position {
        RecordingPosition::HingeFrame => 0.0,
        RecordingPosition::Middle => 0.5 * w,
        RecordingPosition::LockFrame => w,
    };
    let v_sign = match side {
        ViewSide::Inside => 1.0,
        ViewSide::Outside => -1.0,
    };
    let room_half_m = room_half_m(s);
    let obstacles = furniture(&door, room_half_m - ROOM_HALF_M, &mut rng);
    let world = world_for(&door, angle_rad, obstacles, room_half_m);
    let base_distance_m = scanner_distance_m(s, &mut rng);
    let robot = RobotSpec {
        footprint: Footprint::Circle { radius_m: 0.03 },
        mass_kg: 1.0,
        track_m: 0.05,
        max_wheel_speed_mps: 0.1,
        max_wheel_accel_mps2: 0.1,
        traction: 0.5,
    };
    let mut why = String::new();
    for attempt in 0..PLACEMENT_ATTEMPTS {
        // A scanner that would sit in an opened leaf (a wide leaf reaches past 1 m) is
        // drawn again, each time a little further back.
        let distance = base_distance_m + PLACEMENT_BACKOFF_M * attempt as f64;
        let laser_c = Point2::new(
            u_nominal + symmetric(&mut rng, s.origin_offset_m),
            v_sign * distance + symmetric(&mut rng, s.origin_offset_m),
        );
        // Facing the door plane, then turned by the heading offset.
        let facing_c = Point2::new(0.0, -v_sign);
        let laser_in_map = door.to_map(laser_c);
        let facing_in_map = door.to_map(laser_c + facing_c) - laser_in_map;
        let yaw = facing_in_map.angle() + symmetric(&mut rng, s.origin_yaw_deg).to_radians();
        let map_from_laser = Pose2::from_parts(laser_in_map, yaw);
        let sim = match Sim::new(&world, &robot, map_from_laser, 0.01) {
            Ok(sim) => sim,
            Err(e) => {
                why = e.to_string();
                continue;
            }
        };
        let spec = LidarSpec {
            fov_deg: 270.0,
            resolution_deg,
            range_min_m: 0.05,
            range_max_m: 30.0,
            noise_std_m,
            rate_hz: 10.0,
            average_scans: averaged_scans,
        };
        let mut lidar = Lidar::new(spec, MountSpec::default());
        let scan = lidar.scan(&sim, &mut rng);
        let prior = perturbed(&door, s.prior_offset_m, s.prior_yaw_deg, &mut rng);
        let keypoints_in_laser = door
            .keypoints_in_map(angle_rad)
            .transformed(&map_from_laser.inverse());
        let sample = LaserSample {
            index,
            door_type: door_type.name.clone(),
            class: door_type.class,
            direction,
            side,
            position,
            state,
            opening_angle_rad: angle_rad,
            resolution_deg,
            noise_std_m,
            averaged_scans,
            map_from_laser,
            prior,
            door,
            keypoints_in_laser,
            scan,
        };
        return Ok((sample, sim));
    }
    Err(SampleError { index, why })
}

/// The door moved rigidly about its centre by up to ±`offset_m` per axis and ±`yaw_deg`:
/// the mapped hinge and lock a mislocalised robot believes in (seed 000 §4).
fn perturbed<R: Rng>(door: &DoorEntry, offset_m: f64, yaw_deg: f64, rng: &mut R) -> DoorEntry {
    let shift = Point2::new(symmetric(rng, offset_m), symmetric(rng, offset_m));
    let (sin, cos) = symmetric(rng, yaw_deg).to_radians().sin_cos();
    let center = door.center();
    let moved = |p: Point2| {
        let d = p - center;
        center + Point2::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y) + shift
    };
    DoorEntry {
        hinge: moved(door.hinge),
        lock: moved(door.lock),
        ..door.clone()
    }
}

/// Zero to two boxes or cylinders (cabinets, bins, persons) in each room, away from the
/// door's crop region and the scanner: 1.9–2.5 m from the door wall, `further_m` more in
/// a grown room.
fn furniture<R: Rng>(door: &DoorEntry, further_m: f64, rng: &mut R) -> Vec<ObstacleSpec> {
    let w = door.width();
    let mut out = Vec::new();
    for v_sign in [1.0, -1.0] {
        for _ in 0..rng.random_range(0..=2) {
            let u = uniform(rng, [-2.4, w + 2.4]);
            let v = v_sign * (uniform(rng, [1.9, 2.5]) + further_m);
            let shape = if rng.random_bool(0.5) {
                ObstacleShape::Box {
                    size_m: [uniform(rng, [0.3, 0.9]), uniform(rng, [0.3, 0.6])],
                }
            } else {
                ObstacleShape::Cylinder {
                    radius_m: uniform(rng, [0.15, 0.3]),
                }
            };
            out.push(ObstacleSpec {
                map_from_obstacle: Pose2::from_parts(
                    door.to_map(Point2::new(u, v)),
                    uniform(rng, [0.0, std::f64::consts::PI]),
                ),
                shape,
            });
        }
    }
    out
}
