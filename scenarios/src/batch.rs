//! Running many trials in parallel with results streamed to disk in a fixed order.

use crate::report::{RunSummary, summarize, table};
use crate::runner::{TrialResult, run_trial};
use crate::scenario::{Pipeline, Scenario};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A validated run configuration.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Worker threads.
    pub jobs: usize,
    /// Output folder for `results.jsonl` and `summary.json`.
    pub out_dir: PathBuf,
    /// Replaces every scenario's trial count.
    pub trials: Option<u64>,
    /// Replaces every scenario's seed.
    pub seed: Option<u64>,
    /// Runs only this pipeline.
    pub pipeline: Option<Pipeline>,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// Failure to write outputs.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// An output file could not be written.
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
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> BatchError + '_ {
    move |source| BatchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Applies the run-wide overrides to the scenarios.
pub fn apply_overrides(scenarios: &mut [Scenario], config: &RunConfig) {
    for s in scenarios {
        if let Some(t) = config.trials {
            s.trials = t;
        }
        if let Some(seed) = config.seed {
            s.seed = seed;
        }
        if let Some(p) = config.pipeline {
            s.pipelines = vec![p];
        }
    }
}

/// Runs every trial of every scenario × pipeline; writes `results.jsonl` (one line per trial,
/// in scenario/pipeline/trial order, each flushed as soon as it and all before it are done)
/// and `summary.json`. Returns the summary and prints nothing.
pub fn run_batch(scenarios: &[Scenario], config: &RunConfig) -> Result<RunSummary, BatchError> {
    std::fs::create_dir_all(&config.out_dir).map_err(io_err(&config.out_dir))?;
    let results_path = config.out_dir.join("results.jsonl");
    let mut writer = BufWriter::new(File::create(&results_path).map_err(io_err(&results_path))?);

    let mut order = Vec::new();
    let mut tasks = Vec::new();
    for (index, scenario) in scenarios.iter().enumerate() {
        for &pipeline in &scenario.pipelines {
            order.push((scenario.name.clone(), pipeline));
            tasks.extend((0..scenario.trials).map(|trial| (index, pipeline, trial)));
        }
    }
    let progress = if config.progress {
        ProgressBar::with_draw_target(Some(tasks.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.jobs)
        .build()
        .map_err(|e| BatchError::Pool {
            jobs: config.jobs,
            message: e.to_string(),
        })?;
    let (sender, receiver) = std::sync::mpsc::channel::<(usize, TrialResult)>();
    let mut results = Vec::with_capacity(tasks.len());
    let mut write_error = None;
    std::thread::scope(|scope| {
        let tasks = &tasks;
        scope.spawn(move || {
            pool.install(|| {
                tasks.par_iter().enumerate().for_each_with(
                    sender,
                    |sender, (i, &(s, pipeline, trial))| {
                        let started = Instant::now();
                        let mut result = run_trial(&scenarios[s], pipeline, trial);
                        result.wall_time_s = started.elapsed().as_secs_f64();
                        // The receiver only hangs up after a write error; then results are moot.
                        let _ = sender.send((i, result));
                    },
                );
            });
        });
        let mut pending = BTreeMap::new();
        let mut next = 0usize;
        for (i, result) in receiver {
            progress.inc(1);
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
                results.push(result);
                next += 1;
            }
        }
    });
    progress.finish_and_clear();
    if let Some(e) = write_error {
        return Err(BatchError::Io {
            path: results_path,
            source: e,
        });
    }

    let summary = RunSummary {
        doorsim_version: env!("CARGO_PKG_VERSION").to_string(),
        jobs: config.jobs,
        total_trials: results.len() as u64,
        scenarios: summarize(&order, &results),
    };
    let summary_path = config.out_dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).map_err(|e| BatchError::Io {
        path: summary_path.clone(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(&summary_path, json + "\n").map_err(io_err(&summary_path))?;
    Ok(summary)
}

/// The stdout report of a run.
pub fn report(summary: &RunSummary, out_dir: &Path) -> String {
    format!(
        "{}\n{} trials; results in {}/results.jsonl, summary in {}/summary.json\n",
        table(&summary.scenarios),
        summary.total_trials,
        out_dir.display(),
        out_dir.display()
    )
}
