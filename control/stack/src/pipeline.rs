//! The registered pipelines: each is one robot stack, built from an estimator and the
//! traversal stage machine.

use crate::door_stack::DoorStack;
use crate::playbot_stack::PlaybotStack;
use crate::python_stack::{PythonController, PythonStack};
use crate::rgbd_stack::RgbdStack;
use crate::stack::{RobotStack, StackConfig};
use crate::vdt_stack::VdtStack;
use doorsim_learned::{CnnDoorDetector, PointNetDoorDetector};
use doorsim_perception::laser::{LaserEstimator, LaserEstimatorConfig};
use doorsim_perception::{
    DepthScanEstimator, DoorEstimator, MapPriorEstimator, OracleEstimator, VirtualScanConfig,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// How the robot perceives the door: which estimator feeds the controller. Written and
/// read (scenario files, results) by its command-line [`name`](Self::name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Pipeline {
    /// Ground-truth door pose: the upper bound.
    Oracle,
    /// The door database seen through the believed pose (localisation + odometry).
    DeadReckoning,
    /// Seed 000's heuristic laser door detector with its geometric-median filter, on the
    /// LiDAR scans and the door database seen through the believed pose.
    Laser,
    /// Seed 000 §5.3's 1D-CNN (the committed model) on the same scans and prior, with the
    /// same geometric-median filter (§6).
    LaserCnn,
    /// Seed 000 §5.2's DoorPointNet (the committed model) on the same scans and prior,
    /// with the same filter.
    LaserPointNet,
    /// The same detector and filter on a virtual scan from the scenario's depth camera
    /// (seed 000 §6): the horizon rows of its depth image, at the camera's rate.
    Depth,
    /// Seed 001's vision-based door traversal: line segments of the pan-tilt camera's
    /// grey images, indexing, consistency over time and the five-state behaviour.
    Vdt,
    /// Seed 002's Playbot: pan-tilt sweeps of the grey camera in four phases, the
    /// multiscale door-frame search on each, then the arm opens the door.
    Playbot,
    /// Seed 003's RGB-D recogniser on the depth camera: the recognised door corrects the
    /// database's pose, a door recognised closed stops a robot without an arm before it
    /// (`door_closed`), recognised stairs are kept off (`stairs_ahead`).
    Rgbd,
    /// A controller class written in Python (`python:MODULE:CLASS`), hosted in a child
    /// process: it reads the LiDAR, odometry and door database and answers the base twist.
    Python(PythonController),
}

impl Pipeline {
    /// All registered pipelines (Python controllers are named by the user instead).
    pub const ALL: [Pipeline; 9] = [
        Pipeline::Oracle,
        Pipeline::DeadReckoning,
        Pipeline::Laser,
        Pipeline::LaserCnn,
        Pipeline::LaserPointNet,
        Pipeline::Depth,
        Pipeline::Vdt,
        Pipeline::Playbot,
        Pipeline::Rgbd,
    ];

    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Pipeline::Oracle => "oracle",
            Pipeline::DeadReckoning => "dead-reckoning",
            Pipeline::Laser => "laser",
            Pipeline::LaserCnn => "laser-cnn",
            Pipeline::LaserPointNet => "laser-pointnet",
            Pipeline::Depth => "depth",
            Pipeline::Vdt => "vdt",
            Pipeline::Playbot => "playbot",
            Pipeline::Rgbd => "rgbd",
            Pipeline::Python(controller) => controller.name(),
        }
    }

    /// Parses a name (a registered one or `python:MODULE:CLASS`); the error lists the
    /// known ones.
    pub fn parse(name: &str) -> Result<Self, String> {
        if let Some(controller) = PythonController::parse(name) {
            return controller.map(Pipeline::Python);
        }
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                let known: Vec<_> = Self::ALL.iter().map(|p| p.name()).collect();
                format!(
                    "unknown pipeline '{name}' (known: {}, python:MODULE:CLASS)",
                    known.join(", ")
                )
            })
    }

    /// The Python controller, for a `python:MODULE:CLASS` pipeline.
    pub fn python(self) -> Option<PythonController> {
        match self {
            Pipeline::Python(controller) => Some(controller),
            _ => None,
        }
    }
}

impl Serialize for Pipeline {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Pipeline {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        Pipeline::parse(&name).map_err(serde::de::Error::custom)
    }
}

/// How often a stack wants a sensor's data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Rate {
    /// At the sensor's own rate.
    Native,
    /// At most this often, hertz (never faster than the sensor).
    AtMostHz(f64),
}

impl Rate {
    /// The period to sample a sensor of period `native_period_s` at, seconds.
    pub fn period_s(self, native_period_s: f64) -> f64 {
        match self {
            Rate::Native => native_period_s,
            Rate::AtMostHz(hz) => native_period_s.max(1.0 / hz),
        }
    }
}

/// What a camera must give a pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraNeeds {
    /// Metric depth images.
    pub depth: bool,
    /// Grey images.
    pub grey: bool,
    /// The optical axis must be level (tilt 0), as for a virtual scan.
    pub level: bool,
    /// How often.
    pub rate: Rate,
}

/// The sensors a pipeline reads and how often; the runner senses only these (and what a
/// recording wants).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorNeeds {
    /// The LiDAR, if read.
    pub lidar: Option<Rate>,
    /// The camera, if read.
    pub camera: Option<CameraNeeds>,
    /// The sonar ring, if read (and the robot has one: the runner senses only what
    /// exists).
    pub sonar: Option<Rate>,
}

impl Pipeline {
    /// The sensors this pipeline reads.
    pub fn needs(self) -> SensorNeeds {
        match self {
            Pipeline::Oracle
            | Pipeline::DeadReckoning
            | Pipeline::Laser
            | Pipeline::LaserCnn
            | Pipeline::LaserPointNet => SensorNeeds {
                lidar: Some(Rate::Native),
                camera: None,
                sonar: None,
            },
            Pipeline::Depth => SensorNeeds {
                lidar: None,
                camera: Some(CameraNeeds {
                    depth: true,
                    grey: false,
                    level: true,
                    rate: Rate::Native,
                }),
                sonar: None,
            },
            Pipeline::Vdt => SensorNeeds {
                lidar: None,
                camera: Some(CameraNeeds {
                    depth: false,
                    grey: true,
                    level: false,
                    rate: Rate::Native,
                }),
                sonar: Some(Rate::Native),
            },
            Pipeline::Playbot => SensorNeeds {
                lidar: None,
                camera: Some(CameraNeeds {
                    depth: false,
                    grey: true,
                    level: false,
                    rate: Rate::Native,
                }),
                sonar: None,
            },
            Pipeline::Rgbd => SensorNeeds {
                lidar: None,
                camera: Some(CameraNeeds {
                    depth: true,
                    grey: false,
                    level: false,
                    rate: Rate::Native,
                }),
                sonar: None,
            },
            Pipeline::Python(controller) => controller.needs(),
        }
    }

    /// The door estimator of this pipeline; randomised ones draw from a stream seeded by
    /// `config.perception_seed`. `None` for stacks that are more than an estimator in
    /// front of the stage machine.
    fn estimator(self, config: &StackConfig) -> Option<Box<dyn DoorEstimator>> {
        let rng = || ChaCha8Rng::seed_from_u64(config.perception_seed);
        Some(match self {
            Pipeline::Oracle => Box::new(OracleEstimator),
            Pipeline::DeadReckoning => Box::new(MapPriorEstimator::default()),
            Pipeline::Laser => {
                Box::new(LaserEstimator::new(LaserEstimatorConfig::default(), rng()))
            }
            Pipeline::LaserCnn => Box::new(LaserEstimator::with_detector(
                "laser-cnn",
                LaserEstimatorConfig::learned(),
                CnnDoorDetector::committed_live(),
                rng(),
            )),
            Pipeline::LaserPointNet => Box::new(LaserEstimator::with_detector(
                "laser-pointnet",
                LaserEstimatorConfig::learned(),
                PointNetDoorDetector::committed(),
                rng(),
            )),
            Pipeline::Depth => Box::new(DepthScanEstimator::new(
                VirtualScanConfig::default(),
                LaserEstimator::new(LaserEstimatorConfig::default(), rng()),
            )),
            Pipeline::Vdt | Pipeline::Playbot | Pipeline::Rgbd | Pipeline::Python(_) => {
                return None;
            }
        })
    }

    /// The robot stack of this pipeline.
    pub fn build(self, config: &StackConfig) -> Box<dyn RobotStack> {
        match (self, self.estimator(config)) {
            (_, Some(estimator)) => Box::new(DoorStack::new(self, estimator, config)),
            (Pipeline::Playbot, None) => Box::new(PlaybotStack::new(config)),
            (Pipeline::Rgbd, None) => Box::new(RgbdStack::new(config)),
            (Pipeline::Python(controller), None) => Box::new(PythonStack::new(controller)),
            (_, None) => Box::new(VdtStack::new(config)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stack_may_ask_for_a_sensor_slower_but_never_faster_than_it_runs() {
        assert_eq!(Rate::Native.period_s(0.08), 0.08);
        assert_eq!(Rate::AtMostHz(5.0).period_s(0.08), 0.2);
        assert_eq!(Rate::AtMostHz(100.0).period_s(0.08), 0.08);
    }

    #[test]
    fn the_depth_pipeline_reads_a_level_depth_camera_and_no_lidar() {
        let needs = Pipeline::Depth.needs();
        assert_eq!(needs.lidar, None);
        assert!(needs.camera.is_some_and(|c| c.depth && c.level));
        assert_eq!(Pipeline::Laser.needs().lidar, Some(Rate::Native));
    }

    #[test]
    fn only_the_vdt_pipeline_reads_the_sonar_ring() {
        for pipeline in Pipeline::ALL {
            let reads = pipeline.needs().sonar.is_some();
            assert_eq!(reads, pipeline == Pipeline::Vdt, "{}", pipeline.name());
        }
    }
}
