//! Batches of trials: the run plan, parallel execution with ordered streaming output,
//! shards, resume and Ctrl-C, `merge`, summaries and the stdout table, `compare` against
//! a baseline (Fisher exact), and JUnit XML.

pub mod batch;
pub mod compare;
pub mod html_report;
pub mod junit;
pub mod merge;
pub mod report;
