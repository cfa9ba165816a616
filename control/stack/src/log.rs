//! Observation logs: each control tick's [`Observations`] and the [`Commands`] the stack
//! answered, behind one reader and one writer interface, so other formats (a ROS 2 bag)
//! plug in beside the MessagePack one here.
//!
//! A `.obslog` file is the magic line `doorsim-obslog 1\n`, then one MessagePack map for
//! the [`LogHeader`], then one per tick ([`LogRecord`]). MessagePack keeps every f32 and
//! f64 bit for bit (infinite ranges included), which exact replay needs.

use crate::stack::StackConfig;
use doorsim_msgs::{Commands, Observations};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;

const MAGIC: &[u8] = b"doorsim-obslog 1\n";

/// What a log is of: enough to rebuild the stack that produced it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogHeader {
    /// Scenario name (or the robot's name for a real log).
    pub scenario: String,
    /// Trial index.
    pub trial: u64,
    /// Trial seed, as in `results.jsonl`.
    pub seed: u64,
    /// The stack that ran.
    pub stack: StackConfig,
}

/// One control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogRecord {
    /// What the stack saw.
    pub observations: Observations,
    /// What it answered.
    pub commands: Commands,
}

#[derive(Serialize)]
struct LogRecordRef<'a> {
    observations: &'a Observations,
    commands: &'a Commands,
}

/// Why a log could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// Not an observation log, or a damaged one.
    #[error("{path}: record {record}: {message}")]
    Format {
        /// The file.
        path: String,
        /// Record index (0 = header).
        record: u64,
        /// What is wrong.
        message: String,
    },
}

/// Where a log's ticks go.
pub trait ObservationSink {
    /// Appends one tick.
    fn write(&mut self, observations: &Observations, commands: &Commands) -> Result<(), LogError>;
    /// Flushes and closes the log.
    fn finish(&mut self) -> Result<(), LogError>;
}

/// Which of the commands a log holds, so a replay compares only those.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoggedCommands {
    /// Base, head and arm, bit for bit (an `.obslog`).
    All,
    /// The base twist only (a ROS 2 bag's `/cmd_vel`).
    BaseOnly,
}

impl LoggedCommands {
    /// Whether `replayed` equals `logged` in the parts logged.
    pub fn equal(self, replayed: &Commands, logged: &Commands) -> bool {
        match self {
            Self::All => replayed == logged,
            Self::BaseOnly => replayed.base == logged.base,
        }
    }
}

/// Where a log's ticks come from.
pub trait ObservationSource {
    /// What the log is of.
    fn header(&self) -> &LogHeader;
    /// The next tick, `None` at the end.
    fn next_record(&mut self) -> Option<Result<LogRecord, LogError>>;
    /// Which commands the log holds (all of them unless the format says otherwise).
    fn logged_commands(&self) -> LoggedCommands {
        LoggedCommands::All
    }
}

/// Writes a `.obslog` file.
pub struct MsgpackLogWriter {
    path: String,
    out: BufWriter<std::fs::File>,
    /// Records written, the header included.
    records: u64,
}

impl MsgpackLogWriter {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path, header: &LogHeader) -> Result<Self, LogError> {
        let name = path.display().to_string();
        let io = |source| LogError::Io {
            path: name.clone(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut writer = Self {
            path: name.clone(),
            out: BufWriter::new(file),
            records: 0,
        };
        writer.out.write_all(MAGIC).map_err(io)?;
        writer.encode(header)?;
        Ok(writer)
    }

    fn encode<T: Serialize>(&mut self, value: &T) -> Result<(), LogError> {
        let record = self.records;
        self.records += 1;
        rmp_serde::encode::write_named(&mut self.out, value).map_err(|e| LogError::Format {
            path: self.path.clone(),
            record,
            message: e.to_string(),
        })
    }
}

impl ObservationSink for MsgpackLogWriter {
    fn write(&mut self, observations: &Observations, commands: &Commands) -> Result<(), LogError> {
        let record = LogRecordRef {
            observations,
            commands,
        };
        self.encode(&record)
    }

    fn finish(&mut self) -> Result<(), LogError> {
        self.out.flush().map_err(|source| LogError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

/// Reads a `.obslog` file.
pub struct MsgpackLogReader {
    path: String,
    input: BufReader<std::fs::File>,
    header: LogHeader,
    next: u64,
}

impl MsgpackLogReader {
    /// Opens `path` and reads its header.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let name = path.display().to_string();
        let format = |message: String| LogError::Format {
            path: name.clone(),
            record: 0,
            message,
        };
        let file = std::fs::File::open(path).map_err(|source| LogError::Io {
            path: name.clone(),
            source,
        })?;
        let mut input = BufReader::new(file);
        let mut magic = vec![0; MAGIC.len()];
        if input.read_exact(&mut magic).is_err() || magic != MAGIC {
            return Err(format(
                "not a doorsim observation log (bad magic line)".into(),
            ));
        }
        let header = rmp_serde::decode::from_read(&mut input).map_err(|e| format(e.to_string()))?;
        Ok(Self {
            path: name,
            input,
            header,
            next: 1,
        })
    }
}

impl ObservationSource for MsgpackLogReader {
    fn header(&self) -> &LogHeader {
        &self.header
    }

    fn next_record(&mut self) -> Option<Result<LogRecord, LogError>> {
        match self.input.fill_buf().map(|rest| rest.is_empty()) {
            Ok(true) => return None,
            Ok(false) => {}
            Err(source) => {
                return Some(Err(LogError::Io {
                    path: self.path.clone(),
                    source,
                }));
            }
        }
        let record = self.next;
        self.next += 1;
        Some(
            rmp_serde::decode::from_read(&mut self.input).map_err(|e| LogError::Format {
                path: self.path.clone(),
                record,
                message: e.to_string(),
            }),
        )
    }
}

/// Opens a log by its format (today: `.obslog`).
pub fn open_log(path: &Path) -> Result<Box<dyn ObservationSource>, LogError> {
    Ok(Box::new(MsgpackLogReader::open(path)?))
}
