//! `train handle`: seed 002 §4.1's handle cascade from rendered crops and the handles'
//! saturation template, scored on held-out frames. `train laser`: seed 000 §5.3's 1D-CNN
//! on LaserDoors-like samples drawn with another seed than the evaluation's.

use super::args::{TrainHandleArgs, TrainLaserArgs};
use super::{CliError, log_line, progress_bar, thread_pool, validate_jobs, write_json};
use doorsim_eval::handle_data::{self, TrainParams};
use doorsim_scenario::presets::Presets;
use doorsim_scenario::suite::{builtin_suites, load_inputs};
use doorsim_scenario::{InputError, Scenario};

pub(crate) fn train_handle(args: TrainHandleArgs, presets: &Presets) -> Result<(), CliError> {
    let jobs = validate_jobs(args.jobs)?;
    validate(&args)?;
    let scenario = builtin_scenario(&args.scenario, presets)?;
    let render = |count: usize, seed: u64, what: &str| {
        let bar = progress_bar(count, what);
        let frames = handle_data::render_frames(&scenario, count, seed, || bar.inc(1))
            .map_err(|e| CliError::Other(anyhow::anyhow!(e)));
        bar.finish_and_clear();
        frames
    };
    let frames = render(args.frames, args.seed, "rendering handles")?;
    let held_out = render(
        args.test_frames,
        args.seed ^ 0x005e_ed0f_4e1d,
        "rendering held-out",
    )?;
    let params = TrainParams {
        max_stages: args.stages,
        seed: args.seed,
        ..TrainParams::default()
    };
    let (models, report) = thread_pool(jobs)?
        .install(|| {
            handle_data::train_and_score(&scenario.name, &frames, &held_out, &params, |s| {
                eprintln!(
                    "stage {}: {} stumps, hit rate {:.4}, false alarms {:.4} of {} negatives ({} windows tried)",
                    s.stage, s.stumps, s.hit_rate, s.false_alarm, s.negatives, s.tried
                )
            })
        })
        .map_err(|e| CliError::Other(anyhow::anyhow!(e)))?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    }
    let cascade = &models.cascade;
    write_json(&args.out, cascade)?;
    let saturation_path = args.out.with_file_name("handle_saturation.json");
    write_json(&saturation_path, &models.saturation)?;
    let report_path = args.out.with_file_name("handle_report.json");
    write_json(&report_path, &report)?;
    let h = report.held_out;
    println!(
        "trained {} stages ({} stumps) on {} positives and {} negative images; held out: {} of {} handles found, {:.2} false detections per search region, {:.2} per whole frame, centres off by {:.1} px",
        cascade.stages.len(),
        report.stumps,
        report.positives,
        report.negative_images,
        h.found,
        h.frames,
        h.false_per_region,
        h.false_per_frame,
        h.centre_error_px
    );
    let c = report.held_out_colour;
    println!(
        "with the saturation check (intersection ≥ {:.3}): {} of {} found, {:.2} false detections per search region, {:.2} per whole frame",
        report.saturation_min_intersection,
        c.found,
        c.frames,
        c.false_per_region,
        c.false_per_frame
    );
    let k = report.keyslot_colour;
    println!(
        "keyslot on the held-out frames: {} of {} placed, along the face within {:.1} mm (median), {:.1} mm (90 %)",
        k.found,
        k.frames,
        1e3 * k.median_along_error_m,
        1e3 * k.p90_along_error_m
    );
    println!(
        "keyslot depth from the stereo pair ({} cm baseline): {} of {} matched, within {:.1} mm (median), {:.1} mm (90 %)",
        100.0 * handle_data::STEREO_BASELINE_M,
        k.stereo_found,
        k.found,
        1e3 * k.median_depth_error_m,
        1e3 * k.p90_depth_error_m
    );
    println!(
        "wrote {}, {} and {}",
        args.out.display(),
        saturation_path.display(),
        report_path.display()
    );
    Ok(())
}

fn validate(args: &TrainHandleArgs) -> Result<(), InputError> {
    for (flag, value, min, max) in [
        ("--frames", args.frames, 10, 100_000),
        ("--test-frames", args.test_frames, 1, 100_000),
        ("--stages", args.stages, 1, 40),
    ] {
        if !(min..=max).contains(&value) {
            return Err(InputError::new(
                flag,
                format!("must be {min} to {max}, got {value}"),
            ));
        }
    }
    Ok(())
}

/// The built-in scenario called `name`.
fn builtin_scenario(name: &str, presets: &Presets) -> Result<Scenario, InputError> {
    let mut known = Vec::new();
    for (suite, _) in builtin_suites() {
        for s in load_inputs(&[suite.to_owned()], presets)? {
            if s.name == name {
                return Ok(s);
            }
            known.push(s.name);
        }
    }
    known.sort();
    known.dedup();
    Err(InputError::new(
        "--scenario",
        format!(
            "no built-in scenario '{name}' (known: {})",
            known.join(", ")
        ),
    ))
}

/// `train laser`: seed 000 §5.3's 1D-CNN or §5.2's DoorPointNet on freshly drawn
/// LaserDoors-like samples.
pub(crate) fn train_laser(args: TrainLaserArgs) -> Result<(), CliError> {
    use doorsim_eval::laser_eval as le;
    let jobs = validate_jobs(args.jobs)?;
    let mut settings = validate_laser(&args)?;
    let out = args.out.clone().unwrap_or_else(|| {
        std::path::PathBuf::from(format!("assets/models/laser_{}.safetensors", args.model))
    });
    let pool = thread_pool(jobs)?;
    let suite = match &args.suite {
        Some(path) => le::EvalSuite::from_file(path)?,
        None => le::EvalSuite::builtin()?,
    };
    settings.suite_file = args.suite.clone();
    let (set, source) = laser_examples(&suite, &mut settings, &pool)?;
    eprintln!("training the {} on {source}", args.model);
    if args.model == "unsupervised" {
        return train_unsupervised(&set, source, &settings, &pool, &out);
    }
    let examples = set.examples;
    let bar = progress_bar(settings.train.epochs, "epochs");
    let on_epoch = |r: &doorsim_learned::EpochRecord| {
        log_line(
            &bar,
            format!(
                "epoch {:>3}: train {:.3e} m², validation {:.3e} m², keypoints {:.2} cm ({:.1} s)",
                r.epoch,
                r.train_loss,
                r.validation_loss,
                100.0 * r.validation_error_m,
                r.seconds
            ),
        );
        bar.inc(1);
    };
    let failed = |e: le::LearnedError| CliError::Other(anyhow::anyhow!(e));
    let init = args.init.as_deref();
    let (bytes, record, records) = if args.model == "pointnet" {
        let (m, r) = match init {
            Some(path) => {
                let start = super::eval::load_model::<doorsim_learned::DoorPointNet>(Some(path))?;
                pool.install(|| {
                    le::train_from(start.net, &suite, &examples, source, &settings, on_epoch)
                })
            }
            None => {
                pool.install(|| le::train_pointnet(&suite, &examples, source, &settings, on_epoch))
            }
        }
        .map_err(failed)?;
        (m.to_bytes(), m.record, r)
    } else {
        let (m, r) = match init {
            Some(path) => {
                let start = super::eval::load_model::<doorsim_learned::DoorCnn>(Some(path))?;
                pool.install(|| {
                    le::train_from(start.net, &suite, &examples, source, &settings, on_epoch)
                })
            }
            None => pool.install(|| le::train_cnn(&suite, &examples, source, &settings, on_epoch)),
        }
        .map_err(failed)?;
        (m.to_bytes(), m.record, r)
    };
    bar.finish_and_clear();
    let bytes = bytes.map_err(|e| anyhow::anyhow!(e))?;
    write_laser_model(&out, &args.model, &bytes, &records)?;
    println!(
        "trained {} epochs in {:.0} s: validation {:.2} cm, test split {:.2} cm (mean keypoint distance); wrote {}, .csv and .png beside it",
        records.len(),
        record.train_seconds,
        100.0 * record.validation_error_m,
        100.0 * record.test_error_m,
        out.display()
    );
    Ok(())
}

/// `train laser --model unsupervised`: §5.3.4 on pairs of views, Table 4 beside the model.
fn train_unsupervised(
    set: &doorsim_eval::laser_eval::TrainingSet,
    source: String,
    settings: &doorsim_eval::laser_eval::LaserTrainSettings,
    pool: &rayon::ThreadPool,
    out: &std::path::Path,
) -> Result<(), CliError> {
    use doorsim_eval::laser_eval as le;
    let bar = progress_bar(settings.train.epochs, "epochs");
    let (model, records, table4) = pool
        .install(|| {
            le::train_unsupervised_cnn(set, source, settings, |r| {
                log_line(&bar, format!(
                    "epoch {:>3}: train loss {:.3e}, validation keypoint spread {:.2} cm ({:.1} s)",
                    r.epoch,
                    r.train_loss,
                    100.0 * r.validation_spread_m,
                    r.seconds
                ));
                bar.inc(1);
            })
        })
        .map_err(|e| CliError::Other(anyhow::anyhow!(e)))?;
    bar.finish_and_clear();
    let bytes = model.to_bytes().map_err(|e| anyhow::anyhow!(e))?;
    let as_loss: Vec<doorsim_learned::EpochRecord> = records
        .iter()
        .map(|r| doorsim_learned::EpochRecord {
            epoch: r.epoch,
            train_loss: r.train_loss,
            validation_loss: r.validation_spread_m.powi(2),
            validation_error_m: r.validation_spread_m,
            seconds: r.seconds,
        })
        .collect();
    write_laser_model(out, "unsupervised", &bytes, &as_loss)?;
    let csv = out.with_extension("csv");
    std::fs::write(&csv, le::pair_training_csv(&records))
        .map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
    let table = le::table4_markdown(&table4);
    let md = out.with_extension("table4.md");
    std::fs::write(&md, &table).map_err(|e| anyhow::anyhow!("{}: {e}", md.display()))?;
    print!("{table}");
    println!(
        "trained {} epochs in {:.0} s; wrote {}, .csv, .png and .table4.md beside it",
        records.len(),
        model.record.train_seconds,
        out.display()
    );
    Ok(())
}

/// The labelled examples `settings` asks for, and where they came from in words.
fn laser_examples(
    suite: &doorsim_eval::laser_eval::EvalSuite,
    settings: &mut doorsim_eval::laser_eval::LaserTrainSettings,
    pool: &rayon::ThreadPool,
) -> Result<(doorsim_eval::laser_eval::TrainingSet, String), CliError> {
    use doorsim_eval::laser_eval as le;
    if let Some(path) = &settings.data_file {
        let (set, lines) = le::read_dataset(path, settings.exclude_class)
            .map_err(|e| InputError::new(e.place, e.message))?;
        let source = format!(
            "{} examples of the {lines} lines of {}{}",
            set.examples.len(),
            path.display(),
            settings
                .exclude_class
                .map_or(String::new(), |c: le::DoorClass| format!(
                    ", without {c:?} doors"
                ))
        );
        settings.samples = lines;
        return Ok((set, source));
    }
    let bar = progress_bar(settings.samples, "drawing samples");
    let examples = pool
        .install(|| {
            le::training_examples(
                suite,
                settings.samples,
                settings.data_seed,
                settings.exclude_class,
                || bar.inc(1),
            )
        })
        .map_err(|e| InputError::new(suite.origin.clone(), e.to_string()))?;
    bar.finish_and_clear();
    let fresh = if settings.fresh_draws {
        ", each later epoch on fresh samples from there on"
    } else {
        ""
    };
    let source = format!(
        "{} samples 0..{} of the LaserDoors-like suite {}, seed {}{}{fresh}",
        examples.examples.len(),
        settings.samples,
        suite.origin,
        settings.data_seed,
        settings
            .exclude_class
            .map_or(String::new(), |c: le::DoorClass| format!(
                ", without {c:?} doors"
            ))
    );
    Ok((examples, source))
}

fn write_laser_model(
    out: &std::path::Path,
    model: &str,
    bytes: &[u8],
    records: &[doorsim_learned::EpochRecord],
) -> Result<(), CliError> {
    use doorsim_eval::laser_eval as le;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    }
    std::fs::write(out, bytes).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    let csv = out.with_extension("csv");
    std::fs::write(&csv, le::training_csv(records))
        .map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
    let title = match model {
        "pointnet" => "seed 000 §5.2 DoorPointNet: MSE per epoch",
        "unsupervised" => "seed 000 §5.3.4 unsupervised 1D-CNN: loss, validation spread² (m²)",
        _ => "seed 000 §5.3 1D-CNN: MSE per epoch",
    };
    le::training_png(&out.with_extension("png"), title, records).map_err(|e| anyhow::anyhow!(e))?;
    Ok(())
}

fn validate_laser(
    args: &TrainLaserArgs,
) -> Result<doorsim_eval::laser_eval::LaserTrainSettings, InputError> {
    use doorsim_eval::laser_eval::{DoorClass, LaserTrainSettings};
    if !["cnn", "pointnet", "unsupervised"].contains(&args.model.as_str()) {
        return Err(InputError::new(
            "--model",
            format!(
                "unknown model '{}' (known: cnn, pointnet, unsupervised)",
                args.model
            ),
        ));
    }
    for (flag, value, min, max) in [
        ("--samples", args.samples, 10, 1_000_000),
        ("--epochs", args.epochs, 1, 10_000),
        ("--batch-size", args.batch_size, 1, 65_536),
    ] {
        if !(min..=max).contains(&value) {
            return Err(InputError::new(
                flag,
                format!("must be {min} to {max}, got {value}"),
            ));
        }
    }
    if !(args.learning_rate.is_finite() && args.learning_rate > 0.0 && args.learning_rate < 1.0) {
        return Err(InputError::new(
            "--learning-rate",
            format!("must be in (0, 1), got {}", args.learning_rate),
        ));
    }
    let exclude_class = match args.exclude_class.as_deref() {
        None => None,
        Some("public") => Some(DoorClass::Public),
        Some("private") => Some(DoorClass::Private),
        Some("flush") => Some(DoorClass::Flush),
        Some(other) => {
            return Err(InputError::new(
                "--exclude-class",
                format!("unknown door family '{other}' (known: public, private, flush)"),
            ));
        }
    };
    if args.init.is_some() && args.model == "unsupervised" {
        return Err(InputError::new(
            "--init",
            "continuing from a model is for cnn and pointnet",
        ));
    }
    if args.fresh_samples && args.model == "unsupervised" {
        return Err(InputError::new(
            "--fresh-samples",
            "the unsupervised model trains on pairs of views of the split; fresh draws are for cnn and pointnet",
        ));
    }
    Ok(LaserTrainSettings {
        samples: args.samples,
        data_seed: args.data_seed,
        exclude_class,
        fresh_draws: args.fresh_samples,
        data_file: args.data.clone(),
        suite_file: None,
        initial_model: args.init.clone(),
        train: doorsim_learned::TrainConfig {
            epochs: args.epochs,
            batch_size: args.batch_size,
            learning_rate: args.learning_rate,
            seed: args.seed,
            ..doorsim_learned::TrainConfig::default()
        },
    })
}
