//! `doorsim merge`: joins the output folders of the shards of one run into the folder the
//! unsharded run would have written (same `results.jsonl`, same `summary.json`).

use crate::batch::{BatchError, RunPlan, read_done, write_summary};
use crate::report::{RunSummary, RunTiming, Summarizer};
use doorsim_runner::TrialResult;
use doorsim_stack::Pipeline;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Merges shard folders `dirs` into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(RunSummary, RunTiming), BatchError> {
    let input = |place: &Path, message: String| BatchError::Input {
        place: place.display().to_string(),
        message,
    };
    let Some(first_dir) = dirs.first() else {
        return Err(input(
            Path::new("merge"),
            "needs at least one folder".into(),
        ));
    };
    let plans: Vec<RunPlan> = dirs
        .iter()
        .map(|d| RunPlan::read(d))
        .collect::<Result<_, _>>()?;
    let count = plans[0].shard.map_or(1, |s| s.count);
    let mut by_index: Vec<Option<usize>> = vec![None; count as usize];
    for (k, (plan, dir)) in plans.iter().zip(dirs).enumerate() {
        if plan.rows != plans[0].rows {
            let same_shard = RunPlan {
                shard: plans[0].shard,
                ..plan.clone()
            };
            let difference = plans[0]
                .difference(&same_shard)
                .unwrap_or_else(|| "its rows differ".into())
                .replace("in this command", "here")
                .replace("in plan.json", &format!("in {}", first_dir.display()));
            return Err(input(
                dir,
                format!(
                    "holds another run than {}: {difference}",
                    first_dir.display()
                ),
            ));
        }
        let shard = plan.shard.map_or((0, 1), |s| (s.index, s.count));
        if shard.1 != count {
            return Err(input(
                dir,
                format!(
                    "is shard {}/{}, the others are of {count}",
                    shard.0, shard.1
                ),
            ));
        }
        let slot = &mut by_index[shard.0 as usize];
        if let Some(other) = slot {
            return Err(input(
                dir,
                format!(
                    "is shard {}/{count} again (also {})",
                    shard.0,
                    dirs[*other].display()
                ),
            ));
        }
        *slot = Some(k);
    }
    if let Some(missing) = by_index.iter().position(Option::is_none) {
        return Err(input(
            first_dir,
            format!("shard {missing}/{count} is missing from the folders given"),
        ));
    }
    let plan = RunPlan {
        shard: None,
        ..plans[0].clone()
    };
    let all: Vec<(String, Pipeline, u64)> = plan
        .trials()
        .into_iter()
        .map(|(row, t)| (plan.rows[row].name.clone(), plan.rows[row].pipeline, t))
        .collect();
    let mut shards: Vec<std::vec::IntoIter<TrialResult>> = Vec::with_capacity(count as usize);
    let mut jobs = 0;
    for (index, k) in by_index.iter().enumerate() {
        let dir = &dirs[k.unwrap_or(0)];
        let expected: Vec<(String, Pipeline, u64)> = all
            .iter()
            .enumerate()
            .filter(|(g, _)| *g as u64 % count == index as u64)
            .map(|(_, e)| e.clone())
            .collect();
        let results = read_done(&dir.join("results.jsonl"), &expected, false)?;
        if results.len() != expected.len() {
            return Err(input(
                dir,
                format!(
                    "shard {index}/{count} has {} of its {} trials; finish it with --resume first",
                    results.len(),
                    expected.len()
                ),
            ));
        }
        if let Ok(text) = std::fs::read_to_string(dir.join("timing.json"))
            && let Ok(t) = serde_json::from_str::<RunTiming>(&text)
        {
            jobs += t.jobs;
        }
        shards.push(results.into_iter());
    }
    let mut merged = Vec::with_capacity(all.len());
    for g in 0..all.len() {
        if let Some(r) = shards[g % count as usize].next() {
            merged.push(r);
        }
    }
    std::fs::create_dir_all(out).map_err(|source| BatchError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let results_path = out.join("results.jsonl");
    let mut file =
        std::io::BufWriter::new(std::fs::File::create(&results_path).map_err(|source| {
            BatchError::Io {
                path: results_path.clone(),
                source,
            }
        })?);
    for r in &merged {
        let line = serde_json::to_string(r).map_err(std::io::Error::other);
        line.and_then(|l| writeln!(file, "{l}"))
            .map_err(|source| BatchError::Io {
                path: results_path.clone(),
                source,
            })?;
    }
    file.flush().map_err(|source| BatchError::Io {
        path: results_path.clone(),
        source,
    })?;
    let plan_json = serde_json::to_string_pretty(&plan).map_err(|e| BatchError::Io {
        path: out.join("plan.json"),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(out.join("plan.json"), plan_json + "\n").map_err(|source| BatchError::Io {
        path: out.join("plan.json"),
        source,
    })?;
    let mut summarizer = Summarizer::new(&plan.order());
    merged.iter().for_each(|r| summarizer.add(r));
    write_summary(out, &summarizer, all.len() as u64, jobs)
}
