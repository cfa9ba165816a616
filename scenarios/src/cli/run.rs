//! `run`, `compare`, `merge`, `validate`, `list` and `replay`.

use super::args::{
    CompareArgs, ImportMapArgs, MergeArgs, ReplayArgs, ReportArgs, RunArgs, ValidateArgs,
};
use super::{CliError, parse_pipeline, read_summary, stop_flag, validate_jobs};
use doorsim_batch::batch::{
    BatchOutcome, FailedTrial, Progress, RunConfig, apply_overrides,
    record_failures as record_failures_of, report, run_batch,
};
use doorsim_scenario::presets::Presets;
use doorsim_scenario::suite::{builtin_suite_contents, load_inputs};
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

/// `doorsim run` as its flags ask, validated.
struct RunRequest {
    inputs: Vec<String>,
    config: RunConfig,
    /// `--out` already holds a run that may not be touched.
    occupied: bool,
    /// Where `--record-failures` records the failed trials' reruns.
    record_failures: Option<doorsim_record::RecordConfig>,
}

/// `doorsim run`'s flags, validated.
fn run_config(args: RunArgs) -> Result<RunRequest, InputError> {
    let RunArgs {
        inputs,
        trials,
        seed,
        jobs,
        out,
        pipeline,
        scenario,
        trials_only,
        record_failures,
        shard,
        resume,
        record,
        record_trials,
        record_every,
        record_decimate,
        junit,
        baseline,
        log_observations,
        bag,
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
    let record_dir = record.clone().unwrap_or_else(|| out_dir.join("recordings"));
    let record_failures = record_failures.then(|| doorsim_record::RecordConfig {
        dir: record_dir.clone(),
        trials: None,
        every: 1,
        decimate: record_decimate,
    });
    let record = match (record, record_trials, record_every) {
        (None, None, None) => None,
        (_, trials, every) => Some(doorsim_record::RecordConfig {
            dir: record_dir,
            trials,
            every: every.unwrap_or(1),
            decimate: record_decimate,
        }),
    };
    let trials_only = trials_only.map(|mut t| {
        t.sort_unstable();
        t.dedup();
        t
    });
    let config = RunConfig {
        jobs,
        out_dir,
        trials,
        seed,
        pipelines: pipeline
            .map(|names| {
                names
                    .iter()
                    .map(|p| parse_pipeline("--pipeline", p))
                    .collect::<Result<Vec<_>, _>>()
            })
            .transpose()?,
        scenarios: scenario,
        trials_only,
        progress: if std::io::stderr().is_terminal() {
            Progress::Bar
        } else {
            Progress::Lines
        },
        shard: shard
            .as_deref()
            .map(|s| {
                doorsim_batch::batch::Shard::parse(s).map_err(|m| InputError::new("--shard", m))
            })
            .transpose()?,
        resume: resume.is_some(),
        record,
        log_observations,
        bag,
        junit,
        baseline: baseline.as_deref().map(read_summary).transpose()?,
        stop: stop_flag(),
    };
    Ok(RunRequest {
        inputs,
        config,
        occupied,
        record_failures,
    })
}

pub(crate) fn run(args: RunArgs, presets: &Presets) -> Result<(), CliError> {
    let RunRequest {
        inputs,
        config,
        occupied,
        record_failures,
    } = run_config(args)?;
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
    check_camera_renders(&scenarios)?;
    let outcome = run_batch(&scenarios, &config)?;
    print!("{}", report(&outcome, &config.out_dir));
    print!("{}", reproduce(&outcome, &inputs, &config));
    if let Some(record) = record_failures.filter(|_| outcome.summary.complete) {
        let dir = record.dir.clone();
        let files = record_failures_of(&scenarios, &config, record)?;
        println!(
            "{} failed {} rerun and recorded into {}",
            files.len(),
            plural(files.len(), "trial", "trials"),
            dir.display()
        );
    }
    if let Some(base) = &config.baseline
        && outcome.summary.complete
    {
        let rows = doorsim_batch::compare::compare(
            base,
            &outcome.summary,
            doorsim_batch::batch::JUNIT_ALPHA,
        );
        print!(
            "\n{}",
            doorsim_batch::compare::table(&rows, doorsim_batch::batch::JUNIT_ALPHA)
        );
        print!(
            "{}",
            doorsim_batch::compare::tolerance_line(base, doorsim_batch::batch::JUNIT_ALPHA)
        );
        if doorsim_batch::compare::is_regression(&rows) {
            return Err(CliError::Regression(
                "the run is significantly worse than --baseline or misses one of its rows".into(),
            ));
        }
    }
    if outcome.summary.complete {
        Ok(())
    } else {
        println!(
            "continue with: {}",
            resume_command(std::env::args().skip(1), &config.out_dir)
        );
        Err(CliError::Interrupted)
    }
}

/// The command line that continues an interrupted run: this one's arguments with `--out`,
/// `--force` and any `--resume` replaced by `--resume DIR`.
fn resume_command(args: impl Iterator<Item = String>, out_dir: &std::path::Path) -> String {
    let mut kept = vec!["doorsim".to_string()];
    let mut args = args.peekable();
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--out" | "--resume" => {
                args.next();
            }
            "--force" => {}
            a if a.starts_with("--out=") || a.starts_with("--resume=") => {}
            _ => kept.push(shell_word(&arg)),
        }
    }
    kept.push("--resume".into());
    kept.push(shell_word(&out_dir.display().to_string()));
    kept.join(" ")
}

/// `word` quoted for a POSIX shell when it holds anything but safe characters.
fn shell_word(word: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "-_./,:=@%+".contains(c);
    if !word.is_empty() && word.chars().all(safe) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// `n` with the singular or plural noun.
fn plural<'a>(n: usize, one: &'a str, many: &'a str) -> &'a str {
    if n == 1 { one } else { many }
}

/// The command line that reruns and records one failed trial alone, from `inputs` as given.
fn reproduce_command(f: &FailedTrial, inputs: &[String], config: &RunConfig) -> String {
    let source = match f.origin.strip_prefix("builtin:") {
        // builtin:SUITE/NAME.toml: the suite, narrowed to the scenario.
        Some(rest) => format!(
            "{} --scenario {}",
            rest.split('/').next().unwrap_or("smoke"),
            f.scenario
        ),
        None if inputs.len() == 1 && inputs[0] == f.origin => f.origin.clone(),
        None => format!("{} --scenario {}", f.origin, f.scenario),
    };
    let mut cmd = format!(
        "doorsim run {source} --pipeline {} --trial {}",
        f.pipeline.name(),
        f.trial
    );
    if let Some(t) = config.trials {
        cmd.push_str(&format!(" --trials {t}"));
    }
    if let Some(seed) = config.seed {
        cmd.push_str(&format!(" --seed {seed}"));
    }
    // A Python pipeline's name has colons: not in a folder name a shell user types.
    let pipeline_in_path = f.pipeline.name().replace(':', "_");
    cmd.push_str(&format!(
        " --record-trials {} --out repro-{}-{pipeline_in_path}-{}",
        f.trial, f.scenario, f.trial
    ));
    cmd
}

/// The failure table's commands: each listed failed trial and how to rerun and record it.
fn reproduce(outcome: &BatchOutcome, inputs: &[String], config: &RunConfig) -> String {
    if outcome.failed.is_empty() {
        return String::new();
    }
    let total = outcome.failed_count;
    let mut text = format!(
        "\nfailed trials ({} of {total} listed; all in {}/results.jsonl), each rerun and recorded by:\n",
        outcome.failed.len(),
        config.out_dir.display()
    );
    for f in &outcome.failed {
        text.push_str(&format!(
            "  {} {} trial {} ({}): {}\n",
            f.scenario,
            f.pipeline.name(),
            f.trial,
            f.reason,
            reproduce_command(f, inputs, config)
        ));
    }
    text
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
    print!("{}", doorsim_batch::compare::tolerance_line(&base, alpha));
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
            "{n} scenario × pipeline {} significantly worse than {} or missing from the current run",
            if n == 1 { "row is" } else { "rows are" },
            baseline.display()
        )))
    } else {
        Ok(())
    }
}

pub(crate) fn report_html(args: ReportArgs) -> Result<(), CliError> {
    let ReportArgs { dir } = args;
    if !dir.join("summary.json").is_file() {
        return Err(InputError::new(
            dir.display().to_string(),
            "holds no doorsim run (no summary.json)",
        )
        .into());
    }
    let summary = read_summary(&dir)?;
    let page = doorsim_batch::html_report::write_report(&dir, &summary)?;
    println!(
        "wrote {} (plots in {})",
        page.display(),
        dir.join("report").display()
    );
    Ok(())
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

pub(crate) fn print_warnings(scenarios: &[doorsim_scenario::Scenario]) {
    for w in scenarios.iter().flat_map(|s| &s.warnings) {
        eprintln!("warning: {w}");
    }
}

pub(crate) fn list(presets: &Presets) -> Result<(), CliError> {
    println!("built-in suites:");
    for (name, scenarios, trials) in builtin_suite_contents() {
        let each = trials.map_or_else(
            || "each file's own trial count".to_string(),
            |t| format!("{t} trials each"),
        );
        println!("  {name:<16} {} scenarios, {each}:", scenarios.len());
        for s in scenarios {
            println!("    {s}");
        }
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
    println!("sonar rings (sonar.preset):");
    for (name, s) in &presets.sonars {
        println!("  {name:<16} {}", s.description);
    }
    println!("arms (robot.arm):");
    for (name, a) in &presets.arms {
        println!("  {name:<16} {}", a.description);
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
    println!("cameras (camera.preset, snapshot --camera):");
    for (name, _, description) in doorsim_camera::CAMERA_PRESETS {
        println!("  {name:<18} {description}");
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
    println!(
        "  {:<16} fixed Kinect mount 0.45 m up, level (seed 003's TurtleBot 2)",
        "turtlebot_kinect"
    );
    Ok(())
}

pub(crate) fn replay(args: ReplayArgs, presets: &Presets) -> Result<(), CliError> {
    let mut source = open_replay_source(&args, presets)?;
    let ReplayArgs {
        log, pipeline, out, ..
    } = args;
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
        summary.first_mismatch_s.map_or(String::new(), |t| {
            let [dv, dw] = summary.max_base_difference;
            format!(
                " (first at t = {t:.2} s; largest base difference {dv:.1e} m/s, {dw:.1e} rad/s)"
            )
        })
    );
    Ok(())
}

/// `doorsim import map`: the scenario text, validated as `doorsim validate` would, then
/// written.
pub(crate) fn import_map(args: ImportMapArgs, presets: &Presets) -> Result<(), CliError> {
    use doorsim_scenario::import_map::{Grid, MapYaml, scenario_text};
    let ImportMapArgs {
        map,
        with,
        out,
        detect_doors,
    } = args;
    let read = |path: &std::path::Path| {
        std::fs::read_to_string(path)
            .map_err(|e| InputError::new(path.display().to_string(), e.to_string()))
    };
    let input = |e: doorsim_scenario::import_map::ImportError| InputError::new(e.place, e.message);
    let yaml = MapYaml::parse(&map, &read(&map)?).map_err(input)?;
    let grid = Grid::load(&yaml).map_err(input)?;
    let rest_origin = with.display().to_string();
    let text = scenario_text(
        grid,
        &map.display().to_string(),
        &rest_origin,
        &read(&with)?,
        detect_doors.as_deref(),
    )
    .map_err(input)?;
    let origin = out
        .as_ref()
        .map_or("the imported scenario".into(), |p| p.display().to_string());
    let stem = out
        .as_ref()
        .and_then(|p| p.file_stem())
        .or(map.file_stem())
        .map_or("imported".into(), |s| s.to_string_lossy().into_owned());
    let scenario = doorsim_scenario::Scenario::from_text(&origin, &stem, &text, presets)?;
    match &out {
        Some(path) => {
            std::fs::write(path, &text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            println!(
                "wrote {} ({} walls, {} doors): check it with `doorsim validate {}`",
                path.display(),
                text.matches("[[walls]]").count(),
                scenario.doors.len(),
                path.display()
            );
        }
        None => print!("{text}"),
    }
    Ok(())
}

/// What a bag from another recorder lacks, from the scenario at `path`: its task door,
/// goal and the stack of `pipeline` (default: the scenario's first) as its trial 0 runs it.
fn bag_metadata_from(
    path: &std::path::Path,
    pipeline: Option<&str>,
    presets: &Presets,
) -> Result<doorsim_bag::meta::BagMetadata, InputError> {
    let scenarios = load_inputs(&[path.display().to_string()], presets)?;
    let [scenario] = scenarios.as_slice() else {
        return Err(InputError::new("--scenario", "must name one scenario file"));
    };
    let pipeline = match pipeline {
        Some(name) => parse_pipeline("--pipeline", name)?,
        None => *scenario
            .pipelines
            .first()
            .ok_or_else(|| InputError::new("--scenario", "the scenario names no pipeline"))?,
    };
    let door = scenario.doors[scenario.task.door_index].entry.clone();
    Ok(doorsim_bag::meta::BagMetadata {
        header: doorsim_stack::log::LogHeader {
            scenario: scenario.name.clone(),
            trial: 0,
            seed: scenario.trial_seed(0),
            stack: doorsim_runner::stack_config(scenario, pipeline, 0),
        },
        door,
        goal_in_map: scenario.task.goal,
        laser: None,
        sonar: None,
    })
}

/// The log to replay: a ROS 2 bag (`.mcap`, its topics as the flags name them) or an
/// observation log.
fn open_replay_source(
    args: &ReplayArgs,
    presets: &Presets,
) -> Result<Box<dyn doorsim_stack::log::ObservationSource>, InputError> {
    let place = || args.log.display().to_string();
    if args.log.extension().is_some_and(|e| e == "mcap") {
        let mut topics = doorsim_bag::Topics::default();
        if let Some(t) = &args.scan_topic {
            topics.scan = t.clone();
        }
        if let Some(t) = &args.odom_topic {
            topics.odom = t.clone();
        }
        if let Some(t) = &args.camera_topic {
            topics.image = t.clone();
            if let Some((ns, _)) = t.rsplit_once('/') {
                topics.camera_info = format!("{ns}/camera_info");
            }
        }
        if let Some(t) = &args.cmd_vel_topic {
            topics.cmd_vel = t.clone();
        }
        let given = args
            .scenario
            .as_deref()
            .map(|s| bag_metadata_from(s, args.pipeline.as_deref(), presets))
            .transpose()?;
        let bag = doorsim_bag::BagSource::open(&args.log, &topics, given)
            .map_err(|e| InputError::new(place(), e.to_string()))?;
        return Ok(Box::new(bag));
    }
    if args.scenario.is_some() {
        return Err(InputError::new(
            "--scenario",
            "only for a ROS 2 bag (.mcap)",
        ));
    }
    for (flag, given) in [
        ("--scan-topic", &args.scan_topic),
        ("--odom-topic", &args.odom_topic),
        ("--camera-topic", &args.camera_topic),
        ("--cmd-vel-topic", &args.cmd_vel_topic),
    ] {
        if given.is_some() {
            return Err(InputError::new(flag, "only for a ROS 2 bag (.mcap)"));
        }
    }
    doorsim_stack::log::open_log(&args.log).map_err(|e| InputError::new(place(), e.to_string()))
}

/// A pipeline that reads the camera cannot run without it: says so before any trial.
pub(crate) fn check_camera_renders(scenarios: &[doorsim_scenario::Scenario]) -> anyhow::Result<()> {
    if let Some(p) = scenarios
        .iter()
        .flat_map(|s| s.pipelines.iter())
        .find(|p| p.needs().camera.is_some())
    {
        doorsim_render::Renderer::new(doorsim_render::Backend::Auto)
            .map_err(|e| anyhow::anyhow!("the {} pipeline renders its camera: {e}", p.name()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_resume_command_replaces_out_and_force_and_quotes_odd_words() {
        let args = [
            "run", "smoke", "--out", "my runs", "--force", "--trials", "5",
        ];
        let cmd = resume_command(
            args.iter().map(|s| s.to_string()),
            std::path::Path::new("my runs"),
        );
        assert_eq!(cmd, "doorsim run smoke --trials 5 --resume 'my runs'");
    }
}
