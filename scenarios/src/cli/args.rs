//! The command line as clap sees it: one arguments struct per command.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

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
    /// Write a run's HTML report (report.html and report/*.png in the run folder): success
    /// with Wilson intervals, failures by reason and stage, success against each sampled
    /// parameter, clearance and deviation distributions, links to recordings.
    Report(ReportArgs),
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
    /// Train a detector on data the renderer makes.
    Train {
        /// Which detector.
        #[command(subcommand)]
        what: TrainCommand,
    },
    /// Measure LiDAR, physics and whole-trial speed.
    Bench(BenchArgs),
    /// Run a robot stack offline on an observation log (from `run --log-observations` or
    /// a robot): print a summary, write its commands, stages and estimates as JSON Lines.
    Replay(ReplayArgs),
    /// Turn other tools' files into scenarios.
    Import {
        /// What to import.
        #[command(subcommand)]
        what: ImportCommand,
    },
}

/// `doorsim import` sources.
#[derive(Debug, Subcommand)]
pub enum ImportCommand {
    /// A ROS occupancy grid (nav2 map server `map.yaml` + PGM/PNG) as the walls of a
    /// scenario, the doors, robot and task from a TOML of your own.
    Map(ImportMapArgs),
}

/// Arguments of `doorsim import map`.
#[derive(Debug, clap::Args)]
pub struct ImportMapArgs {
    /// The map server's YAML (image, resolution, origin, negate, occupied_thresh, mode).
    pub map: PathBuf,
    /// The rest of the scenario, copied as written: [[doors]] (their openings are cleared
    /// in the map), [robot], [task], pipelines, camera… — any scenario keys but walls.
    #[arg(long = "with", value_name = "SCENARIO_PART.toml")]
    pub with: PathBuf,
    /// Where to write the scenario (default: stdout).
    #[arg(long, value_name = "SCENARIO.toml")]
    pub out: Option<PathBuf>,
    /// Also put a fully open door of this preset in every gap of door width (0.6–1.3 m)
    /// in a straight wall of the map, ids G1, G2, … (e.g. `--detect-doors private_home`)
    #[arg(long, value_name = "PRESET")]
    pub detect_doors: Option<String>,
}

/// Arguments of `doorsim run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario files, folders, suite files or built-in suite names.
    pub inputs: Vec<String>,
    /// Trials per scenario, replacing each file's count.
    #[arg(long)]
    pub trials: Option<u64>,
    /// Seed, replacing each file's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Output folder for results.jsonl, summary.json, timing.json and plan.json.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only these pipelines (comma-separated): oracle, dead-reckoning, laser,
    /// laser-cnn, laser-pointnet, depth (needs a level scenario camera), vdt, playbot or
    /// rgbd (need a scenario camera), or python:MODULE:CLASS.
    #[arg(long, value_name = "P,Q", value_delimiter = ',')]
    pub pipeline: Option<Vec<String>>,
    /// Run only the scenarios of these names (comma-separated), e.g. one of a suite.
    #[arg(long, value_name = "NAME,NAME", value_delimiter = ',')]
    pub scenario: Option<Vec<String>>,
    /// Run only these trial indices of each scenario (comma-separated), with their original
    /// seeds: `--trial 417` reruns trial 417 exactly.
    #[arg(
        long,
        visible_alias = "trial",
        value_name = "3,17",
        value_delimiter = ','
    )]
    pub trials_only: Option<Vec<u64>>,
    /// After the run, rerun every failed trial with a recording (into --record DIR, or
    /// OUT/recordings): trials are deterministic, so each recording is the failure.
    #[arg(long)]
    pub record_failures: bool,
    /// Run only shard I of N (0-based) of the trial list; join shards with `doorsim merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Continue the interrupted run in this folder (same inputs and flags).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Write a Rerun recording (.rrd) of every trial into this folder.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Record only these trial indices (comma-separated); implies --record DIR/recordings
    /// when --record is not given.
    #[arg(long, value_name = "0,5,17", value_delimiter = ',')]
    pub record_trials: Option<Vec<u64>>,
    /// Record only every N-th trial (trial indices divisible by N); implies --record
    /// DIR/recordings when --record is not given.
    #[arg(long, value_name = "N")]
    pub record_every: Option<u64>,
    /// Log sensor data into recordings every K-th control tick.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub record_decimate: u32,
    /// Also write JUnit XML: one testcase per scenario × pipeline, failing when the row is
    /// significantly worse than --baseline or below its min_success_rate; trials as
    /// properties.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Compare the run with this baseline summary.json (as `doorsim compare` does at α =
    /// 0.05) after it ends: print the comparison, mark JUnit rows, exit 1 on a regression.
    #[arg(long, value_name = "SUMMARY")]
    pub baseline: Option<PathBuf>,
    /// Write each trial's observations and commands as an observation log (`.obslog`)
    /// into this folder, for `doorsim replay`.
    #[arg(long, value_name = "DIR")]
    pub log_observations: Option<PathBuf>,
    /// Write each trial as a ROS 2 bag (MCAP, CDR: /scan, /odom, /tf, /tf_static, /camera/*,
    /// /cmd_vel, /ground_truth/*) into this folder, one `.mcap` per trial
    #[arg(long, value_name = "DIR")]
    pub bag: Option<PathBuf>,
    /// Overwrite the run already in the --out folder (without it, doorsim refuses)
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `doorsim compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Baseline summary.json, or a run folder holding one.
    pub baseline: PathBuf,
    /// Current summary.json, or a run folder holding one.
    pub current: PathBuf,
    /// Significance level of the one-sided tests.
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
}

/// Arguments of `doorsim merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shard folders (every shard of the run, each once).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `doorsim validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Files, folders or suite files.
    #[arg(required = true)]
    pub files: Vec<String>,
}

/// Arguments of `doorsim snapshot`.
#[derive(Debug, clap::Args)]
pub struct SnapshotArgs {
    /// One scenario file (or a built-in suite with --scenario).
    pub scenario: String,
    /// Pick this scenario by name when the input holds several.
    #[arg(long = "scenario")]
    pub name: Option<String>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Trial index.
    #[arg(long, default_value_t = 0)]
    pub trial: u64,
    /// Simulated time to stop at, seconds.
    #[arg(long, default_value_t = 0.0)]
    pub time: f64,
    /// Pipeline driving the robot until then.
    #[arg(long, default_value = "oracle")]
    pub pipeline: String,
    /// Also render a camera on a Playbot-like pan-tilt head: kinect_v1, bumblebee,
    /// lens_6mm or azure_kinect_wfov (`doorsim list` describes each), or `scenario` for the
    /// scenario's own `[camera]` with its calibration error (writes gray.png,
    /// depth_mm.png, depth_m.npy, camera truth).
    #[arg(long)]
    pub camera: Option<String>,
    /// Pan angle of the head, degrees (left positive) [default: 0 or the scenario's].
    #[arg(long, allow_negative_numbers = true)]
    pub pan_deg: Option<f64>,
    /// Tilt angle of the head, degrees (down positive) [default: 0 or the scenario's].
    #[arg(long, allow_negative_numbers = true)]
    pub tilt_deg: Option<f64>,
    /// Graphics backend: auto, gl or vulkan.
    #[arg(long, default_value = "auto")]
    pub backend: String,
    /// Camera noise model: none or kinect_v1 (grey read and shot noise, depth noise
    /// growing with z², no return at grazing incidence or on metal, flying pixels at
    /// edges) [default: none or the scenario's].
    #[arg(long)]
    pub camera_noise: Option<String>,
    /// Exposure: a gain (1 = nominal) or `auto` [default: 1 or the scenario's].
    #[arg(long, allow_hyphen_values = true)]
    pub exposure: Option<String>,
}

/// Detectors `doorsim train` trains.
#[derive(Debug, clap::Subcommand)]
pub enum TrainCommand {
    /// Seed 002 §4.1's handle detector: a boosted cascade of Haar-like features (Viola and
    /// Jones) on lever-handle crops rendered under varied rotation, illumination and
    /// contrast, then scored on held-out frames (handle_report.json and .md beside the model).
    Handle(TrainHandleArgs),
    /// Seed 000 §5.3's 1D-CNN on histogram features of LaserDoors-like scans drawn with
    /// another seed than `eval laser`'s (MSE, AdamW, 60/20/20 split); writes the model
    /// (safetensors, its training record in the header), MODEL.csv (loss per epoch) and
    /// MODEL.png (the loss curves).
    Laser(TrainLaserArgs),
}

/// Arguments of `doorsim train laser`.
#[derive(Debug, clap::Args)]
pub struct TrainLaserArgs {
    /// Suite file whose generator draws the samples (`[eval]` settings, `[[door]]`
    /// types; e.g. assets/laserdoors_approach.toml); default: the built-in catalogue.
    pub suite: Option<PathBuf>,
    /// The network: cnn (seed 000 §5.3.2), pointnet (§5.2) or unsupervised (§5.3.4).
    #[arg(long, default_value = "cnn")]
    pub model: String,
    /// The model file to write (default: assets/models/laser_{model}.safetensors, the
    /// committed model's place).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Samples drawn from the LaserDoors-like generator, all splits.
    #[arg(long, default_value_t = 30_000)]
    pub samples: usize,
    /// Seed of the drawn samples (`eval laser` uses 0: train on another).
    #[arg(long, default_value_t = 1)]
    pub data_seed: u64,
    /// Door family left out of training (public, private or flush), for a
    /// generalisation row.
    #[arg(long)]
    pub exclude_class: Option<String>,
    /// Passes over the training split.
    #[arg(long, default_value_t = 30)]
    pub epochs: usize,
    /// Every epoch after the first trains on as many freshly drawn samples (indices from
    /// --samples on) instead of the training split again (cnn and pointnet).
    #[arg(long)]
    pub fresh_samples: bool,
    /// Train on a `doorsim dataset laser` file (JSON Lines; a robot's own labelled scans
    /// in the same fields work too) instead of drawing samples; --samples and
    /// --data-seed then do not apply.
    #[arg(long, value_name = "FILE", conflicts_with = "fresh_samples")]
    pub data: Option<PathBuf>,
    /// Start from this model's weights (same family and sizes) instead of fresh ones:
    /// more epochs on a model, or fine-tuning it on --data.
    #[arg(long, value_name = "MODEL")]
    pub init: Option<PathBuf>,
    /// Examples per optimiser step.
    #[arg(long, default_value_t = 64)]
    pub batch_size: usize,
    /// AdamW's initial step size (cosine decay to a twentieth).
    #[arg(long, default_value_t = 1e-3)]
    pub learning_rate: f64,
    /// Seed of the split, the batch order and the initial weights.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
}

/// Arguments of `doorsim train handle`.
#[derive(Debug, clap::Args)]
pub struct TrainHandleArgs {
    /// The model file to write (JSON).
    #[arg(long, default_value = "assets/models/handle_cascade.json")]
    pub out: PathBuf,
    /// Built-in scenario whose doors are rendered.
    #[arg(long, default_value = "seed002_playbot")]
    pub scenario: String,
    /// Training frames; each gives a crop and its mirror image (1,500 positives at 750).
    #[arg(long, default_value_t = 750)]
    pub frames: usize,
    /// Held-out frames the trained cascade is scored on.
    #[arg(long, default_value_t = 200)]
    pub test_frames: usize,
    /// Stages at most.
    #[arg(long, default_value_t = 14)]
    pub stages: usize,
    /// Seed of the rendered views and of training.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
}

/// Arguments of `doorsim bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Also write the figures as JSON here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Iterations of the LiDAR and physics loops.
    #[arg(long, default_value_t = 20_000)]
    pub iterations: u32,
}

/// Arguments of `doorsim report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The run folder (holding results.jsonl and summary.json).
    pub dir: PathBuf,
}

/// Arguments of `doorsim replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The observation log (`.obslog`) or a ROS 2 bag (`.mcap`) doorsim wrote.
    pub log: PathBuf,
    /// Run this pipeline's stack instead of the one that made the log.
    #[arg(long)]
    pub pipeline: Option<String>,
    /// Write each replayed tick (commands, stage, estimate, whether it matches the log)
    /// as JSON Lines here.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// A bag's `sensor_msgs/msg/LaserScan` topic [default: /scan]
    #[arg(long, value_name = "TOPIC")]
    pub scan_topic: Option<String>,
    /// A bag's `nav_msgs/msg/Odometry` topic, one control tick per message [default: /odom]
    #[arg(long, value_name = "TOPIC")]
    pub odom_topic: Option<String>,
    /// A bag's `sensor_msgs/msg/Image` (mono8) topic; its `camera_info` is the sibling
    /// topic [default: /camera/image_raw]
    #[arg(long, value_name = "TOPIC")]
    pub camera_topic: Option<String>,
    /// A bag's `geometry_msgs/msg/Twist` topic of the commands to compare with
    /// [default: /cmd_vel]
    #[arg(long, value_name = "TOPIC")]
    pub cmd_vel_topic: Option<String>,
    /// For a bag from another recorder (no `doorsim` record): the scenario whose task
    /// door, goal, robot and first pipeline (or --pipeline) the stack is given
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: Option<PathBuf>,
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
    /// Seed 001 §4's 150 traversals: run the built-in `seed001` suite (or read a run of
    /// it with --from) and tally safe passages, trials closer than the 6 cm safety
    /// distance, passes within 5 cm of the centre, success with Wilson 95 % intervals and
    /// failures per stage, per pipeline and scenario, beside the paper's figures
    /// (seed001_report.md and .json in --out).
    Seed001(EvalSuiteArgs),
    /// Seed 002 §5's door opening: run the built-in `seed002` suite (or read a run of it
    /// with --from) and tally per stage — door localised at the unlatch, handle turned at
    /// the first try, opened without a retry, passages — per pipeline and scenario, beside
    /// the paper's figures (seed002_report.md and .json in --out).
    Seed002(EvalSuiteArgs),
    /// Seed 003 in the loop: run the built-in `seed003` suite (or read a run of it with
    /// --from) — a TurtleBot with a Kinect before open, semi-open and closed doors and
    /// stairs — and tally passages, right outcomes (through, `door_closed`,
    /// `stairs_ahead`), collisions and the door estimate's error as the pass began
    /// (seed003_report.md and .json in --out).
    Seed003(EvalSuiteArgs),
    /// Seed 003 §4: doors (open, semi-open, closed) and stairs in rendered Kinect-v1 depth
    /// frames at 0° and 45°, recognised from clouds of 3D edge points; Tables 2–5 beside
    /// the paper's (rgbd_report.md and .json, frames.csv in --out).
    Rgbd(EvalRgbdArgs),
}

/// Arguments of `doorsim eval rgbd`.
#[derive(Debug, clap::Args)]
pub struct EvalRgbdArgs {
    /// Output folder.
    #[arg(long, default_value = "doorsim-eval-rgbd")]
    pub out: PathBuf,
    /// Frames per class and angle (the paper's 5000).
    #[arg(long, default_value_t = 5000)]
    pub frames: usize,
    /// Seed of the scenes.
    #[arg(long, default_value_t = 3)]
    pub seed: u64,
    /// Half-width of the Narrow Down Filter's box, metres (Table 1: 0.6).
    #[arg(long, default_value_t = 0.6)]
    pub box_half_width_m: f64,
    /// Graphics backend: auto, gl or vulkan.
    #[arg(long, default_value = "auto")]
    pub backend: String,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
}

/// Arguments of `doorsim eval seed001`, `eval seed002` and `eval seed003`: a seed's
/// built-in suite run
/// (or read back) and reported.
#[derive(Debug, clap::Args)]
pub struct EvalSuiteArgs {
    /// Read the trial results of this run folder (its results.jsonl) instead of running
    /// the suite.
    #[arg(long, value_name = "DIR")]
    pub from: Option<PathBuf>,
    /// Output folder: the run's files and the report [default: doorsim-eval-<suite>, or
    /// the --from folder].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Trials per scenario, replacing each file's count (seed001: 40, 35, 25, 30, 10,
    /// 10; seed002: 25; seed003: 20).
    #[arg(long)]
    pub trials: Option<u64>,
    /// Only these scenarios of the suite (comma-separated), e.g. seed001_short_range.
    #[arg(long, value_name = "NAME,NAME", value_delimiter = ',')]
    pub scenario: Option<Vec<String>>,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Overwrite a run already in the --out folder.
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `doorsim eval laser`.
#[derive(Debug, clap::Args)]
pub struct EvalLaserArgs {
    /// Suite file (`[eval]` settings and `[[door]]` types); default: the built-in
    /// 24-door catalogue.
    pub suite: Option<PathBuf>,
    /// Output folder for report.json, report.md, samples.csv, histograms (CSV, PNG).
    #[arg(long, default_value = "doorsim-eval")]
    pub out: PathBuf,
    /// Samples, replacing the suite's count (default 5000).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed, replacing the suite's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Detector: heuristic (seed 000 §5.1), pointnet (§5.2) or cnn (§5.3) — the learned
    /// ones the committed model or --model — or all (each on the same samples, with
    /// Table 5 side by side).
    #[arg(long, default_value = "heuristic")]
    pub detector: String,
    /// A trained model file for a single learned detector (default: the committed one).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
}

/// Arguments of `doorsim eval depth`.
#[derive(Debug, clap::Args)]
pub struct EvalDepthArgs {
    /// Suite file; default: the built-in 24-door catalogue.
    pub suite: Option<PathBuf>,
    /// Output folder for depth_report.json and depth_report.md.
    #[arg(long, default_value = "doorsim-eval-depth")]
    pub out: PathBuf,
    /// Samples (default 576: every door type at each side, state and position once; a
    /// multiple of 576 keeps the protocol balanced).
    #[arg(long, default_value_t = 576)]
    pub samples: usize,
    /// Seed, replacing the suite's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Height of the level depth camera, metres (below the 2.05 m door height).
    #[arg(long, default_value_t = 0.8)]
    pub camera_height_m: f64,
    /// Depth camera: azure_kinect_wfov (seed 000 §6's, 120°) or kinect_v1 (62°).
    #[arg(long, default_value = "azure_kinect_wfov")]
    pub camera: String,
    /// Graphics backend: auto, gl or vulkan.
    #[arg(long, default_value = "auto")]
    pub backend: String,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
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
    pub suite: Option<PathBuf>,
    /// Output file (JSON Lines).
    #[arg(long)]
    pub out: PathBuf,
    /// Samples to write.
    #[arg(long, default_value_t = 100_000)]
    pub samples: usize,
    /// Seed, replacing the suite's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn snapshot_help_names_every_camera_preset() {
        let mut cli = Cli::command();
        let help = cli
            .find_subcommand_mut("snapshot")
            .map(|c| c.render_long_help().to_string())
            .unwrap_or_default();
        for (name, _, _) in doorsim_camera::CAMERA_PRESETS {
            assert!(help.contains(name), "snapshot --help does not name {name}");
        }
    }
}
