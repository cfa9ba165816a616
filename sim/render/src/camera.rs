//! Pinhole cameras and the pan-tilt head they sit on (REP-103 frames; the optical frame
//! has z forward, x right, y down).

use glam::{DAffine3, DMat3, DVec3};
use serde::{Deserialize, Serialize};

pub use doorsim_msgs::image::Intrinsics;

/// `camera_from_optical`: REP-103 camera body frame (x forward, y left, z up) from the
/// optical frame (z forward, x right, y down).
pub fn camera_from_optical() -> DAffine3 {
    DAffine3::from_mat3(DMat3::from_cols(
        DVec3::new(0.0, -1.0, 0.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(1.0, 0.0, 0.0),
    ))
}

/// The arm's waist a pan-tilt unit rides on (Playbot, seed 002 §2 and Fig. 2: turning the
/// waist turns the pan-tilt unit and the camera about the waist's vertical axis).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaistMount {
    /// Waist axis position in the base frame, metres.
    pub base_from_waist_m: [f64; 3],
}

/// A pan-tilt unit between the robot base (or the arm's waist) and the camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanTiltSpec {
    /// The waist it rides on; none when it sits on the base.
    #[serde(default)]
    pub waist: Option<WaistMount>,
    /// Pan axis position in the base frame, metres (x forward, y left, z up); in the waist
    /// frame at waist angle 0 when it rides on a waist.
    pub base_from_pan_m: [f64; 3],
    /// Yaw of the pan zero direction in the base frame (the waist frame on a waist),
    /// radians.
    #[serde(default)]
    pub base_from_pan_yaw_rad: f64,
    /// Tilt axis height above the pan frame's origin, metres.
    #[serde(default)]
    pub pan_from_tilt_z_m: f64,
    /// Camera position in the tilt frame, metres.
    #[serde(default)]
    pub tilt_from_camera_m: [f64; 3],
    /// Pan joint limits, radians (positive turns left).
    pub pan_limits_rad: [f64; 2],
    /// Tilt joint limits, radians (positive looks down, REP-103 pitch).
    pub tilt_limits_rad: [f64; 2],
    /// Largest joint speed, rad/s.
    pub max_speed_radps: f64,
}

impl PanTiltSpec {
    /// A head like Playbot's: camera 1.2 m above the floor on a pan-tilt unit on the base,
    /// ±150° pan, −30°…+60° tilt, 1.5 rad/s (seed 002; [`Self::playbot_waist`] puts it on
    /// the arm's waist).
    pub fn playbot_like() -> Self {
        Self {
            waist: None,
            base_from_pan_m: [0.1, 0.0, 1.1],
            base_from_pan_yaw_rad: 0.0,
            pan_from_tilt_z_m: 0.1,
            tilt_from_camera_m: [0.05, 0.0, 0.0],
            pan_limits_rad: [-150f64.to_radians(), 150f64.to_radians()],
            tilt_limits_rad: [-30f64.to_radians(), 60f64.to_radians()],
            max_speed_radps: 1.5,
        }
    }

    /// Playbot's actual mounting: the same unit on the waist of the arm, whose axis stands
    /// 0.25 m right of the base centre; the pan axis sits 0.15 m forward of the waist axis
    /// (the camera 0.05 m further) and the camera 1.2 m above the floor.
    pub fn playbot_waist() -> Self {
        Self {
            waist: Some(WaistMount {
                base_from_waist_m: [0.1, -0.25, 0.8],
            }),
            base_from_pan_m: [0.15, 0.0, 0.3],
            ..Self::playbot_like()
        }
    }

    /// A TurtleBot-2-like fixed Kinect mount (seed 003 §4): no pan or tilt, the optical
    /// centre 0.45 m above the floor and 0.08 m ahead of the base centre, level.
    pub fn turtlebot_kinect() -> Self {
        Self {
            waist: None,
            base_from_pan_m: [0.08, 0.0, 0.45],
            base_from_pan_yaw_rad: 0.0,
            pan_from_tilt_z_m: 0.0,
            tilt_from_camera_m: [0.0, 0.0, 0.0],
            pan_limits_rad: [0.0, 0.0],
            tilt_limits_rad: [0.0, 0.0],
            max_speed_radps: 0.0,
        }
    }

    /// Every head preset's name.
    pub const PRESETS: [&'static str; 3] = ["playbot", "playbot_waist", "turtlebot_kinect"];

    /// A head preset by name: `playbot` (on the base), `playbot_waist` or
    /// `turtlebot_kinect`.
    pub fn preset(name: &str) -> Result<Self, String> {
        match name {
            "playbot" => Ok(Self::playbot_like()),
            "playbot_waist" => Ok(Self::playbot_waist()),
            "turtlebot_kinect" => Ok(Self::turtlebot_kinect()),
            other => Err(format!(
                "unknown head '{other}' (known: {})",
                Self::PRESETS.join(", ")
            )),
        }
    }
}

/// The joint state of a pan-tilt unit: where it is and where it is told to go.
#[derive(Debug, Clone, PartialEq)]
pub struct PanTilt {
    spec: PanTiltSpec,
    pan_rad: f64,
    tilt_rad: f64,
    target: [f64; 2],
    waist_rad: f64,
    /// Speed asked for with the current target, rad/s (never above the spec's).
    rate_radps: Option<f64>,
}

impl PanTilt {
    /// A head at (0, 0).
    pub fn new(spec: PanTiltSpec) -> Self {
        Self {
            spec,
            pan_rad: 0.0,
            tilt_rad: 0.0,
            target: [0.0, 0.0],
            waist_rad: 0.0,
            rate_radps: None,
        }
    }

    /// Sets the arm's waist angle, radians (positive turns left); no effect on a unit
    /// that sits on the base.
    pub fn set_waist_rad(&mut self, waist_rad: f64) {
        self.waist_rad = waist_rad;
    }

    /// Commands joint angles, radians; clamped to the limits.
    pub fn command(&mut self, pan_rad: f64, tilt_rad: f64) {
        let [p0, p1] = self.spec.pan_limits_rad;
        let [t0, t1] = self.spec.tilt_limits_rad;
        self.target = [pan_rad.clamp(p0, p1), tilt_rad.clamp(t0, t1)];
        self.rate_radps = None;
    }

    /// Commands joint angles, radians (clamped to the limits), to be reached at most at
    /// `rate_radps` (and never above the head's own speed limit).
    pub fn command_at_rate(&mut self, pan_rad: f64, tilt_rad: f64, rate_radps: Option<f64>) {
        self.command(pan_rad, tilt_rad);
        self.rate_radps = rate_radps.filter(|r| r.is_finite() && *r >= 0.0);
    }

    /// Moves towards the command at the speed limit for `dt_s` seconds.
    pub fn step(&mut self, dt_s: f64) {
        let speed = self.rate_radps.map_or(self.spec.max_speed_radps, |r| {
            r.min(self.spec.max_speed_radps)
        });
        let max = speed * dt_s;
        self.pan_rad += (self.target[0] - self.pan_rad).clamp(-max, max);
        self.tilt_rad += (self.target[1] - self.tilt_rad).clamp(-max, max);
    }

    /// Current (pan, tilt), radians.
    pub fn joints_rad(&self) -> [f64; 2] {
        [self.pan_rad, self.tilt_rad]
    }

    /// `base_from_pan`: the pan frame, turned by the pan angle about z (and, on a waist,
    /// carried round the waist axis by the waist angle).
    pub fn base_from_pan(&self) -> DAffine3 {
        let mount = DAffine3::from_translation(DVec3::from_array(self.spec.base_from_pan_m))
            * DAffine3::from_rotation_z(self.spec.base_from_pan_yaw_rad + self.pan_rad);
        match self.spec.waist {
            None => mount,
            Some(w) => {
                DAffine3::from_translation(DVec3::from_array(w.base_from_waist_m))
                    * DAffine3::from_rotation_z(self.waist_rad)
                    * mount
            }
        }
    }

    /// `pan_from_tilt`: the tilt frame, pitched by the tilt angle about y (positive down).
    pub fn pan_from_tilt(&self) -> DAffine3 {
        DAffine3::from_translation(DVec3::new(0.0, 0.0, self.spec.pan_from_tilt_z_m))
            * DAffine3::from_rotation_y(self.tilt_rad)
    }

    /// `tilt_from_camera`: the camera body frame (x forward) on the tilt frame.
    pub fn tilt_from_camera(&self) -> DAffine3 {
        DAffine3::from_translation(DVec3::from_array(self.spec.tilt_from_camera_m))
    }

    /// `base_from_optical`: the whole chain down to the optical frame.
    pub fn base_from_optical(&self) -> DAffine3 {
        self.base_from_pan()
            * self.pan_from_tilt()
            * self.tilt_from_camera()
            * camera_from_optical()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn optical_z_looks_along_camera_x() {
        let p = camera_from_optical().transform_point3(DVec3::new(0.0, 0.0, 2.0));
        assert!((p - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12);
        // Optical x (right) is camera −y, optical y (down) is camera −z.
        let r = camera_from_optical().transform_vector3(DVec3::X);
        assert!((r - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12);
        let d = camera_from_optical().transform_vector3(DVec3::Y);
        assert!((d - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-12);
    }

    #[test]
    fn pan_tilt_respects_limits_and_speed() {
        let mut head = PanTilt::new(PanTiltSpec::playbot_like());
        head.command(10.0, -10.0);
        head.step(0.1);
        let [pan, tilt] = head.joints_rad();
        assert!((pan - 0.15).abs() < 1e-12 && (tilt + 0.15).abs() < 1e-12);
        for _ in 0..100 {
            head.step(0.1);
        }
        let [pan, tilt] = head.joints_rad();
        assert!((pan - 150f64.to_radians()).abs() < 1e-12);
        assert!((tilt + 30f64.to_radians()).abs() < 1e-12);
        // Panning left by 90° points the optical axis along base +y.
        head.command(std::f64::consts::FRAC_PI_2, 0.0);
        for _ in 0..100 {
            head.step(0.1);
        }
        let axis = head.base_from_optical().transform_vector3(DVec3::Z);
        assert!((axis - DVec3::Y).length() < 1e-9, "{axis}");
    }

    #[test]
    fn turning_the_waist_carries_the_camera_round_the_waist_axis() {
        let mut head = PanTilt::new(PanTiltSpec::playbot_waist());
        let camera = |h: &PanTilt| h.base_from_optical().translation;
        let at_zero = camera(&head);
        head.set_waist_rad(std::f64::consts::FRAC_PI_2);
        let turned = camera(&head);
        let axis = DVec3::new(0.1, -0.25, 0.0);
        let (r0, r1) = (at_zero - axis, turned - axis);
        // Same height, same distance from the axis, a quarter turn round it.
        assert!((r0.z - r1.z).abs() < 1e-12);
        assert!((r0.truncate().length() - r1.truncate().length()).abs() < 1e-12);
        assert!(r0.truncate().dot(r1.truncate()).abs() < 1e-12);
        // And the optical axis turns with it.
        let view = head.base_from_optical().transform_vector3(DVec3::Z);
        assert!((view - DVec3::Y).length() < 1e-9, "{view}");
        // A unit on the base ignores the waist.
        let mut base = PanTilt::new(PanTiltSpec::playbot_like());
        let before = base.base_from_optical();
        base.set_waist_rad(1.0);
        assert_eq!(before, base.base_from_optical());
    }
}
