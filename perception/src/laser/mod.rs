//! Door localisation in 2D laser scans after seed 000: the heuristic keypoint detector of
//! §5.1 (crop §5.1.1, RANSAC lines and leaf-edge search §5.1.2), the geometric-median
//! filter of §6, and the live estimator that combines them.

mod detector;
mod estimator;
mod filter;
pub mod histogram;
mod keypoint_detector;
mod line;
mod profile;
#[cfg(test)]
mod test_support;

pub use detector::{
    BaselineSource, CropRegion, HeuristicDoorDetector, LaserDoorDetection, LaserDoorParams,
    LaserNotFound,
};
pub use estimator::{LaserEstimator, LaserEstimatorConfig, LaserEstimatorStats};
pub use filter::{GeometricMedianFilter, geometric_median};
pub use keypoint_detector::{DoorKeypointDetector, detection_from_keypoints};
pub use line::{Line2, Run, RunningStats, longest_run, longest_run_in_scan};
