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
    ObservationLogger, ObserverError, Trial, TrialObserver, TrialResult, run_trial_observed,
};
use doorsim_scenario::{InputError, Pipeline, Scenario};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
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

/// The observers `config` asks for on trial `t`: its recording and observation log.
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
    out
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
    /// Runs only this pipeline.
    pub pipeline: Option<Pipeline>,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
    /// Run only this shard of the trial list.
    pub shard: Option<Shard>,
    /// Continue the run already in `out_dir`.
    pub resume: bool,
    /// Record trials as Rerun `.rrd` files.
    pub record: Option<RecordConfig>,
    /// Write each trial's observation log (`.obslog`) into this folder.
    pub log_observations: Option<PathBuf>,
    /// Also write JUnit XML here.
    pub junit: Option<PathBuf>,
    /// Set from outside (Ctrl-C) to stop starting new trials.
    pub stop: Arc<AtomicBool>,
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
}

impl RunPlan {
    /// The plan of `scenarios` (after overrides), for `shard`.
    pub fn of(scenarios: &[Scenario], shard: Option<Shard>) -> Self {
        let rows: Vec<PlanRow> = scenarios
            .iter()
            .flat_map(|s| {
                s.pipelines.iter().map(|&pipeline| PlanRow {
                    name: s.name.clone(),
                    pipeline,
                    trials: s.trials,
                    seed: s.seed,
                })
            })
            .collect();
        Self {
            doorsim_version: env!("CARGO_PKG_VERSION").to_string(),
            total_trials: rows.iter().map(|r| r.trials).sum(),
            rows,
            shard,
        }
    }

    /// Every trial of the full list in order: (row index, trial index).
    pub fn trials(&self) -> Vec<(usize, u64)> {
        self.rows
            .iter()
            .enumerate()
            .flat_map(|(row, r)| (0..r.trials).map(move |t| (row, t)))
            .collect()
    }

    /// The (scenario, pipeline) order of the rows.
    pub fn order(&self) -> Vec<(String, Pipeline)> {
        self.rows
            .iter()
            .map(|r| (r.name.clone(), r.pipeline))
            .collect()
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

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> BatchError + '_ {
    move |source| BatchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Applies the run-wide overrides to the scenarios; a `--pipeline depth` on a scenario
/// without a level camera is refused, naming the scenario.
pub fn apply_overrides(
    scenarios: &mut [Scenario],
    config: &RunConfig,
) -> Result<(), doorsim_scenario::InputError> {
    for s in scenarios {
        if let Some(t) = config.trials {
            s.trials = t;
        }
        if let Some(seed) = config.seed {
            s.seed = seed;
        }
        if let Some(p) = config.pipeline {
            s.check_sensors(p).map_err(|m| {
                doorsim_scenario::InputError::new(
                    "--pipeline",
                    format!("scenario {} ({}): {m}", s.name, s.origin),
                )
            })?;
            s.pipelines = vec![p];
        }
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
    let plan = RunPlan::of(scenarios, config.shard);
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
    let mut done = 0usize;
    if config.resume {
        let previous = RunPlan::read(&config.out_dir)?;
        if previous.rows != plan.rows || previous.shard != plan.shard {
            return Err(BatchError::Input {
                place: plan_path.display().to_string(),
                message: "the run in this folder has other scenarios, trials, seeds, pipelines or shard than this command; resume it with the same inputs and flags".into(),
            });
        }
        let previous = read_done(&results_path, &expected, true)?;
        previous.iter().for_each(|r| summarizer.add(r));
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

    let progress = if config.progress {
        ProgressBar::with_draw_target(Some(tasks.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    progress.set_position(resumed_trials);

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.jobs)
        .build()
        .map_err(|e| BatchError::Pool {
            jobs: config.jobs,
            message: e.to_string(),
        })?;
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
        let xml = crate::junit::junit_xml(&plan.order(), &results);
        std::fs::write(path, xml).map_err(io_err(path))?;
    }
    Ok(BatchOutcome {
        summary,
        timing,
        resumed_trials,
        recordings,
        recording_errors,
    })
}

/// The stdout report of a run.
pub fn report(outcome: &BatchOutcome, out_dir: &Path) -> String {
    let s = &outcome.summary;
    let mut text = format!(
        "{}\n{} trials; results in {}/results.jsonl, summary in {}/summary.json\n",
        table(&s.scenarios, Some(&outcome.timing)),
        s.total_trials,
        out_dir.display(),
        out_dir.display()
    );
    if outcome.resumed_trials > 0 {
        text.push_str(&format!(
            "resumed: {} trials were already done\n",
            outcome.resumed_trials
        ));
    }
    if !outcome.recordings.is_empty() {
        text.push_str(&format!(
            "{} recordings (open with `rerun FILE.rrd`), e.g. {}\n",
            outcome.recordings.len(),
            outcome.recordings[0].display()
        ));
    }
    for e in &outcome.recording_errors {
        text.push_str(&format!("warning: recording not written: {e}\n"));
    }
    if !s.complete {
        text.push_str(&format!(
            "interrupted: {} of {} trials done; continue with `doorsim run ... --resume {}`\n",
            s.total_trials,
            s.planned_trials,
            out_dir.display()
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
