//! `run`, `compare`, `merge`, `validate`, `list` and `replay`.

use super::args::{CompareArgs, MergeArgs, ReplayArgs, RunArgs, ValidateArgs};
use super::{CliError, parse_pipeline, read_summary, stop_flag, validate_jobs};
use doorsim_batch::batch::{RunConfig, apply_overrides, report, run_batch};
use doorsim_scenario::presets::Presets;
use doorsim_scenario::suite::{builtin_suites, load_inputs};
use doorsim_scenario::{InputError, MAX_TRIALS, Pipeline, check};
use std::io::IsTerminal;
use std::path::PathBuf;

/// The output folder of `doorsim run`: `--resume`'s (holding a run), `--out`, or the default.
/// Also says whether it already holds a run that neither `--resume` nor `--force` allows
/// touching: refused once every flag is checked, so a requeued job or a typo never
/// destroys results.
fn out_dir(
    resume: Option<&PathBuf>,
    out: Option<PathBuf>,
    force: bool,
) -> Result<(PathBuf, bool), InputError> {
    let dir = match (resume, out) {
        (Some(r), Some(o)) if r != &o => {
            return Err(InputError::new(
                "--resume",
                format!(
                    "resumes {} but --out names {}; give one of them",
                    r.display(),
                    o.display()
                ),
            ));
        }
        (Some(r), _) => r.clone(),
        (None, Some(o)) => o,
        (None, None) => PathBuf::from("doorsim-out"),
    };
    let holds_run = dir.join("plan.json").is_file();
    if resume.is_some() && !holds_run {
        return Err(InputError::new(
            "--resume",
            format!("{} holds no doorsim run (no plan.json)", dir.display()),
        ));
    }
    Ok((dir, holds_run && resume.is_none() && !force))
}

/// `doorsim run`'s flags, validated; returns the inputs, the run configuration and whether
/// `--out` already holds a run that may not be touched.
fn run_config(args: RunArgs) -> Result<(Vec<String>, RunConfig, bool), InputError> {
    let RunArgs {
        inputs,
        trials,
        seed,
        jobs,
        out,
        pipeline,
        shard,
        resume,
        record,
        record_trials,
        record_every,
        record_decimate,
        junit,
        log_observations,
        force,
    } = args;
    if let Some(t) = trials {
        check::count(t, MAX_TRIALS).map_err(|m| InputError::new("--trials", m))?;
    }
    let jobs = validate_jobs(jobs)?;
    let (out_dir, occupied) = out_dir(resume.as_ref(), out, force)?;
    if record_decimate == 0 {
        return Err(InputError::new("--record-decimate", "must be at least 1"));
    }
    if record_every == Some(0) {
        return Err(InputError::new("--record-every", "must be at least 1"));
    }
    let record = match (record, record_trials, record_every) {
        (None, None, None) => None,
        (dir, trials, every) => Some(doorsim_record::RecordConfig {
            dir: dir.unwrap_or_else(|| out_dir.join("recordings")),
            trials,
            every: every.unwrap_or(1),
            decimate: record_decimate,
        }),
    };
    let config = RunConfig {
        jobs,
        out_dir,
        trials,
        seed,
        pipeline: pipeline
            .as_deref()
            .map(|p| parse_pipeline("--pipeline", p))
            .transpose()?,
        progress: std::io::stderr().is_terminal(),
        shard: shard
            .as_deref()
            .map(|s| {
                doorsim_batch::batch::Shard::parse(s).map_err(|m| InputError::new("--shard", m))
            })
            .transpose()?,
        resume: resume.is_some(),
        record,
        log_observations,
        junit,
        stop: stop_flag(),
    };
    Ok((inputs, config, occupied))
}

pub(crate) fn run(args: RunArgs, presets: &Presets) -> Result<(), CliError> {
    let (inputs, config, occupied) = run_config(args)?;
    let mut scenarios = load_inputs(&inputs, presets)?;
    print_warnings(&scenarios);
    apply_overrides(&mut scenarios, &config)?;
    if occupied {
        let dir = config.out_dir.display();
        return Err(InputError::new(
            "--out",
            format!(
                "{dir} already holds a run: continue it with `--resume {dir}`, or overwrite it with `--force`"
            ),
        )
        .into());
    }
    if let Some(p) = scenarios
        .iter()
        .flat_map(|s| s.pipelines.iter())
        .find(|p| p.needs().camera.is_some())
    {
        // A pipeline that reads the camera cannot run without it: say so before any trial.
        doorsim_render::Renderer::new(doorsim_render::Backend::Auto)
            .map_err(|e| anyhow::anyhow!("the {} pipeline renders its camera: {e}", p.name()))?;
    }
    let outcome = run_batch(&scenarios, &config)?;
    print!("{}", report(&outcome, &config.out_dir));
    if outcome.summary.complete {
        Ok(())
    } else {
        Err(CliError::Interrupted)
    }
}

pub(crate) fn compare(args: CompareArgs) -> Result<(), CliError> {
    let CompareArgs {
        baseline,
        current,
        alpha,
    } = args;
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(InputError::new("--alpha", format!("must lie in (0, 1), got {alpha}")).into());
    }
    let base = read_summary(&baseline)?;
    let cur = read_summary(&current)?;
    let rows = doorsim_batch::compare::compare(&base, &cur, alpha);
    print!("{}", doorsim_batch::compare::table(&rows, alpha));
    if doorsim_batch::compare::is_regression(&rows) {
        let n = rows
            .iter()
            .filter(|r| {
                matches!(
                    r.verdict,
                    doorsim_batch::compare::Verdict::Worse
                        | doorsim_batch::compare::Verdict::Missing
                )
            })
            .count();
        Err(CliError::Regression(format!(
            "{n} scenario × pipeline rows are significantly worse than or missing from {}",
            baseline.display()
        )))
    } else {
        Ok(())
    }
}

pub(crate) fn merge(args: MergeArgs) -> Result<(), CliError> {
    let MergeArgs { dirs, out } = args;
    let (summary, timing) = doorsim_batch::merge::merge(&dirs, &out)?;
    print!(
        "{}",
        doorsim_batch::report::table(&summary.scenarios, Some(&timing))
    );
    println!(
        "merged {} shards: {} trials → {}/results.jsonl, {}/summary.json",
        dirs.len(),
        summary.total_trials,
        out.display(),
        out.display()
    );
    Ok(())
}

pub(crate) fn validate(args: ValidateArgs, presets: &Presets) -> Result<(), CliError> {
    let ValidateArgs { files } = args;
    let scenarios = load_inputs(&files, presets)?;
    print_warnings(&scenarios);
    for s in &scenarios {
        println!(
            "ok  {}  ({}; {} trials × {} pipelines)",
            s.name,
            s.origin,
            s.trials,
            s.pipelines.len()
        );
    }
    Ok(())
}

fn print_warnings(scenarios: &[doorsim_scenario::Scenario]) {
    for w in scenarios.iter().flat_map(|s| &s.warnings) {
        eprintln!("warning: {w}");
    }
}

pub(crate) fn list(presets: &Presets) -> Result<(), CliError> {
    println!("built-in suites:");
    for (name, n) in builtin_suites() {
        println!("  {name:<16} {n} scenarios");
    }
    println!("pipelines:");
    for p in Pipeline::ALL {
        println!("  {}", p.name());
    }
    println!("robots:");
    for (name, r) in &presets.robots {
        println!("  {name:<16} {}", r.description);
    }
    println!("lidars:");
    for (name, l) in &presets.lidars {
        println!("  {name:<16} {}", l.description);
    }
    println!("doors:");
    for (name, d) in &presets.doors {
        println!("  {name:<16} {}", d.description);
    }
    println!("materials (scene.materials):");
    for (name, m) in &presets.materials {
        println!("  {name:<16} {}", m.description);
    }
    println!("lighting (scene.lighting):");
    for (name, l) in &presets.lighting {
        println!("  {name:<16} {}", l.description);
    }
    println!("camera heads (camera.head):");
    println!(
        "  {:<16} pan-tilt unit on the base, camera 1.2 m up",
        "playbot"
    );
    println!(
        "  {:<16} the same unit on the arm's waist (seed 002)",
        "playbot_waist"
    );
    Ok(())
}

pub(crate) fn replay(args: ReplayArgs) -> Result<(), CliError> {
    let ReplayArgs { log, pipeline, out } = args;
    let mut source = doorsim_stack::log::open_log(&log)
        .map_err(|e| InputError::new(log.display().to_string(), e.to_string()))?;
    let mut config = source.header().stack.clone();
    if let Some(name) = pipeline.as_deref() {
        config.pipeline = parse_pipeline("--pipeline", name)?;
    }
    let mut stack = config.pipeline.build(&config);
    let mut writer = out
        .as_ref()
        .map(|path| {
            std::fs::File::create(path)
                .map(std::io::BufWriter::new)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
        })
        .transpose()?;
    let mut write_error = None;
    let summary = doorsim_stack::replay::replay(source.as_mut(), stack.as_mut(), |tick| {
        if let Some(w) = writer.as_mut()
            && write_error.is_none()
        {
            use std::io::Write as _;
            let line = serde_json::to_string(tick).map_err(std::io::Error::other);
            if let Err(e) = line.and_then(|l| writeln!(w, "{l}")) {
                write_error = Some(e);
            }
        }
    })
    .map_err(|e| InputError::new(log.display().to_string(), e.to_string()))?;
    if let Some(e) = write_error {
        return Err(anyhow::anyhow!("writing the replayed ticks: {e}").into());
    }
    let header = source.header();
    println!(
        "replayed {} ticks of {} trial {} through the {} stack: {} differ from the log{}",
        summary.ticks,
        header.scenario,
        header.trial,
        config.pipeline.name(),
        summary.mismatches,
        summary
            .first_mismatch_s
            .map_or(String::new(), |t| format!(" (first at t = {t:.2} s)"))
    );
    Ok(())
}
