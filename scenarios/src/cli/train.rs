//! `train handle`: seed 002 §4.1's handle cascade from rendered crops and the handles'
//! saturation template, scored on held-out frames. `train laser`: seed 000 §5.3's 1D-CNN
//! on LaserDoors-like samples drawn with another seed than the evaluation's.

use super::args::{TrainHandleArgs, TrainLaserArgs};
use super::{CliError, progress_bar, thread_pool, validate_jobs, write_json};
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

/// `train laser`: seed 000 §5.3's 1D-CNN on freshly drawn LaserDoors-like samples.
pub(crate) fn train_laser(args: TrainLaserArgs) -> Result<(), CliError> {
    use doorsim_eval::laser_eval::{self as le, DoorClass};
    let jobs = validate_jobs(args.jobs)?;
    let settings = validate_laser(&args)?;
    let suite = le::EvalSuite::builtin()?;
    let pool = thread_pool(jobs)?;
    let bar = progress_bar(settings.samples, "drawing samples");
    let examples = pool
        .install(|| {
            le::training_examples(
                &suite,
                settings.samples,
                settings.data_seed,
                settings.exclude_class,
                || bar.inc(1),
            )
        })
        .map_err(|e| InputError::new(suite.origin.clone(), e.to_string()))?;
    bar.finish_and_clear();
    let source = format!(
        "{} samples 0..{} of the built-in LaserDoors-like suite, seed {}{}",
        examples.len(),
        settings.samples,
        settings.data_seed,
        settings
            .exclude_class
            .map_or(String::new(), |c: DoorClass| format!(", without {c:?} doors"))
    );
    eprintln!("training the 1D-CNN on {source}");
    let epochs = settings.train.epochs;
    let bar = progress_bar(epochs, "epochs");
    let (model, records) = pool
        .install(|| {
            le::train_cnn(&examples, source, &settings, |r| {
                bar.println(format!(
                    "epoch {:>3}: train {:.3e} m², validation {:.3e} m², keypoints {:.2} cm ({:.1} s)",
                    r.epoch,
                    r.train_loss,
                    r.validation_loss,
                    100.0 * r.validation_error_m,
                    r.seconds
                ));
                bar.inc(1);
            })
        })
        .map_err(|e| CliError::Other(anyhow::anyhow!(e)))?;
    bar.finish_and_clear();
    write_laser_model(&args.out, &model, &records)?;
    let r = &model.record;
    println!(
        "trained {epochs} epochs in {:.0} s: validation {:.2} cm, test split {:.2} cm (mean keypoint distance); wrote {}, .csv and .png beside it",
        r.train_seconds,
        100.0 * r.validation_error_m,
        100.0 * r.test_error_m,
        args.out.display()
    );
    Ok(())
}

fn write_laser_model(
    out: &std::path::Path,
    model: &doorsim_learned::CnnModel,
    records: &[doorsim_learned::EpochRecord],
) -> Result<(), CliError> {
    use doorsim_eval::laser_eval as le;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    }
    let bytes = model.to_bytes().map_err(|e| anyhow::anyhow!(e))?;
    std::fs::write(out, bytes).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    let csv = out.with_extension("csv");
    std::fs::write(&csv, le::training_csv(records))
        .map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
    le::training_png(
        &out.with_extension("png"),
        "seed 000 §5.3 1D-CNN: MSE per epoch",
        records,
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    Ok(())
}

fn validate_laser(
    args: &TrainLaserArgs,
) -> Result<doorsim_eval::laser_eval::LaserTrainSettings, InputError> {
    use doorsim_eval::laser_eval::{DoorClass, LaserTrainSettings};
    if args.model != "cnn" {
        return Err(InputError::new(
            "--model",
            format!("unknown model '{}' (known: cnn)", args.model),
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
    Ok(LaserTrainSettings {
        samples: args.samples,
        data_seed: args.data_seed,
        exclude_class,
        train: doorsim_learned::TrainConfig {
            epochs: args.epochs,
            batch_size: args.batch_size,
            learning_rate: args.learning_rate,
            seed: args.seed,
            ..doorsim_learned::TrainConfig::default()
        },
    })
}
