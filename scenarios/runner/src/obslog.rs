//! The observation log as a trial observer: each tick's observations and commands.

use crate::observer::{ObserverError, SceneView, TickView, TrialObserver};
use crate::result::TrialResult;
use crate::trial::Trial;
use doorsim_stack::RobotStack;
use doorsim_stack::log::{LogError, LogHeader, MsgpackLogWriter, ObservationSink};
use std::path::{Path, PathBuf};

/// Writes one trial's observation log (`.obslog`) as it runs.
pub struct ObservationLogger {
    sink: MsgpackLogWriter,
    path: PathBuf,
    /// The first write error; later ticks are not written.
    error: Option<LogError>,
}

/// The log file of a trial: `SCENARIO__PIPELINE__trialNNNNN.obslog` in `dir`.
pub fn log_path(dir: &Path, scenario: &str, pipeline: &str, trial: u64) -> PathBuf {
    dir.join(format!("{scenario}__{pipeline}__trial{trial:05}.obslog"))
}

impl ObservationLogger {
    /// Starts the log of `trial` in `dir`.
    pub fn create(dir: &Path, trial: &Trial<'_>) -> Result<Self, LogError> {
        let (scenario, _, index, seed) = trial.identity();
        std::fs::create_dir_all(dir).map_err(|source| LogError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        let config = trial.stack_config().clone();
        let path = log_path(dir, &scenario.name, config.pipeline.name(), index);
        let header = LogHeader {
            scenario: scenario.name.clone(),
            trial: index,
            seed,
            stack: config,
        };
        Ok(Self {
            sink: MsgpackLogWriter::create(&path, &header)?,
            path,
            error: None,
        })
    }
}

impl TrialObserver for ObservationLogger {
    fn scene(&mut self, _scene: &SceneView<'_>) {}

    fn tick(&mut self, view: &TickView<'_>, _stack: &dyn RobotStack) {
        if self.error.is_none()
            && let Err(e) = self.sink.write(view.observations, view.commands)
        {
            self.error = Some(e);
        }
    }

    fn finish(mut self: Box<Self>, _result: &TrialResult) -> Result<PathBuf, ObserverError> {
        if let Some(e) = self.error.take() {
            return Err(Box::new(e));
        }
        self.sink.finish()?;
        Ok(self.path)
    }
}
