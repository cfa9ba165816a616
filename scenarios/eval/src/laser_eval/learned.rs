//! Training data and training for seed 000's learned detectors (§5.3.2–5.3.3): the same
//! LaserDoors-like generator as the evaluation, drawn with another seed so the evaluated
//! samples are never trained on, turned into labelled examples and fed to the 1D-CNN.

use super::generate::{SampleError, generate};
use super::suite::{DoorClass, EvalSuite};

use doorsim_learned::{
    CnnConfig, DoorCnn, DoorPointNet, EpochRecord, KeypointSpread, LaserExample, LearnedModel,
    LearnedNet, PairEpochRecord, PointNetConfig, Split, TrainConfig, TrainingRecord,
    UnsupervisedCnn, ViewGroup, evaluate, keypoint_spread, train_drawing, train_unsupervised,
    unsupervised_config,
};
use doorsim_msgs::{DoorState, ViewSide};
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
    /// Each epoch after the first trains on its own fresh draw (samples from index
    /// `samples` on) instead of the training split again.
    pub fresh_draws: bool,
    /// The `dataset laser` file trained on instead of the generator (then `samples` is
    /// its line count and `data_seed` unused).
    pub data_file: Option<std::path::PathBuf>,
    /// The suite file the samples are drawn from, when not the built-in one.
    pub suite_file: Option<std::path::PathBuf>,
    /// The model file whose weights training starts from, when not fresh ones (the
    /// caller loads it; this names it in the record).
    pub initial_model: Option<std::path::PathBuf>,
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

/// Labelled examples, and which door and side each shows (the unsupervised variant's
/// pairs and Table 4's groups).
#[derive(Debug, Clone, Default)]
pub struct TrainingSet {
    /// The examples, in sample order.
    pub examples: Vec<LaserExample>,
    /// Per example: its door type (catalogue index), side and whether the leaf is closed.
    pub groups: Vec<ViewGroup>,
}

/// The labelled examples of samples `0..samples` of `suite` drawn with `seed`, without
/// those of `exclude`, in parallel on the current rayon pool, in index order.
pub fn training_examples(
    suite: &EvalSuite,
    samples: usize,
    seed: u64,
    exclude: Option<DoorClass>,
    progress: impl Fn() + Sync,
) -> Result<TrainingSet, SampleError> {
    training_examples_in(suite, 0..samples, seed, exclude, progress)
}

/// [`training_examples`] of the samples with indices in `range`.
pub fn training_examples_in(
    suite: &EvalSuite,
    range: std::ops::Range<usize>,
    seed: u64,
    exclude: Option<DoorClass>,
    progress: impl Fn() + Sync,
) -> Result<TrainingSet, SampleError> {
    let mut suite = suite.clone();
    suite.settings.seed = seed;
    let drawn: Vec<Option<(LaserExample, ViewGroup)>> = range
        .into_par_iter()
        .map(|i| {
            let s = generate(&suite, i)?;
            progress();
            let door = suite.doors.iter().position(|d| d.name == s.door_type);
            let group = ViewGroup {
                door: door.map_or(u32::MAX, |d| d as u32),
                inside: s.side == ViewSide::Inside,
                closed: s.state == DoorState::Closed,
            };
            Ok((Some(s.class) != exclude).then(|| {
                let e =
                    LaserExample::new(&s.scan, &s.prior, s.map_from_laser, &s.keypoints_in_laser);
                (e, group)
            }))
        })
        .collect::<Result<_, SampleError>>()?;
    let (examples, groups) = drawn.into_iter().flatten().unzip();
    Ok(TrainingSet { examples, groups })
}

/// Trains a fresh 1D-CNN (§5.3.2's sizes) on `examples`; see [`train_model`].
pub fn train_cnn(
    suite: &EvalSuite,
    examples: &[LaserExample],
    source: String,
    settings: &LaserTrainSettings,
    on_epoch: impl FnMut(&EpochRecord),
) -> Result<(LearnedModel<DoorCnn>, Vec<EpochRecord>), LearnedError> {
    train_model(suite, examples, source, settings, on_epoch, |rng| {
        DoorCnn::new(CnnConfig::default(), rng)
    })
}

/// Trains `start` further on `examples` (`settings.initial_model` names its file); see
/// [`train_model`].
pub fn train_from<N: LearnedNet>(
    start: N,
    suite: &EvalSuite,
    examples: &[LaserExample],
    source: String,
    settings: &LaserTrainSettings,
    on_epoch: impl FnMut(&EpochRecord),
) -> Result<(LearnedModel<N>, Vec<EpochRecord>), LearnedError> {
    train_model(suite, examples, source, settings, on_epoch, |_| Ok(start))
}

/// Trains a fresh DoorPointNet (§5.2, narrowed: [`PointNetConfig::default`]) on
/// `examples`; see [`train_model`].
pub fn train_pointnet(
    suite: &EvalSuite,
    examples: &[LaserExample],
    source: String,
    settings: &LaserTrainSettings,
    on_epoch: impl FnMut(&EpochRecord),
) -> Result<(LearnedModel<DoorPointNet>, Vec<EpochRecord>), LearnedError> {
    train_model(suite, examples, source, settings, on_epoch, |rng| {
        DoorPointNet::new(PointNetConfig::default(), rng)
    })
}

/// Trains the network `init` draws from the training seed on `examples` (split 60/20/20
/// by that seed) and records how; `on_epoch` sees each epoch. With
/// `settings.fresh_draws`, epoch `e ≥ 2` trains on samples
/// `samples + (e − 2)·n .. samples + (e − 1)·n` of `suite` instead (`n` the training
/// split's size), all drawn with the data seed and none of them validated or tested on.
pub fn train_model<N: LearnedNet>(
    suite: &EvalSuite,
    examples: &[LaserExample],
    source: String,
    settings: &LaserTrainSettings,
    on_epoch: impl FnMut(&EpochRecord),
    init: impl FnOnce(&mut rand_chacha::ChaCha8Rng) -> candle_core::Result<N>,
) -> Result<(LearnedModel<N>, Vec<EpochRecord>), LearnedError> {
    if examples.is_empty() {
        return Err(LearnedError::Empty(settings.samples));
    }
    let config = settings.train;
    let net = init(&mut rand_chacha::ChaCha8Rng::seed_from_u64(config.seed))?;
    let split = Split::new(examples.len(), config.seed);
    let per_epoch = split.train.len();
    let draw = |epoch: usize| -> Result<Option<Vec<LaserExample>>, LearnedError> {
        if !settings.fresh_draws || epoch < 2 {
            return Ok(None);
        }
        let start = settings.samples + (epoch - 2) * per_epoch;
        let range = start..start + per_epoch;
        let set = training_examples_in(
            suite,
            range,
            settings.data_seed,
            settings.exclude_class,
            || (),
        )?;
        Ok(Some(set.examples))
    };
    let started = std::time::Instant::now();
    let epochs = train_drawing(&net, examples, &split, &config, draw, on_epoch)?;
    let train_seconds = started.elapsed().as_secs_f64();
    let (validation_loss, validation_error_m) = evaluate(&net, examples, &split.validation, 512)?;
    let (_, test_error_m) = evaluate(&net, examples, &split.test, 512)?;
    let record = TrainingRecord {
        validation_loss,
        validation_error_m,
        test_error_m,
        train_seconds,
        ..record_of(N::FAMILY, examples.len(), source, settings)
    };
    Ok((LearnedModel { net, record }, epochs))
}

/// The record of training `family` on `examples` examples from `source` with
/// `settings`, its results still zero.
fn record_of(
    family: &str,
    examples: usize,
    source: String,
    settings: &LaserTrainSettings,
) -> TrainingRecord {
    let name = |p: &Option<std::path::PathBuf>| p.as_ref().map(|p| p.display().to_string());
    TrainingRecord {
        model: family.into(),
        examples,
        source,
        data_samples: settings.samples,
        data_seed: settings.data_seed,
        excluded_family: settings
            .exclude_class
            .map(|c| format!("{c:?}").to_lowercase()),
        fresh_draws: settings.fresh_draws,
        data_file: name(&settings.data_file),
        suite: name(&settings.suite_file),
        initial_model: name(&settings.initial_model),
        train: settings.train,
        validation_loss: 0.0,
        validation_error_m: 0.0,
        test_error_m: 0.0,
        train_seconds: 0.0,
    }
}

/// Table 4: the unsupervised keypoints' spread in door coordinates on the test split.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table4 {
    /// (rows' name, seed 000's (σx, σy) abs of keypoint 1 and 2, ours).
    pub rows: Vec<(String, [f64; 6], KeypointSpread)>,
    /// The mean `abs` over both keypoints, inside and outside, all states, metres
    /// (§5.3.5's overall 0.05 m).
    pub overall_m: f64,
}

/// Trains §5.3.4's unsupervised 1D-CNN on pairs of views of the same door and side from
/// the training split, and scores Table 4 on the test split.
pub fn train_unsupervised_cnn(
    set: &TrainingSet,
    source: String,
    settings: &LaserTrainSettings,
    on_epoch: impl FnMut(&PairEpochRecord),
) -> Result<(LearnedModel<UnsupervisedCnn>, Vec<PairEpochRecord>, Table4), LearnedError> {
    if set.examples.is_empty() {
        return Err(LearnedError::Empty(settings.samples));
    }
    let config = settings.train;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(config.seed);
    let net = DoorCnn::new(unsupervised_config(), &mut rng)?;
    let split = Split::new(set.examples.len(), config.seed);
    let started = std::time::Instant::now();
    let epochs = train_unsupervised(&net, &set.examples, &set.groups, &split, &config, on_epoch)?;
    let train_seconds = started.elapsed().as_secs_f64();
    let validation = keypoint_spread(&net, &set.examples, &set.groups, &split.validation)?;
    let table4 = table4(&net, set, &split.test)?;
    let record = TrainingRecord {
        fresh_draws: false,
        validation_loss: validation.mean_abs_m().powi(2),
        validation_error_m: validation.mean_abs_m(),
        test_error_m: table4.overall_m,
        train_seconds,
        ..record_of("unsupervised", set.examples.len(), source, settings)
    };
    Ok((
        LearnedModel {
            net: UnsupervisedCnn(net),
            record,
        },
        epochs,
        table4,
    ))
}

/// Table 4's rows for `net` on `indices`, beside seed 000's.
pub fn table4(net: &DoorCnn, set: &TrainingSet, indices: &[usize]) -> Result<Table4, LearnedError> {
    let rows_spec: [(&str, bool, bool, [f64; 6]); 4] = [
        (
            "outside all states",
            false,
            false,
            [0.025, 0.022, 0.033, 0.028, 0.035, 0.044],
        ),
        (
            "inside all states",
            true,
            false,
            [0.027, 0.044, 0.051, 0.036, 0.063, 0.072],
        ),
        (
            "outside only closed",
            false,
            true,
            [0.024, 0.026, 0.035, 0.032, 0.036, 0.048],
        ),
        (
            "inside only closed",
            true,
            true,
            [0.035, 0.052, 0.062, 0.052, 0.073, 0.089],
        ),
    ];
    let mut rows = Vec::new();
    for (name, inside, closed_only, paper) in rows_spec {
        let subset: Vec<usize> = indices
            .iter()
            .copied()
            .filter(|&i| set.groups[i].inside == inside && (!closed_only || set.groups[i].closed))
            .collect();
        let spread = keypoint_spread(net, &set.examples, &set.groups, &subset)?;
        rows.push((name.to_owned(), paper, spread));
    }
    let overall_m = 0.5 * (rows[0].2.mean_abs_m() + rows[1].2.mean_abs_m());
    Ok(Table4 { rows, overall_m })
}

/// Table 4 as Markdown, in the paper's axes: x perpendicular to the door baseline, y along it.
pub fn table4_markdown(t: &Table4) -> String {
    let mut s = String::from(
        "| views | keypoint 1 σ (x ⟂, y ∥) abs, paper | ours | keypoint 2 σ (x ⟂, y ∥) abs, paper | ours | doors |\n|---|---|---|---|---|---|\n",
    );
    for (name, p, ours) in &t.rows {
        let (a, b) = (ours.first_m, ours.second_m);
        s.push_str(&format!(
            "| {name} | ({:.3}, {:.3}) {:.3} | ({:.3}, {:.3}) {:.3} | ({:.3}, {:.3}) {:.3} | ({:.3}, {:.3}) {:.3} | {} |\n",
            p[0], p[1], p[2], a.1, a.0, a.0.hypot(a.1), p[3], p[4], p[5], b.1, b.0, b.0.hypot(b.1), ours.doors
        ));
    }
    s.push_str(&format!(
        "\nOverall (mean abs over both keypoints, inside and outside): paper 0.05 m, ours {:.3} m\n",
        t.overall_m
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_learned::Split;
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

    /// Training `samples` drawn with `data_seed` for `epochs`, the other settings default.
    fn settings(samples: usize, data_seed: u64, epochs: usize) -> LaserTrainSettings {
        LaserTrainSettings {
            samples,
            data_seed,
            exclude_class: None,
            fresh_draws: false,
            data_file: None,
            suite_file: None,
            initial_model: None,
            train: TrainConfig {
                epochs,
                ..TrainConfig::default()
            },
        }
    }

    /// Trains with `train` on `samples` drawn with `seed` for `epochs`: the test split's
    /// error, the prior alone's there (metres), and the epochs.
    fn trained_against_prior<N>(
        samples: usize,
        seed: u64,
        epochs: usize,
        train: impl FnOnce(
            &EvalSuite,
            &[LaserExample],
            &LaserTrainSettings,
        ) -> Result<(LearnedModel<N>, Vec<EpochRecord>), LearnedError>,
    ) -> (f64, f64, Vec<EpochRecord>) {
        let suite = EvalSuite::builtin().unwrap();
        let examples = training_examples(&suite, samples, seed, None, || ())
            .unwrap()
            .examples;
        let settings = settings(samples, seed, epochs);
        let (model, records) = train(&suite, &examples, &settings).unwrap();
        let split = Split::new(examples.len(), settings.train.seed);
        let baseline = prior_only_error(&examples, &split.test);
        (model.record.test_error_m, baseline, records)
    }

    #[test]
    fn a_few_epochs_on_a_small_set_beat_the_prior_alone() {
        let (error, prior, epochs) = trained_against_prior(2000, 1, 6, |u, e, s| {
            train_cnn(u, e, "test".into(), s, |_| ())
        });
        assert!(
            error < 0.6 * prior,
            "test split {error:.4} m, prior alone {prior:.4} m"
        );
        assert!(epochs.last().unwrap().train_loss < epochs[0].train_loss);
    }

    #[test]
    fn training_is_a_pure_function_of_its_seeds() {
        let suite = EvalSuite::builtin().unwrap();
        let examples = training_examples(&suite, 300, 3, None, || ())
            .unwrap()
            .examples;
        let run = |fresh_draws: bool| {
            let settings = LaserTrainSettings {
                fresh_draws,
                ..settings(300, 3, 2)
            };
            let (m, e) = train_cnn(&suite, &examples, "t".into(), &settings, |_| ()).unwrap();
            let losses: Vec<f64> = e.iter().map(|r| r.validation_loss).collect();
            (m.record.test_error_m, losses)
        };
        assert_eq!(run(false), run(false));
        let (fresh, again) = (run(true), run(true));
        assert_eq!(fresh, again);
        // The first epoch trains on the split either way; the second on new samples.
        let split = run(false);
        assert_eq!(fresh.1[0], split.1[0]);
        assert_ne!(fresh.1[1], split.1[1]);
    }

    #[test]
    fn an_excluded_family_is_left_out_of_the_examples() {
        let suite = EvalSuite::builtin().unwrap();
        let all = training_examples(&suite, 240, 1, None, || ())
            .unwrap()
            .examples;
        let without = training_examples(&suite, 240, 1, Some(DoorClass::Flush), || ())
            .unwrap()
            .examples;
        assert_eq!(all.len(), 240);
        // 6 of the 24 door types are flush.
        assert_eq!(without.len(), 180);
    }

    /// The set a committed model's record names, drawn once per test process (the
    /// committed models share it).
    fn committed_training_set(r: &TrainingRecord) -> std::sync::Arc<TrainingSet> {
        use std::sync::{Arc, Mutex};
        type Cache = Mutex<Vec<((usize, u64, Option<String>), Arc<TrainingSet>)>>;
        static SETS: Cache = Mutex::new(Vec::new());
        let key = (r.data_samples, r.data_seed, r.suite.clone());
        let mut sets = SETS.lock().unwrap();
        if let Some((_, s)) = sets.iter().find(|(k, _)| *k == key) {
            return s.clone();
        }
        let suite = match &r.suite {
            Some(path) => EvalSuite::from_file(
                &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../..")
                    .join(path),
            )
            .unwrap(),
            None => EvalSuite::builtin().unwrap(),
        };
        let set = Arc::new(training_examples(&suite, key.0, key.1, None, || ()).unwrap());
        sets.push((key, set.clone()));
        set
    }

    /// A committed model, loaded, gives the validation error its header records on the
    /// examples that the record names (regenerated from the suite and the seeds), and
    /// that error is at most `guard_m`, a floor against committing a worse model (Table
    /// 5's 2 cm for the CNN; the committed DoorPointNet does not reach it yet, README).
    fn committed_model_reproduces_its_record<N: LearnedNet>(guard_m: f64) {
        reproduces_its_record(&LearnedModel::<N>::committed().unwrap(), guard_m);
    }

    /// `model` gives its recorded validation error, at most `guard_m`.
    fn reproduces_its_record<N: LearnedNet>(model: &LearnedModel<N>, guard_m: f64) {
        let r = &model.record;
        assert_eq!(r.excluded_family, None);
        let set = committed_training_set(r);
        let examples = &set.examples;
        assert_eq!(examples.len(), r.examples);
        let split = Split::new(examples.len(), r.train.seed);
        let (loss, error) = evaluate(&model.net, examples, &split.validation, 512).unwrap();
        assert!(
            (error - r.validation_error_m).abs() < 1e-5,
            "{error} vs {}",
            r.validation_error_m
        );
        assert!((loss - r.validation_loss).abs() < 1e-3 * r.validation_loss);
        assert!(error <= guard_m, "{error}");
    }

    /// The guard: Table 5's 2 cm for the supervised 1D-CNN.
    #[test]
    fn the_committed_cnn_reproduces_its_recorded_validation_error() {
        committed_model_reproduces_its_record::<DoorCnn>(0.02);
    }

    /// The loop's CNN, on its own (harder) live views: below the paper's 5 cm for the
    /// unsupervised variant, a floor against committing a worse one.
    #[test]
    fn the_committed_live_cnn_reproduces_its_recorded_validation_error() {
        let model = LearnedModel::<DoorCnn>::from_bytes(doorsim_learned::LIVE_CNN).unwrap();
        assert_eq!(
            model.record.suite.as_deref(),
            Some("assets/laserdoors_live.toml")
        );
        reproduces_its_record(&model, 0.05);
    }

    /// The guard: below seed 000's heuristic Table 5 row, 4 cm.
    #[test]
    fn the_committed_pointnet_reproduces_its_recorded_validation_error() {
        committed_model_reproduces_its_record::<DoorPointNet>(0.04);
    }

    #[test]
    fn a_few_epochs_of_pointnet_beat_the_prior_alone() {
        let (error, prior, _) = trained_against_prior(1500, 2, 4, |u, e, s| {
            train_pointnet(u, e, "test".into(), s, |_| ())
        });
        assert!(
            error < 0.8 * prior,
            "test split {error:.4} m, prior alone {prior:.4} m"
        );
    }

    /// After its first epoch the pair is already apart (eq. 1); the next epochs make
    /// each door's keypoints steadier (here 13.9 cm → 8.8 cm over five epochs).
    #[test]
    fn a_few_unsupervised_epochs_make_the_keypoints_steadier_on_each_door() {
        let suite = EvalSuite::builtin().unwrap();
        let set = training_examples(&suite, 2400, 4, None, || ()).unwrap();
        let (model, epochs, t4) =
            train_unsupervised_cnn(&set, "t".into(), &settings(2400, 4, 5), |_| ()).unwrap();
        let (first, last) = (epochs[0], epochs[epochs.len() - 1]);
        assert!(
            last.validation_spread_m < 0.75 * first.validation_spread_m,
            "spread {:.4} m after the last epoch, {:.4} m after the first",
            last.validation_spread_m,
            first.validation_spread_m
        );
        assert!(last.train_loss < 0.5 * first.train_loss);
        assert!(t4.rows[..2].iter().all(|(_, _, spread)| spread.doors == 24));
        assert_eq!(model.record.model, "unsupervised");
    }

    #[test]
    fn the_committed_unsupervised_model_reproduces_its_recorded_spread() {
        let model = LearnedModel::<UnsupervisedCnn>::committed().unwrap();
        let r = &model.record;
        let set = committed_training_set(r);
        let split = Split::new(set.examples.len(), r.train.seed);
        let v =
            keypoint_spread(&model.net.0, &set.examples, &set.groups, &split.validation).unwrap();
        assert!((v.mean_abs_m() - r.validation_error_m).abs() < 1e-5);
        // Table 4's overall 0.05 m.
        let t4 = table4(&model.net.0, &set, &split.test).unwrap();
        assert!(t4.overall_m <= 0.05, "{}", t4.overall_m);
    }
}
