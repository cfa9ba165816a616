//! The `doorsim` command line: raw arguments parsed by clap, then validated into one
//! configuration per command in one place, then run.

use clap::{Parser, Subcommand};
use doorsim_batch::batch::{RunConfig, apply_overrides, report, run_batch};
use doorsim_scenario::InputError;
use doorsim_scenario::presets::Presets;
use doorsim_scenario::suite::{builtin_suites, load_inputs};
use doorsim_scenario::{MAX_TRIALS, Pipeline};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// doorsim: how often does a robot get through a door, and why does it fail?
#[derive(Debug, Parser)]
#[command(name = "doorsim", version, about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run scenarios (files, folders, suite files or built-in suites; default: the smoke suite).
    Run(RunArgs),
    /// Compare a run's success rates with a baseline (one-sided Fisher exact test per
    /// scenario × pipeline); exit 1 when one is significantly worse or missing.
    Compare(CompareArgs),
    /// Join the output folders of the shards of one run into the unsharded run's outputs.
    Merge(MergeArgs),
    /// Check scenario files without running them.
    Validate(ValidateArgs),
    /// List built-in suites and presets.
    List,
    /// Write one labelled scan (scan.json) and the ground truth (truth.json) of a trial.
    Snapshot(SnapshotArgs),
    /// Evaluate a perception module on a generated benchmark.
    Eval {
        /// What to evaluate.
        #[command(subcommand)]
        what: EvalCommand,
    },
    /// Write labelled training data.
    Dataset {
        /// Which data set.
        #[command(subcommand)]
        what: DatasetCommand,
    },
    /// Measure LiDAR, physics and whole-trial speed.
    Bench(BenchArgs),
    /// Run a robot stack offline on an observation log (from `run --log-observations` or
    /// a robot): print a summary, write its commands, stages and estimates as JSON Lines.
    Replay(ReplayArgs),
}

/// Arguments of `doorsim run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario files, folders, suite files or built-in suite names.
    inputs: Vec<String>,
    /// Trials per scenario, replacing each file's count.
    #[arg(long)]
    trials: Option<u64>,
    /// Seed, replacing each file's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
    /// Output folder for results.jsonl, summary.json, timing.json and plan.json.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only this pipeline: oracle, dead-reckoning, laser or depth (needs a level
    /// scenario camera).
    #[arg(long)]
    pipeline: Option<String>,
    /// Run only shard I of N (0-based) of the trial list; join shards with `doorsim merge`.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Continue the interrupted run in this folder (same inputs and flags).
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// Write a Rerun recording (.rrd) of every trial into this folder.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// Record only these trial indices (comma-separated); implies --record DIR/recordings
    /// when --record is not given.
    #[arg(long, value_name = "0,5,17", value_delimiter = ',')]
    record_trials: Option<Vec<u64>>,
    /// Log sensor data into recordings every K-th control tick.
    #[arg(long, value_name = "K", default_value_t = 1)]
    record_decimate: u32,
    /// Also write JUnit XML (one testsuite per scenario × pipeline, one testcase per trial).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Write each trial's observations and commands as an observation log (`.obslog`)
    /// into this folder, for `doorsim replay`.
    #[arg(long, value_name = "DIR")]
    log_observations: Option<PathBuf>,
}

/// Arguments of `doorsim compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Baseline summary.json, or a run folder holding one.
    baseline: PathBuf,
    /// Current summary.json, or a run folder holding one.
    current: PathBuf,
    /// Significance level of the one-sided tests.
    #[arg(long, default_value_t = 0.05)]
    alpha: f64,
}

/// Arguments of `doorsim merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shard folders (every shard of the run, each once).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `doorsim validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Files, folders or suite files.
    #[arg(required = true)]
    files: Vec<String>,
}

/// Arguments of `doorsim snapshot`.
#[derive(Debug, clap::Args)]
pub struct SnapshotArgs {
    /// One scenario file (or a built-in suite with --scenario).
    scenario: String,
    /// Pick this scenario by name when the input holds several.
    #[arg(long = "scenario")]
    name: Option<String>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Trial index.
    #[arg(long, default_value_t = 0)]
    trial: u64,
    /// Simulated time to stop at, seconds.
    #[arg(long, default_value_t = 0.0)]
    time: f64,
    /// Pipeline driving the robot until then.
    #[arg(long, default_value = "oracle")]
    pipeline: String,
    /// Also render a camera on a Playbot-like pan-tilt head: kinect_v1, bumblebee or
    /// lens_6mm, or `scenario` for the scenario's own `[camera]` with its calibration
    /// error (writes gray.png, depth_mm.png, depth_m.npy, camera truth).
    #[arg(long)]
    camera: Option<String>,
    /// Pan angle of the head, degrees (left positive) [default: 0 or the scenario's].
    #[arg(long, allow_negative_numbers = true)]
    pan_deg: Option<f64>,
    /// Tilt angle of the head, degrees (down positive) [default: 0 or the scenario's].
    #[arg(long, allow_negative_numbers = true)]
    tilt_deg: Option<f64>,
    /// Graphics backend: auto, gl or vulkan.
    #[arg(long, default_value = "auto")]
    backend: String,
    /// Camera noise model: none or kinect_v1 (grey read and shot noise, depth noise
    /// growing with z², no return at grazing incidence or on metal, flying pixels at
    /// edges) [default: none or the scenario's].
    #[arg(long)]
    camera_noise: Option<String>,
    /// Exposure: a gain (1 = nominal) or `auto` [default: 1 or the scenario's].
    #[arg(long, allow_hyphen_values = true)]
    exposure: Option<String>,
}

/// Arguments of `doorsim bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Also write the figures as JSON here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Iterations of the LiDAR and physics loops.
    #[arg(long, default_value_t = 20_000)]
    iterations: u32,
}

/// Arguments of `doorsim replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The observation log (`.obslog`).
    log: PathBuf,
    /// Run this pipeline's stack instead of the one that made the log.
    #[arg(long)]
    pipeline: Option<String>,
    /// Write each replayed tick (commands, stage, estimate, whether it matches the log)
    /// as JSON Lines here.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// `doorsim eval` targets.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// The heuristic laser door detector on seed 000's LaserDoors protocol, rendered in the
    /// simulator: Table 1, Table 5, Figs. 5 and 6, state confusion.
    Laser(EvalLaserArgs),
    /// Seed 000 §6: the detector on a 0.5° LiDAR scan against a virtual scan from a
    /// Kinect-like depth camera at the same pose, per door family (flush doors with 4 mm
    /// gaps are the case the LiDAR cannot resolve).
    Depth(EvalDepthArgs),
}

/// Arguments of `doorsim eval laser`.
#[derive(Debug, clap::Args)]
pub struct EvalLaserArgs {
    /// Suite file (`[eval]` settings and `[[door]]` types); default: the built-in
    /// 24-door catalogue.
    suite: Option<PathBuf>,
    /// Output folder for report.json, report.md, samples.csv, histograms (CSV, PNG).
    #[arg(long, default_value = "doorsim-eval")]
    out: PathBuf,
    /// Samples, replacing the suite's count (default 5000).
    #[arg(long)]
    samples: Option<usize>,
    /// Seed, replacing the suite's.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
}

/// Arguments of `doorsim eval depth`.
#[derive(Debug, clap::Args)]
pub struct EvalDepthArgs {
    /// Suite file; default: the built-in 24-door catalogue.
    suite: Option<PathBuf>,
    /// Output folder for depth_report.json and depth_report.md.
    #[arg(long, default_value = "doorsim-eval-depth")]
    out: PathBuf,
    /// Samples (default 576: every door type at each side, state and position once; a
    /// multiple of 576 keeps the protocol balanced).
    #[arg(long, default_value_t = 576)]
    samples: usize,
    /// Seed, replacing the suite's.
    #[arg(long)]
    seed: Option<u64>,
    /// Height of the level depth camera, metres (below the 2.05 m door height).
    #[arg(long, default_value_t = 0.8)]
    camera_height_m: f64,
    /// Depth camera: azure_kinect_wfov (seed 000 §6's, 120°) or kinect_v1 (62°).
    #[arg(long, default_value = "azure_kinect_wfov")]
    camera: String,
    /// Graphics backend: auto, gl or vulkan.
    #[arg(long, default_value = "auto")]
    backend: String,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
}

/// `doorsim dataset` targets.
#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Labelled laser samples (ranges, scanner origin, prior, keypoints, door parameters,
    /// state, side) as JSON Lines, from the generator of `eval laser`.
    Laser(DatasetLaserArgs),
}

/// Arguments of `doorsim dataset laser`.
#[derive(Debug, clap::Args)]
pub struct DatasetLaserArgs {
    /// Suite file; default: the built-in catalogue.
    suite: Option<PathBuf>,
    /// Output file (JSON Lines).
    #[arg(long)]
    out: PathBuf,
    /// Samples to write.
    #[arg(long, default_value_t = 100_000)]
    samples: usize,
    /// Seed, replacing the suite's.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
}

/// At most this many samples per evaluation or data set.
const MAX_SAMPLES: usize = 10_000_000;

fn validate_jobs(jobs: Option<usize>) -> Result<usize, InputError> {
    match jobs {
        Some(0) => Err(InputError::new("--jobs", "must be at least 1")),
        Some(j) if j > 1024 => Err(InputError::new(
            "--jobs",
            format!("{j} threads is more than 1024"),
        )),
        Some(j) => Ok(j),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

fn validate_samples(samples: usize) -> Result<usize, InputError> {
    if samples == 0 || samples > MAX_SAMPLES {
        return Err(InputError::new(
            "--samples",
            format!("must be between 1 and {MAX_SAMPLES}, got {samples}"),
        ));
    }
    Ok(samples)
}

fn load_eval_suite(
    suite: Option<&Path>,
    seed: Option<u64>,
) -> Result<doorsim_eval::laser_eval::EvalSuite, InputError> {
    let mut suite = match suite {
        Some(path) => doorsim_eval::laser_eval::EvalSuite::from_file(path)?,
        None => doorsim_eval::laser_eval::EvalSuite::builtin()?,
    };
    if let Some(seed) = seed {
        suite.settings.seed = seed;
    }
    Ok(suite)
}

fn thread_pool(jobs: usize) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::Other(anyhow::anyhow!("starting {jobs} worker threads: {e}")))
}

fn progress_bar(len: usize, what: &str) -> indicatif::ProgressBar {
    if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(len as u64);
        bar.set_message(what.to_string());
        bar
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// An error of a command: bad input (exit 2), a regression found (exit 1), an
/// interrupted run (exit 130), or anything else (exit 1).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input or usage.
    #[error(transparent)]
    Input(#[from] InputError),
    /// `doorsim compare` found a regression.
    #[error("{0}")]
    Regression(String),
    /// The run was interrupted (Ctrl-C); its summary covers what finished.
    #[error("interrupted")]
    Interrupted,
    /// Anything else.
    #[error(transparent)]
    Other(#[from] anyhow::Error),
}

impl CliError {
    /// Process exit status.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Regression(_) | CliError::Other(_) => 1,
            CliError::Interrupted => 130,
        }
    }
}

impl From<doorsim_batch::batch::BatchError> for CliError {
    fn from(e: doorsim_batch::batch::BatchError) -> Self {
        match e {
            doorsim_batch::batch::BatchError::Input { place, message } => {
                CliError::Input(InputError::new(place, message))
            }
            other => CliError::Other(anyhow::Error::from(other)),
        }
    }
}

/// Set by Ctrl-C: the run stops starting trials, writes what finished, exits 130.
static STOP: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicBool>> =
    std::sync::OnceLock::new();

fn stop_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    STOP.get_or_init(|| {
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let handler_flag = flag.clone();
        // Without a handler (e.g. one already installed), Ctrl-C just ends the process;
        // results written so far stay valid for --resume.
        let _ = ctrlc::set_handler(move || {
            handler_flag.store(true, std::sync::atomic::Ordering::SeqCst);
        });
        flag
    })
    .clone()
}

fn read_summary(path: &Path) -> Result<doorsim_batch::report::RunSummary, InputError> {
    let file = if path.is_dir() {
        path.join("summary.json")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| InputError::io(&file, &e))?;
    serde_json::from_str(&text).map_err(|e| {
        InputError::new(
            format!("{}:{}:{}", file.display(), e.line(), e.column()),
            format!("not a doorsim summary: {e}"),
        )
    })
}

fn parse_pipeline(flag: &str, name: &str) -> Result<Pipeline, InputError> {
    Pipeline::parse(name).map_err(|m| InputError::new(flag, m))
}

fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(anyhow::Error::from)?;
    std::fs::write(path, text + "\n").map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(())
}

/// Runs a parsed command line, printing to stdout.
pub fn execute(cli: Cli) -> Result<(), CliError> {
    let presets = Presets::builtin()?;
    match cli.command {
        Command::Run(args) => run(args, &presets),
        Command::Compare(args) => compare(args),
        Command::Merge(args) => merge(args),
        Command::Validate(args) => validate(args, &presets),
        Command::List => list(&presets),
        Command::Snapshot(args) => snapshot(args, &presets),
        Command::Eval {
            what: EvalCommand::Laser(args),
        } => eval_laser(args),
        Command::Eval {
            what: EvalCommand::Depth(args),
        } => eval_depth(args),
        Command::Dataset {
            what: DatasetCommand::Laser(args),
        } => dataset_laser(args),
        Command::Bench(args) => bench(args, &presets),
        Command::Replay(args) => replay(args),
    }
}

/// The output folder of `doorsim run`: `--resume`'s (holding a run), `--out`, or the default.
fn out_dir(resume: Option<&PathBuf>, out: Option<PathBuf>) -> Result<PathBuf, InputError> {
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
    if resume.is_some() && !dir.join("plan.json").is_file() {
        return Err(InputError::new(
            "--resume",
            format!("{} holds no doorsim run (no plan.json)", dir.display()),
        ));
    }
    Ok(dir)
}

/// `doorsim run`'s flags, validated; returns the inputs and the run configuration.
fn run_config(args: RunArgs) -> Result<(Vec<String>, RunConfig), InputError> {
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
        record_decimate,
        junit,
        log_observations,
    } = args;
    if let Some(t) = trials
        && (t == 0 || t > MAX_TRIALS)
    {
        return Err(InputError::new(
            "--trials",
            format!("must be between 1 and {MAX_TRIALS}, got {t}"),
        ));
    }
    let jobs = validate_jobs(jobs)?;
    let out_dir = out_dir(resume.as_ref(), out)?;
    if record_decimate == 0 {
        return Err(InputError::new("--record-decimate", "must be at least 1"));
    }
    let record = match (record, record_trials) {
        (None, None) => None,
        (dir, trials) => Some(doorsim_record::RecordConfig {
            dir: dir.unwrap_or_else(|| out_dir.join("recordings")),
            trials,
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
    Ok((inputs, config))
}

fn run(args: RunArgs, presets: &Presets) -> Result<(), CliError> {
    let (inputs, config) = run_config(args)?;
    let mut scenarios = load_inputs(&inputs, presets)?;
    apply_overrides(&mut scenarios, &config)?;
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

fn compare(args: CompareArgs) -> Result<(), CliError> {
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

fn merge(args: MergeArgs) -> Result<(), CliError> {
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

fn validate(args: ValidateArgs, presets: &Presets) -> Result<(), CliError> {
    let ValidateArgs { files } = args;
    let scenarios = load_inputs(&files, presets)?;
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

fn list(presets: &Presets) -> Result<(), CliError> {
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

/// `doorsim snapshot`, validated.
struct SnapshotConfig {
    scenario: doorsim_scenario::Scenario,
    pipeline: Pipeline,
    trial: u64,
    time_s: f64,
    camera: Option<doorsim_camera::CameraRequest>,
    out: PathBuf,
}

/// `--exposure GAIN|auto`.
fn parse_exposure(text: &str) -> Result<doorsim_camera::Exposure, InputError> {
    match text {
        "auto" => Ok(doorsim_camera::Exposure::Auto),
        gain => gain
            .parse::<f32>()
            .ok()
            .and_then(doorsim_camera::Exposure::fixed)
            .ok_or_else(|| {
                InputError::new(
                    "--exposure",
                    format!("must be a gain in (0, 100] or 'auto', got '{gain}'"),
                )
            }),
    }
}

/// The one scenario of `input` (or the one named `name` in it).
fn choose_scenario(
    input: &str,
    name: Option<&str>,
    presets: &Presets,
) -> Result<doorsim_scenario::Scenario, InputError> {
    let mut scenarios = load_inputs(&[input.to_string()], presets)?;
    match name {
        Some(n) => {
            let i = scenarios.iter().position(|s| s.name == n).ok_or_else(|| {
                InputError::new("--scenario", format!("no scenario named '{n}' in {input}"))
            })?;
            Ok(scenarios.swap_remove(i))
        }
        None if scenarios.len() == 1 => Ok(scenarios.swap_remove(0)),
        None => Err(InputError::new(
            input,
            format!(
                "holds {} scenarios; pick one with --scenario NAME",
                scenarios.len()
            ),
        )),
    }
}

/// The camera flags of `doorsim snapshot`, validated before any scenario is read.
struct CameraFlags {
    /// `--camera`: `None` for none, `Some(None)` for the scenario's, else a preset.
    camera: Option<Option<doorsim_render::Intrinsics>>,
    backend: doorsim_render::Backend,
    pan_tilt_rad: [Option<f64>; 2],
    noise: Option<doorsim_render::CameraNoise>,
    exposure: Option<doorsim_camera::Exposure>,
}

impl CameraFlags {
    fn parse(args: &SnapshotArgs) -> Result<Self, InputError> {
        let noise = args
            .camera_noise
            .as_deref()
            .map(|n| {
                doorsim_camera::noise_preset(n).map_err(|m| InputError::new("--camera-noise", m))
            })
            .transpose()?;
        let backend = doorsim_render::Backend::parse(&args.backend)
            .map_err(|m| InputError::new("--backend", m))?;
        let mut pan_tilt_rad = [None; 2];
        for (i, flag, v) in [
            (0, "--pan-deg", args.pan_deg),
            (1, "--tilt-deg", args.tilt_deg),
        ] {
            if let Some(v) = v {
                doorsim_camera::check_head_angle_deg(v).map_err(|m| InputError::new(flag, m))?;
                pan_tilt_rad[i] = Some(v.to_radians());
            }
        }
        let exposure = args.exposure.as_deref().map(parse_exposure).transpose()?;
        let camera = args
            .camera
            .as_deref()
            .map(|c| match c {
                "scenario" => Ok(None),
                name => doorsim_camera::intrinsics_preset(name)
                    .map(Some)
                    .map_err(|m| InputError::new("--camera", m)),
            })
            .transpose()?;
        Ok(Self {
            camera,
            backend,
            pan_tilt_rad,
            noise,
            exposure,
        })
    }

    /// The camera to render for `scenario`: a preset on a level Playbot head, or the
    /// scenario's own, with the head, noise and exposure flags applied.
    fn request(
        &self,
        scenario: &doorsim_scenario::Scenario,
    ) -> Result<Option<doorsim_camera::CameraRequest>, InputError> {
        let mut request = match self.camera {
            None => return Ok(None),
            Some(None) => {
                let config = scenario.camera.as_ref().ok_or_else(|| {
                    InputError::new(
                        "--camera",
                        format!(
                            "'scenario' needs a [camera] section, and {} has none",
                            scenario.origin
                        ),
                    )
                })?;
                doorsim_camera::CameraRequest::from_config(config, self.backend)
            }
            Some(Some(intrinsics)) => doorsim_camera::CameraRequest {
                calibration: doorsim_render::Calibration::perturbed(
                    intrinsics,
                    0.0,
                    [0.0, 0.0],
                    doorsim_render::RadialDistortion::default(),
                ),
                exposure: doorsim_camera::Exposure::Fixed(1.0),
                head: doorsim_render::PanTiltSpec::playbot_like(),
                waist_rad: 0.0,
                pan_tilt_rad: [0.0, 0.0],
                backend: self.backend,
                noise: doorsim_render::CameraNoise::NONE,
            },
        };
        for (i, angle) in self.pan_tilt_rad.iter().enumerate() {
            if let Some(a) = angle {
                request.pan_tilt_rad[i] = *a;
            }
        }
        if let Some(n) = self.noise {
            request.noise = n;
        }
        if let Some(e) = self.exposure {
            request.exposure = e;
        }
        Ok(Some(request))
    }
}

fn snapshot_config(args: SnapshotArgs, presets: &Presets) -> Result<SnapshotConfig, InputError> {
    let pipeline = parse_pipeline("--pipeline", &args.pipeline)?;
    let camera = CameraFlags::parse(&args)?;
    if !(args.time.is_finite() && args.time >= 0.0) {
        return Err(InputError::new(
            "--time",
            format!("must be a finite time ≥ 0 s, got {}", args.time),
        ));
    }
    let scenario = choose_scenario(&args.scenario, args.name.as_deref(), presets)?;
    scenario
        .check_sensors(pipeline)
        .map_err(|m| InputError::new("--pipeline", m))?;
    if args.trial >= scenario.trials {
        return Err(InputError::new(
            "--trial",
            format!("scenario has trials 0..{}", scenario.trials),
        ));
    }
    Ok(SnapshotConfig {
        camera: camera.request(&scenario)?,
        scenario,
        pipeline,
        trial: args.trial,
        time_s: args.time,
        out: args.out,
    })
}

fn snapshot(args: SnapshotArgs, presets: &Presets) -> Result<(), CliError> {
    let c = snapshot_config(args, presets)?;
    let (scan, mut truth, frame) = doorsim_runner::snapshot::take(
        &c.scenario,
        c.pipeline,
        c.trial,
        c.time_s,
        c.camera.as_ref(),
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    let out = &c.out;
    std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    write_json(&out.join("scan.json"), &scan)?;
    if let Some((frame, camera_truth)) = frame {
        doorsim_camera::write_images(out, &frame).map_err(|e| anyhow::anyhow!(e))?;
        println!(
            "camera {}×{} on {}: gray.png, depth_mm.png, depth_m.npy",
            frame.width, frame.height, camera_truth.adapter
        );
        truth.camera = Some(camera_truth);
    }
    write_json(&out.join("truth.json"), &truth)?;
    println!(
        "snapshot of {} trial {} at t = {:.2} s: {} beams → {}/scan.json, {}/truth.json",
        c.scenario.name,
        c.trial,
        truth.time_s,
        scan.ranges.len(),
        out.display(),
        out.display()
    );
    Ok(())
}

fn eval_laser(args: EvalLaserArgs) -> Result<(), CliError> {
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
    print!("{}", doorsim_eval::laser_eval::markdown(&report));
    println!(
        "wrote report.json, report.md, samples.csv, histogram_{{both,inside}}.{{csv,png}} to {}",
        out.display()
    );
    Ok(())
}

fn eval_depth(args: EvalDepthArgs) -> Result<(), CliError> {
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

fn dataset_laser(args: DatasetLaserArgs) -> Result<(), CliError> {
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

fn bench(args: BenchArgs, presets: &Presets) -> Result<(), CliError> {
    let BenchArgs { out, iterations } = args;
    if iterations == 0 {
        return Err(InputError::new("--iterations", "must be at least 1").into());
    }
    let scenario = doorsim_eval::bench::default_scenario(presets)?;
    let report = doorsim_eval::bench::run(&scenario, iterations);
    print!("{}", doorsim_eval::bench::describe(&report));
    if let Some(path) = out {
        write_json(&path, &report)?;
    }
    Ok(())
}

fn replay(args: ReplayArgs) -> Result<(), CliError> {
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
