//! Scenario files and suites, the trial runner that wires `sim`, `perception` and
//! `control` together, scoring, reports, and the `doorsim` command line.

pub mod batch;
pub mod bench;
pub mod camera;
pub mod cli;
pub mod compare;
pub mod dist;
pub mod error;
pub mod junit;
pub mod laser_eval;
pub mod merge;
pub mod presets;
pub mod record;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod scene;
pub mod schema;
pub mod snapshot;
pub mod suite;

pub use error::InputError;
