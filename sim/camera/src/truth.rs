//! Snapshots: a camera request, the rendered frame with its ground truth (every
//! transform of the chain, where door features land), and the image files.

use crate::capture::{CameraState, ExposureState, capture, world_from_base};
use crate::config::{CameraConfig, Exposure};
use crate::scene::{SceneConfig, scene_mesh};
use doorsim_msgs::{DoorEntry, Point2};
use doorsim_render::{
    Backend, Calibration, CameraNoise, Frame, INVALID_DEPTH_M, Intrinsics, PanTilt, PanTiltSpec,
    RadialDistortion, RenderError, Renderer,
};
use doorsim_sim::Sim;
use glam::{DAffine3, DMat4, DVec3};
use serde::Serialize;
use std::path::Path;

fn rows(a: DAffine3) -> [[f64; 4]; 4] {
    let m = DMat4::from(a).transpose();
    m.to_cols_array_2d()
}

/// The vertical edges of a door's frame, named `{jamb}_{side}`, in the map (metres).
///
/// `hinge_inside`/`lock_inside` are the jambs' inside corners. From outside the stops
/// cover the jambs' corners, so `hinge_outside`/`lock_outside` are the corners a sensor
/// there sees — the stops' inner corners, or the jambs' where the frame has no stops —
/// and `hinge_outside_jamb`/`lock_outside_jamb` are the covered jamb corners.
pub fn frame_corners(door: &DoorEntry) -> Vec<(String, Point2)> {
    let g = &door.geometry;
    let (y_in, y_out) = (g.frame_inside_y(), g.frame_outside_y());
    let w = door.width();
    let [hinge_edge, lock_edge] = door.outside_edges_x();
    [
        ("hinge_inside", 0.0, y_in),
        ("lock_inside", w, y_in),
        ("hinge_outside", hinge_edge, y_out),
        ("lock_outside", lock_edge, y_out),
        ("hinge_outside_jamb", 0.0, y_out),
        ("lock_outside_jamb", w, y_out),
    ]
    .into_iter()
    .map(|(name, x, y)| (name.to_string(), door.to_map(Point2::new(x, y))))
    .collect()
}

/// A named 3D point and where the camera sees it.
#[derive(Debug, Clone, Serialize)]
pub struct ImagePoint {
    /// What it is.
    pub name: String,
    /// Position in the map (z up), metres.
    pub point_in_map: [f64; 3],
    /// Where it appears in the image (u right, v down, pixels): the actual camera's
    /// projection through its lens distortion, when in front of the camera.
    pub pixel: Option<[f64; 2]>,
    /// Whether it is inside the image and not hidden (rendered depth within 3 cm).
    pub visible: bool,
}

/// The camera's ground truth at the snapshot.
#[derive(Debug, Clone, Serialize)]
pub struct CameraTruth {
    /// Adapter that rendered the frame.
    pub adapter: String,
    /// Intrinsics perception is told (nominal).
    pub intrinsics: Intrinsics,
    /// Intrinsics that formed the image (nominal plus the calibration error).
    pub actual_intrinsics: Intrinsics,
    /// The lens's actual radial distortion (perception is told none).
    pub distortion: RadialDistortion,
    /// Exposure gain of the frame.
    pub exposure_gain: f32,
    /// Pan and tilt joint angles, radians.
    pub pan_tilt_rad: [f64; 2],
    /// Extrinsics as row-major 4×4 matrices (metres): the chain
    /// `world_from_base · base_from_pan · pan_from_tilt · tilt_from_camera · camera_from_optical`.
    pub world_from_base: [[f64; 4]; 4],
    /// Pan frame on the base.
    pub base_from_pan: [[f64; 4]; 4],
    /// Tilt frame on the pan frame.
    pub pan_from_tilt: [[f64; 4]; 4],
    /// Camera body (x forward) on the tilt frame.
    pub tilt_from_camera: [[f64; 4]; 4],
    /// Optical frame (z forward, x right, y down) on the camera body.
    pub camera_from_optical: [[f64; 4]; 4],
    /// The composed `world_from_optical`, nominal (what perception is told).
    pub world_from_optical: [[f64; 4]; 4],
    /// Where the optical frame actually was (the mount error applied).
    pub actual_world_from_optical: [[f64; 4]; 4],
    /// The mount error behind it.
    pub mount_error: doorsim_render::MountError,
    /// Door frame corners (floor and head of each edge [`frame_corners`] names) and
    /// handles, in the image.
    pub door_features: Vec<ImagePoint>,
    /// Depth value meaning "no measurement", metres.
    pub invalid_depth_m: f32,
}

/// What to render.
#[derive(Debug, Clone)]
pub struct CameraRequest {
    /// Nominal and actual intrinsics and the lens distortion.
    pub calibration: Calibration,
    /// Exposure control; automatic exposure settles over up to 8 frames first.
    pub exposure: Exposure,
    /// Head.
    pub head: PanTiltSpec,
    /// The arm's waist angle, radians (heads on a waist).
    pub waist_rad: f64,
    /// Pan, tilt, radians (clamped to the limits).
    pub pan_tilt_rad: [f64; 2],
    /// Backend.
    pub backend: Backend,
    /// Sensor noise applied to the rendered frame.
    pub noise: CameraNoise,
}

impl CameraRequest {
    /// The scenario's own camera, as its `[camera]` section describes it.
    pub fn from_config(config: &CameraConfig, backend: Backend) -> Self {
        Self {
            calibration: config.calibration,
            exposure: config.exposure,
            head: config.head.clone(),
            waist_rad: config.waist_rad,
            pan_tilt_rad: config.pan_tilt_rad,
            backend,
            noise: config.noise,
        }
    }
}

/// Renders the camera at the sim's current instant; noise draws from `rng`. The camera
/// truth (feature visibility) is taken from the noise-free frame.
pub fn shoot<R: rand::Rng + ?Sized>(
    sim: &Sim,
    scene: &SceneConfig,
    request: &CameraRequest,
    rng: &mut R,
) -> Result<(Frame, CameraTruth), RenderError> {
    let mut renderer = Renderer::new(request.backend)?;
    let heights = scene.heights;
    renderer.set_mesh(&scene_mesh(sim, scene))?;
    let mut head = PanTilt::new(request.head.clone());
    head.set_waist_rad(request.waist_rad);
    head.command(request.pan_tilt_rad[0], request.pan_tilt_rad[1]);
    head.step(1e3);
    let world_from_base = world_from_base(sim.robot_pose());
    let world_from_optical = world_from_base * head.base_from_optical();
    let calibration = request.calibration;
    let mut state = CameraState::new(request.exposure);
    if let ExposureState::Auto(_) = state.exposure {
        // Let automatic exposure settle as it would over a camera's first frames.
        for _ in 0..8 {
            let before = state.exposure.gain();
            capture(
                &mut renderer,
                world_from_optical,
                &calibration,
                &scene.lighting,
                &CameraNoise::NONE,
                &mut state,
                rng,
            )?;
            if (state.exposure.gain() - before).abs() <= 0.01 * before {
                break;
            }
        }
    }
    let exposure_gain = state.exposure.gain();
    let image = capture(
        &mut renderer,
        world_from_optical,
        &calibration,
        &scene.lighting,
        &request.noise,
        &mut state,
        rng,
    )?
    .clone();
    let frame = &state.clean;
    let k = calibration.actual;
    // Features land where the actual camera (intrinsics, mount, lens) puts them.
    let actual_world_from_optical = calibration.actual_world_from_optical(world_from_optical);
    let optical_from_world = actual_world_from_optical.inverse();
    let mut door_features = Vec::new();
    let head_z = f64::from(heights.door_m);
    for i in 0..sim.door_count() {
        let (Some(door), Some(truth)) = (sim.door_entry(i), sim.door_truth(i)) else {
            continue;
        };
        let g = &door.geometry;
        let mut points: Vec<(String, DVec3)> = Vec::new();
        for (name, p) in frame_corners(door) {
            for (level, z) in [("floor", 0.0), ("head", head_z)] {
                points.push((
                    format!("{}/frame/{name}_{level}", door.id),
                    DVec3::new(p.x, p.y, z),
                ));
            }
        }
        let (sin, cos) = truth.opening_angle_rad.sin_cos();
        let along = g.leaf_reach() - g.handle_offset;
        for (face, v) in [("inside", 0.055), ("outside", -g.leaf_thickness - 0.055)] {
            let c = door.to_map(Point2::new(along * cos - v * sin, along * sin + v * cos));
            points.push((
                format!("{}/handle/{face}", door.id),
                DVec3::new(c.x, c.y, g.handle_height),
            ));
        }
        for (name, p) in points {
            let in_optical = optical_from_world.transform_point3(p);
            let pinhole = k.project(in_optical.to_array());
            let pixel = pinhole.map(|[u, v]| {
                let d = &calibration.distortion;
                let (x, y) = d.distort((u - k.cx) / k.fx, (v - k.cy) / k.fy);
                [k.fx * x + k.cx, k.fy * y + k.cy]
            });
            let visible = pinhole.is_some_and(|[u, v]| {
                let (iu, iv) = (u.round(), v.round());
                iu >= 0.0 && iv >= 0.0 && iu < f64::from(k.width) && iv < f64::from(k.height) && {
                    let d = frame.depth_at(iu as u32, iv as u32);
                    d != INVALID_DEPTH_M && (f64::from(d) - in_optical.z).abs() < 0.03
                }
            }) && pixel.is_some_and(|[u, v]| {
                (0.0..f64::from(k.width)).contains(&u) && (0.0..f64::from(k.height)).contains(&v)
            });
            door_features.push(ImagePoint {
                name,
                point_in_map: p.to_array(),
                pixel,
                visible,
            });
        }
    }
    let truth = CameraTruth {
        adapter: renderer.adapter_name().to_string(),
        intrinsics: calibration.nominal,
        actual_intrinsics: k,
        distortion: calibration.distortion,
        exposure_gain,
        pan_tilt_rad: head.joints_rad(),
        world_from_base: rows(world_from_base),
        base_from_pan: rows(head.base_from_pan()),
        pan_from_tilt: rows(head.pan_from_tilt()),
        tilt_from_camera: rows(head.tilt_from_camera()),
        camera_from_optical: rows(doorsim_render::camera_from_optical()),
        world_from_optical: rows(world_from_optical),
        actual_world_from_optical: rows(actual_world_from_optical),
        mount_error: calibration.mount_error,
        door_features,
        invalid_depth_m: INVALID_DEPTH_M,
    };
    Ok((image, truth))
}

/// Why the image files could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ImageWriteError {
    /// The frame's buffers do not match its size.
    #[error("{0} image has the wrong size")]
    Size(&'static str),
    /// A PNG could not be encoded or written.
    #[error("{path}: {source}")]
    Png {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: image::ImageError,
    },
    /// The `.npy` file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Writes `gray.png` (8-bit), `depth_mm.png` (16-bit millimetres, 0 invalid) and
/// `depth_m.npy` (float32 metres, lossless; opens with `numpy.load`).
pub fn write_images(dir: &Path, frame: &Frame) -> Result<(), ImageWriteError> {
    let png = |name: &str| {
        let path = dir.join(name);
        move |source| ImageWriteError::Png { path, source }
    };
    let grey = image::GrayImage::from_raw(frame.width, frame.height, frame.grey.clone())
        .ok_or(ImageWriteError::Size("grey"))?;
    grey.save(dir.join("gray.png")).map_err(png("gray.png"))?;
    let depth = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
        frame.width,
        frame.height,
        frame.depth_mm(),
    )
    .ok_or(ImageWriteError::Size("depth"))?;
    depth
        .save(dir.join("depth_mm.png"))
        .map_err(png("depth_mm.png"))?;
    let npy = dir.join("depth_m.npy");
    std::fs::write(&npy, npy_f32(frame.height, frame.width, &frame.depth_m))
        .map_err(|source| ImageWriteError::Io { path: npy, source })
}

/// A NumPy `.npy` (format 1.0) file of a row-major float32 `rows × cols` array.
fn npy_f32(rows: u32, cols: u32, data: &[f32]) -> Vec<u8> {
    let mut header =
        format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // Magic (6) + version (2) + header length (2) + header, padded to 64 bytes with '\n' last.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_aligned_and_describes_the_array() {
        let bytes = npy_f32(2, 3, &[0.0; 6]);
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
        assert!(header.contains("'shape': (2, 3)") && header.ends_with('\n'));
        assert_eq!(bytes.len(), 10 + header_len + 24);
    }
}
