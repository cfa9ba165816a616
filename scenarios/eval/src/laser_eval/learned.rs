//! Training data and training for seed 000's learned detectors (§5.3.2–5.3.3): the same
//! LaserDoors-like generator as the evaluation, drawn with another seed so the evaluated
//! samples are never trained on, turned into labelled examples and fed to the 1D-CNN.

use super::generate::{SampleError, generate};
use super::suite::{DoorClass, EvalSuite};
use doorsim_learned::{
    CnnConfig, CnnModel, DoorCnn, EpochRecord, LaserExample, Split, TrainConfig, TrainingRecord,
    evaluate, train,
};
use rand::SeedableRng;
use rayon::prelude::*;

/// What to train on and how.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserTrainSettings {
    /// Samples drawn (all splits).
    pub samples: usize,
    /// Seed of the drawn samples (the evaluation uses its suite's seed, 0 by default).
    pub data_seed: u64,
    /// Door family left out of training (a generalisation row), if any.
    pub exclude_class: Option<DoorClass>,
    /// Optimiser settings; its seed also initialises the weights.
    pub train: TrainConfig,
}

/// Why training stopped.
#[derive(Debug, thiserror::Error)]
pub enum LearnedError {
    /// A sample could not be drawn.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// The network failed.
    #[error("network: {0}")]
    Candle(#[from] candle_core::Error),
    /// Nothing left to train on.
    #[error("no training samples (all {0} drawn samples were excluded)")]
    Empty(usize),
}

/// The labelled examples of samples `0..samples` of `suite` drawn with `seed`, without
/// those of `exclude`, in parallel on the current rayon pool, in index order.
pub fn training_examples(
    suite: &EvalSuite,
    samples: usize,
    seed: u64,
    exclude: Option<DoorClass>,
    progress: impl Fn() + Sync,
) -> Result<Vec<LaserExample>, SampleError> {
    let mut suite = suite.clone();
    suite.settings.seed = seed;
    let drawn: Vec<Option<LaserExample>> = (0..samples)
        .into_par_iter()
        .map(|i| {
            let s = generate(&suite, i)?;
            progress();
            Ok((Some(s.class) != exclude).then(|| {
                LaserExample::new(&s.scan, &s.prior, s.map_from_laser, &s.keypoints_in_laser)
            }))
        })
        .collect::<Result<_, SampleError>>()?;
    Ok(drawn.into_iter().flatten().collect())
}

/// Trains a fresh 1D-CNN on `examples` (split 60/20/20 by the training seed) and records
/// how; `on_epoch` sees each epoch.
pub fn train_cnn(
    examples: &[LaserExample],
    source: String,
    settings: &LaserTrainSettings,
    on_epoch: impl FnMut(&EpochRecord),
) -> Result<(CnnModel, Vec<EpochRecord>), LearnedError> {
    if examples.is_empty() {
        return Err(LearnedError::Empty(settings.samples));
    }
    let config = settings.train;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(config.seed);
    let net = DoorCnn::new(CnnConfig::default(), &mut rng)?;
    let split = Split::new(examples.len(), config.seed);
    let started = std::time::Instant::now();
    let epochs = train(&net, examples, &split, &config, on_epoch)?;
    let train_seconds = started.elapsed().as_secs_f64();
    let (validation_loss, validation_error_m) = evaluate(&net, examples, &split.validation, 512)?;
    let (_, test_error_m) = evaluate(&net, examples, &split.test, 512)?;
    let record = TrainingRecord {
        model: "cnn".into(),
        examples: examples.len(),
        source,
        data_samples: settings.samples,
        data_seed: settings.data_seed,
        excluded_family: settings.exclude_class.map(|c| format!("{c:?}").to_lowercase()),
        train: config,
        validation_loss,
        validation_error_m,
        test_error_m,
        train_seconds,
    };
    Ok((CnnModel { net, record }, epochs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_learned::{CnnDoorDetector, Split};
    use doorsim_perception::laser::histogram::KEYPOINT_OUTPUTS;

    /// Mean keypoint distance of answering the prior (hinge and lock where the database
    /// says, the leaf closed) on `indices`, metres.
    fn prior_only_error(examples: &[LaserExample], indices: &[usize]) -> f64 {
        let total: f64 = indices
            .iter()
            .map(|&i| {
                let t = examples[i].target;
                (0..KEYPOINT_OUTPUTS / 2)
                    .map(|k| f64::from(t[2 * k].hypot(t[2 * k + 1])))
                    .sum::<f64>()
                    / 3.0
            })
            .sum();
        total / indices.len() as f64
    }

    #[test]
    fn a_few_epochs_on_a_small_set_beat_the_prior_alone() {
        let suite = EvalSuite::builtin().unwrap();
        let examples = training_examples(&suite, 2000, 1, None, || ()).unwrap();
        let settings = LaserTrainSettings {
            samples: 2000,
            data_seed: 1,
            exclude_class: None,
            train: TrainConfig {
                epochs: 6,
                ..TrainConfig::default()
            },
        };
        let (model, epochs) = train_cnn(&examples, "test".into(), &settings, |_| ()).unwrap();
        let split = Split::new(examples.len(), settings.train.seed);
        let baseline = prior_only_error(&examples, &split.test);
        assert!(
            model.record.test_error_m < 0.6 * baseline,
            "test split {:.4} m, prior alone {baseline:.4} m",
            model.record.test_error_m
        );
        assert!(epochs.last().unwrap().train_loss < epochs[0].train_loss);
    }

    #[test]
    fn training_is_a_pure_function_of_its_seeds() {
        let suite = EvalSuite::builtin().unwrap();
        let examples = training_examples(&suite, 300, 3, None, || ()).unwrap();
        let settings = LaserTrainSettings {
            samples: 300,
            data_seed: 3,
            exclude_class: None,
            train: TrainConfig {
                epochs: 2,
                ..TrainConfig::default()
            },
        };
        let run = || {
            let (m, e) = train_cnn(&examples, "t".into(), &settings, |_| ()).unwrap();
            let losses: Vec<f64> = e.iter().map(|r| r.validation_loss).collect();
            (m.record.test_error_m, losses)
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn an_excluded_family_is_left_out_of_the_examples() {
        let suite = EvalSuite::builtin().unwrap();
        let all = training_examples(&suite, 240, 1, None, || ()).unwrap();
        let without = training_examples(&suite, 240, 1, Some(DoorClass::Flush), || ()).unwrap();
        assert_eq!(all.len(), 240);
        // 6 of the 24 door types are flush.
        assert_eq!(without.len(), 180);
    }

    /// The committed model, loaded, gives the validation error its header records on the
    /// examples that the record names (regenerated from the suite and the seeds).
    #[test]
    fn the_committed_model_reproduces_its_recorded_validation_error() {
        let model = doorsim_learned::CnnModel::committed().unwrap();
        let r = &model.record;
        let suite = EvalSuite::builtin().unwrap();
        assert_eq!(r.excluded_family, None);
        let examples = training_examples(&suite, r.data_samples, r.data_seed, None, || ()).unwrap();
        assert_eq!(examples.len(), r.examples);
        let split = Split::new(examples.len(), r.train.seed);
        let (loss, error) = evaluate(&model.net, &examples, &split.validation, 512).unwrap();
        assert!((error - r.validation_error_m).abs() < 1e-5, "{error} vs {}", r.validation_error_m);
        assert!((loss - r.validation_loss).abs() < 1e-3 * r.validation_loss);
        // And it meets Table 5's 2 cm there.
        assert!(error <= 0.02, "{error}");
        let _ = CnnDoorDetector::committed();
    }
}
