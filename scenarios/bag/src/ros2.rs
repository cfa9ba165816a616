//! The ROS 2 messages a bag holds, field for field as their published definitions
//! (`builtin_interfaces`, `std_msgs`, `geometry_msgs`, `nav_msgs`, `sensor_msgs`,
//! `tf2_msgs`), with the `ros2msg` schema text rosbag2 stores beside them.
//!
//! Each type serialises with serde into CDR in the field order of its definition
//! ([`crate::cdr`]): fixed arrays (`float64[9]`) without a length, sequences and strings
//! with one.

use serde::de::{Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeTuple, Serializer};
use serde::{Deserialize, Serialize};

/// A ROS message type: its full name and its `ros2msg` definition.
pub trait RosMessage: Serialize {
    /// The type's name as rosbag2 writes it, e.g. `sensor_msgs/msg/LaserScan`.
    const NAME: &'static str;
    /// Its definition.
    const DEFINITION: &'static Definition;
}

/// One message definition: its name (`pkg/Type`), its `.msg` text and the types it uses.
#[derive(Debug)]
pub struct Definition {
    /// `pkg/Type`.
    pub name: &'static str,
    /// The `.msg` text.
    pub text: &'static str,
    /// The definitions of the non-primitive field types.
    pub uses: &'static [&'static Definition],
}

impl Definition {
    /// The `ros2msg` schema: this definition's text, then every type it uses (depth first,
    /// each once) after a line of 80 `=` and `MSG: pkg/Type`, as rosbag2 stores it.
    pub fn schema(&'static self) -> String {
        let mut out = self.text.trim_end().to_string();
        let mut seen: Vec<&'static str> = vec![self.name];
        let mut stack: Vec<&'static Definition> = self.uses.iter().rev().copied().collect();
        while let Some(d) = stack.pop() {
            if seen.contains(&d.name) {
                continue;
            }
            seen.push(d.name);
            out.push('\n');
            out.push_str(&"=".repeat(80));
            out.push_str("\nMSG: ");
            out.push_str(d.name);
            out.push('\n');
            out.push_str(d.text.trim_end());
            stack.extend(d.uses.iter().rev().copied());
        }
        out.push('\n');
        out
    }
}

macro_rules! definition {
    ($ident:ident, $name:literal, [$($use:ident),*], $text:literal) => {
        /// The definition of
        #[doc = concat!("`", $name, "`.")]
        pub static $ident: Definition = Definition {
            name: $name,
            text: $text,
            uses: &[$(&$use),*],
        };
    };
}

definition!(
    TIME,
    "builtin_interfaces/Time",
    [],
    "int32 sec\nuint32 nanosec\n"
);
definition!(
    HEADER,
    "std_msgs/Header",
    [TIME],
    "builtin_interfaces/Time stamp\nstring frame_id\n"
);
definition!(
    VECTOR3,
    "geometry_msgs/Vector3",
    [],
    "float64 x\nfloat64 y\nfloat64 z\n"
);
definition!(
    POINT,
    "geometry_msgs/Point",
    [],
    "float64 x\nfloat64 y\nfloat64 z\n"
);
definition!(
    QUATERNION,
    "geometry_msgs/Quaternion",
    [],
    "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
);
definition!(
    POSE,
    "geometry_msgs/Pose",
    [POINT, QUATERNION],
    "Point position\nQuaternion orientation\n"
);
definition!(
    POSE_WITH_COVARIANCE,
    "geometry_msgs/PoseWithCovariance",
    [POSE],
    "Pose pose\nfloat64[36] covariance\n"
);
definition!(
    TWIST_DEF,
    "geometry_msgs/Twist",
    [VECTOR3],
    "Vector3 linear\nVector3 angular\n"
);
definition!(
    TWIST_WITH_COVARIANCE,
    "geometry_msgs/TwistWithCovariance",
    [TWIST_DEF],
    "Twist twist\nfloat64[36] covariance\n"
);
definition!(
    TRANSFORM,
    "geometry_msgs/Transform",
    [VECTOR3, QUATERNION],
    "Vector3 translation\nQuaternion rotation\n"
);
definition!(
    TRANSFORM_STAMPED,
    "geometry_msgs/TransformStamped",
    [HEADER, TRANSFORM],
    "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
);
definition!(
    POSE_STAMPED,
    "geometry_msgs/PoseStamped",
    [HEADER, POSE],
    "std_msgs/Header header\nPose pose\n"
);
definition!(
    TF_MESSAGE,
    "tf2_msgs/TFMessage",
    [TRANSFORM_STAMPED],
    "geometry_msgs/TransformStamped[] transforms\n"
);
definition!(
    ODOMETRY,
    "nav_msgs/Odometry",
    [HEADER, POSE_WITH_COVARIANCE, TWIST_WITH_COVARIANCE],
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n"
);
definition!(
    LASER_SCAN,
    "sensor_msgs/LaserScan",
    [HEADER],
    "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n"
);
definition!(
    IMAGE,
    "sensor_msgs/Image",
    [HEADER],
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n"
);
definition!(
    REGION_OF_INTEREST,
    "sensor_msgs/RegionOfInterest",
    [],
    "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"
);
definition!(
    CAMERA_INFO,
    "sensor_msgs/CameraInfo",
    [HEADER, REGION_OF_INTEREST],
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n"
);
definition!(FLOAT64, "std_msgs/Float64", [], "float64 data\n");
definition!(
    RANGE,
    "sensor_msgs/Range",
    [HEADER],
    "uint8 ULTRASOUND=0\nuint8 INFRARED=1\n\nstd_msgs/Header header\nuint8 radiation_type\nfloat32 field_of_view\nfloat32 min_range\nfloat32 max_range\nfloat32 range\n"
);
definition!(
    JOINT_STATE,
    "sensor_msgs/JointState",
    [HEADER],
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
);

/// `builtin_interfaces/Time`: seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, in [0, 10⁹).
    pub nanosec: u32,
}

impl Time {
    /// The time `seconds` after the trial start (the bag's clock starts at 0 s): rounded to
    /// the nanosecond, negative or non-finite times clamped to 0.
    pub fn from_seconds(seconds: f64) -> Self {
        let ns = nanoseconds(seconds);
        Self {
            sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Seconds since 0.
    pub fn as_seconds(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// Nanoseconds since 0.
    pub fn as_nanoseconds(&self) -> u64 {
        u64::try_from(self.sec).unwrap_or(0) * 1_000_000_000 + u64::from(self.nanosec)
    }
}

/// `seconds` as whole nanoseconds (negative or non-finite: 0).
pub fn nanoseconds(seconds: f64) -> u64 {
    if seconds.is_finite() && seconds > 0.0 {
        (seconds * 1e9).round() as u64
    } else {
        0
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The frame the data is in.
    pub frame_id: String,
}

impl Header {
    /// A header at `seconds` in `frame_id`.
    pub fn new(seconds: f64, frame_id: &str) -> Self {
        Self {
            stamp: Time::from_seconds(seconds),
            frame_id: frame_id.to_string(),
        }
    }
}

/// `geometry_msgs/Vector3` (also `Point`: the same fields), metres or per second.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/Pose`: position (metres) and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position, metres.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/Transform`: translation (metres) and rotation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// Translation, metres.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// A row-major 6×6 covariance (`float64[36]`: a fixed array, no length in CDR).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut t = serializer.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Thirty6;
        impl<'de> Visitor<'de> for Thirty6 {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut out = [0.0; 36];
                for (i, v) in out.iter_mut().enumerate() {
                    *v = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(out))
            }
        }
        deserializer.deserialize_tuple(36, Thirty6)
    }
}

/// `geometry_msgs/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Its covariance (x, y, z, rot x, rot y, rot z).
    pub covariance: Covariance,
}

/// `geometry_msgs/Twist`: m/s and rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

impl RosMessage for Twist {
    const NAME: &'static str = "geometry_msgs/msg/Twist";
    const DEFINITION: &'static Definition = &TWIST_DEF;
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Its covariance.
    pub covariance: Covariance,
}

/// `nav_msgs/Odometry`: the pose in `header.frame_id`, the twist in `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame (`odom`).
    pub header: Header,
    /// The twist's frame (`base_link`).
    pub child_frame_id: String,
    /// `odom_from_base_link`.
    pub pose: PoseWithCovariance,
    /// The base's velocity in `base_link`.
    pub twist: TwistWithCovariance,
}

impl RosMessage for Odometry {
    const NAME: &'static str = "nav_msgs/msg/Odometry";
    const DEFINITION: &'static Definition = &ODOMETRY;
}

/// `geometry_msgs/TransformStamped`: `header.frame_id` from `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// `parent_from_child`.
    pub transform: Transform,
}

/// `tf2_msgs/TFMessage`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl RosMessage for TfMessage {
    const NAME: &'static str = "tf2_msgs/msg/TFMessage";
    const DEFINITION: &'static Definition = &TF_MESSAGE;
}

/// `geometry_msgs/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

impl RosMessage for PoseStamped {
    const NAME: &'static str = "geometry_msgs/msg/PoseStamped";
    const DEFINITION: &'static Definition = &POSE_STAMPED;
}

/// `sensor_msgs/LaserScan`: radians, seconds, metres (REP-117: `+inf` no return).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LaserScanMsg {
    /// Stamp and the laser frame.
    pub header: Header,
    /// First beam's angle, radians.
    pub angle_min: f32,
    /// Last beam's angle, radians.
    pub angle_max: f32,
    /// Angle between beams, radians.
    pub angle_increment: f32,
    /// Time between beams, seconds.
    pub time_increment: f32,
    /// Time between scans, seconds.
    pub scan_time: f32,
    /// Nearest valid range, metres.
    pub range_min: f32,
    /// Farthest valid range, metres.
    pub range_max: f32,
    /// Ranges, metres.
    pub ranges: Vec<f32>,
    /// Intensities (none: empty).
    pub intensities: Vec<f32>,
}

impl RosMessage for LaserScanMsg {
    const NAME: &'static str = "sensor_msgs/msg/LaserScan";
    const DEFINITION: &'static Definition = &LASER_SCAN;
}

/// `sensor_msgs/Image`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Image {
    /// Stamp and the optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Pixel encoding (`mono8`, `32FC1`).
    pub encoding: String,
    /// 1 when multi-byte pixels are big-endian.
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    /// The pixels, row by row.
    pub data: Vec<u8>,
}

impl RosMessage for Image {
    const NAME: &'static str = "sensor_msgs/msg/Image";
    const DEFINITION: &'static Definition = &IMAGE;
}

/// `sensor_msgs/RegionOfInterest`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RegionOfInterest {
    /// Left column.
    pub x_offset: u32,
    /// Top row.
    pub y_offset: u32,
    /// Rows (0: the full image).
    pub height: u32,
    /// Columns (0: the full image).
    pub width: u32,
    /// Whether to rectify the region.
    pub do_rectify: bool,
}

/// `sensor_msgs/CameraInfo`: pixels.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraInfo {
    /// Stamp and the optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// `plumb_bob`.
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// Intrinsic matrix, row-major.
    pub k: [f64; 9],
    /// Rectification rotation, row-major.
    pub r: [f64; 9],
    /// Projection matrix, row-major 3×4.
    pub p: [f64; 12],
    /// Horizontal binning.
    pub binning_x: u32,
    /// Vertical binning.
    pub binning_y: u32,
    /// Region of interest.
    pub roi: RegionOfInterest,
}

impl RosMessage for CameraInfo {
    const NAME: &'static str = "sensor_msgs/msg/CameraInfo";
    const DEFINITION: &'static Definition = &CAMERA_INFO;
}

/// `std_msgs/Float64`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}

impl RosMessage for Float64 {
    const NAME: &'static str = "std_msgs/msg/Float64";
    const DEFINITION: &'static Definition = &FLOAT64;
}

/// `sensor_msgs/Range` (the ROS 2 Humble definition): one transducer's range, metres
/// (`+inf`: no echo), its cone's full angle in radians.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Range {
    /// When the transducer fired, and its frame.
    pub header: Header,
    /// 0: ultrasound, 1: infrared.
    pub radiation_type: u8,
    /// The cone's full angle, radians.
    pub field_of_view: f32,
    /// Nearest measurable range, metres.
    pub min_range: f32,
    /// Farthest measurable range, metres.
    pub max_range: f32,
    /// The range, metres.
    pub range: f32,
}

impl RosMessage for Range {
    const NAME: &'static str = "sensor_msgs/msg/Range";
    const DEFINITION: &'static Definition = &RANGE;
}

/// `sensor_msgs/JointState`: radians (revolute) or metres (prismatic), by name.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp (no frame).
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, radians or metres.
    pub position: Vec<f64>,
    /// Velocities (none: empty).
    pub velocity: Vec<f64>,
    /// Efforts (none: empty).
    pub effort: Vec<f64>,
}

impl RosMessage for JointState {
    const NAME: &'static str = "sensor_msgs/msg/JointState";
    const DEFINITION: &'static Definition = &JOINT_STATE;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schema_lists_each_used_type_once_after_the_top_level_text() {
        let s = Odometry::DEFINITION.schema();
        assert!(s.starts_with("std_msgs/Header header\nstring child_frame_id\n"));
        for name in [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ] {
            let line = format!("\nMSG: {name}\n");
            assert_eq!(s.matches(&line).count(), 1, "{name} in\n{s}");
        }
        let separator = format!("\n{}\nMSG: ", "=".repeat(80));
        assert_eq!(s.matches(&separator).count(), 9);
    }

    #[test]
    fn times_round_to_the_nanosecond_and_carry_into_seconds() {
        assert_eq!(
            Time::from_seconds(1.5),
            Time {
                sec: 1,
                nanosec: 500_000_000
            }
        );
        let t = Time::from_seconds(2.999_999_999_9);
        assert_eq!((t.sec, t.nanosec), (3, 0));
        assert_eq!(Time::from_seconds(-1.0), Time::default());
        assert_eq!(Time::from_seconds(f64::NAN), Time::default());
        assert_eq!(Time::from_seconds(0.05).as_nanoseconds(), 50_000_000);
    }
}
