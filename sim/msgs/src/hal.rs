//! One trait per sensor and actuator (as openrr/arci has them), with a fake beside each.
//!
//! The simulator implements these on its live world, a real robot's drivers implement
//! them on hardware, and the fakes here script them for unit tests, so a stack and its
//! controllers are tested without the simulator. Units are in each method's docs.

use crate::robot::{ArmCommand, ArmState, CameraFrame, HeadCommand, HeadState};
use crate::{LaserScan, Pose2, SonarReading, SonarSpec, Twist2};
use std::collections::VecDeque;

/// Why a sensor gave no data.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SensorError {
    /// The device cannot produce data (no adapter, unplugged, failed frame).
    #[error("sensor unavailable: {0}")]
    Unavailable(String),
}

/// A 2D LiDAR.
pub trait LaserScanner {
    /// Its mount on the base, `base_from_laser` (metres, radians).
    fn base_from_laser(&self) -> Pose2;
    /// Takes one scan now.
    fn scan(&mut self) -> Result<LaserScan, SensorError>;
}

/// A ring of ultrasonic range sensors (seed 001 §4).
pub trait SonarRing {
    /// The ring's parameters: mounts (`base_from_sonar`, metres and radians), beam cone
    /// (radians), ranges (metres), firing groups and period (seconds).
    fn spec(&self) -> &SonarSpec;
    /// Fires the next group now and returns the latest range of every transducer
    /// (metres along each beam, `+inf` for no echo; see [`SonarReading`]).
    fn read(&mut self) -> Result<SonarReading, SensorError>;
}

/// Wheel odometry.
pub trait WheelOdometer {
    /// The base pose integrated from the wheels since the start, `odom_from_base`
    /// (metres, radians).
    fn odom_from_base(&self) -> Pose2;
}

/// Localisation against the map.
pub trait Localiser {
    /// `map_from_odom` (metres, radians).
    fn map_from_odom(&self) -> Pose2;
}

/// A camera (grey and/or depth images).
pub trait Camera {
    /// Exposes one frame now, at time `stamp_s` seconds, from where the head is.
    fn capture(&mut self, stamp_s: f64) -> Result<CameraFrame, SensorError>;
}

/// A pan-tilt head.
pub trait PanTiltHead {
    /// The measured joint angles, radians.
    fn state(&self) -> HeadState;
    /// Sets the target (radians, rad/s); the head moves there at its own speed limit.
    fn command(&mut self, command: &HeadCommand);
}

/// A mobile base.
pub trait BaseDrive {
    /// Sets the body twist (m/s, rad/s); the drive saturates it to its wheel limits.
    fn command(&mut self, twist: Twist2);
}

/// A manipulator arm.
pub trait Arm {
    /// The measured joints (radians or metres), contact point (metres) and force (newtons).
    fn state(&self) -> ArmState;
    /// Sets what the arm should do.
    fn command(&mut self, command: &ArmCommand);
}

/// Scripted scans: hands them out in order, then repeats the last; errors when empty.
#[derive(Debug, Clone, Default)]
pub struct FakeLaserScanner {
    /// Mount returned by [`LaserScanner::base_from_laser`].
    pub base_from_laser: Pose2,
    /// Scans still to hand out.
    pub scans: VecDeque<LaserScan>,
    last: Option<LaserScan>,
}

impl FakeLaserScanner {
    /// A scanner at `base_from_laser` that will return `scans` in order.
    pub fn new(base_from_laser: Pose2, scans: impl IntoIterator<Item = LaserScan>) -> Self {
        Self {
            base_from_laser,
            scans: scans.into_iter().collect(),
            last: None,
        }
    }
}

impl LaserScanner for FakeLaserScanner {
    fn base_from_laser(&self) -> Pose2 {
        self.base_from_laser
    }

    fn scan(&mut self) -> Result<LaserScan, SensorError> {
        if let Some(next) = self.scans.pop_front() {
            self.last = Some(next);
        }
        self.last
            .clone()
            .ok_or_else(|| SensorError::Unavailable("no scripted scan".into()))
    }
}

/// Scripted sonar readings: hands them out in order, then repeats the last; errors when
/// empty.
#[derive(Debug, Clone)]
pub struct FakeSonarRing {
    /// Returned by [`SonarRing::spec`].
    pub spec: SonarSpec,
    /// Readings still to hand out.
    pub readings: VecDeque<SonarReading>,
    last: Option<SonarReading>,
}

impl FakeSonarRing {
    /// A ring of `spec` that will return `readings` in order.
    pub fn new(spec: SonarSpec, readings: impl IntoIterator<Item = SonarReading>) -> Self {
        Self {
            spec,
            readings: readings.into_iter().collect(),
            last: None,
        }
    }
}

impl SonarRing for FakeSonarRing {
    fn spec(&self) -> &SonarSpec {
        &self.spec
    }

    fn read(&mut self) -> Result<SonarReading, SensorError> {
        if let Some(next) = self.readings.pop_front() {
            self.last = Some(next);
        }
        self.last
            .clone()
            .ok_or_else(|| SensorError::Unavailable("no scripted sonar reading".into()))
    }
}

/// Odometry and localisation at a settable pose.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FakeOdometry {
    /// Returned by [`WheelOdometer::odom_from_base`].
    pub odom_from_base: Pose2,
    /// Returned by [`Localiser::map_from_odom`].
    pub map_from_odom: Pose2,
}

impl WheelOdometer for FakeOdometry {
    fn odom_from_base(&self) -> Pose2 {
        self.odom_from_base
    }
}

impl Localiser for FakeOdometry {
    fn map_from_odom(&self) -> Pose2 {
        self.map_from_odom
    }
}

/// A camera returning one scripted frame (restamped), or failing when it has none.
#[derive(Debug, Clone, Default)]
pub struct FakeCamera {
    /// The frame to return.
    pub frame: Option<CameraFrame>,
    /// Frames captured so far.
    pub captures: u32,
}

impl Camera for FakeCamera {
    fn capture(&mut self, stamp_s: f64) -> Result<CameraFrame, SensorError> {
        self.captures += 1;
        let mut frame = self
            .frame
            .clone()
            .ok_or_else(|| SensorError::Unavailable("no scripted frame".into()))?;
        frame.stamp_s = stamp_s;
        Ok(frame)
    }
}

/// A head that reaches every target at once and remembers the commands.
#[derive(Debug, Clone, Default)]
pub struct FakeHead {
    /// Current joints.
    pub state: Option<HeadState>,
    /// Every command received.
    pub commands: Vec<HeadCommand>,
}

impl PanTiltHead for FakeHead {
    fn state(&self) -> HeadState {
        self.state.unwrap_or(HeadState {
            pan_rad: 0.0,
            tilt_rad: 0.0,
        })
    }

    fn command(&mut self, command: &HeadCommand) {
        self.state = Some(HeadState {
            pan_rad: command.pan_rad,
            tilt_rad: command.tilt_rad,
        });
        self.commands.push(*command);
    }
}

/// A base that remembers the twists it was given.
#[derive(Debug, Clone, Default)]
pub struct FakeBase {
    /// Every twist received.
    pub twists: Vec<Twist2>,
}

impl BaseDrive for FakeBase {
    fn command(&mut self, twist: Twist2) {
        self.twists.push(twist);
    }
}

/// An arm with a settable state that remembers its commands.
#[derive(Debug, Clone, Default)]
pub struct FakeArm {
    /// Returned by [`Arm::state`].
    pub state: Option<ArmState>,
    /// Every command received.
    pub commands: Vec<ArmCommand>,
}

impl Arm for FakeArm {
    fn state(&self) -> ArmState {
        self.state.clone().unwrap_or_else(ArmState::empty)
    }

    fn command(&mut self, command: &ArmCommand) {
        self.commands.push(command.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(stamp_s: f64) -> LaserScan {
        LaserScan {
            stamp_s,
            angle_min: 0.0,
            angle_increment: 0.01,
            range_min: 0.05,
            range_max: 10.0,
            ranges: vec![1.0; 3],
            labels: Vec::new(),
        }
    }

    #[test]
    fn the_fake_scanner_hands_out_its_scans_in_order_then_repeats_the_last() {
        let mut s = FakeLaserScanner::new(Pose2::default(), [scan(0.0), scan(0.1)]);
        let stamps: Vec<f64> = (0..3)
            .map(|_| s.scan().map_or(-1.0, |x| x.stamp_s))
            .collect();
        assert_eq!(stamps, [0.0, 0.1, 0.1]);
        assert!(FakeLaserScanner::default().scan().is_err());
    }

    #[test]
    fn the_fake_head_reaches_its_target_and_the_fake_base_remembers_twists() {
        let mut head = FakeHead::default();
        head.command(&HeadCommand {
            pan_rad: 0.3,
            tilt_rad: -0.1,
            max_rate_radps: None,
        });
        assert_eq!(head.state().pan_rad, 0.3);
        let mut base = FakeBase::default();
        base.command(Twist2 {
            v_mps: 0.2,
            omega_radps: 0.0,
        });
        assert_eq!(base.twists.len(), 1);
    }

    #[test]
    fn the_fake_sonar_ring_hands_out_its_readings_in_order_then_repeats_the_last() {
        let spec = SonarSpec::nomad200();
        let reading = |stamp_s: f64, range_m: f64| {
            let mut r = SonarReading::unfired(&spec);
            r.stamp_s = stamp_s;
            r.ranges_m[0] = range_m;
            r
        };
        let mut ring = FakeSonarRing::new(spec.clone(), [reading(0.0, 1.0), reading(0.04, 2.0)]);
        let got: Vec<(f64, f64)> = (0..3)
            .map(|_| {
                ring.read()
                    .map_or((-1.0, -1.0), |r| (r.stamp_s, r.ranges_m[0]))
            })
            .collect();
        assert_eq!(got, [(0.0, 1.0), (0.04, 2.0), (0.04, 2.0)]);
        assert_eq!(ring.spec().transducer_count, 16);
        assert!(FakeSonarRing::new(spec, []).read().is_err());
    }
}
