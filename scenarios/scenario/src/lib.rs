//! Scenario files: the TOML schema, per-section validation (errors name file:line:column
//! or the field path), distributions, presets embedded from `assets/`, built-in suites,
//! the rendered scene and the camera, and per-trial sampling from seeded streams.

pub mod camera;
pub mod check;
pub mod dist;
pub mod error;
pub mod faults;
pub mod import_map;
pub mod presets;
pub mod scenario;
pub mod scene;
pub mod schema;
mod sections;
pub mod suite;
mod world_checks;

pub use error::InputError;
pub use scenario::{
    DoorTemplate, MAX_TRIALS, Pipeline, Scenario, SonarConfig, Stream, Task, TrialSetup,
};
