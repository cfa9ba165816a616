//! `doorsim dataset laser`: the evaluation's generator writing labelled samples as JSON
//! Lines, for training learned detectors (seed 000 §5.2, §5.3).

use super::generate::{LaserSample, RecordingPosition, SampleError, generate};
use super::suite::{DoorClass, EvalSuite};
use doorsim_msgs::{
    DoorGeometry, DoorKeypoints, DoorState, OpeningDirection, Point2, Pose2, ViewSide,
};
use rayon::prelude::*;
use serde::Serialize;
use std::io::Write;

/// Samples rendered per parallel batch before writing, bounding memory.
const BATCH: usize = 2048;

/// One line of the data set. Points and poses in metres and radians; ranges in the
/// laser frame (REP-117: `null` for no return).
#[derive(Debug, Clone, Serialize)]
pub struct DatasetRecord<'a> {
    /// Index.
    pub index: usize,
    /// Door type.
    pub door_type: &'a str,
    /// Family.
    pub class: DoorClass,
    /// DIN 107 direction.
    pub direction: OpeningDirection,
    /// Side of view.
    pub side: ViewSide,
    /// Recording position.
    pub position: RecordingPosition,
    /// State.
    pub state: DoorState,
    /// Opening angle, radians.
    pub opening_angle_rad: f64,
    /// Range noise σ of one scan, metres.
    pub noise_std_m: f64,
    /// Scans averaged.
    pub averaged_scans: u32,
    /// Scanner origin in the map (the door's hinge at the origin, lock on +x).
    pub map_from_laser: Pose2,
    /// Door-database prior: hinge in the laser frame.
    pub prior_hinge_in_laser: Point2,
    /// Door-database prior: lock in the laser frame.
    pub prior_lock_in_laser: Point2,
    /// Door parameters (seed 000 §2).
    pub geometry: &'a DoorGeometry,
    /// Labels: hinge, lock, corner in the laser frame.
    pub keypoints_in_laser: DoorKeypoints,
    /// First beam angle, radians.
    pub angle_min: f64,
    /// Beam spacing, radians.
    pub angle_increment: f64,
    /// Ranges, metres.
    pub ranges: &'a [f32],
}

impl<'a> DatasetRecord<'a> {
    /// The record of a sample.
    pub fn of(sample: &'a LaserSample) -> Self {
        let laser_from_map = sample.map_from_laser.inverse();
        Self {
            index: sample.index,
            door_type: &sample.door_type,
            class: sample.class,
            direction: sample.direction,
            side: sample.side,
            position: sample.position,
            state: sample.state,
            opening_angle_rad: sample.opening_angle_rad,
            noise_std_m: sample.noise_std_m,
            averaged_scans: sample.averaged_scans,
            map_from_laser: sample.map_from_laser,
            prior_hinge_in_laser: laser_from_map.transform_point(sample.prior.hinge),
            prior_lock_in_laser: laser_from_map.transform_point(sample.prior.lock),
            geometry: &sample.door.geometry,
            keypoints_in_laser: sample.keypoints_in_laser,
            angle_min: sample.scan.angle_min,
            angle_increment: sample.scan.angle_increment,
            ranges: &sample.scan.ranges,
        }
    }
}

/// Why writing the data set stopped.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A sample could not be drawn.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// Writing failed.
    #[error("writing the data set: {0}")]
    Io(#[from] std::io::Error),
}

/// Writes `samples` records of `suite` to `out` in index order, rendering in parallel on
/// the current rayon pool; `progress` gets the number written so far.
pub fn write_dataset(
    suite: &EvalSuite,
    samples: usize,
    out: &mut impl Write,
    progress: impl Fn(usize),
) -> Result<(), DatasetError> {
    let mut line = Vec::with_capacity(8 * 1024);
    for start in (0..samples).step_by(BATCH) {
        let end = (start + BATCH).min(samples);
        let batch: Vec<LaserSample> = (start..end)
            .into_par_iter()
            .map(|i| generate(suite, i))
            .collect::<Result<_, _>>()?;
        for sample in &batch {
            line.clear();
            serde_json::to_writer(&mut line, &DatasetRecord::of(sample))
                .map_err(std::io::Error::other)?;
            line.push(b'\n');
            out.write_all(&line)?;
        }
        progress(end);
    }
    out.flush()?;
    Ok(())
}
