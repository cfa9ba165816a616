//! The doorsim world: a rapier2d top-view physics world of rooms, walls, door frames and
//! hinged doors, a differential-drive robot, wheel odometry, a 2D LiDAR and a ring of
//! ultrasonic range sensors (seed 001 §4).
//!
//! The simulator knows nothing of perception or control: it takes wheel-speed commands and
//! answers with sensor messages ([`doorsim_msgs::LaserScan`], odometry) and ground truth.
//! All physics quantities are SI: metres, radians, seconds, kilograms, newtons.

mod arm;
mod build;
mod convert;
pub mod handle;
mod lidar;
mod odometry;
mod robot;
mod sonar;
mod spec;
mod world;

pub use build::LayoutError;
pub use handle::{HandleSpec, LeverHandle, Touch};
pub use lidar::Lidar;
pub use odometry::Odometry;
pub use sonar::{SimSonar, SonarModel};
pub use spec::{
    DoorDynamics, DoorSpec, Footprint, LidarSpec, MountSpec, ObstacleShape, ObstacleSpec,
    OdometrySpec, RobotSpec, WallSpec, WorldSpec,
};
pub use world::{Contact, Sim, SimError, Surface, SurfaceKind};
