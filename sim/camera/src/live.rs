//! The scenario's camera on the live simulation: a renderer holding the world's mesh
//! (static part uploaded once, leaves and handles again when one moved), the pan-tilt
//! head as sensor and actuator, and the camera's own noise stream.

use crate::capture::{CameraState, capture, world_from_base};
use crate::config::CameraConfig;
use crate::scene::{SceneConfig, moving_scene_mesh, static_scene_mesh};
use doorsim_msgs::hal::{Camera, PanTiltHead, SensorError};
use doorsim_msgs::image::{ColourImage, DepthImage, GreyImage};
use doorsim_msgs::{CameraFrame, HeadCommand, HeadState, Pose3, StereoRight};
use doorsim_render::{Backend, Frame, PanTilt, Renderer};
use doorsim_sim::Sim;
use glam::DAffine3;
use rand_chacha::ChaCha8Rng;

/// Which images a frame hands to the stack (the recorder reads the frame itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Deliver {
    /// Grey images.
    pub grey: bool,
    /// Depth images.
    pub depth: bool,
}

/// A camera on its pan-tilt head, rendering the live world.
pub struct LiveCamera {
    config: CameraConfig,
    renderer: Result<Renderer, doorsim_render::RenderError>,
    head: PanTilt,
    rng: ChaCha8Rng,
    state: CameraState,
    /// The right camera's exposure and buffers, for a stereo pair.
    right_state: Option<CameraState>,
    deliver: Deliver,
    /// Time between the frames taken, seconds (the camera's period or longer).
    period_s: f64,
    /// Door angles the uploaded scene was built with, radians.
    door_angles_rad: Option<Vec<f64>>,
}

/// A [`LiveCamera`] seeing `sim` now: the [`Camera`] sensor of a trial.
pub struct SimCamera<'a> {
    /// The camera.
    pub camera: &'a mut LiveCamera,
    /// The world it sees.
    pub sim: &'a Sim,
    /// What the world looks like beyond its shapes.
    pub scene: &'a SceneConfig,
}

/// `a_from_b` of glam as the message type.
pub fn pose3(a_from_b: DAffine3) -> Pose3 {
    let m = a_from_b.matrix3;
    Pose3 {
        rotation: [0, 1, 2].map(|r| [m.x_axis[r], m.y_axis[r], m.z_axis[r]]),
        translation_m: a_from_b.translation.to_array(),
    }
}

impl LiveCamera {
    /// The camera `config` describes, taking a frame every `period_s` seconds (at least
    /// its own period), its head at the configured pan, tilt and waist; noise draws from
    /// `rng`. A renderer that cannot open is reported at the first frame.
    pub fn new(config: &CameraConfig, rng: ChaCha8Rng, deliver: Deliver, period_s: f64) -> Self {
        let mut head = PanTilt::new(config.head.clone());
        head.set_waist_rad(config.waist_rad);
        head.command(config.pan_tilt_rad[0], config.pan_tilt_rad[1]);
        let mut state = CameraState::new(config.exposure);
        if config.colour {
            let mut colour_rng = rng.clone();
            colour_rng.set_stream(1);
            state.colour_rng = Some(colour_rng);
        }
        Self {
            config: config.clone(),
            renderer: Renderer::new(Backend::Auto),
            head,
            rng,
            state,
            right_state: config
                .stereo_baseline_m
                .map(|_| CameraState::new(config.exposure)),
            deliver,
            period_s: period_s.max(config.period_s),
            door_angles_rad: None,
        }
    }

    /// Time between the frames taken, seconds.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The configuration.
    pub fn config(&self) -> &CameraConfig {
        &self.config
    }

    /// The head.
    pub fn head(&self) -> &PanTilt {
        &self.head
    }

    /// The last image as sensed (distorted, noisy).
    pub fn last_image(&self) -> &Frame {
        &self.state.image
    }

    /// Uploads the static scene once and the leaves and handles whenever one moved.
    fn update_meshes(
        renderer: &mut Renderer,
        last: &mut Option<Vec<f64>>,
        sim: &Sim,
        scene: &SceneConfig,
    ) -> Result<(), doorsim_render::RenderError> {
        let door_angles: Vec<f64> = (0..sim.door_count())
            .filter_map(|i| sim.door_truth(i).map(|d| d.opening_angle_rad))
            .collect();
        let moved = last.as_ref().is_none_or(|old| {
            old.len() != door_angles.len()
                || old
                    .iter()
                    .zip(&door_angles)
                    .any(|(a, b)| (a - b).abs() > 1e-6)
        });
        if last.is_none() {
            renderer.set_mesh(&static_scene_mesh(sim, scene))?;
        }
        if moved {
            renderer.set_moving_mesh(&moving_scene_mesh(sim, scene))?;
            *last = Some(door_angles);
        }
        Ok(())
    }

    /// Steps the head by one frame period, renders the actual camera at the true robot
    /// pose and returns the frame as the stack sees it: nominal intrinsics and mount.
    pub fn capture_live(
        &mut self,
        sim: &Sim,
        scene: &SceneConfig,
        stamp_s: f64,
    ) -> Result<CameraFrame, SensorError> {
        self.head.step(self.period_s);
        let renderer = self
            .renderer
            .as_mut()
            .map_err(|e| SensorError::Unavailable(e.to_string()))?;
        Self::update_meshes(renderer, &mut self.door_angles_rad, sim, scene)
            .map_err(|e| SensorError::Unavailable(format!("camera scene upload failed: {e}")))?;
        let base_from_optical = self.head.base_from_optical();
        let world_from_optical = world_from_base(sim.robot_pose()) * base_from_optical;
        capture(
            renderer,
            world_from_optical,
            &self.config.calibration,
            &scene.lighting,
            &self.config.noise,
            &mut self.state,
            &mut self.rng,
        )
        .map_err(|e| SensorError::Unavailable(format!("camera frame failed: {e}")))?;
        let intrinsics = self.config.calibration.nominal;
        let right = match (self.config.stereo_baseline_m, &mut self.right_state) {
            (Some(baseline_m), Some(state)) if self.deliver.grey => {
                let world_from_right =
                    world_from_optical * DAffine3::from_translation(glam::DVec3::X * baseline_m);
                let right = capture(
                    renderer,
                    world_from_right,
                    &self.config.calibration,
                    &scene.lighting,
                    &self.config.noise,
                    state,
                    &mut self.rng,
                )
                .map_err(|e| SensorError::Unavailable(format!("right camera frame failed: {e}")))?;
                Some(StereoRight {
                    baseline_m,
                    grey: GreyImage {
                        stamp_s,
                        intrinsics,
                        grey: right.grey.clone(),
                    },
                })
            }
            _ => None,
        };
        let image = &self.state.image;
        Ok(CameraFrame {
            stamp_s,
            intrinsics,
            base_from_optical: pose3(base_from_optical),
            grey: self.deliver.grey.then(|| GreyImage {
                stamp_s,
                intrinsics,
                grey: image.grey.clone(),
            }),
            depth: self.deliver.depth.then(|| DepthImage {
                stamp_s,
                intrinsics,
                depth_m: image.depth_m.clone(),
            }),
            right,
            colour: (self.deliver.grey && !image.rgb.is_empty()).then(|| ColourImage {
                stamp_s,
                intrinsics,
                rgb: image.rgb.clone(),
            }),
        })
    }
}

impl Camera for SimCamera<'_> {
    fn capture(&mut self, stamp_s: f64) -> Result<CameraFrame, SensorError> {
        self.camera.capture_live(self.sim, self.scene, stamp_s)
    }
}

impl PanTiltHead for LiveCamera {
    fn state(&self) -> HeadState {
        let [pan_rad, tilt_rad] = self.head.joints_rad();
        HeadState { pan_rad, tilt_rad }
    }

    fn command(&mut self, command: &HeadCommand) {
        self.head
            .command_at_rate(command.pan_rad, command.tilt_rad, command.max_rate_radps);
    }
}
