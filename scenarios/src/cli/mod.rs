//! The `doorsim` command line: raw arguments parsed by clap, then validated into one
//! configuration per command in one place, then run.
//!
//! `args` holds the clap definitions; `run`, `snapshot` and `eval` one small function per
//! command; this module the checks and helpers they share and the dispatch.

mod args;
mod eval;
mod run;
mod snapshot;
mod train;

pub use args::Cli;
use args::{Command, DatasetCommand, EvalCommand, ImportCommand, TrainCommand};
use doorsim_scenario::presets::Presets;
use doorsim_scenario::{InputError, Pipeline};
use std::io::IsTerminal;
use std::path::Path;

/// At most this many samples per evaluation or data set.
const MAX_SAMPLES: usize = 10_000_000;

pub(crate) fn validate_jobs(jobs: Option<usize>) -> Result<usize, InputError> {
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

pub(crate) fn validate_samples(samples: usize) -> Result<usize, InputError> {
    doorsim_scenario::check::count(samples as u64, MAX_SAMPLES as u64)
        .map_err(|m| InputError::new("--samples", m))?;
    Ok(samples)
}

pub(crate) fn load_eval_suite(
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

pub(crate) fn thread_pool(jobs: usize) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::Other(anyhow::anyhow!("starting {jobs} worker threads: {e}")))
}

pub(crate) fn progress_bar(len: usize, what: &str) -> indicatif::ProgressBar {
    if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(len as u64);
        bar.set_message(what.to_string());
        bar
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// Prints `line` above `bar`, or on stderr when the bar is hidden (not a terminal), so a
/// log keeps it.
pub(crate) fn log_line(bar: &indicatif::ProgressBar, line: String) {
    if bar.is_hidden() {
        eprintln!("{line}");
    } else {
        bar.println(line);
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
    /// The run was interrupted (SIGINT or SIGTERM); its summary covers what finished.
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
            CliError::Interrupted => interrupted_exit_code(),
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

/// The signal that asked the run to stop (SIGINT from Ctrl-C, or SIGTERM from Slurm,
/// Kubernetes or systemd), 0 while none has: the run stops starting trials, writes what
/// finished with `"complete": false`, and exits 128 + the signal (130 or 143).
static STOP_SIGNAL: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicUsize>> =
    std::sync::OnceLock::new();
static STOP: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicBool>> =
    std::sync::OnceLock::new();

pub(crate) fn stop_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    STOP.get_or_init(|| {
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let signal = STOP_SIGNAL
            .get_or_init(|| std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0)))
            .clone();
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            // Without a handler the signal just ends the process; results written so far
            // stay valid for --resume.
            let _ = signal_hook::flag::register(sig, flag.clone());
            let _ = signal_hook::flag::register_usize(sig, signal.clone(), sig as usize);
        }
        flag
    })
    .clone()
}

/// Exit status of a run stopped by a signal: 128 + the signal's number.
fn interrupted_exit_code() -> i32 {
    let signal = STOP_SIGNAL
        .get()
        .map_or(0, |s| s.load(std::sync::atomic::Ordering::SeqCst));
    match signal {
        0 => 128 + signal_hook::consts::SIGINT,
        s => 128 + s as i32,
    }
}

pub(crate) fn read_summary(path: &Path) -> Result<doorsim_batch::report::RunSummary, InputError> {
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

pub(crate) fn parse_pipeline(flag: &str, name: &str) -> Result<Pipeline, InputError> {
    Pipeline::parse(name).map_err(|m| InputError::new(flag, m))
}

pub(crate) fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(anyhow::Error::from)?;
    std::fs::write(path, text + "\n").map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(())
}

/// Runs a parsed command line, printing to stdout.
pub fn execute(cli: Cli) -> Result<(), CliError> {
    let presets = Presets::builtin()?;
    match cli.command {
        Command::Run(args) => run::run(args, &presets),
        Command::Compare(args) => run::compare(args),
        Command::Merge(args) => run::merge(args),
        Command::Report(args) => run::report_html(args),
        Command::Validate(args) => run::validate(args, &presets),
        Command::List => run::list(&presets),
        Command::Snapshot(args) => snapshot::snapshot(args, &presets),
        Command::Eval {
            what: EvalCommand::Laser(args),
        } => eval::eval_laser(args),
        Command::Eval {
            what: EvalCommand::Depth(args),
        } => eval::eval_depth(args),
        Command::Eval {
            what: EvalCommand::Seed001(args),
        } => eval::eval_seed001(args, &presets),
        Command::Eval {
            what: EvalCommand::Seed002(args),
        } => eval::eval_seed002(args, &presets),
        Command::Eval {
            what: EvalCommand::Seed003(args),
        } => eval::eval_seed003(args, &presets),
        Command::Eval {
            what: EvalCommand::Rgbd(args),
        } => eval::eval_rgbd(args),
        Command::Dataset {
            what: DatasetCommand::Laser(args),
        } => eval::dataset_laser(args),
        Command::Train {
            what: TrainCommand::Handle(args),
        } => train::train_handle(args, &presets),
        Command::Train {
            what: TrainCommand::Laser(args),
        } => train::train_laser(args),
        Command::Bench(args) => eval::bench(args, &presets),
        Command::Replay(args) => run::replay(args, &presets),
        Command::Import {
            what: ImportCommand::Map(args),
        } => run::import_map(args, &presets),
    }
}
