//! The simulated robot's sensors and actuators, behind the `doorsim_msgs::hal` traits.

use doorsim_control::{DiffDriveKinematics, WheelRateLimiter};
use doorsim_msgs::hal::{
    Arm, BaseDrive, LaserScanner, Localiser, SensorError, SonarRing, WheelOdometer,
};
use doorsim_msgs::{
    ArmCommand, ArmState, LaserScan, Pose2, SonarReading, SonarSpec, Twist2, WheelSpeeds,
};
use doorsim_sim::{Lidar, Odometry, Sim, SimSonar};
use rand_chacha::ChaCha8Rng;

/// The LiDAR scanning the live world with its own noise stream.
pub struct SimLidar<'a> {
    /// The LiDAR.
    pub lidar: &'a mut Lidar,
    /// The world.
    pub sim: &'a Sim,
    /// Its noise stream.
    pub rng: &'a mut ChaCha8Rng,
}

impl LaserScanner for SimLidar<'_> {
    fn base_from_laser(&self) -> Pose2 {
        self.lidar.base_from_laser()
    }

    fn scan(&mut self) -> Result<LaserScan, SensorError> {
        Ok(self.lidar.scan(self.sim, self.rng))
    }
}

/// The sonar ring firing into the live world with its own noise stream.
pub struct SimSonarRing<'a> {
    /// The ring.
    pub sonar: &'a mut SimSonar,
    /// The world.
    pub sim: &'a Sim,
    /// Its noise stream.
    pub rng: &'a mut ChaCha8Rng,
}

impl SonarRing for SimSonarRing<'_> {
    fn spec(&self) -> &SonarSpec {
        self.sonar.spec()
    }

    fn read(&mut self) -> Result<SonarReading, SensorError> {
        Ok(self.sonar.fire(self.sim, self.rng))
    }
}

/// Wheel odometry and the start's localisation.
pub struct SimOdometry<'a> {
    /// Integrated wheel odometry.
    pub odometry: &'a Odometry,
    /// Localisation at the start, `map_from_odom`.
    pub map_from_odom: Pose2,
}

impl WheelOdometer for SimOdometry<'_> {
    fn odom_from_base(&self) -> Pose2 {
        self.odometry.odom_from_base()
    }
}

impl Localiser for SimOdometry<'_> {
    fn map_from_odom(&self) -> Pose2 {
        self.map_from_odom
    }
}

/// The base's driver: body twist → saturated wheel speeds → rate-limited → the sim.
#[derive(Debug, Clone)]
pub struct DiffDriveBase {
    /// Kinematics and limits.
    pub kinematics: DiffDriveKinematics,
    /// Bounds the change of the wheel commands.
    pub limiter: WheelRateLimiter,
    /// Time between commands, seconds.
    pub period_s: f64,
    /// The wheel speeds of the latest command.
    pub wheels: WheelSpeeds,
}

/// The live sim's arm (`None` state when the robot has none).
pub struct SimArm<'a> {
    /// The world.
    pub sim: &'a mut Sim,
}

impl SimArm<'_> {
    /// The measured state, if the robot has an arm.
    pub fn measured(&self) -> Option<ArmState> {
        self.sim.arm_state()
    }
}

impl Arm for SimArm<'_> {
    fn state(&self) -> ArmState {
        self.sim.arm_state().unwrap_or_else(ArmState::empty)
    }

    fn command(&mut self, command: &ArmCommand) {
        self.sim.command_arm(command);
    }
}

/// The driver commanding the live sim.
pub struct SimBase<'a> {
    /// The driver.
    pub driver: &'a mut DiffDriveBase,
    /// The world.
    pub sim: &'a mut Sim,
}

impl BaseDrive for SimBase<'_> {
    fn command(&mut self, twist: Twist2) {
        let d = &mut *self.driver;
        let wanted = d.kinematics.saturated_wheels(twist);
        d.wheels = d.limiter.limit(wanted, &d.kinematics, d.period_s);
        self.sim.command_wheels(d.wheels);
    }
}
