//! Runs the heuristic detector on every sample and aggregates seed 000's figures:
//! Table 1, the heuristic row of Table 5, the error histograms of Figs. 5 and 6, and the
//! state-classification confusion matrix. Failures are counted, never dropped.

use super::generate::{LaserSample, RecordingPosition, SampleError, detector_rng, generate};
use super::suite::{DoorClass, EvalSuite};
use doorsim_msgs::{DoorState, ViewSide};
use doorsim_perception::laser::{
    DoorKeypointDetector, HeuristicDoorDetector, LaserDoorParams, LaserNotFound,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Histogram bins of 1 cm up to this, then one overflow bin (Figs. 5 and 6), centimetres.
pub const HISTOGRAM_MAX_CM: usize = 20;

/// One evaluated sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleResult {
    /// Index.
    pub index: usize,
    /// Door type.
    pub door_type: String,
    /// Family.
    pub class: DoorClass,
    /// Side of view.
    pub side: ViewSide,
    /// Recording position.
    pub position: RecordingPosition,
    /// True state.
    pub state: DoorState,
    /// True opening angle, degrees.
    pub angle_deg: f64,
    /// Angular resolution, degrees.
    pub resolution_deg: f64,
    /// Effective range noise σ after averaging, metres.
    pub effective_noise_m: f64,
    /// Detected state, `None` when not found.
    pub detected_state: Option<DoorState>,
    /// Detected opening angle, degrees.
    pub detected_angle_deg: Option<f64>,
    /// Mean distance of hinge, lock and corner to the truth, metres (§5.1.3).
    pub error_m: Option<f64>,
    /// Why nothing was found.
    pub not_found: Option<LaserNotFound>,
    /// Detection time, microseconds (the only non-deterministic field).
    pub detect_us: f64,
}

/// Evaluates one sample with a fresh detector RNG.
pub fn evaluate_sample(
    sample: &LaserSample,
    detector: &mut impl DoorKeypointDetector,
    seed: u64,
) -> SampleResult {
    let mut rng = detector_rng(seed, sample.index);
    let started = std::time::Instant::now();
    let found = detector.detect_door(&sample.scan, &sample.prior, sample.map_from_laser, &mut rng);
    let detect_us = started.elapsed().as_secs_f64() * 1e6;
    let (detected_state, detected_angle_deg, error_m, not_found) = match &found {
        Ok(d) => (
            Some(d.state),
            Some(d.opening_angle_rad.to_degrees()),
            Some(
                d.keypoints_in_laser
                    .mean_distance(&sample.keypoints_in_laser),
            ),
            None,
        ),
        Err(e) => (None, None, None, Some(*e)),
    };
    SampleResult {
        index: sample.index,
        door_type: sample.door_type.clone(),
        class: sample.class,
        side: sample.side,
        position: sample.position,
        state: sample.state,
        angle_deg: sample.opening_angle_rad.to_degrees(),
        resolution_deg: sample.resolution_deg,
        effective_noise_m: sample.noise_std_m / f64::from(sample.averaged_scans).sqrt(),
        detected_state,
        detected_angle_deg,
        error_m,
        not_found,
        detect_us,
    }
}

/// Draws, renders and evaluates every sample of `suite` with the heuristic detector on
/// the current rayon pool, in index order.
pub fn evaluate_suite(
    suite: &EvalSuite,
    params: &LaserDoorParams,
    progress: impl Fn() + Sync,
) -> Result<Vec<SampleResult>, SampleError> {
    evaluate_suite_with(
        suite,
        || HeuristicDoorDetector::new(params.clone()),
        progress,
    )
}

/// Draws, renders and evaluates every sample of `suite` with detectors made by `make`
/// (one per worker) on the current rayon pool, in index order.
pub fn evaluate_suite_with<D: DoorKeypointDetector>(
    suite: &EvalSuite,
    make: impl Fn() -> D + Sync + Send,
    progress: impl Fn() + Sync,
) -> Result<Vec<SampleResult>, SampleError> {
    (0..suite.settings.samples)
        .into_par_iter()
        .map_init(make, |detector, index| {
            let sample = generate(suite, index)?;
            let result = evaluate_sample(&sample, detector, suite.settings.seed);
            progress();
            Ok(result)
        })
        .collect()
}

/// Mean error of one group, with its counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupStats {
    /// Samples in the group.
    pub samples: usize,
    /// Samples with a detection.
    pub found: usize,
    /// Mean keypoint distance over the detections, metres.
    pub mean_m: Option<f64>,
    /// Median keypoint distance over the detections, metres.
    pub median_m: Option<f64>,
    /// Share of detections with an error above 0.2 m (the overflow bin).
    pub over_20cm: Option<f64>,
    /// Mean over all samples with each "not found" counted as a 0.2 m error, metres.
    pub mean_misses_as_20cm_m: Option<f64>,
}

impl GroupStats {
    /// Statistics of `results` passing `keep`.
    pub fn of<'a>(results: impl Iterator<Item = &'a SampleResult>) -> Self {
        let mut samples = 0;
        let mut errors: Vec<f64> = Vec::new();
        for r in results {
            samples += 1;
            errors.extend(r.error_m);
        }
        errors.sort_by(f64::total_cmp);
        let found = errors.len();
        let mean_m = (found > 0).then(|| errors.iter().sum::<f64>() / found as f64);
        let median_m = (found > 0).then(|| errors[found / 2]);
        let over_20cm =
            (found > 0).then(|| errors.iter().filter(|e| **e > 0.2).count() as f64 / found as f64);
        let mean_misses_as_20cm_m = (samples > 0).then(|| {
            (errors.iter().sum::<f64>() + 0.2 * (samples - found) as f64) / samples as f64
        });
        Self {
            samples,
            found,
            mean_m,
            median_m,
            over_20cm,
            mean_misses_as_20cm_m,
        }
    }
}

/// A row of Table 1: ours beside the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table1Row {
    /// "both", "inside" or "outside".
    pub side: String,
    /// "all" or "closed, unlatched".
    pub states: String,
    /// Seed 000's Table 1 value, metres.
    pub paper_m: f64,
    /// Ours.
    pub ours: GroupStats,
}

/// Seed 000's four door-localisation methods (Table 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LaserMethod {
    /// §5.1's RANSAC line fitting.
    Heuristic,
    /// §5.2's DoorPointNet.
    PointNet,
    /// §5.3.2's supervised 1D-CNN.
    Cnn,
    /// §5.3.4's unsupervised 1D-CNN.
    Unsupervised,
}

impl LaserMethod {
    /// All four, in Table 5's order.
    pub const ALL: [LaserMethod; 4] = [
        LaserMethod::Heuristic,
        LaserMethod::PointNet,
        LaserMethod::Cnn,
        LaserMethod::Unsupervised,
    ];

    /// Table 5's name.
    pub fn title(self) -> &'static str {
        match self {
            LaserMethod::Heuristic => "Heuristic line fitting",
            LaserMethod::PointNet => "DoorPointNet",
            LaserMethod::Cnn => "1D-CNN supervised",
            LaserMethod::Unsupervised => "1D-CNN unsupervised",
        }
    }

    /// Table 5's average keypoint distance, metres.
    pub fn paper_m(self) -> f64 {
        match self {
            LaserMethod::Heuristic => 0.04,
            LaserMethod::PointNet | LaserMethod::Cnn => 0.02,
            LaserMethod::Unsupervised => 0.05,
        }
    }
}

/// Everything `doorsim eval laser` reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserEvalReport {
    /// Samples evaluated.
    pub samples: usize,
    /// Seed of the set.
    pub seed: u64,
    /// Table 1 rows.
    pub table1: Vec<Table1Row>,
    /// The method evaluated.
    pub method: LaserMethod,
    /// Its Table 5 row: paper, ours over detections, ours with misses as 20 cm (metres).
    pub table5: (f64, Option<f64>, Option<f64>),
    /// Per side × true state.
    pub by_side_state: Vec<(ViewSide, DoorState, GroupStats)>,
    /// Per class × side × true state.
    pub by_class_side_state: Vec<(DoorClass, ViewSide, DoorState, GroupStats)>,
    /// Per angular resolution × side × true state (resolution in degrees).
    pub by_resolution_side_state: Vec<(f64, ViewSide, DoorState, GroupStats)>,
    /// Confusion matrix: rows true state (ALL order), columns detected state then "not found".
    pub confusion: [[usize; 5]; 4],
    /// Share of samples whose state was classified right (not-found counts as wrong).
    pub state_accuracy: f64,
    /// Share of detections whose state was classified right.
    pub state_accuracy_found: f64,
    /// Not-found reasons and counts.
    pub not_found: Vec<(LaserNotFound, usize)>,
    /// Mean and 99th-percentile detection time, microseconds.
    pub detect_us: (f64, f64),
}

fn table1_row(
    results: &[SampleResult],
    side: Option<ViewSide>,
    closed_only: bool,
    paper_m: f64,
) -> Table1Row {
    let keep = |r: &&SampleResult| {
        side.is_none_or(|s| r.side == s)
            && (!closed_only || matches!(r.state, DoorState::Closed | DoorState::Unlatched))
    };
    Table1Row {
        side: match side {
            None => "both",
            Some(ViewSide::Inside) => "inside",
            Some(ViewSide::Outside) => "outside",
        }
        .to_string(),
        states: if closed_only {
            "closed, unlatched"
        } else {
            "all"
        }
        .to_string(),
        paper_m,
        ours: GroupStats::of(results.iter().filter(keep)),
    }
}

/// Aggregates `results` into the report.
pub fn report(results: &[SampleResult], seed: u64, method: LaserMethod) -> LaserEvalReport {
    let table1 = vec![
        table1_row(results, None, false, 0.0401),
        table1_row(results, Some(ViewSide::Inside), false, 0.0417),
        table1_row(results, Some(ViewSide::Outside), false, 0.0386),
        table1_row(results, None, true, 0.0340),
    ];
    let sides = [ViewSide::Inside, ViewSide::Outside];
    let mut by_side_state = Vec::new();
    let mut by_class_side_state = Vec::new();
    let mut by_resolution_side_state = Vec::new();
    let mut resolutions: Vec<f64> = results.iter().map(|r| r.resolution_deg).collect();
    resolutions.sort_by(f64::total_cmp);
    resolutions.dedup();
    for side in sides {
        for state in DoorState::ALL {
            let group = |r: &&SampleResult| r.side == side && r.state == state;
            by_side_state.push((side, state, GroupStats::of(results.iter().filter(group))));
            for class in [DoorClass::Public, DoorClass::Private, DoorClass::Flush] {
                let stats =
                    GroupStats::of(results.iter().filter(group).filter(|r| r.class == class));
                if stats.samples > 0 {
                    by_class_side_state.push((class, side, state, stats));
                }
            }
            for &resolution in &resolutions {
                let stats = GroupStats::of(
                    results
                        .iter()
                        .filter(group)
                        .filter(|r| r.resolution_deg == resolution),
                );
                by_resolution_side_state.push((resolution, side, state, stats));
            }
        }
    }
    let mut confusion = [[0usize; 5]; 4];
    let state_index = |s: DoorState| DoorState::ALL.iter().position(|x| *x == s).unwrap_or(0);
    for r in results {
        let column = r.detected_state.map_or(4, state_index);
        confusion[state_index(r.state)][column] += 1;
    }
    let right: usize = (0..4).map(|i| confusion[i][i]).sum();
    let mut not_found: Vec<(LaserNotFound, usize)> = Vec::new();
    for reason in results.iter().filter_map(|r| r.not_found) {
        match not_found.iter_mut().find(|(k, _)| *k == reason) {
            Some((_, n)) => *n += 1,
            None => not_found.push((reason, 1)),
        }
    }
    not_found.sort_by_key(|(k, _)| format!("{k:?}"));
    let mut times: Vec<f64> = results.iter().map(|r| r.detect_us).collect();
    times.sort_by(f64::total_cmp);
    let detect_us = if times.is_empty() {
        (0.0, 0.0)
    } else {
        (
            times.iter().sum::<f64>() / times.len() as f64,
            times[(times.len() * 99 / 100).min(times.len() - 1)],
        )
    };
    LaserEvalReport {
        samples: results.len(),
        seed,
        method,
        table5: (
            method.paper_m(),
            table1[0].ours.mean_m,
            table1[0].ours.mean_misses_as_20cm_m,
        ),
        table1,
        by_side_state,
        by_class_side_state,
        by_resolution_side_state,
        confusion,
        state_accuracy: right as f64 / results.len().max(1) as f64,
        state_accuracy_found: right as f64
            / results
                .iter()
                .filter(|r| r.detected_state.is_some())
                .count()
                .max(1) as f64,
        not_found,
        detect_us,
    }
}

/// Per true state (in [`DoorState::ALL`] order): (samples the detector missed, samples),
/// over `side` (both sides when `None`).
pub fn misses_by_state(results: &[SampleResult], side: Option<ViewSide>) -> [(usize, usize); 4] {
    let mut out = [(0usize, 0usize); 4];
    for r in results.iter().filter(|r| side.is_none_or(|s| r.side == s)) {
        let row = DoorState::ALL
            .iter()
            .position(|x| *x == r.state)
            .unwrap_or(0);
        out[row].1 += 1;
        out[row].0 += usize::from(r.detected_state.is_none());
    }
    out
}

/// Error histogram by *detected* state (Figs. 5 and 6): `counts[state][bin]`, bins of
/// 1 cm from 0 to 20 cm and one overflow bin. Not-found samples have no detected state and
/// are counted in the report's confusion matrix instead.
pub fn histogram(
    results: &[SampleResult],
    side: Option<ViewSide>,
) -> [[usize; HISTOGRAM_MAX_CM + 1]; 4] {
    let mut counts = [[0usize; HISTOGRAM_MAX_CM + 1]; 4];
    for r in results.iter().filter(|r| side.is_none_or(|s| r.side == s)) {
        if let (Some(state), Some(error)) = (r.detected_state, r.error_m) {
            let row = DoorState::ALL.iter().position(|x| *x == state).unwrap_or(0);
            let bin = ((error * 100.0).floor() as usize).min(HISTOGRAM_MAX_CM);
            counts[row][bin] += 1;
        }
    }
    counts
}
