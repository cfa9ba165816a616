//! Seed 002 §4.1: the handle in a close view of the leaf. A boosted cascade (trained in
//! the repository on rendered crops, `doorsim train handle`) finds the handle template —
//! the lever above its key plate — in a region the door estimate predicts; Canny edges
//! and the Hough transform give the lever's upper and lower edges and so its medial line;
//! the keyslot is the darkest small region of the plate below it. The keyslot's pixel is
//! the handle's pivot column; [`HandleFix::keyslot_ray_in_base`] turns it into a bearing
//! in the base frame, which the arm's face probe closes to a point (the paper takes the
//! keyslot's depth from its stereo pair, §4.2). Where the camera gives colour, detections
//! whose normalised S-channel histogram intersects the template's too little are dropped
//! first, as the paper removes false positives ([`SaturationTemplate`]).

use super::saturation::SaturationTemplate;
use super::stereo::{StereoMatch, depth_from_disparity, disparity};
use crate::cascade::{Cascade, DetectParams, IntegralImage, PixelBox, detect};
use crate::corners::GreyView;
use doorsim_msgs::CameraFrame;
use doorsim_msgs::image::Intrinsics;
use image::GrayImage;
use imageproc::hough::{LineDetectionOptions, detect_lines};
use serde::{Deserialize, Serialize};

/// The committed cascade (`assets/models/handle_cascade.json`).
const CASCADE_JSON: &str = include_str!("../../../assets/models/handle_cascade.json");

/// The handle template in the leaf, metres: along the face from the pivot (towards the
/// hinge positive) and height from the lever's axis: the lever, its key plate and keyslot.
pub const TEMPLATE_ALONG_M: [f64; 2] = [-0.03, 0.14];
/// Heights of the template about the lever's axis, metres.
pub const TEMPLATE_HEIGHT_M: [f64; 2] = [-0.21, 0.02];
/// The keyslot's centre below the lever's axis, metres.
pub const KEYSLOT_BELOW_M: f64 = 0.15;
/// How far the keyslot stands off the leaf's face, metres (on its 6 mm key plate).
pub const KEYSLOT_PROUD_M: f64 = 0.007;

/// How far the lever's front stands off the face, metres.
pub const LEVER_OUT_M: f64 = 0.065;

/// The template's eight corners as (along the face from the pivot towards the hinge, off
/// the face, above the lever's axis), metres.
pub fn template_corners() -> impl Iterator<Item = [f64; 3]> {
    TEMPLATE_ALONG_M.into_iter().flat_map(|along| {
        TEMPLATE_HEIGHT_M
            .into_iter()
            .flat_map(move |up| [0.0, LEVER_OUT_M].map(|out| [along, out, up]))
    })
}

/// The bounding box of `points_in_optical` (optical frame, metres) in the image of `k`;
/// `None` when a point is under 10 cm before the camera or the box leaves the image.
pub fn box_in_image(
    points_in_optical: impl IntoIterator<Item = [f64; 3]>,
    k: &Intrinsics,
) -> Option<PixelBox> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for [x, y, z] in points_in_optical {
        if z < 0.1 {
            return None;
        }
        let uv = [k.fx * x / z + k.cx, k.fy * y / z + k.cy];
        for i in 0..2 {
            lo[i] = lo[i].min(uv[i]);
            hi[i] = hi[i].max(uv[i]);
        }
    }
    let inside =
        lo[0] >= 0.0 && lo[1] >= 0.0 && hi[0] < f64::from(k.width) && hi[1] < f64::from(k.height);
    inside.then_some(PixelBox {
        u: lo[0],
        v: lo[1],
        width: hi[0] - lo[0],
        height: hi[1] - lo[1],
    })
}

/// The committed handle cascade.
pub fn handle_cascade() -> Result<Cascade, serde_json::Error> {
    serde_json::from_str(CASCADE_JSON)
}

/// Settings of the handle localiser.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandleConfig {
    /// Scales searched about the expected one, as factors (low, high).
    pub scale_range: [f64; 2],
    /// Sliding-window settings (its `scales` are replaced by the expected range).
    pub detect: DetectParams,
    /// Canny thresholds on the lever band, grey levels.
    pub canny: [f32; 2],
    /// Hough votes a lever edge needs, as a fraction of the box's width.
    pub hough_votes: f64,
    /// How far from horizontal a lever edge may be, degrees.
    pub max_tilt_deg: u32,
    /// The keyslot must be this much darker than the plate around it (mean ratio).
    pub keyslot_contrast: f64,
}

impl Default for HandleConfig {
    fn default() -> Self {
        Self {
            scale_range: [0.7, 1.45],
            detect: DetectParams::default(),
            canny: [20.0, 50.0],
            hough_votes: 0.35,
            max_tilt_deg: 25,
            keyslot_contrast: 0.75,
        }
    }
}

/// A handle found in a frame, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandleFix {
    /// The cascade's grouped box.
    pub bbox: PixelBox,
    /// Raw windows behind it.
    pub neighbours: usize,
    /// The lever's medial line, between its upper and lower edges: two points.
    pub medial_px: Option<[[f64; 2]; 2]>,
    /// The keyslot's centre.
    pub keyslot_px: Option<[f64; 2]>,
    /// The keyslot's depth along the optical axis from the stereo pair, metres.
    pub keyslot_depth_m: Option<f64>,
    /// The box's S-histogram intersection with the template, where the frame had colour.
    #[serde(default)]
    pub saturation_match: Option<f64>,
}

/// The colour image of a frame (interleaved RGB, the grey image's size) and the handle's
/// saturation template.
#[derive(Debug, Clone, Copy)]
pub struct ColourCheck<'a> {
    /// Red, green, blue of each pixel, row-major.
    pub rgb: &'a [u8],
    /// The template detections are checked against.
    pub template: &'a SaturationTemplate,
}

/// Finds the handle in `grey` within `roi`, where the template is expected about
/// `expected_width_px` wide: the best-supported detection that passes the colour check,
/// where one is given.
pub fn localise_handle(
    cascade: &Cascade,
    grey: GreyView<'_>,
    colour: Option<ColourCheck<'_>>,
    roi: PixelBox,
    expected_width_px: f64,
    config: &HandleConfig,
) -> Option<HandleFix> {
    let ii = IntegralImage::new(grey.width, grey.height, grey.grey);
    let scale = expected_width_px / f64::from(cascade.window[0].max(1));
    let params = DetectParams {
        scales: config.scale_range.map(|f| f * scale),
        ..config.detect
    };
    let (best, saturation_match) = detect(cascade, &ii, Some(roi), &params)
        .into_iter()
        .find_map(|d| match colour {
            None => Some((d, None)),
            Some(c) if c.rgb.len() == 3 * grey.grey.len() => {
                let s = c.template.score(c.rgb, grey.width, &d.bbox)?;
                (s >= c.template.min_intersection).then_some((d, Some(s)))
            }
            Some(_) => Some((d, None)),
        })?;
    let b = best.bbox;
    Some(HandleFix {
        bbox: b,
        neighbours: best.neighbours,
        medial_px: medial_line(grey, &b, config),
        keyslot_px: keyslot(&ii, &b, config),
        keyslot_depth_m: None,
        saturation_match,
    })
}

/// The crop of `grey` under `b` (clipped to the image).
fn crop(grey: GreyView<'_>, b: &PixelBox) -> Option<(GrayImage, [u32; 2])> {
    let u0 = b.u.max(0.0) as u32;
    let v0 = b.v.max(0.0) as u32;
    let u1 = ((b.u + b.width).min(grey.width as f64)).max(0.0) as u32;
    let v1 = ((b.v + b.height).min(grey.height as f64)).max(0.0) as u32;
    if u1 <= u0 + 2 || v1 <= v0 + 2 {
        return None;
    }
    let image = GrayImage::from_fn(u1 - u0, v1 - v0, |x, y| {
        image::Luma([grey.grey[(v0 + y) as usize * grey.width + (u0 + x) as usize]])
    });
    Some((image, [u0, v0]))
}

/// The lever band of the template box: its top third.
fn lever_band(b: &PixelBox) -> PixelBox {
    PixelBox {
        height: b.height / 3.0,
        ..*b
    }
}

/// The medial line of the lever: the two best-supported near-horizontal Hough lines of
/// the Canny edges in the lever band that lie apart and nearly parallel (the lever's
/// upper and lower edges), averaged over the columns their edge pixels span (the
/// segments a probabilistic Hough transform would return).
fn medial_line(grey: GreyView<'_>, b: &PixelBox, config: &HandleConfig) -> Option<[[f64; 2]; 2]> {
    let band = lever_band(b);
    let (image, [u0, v0]) = crop(grey, &band)?;
    let edges = imageproc::edges::canny(&image, config.canny[0], config.canny[1]);
    let points: Vec<[f64; 2]> = edges
        .enumerate_pixels()
        .filter(|(_, _, p)| p[0] > 0)
        .map(|(x, y, _)| [f64::from(x), f64::from(y)])
        .collect();
    let votes = (config.hough_votes * f64::from(image.width())).max(4.0) as u32;
    let mut lines: Vec<((f64, f64), Vec<usize>)> = detect_lines(
        &edges,
        LineDetectionOptions {
            vote_threshold: votes,
            suppression_radius: 2,
        },
    )
    .into_iter()
    .filter(|l| l.angle_in_degrees.abs_diff(90) <= config.max_tilt_deg)
    .map(|l| {
        let line = (f64::from(l.r), f64::from(l.angle_in_degrees).to_radians());
        (line, support(&points, line))
    })
    .collect();
    lines.sort_by(|a, b| b.1.len().cmp(&a.1.len()).then(a.0.0.total_cmp(&b.0.0)));
    let (first, first_support) = lines.first()?.clone();
    let mid = 0.5 * f64::from(image.width());
    let (second, second_support) = lines.iter().find(|(l, _)| {
        (row_at(*l, mid) - row_at(first, mid)).abs() >= 3.0
            && (l.1 - first.1).abs() <= 5f64.to_radians()
    })?;
    let span = first_support
        .iter()
        .chain(second_support)
        .map(|&i| points[i][0]);
    let (x0, x1) = span.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let at = |x: f64| 0.5 * (row_at(first, x) + row_at(*second, x));
    let (u0, v0) = (f64::from(u0), f64::from(v0));
    Some([[u0 + x0, v0 + at(x0)], [u0 + x1, v0 + at(x1)]])
}

/// Indices of the edge points within a pixel of Hough line `(r, m)`.
fn support(points: &[[f64; 2]], (r, m): (f64, f64)) -> Vec<usize> {
    let (sin, cos) = m.sin_cos();
    (0..points.len())
        .filter(|&i| (points[i][0] * cos + points[i][1] * sin - r).abs() <= 1.0)
        .collect()
}

/// Row of Hough line `(r, m)` at column `x`.
fn row_at((r, m): (f64, f64), x: f64) -> f64 {
    (r - x * m.cos()) / m.sin()
}

/// The keyslot: the darkest cell (its width a twentieth of the box's, its height an
/// eighth) in the plate rows of the box, if darker than `keyslot_contrast` times the
/// mean of the rows around it.
fn keyslot(ii: &IntegralImage, b: &PixelBox, config: &HandleConfig) -> Option<[f64; 2]> {
    let span = TEMPLATE_HEIGHT_M[1] - TEMPLATE_HEIGHT_M[0];
    // The template's rows 55 % to 95 % down hold the key plate.
    let (top, bottom) = (b.v + 0.55 * b.height, b.v + 0.95 * b.height);
    let cw = (b.width / 20.0).round().max(1.0) as usize;
    let ch = (b.height * 0.03 / span).round().max(1.0) as usize;
    let (u0, u1) = (b.u.max(0.0) as usize, (b.u + b.width).max(0.0) as usize);
    let (v0, v1) = (top.max(0.0) as usize, bottom.max(0.0) as usize);
    let mean = |u: usize, v: usize, w: usize, h: usize| {
        ii.contains(u, v, w, h)
            .then(|| ii.rect_sum(u, v, w, h) as f64 / (w * h).max(1) as f64)
    };
    let mut darkest: Option<(f64, usize, usize)> = None;
    for v in v0..v1.saturating_sub(ch) {
        for u in u0..u1.saturating_sub(cw) {
            if let Some(m) = mean(u, v, cw, ch)
                && darkest.is_none_or(|(d, _, _)| m < d)
            {
                darkest = Some((m, u, v));
            }
        }
    }
    let (dark, u, v) = darkest?;
    let around = mean(u.saturating_sub(2 * cw), v, 5 * cw, ch)?;
    let centre = [u as f64 + 0.5 * cw as f64, v as f64 + 0.5 * ch as f64];
    (dark < config.keyslot_contrast * around).then_some(centre)
}

impl HandleFix {
    /// This fix with the keyslot's depth from `frame`'s stereo pair (§4.2), where the frame
    /// has a right image and the keyslot matches in it.
    pub fn with_stereo_depth(mut self, frame: &CameraFrame, m: &StereoMatch) -> Self {
        let (Some(slot), Some(left), Some(right)) = (self.keyslot_px, &frame.grey, &frame.right)
        else {
            return self;
        };
        let k = &frame.intrinsics;
        let (width, height) = (k.width as usize, k.height as usize);
        let l = GreyView {
            width,
            height,
            grey: &left.grey,
        };
        let r = GreyView {
            width,
            height,
            grey: &right.grey.grey,
        };
        if l.grey.len() < l.width * l.height || r.grey.len() < r.width * r.height {
            return self;
        }
        self.keyslot_depth_m = disparity(l, r, slot, k.fx, right.baseline_m, m)
            .map(|d| depth_from_disparity(k.fx, right.baseline_m, d));
        self
    }

    /// Distance from the camera to the keyslot along its ray, metres (from the stereo
    /// depth).
    pub fn keyslot_range_m(&self, frame: &CameraFrame) -> Option<f64> {
        let [u, v] = self.keyslot_px?;
        let k = &frame.intrinsics;
        let (x, y) = ((u - k.cx) / k.fx, (v - k.cy) / k.fy);
        self.keyslot_depth_m
            .map(|z| z * (1.0 + x * x + y * y).sqrt())
    }

    /// The ray through the keyslot (the pivot's column; the box centre's if no keyslot
    /// was found) in the base frame of `frame`: origin and unit direction, metres.
    pub fn keyslot_ray_in_base(&self, frame: &CameraFrame) -> ([f64; 3], [f64; 3]) {
        let [u, v] = self.keyslot_px.unwrap_or(self.bbox.centre());
        let k = &frame.intrinsics;
        let d_optical = [(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0];
        let r = frame.base_from_optical.rotation;
        let d: [f64; 3] =
            std::array::from_fn(|i| (0..3).map(|j| r[i][j] * d_optical[j]).sum::<f64>());
        let n = d.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
        (frame.base_from_optical.translation_m, d.map(|x| x / n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 120 × 160 light plate (grey 180) holding the template drawn to scale in a box at
    /// (20, 10) of 85 × 115 px: a dark lever (grey 60) 11 px tall centred on row 23, and a
    /// keyslot (grey 10) 4 × 15 px centred at (42, 90) on a plate of grey 120.
    fn drawn() -> (Vec<u8>, PixelBox) {
        let (w, h) = (120usize, 160usize);
        let mut grey = vec![180u8; w * h];
        let mut paint = |x0: usize, y0: usize, x1: usize, y1: usize, g: u8| {
            for y in y0..y1 {
                for x in x0..x1 {
                    grey[y * w + x] = g;
                }
            }
        };
        paint(30, 18, 100, 29, 60);
        paint(32, 60, 52, 110, 120);
        paint(40, 83, 44, 98, 10);
        let b = PixelBox {
            u: 20.0,
            v: 10.0,
            width: 85.0,
            height: 115.0,
        };
        (grey, b)
    }

    #[test]
    fn the_medial_line_runs_between_the_levers_edges() {
        let (grey, b) = drawn();
        let view = GreyView {
            width: 120,
            height: 160,
            grey: &grey,
        };
        let line = medial_line(view, &b, &HandleConfig::default());
        let Some([[_, v0], [_, v1]]) = line else {
            panic!("no medial line");
        };
        // The lever spans rows 18 to 28: its medial row is 23.
        assert!(
            (v0 - 23.0).abs() <= 1.0 && (v1 - 23.0).abs() <= 1.0,
            "{line:?}"
        );
    }

    #[test]
    fn the_keyslot_is_the_darkest_cell_of_the_plate() {
        let (grey, b) = drawn();
        let ii = IntegralImage::new(120, 160, &grey);
        let slot = keyslot(&ii, &b, &HandleConfig::default());
        let Some([u, v]) = slot else {
            panic!("no keyslot");
        };
        assert!(
            (u - 42.0).abs() <= 1.5 && (v - 90.5).abs() <= 6.0,
            "{slot:?}"
        );
    }

    #[test]
    fn a_plate_without_a_dark_slot_has_no_keyslot() {
        let (mut grey, b) = drawn();
        grey.iter_mut().filter(|g| **g == 10).for_each(|g| *g = 118);
        let ii = IntegralImage::new(120, 160, &grey);
        assert_eq!(keyslot(&ii, &b, &HandleConfig::default()), None);
    }

    #[test]
    fn the_keyslot_ray_leaves_the_camera_through_the_pixel() {
        use doorsim_msgs::{Pose3, image::Intrinsics};
        let k = Intrinsics::BUMBLEBEE;
        // A camera 1 m up looking along the base's x: optical z = base x, optical x = −y,
        // optical y = −z.
        let frame = CameraFrame {
            stamp_s: 0.0,
            intrinsics: k,
            base_from_optical: Pose3 {
                rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
                translation_m: [0.0, 0.0, 1.0],
            },
            grey: None,
            depth: None,
            right: None,
            colour: None,
        };
        let fix = HandleFix {
            bbox: PixelBox {
                u: 0.0,
                v: 0.0,
                width: 1.0,
                height: 1.0,
            },
            neighbours: 3,
            medial_px: None,
            // 49 px right of and below the centre: 0.1 rad each way.
            keyslot_px: Some([k.cx + 49.0, k.cy + 49.0]),
            keyslot_depth_m: Some(1.0),
            saturation_match: None,
        };
        assert!(
            fix.keyslot_range_m(&frame)
                .is_some_and(|r| (r - 1.02f64.sqrt()).abs() < 1e-12)
        );
        let (origin, d) = fix.keyslot_ray_in_base(&frame);
        assert_eq!(origin, [0.0, 0.0, 1.0]);
        let expected = [1.0, -0.1, -0.1].map(|x: f64| x / 1.02f64.sqrt());
        assert!(
            d.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-9),
            "{d:?}"
        );
    }
}
