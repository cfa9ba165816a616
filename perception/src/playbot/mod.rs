//! Seed 002's active door-frame localisation (Andreopoulos and Tsotsos, Playbot):
//! the two-rectangle door model (§3.2), corners by Good Features to Track and Canny
//! lines in a sweep of pan-tilt views (§3.3), the multiscale hypothesize-and-test search
//! on the corners' beams scored by eqs. 1–2 (§3.4), and the phase settings of §3.5/§5.
//!
//! Everything is in the base frame (the paper's WHEELCHAIR CENTER: x forward, y left, z
//! up, on the floor); the views come with the head's measured `base_from_optical` and
//! the nominal intrinsics only.

mod handle;
mod model;
mod saturation;
mod search;
mod stereo;
mod views;

pub use handle::{
    ColourCheck, HandleConfig, HandleFix, KEYSLOT_BELOW_M, KEYSLOT_PROUD_M, LEVER_OUT_M,
    TEMPLATE_ALONG_M, TEMPLATE_HEIGHT_M, box_in_image, handle_cascade, localise_handle,
    template_corners,
};
pub use model::{FrameFace, FrameModel};
pub use saturation::{
    REJECT_QUANTILE, SATURATION_BINS, SaturationHistogram, SaturationTemplate, handle_saturation,
    saturation,
};
pub use search::{FrameHypothesis, SearchParams, SearchRegion, SearchStats, search};
pub use stereo::{StereoMatch, depth_from_disparity, disparity};
pub use views::{Beam, FeatureConfig, View};

use crate::DoorEstimate;
use doorsim_msgs::{DoorEntry, Point2, Pose2};
use serde::{Deserialize, Serialize};

/// One phase's search settings (§5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSearch {
    /// The region's half-extents about its mean, metres: Zvar (forward), Xvar
    /// (lateral), Yvar (height).
    pub centre_var_m: [f64; 3],
    /// degreeVar, radians.
    pub yaw_var_rad: f64,
    /// grainSizeDist, grainSizeAngle, scales, radius and M′.
    pub params: SearchParams,
}

impl PhaseSearch {
    /// Phase I (§5): Xvar = 200 cm, Yvar = 3 cm, degreeVar = 45°, grains 1 cm and 1°, 5
    /// scales. Zvar is 120 cm about Zmean = 300 cm where the paper has 50 cm: its starts
    /// 2.5–3.5 m out, ±2 m aside and turned ±30° put the door centre 1.8–4.2 m ahead.
    pub fn phase_one() -> Self {
        Self {
            centre_var_m: [1.2, 2.0, 0.03],
            yaw_var_rad: 45f64.to_radians(),
            params: SearchParams::default(),
        }
    }

    /// Phases II and III (§5): Xvar = Zvar = 50 cm, Yvar = 5 cm, degreeVar = 20°, about
    /// the previous phase's door moved by odometry; grains 0.5 cm / 0.25 cm and 0.5°.
    pub fn later_phase(grain_dist_m: f64) -> Self {
        Self {
            centre_var_m: [0.5, 0.5, 0.05],
            yaw_var_rad: 20f64.to_radians(),
            params: SearchParams {
                grain_dist_m,
                grain_angle_rad: 0.5f64.to_radians(),
                ..SearchParams::default()
            },
        }
    }

    /// The settings of phase `phase` (1, 2, later; §5: grains 1 / 0.5 / 0.25 cm).
    pub fn of_phase(phase: u32) -> Self {
        match phase {
            1 => Self::phase_one(),
            2 => Self::later_phase(0.005),
            _ => Self::later_phase(0.0025),
        }
    }

    /// Phase I's region: Zmean = 3 m ahead, Xmean = 0, Ymean = the model centre's
    /// height, degreeMean = 0.
    pub fn first_region(&self, model: &FrameModel) -> SearchRegion {
        self.region_about([3.0, 0.0, model.centre().z], 0.0)
    }

    /// The region about a door centre expected at `centre_in_base_m` with yaw
    /// `yaw_rad`.
    pub fn region_about(&self, centre_in_base_m: [f64; 3], yaw_rad: f64) -> SearchRegion {
        SearchRegion {
            centre_mean_m: centre_in_base_m,
            centre_var_m: self.centre_var_m,
            yaw_mean_rad: yaw_rad,
            yaw_var_rad: self.yaw_var_rad,
        }
    }
}

/// The face of `door`'s frame a robot believed at `map_from_base` looks at.
pub fn face_seen(door: &DoorEntry, map_from_base: Pose2) -> FrameFace {
    if door.from_map(map_from_base.translation()).y > 0.0 {
        FrameFace::Inside
    } else {
        FrameFace::Outside
    }
}

/// A found frame as a door estimate: the door database's hinge and lock placed on the
/// hypothesis (the hinge on the side the database, through the believed pose, has it),
/// the leaf closed (Playbot looks for closed doors).
pub fn door_estimate(
    stamp_s: f64,
    door: &DoorEntry,
    believed_map_from_base: Pose2,
    face: FrameFace,
    found: &FrameHypothesis,
) -> DoorEstimate {
    let (sin, cos) = found.yaw_rad.sin_cos();
    let across = Point2::new(sin, -cos);
    let believed_axis = believed_map_from_base
        .inverse()
        .transform_vector(door.axis());
    let axis = if across.dot(believed_axis) >= 0.0 {
        across
    } else {
        across.scale(-1.0)
    };
    let swing_normal = axis.perp().scale(door.swing_sign());
    let centre = face.centre_in_door(door);
    let [x, y, _] = found.centre_in_base_m;
    let hinge = Point2::new(x, y) - axis.scale(centre.x) - swing_normal.scale(centre.y);
    let base_from_door = Pose2::from_parts(hinge, axis.angle());
    let map_from_base = door.map_from_door() * base_from_door.inverse();
    DoorEstimate::from_map_pose(stamp_s, door, map_from_base, 0.0)
}

#[cfg(test)]
mod tests;
