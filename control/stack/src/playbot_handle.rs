//! Seed 002 §4.1 in the Playbot stack: once the robot stands at the working distance,
//! the head looks at where the door estimate puts the handle, the cascade finds it in the
//! region the estimate predicts, and the keyslot's bearing (kept in the odometry frame)
//! tells the unlatch where along the face the lever is. With a colour camera, detections
//! whose saturation histogram does not match the template's are dropped first.

use doorsim_control::{HandleBearing, LeafInBase};
use doorsim_msgs::{CameraFrame, HeadCommand, HeadState, Point2, Pose2};
use doorsim_perception::GreyView;
use doorsim_perception::cascade::{Cascade, PixelBox};
use doorsim_perception::playbot::{
    ColourCheck, HandleConfig, HandleFix, KEYSLOT_BELOW_M, KEYSLOT_PROUD_M, SaturationTemplate,
    StereoMatch, TEMPLATE_ALONG_M, TEMPLATE_HEIGHT_M, box_in_image, handle_cascade,
    handle_saturation, localise_handle, template_corners,
};

/// Keyslot bearings kept; the head is free again once this many are in.
const FIXES_WANTED: usize = 3;
/// The head counts as settled within this of its target, radians.
const SETTLED_RAD: f64 = 0.6f64.to_radians();

/// A ray in the odometry frame: origin and unit direction, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
struct OdomRay {
    origin_m: [f64; 3],
    direction: [f64; 3],
    /// Distance to the keyslot along the ray from stereo, metres.
    range_m: Option<f64>,
}

/// `a_from_b` (planar, z kept) applied to a ray.
fn moved(a_from_b: Pose2, origin_m: [f64; 3], direction: [f64; 3]) -> OdomRay {
    let o = a_from_b.transform_point(Point2::new(origin_m[0], origin_m[1]));
    let d = a_from_b.transform_vector(Point2::new(direction[0], direction[1]));
    OdomRay {
        origin_m: [o.x, o.y, origin_m[2]],
        direction: [d.x, d.y, direction[2]],
        range_m: None,
    }
}

/// The handle look: the cascade, the bearings found so far and the latest fix.
pub(crate) struct HandleLook {
    cascade: Option<Cascade>,
    saturation: Option<SaturationTemplate>,
    config: HandleConfig,
    rays: Vec<OdomRay>,
    /// The fix of this tick's frame, for recordings.
    pub(crate) fix: Option<HandleFix>,
}

impl HandleLook {
    /// The look with the committed cascade (none if it does not parse: no look).
    pub(crate) fn new() -> Self {
        Self {
            cascade: handle_cascade().ok(),
            saturation: handle_saturation().ok(),
            config: HandleConfig::default(),
            rays: Vec::new(),
            fix: None,
        }
    }

    /// Whether the look still wants the head.
    pub(crate) fn looking(&self) -> bool {
        self.cascade.is_some() && self.rays.len() < FIXES_WANTED
    }

    /// The head command that points the camera at the template's centre on `leaf` (base
    /// frame), from the pan axis at `pan_axis_m` and a camera `camera_height_m` up.
    pub(crate) fn head(
        &self,
        leaf: &LeafInBase,
        pan_axis_m: Point2,
        camera_height_m: f64,
    ) -> HeadCommand {
        let target = template_point(
            leaf,
            0.5 * (TEMPLATE_ALONG_M[0] + TEMPLATE_ALONG_M[1]),
            0.0,
            0.5 * (TEMPLATE_HEIGHT_M[0] + TEMPLATE_HEIGHT_M[1]),
        );
        let to = Point2::new(target[0], target[1]) - pan_axis_m;
        HeadCommand {
            pan_rad: to.angle(),
            tilt_rad: (camera_height_m - target[2]).atan2(to.norm()),
            max_rate_radps: None,
        }
    }

    /// Looks for the handle in `frame` when the head has settled on `command`, keeping the
    /// keyslot's bearing in the odometry frame (`odom_from_base` now).
    pub(crate) fn observe(
        &mut self,
        frame: &CameraFrame,
        head: Option<HeadState>,
        command: &HeadCommand,
        leaf: &LeafInBase,
        odom_from_base: Pose2,
    ) {
        self.fix = None;
        let settled = head.is_some_and(|h| {
            (h.pan_rad - command.pan_rad).abs() <= SETTLED_RAD
                && (h.tilt_rad - command.tilt_rad).abs() <= SETTLED_RAD
        });
        let (Some(cascade), Some(grey), true) = (&self.cascade, &frame.grey, settled) else {
            return;
        };
        let k = &frame.intrinsics;
        let Some(predicted) = predicted_box(frame, leaf) else {
            return;
        };
        let view = GreyView {
            width: k.width as usize,
            height: k.height as usize,
            grey: &grey.grey,
        };
        let roi = PixelBox {
            u: predicted.u - predicted.width,
            v: predicted.v - predicted.height,
            width: 3.0 * predicted.width,
            height: 3.0 * predicted.height,
        };
        let colour = frame
            .colour
            .as_ref()
            .zip(self.saturation.as_ref())
            .map(|(c, template)| ColourCheck {
                rgb: &c.rgb,
                template,
            });
        let Some(fix) = localise_handle(cascade, view, colour, roi, predicted.width, &self.config)
        else {
            return;
        };
        let fix = fix.with_stereo_depth(frame, &StereoMatch::default());
        self.fix = Some(fix);
        if fix.keyslot_px.is_some() {
            let (o, d) = fix.keyslot_ray_in_base(frame);
            self.rays.push(OdomRay {
                range_m: fix.keyslot_range_m(frame),
                ..moved(odom_from_base, o, d)
            });
        }
    }

    /// The mean keyslot bearing seen from the base at `odom_from_base`, if any.
    pub(crate) fn bearing(&self, odom_from_base: Pose2) -> Option<HandleBearing> {
        if self.rays.is_empty() {
            return None;
        }
        let n = self.rays.len() as f64;
        let mean = |f: fn(&OdomRay) -> [f64; 3]| {
            let s = self
                .rays
                .iter()
                .map(f)
                .fold([0.0; 3], |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2]]);
            s.map(|x| x / n)
        };
        let ranges: Vec<f64> = self.rays.iter().filter_map(|r| r.range_m).collect();
        let range_m =
            (!ranges.is_empty()).then(|| ranges.iter().sum::<f64>() / ranges.len() as f64);
        let ray = moved(
            odom_from_base.inverse(),
            mean(|r| r.origin_m),
            mean(|r| r.direction),
        );
        let norm = ray
            .direction
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
            .max(1e-12);
        Some(HandleBearing {
            origin_m: ray.origin_m,
            direction: ray.direction.map(|x| x / norm),
            below_pivot_m: KEYSLOT_BELOW_M,
            off_face_m: KEYSLOT_PROUD_M,
            range_m,
        })
    }
}

/// A point of the handle template on `leaf` (base frame): `along` from the pivot towards
/// the hinge, `out` off the face, `up` above the lever's axis, metres.
fn template_point(leaf: &LeafInBase, along: f64, out: f64, up: f64) -> [f64; 3] {
    let n = leaf.normal_to_robot();
    let [x, y, z] = leaf.handle_m;
    let t = leaf.toward_hinge;
    [
        x + along * t.x + out * n.x,
        y + along * t.y + out * n.y,
        z + up,
    ]
}

/// Where the template on `leaf` falls in `frame`, pixels; `None` if any corner is behind
/// the camera or outside the image.
fn predicted_box(frame: &CameraFrame, leaf: &LeafInBase) -> Option<PixelBox> {
    let r = frame.base_from_optical.rotation;
    let t = frame.base_from_optical.translation_m;
    let corners = template_corners().map(|[along, out, up]| {
        let p = template_point(leaf, along, out, up);
        let d = [p[0] - t[0], p[1] - t[1], p[2] - t[2]];
        // optical = Rᵀ (p − t)
        std::array::from_fn(|j| (0..3).map(|i| r[i][j] * d[i]).sum())
    });
    box_in_image(corners, &frame.intrinsics)
}
