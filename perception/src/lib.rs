//! Door estimators: from sensor messages and the door-database prior to the door's pose
//! and state relative to the robot.
//!
//! No physics or GPU dependency: estimators take [`doorsim_msgs`] types only, so they run
//! unchanged on logs recorded on a real robot.

pub mod cascade;
pub mod corners;
pub mod depth_scan;
mod estimator;
pub mod laser;
mod map_prior;
pub mod odometry_drift;
mod oracle;
pub mod playbot;
pub mod rgbd;
pub mod vdt;

pub use corners::{Corner, CornerConfig, GreyView, good_features_to_track, min_eigen_response};
pub use depth_scan::{DepthScanEstimator, VirtualScanConfig};
pub use estimator::{DoorEstimate, DoorEstimator, EstimatorInput, GroundTruth, NotFound};
pub use laser::{LaserDoorDetection, LaserEstimator, LaserNotFound};
pub use map_prior::MapPriorEstimator;
pub use oracle::OracleEstimator;
pub use vdt::{VdtConfig, VdtEstimator};
