//! Concrete descriptions of what to build: one sampled world, one robot, one LiDAR.
//!
//! These are values, not distributions; the scenario layer samples them per trial.
//! Preset files under `assets/` deserialize straight into [`RobotSpec`] and [`LidarSpec`].

use doorsim_msgs::{DoorEntry, Point2, Pose2};
use serde::{Deserialize, Serialize};

/// A wall: a polyline of centre points with a thickness, metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallSpec {
    /// Centre-line vertices in the map, metres.
    pub points: Vec<Point2>,
    /// Wall thickness, metres.
    pub thickness_m: f64,
    /// Whether the last point joins back to the first.
    pub closed: bool,
}

/// Hinge dynamics of a door leaf: the leaf obeys
/// `I·θ″ + c·θ′ + k·θ + F·sgn θ′ = τ_contact` with stiction (at rest it stays at rest while
/// `|k·θ + τ_contact| ≤ F`), an inelastic stop at θ = 0 and the limit at `max_opening_deg`.
/// `I` is the leaf's moment of inertia about the hinge axis, kg·m²
/// ([`crate::Sim::leaf_inertia_about_hinge_kgm2`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorDynamics {
    /// Leaf mass, kilograms.
    pub leaf_mass_kg: f64,
    /// Viscous hinge damping, N·m·s/rad.
    #[serde(default)]
    pub hinge_damping_nms_per_rad: f64,
    /// Coulomb hinge friction torque, N·m.
    #[serde(default)]
    pub hinge_friction_nm: f64,
    /// Door-closer spring stiffness towards closed, N·m/rad; 0 for none.
    #[serde(default)]
    pub closer_stiffness_nm_per_rad: f64,
    /// Upper opening limit of the hinge, degrees.
    pub max_opening_deg: f64,
    /// Whether the door has a latch: a leaf that swings shut (reaches θ ≤ 0.5°) is then held
    /// closed until unlatched. Doors without one (a swing door) never hold.
    #[serde(default = "has_latch_default")]
    pub has_latch: bool,
    /// The lever handle (seed 002 §4.2); the renderer's lever by default.
    #[serde(default)]
    pub handle: crate::handle::HandleSpec,
}

fn has_latch_default() -> bool {
    true
}

/// One door placed in the world, in its initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoorSpec {
    /// Database entry: placement and geometry.
    pub entry: DoorEntry,
    /// Hinge dynamics.
    pub dynamics: DoorDynamics,
    /// Initial opening angle, radians (≥ 0, towards the inside).
    pub opening_angle_rad: f64,
    /// Whether the latch holds the leaf initially.
    pub latched: bool,
}

/// Shape of an obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleShape {
    /// An oriented box, full side lengths in metres.
    Box {
        /// Side lengths along the box's x and y, metres.
        size_m: [f64; 2],
    },
    /// An upright cylinder (a person, a bin), metres.
    Cylinder {
        /// Radius, metres.
        radius_m: f64,
    },
}

/// A static obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObstacleSpec {
    /// Pose of the obstacle centre in the map.
    pub map_from_obstacle: Pose2,
    /// Its shape.
    pub shape: ObstacleShape,
}

/// A sampled world: walls, doors, obstacles.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WorldSpec {
    /// Walls; door openings are cut out of the walls they sit in.
    pub walls: Vec<WallSpec>,
    /// Doors.
    pub doors: Vec<DoorSpec>,
    /// Obstacles.
    pub obstacles: Vec<ObstacleSpec>,
}

/// The robot's footprint, centred on the base frame origin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Footprint {
    /// A round base.
    Circle {
        /// Radius, metres.
        radius_m: f64,
    },
    /// A rectangular base.
    Rectangle {
        /// Length along base x, metres.
        length_m: f64,
        /// Width along base y, metres.
        width_m: f64,
    },
}

impl Footprint {
    /// Radius of the smallest circle about the base origin holding the footprint, metres.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Footprint::Circle { radius_m } => radius_m,
            Footprint::Rectangle { length_m, width_m } => 0.5 * length_m.hypot(width_m),
        }
    }

    /// Points on the footprint outline in the base frame, metres (corners, or 16 rim points).
    pub fn outline_in_base(&self) -> Vec<Point2> {
        match *self {
            Footprint::Circle { radius_m } => (0..16)
                .map(|k| {
                    Point2::from_angle(f64::from(k) * std::f64::consts::TAU / 16.0).scale(radius_m)
                })
                .collect(),
            Footprint::Rectangle { length_m, width_m } => {
                let (hx, hy) = (0.5 * length_m, 0.5 * width_m);
                vec![
                    Point2::new(hx, hy),
                    Point2::new(-hx, hy),
                    Point2::new(-hx, -hy),
                    Point2::new(hx, -hy),
                ]
            }
        }
    }

    /// Extent of the footprint along a unit direction in the base frame, metres.
    pub fn support(&self, direction_in_base: Point2) -> f64 {
        match *self {
            Footprint::Circle { radius_m } => radius_m,
            Footprint::Rectangle { .. } => self
                .outline_in_base()
                .into_iter()
                .map(|p| p.dot(direction_in_base))
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// A differential-drive robot body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Footprint.
    pub footprint: Footprint,
    /// Mass, kilograms.
    pub mass_kg: f64,
    /// Distance between the wheels, metres.
    pub track_m: f64,
    /// Maximum wheel rim speed, m/s.
    pub max_wheel_speed_mps: f64,
    /// Maximum wheel rim acceleration, m/s².
    pub max_wheel_accel_mps2: f64,
    /// Tyre–floor friction coefficient: the largest drive force is `traction · m · g`.
    pub traction: f64,
}

/// A sensor mount pose on the robot base: `base_from_sensor`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountSpec {
    /// Forward offset, metres.
    #[serde(default)]
    pub x_m: f64,
    /// Leftward offset, metres.
    #[serde(default)]
    pub y_m: f64,
    /// Yaw, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
}

impl MountSpec {
    /// `base_from_sensor` as a pose.
    pub fn base_from_sensor(&self) -> Pose2 {
        Pose2::new(self.x_m, self.y_m, self.yaw_deg.to_radians())
    }
}

/// A planar LiDAR.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LidarSpec {
    /// Field of view, degrees, centred on the sensor's +x.
    pub fov_deg: f64,
    /// Angle between beams, degrees.
    pub resolution_deg: f64,
    /// Minimum valid range, metres.
    pub range_min_m: f64,
    /// Maximum range, metres.
    pub range_max_m: f64,
    /// Standard deviation of Gaussian range noise, metres.
    #[serde(default)]
    pub noise_std_m: f64,
    /// Scan rate, hertz.
    pub rate_hz: f64,
    /// Number of scans averaged into one message (seed 000 §4 averaged 30).
    #[serde(default = "one")]
    pub average_scans: u32,
}

fn one() -> u32 {
    1
}

impl LidarSpec {
    /// Number of beams: `round(fov / resolution) + 1`.
    pub fn beam_count(&self) -> usize {
        (self.fov_deg / self.resolution_deg).round() as usize + 1
    }

    /// Angle of the first beam, radians.
    pub fn angle_min_rad(&self) -> f64 {
        -0.5 * self.fov_deg.to_radians()
    }

    /// Angle between beams, radians (the field of view divided evenly).
    pub fn angle_increment_rad(&self) -> f64 {
        self.fov_deg.to_radians() / (self.beam_count().max(2) - 1) as f64
    }
}

/// Wheel-odometry error model.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OdometrySpec {
    /// Scale error of the left wheel (0.01 = reads 1 % long), for the whole trial.
    pub left_scale_error: f64,
    /// Scale error of the right wheel.
    pub right_scale_error: f64,
    /// Standard deviation of white noise on each wheel's travelled distance, as a fraction of it.
    pub noise_fraction: f64,
}
