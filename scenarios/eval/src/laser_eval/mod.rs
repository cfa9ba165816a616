//! `doorsim eval laser` and `doorsim dataset laser`: seed 000's LaserDoors protocol
//! reproduced in the simulator, for the heuristic detector and for training data.

mod dataset;
mod depth;
mod evaluate;
mod generate;
mod learned;
mod output;
mod suite;

pub use dataset::{DatasetError, DatasetReadError, DatasetRecord, read_dataset, write_dataset};
pub use depth::{
    DepthEvalError, DepthRow, DepthScanSetup, PairedResult, S300_RESOLUTION_DEG, depth_markdown,
    depth_report, evaluate_depth, horizon_rows,
};
pub use evaluate::{
    GroupStats, HISTOGRAM_MAX_CM, LaserEvalReport, LaserMethod, SampleResult, Table1Row,
    evaluate_sample, evaluate_suite, evaluate_suite_with, histogram, misses_by_state, report,
};
pub use generate::{
    LaserSample, RecordingPosition, SampleError, detector_rng, generate, generate_with_sim,
};
pub use learned::{
    LaserTrainSettings, LearnedError, Table4, TrainingSet, table4, table4_markdown, train_cnn,
    train_from, train_model, train_pointnet, train_unsupervised_cnn, training_examples,
    training_examples_in,
};
pub use output::{
    histogram_csv, markdown, pair_training_csv, samples_csv, summary_text, table5_markdown,
    training_csv, training_png, write_all,
};
pub use suite::{DoorClass, DoorType, EvalSettings, EvalSuite};

/// Indices of the samples `rests` × (number of door types) of one door per class
/// (`public_01`, `private_01`, `flush_01`), with that door's name.
#[cfg(test)]
pub(crate) fn middle_samples(
    suite: &EvalSuite,
    rests: std::ops::Range<usize>,
) -> Vec<(&'static str, usize)> {
    let n = suite.doors.len();
    let mut out = Vec::new();
    for class_door in ["public_01", "private_01", "flush_01"] {
        if let Some(d) = suite.doors.iter().position(|t| t.name == class_door) {
            out.extend(rests.clone().map(|rest| (class_door, rest * n + d)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::{DoorState, ViewSide};
    use doorsim_perception::laser::HeuristicDoorDetector;

    /// No noise, no augmentation, the scanner 1 m in front of the door's middle, a
    /// 0.1° scan (seed 000 §6's virtual scan from a depth image resolves finer still).
    fn exact_suite() -> EvalSuite {
        EvalSuite::from_text(
            "exact.toml",
            "[eval]\nnoise_std_m = [0.0, 0.0]\naverage_scans = [1]\norigin_offset_m = 0.0\n\
             origin_yaw_deg = 0.0\nprior_offset_m = 0.0\nprior_yaw_deg = 0.0\nresolutions_deg = [0.1]\n",
        )
        .unwrap()
    }

    #[test]
    fn noise_free_keypoints_lie_within_a_centimetre_for_every_state_and_side() {
        let suite = exact_suite();
        let mut detector = HeuristicDoorDetector::new(suite.detector.clone());
        let mut seen = Vec::new();
        // Samples 8n..16n are the middle recording position.
        for (class_door, index) in middle_samples(&suite, 8..16) {
            let sample = generate(&suite, index).unwrap();
            assert_eq!(sample.position, RecordingPosition::Middle);
            let result = evaluate_sample(&sample, &mut detector, 0);
            let error = result.error_m.unwrap_or(f64::INFINITY);
            assert!(
                error < 0.01,
                "{class_door} {:?} {:?}: error {error} m, {:?}",
                sample.side,
                sample.state,
                result.not_found
            );
            assert_eq!(result.detected_state, Some(sample.state), "{result:?}");
            seen.push((sample.side, sample.state));
        }
        for side in [ViewSide::Inside, ViewSide::Outside] {
            for state in DoorState::ALL {
                assert!(
                    seen.contains(&(side, state)),
                    "{side:?} {state:?} not covered"
                );
            }
        }
    }

    #[test]
    fn augmented_sample_set_meets_the_papers_table_1() {
        let mut suite = EvalSuite::builtin().unwrap();
        suite.settings.samples = 576;
        let results = evaluate_suite(&suite, &suite.detector, || ()).unwrap();
        let report = report(&results, suite.settings.seed, LaserMethod::Heuristic);
        let both_all = report.table1[0].ours.mean_m.unwrap();
        let closed = report.table1[3].ours.mean_m.unwrap();
        assert!(
            both_all <= 0.040,
            "both/all mean {both_all} m (paper 0.0401)"
        );
        assert!(
            closed <= 0.034,
            "closed+unlatched mean {closed} m (paper 0.0340)"
        );
        assert!(
            report.state_accuracy_found >= 0.95,
            "{}",
            report.state_accuracy_found
        );
        // Failures are counted, not dropped.
        let not_found: usize = report.not_found.iter().map(|(_, n)| n).sum();
        assert_eq!(report.table1[0].ours.samples, 576);
        assert_eq!(report.table1[0].ours.found + not_found, 576);
    }

    #[test]
    fn evaluation_is_a_pure_function_of_seed_and_index() {
        let mut suite = EvalSuite::builtin().unwrap();
        suite.settings.samples = 48;
        let strip = |mut r: Vec<SampleResult>| {
            r.iter_mut().for_each(|s| s.detect_us = 0.0);
            r
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let a = strip(one.install(|| evaluate_suite(&suite, &suite.detector, || ()).unwrap()));
        let b = strip(evaluate_suite(&suite, &suite.detector, || ()).unwrap());
        assert_eq!(a, b);
        suite.settings.seed = 1;
        let c = strip(evaluate_suite(&suite, &suite.detector, || ()).unwrap());
        assert_ne!(a, c);
    }

    /// A distance range spreads the scanner over it, in a room grown to hold it.
    #[test]
    fn a_distance_range_draws_views_from_near_to_far() {
        let approach = EvalSuite::from_file(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../assets/laserdoors_approach.toml"),
        )
        .unwrap();
        let distances: Vec<f64> = (0..96)
            .map(|i| {
                let s = generate(&approach, i).unwrap();
                let laser_c = s.door.from_map(s.map_from_laser.translation());
                laser_c.y.abs()
            })
            .collect();
        let (lo, hi) = distances
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &d| (a.min(d), b.max(d)));
        assert!((0.3..1.0).contains(&lo), "nearest {lo} m");
        assert!(hi > 3.0 && hi <= 4.1, "farthest {hi} m");
    }
}
