//! The registered pipelines: each is one robot stack, built from an estimator and the
//! traversal stage machine.

use crate::door_stack::DoorStack;
use crate::stack::{RobotStack, StackConfig};
use doorsim_perception::laser::{LaserEstimator, LaserEstimatorConfig};
use doorsim_perception::{
    DepthScanEstimator, DoorEstimator, MapPriorEstimator, OracleEstimator, VirtualScanConfig,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How the robot perceives the door: which estimator feeds the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Pipeline {
    /// Ground-truth door pose: the upper bound.
    #[serde(rename = "oracle")]
    Oracle,
    /// The door database seen through the believed pose (localisation + odometry).
    #[serde(rename = "dead-reckoning")]
    DeadReckoning,
    /// Seed 000's heuristic laser door detector with its geometric-median filter, on the
    /// LiDAR scans and the door database seen through the believed pose.
    #[serde(rename = "laser")]
    Laser,
    /// The same detector and filter on a virtual scan from the scenario's depth camera
    /// (seed 000 §6): the horizon rows of its depth image, at the camera's rate.
    #[serde(rename = "depth")]
    Depth,
}

impl Pipeline {
    /// All pipelines.
    pub const ALL: [Pipeline; 4] = [
        Pipeline::Oracle,
        Pipeline::DeadReckoning,
        Pipeline::Laser,
        Pipeline::Depth,
    ];

    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Pipeline::Oracle => "oracle",
            Pipeline::DeadReckoning => "dead-reckoning",
            Pipeline::Laser => "laser",
            Pipeline::Depth => "depth",
        }
    }

    /// Parses a name; the error lists the known ones.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                let known: Vec<_> = Self::ALL.iter().map(|p| p.name()).collect();
                format!("unknown pipeline '{name}' (known: {})", known.join(", "))
            })
    }
}

/// What a camera must give a pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CameraNeeds {
    /// Metric depth images.
    pub depth: bool,
    /// Grey images.
    pub grey: bool,
    /// The optical axis must be level (tilt 0), as for a virtual scan.
    pub level: bool,
}

/// The sensors a pipeline reads; the runner senses only these (and what a recording wants).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SensorNeeds {
    /// The LiDAR, at its own rate.
    pub lidar: bool,
    /// The camera, at its own rate.
    pub camera: Option<CameraNeeds>,
}

impl Pipeline {
    /// The sensors this pipeline reads.
    pub fn needs(self) -> SensorNeeds {
        match self {
            Pipeline::Oracle | Pipeline::DeadReckoning | Pipeline::Laser => SensorNeeds {
                lidar: true,
                camera: None,
            },
            Pipeline::Depth => SensorNeeds {
                lidar: false,
                camera: Some(CameraNeeds {
                    depth: true,
                    grey: false,
                    level: true,
                }),
            },
        }
    }

    /// The door estimator of this pipeline; randomised ones draw from a stream seeded by
    /// `config.perception_seed`.
    fn estimator(self, config: &StackConfig) -> Box<dyn DoorEstimator> {
        let rng = || ChaCha8Rng::seed_from_u64(config.perception_seed);
        match self {
            Pipeline::Oracle => Box::new(OracleEstimator),
            Pipeline::DeadReckoning => Box::new(MapPriorEstimator::default()),
            Pipeline::Laser => {
                Box::new(LaserEstimator::new(LaserEstimatorConfig::default(), rng()))
            }
            Pipeline::Depth => Box::new(DepthScanEstimator::new(
                VirtualScanConfig::default(),
                LaserEstimator::new(LaserEstimatorConfig::default(), rng()),
            )),
        }
    }

    /// The robot stack of this pipeline.
    pub fn build(self, config: &StackConfig) -> Box<dyn RobotStack> {
        Box::new(DoorStack::new(self, self.estimator(config), config))
    }
}
