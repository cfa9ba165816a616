//! End-to-end tests: the real `doorsim` binary on temporary folders, one test binary
//! with a module per area.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod arm;
mod bag;
mod camera;
mod fuzz;
mod import;
mod laser;
mod python;
mod record;
mod replay;
mod rgbd;
mod run;
mod scale;
mod seed001;

pub use std::path::{Path, PathBuf};
pub use std::process::{Command, Output};

/// Runs the `doorsim` binary with `args`.
pub fn doorsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_doorsim"))
        .args(args)
        .output()
        .expect("doorsim binary runs")
}

/// A file under `tests/fixtures`.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures")
        .join(name)
}

/// The command's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `summary.json` of a run folder, parsed.
pub fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json parses")
}

/// A smoke scenario file's path, as a string.
pub fn smoke(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("suites/smoke")
        .join(name)
        .display()
        .to_string()
}

/// results.jsonl of a run folder, one value per line.
pub fn results(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("results.jsonl"))
        .expect("results.jsonl written")
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// results.jsonl with the wall-clock field removed from every line.
pub fn results_without_wall_time(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("results.jsonl"))
        .expect("results.jsonl written")
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            v.as_object_mut().map(|o| o.remove("wall_time_s"));
            v
        })
        .collect()
}
