//! Running many trials in parallel with results streamed to disk in a fixed order; shards,
//! resumption after an interruption, recordings and JUnit output.
//!
//! The trial list is every scenario × pipeline × trial in input order. `results.jsonl` is
//! always a prefix of that list (of this shard's part of it), written line by line as soon
//! as a trial and all before it are done, so an interrupted run can resume where the file
//! ends and still produce the uninterrupted run's file.

use crate::report::{RunSummary, RunTiming, Summarizer, Tolerances, table};
use doorsim_record::{RecordConfig, TrialRecorder};
use doorsim_runner::{
    ObservationLogger, ObserverError, ObserverFactory, Trial, TrialObserver, TrialResult,
    run_trial_observed,
};
use doorsim_scenario::{InputError, Pipeline, Scenario};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// One of `count` deterministic parts of a run: trial `g` of the full list belongs to shard
/// `g mod count` (0-based), so shards are balanced across scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// Parses `I/N` with `0 ≤ I < N`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("expected I/N (e.g. 0/4), got '{text}'"))?;
        let index: u64 = i
            .trim()
            .parse()
            .map_err(|_| format!("shard index '{i}' is not a whole number"))?;
        let count: u64 = n
            .trim()
            .parse()
            .map_err(|_| format!("shard count '{n}' is not a whole number"))?;
        if count == 0 || index >= count {
            return Err(format!(
                "needs 0 ≤ I < N, got {index}/{count} (shards are numbered from 0)"
            ));
        }
        Ok(Self { index, count })
    }

    /// Whether trial `global` of the full list belongs to this shard.
    pub fn owns(&self, global: usize) -> bool {
        global as u64 % self.count == self.index
    }
}

/// An observer that could be created, as the runner takes it.
fn boxed<O, E>(made: Result<O, E>) -> Result<Box<dyn TrialObserver>, ObserverError>
where
    O: TrialObserver + 'static,
    E: std::error::Error + Send + Sync + 'static,
{
    match made {
        Ok(o) => Ok(Box::new(o)),
        Err(e) => Err(Box::new(e)),
    }
}

/// The observers `config` asks for on trial `t`: its recording, observation log and bag.
fn observers_for(
    t: &Trial<'_>,
    config: &RunConfig,
) -> Vec<Result<Box<dyn TrialObserver>, ObserverError>> {
    let (scenario, pipeline, trial, seed) = t.identity();
    let mut out: Vec<Result<Box<dyn TrialObserver>, ObserverError>> = Vec::new();
    if let Some(record) = config.record.as_ref().filter(|r| r.wants(trial)) {
        let recorder = TrialRecorder::create(
            &record.dir,
            &scenario.name,
            pipeline,
            trial,
            seed,
            record.decimate,
            scenario.camera.is_some(),
        );
        out.push(boxed(recorder));
    }
    if let Some(dir) = &config.log_observations {
        out.push(boxed(ObservationLogger::create(dir, t)));
    }
    if let Some(dir) = &config.bag {
        let path = doorsim_bag::bag_path(dir, &scenario.name, pipeline.name(), trial);
        out.push(boxed(doorsim_bag::TrialBagger::create(&path, t)));
    }
    out
}

/// One line per kind of file the observers wrote (recordings, observation logs, bags):
/// how many, how to open them, the first.
fn files_written(files: &[PathBuf]) -> String {
    let kinds: [(&str, &str, &str, &str); 3] = [
        (
            "rrd",
            "recording",
            "recordings",
            "open with `rerun FILE.rrd`",
        ),
        (
            "obslog",
            "observation log",
            "observation logs",
            "`doorsim replay FILE`",
        ),
        (
            "mcap",
            "ROS 2 bag",
            "ROS 2 bags",
            "`doorsim replay FILE.mcap`, `ros2 bag info`",
        ),
    ];
    let mut text = String::new();
    for (ext, one, many, how) in kinds {
        let of_kind: Vec<&PathBuf> = files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == ext))
            .collect();
        if let Some(first) = of_kind.first() {
            let noun = if of_kind.len() == 1 { one } else { many };
            text.push_str(&format!(
                "{} {noun} ({how}), e.g. {}\n",
                of_kind.len(),
                first.display()
            ));
        }
    }
    text
}

/// How a run shows its progress on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// A live bar (stderr is a terminal).
    Bar,
    /// A line every [`PROGRESS_LINE_S`] seconds or tenth of the run (CI logs).
    Lines,
    /// Nothing.
    Silent,
}

/// Seconds between progress lines when stderr is not a terminal.
pub const PROGRESS_LINE_S: f64 = 10.0;
/// Fewest seconds between two progress lines.
pub const PROGRESS_MIN_GAP_S: f64 = 2.0;

/// Progress lines for logs: `done/total trials (p %), rate, eta`, every
/// [`PROGRESS_LINE_S`] seconds and at each tenth of the run, never closer than
/// [`PROGRESS_MIN_GAP_S`].
struct ProgressLines {
    total: u64,
    done: u64,
    started: Instant,
    last_line: Instant,
    last_tenth: u64,
}

impl ProgressLines {
    fn new(total: u64, done: u64) -> Self {
        let now = Instant::now();
        Self {
            total,
            done,
            started: now,
            last_line: now,
            last_tenth: done * 10 / total.max(1),
        }
    }

    fn inc(&mut self, resumed: u64) {
        self.done += 1;
        let tenth = self.done * 10 / self.total.max(1);
        let now = Instant::now();
        let since = now.duration_since(self.last_line).as_secs_f64();
        // A line per tenth of the run (never closer than PROGRESS_MIN_GAP_S, so a short
        // run stays quiet), and one every PROGRESS_LINE_S regardless.
        let due =
            (tenth != self.last_tenth && since >= PROGRESS_MIN_GAP_S) || since >= PROGRESS_LINE_S;
        if !due {
            return;
        }
        (self.last_tenth, self.last_line) = (tenth, now);
        let elapsed = now.duration_since(self.started).as_secs_f64();
        let rate = (self.done - resumed) as f64 / elapsed.max(1e-9);
        let eta = (self.total - self.done) as f64 / rate.max(1e-9);
        eprintln!(
            "doorsim: {}/{} trials ({:.0} %), {rate:.1} trials/s, eta {eta:.0} s",
            self.done,
            self.total,
            100.0 * self.done as f64 / self.total.max(1) as f64
        );
    }
}

/// A validated run configuration.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Worker threads.
    pub jobs: usize,
    /// Output folder for `results.jsonl`, `summary.json`, `timing.json`, `plan.json`.
    pub out_dir: PathBuf,
    /// Replaces every scenario's trial count.
    pub trials: Option<u64>,
    /// Replaces every scenario's seed.
    pub seed: Option<u64>,
    /// Runs only these pipelines, in this order.
    pub pipelines: Option<Vec<Pipeline>>,
    /// Runs only the scenarios of these names.
    pub scenarios: Option<Vec<String>>,
    /// Runs only these trial indices of each scenario (original seeds), ascending.
    pub trials_only: Option<Vec<u64>>,
    /// How progress shows on stderr.
    pub progress: Progress,
    /// Run only this shard of the trial list.
    pub shard: Option<Shard>,
    /// Continue the run already in `out_dir`.
    pub resume: bool,
    /// Record trials as Rerun `.rrd` files.
    pub record: Option<RecordConfig>,
    /// Write each trial's observation log (`.obslog`) into this folder.
    pub log_observations: Option<PathBuf>,
    /// Write each trial as a ROS 2 bag (`.mcap`) into this folder.
    pub bag: Option<PathBuf>,
    /// Also write JUnit XML here.
    pub junit: Option<PathBuf>,
    /// The baseline summary JUnit rows (and the run's verdict) are compared with.
    pub baseline: Option<RunSummary>,
    /// Set from outside (Ctrl-C) to stop starting new trials.
    pub stop: Arc<AtomicBool>,
}

impl RunConfig {
    /// A run of every trial with `jobs` workers into `out_dir`: no overrides, filters,
    /// shard, recordings, logs, bags, JUnit or baseline, no progress shown, not resumed.
    pub fn new(jobs: usize, out_dir: PathBuf) -> Self {
        Self {
            jobs,
            out_dir,
            trials: None,
            seed: None,
            pipelines: None,
            scenarios: None,
            trials_only: None,
            progress: Progress::Silent,
            shard: None,
            resume: false,
            record: None,
            log_observations: None,
            bag: None,
            junit: None,
            baseline: None,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// What a run is: its scenario × pipeline rows and its shard. Written as `plan.json`; a
/// resumed run and the shards of a merge must have the same plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunPlan {
    /// doorsim version.
    pub doorsim_version: String,
    /// Rows in order.
    pub rows: Vec<PlanRow>,
    /// The shard this folder holds, if sharded.
    pub shard: Option<Shard>,
    /// Trials in the whole (unsharded) list.
    pub total_trials: u64,
}

/// One scenario × pipeline of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRow {
    /// Scenario name.
    pub name: String,
    /// Pipeline.
    pub pipeline: Pipeline,
    /// Trials.
    pub trials: u64,
    /// Scenario seed.
    pub seed: u64,
    /// Only these trial indices of the `trials` (`--trials-only`), ascending.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub only: Option<Vec<u64>>,
}

impl PlanRow {
    /// The trial indices this row runs, ascending.
    pub fn indices(&self) -> Vec<u64> {
        match &self.only {
            Some(only) => only.clone(),
            None => (0..self.trials).collect(),
        }
    }
}

impl RunPlan {
    /// The plan of `scenarios` (after overrides), for `shard`; `only` restricts every row
    /// to those trial indices (each below every scenario's trial count).
    pub fn of(scenarios: &[Scenario], shard: Option<Shard>, only: Option<&[u64]>) -> Self {
        let rows: Vec<PlanRow> = scenarios
            .iter()
            .flat_map(|s| {
                s.pipelines.iter().map(|&pipeline| PlanRow {
                    name: s.name.clone(),
                    pipeline,
                    trials: s.trials,
                    seed: s.seed,
                    only: only.map(<[u64]>::to_vec),
                })
            })
            .collect();
        Self {
            doorsim_version: env!("CARGO_PKG_VERSION").to_string(),
            total_trials: rows.iter().map(|r| r.indices().len() as u64).sum(),
            rows,
            shard,
        }
    }

    /// Every trial of the full list in order: (row index, trial index).
    pub fn trials(&self) -> Vec<(usize, u64)> {
        self.rows
            .iter()
            .enumerate()
            .flat_map(|(row, r)| r.indices().into_iter().map(move |t| (row, t)))
            .collect()
    }

    /// The (scenario, pipeline) order of the rows.
    pub fn order(&self) -> Vec<(String, Pipeline)> {
        self.rows
            .iter()
            .map(|r| (r.name.clone(), r.pipeline))
            .collect()
    }

    /// The first difference between this plan (a folder's `plan.json`) and `other` (this
    /// command's), as `field: this in plan.json, that in this command`; `None` when the
    /// plans match.
    pub fn difference(&self, other: &RunPlan) -> Option<String> {
        let show = |v: &dyn std::fmt::Debug| format!("{v:?}");
        if self.shard != other.shard {
            return Some(format!(
                "shard: {} in plan.json, {} in this command",
                show(&self.shard),
                show(&other.shard)
            ));
        }
        if self.rows.len() != other.rows.len() {
            return Some(format!(
                "rows: {} scenario × pipeline rows in plan.json, {} in this command",
                self.rows.len(),
                other.rows.len()
            ));
        }
        self.rows
            .iter()
            .zip(&other.rows)
            .enumerate()
            .find_map(|(i, (a, b))| {
                let fields: [(&str, String, String); 5] = [
                    ("name", a.name.clone(), b.name.clone()),
                    (
                        "pipeline",
                        a.pipeline.name().into(),
                        b.pipeline.name().into(),
                    ),
                    ("trials", a.trials.to_string(), b.trials.to_string()),
                    ("seed", a.seed.to_string(), b.seed.to_string()),
                    ("only", show(&a.only), show(&b.only)),
                ];
                fields
                    .into_iter()
                    .find(|(_, x, y)| x != y)
                    .map(|(field, x, y)| {
                        format!(
                            "rows[{i}].{field} ({} {}): {x} in plan.json, {y} in this command",
                            a.name,
                            a.pipeline.name()
                        )
                    })
            })
    }

    /// Reads `plan.json` from a run folder.
    pub fn read(dir: &Path) -> Result<Self, BatchError> {
        let path = dir.join("plan.json");
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        serde_json::from_str(&text).map_err(|e| BatchError::Input {
            place: path.display().to_string(),
            message: format!("not a doorsim plan: {e}"),
        })
    }
}

/// Failure of a run.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// An output file could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The worker pool could not start.
    #[error("cannot start {jobs} worker threads: {message}")]
    Pool {
        /// Requested threads.
        jobs: usize,
        /// Why.
        message: String,
    },
    /// A run folder to resume or merge does not fit (bad input: exit 2).
    #[error("{place}: {message}")]
    Input {
        /// The file or folder.
        place: String,
        /// What is wrong.
        message: String,
    },
}

/// A pool of `jobs` worker threads.
fn worker_pool(jobs: usize) -> Result<rayon::ThreadPool, BatchError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| BatchError::Pool {
            jobs,
            message: e.to_string(),
        })
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> BatchError + '_ {
    move |source| BatchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Applies the run-wide overrides to the scenarios; a `--pipeline depth` on a scenario
/// without a level camera is refused, naming the scenario.
pub fn apply_overrides(
    scenarios: &mut Vec<Scenario>,
    config: &RunConfig,
) -> Result<(), doorsim_scenario::InputError> {
    if let Some(names) = &config.scenarios {
        if let Some(unknown) = names
            .iter()
            .find(|n| !scenarios.iter().any(|s| &s.name == *n))
        {
            let known: Vec<&str> = scenarios.iter().map(|s| s.name.as_str()).collect();
            return Err(InputError::new(
                "--scenario",
                format!(
                    "no scenario '{unknown}' in the inputs (they have: {})",
                    known.join(", ")
                ),
            ));
        }
        scenarios.retain(|s| names.contains(&s.name));
    }
    for s in scenarios.iter_mut() {
        if let Some(t) = config.trials {
            s.trials = t;
        }
        if let Some(seed) = config.seed {
            s.seed = seed;
        }
        if let Some(pipelines) = &config.pipelines {
            for &p in pipelines {
                s.check_sensors(p).map_err(|m| {
                    InputError::new(
                        "--pipeline",
                        format!("scenario {} ({}): {m}", s.name, s.origin),
                    )
                })?;
            }
            s.pipelines = pipelines.clone();
        }
        if let Some(&beyond) = config
            .trials_only
            .iter()
            .flatten()
            .find(|t| **t >= s.trials)
        {
            return Err(InputError::new(
                "--trials-only",
                format!(
                    "trial {beyond} is beyond scenario {}'s {} trials (indices start at 0; raise the count with --trials)",
                    s.name, s.trials
                ),
            ));
        }
    }
    // `--record-trials` indices that no scenario has would record nothing.
    let most = scenarios.iter().map(|s| s.trials).max().unwrap_or(0);
    let record_trials = config.record.as_ref().and_then(|r| r.trials.as_deref());
    if let Some(t) = record_trials.into_iter().flatten().find(|t| **t >= most) {
        return Err(InputError::new(
            "--record-trials",
            format!("trial {t} is beyond every scenario's trials (at most {most}, indices from 0)"),
        ));
    }
    check_python_controllers(scenarios)
}

/// Builds each Python controller the scenarios name once, before any trial runs: a
/// missing module or a failing constructor is bad input, not a batch of failed trials.
fn check_python_controllers(scenarios: &[Scenario]) -> Result<(), InputError> {
    let controllers: BTreeSet<_> = scenarios
        .iter()
        .flat_map(|s| s.pipelines.iter().filter_map(|p| p.python()))
        .collect();
    for controller in controllers {
        controller
            .check()
            .map_err(|m| InputError::new("--pipeline", m))?;
    }
    Ok(())
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct BatchOutcome {
    /// The deterministic summary (also in `summary.json`).
    pub summary: RunSummary,
    /// Wall-clock figures (also in `timing.json`).
    pub timing: RunTiming,
    /// Trials that were already done when resuming.
    pub resumed_trials: u64,
    /// Recordings written.
    pub recordings: Vec<PathBuf>,
    /// Recordings that could not be written (the trials' results are kept).
    pub recording_errors: Vec<String>,
    /// The first [`LISTED_FAILURES`] failed trials of this run, in plan order.
    pub failed: Vec<FailedTrial>,
    /// Failed trials in all (this run's part; resumed trials included).
    pub failed_count: u64,
}

/// Significance level of the baseline comparison behind JUnit rows (as `compare`'s default).
pub const JUNIT_ALPHA: f64 = 0.05;

/// Failed trials a run's report lists by name (the rest are in `results.jsonl`).
pub const LISTED_FAILURES: usize = 10;

/// A failed trial, enough to rerun it alone.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedTrial {
    /// Scenario name.
    pub scenario: String,
    /// Where the scenario came from (a path, or `builtin:SUITE/NAME.toml`).
    pub origin: String,
    /// Pipeline.
    pub pipeline: Pipeline,
    /// Trial index.
    pub trial: u64,
    /// Why it failed (`collision:frame`, ...).
    pub reason: String,
}

/// Every trial result in a `results.jsonl` (blank lines skipped); a line that is not one
/// is bad input, named by `file:line`.
pub fn read_results(path: &Path) -> Result<Vec<TrialResult>, BatchError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l).map_err(|e| BatchError::Input {
                place: format!("{}:{}", path.display(), k + 1),
                message: format!("not a trial result: {e}"),
            })
        })
        .collect()
}

/// Reads the complete lines of an existing `results.jsonl` that match the start of
/// `expected` (scenario, pipeline, trial); cuts a truncated last line off the file.
pub(crate) fn read_done(
    path: &Path,
    expected: &[(String, Pipeline, u64)],
    cut_truncated_line: bool,
) -> Result<Vec<TrialResult>, BatchError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(io_err(path)(e)),
    };
    let complete = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    let text = String::from_utf8_lossy(&bytes[..complete]);
    let mut done = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let place = format!("{}:{}", path.display(), k + 1);
        let result: TrialResult = serde_json::from_str(line).map_err(|e| BatchError::Input {
            place: place.clone(),
            message: format!("not a trial result: {e}"),
        })?;
        let Some((name, pipeline, trial)) = expected.get(k) else {
            return Err(BatchError::Input {
                place,
                message: "more results than the plan has trials".into(),
            });
        };
        if &result.scenario != name || result.pipeline != *pipeline || result.trial != *trial {
            return Err(BatchError::Input {
                place,
                message: format!(
                    "holds {} {} trial {}, but the plan's next trial is {} {} trial {}",
                    result.scenario,
                    result.pipeline.name(),
                    result.trial,
                    name,
                    pipeline.name(),
                    trial
                ),
            });
        }
        done.push(result);
    }
    if cut_truncated_line && complete < bytes.len() {
        // A line cut short by a kill: drop it, it is run again.
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_err(path))?;
        file.set_len(complete as u64).map_err(io_err(path))?;
    }
    Ok(done)
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), BatchError> {
    let json = serde_json::to_string_pretty(value).map_err(|e| BatchError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(path, json + "\n").map_err(io_err(path))
}

/// Writes `summary.json` and `timing.json` for the results `summarizer` holds into `dir`.
pub fn write_summary(
    dir: &Path,
    summarizer: &Summarizer,
    planned: u64,
    jobs: usize,
) -> Result<(RunSummary, RunTiming), BatchError> {
    let total = summarizer.total();
    let summary = RunSummary {
        doorsim_version: env!("CARGO_PKG_VERSION").to_string(),
        total_trials: total,
        planned_trials: planned,
        complete: total == planned,
        scenarios: summarizer.summaries(),
        tolerances: Tolerances::default(),
    };
    let timing = summarizer.timing(jobs);
    write_json(&dir.join("summary.json"), &summary)?;
    write_json(&dir.join("timing.json"), &timing)?;
    Ok((summary, timing))
}

/// Runs every trial of the plan (this shard's part; after what `results.jsonl` already
/// holds when resuming); writes `results.jsonl`, `plan.json`, `summary.json`,
/// `timing.json`, and the JUnit file and recordings when asked. Prints nothing.
pub fn run_batch(scenarios: &[Scenario], config: &RunConfig) -> Result<BatchOutcome, BatchError> {
    std::fs::create_dir_all(&config.out_dir).map_err(io_err(&config.out_dir))?;
    let plan = RunPlan::of(scenarios, config.shard, config.trials_only.as_deref());
    let plan_path = config.out_dir.join("plan.json");
    let results_path = config.out_dir.join("results.jsonl");

    // This shard's trials in order, as (scenario index, pipeline, trial).
    let mut row_scenario = Vec::new();
    for (index, scenario) in scenarios.iter().enumerate() {
        for &pipeline in &scenario.pipelines {
            row_scenario.push((index, pipeline));
        }
    }
    let tasks: Vec<(usize, Pipeline, u64)> = plan
        .trials()
        .into_iter()
        .enumerate()
        .filter(|(g, _)| config.shard.is_none_or(|s| s.owns(*g)))
        .map(|(_, (row, trial))| (row_scenario[row].0, row_scenario[row].1, trial))
        .collect();
    let expected: Vec<(String, Pipeline, u64)> = tasks
        .iter()
        .map(|&(s, p, t)| (scenarios[s].name.clone(), p, t))
        .collect();

    // Results go to disk and into the summary's running aggregates as they come; the run
    // holds no list of them, so memory stays flat however many trials it has.
    let mut summarizer = Summarizer::new(&plan.order());
    let mut failures = Failures::default();
    let mut done = 0usize;
    if config.resume {
        let previous = RunPlan::read(&config.out_dir)?;
        if let Some(difference) = previous.difference(&plan) {
            return Err(BatchError::Input {
                place: plan_path.display().to_string(),
                message: format!(
                    "{difference}: resume a run with the inputs and flags that started it"
                ),
            });
        }
        let previous = read_done(&results_path, &expected, true)?;
        for r in &previous {
            summarizer.add(r);
            failures.note(r, scenarios);
        }
        done = previous.len();
    } else {
        write_json(&plan_path, &plan)?;
        File::create(&results_path).map_err(io_err(&results_path))?;
    }
    let resumed_trials = done as u64;
    let file = OpenOptions::new()
        .append(true)
        .open(&results_path)
        .map_err(io_err(&results_path))?;
    let mut writer = BufWriter::new(file);
    let remaining = &tasks[done..];

    let progress = if config.progress == Progress::Bar {
        ProgressBar::with_draw_target(Some(tasks.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    let mut lines = (config.progress == Progress::Lines)
        .then(|| ProgressLines::new(tasks.len() as u64, resumed_trials));
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    progress.set_position(resumed_trials);

    let pool = worker_pool(config.jobs)?;
    type Sent = (
        usize,
        Result<(TrialResult, Vec<Result<PathBuf, String>>), InputError>,
    );
    let (sender, receiver) = std::sync::mpsc::channel::<Sent>();
    let mut write_error = None;
    let mut sampling_error: Option<InputError> = None;
    let mut recordings = Vec::new();
    let mut recording_errors = Vec::new();
    let next_task = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        let stop = &config.stop;
        let observers = |t: &Trial<'_>| observers_for(t, config);
        let next_task = &next_task;
        let run_one = move |i: usize, (s, pipeline, trial): (usize, Pipeline, u64)| {
            let started = Instant::now();
            let sent = run_trial_observed(&scenarios[s], pipeline, trial, &observers).map(
                |(mut result, files)| {
                    result.wall_time_s = started.elapsed().as_secs_f64();
                    let recording = files
                        .into_iter()
                        .map(|r| r.map_err(|e| e.to_string()))
                        .collect();
                    (result, recording)
                },
            );
            if sent.is_err() {
                stop.store(true, Ordering::Relaxed);
            }
            (i, sent)
        };
        // Workers take trials in plan order from one counter, so finished trials reach the
        // ordered writer at most `jobs` out of order: each is on disk moments after it ends
        // (a split of the list per thread would hold half the run back until the other
        // half is done, and lose it to a kill).
        scope.spawn(move || {
            pool.scope(|workers| {
                for _ in 0..config.jobs {
                    let sender = sender.clone();
                    workers.spawn(move |_| {
                        while !stop.load(Ordering::Relaxed) {
                            let i = next_task.fetch_add(1, Ordering::Relaxed);
                            let Some(&task) = remaining.get(i) else {
                                break;
                            };
                            // The receiver only hangs up after a write error; then results
                            // are moot.
                            if sender.send(run_one(i, task)).is_err() {
                                break;
                            }
                        }
                    });
                }
            });
        });
        let mut pending = BTreeMap::new();
        let mut next = 0usize;
        for (i, sent) in receiver {
            progress.inc(1);
            if let Some(lines) = lines.as_mut() {
                lines.inc(resumed_trials);
            }
            let (result, recording) = match sent {
                Ok(done) => done,
                Err(e) => {
                    sampling_error.get_or_insert(e);
                    continue;
                }
            };
            for file in recording {
                match file {
                    Ok(path) => recordings.push(path),
                    Err(e) => recording_errors.push(e),
                }
            }
            pending.insert(i, result);
            while let Some(result) = pending.remove(&next) {
                if write_error.is_none() {
                    let line = serde_json::to_string(&result).map_err(std::io::Error::other);
                    if let Err(e) = line
                        .and_then(|l| writeln!(writer, "{l}"))
                        .and_then(|()| writer.flush())
                    {
                        write_error = Some(e);
                    }
                }
                summarizer.add(&result);
                failures.note(&result, scenarios);
                next += 1;
            }
        }
    });
    progress.finish_and_clear();
    if let Some(e) = sampling_error {
        return Err(BatchError::Input {
            place: e.place,
            message: e.message,
        });
    }
    if let Some(e) = write_error {
        return Err(BatchError::Io {
            path: results_path,
            source: e,
        });
    }
    recordings.sort();
    let (summary, timing) = write_summary(
        &config.out_dir,
        &summarizer,
        tasks.len() as u64,
        config.jobs,
    )?;
    if let Some(path) = &config.junit {
        // JUnit needs every trial: read them back from the file just written.
        let results = read_done(&results_path, &expected, false)?;
        let comparison = config
            .baseline
            .as_ref()
            .map(|b| crate::compare::compare(b, &summary, JUNIT_ALPHA));
        let checks = crate::junit::RowChecks {
            comparison: comparison.as_deref(),
            alpha: JUNIT_ALPHA,
            min_success_rate: scenarios
                .iter()
                .filter_map(|s| s.min_success_rate.map(|m| (s, m)))
                .flat_map(|(s, m)| {
                    s.pipelines
                        .iter()
                        .map(move |p| ((s.name.clone(), p.name().to_string()), m))
                })
                .collect(),
        };
        let xml = crate::junit::junit_xml(&summary, &timing, &results, &checks);
        std::fs::write(path, xml).map_err(io_err(path))?;
    }
    Ok(BatchOutcome {
        summary,
        timing,
        resumed_trials,
        recordings,
        recording_errors,
        failed: failures.listed,
        failed_count: failures.count,
    })
}

/// The failed trials seen so far: the first few by name, all by count.
#[derive(Debug, Default)]
struct Failures {
    listed: Vec<FailedTrial>,
    count: u64,
}

impl Failures {
    fn note(&mut self, r: &TrialResult, scenarios: &[Scenario]) {
        if r.outcome != doorsim_runner::Outcome::Failure {
            return;
        }
        self.count += 1;
        if self.listed.len() < LISTED_FAILURES {
            let origin = scenarios
                .iter()
                .find(|s| s.name == r.scenario)
                .map_or_else(String::new, |s| s.origin.clone());
            self.listed.push(FailedTrial {
                scenario: r.scenario.clone(),
                origin,
                pipeline: r.pipeline,
                trial: r.trial,
                reason: r
                    .reason
                    .as_ref()
                    .map_or_else(|| "failure".to_string(), ToString::to_string),
            });
        }
    }
}

/// Reruns every failed trial of the run in `config.out_dir` with a recording into
/// `record.dir` (trials are deterministic, so each rerun is the trial that failed), and
/// checks that each ends as it did. Returns the recordings written.
pub fn record_failures(
    scenarios: &[Scenario],
    config: &RunConfig,
    record: RecordConfig,
) -> Result<Vec<PathBuf>, BatchError> {
    let failed: Vec<TrialResult> = read_results(&config.out_dir.join("results.jsonl"))?
        .into_iter()
        .filter(|r| r.outcome == doorsim_runner::Outcome::Failure)
        .collect();
    let config = RunConfig {
        record: Some(RecordConfig {
            trials: None,
            every: 1,
            ..record
        }),
        log_observations: None,
        bag: None,
        ..config.clone()
    };
    let pool = worker_pool(config.jobs)?;
    let observers = |t: &Trial<'_>| observers_for(t, &config);
    let reruns: Vec<Result<Vec<PathBuf>, BatchError>> = pool.install(|| {
        use rayon::prelude::*;
        failed
            .par_iter()
            .map(|r| rerun_recorded(scenarios, r, &observers))
            .collect()
    });
    let mut paths = Vec::new();
    for rerun in reruns {
        paths.extend(rerun?);
    }
    paths.sort();
    Ok(paths)
}

/// Reruns the trial behind `original` with `observers`; a different ending is a
/// determinism failure, reported as an error.
fn rerun_recorded(
    scenarios: &[Scenario],
    original: &TrialResult,
    observers: &ObserverFactory<'_>,
) -> Result<Vec<PathBuf>, BatchError> {
    let place = format!(
        "{} {} trial {}",
        original.scenario,
        original.pipeline.name(),
        original.trial
    );
    let scenario = scenarios
        .iter()
        .find(|s| s.name == original.scenario)
        .ok_or_else(|| BatchError::Input {
            place: place.clone(),
            message: "is not among the inputs".into(),
        })?;
    let (again, files) = run_trial_observed(scenario, original.pipeline, original.trial, observers)
        .map_err(|e| BatchError::Input {
            place: e.place,
            message: e.message,
        })?;
    if again.reason != original.reason || again.time_s != original.time_s {
        return Err(BatchError::Input {
            place,
            message: format!(
                "rerun ended as {:?} at {} s, not {:?} at {} s as in results.jsonl: were the inputs or flags changed?",
                again.reason, again.time_s, original.reason, original.time_s
            ),
        });
    }
    files
        .into_iter()
        .map(|f| {
            f.map_err(|e| BatchError::Io {
                path: PathBuf::from(&place),
                source: std::io::Error::other(e.to_string()),
            })
        })
        .collect()
}

/// The stdout report of a run.
pub fn report(outcome: &BatchOutcome, out_dir: &Path) -> String {
    let s = &outcome.summary;
    let mut text = format!(
        "{}\n{} {}; results in {}/results.jsonl, summary in {}/summary.json\n",
        table(&s.scenarios, Some(&outcome.timing)),
        s.total_trials,
        if s.total_trials == 1 {
            "trial"
        } else {
            "trials"
        },
        out_dir.display(),
        out_dir.display()
    );
    if outcome.resumed_trials > 0 {
        text.push_str(&format!(
            "resumed: {} {} already done\n",
            outcome.resumed_trials,
            if outcome.resumed_trials == 1 {
                "trial was"
            } else {
                "trials were"
            }
        ));
    }
    text.push_str(&files_written(&outcome.recordings));
    for e in &outcome.recording_errors {
        text.push_str(&format!("warning: recording not written: {e}\n"));
    }
    if !s.complete {
        text.push_str(&format!(
            "interrupted: {} of {} trials done\n",
            s.total_trials, s.planned_trials
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parsing_names_the_problem() {
        assert_eq!(Shard::parse("1/4"), Ok(Shard { index: 1, count: 4 }));
        assert!(Shard::parse("4/4").unwrap_err().contains("0 ≤ I < N"));
        assert!(Shard::parse("a/4").unwrap_err().contains("'a'"));
        assert!(Shard::parse("3").unwrap_err().contains("I/N"));
    }

    #[test]
    fn shards_partition_the_trial_list() {
        let shards: Vec<Shard> = (0..3).map(|index| Shard { index, count: 3 }).collect();
        for g in 0..30 {
            assert_eq!(shards.iter().filter(|s| s.owns(g)).count(), 1);
        }
    }
}
