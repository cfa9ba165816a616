//! `eval laser`, `eval depth`, `eval seed001`/`seed002`/`seed003`, `eval rgbd`, `dataset
//! laser` and `bench`.

use super::args::{
    BenchArgs, DatasetLaserArgs, EvalDepthArgs, EvalLaserArgs, EvalRgbdArgs, EvalSuiteArgs,
};
use super::{
    CliError, load_eval_suite, progress_bar, stop_flag, thread_pool, validate_jobs,
    validate_samples, write_json,
};
use doorsim_batch::batch::{Progress, RunConfig, apply_overrides, run_batch};
use doorsim_eval::laser_eval::{LaserEvalReport, LaserMethod};
use doorsim_eval::{seed001, seed002, seed003};
use doorsim_runner::TrialResult;
use doorsim_scenario::presets::Presets;
use doorsim_scenario::{InputError, MAX_TRIALS, check};
use std::io::IsTerminal;
use std::path::PathBuf;

pub(crate) fn eval_laser(args: EvalLaserArgs) -> Result<(), CliError> {
    let jobs = validate_jobs(args.jobs)?;
    let mut suite = load_eval_suite(args.suite.as_deref(), args.seed)?;
    if let Some(n) = args.samples {
        suite.settings.samples = validate_samples(n)?;
    }
    let methods = match args.detector.as_str() {
        "heuristic" => vec![LaserMethod::Heuristic],
        "cnn" => vec![LaserMethod::Cnn],
        "pointnet" => vec![LaserMethod::PointNet],
        "all" => vec![
            LaserMethod::Heuristic,
            LaserMethod::PointNet,
            LaserMethod::Cnn,
        ],
        other => {
            return Err(InputError::new(
                "--detector",
                format!("unknown detector '{other}' (known: heuristic, cnn, pointnet, all)"),
            )
            .into());
        }
    };
    if args.model.is_some() && !matches!(methods[..], [LaserMethod::Cnn | LaserMethod::PointNet]) {
        return Err(InputError::new(
            "--model",
            "needs a single learned --detector (cnn or pointnet)".to_owned(),
        )
        .into());
    }
    let pool = thread_pool(jobs)?;
    let mut reports = Vec::new();
    for method in methods {
        let out = if args.detector == "all" {
            args.out.join(laser_method_dir(method))
        } else {
            args.out.clone()
        };
        let report = eval_laser_method(&suite, method, args.model.as_deref(), &pool, &out)?;
        reports.push(report);
    }
    if reports.len() > 1 {
        let unsupervised = unsupervised_table4(&suite, &pool)?;
        let table = doorsim_eval::laser_eval::table5_markdown(&reports, Some(&unsupervised));
        std::fs::create_dir_all(&args.out)
            .and_then(|()| std::fs::write(args.out.join("table5.md"), &table))
            .map_err(|e| anyhow::anyhow!("{}: {e}", args.out.display()))?;
        print!("{table}");
    }
    Ok(())
}

/// Table 4 of the committed unsupervised model on the suite's own samples.
fn unsupervised_table4(
    suite: &doorsim_eval::laser_eval::EvalSuite,
    pool: &rayon::ThreadPool,
) -> Result<doorsim_eval::laser_eval::Table4, CliError> {
    use doorsim_eval::laser_eval as le;
    let model = load_model::<doorsim_learned::UnsupervisedCnn>(None)?;
    let bar = progress_bar(suite.settings.samples, "unsupervised");
    let s = &suite.settings;
    let set = pool
        .install(|| le::training_examples(suite, s.samples, s.seed, None, || bar.inc(1)))
        .map_err(|e| InputError::new(suite.origin.clone(), e.to_string()))?;
    bar.finish_and_clear();
    let all: Vec<usize> = (0..set.examples.len()).collect();
    le::table4(&model.net.0, &set, &all).map_err(|e| CliError::Other(anyhow::anyhow!(e)))
}

fn laser_method_dir(method: LaserMethod) -> &'static str {
    match method {
        LaserMethod::Heuristic => "heuristic",
        LaserMethod::PointNet => "pointnet",
        LaserMethod::Cnn => "cnn",
        LaserMethod::Unsupervised => "unsupervised",
    }
}

/// Evaluates one method on `suite`, writes its files to `out` and prints its summary.
fn eval_laser_method(
    suite: &doorsim_eval::laser_eval::EvalSuite,
    method: LaserMethod,
    model: Option<&std::path::Path>,
    pool: &rayon::ThreadPool,
    out: &std::path::Path,
) -> Result<LaserEvalReport, CliError> {
    use doorsim_eval::laser_eval::{evaluate_suite, evaluate_suite_with};
    let bar = progress_bar(suite.settings.samples, laser_method_dir(method));
    let sample_error = |e: doorsim_eval::laser_eval::SampleError| {
        CliError::from(InputError::new(suite.origin.clone(), e.to_string()))
    };
    let results = match method {
        LaserMethod::Cnn => {
            let detector = learned_detector::<doorsim_learned::DoorCnn>(model)?;
            pool.install(|| evaluate_suite_with(suite, || detector.clone(), || bar.inc(1)))
        }
        LaserMethod::PointNet => {
            let detector = learned_detector::<doorsim_learned::DoorPointNet>(model)?;
            pool.install(|| evaluate_suite_with(suite, || detector.clone(), || bar.inc(1)))
        }
        _ => pool.install(|| evaluate_suite(suite, &suite.detector, || bar.inc(1))),
    }
    .map_err(sample_error)?;
    bar.finish_and_clear();
    let report = doorsim_eval::laser_eval::report(&results, suite.settings.seed, method);
    doorsim_eval::laser_eval::write_all(out, &report, &results).map_err(|e| anyhow::anyhow!(e))?;
    print!("{}", doorsim_eval::laser_eval::summary_text(&report));
    println!(
        "full report (every group table, the confusion matrix) in {0}/report.md; also report.json, samples.csv, histogram_{{both,inside}}.csv and .png, histogram_{{both,inside}}_log.png in {0}",
        out.display()
    );
    Ok(report)
}

/// The `N` model in `path`, or the committed one.
/// The detector running `model` (default: the committed one of its family).
fn learned_detector<N: doorsim_learned::LearnedNet>(
    model: Option<&std::path::Path>,
) -> Result<doorsim_learned::LearnedDoorDetector<N>, CliError> {
    let net = load_model::<N>(model)?.net;
    doorsim_learned::LearnedDoorDetector::new(&net)
        .map_err(|e| CliError::Other(anyhow::anyhow!("the {} model: {e}", N::FAMILY)))
}

pub(crate) fn load_model<N: doorsim_learned::LearnedNet>(
    path: Option<&std::path::Path>,
) -> Result<doorsim_learned::LearnedModel<N>, CliError> {
    let Some(path) = path else {
        return doorsim_learned::LearnedModel::committed().map_err(|e| {
            CliError::Other(anyhow::anyhow!("the committed laser {}: {e}", N::FAMILY))
        });
    };
    let bytes = std::fs::read(path)
        .map_err(|e| InputError::new(path.display().to_string(), e.to_string()))?;
    doorsim_learned::LearnedModel::from_bytes(&bytes)
        .map_err(|e| InputError::new(path.display().to_string(), e.to_string()).into())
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

pub(crate) fn eval_rgbd(args: EvalRgbdArgs) -> Result<(), CliError> {
    let EvalRgbdArgs {
        out,
        frames,
        seed,
        box_half_width_m,
        backend,
        jobs,
    } = args;
    let jobs = validate_jobs(jobs)?;
    if !(box_half_width_m.is_finite() && (0.1..=3.0).contains(&box_half_width_m)) {
        return Err(InputError::new(
            "--box-half-width-m",
            format!("must be within 0.1–3 m, got {box_half_width_m}"),
        )
        .into());
    }
    let backend =
        doorsim_render::Backend::parse(&backend).map_err(|m| InputError::new("--backend", m))?;
    doorsim_scenario::check::count(frames as u64, super::MAX_SAMPLES as u64)
        .map_err(|m| InputError::new("--frames", m))?;
    use doorsim_eval::rgbd;
    use doorsim_eval::rgbd_hard;
    let total = frames * (rgbd::ANGLES_DEG.len() * 4 + rgbd_hard::HardCase::ALL.len());
    let bar = progress_bar(total, "eval rgbd");
    let defaults = rgbd::RgbdConfig::default();
    let config = rgbd::RgbdConfig {
        ndf: rgbd::NarrowDownFilter {
            x_m: [-box_half_width_m, box_half_width_m],
            ..defaults.ndf
        },
        ..defaults
    };
    let pool = thread_pool(jobs)?;
    let results = pool
        .install(|| rgbd::evaluate(frames, seed, &config, backend, || bar.inc(1)))
        .map_err(|e| CliError::Other(anyhow::anyhow!(e)))?;
    let hard = pool
        .install(|| rgbd_hard::evaluate_hard(frames, seed, &config, backend, || bar.inc(1)))
        .map_err(|e| CliError::Other(anyhow::anyhow!(e)))?;
    bar.finish_and_clear();
    let rows = rgbd::report(&results);
    let hard_rows = rgbd_hard::hard_report(&hard);
    let markdown = rgbd::markdown(&rows, seed) + &rgbd_hard::hard_markdown(&hard_rows);
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    write_json(
        &out.join("rgbd_report.json"),
        &serde_json::json!({
            "seed": seed,
            "frames": frames,
            "config": config,
            "rows": rows,
            "hard_cases": hard_rows,
        }),
    )?;
    let md_path = out.join("rgbd_report.md");
    std::fs::write(&md_path, &markdown)
        .map_err(|e| anyhow::anyhow!("{}: {e}", md_path.display()))?;
    let csv_path = out.join("frames.csv");
    std::fs::write(&csv_path, rgbd::frames_csv(&results))
        .map_err(|e| anyhow::anyhow!("{}: {e}", csv_path.display()))?;
    print!("{markdown}");
    println!(
        "wrote rgbd_report.md, rgbd_report.json and frames.csv to {}",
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

/// `eval seed001`: the suite run (or a run read back), its report written and printed.
pub(crate) fn eval_seed001(args: EvalSuiteArgs, presets: &Presets) -> Result<(), CliError> {
    let (out_dir, results, complete) = suite_results(seed001::SUITE, args, presets)?;
    let report = seed001::evaluate(&results);
    let [md, json] = seed001::write_report(&out_dir, &report)?;
    print!("{}", seed001::table(&report));
    println!("wrote {} and {}", md.display(), json.display());
    finished(complete)
}

/// `eval seed002`: the suite run (or a run read back), its report written and printed.
pub(crate) fn eval_seed002(args: EvalSuiteArgs, presets: &Presets) -> Result<(), CliError> {
    let (out_dir, results, complete) = suite_results(seed002::SUITE, args, presets)?;
    let report = seed002::evaluate(&results);
    let [md, json] = seed002::write_report(&out_dir, &report)?;
    print!("{}", seed002::table(&report));
    println!("wrote {} and {}", md.display(), json.display());
    finished(complete)
}

/// `eval seed003`: the suite run (or a run read back), its report written and printed.
pub(crate) fn eval_seed003(args: EvalSuiteArgs, presets: &Presets) -> Result<(), CliError> {
    let (out_dir, results, complete) = suite_results(seed003::SUITE, args, presets)?;
    let report = seed003::evaluate(&results);
    let [md, json] = seed003::write_report(&out_dir, &report)?;
    print!("{}", seed003::table(&report));
    println!("wrote {} and {}", md.display(), json.display());
    finished(complete)
}

/// Success, or the interrupted run's exit.
fn finished(complete: bool) -> Result<(), CliError> {
    if complete {
        Ok(())
    } else {
        Err(CliError::Interrupted)
    }
}

/// The trial results of built-in `suite`: read from `--from`, or run into `--out`; the
/// output folder, the results and whether the run completed.
fn suite_results(
    suite: &str,
    args: EvalSuiteArgs,
    presets: &Presets,
) -> Result<(PathBuf, Vec<TrialResult>, bool), CliError> {
    let EvalSuiteArgs {
        from,
        out,
        trials,
        scenario,
        jobs,
        force,
    } = args;
    let Some(dir) = from else {
        return run_eval_suite(suite, out, trials, scenario, jobs, force, presets);
    };
    let running_only = [
        ("--trials", trials.is_some()),
        ("--jobs", jobs.is_some()),
        ("--force", force),
    ];
    if let Some((flag, _)) = running_only.iter().find(|(_, given)| *given) {
        return Err(InputError::new(
            *flag,
            "applies to running the suite, not to reading a run with --from",
        )
        .into());
    }
    let results = only_scenarios(seed001::read_run(&dir)?, scenario.as_deref(), &dir)?;
    Ok((out.unwrap_or(dir), results, true))
}

/// The results of the scenarios `names` (all without it); a name no result has is bad input.
fn only_scenarios(
    results: Vec<TrialResult>,
    names: Option<&[String]>,
    dir: &std::path::Path,
) -> Result<Vec<TrialResult>, InputError> {
    let Some(names) = names else {
        return Ok(results);
    };
    if let Some(unknown) = names
        .iter()
        .find(|n| !results.iter().any(|r| &r.scenario == *n))
    {
        let mut known: Vec<&str> = Vec::new();
        for r in &results {
            if !known.contains(&r.scenario.as_str()) {
                known.push(&r.scenario);
            }
        }
        return Err(InputError::new(
            "--scenario",
            format!(
                "no scenario '{unknown}' in {}/results.jsonl (it has: {})",
                dir.display(),
                known.join(", ")
            ),
        ));
    }
    Ok(results
        .into_iter()
        .filter(|r| names.contains(&r.scenario))
        .collect())
}

/// Runs built-in `suite` as `doorsim run <suite>` would; returns the output folder, the
/// results it wrote, and whether the run completed.
fn run_eval_suite(
    suite: &str,
    out: Option<PathBuf>,
    trials: Option<u64>,
    scenario: Option<Vec<String>>,
    jobs: Option<usize>,
    force: bool,
    presets: &Presets,
) -> Result<(PathBuf, Vec<TrialResult>, bool), CliError> {
    if let Some(t) = trials {
        check::count(t, MAX_TRIALS).map_err(|m| InputError::new("--trials", m))?;
    }
    let out_dir = out.unwrap_or_else(|| PathBuf::from(format!("doorsim-eval-{suite}")));
    let config = RunConfig {
        trials,
        scenarios: scenario,
        progress: if std::io::stderr().is_terminal() {
            Progress::Bar
        } else {
            Progress::Lines
        },
        stop: stop_flag(),
        ..RunConfig::new(validate_jobs(jobs)?, out_dir)
    };
    let mut scenarios = doorsim_scenario::suite::load_inputs(&[suite.to_string()], presets)?;
    super::run::print_warnings(&scenarios);
    apply_overrides(&mut scenarios, &config)?;
    let dir = config.out_dir.display();
    if config.out_dir.join("plan.json").is_file() && !force {
        return Err(InputError::new(
            "--out",
            format!(
                "{dir} already holds a run: report it with `doorsim eval {suite} --from {dir}`, or overwrite it with --force"
            ),
        )
        .into());
    }
    super::run::check_camera_renders(&scenarios)?;
    let outcome = run_batch(&scenarios, &config)?;
    let results = seed001::read_run(&config.out_dir)?;
    Ok((config.out_dir, results, outcome.summary.complete))
}
