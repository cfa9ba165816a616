//! The oracle: ground truth passed through. An upper bound for every real estimator.

use crate::estimator::{DoorEstimate, DoorEstimator, EstimatorInput, NotFound};

/// Reports the true door pose and opening angle relative to the true robot pose.
#[derive(Debug, Clone, Copy, Default)]
pub struct OracleEstimator;

impl DoorEstimator for OracleEstimator {
    fn name(&self) -> &'static str {
        "oracle"
    }

    fn estimate(&mut self, input: &EstimatorInput<'_>) -> Result<DoorEstimate, NotFound> {
        let truth = input.truth.ok_or(NotFound::NoGroundTruth)?;
        Ok(DoorEstimate::from_map_pose(
            input.stamp_s,
            input.door,
            truth.map_from_base,
            truth.door.opening_angle_rad,
        ))
    }
}
