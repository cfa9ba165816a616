//! One MCAP file in the `ros2` profile: a channel per topic with its `ros2msg` schema,
//! CDR messages logged at their own stamps (nanoseconds of simulated time).

use crate::cdr::{self, CdrError};
use crate::ros2::{RosMessage, nanoseconds};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Why a bag could not be written.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// The file could not be created or written.
    #[error("{path}: {source}")]
    Io {
        /// The bag's file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The MCAP writer refused.
    #[error("{path}: MCAP: {message}")]
    Mcap {
        /// The bag's file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A message could not be encoded.
    #[error("{path}: {topic}: {source}")]
    Cdr {
        /// The bag's file.
        path: PathBuf,
        /// The message's topic.
        topic: String,
        /// Why.
        source: CdrError,
    },
}

/// The QoS rosbag2 records for a topic (YAML, as in a channel's `offered_qos_profiles`):
/// reliable, keep-last; `transient_local` for latched topics such as `/tf_static`.
pub fn offered_qos(transient_local: bool) -> String {
    let durability = if transient_local { 1 } else { 2 };
    let forever = "\n    sec: 2147483647\n    nsec: 4294967295";
    format!(
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n  \
         deadline:{forever}\n  lifespan:{forever}\n  liveliness: 1\n  \
         liveliness_lease_duration:{forever}\n  avoid_ros_namespace_conventions: false"
    )
}

/// Topics whose QoS is `transient_local` (latched).
const LATCHED: &[&str] = &["/tf_static"];

/// An MCAP bag being written.
pub struct BagWriter {
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
    path: PathBuf,
}

impl BagWriter {
    /// Creates the bag at `path` (its folder must exist): zstd chunks, the `ros2` profile.
    pub fn create(path: &Path) -> Result<Self, BagError> {
        let file = File::create(path).map_err(|source| BagError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("doorsim ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .create(BufWriter::new(file))
            .map_err(|e| mcap_error(path, e))?;
        Ok(Self {
            writer,
            channels: BTreeMap::new(),
            sequence: 0,
            path: path.to_path_buf(),
        })
    }

    /// Logs `message` on `topic` at `time_s` (seconds of simulated time; log and publish
    /// time alike). The topic's channel and schema are added on first use.
    pub fn write<M: RosMessage>(
        &mut self,
        topic: &str,
        time_s: f64,
        message: &M,
    ) -> Result<(), BagError> {
        let channel_id = self.channel::<M>(topic)?;
        let data = cdr::encode(message).map_err(|source| BagError::Cdr {
            path: self.path.clone(),
            topic: topic.to_string(),
            source,
        })?;
        let time_ns = nanoseconds(time_s);
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| mcap_error(&self.path, e))
    }

    fn channel<M: RosMessage>(&mut self, topic: &str) -> Result<u16, BagError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let schema = M::DEFINITION.schema();
        let schema_id = self
            .writer
            .add_schema(M::NAME, "ros2msg", schema.as_bytes())
            .map_err(|e| mcap_error(&self.path, e))?;
        let metadata = BTreeMap::from([(
            "offered_qos_profiles".to_string(),
            offered_qos(LATCHED.contains(&topic)),
        )]);
        let id = self
            .writer
            .add_channel(schema_id, topic, "cdr", &metadata)
            .map_err(|e| mcap_error(&self.path, e))?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    /// Writes doorsim's metadata record ([`crate::meta`]) as JSON.
    pub fn write_metadata(&mut self, metadata: &crate::meta::BagMetadata) -> Result<(), BagError> {
        let json = serde_json::to_string(metadata).map_err(|e| BagError::Mcap {
            path: self.path.clone(),
            message: format!("metadata: {e}"),
        })?;
        let record = mcap::records::Metadata {
            name: crate::meta::METADATA_NAME.to_string(),
            metadata: BTreeMap::from([(crate::meta::METADATA_KEY.to_string(), json)]),
        };
        self.writer
            .write_metadata(&record)
            .map_err(|e| mcap_error(&self.path, e))
    }

    /// Writes the summary and closes the file; returns its path.
    pub fn finish(mut self) -> Result<PathBuf, BagError> {
        self.writer
            .finish()
            .map_err(|e| mcap_error(&self.path, e))?;
        Ok(self.path)
    }
}

fn mcap_error(path: &Path, e: mcap::McapError) -> BagError {
    BagError::Mcap {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::{Float64, Twist, Vector3};

    #[test]
    fn a_bag_reads_back_with_its_topics_schemas_and_messages() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.mcap");
        let mut bag = BagWriter::create(&path).unwrap();
        let twist = Twist {
            linear: Vector3 {
                x: 0.3,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: -0.2,
                ..Vector3::default()
            },
        };
        bag.write("/cmd_vel", 0.05, &twist).unwrap();
        bag.write("/cmd_vel", 0.10, &twist).unwrap();
        bag.write("/angle", 0.10, &Float64 { data: 1.5 }).unwrap();
        bag.finish().unwrap();

        let bytes = std::fs::read(&path).unwrap();
        let messages: Vec<mcap::Message> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(messages.len(), 3);
        let first = &messages[0];
        assert_eq!(first.channel.topic, "/cmd_vel");
        assert_eq!(first.channel.message_encoding, "cdr");
        let schema = first.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, "geometry_msgs/msg/Twist");
        assert_eq!(schema.encoding, "ros2msg");
        assert_eq!(first.log_time, 50_000_000);
        let back: Twist = cdr::decode(&first.data).unwrap();
        assert_eq!(back, twist);
        let angle: Float64 = cdr::decode(&messages[2].data).unwrap();
        assert_eq!(angle.data, 1.5);
    }

    #[test]
    fn a_bag_in_a_missing_folder_names_its_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/t.mcap");
        let e = BagWriter::create(&path).err().unwrap();
        assert!(e.to_string().contains("no/such/t.mcap"), "{e}");
    }
}
