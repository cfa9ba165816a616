//! A virtual laser scan from a depth image (seed 000 §6: a depth camera's row band gives a
//! scan with finer angular resolution than the LiDAR, and the heuristic detector runs on it
//! unchanged).

use crate::estimator::{DoorEstimate, DoorEstimator, EstimatorInput, NotFound};
use doorsim_msgs::draw::{Canvas, DrawFrame, Rgba, Shape};
use doorsim_msgs::image::{DepthImage, INVALID_DEPTH_M, Intrinsics};
use doorsim_msgs::{LaserScan, Pose2};
use serde::{Deserialize, Serialize};

/// The scan in the camera's body frame (x forward, y left; REP-103) seen by a level camera
/// (optical axis horizontal): beams equally spaced in angle across the horizontal field
/// of view, one centre column apart (`atan(1/fx)`; a pinhole's columns narrow towards the
/// edges, so no two beams read the same column); each beam takes the nearest valid return
/// of the rows `rows[0]..=rows[1]` in the column nearest to it, as a horizontal range in
/// metres.
/// Returns outside `range_m` are invalid (`+inf` beyond, `-inf` too close).
pub fn virtual_scan(
    image: &DepthImage,
    rows: [u32; 2],
    range_m: [f64; 2],
    stamp_s: f64,
) -> LaserScan {
    let k = image.intrinsics;
    let (w, h) = (k.width, k.height);
    let [r0, r1] = [rows[0].min(h - 1), rows[1].min(h - 1)];
    let (r0, r1) = (r0.min(r1), r0.max(r1));
    // Column u looks at angle atan(−(u − cx)/fx) (left positive).
    let angle_of = |u: f64| (-(u - k.cx) / k.fx).atan();
    let angle_max = angle_of(0.0);
    let angle_min = angle_of(f64::from(w - 1));
    let step = (1.0 / k.fx).atan();
    let beams = ((angle_max - angle_min) / step).floor() as usize + 1;
    let increment = (angle_max - angle_min) / (beams.max(2) - 1) as f64;
    let ranges = (0..beams)
        .map(|i| {
            let angle = angle_min + i as f64 * increment;
            let u = (k.cx - k.fx * angle.tan())
                .round()
                .clamp(0.0, f64::from(w - 1)) as u32;
            let x_n = (f64::from(u) - k.cx) / k.fx;
            let nearest = (r0..=r1)
                .map(|v| image.at(u, v))
                .filter(|d| *d != INVALID_DEPTH_M && d.is_finite())
                .fold(f32::INFINITY, f32::min);
            if !nearest.is_finite() {
                return f32::INFINITY;
            }
            let range = f64::from(nearest) * (1.0 + x_n * x_n).sqrt();
            if range > range_m[1] {
                f32::INFINITY
            } else if range < range_m[0] {
                f32::NEG_INFINITY
            } else {
                range as f32
            }
        })
        .collect();
    LaserScan {
        stamp_s,
        angle_min,
        angle_increment: increment,
        range_min: range_m[0],
        range_max: range_m[1],
        ranges,
        labels: Vec::new(),
    }
}

/// The rows within `half` pixels of the principal row of a level camera `k`.
pub fn horizon_rows(k: &Intrinsics, half: u32) -> [u32; 2] {
    let half = f64::from(half);
    [
        (k.cy - half).ceil().max(0.0) as u32,
        (k.cy + half).floor().max(0.0) as u32,
    ]
}

/// How a depth image becomes a virtual scan (seed 000 §6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VirtualScanConfig {
    /// Rows either side of the principal row taken into the scan.
    pub band_half_rows: u32,
    /// Returns kept, metres (a Kinect's working range).
    pub range_m: [f64; 2],
}

impl Default for VirtualScanConfig {
    fn default() -> Self {
        Self {
            band_half_rows: 1,
            range_m: [0.5, 4.5],
        }
    }
}

/// Runs a laser estimator on the virtual scan of each new depth image (seed 000 §6),
/// read with the frame's nominal intrinsics; the scan's `base_from_laser` is the nominal
/// optical frame flattened onto the floor. Needs a level camera.
#[derive(Debug, Clone)]
pub struct DepthScanEstimator<E> {
    config: VirtualScanConfig,
    inner: E,
    /// The latest virtual scan and where on the base it was taken.
    latest: Option<(LaserScan, Pose2)>,
}

impl<E: DoorEstimator> DepthScanEstimator<E> {
    /// Feeds `inner` (a laser estimator) with virtual scans made as `config` says.
    pub fn new(config: VirtualScanConfig, inner: E) -> Self {
        Self {
            config,
            inner,
            latest: None,
        }
    }

    fn update(&mut self, input: &EstimatorInput<'_>) {
        let Some(frame) = input.camera else { return };
        let Some(depth) = frame.depth.as_ref() else {
            return;
        };
        if self
            .latest
            .as_ref()
            .is_some_and(|(scan, _)| scan.stamp_s >= frame.stamp_s)
        {
            return;
        }
        let rows = horizon_rows(&depth.intrinsics, self.config.band_half_rows);
        let scan = virtual_scan(depth, rows, self.config.range_m, frame.stamp_s);
        self.latest = Some((scan, frame.base_from_optical.optical_axis_on_floor()));
    }
}

impl<E: DoorEstimator> DoorEstimator for DepthScanEstimator<E> {
    fn name(&self) -> &'static str {
        "depth"
    }

    fn estimate(&mut self, input: &EstimatorInput<'_>) -> Result<DoorEstimate, NotFound> {
        self.update(input);
        let (scan, base_from_laser) = self.latest.as_ref().ok_or(NotFound::NoDepthImage)?;
        self.inner.estimate(&EstimatorInput {
            scan: Some(scan),
            base_from_laser: *base_from_laser,
            ..*input
        })
    }

    fn draw(&self, canvas: &mut dyn Canvas) {
        if let Some((scan, base_from_laser)) = &self.latest {
            let points = scan
                .points()
                .map(|(_, p)| base_from_laser.transform_point(p))
                .collect();
            let shape = Shape::Points {
                points,
                colour: Rgba::GREY,
                radius_m: 0.01,
                labels: Vec::new(),
            };
            canvas.draw(DrawFrame::Base, "depth/virtual_scan", shape);
        }
        self.inner.draw(canvas);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::image::Intrinsics;

    #[test]
    fn a_flat_wall_two_metres_ahead_gives_two_over_cosine() {
        let k = Intrinsics::KINECT_V1;
        let image = DepthImage {
            stamp_s: 0.0,
            intrinsics: k,
            depth_m: vec![2.0; (k.width * k.height) as usize],
        };
        let scan = virtual_scan(&image, [230, 250], [0.1, 10.0], 0.0);
        // One centre column (1/525 rad = 0.109°) per beam across the 62.7° view.
        assert_eq!(scan.ranges.len(), 575);
        let column = |i: usize| (k.cx - k.fx * scan.angle(i).tan()).round() as i64;
        for i in 1..scan.ranges.len() {
            assert!(
                column(i) < column(i - 1),
                "beams {} and {i} share a column",
                i - 1
            );
        }
        for (i, r) in scan.ranges.iter().enumerate() {
            let expected = 2.0 / scan.angle(i).cos();
            // Nearest-column sampling: within one column's angle of the exact beam.
            assert!(
                (f64::from(*r) - expected).abs() < 2.0 * 0.6 / 525.0 + 1e-6,
                "beam {i}: {r} vs {expected}"
            );
        }
        // Finer than a 0.33° LiDAR, as seed 000 §6 says of depth cameras.
        assert!(scan.angle_increment.to_degrees() < 0.115);
    }

    #[test]
    fn horizon_rows_straddle_the_principal_row() {
        let k = Intrinsics::KINECT_V1;
        let [a, b] = horizon_rows(&k, 1);
        assert!(f64::from(a) <= k.cy && k.cy <= f64::from(b) && b - a <= 2);
    }
}
