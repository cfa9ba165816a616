//! `doorsim dataset laser`: the evaluation's generator writing labelled samples as JSON
//! Lines, for training learned detectors (seed 000 §5.2, §5.3).

use super::generate::{LaserSample, RecordingPosition, SampleError, generate};
use super::suite::{DoorClass, EvalSuite};
use doorsim_msgs::{
    DoorGeometry, DoorKeypoints, DoorState, OpeningDirection, Point2, Pose2, ViewSide,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{BufRead, Write};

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
    /// Shortest valid range, metres.
    pub range_min: f64,
    /// Longest valid range, metres.
    pub range_max: f64,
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
            range_min: sample.scan.range_min,
            range_max: sample.scan.range_max,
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

/// One line of a data set as read back: what training needs. The generator's other
/// fields (index, position, noise, …) are allowed and ignored, so a real robot's
/// labelled scans need only these.
#[derive(Debug, Clone, Deserialize)]
struct DatasetLine {
    /// Door type; views with the same type and side are the unsupervised pairs.
    #[serde(default)]
    door_type: Option<String>,
    /// Family (needed only to leave one out).
    #[serde(default)]
    class: Option<DoorClass>,
    direction: OpeningDirection,
    #[serde(default)]
    side: Option<ViewSide>,
    #[serde(default)]
    state: Option<DoorState>,
    map_from_laser: Pose2,
    prior_hinge_in_laser: Point2,
    prior_lock_in_laser: Point2,
    geometry: DoorGeometry,
    keypoints_in_laser: DoorKeypoints,
    angle_min: f64,
    angle_increment: f64,
    #[serde(default)]
    range_min: f64,
    #[serde(default = "no_range_limit")]
    range_max: f64,
    /// `null` is no return (REP-117's `+inf`).
    ranges: Vec<Option<f32>>,
}

fn no_range_limit() -> f64 {
    f64::INFINITY
}

/// Why a data set could not be read; the place is `FILE:LINE[:COLUMN]`.
#[derive(Debug, thiserror::Error)]
#[error("{place}: {message}")]
pub struct DatasetReadError {
    /// `FILE:LINE:COLUMN`, or `FILE` for an error opening it.
    pub place: String,
    /// What is wrong.
    pub message: String,
}

/// The labelled examples of a `dataset laser` file (JSON Lines, one [`DatasetRecord`]
/// per line; blank lines skipped), without those of `exclude`, in file order, and the
/// lines read.
pub fn read_dataset(
    path: &std::path::Path,
    exclude: Option<DoorClass>,
) -> Result<(super::TrainingSet, usize), DatasetReadError> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| DatasetReadError {
        place: name.clone(),
        message: e.to_string(),
    })?;
    let mut set = super::TrainingSet::default();
    let mut door_ids = BTreeMap::new();
    let mut lines = 0;
    for (i, text) in std::io::BufReader::new(file).lines().enumerate() {
        let at = |column: usize, message: String| DatasetReadError {
            place: format!("{name}:{}:{column}", i + 1),
            message,
        };
        let text = text.map_err(|e| at(1, e.to_string()))?;
        if text.trim().is_empty() {
            continue;
        }
        lines += 1;
        let line: DatasetLine =
            serde_json::from_str(&text).map_err(|e| at(e.column(), without_position(&e)))?;
        check_line(&line).map_err(|m| at(1, m))?;
        if let Some(excluded) = exclude {
            let class = line
                .class
                .ok_or_else(|| at(1, "leaving a family out needs each line's \"class\"".into()))?;
            if class == excluded {
                continue;
            }
        }
        set.groups.push(group_of(&line, &mut door_ids));
        set.examples.push(example_of(&line, i + 1));
    }
    Ok((set, lines))
}

/// The line's view group; `door_ids` numbers the door types in order of appearance
/// (a line without one is a door of its own kind, as the generator's unknown types).
fn group_of(
    line: &DatasetLine,
    door_ids: &mut BTreeMap<String, u32>,
) -> doorsim_learned::ViewGroup {
    let door = line.door_type.as_ref().map_or(u32::MAX, |t| {
        let next = u32::try_from(door_ids.len()).unwrap_or(u32::MAX);
        *door_ids.entry(t.clone()).or_insert(next)
    });
    doorsim_learned::ViewGroup {
        door,
        inside: line.side == Some(ViewSide::Inside),
        closed: line.state == Some(DoorState::Closed),
    }
}

/// serde_json's message without its trailing " at line L column C" (the place says it).
fn without_position(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    text.strip_suffix(&suffix).unwrap_or(&text).to_owned()
}

/// A line's values that would poison training.
fn check_line(line: &DatasetLine) -> Result<(), String> {
    if line.ranges.is_empty() {
        return Err("\"ranges\" is empty".into());
    }
    if !(line.angle_increment.is_finite() && line.angle_increment != 0.0) {
        return Err(format!(
            "\"angle_increment\" must be finite and non-zero, got {}",
            line.angle_increment
        ));
    }
    let k = &line.keypoints_in_laser;
    let numbers = [
        line.angle_min,
        line.map_from_laser.x,
        line.map_from_laser.y,
        line.map_from_laser.theta,
        line.prior_hinge_in_laser.x,
        line.prior_hinge_in_laser.y,
        line.prior_lock_in_laser.x,
        line.prior_lock_in_laser.y,
        k.hinge.x,
        k.hinge.y,
        k.lock.x,
        k.lock.y,
        k.corner.x,
        k.corner.y,
    ];
    if numbers.iter().any(|v| !v.is_finite()) {
        return Err("a pose, prior or keypoint coordinate is not finite".into());
    }
    Ok(())
}

/// The labelled example of `line` (the `n`th of its file names its prior).
fn example_of(line: &DatasetLine, n: usize) -> doorsim_learned::LaserExample {
    let map_from_laser = line.map_from_laser;
    let prior = doorsim_msgs::DoorEntry {
        id: line
            .door_type
            .clone()
            .unwrap_or_else(|| format!("line {n}")),
        hinge: map_from_laser.transform_point(line.prior_hinge_in_laser),
        lock: map_from_laser.transform_point(line.prior_lock_in_laser),
        direction: line.direction,
        geometry: line.geometry.clone(),
    };
    let scan = doorsim_msgs::LaserScan {
        stamp_s: 0.0,
        angle_min: line.angle_min,
        angle_increment: line.angle_increment,
        range_min: line.range_min,
        range_max: line.range_max,
        ranges: line
            .ranges
            .iter()
            .map(|r| r.unwrap_or(f32::INFINITY))
            .collect(),
        labels: Vec::new(),
    };
    doorsim_learned::LaserExample::new(&scan, &prior, map_from_laser, &line.keypoints_in_laser)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes `samples` of the built-in suite with `seed` to a temporary file.
    fn written(samples: usize, seed: u64, name: &str) -> std::path::PathBuf {
        let mut suite = EvalSuite::builtin().unwrap();
        suite.settings.seed = seed;
        let path =
            std::env::temp_dir().join(format!("doorsim-{name}-{}.jsonl", std::process::id()));
        let mut file = std::fs::File::create(&path).unwrap();
        write_dataset(&suite, samples, &mut file, |_| ()).unwrap();
        path
    }

    #[test]
    fn a_written_data_set_reads_back_as_the_generator_s_examples() {
        let path = written(60, 7, "readback");
        let (set, lines) = read_dataset(&path, None).unwrap();
        let suite = EvalSuite::builtin().unwrap();
        let want = crate::laser_eval::training_examples(&suite, 60, 7, None, || ()).unwrap();
        assert_eq!((lines, set.examples.len()), (60, 60));
        for (a, b) in set.examples.iter().zip(&want.examples) {
            // The prior goes through the laser frame and back: equal to rounding.
            let close = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-5);
            assert!(close(&a.histogram, &b.histogram));
            assert!(close(&a.points, &b.points));
            assert!(close(&a.aux, &b.aux));
            assert!(close(&a.target, &b.target));
        }
        let (without, _) = read_dataset(&path, Some(DoorClass::Flush)).unwrap();
        let flush = want.examples.len()
            - crate::laser_eval::training_examples(&suite, 60, 7, Some(DoorClass::Flush), || ())
                .unwrap()
                .examples
                .len();
        assert_eq!(without.examples.len(), 60 - flush);
        // Same door type and side, same group, as the generator numbers them.
        let pairs = |g: &[doorsim_learned::ViewGroup]| -> Vec<(usize, usize)> {
            (0..g.len())
                .flat_map(|i| (0..i).map(move |j| (i, j)))
                .filter(|&(i, j)| g[i].door == g[j].door && g[i].inside == g[j].inside)
                .collect()
        };
        assert_eq!(pairs(&set.groups), pairs(&want.groups));
        std::fs::remove_file(path).ok();
    }

    #[test]
    fn a_bad_line_is_named_by_file_line_and_column() {
        let path = written(3, 1, "badline");
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        lines[1] = lines[1].replace("\"angle_increment\":", "\"angle_increment\":\"x\",\"_\":");
        std::fs::write(&path, lines.join("\n")).unwrap();
        let e = read_dataset(&path, None).unwrap_err();
        assert!(
            e.place.starts_with(&format!("{}:2:", path.display())),
            "{e}"
        );
        assert!(e.message.contains("invalid type"), "{e}");
        assert!(!e.message.contains("at line"), "{e}");
        std::fs::remove_file(path).ok();
    }
}
