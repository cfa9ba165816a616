//! `doorsim eval laser` and `doorsim dataset laser`: seed 000's LaserDoors protocol
//! reproduced in the simulator, for the heuristic detector and for training data.

mod dataset;
mod evaluate;
mod generate;
mod output;
mod suite;

pub use dataset::{DatasetError, DatasetRecord, write_dataset};
pub use evaluate::{
    GroupStats, HISTOGRAM_MAX_CM, LaserEvalReport, SampleResult, Table1Row, evaluate_sample,
    evaluate_suite, histogram, report,
};
pub use generate::{LaserSample, RecordingPosition, SampleError, detector_rng, generate};
pub use output::{histogram_csv, markdown, samples_csv, write_all};
pub use suite::{DoorClass, DoorType, EvalSettings, EvalSuite};
