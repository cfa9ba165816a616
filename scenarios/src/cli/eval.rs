//! `eval laser`, `eval depth`, `dataset laser` and `bench`.

use super::args::{BenchArgs, DatasetLaserArgs, EvalDepthArgs, EvalLaserArgs};
use super::{
    CliError, load_eval_suite, progress_bar, thread_pool, validate_jobs, validate_samples,
    write_json,
};
use doorsim_scenario::InputError;
use doorsim_scenario::presets::Presets;

pub(crate) fn eval_laser(args: EvalLaserArgs) -> Result<(), CliError> {
    let EvalLaserArgs {
        suite,
        out,
        samples,
        seed,
        jobs,
    } = args;
    let jobs = validate_jobs(jobs)?;
    let mut suite = load_eval_suite(suite.as_deref(), seed)?;
    if let Some(n) = samples {
        suite.settings.samples = validate_samples(n)?;
    }
    let params = suite.detector.clone();
    let bar = progress_bar(suite.settings.samples, "eval laser");
    let results = thread_pool(jobs)?
        .install(|| doorsim_eval::laser_eval::evaluate_suite(&suite, &params, || bar.inc(1)))
        .map_err(|e| InputError::new(suite.origin.clone(), e.to_string()))?;
    bar.finish_and_clear();
    let report = doorsim_eval::laser_eval::report(&results, suite.settings.seed);
    doorsim_eval::laser_eval::write_all(&out, &report, &results).map_err(|e| anyhow::anyhow!(e))?;
    print!("{}", doorsim_eval::laser_eval::summary_text(&report));
    println!(
        "full report (every group table, the confusion matrix) in {0}/report.md; also report.json, samples.csv, histogram_{{both,inside}}.csv and .png, histogram_{{both,inside}}_log.png in {0}",
        out.display()
    );
    Ok(())
}

pub(crate) fn eval_depth(args: EvalDepthArgs) -> Result<(), CliError> {
    let EvalDepthArgs {
        suite,
        out,
        samples,
        seed,
        camera_height_m,
        camera,
        backend,
        jobs,
    } = args;
    let intrinsics =
        doorsim_camera::intrinsics_preset(&camera).map_err(|m| InputError::new("--camera", m))?;
    let jobs = validate_jobs(jobs)?;
    let backend =
        doorsim_render::Backend::parse(&backend).map_err(|m| InputError::new("--backend", m))?;
    if !(camera_height_m.is_finite() && (0.1..=2.0).contains(&camera_height_m)) {
        return Err(InputError::new(
            "--camera-height-m",
            format!("must lie within 0.1..=2.0 m (below the door heads), got {camera_height_m}"),
        )
        .into());
    }
    let mut suite = load_eval_suite(suite.as_deref(), seed)?;
    suite.settings.samples = validate_samples(samples)?;
    let setup = doorsim_eval::laser_eval::DepthScanSetup {
        intrinsics,
        camera_height_m,
        ..Default::default()
    };
    let params = suite.detector.clone();
    let bar = progress_bar(suite.settings.samples, "eval depth");
    let results = thread_pool(jobs)?
        .install(|| {
            doorsim_eval::laser_eval::evaluate_depth(&suite, &params, &setup, backend, || {
                bar.inc(1)
            })
        })
        .map_err(|e| match e {
            doorsim_eval::laser_eval::DepthEvalError::Sample(e) => {
                CliError::Input(InputError::new(suite.origin.clone(), e.to_string()))
            }
            other => CliError::Other(anyhow::anyhow!(other)),
        })?;
    bar.finish_and_clear();
    let rows = doorsim_eval::laser_eval::depth_report(&results);
    let markdown = doorsim_eval::laser_eval::depth_markdown(&rows, &setup);
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    write_json(
        &out.join("depth_report.json"),
        &serde_json::json!({ "setup": setup, "seed": suite.settings.seed, "rows": rows }),
    )?;
    std::fs::write(out.join("depth_report.md"), &markdown)
        .map_err(|e| anyhow::anyhow!("{}: {e}", out.join("depth_report.md").display()))?;
    print!("{markdown}");
    println!(
        "wrote depth_report.json, depth_report.md to {}",
        out.display()
    );
    Ok(())
}

pub(crate) fn dataset_laser(args: DatasetLaserArgs) -> Result<(), CliError> {
    let DatasetLaserArgs {
        suite,
        out,
        samples,
        seed,
        jobs,
    } = args;
    let jobs = validate_jobs(jobs)?;
    let samples = validate_samples(samples)?;
    let suite = load_eval_suite(suite.as_deref(), seed)?;
    let file = std::fs::File::create(&out)
        .map_err(|e| InputError::new(out.display().to_string(), e.to_string()))?;
    let mut writer = std::io::BufWriter::with_capacity(1 << 20, file);
    let bar = progress_bar(samples, "dataset laser");
    let started = std::time::Instant::now();
    thread_pool(jobs)?
        .install(|| {
            doorsim_eval::laser_eval::write_dataset(&suite, samples, &mut writer, |n| {
                bar.set_position(n as u64)
            })
        })
        .map_err(|e| match e {
            doorsim_eval::laser_eval::DatasetError::Sample(e) => {
                CliError::Input(InputError::new(suite.origin.clone(), e.to_string()))
            }
            other => CliError::Other(anyhow::anyhow!("{}: {other}", out.display())),
        })?;
    bar.finish_and_clear();
    println!(
        "wrote {samples} labelled laser samples to {} in {:.1} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

pub(crate) fn bench(args: BenchArgs, presets: &Presets) -> Result<(), CliError> {
    let BenchArgs { out, iterations } = args;
    if iterations == 0 {
        return Err(InputError::new("--iterations", "must be at least 1").into());
    }
    let scenario = doorsim_eval::bench::default_scenario(presets)?;
    let report = doorsim_eval::bench::run(&scenario, iterations)?;
    print!("{}", doorsim_eval::bench::describe(&report));
    if let Some(path) = out {
        write_json(&path, &report)?;
    }
    Ok(())
}
