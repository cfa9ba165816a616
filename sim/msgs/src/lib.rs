//! Shared vocabulary of doorsim: the messages a real robot's logs would contain.
//!
//! Everything here is plain data (serde, no physics, no GPU), so that `perception`
//! and `control` can consume the same types from the simulator or from a log.
//!
//! Conventions (REP-103): x forward, y left, z up; angles counter-clockwise about +z,
//! in radians; lengths in metres; times in seconds. Transforms are named `a_from_b`:
//! `map_from_base * point_in_base = point_in_map`.

pub mod arm;
mod command;
mod door;
pub mod draw;
mod geometry;
pub mod hal;
pub mod image;
mod robot;
mod scan;
mod sonar;

pub use arm::{ARM_JOINTS, ArmSpec, CONTACT_PRESS_DEPTH_M, IkError, pressed_point};
pub use command::{Twist2, WheelSpeeds};
pub use door::{
    DoorEntry, DoorGeometry, DoorGeometryError, DoorKeypoints, DoorState, DoorTruth,
    MIN_FRAME_PIECE_M, OpeningDirection, STOP_GAP_M, ViewSide,
};
pub use geometry::{Point2, Pose2, normalize_angle};
pub use robot::{
    ArmCommand, ArmState, CameraFrame, Commands, GroundTruth, HeadCommand, HeadState, Observations,
    Pose3, StereoRight,
};
pub use scan::{BeamLabel, LaserScan};
pub use sonar::{SonarReading, SonarSpec, SonarSpecError};
