//! Seed 000 §5.3.1's door-centred histogram features, the auxiliary door-database inputs
//! of §5.2, and the keypoint targets in the baseline frame (§5.3.2), shared by the
//! learned detectors' training and their use on a robot.
//!
//! The *baseline frame* is the prior's canonical door frame (origin at the database
//! hinge, +x along hinge→lock, +y into the swing side; a reflection of the map for
//! DIN-left doors, so every door looks right-handed) moved along +x to the database
//! door centre. The histogram subdivides a [`BASELINE_LENGTH_M`] line centred there into
//! [`HISTOGRAM_BINS`] equal intervals; each return of the crop is projected
//! perpendicularly onto it, and each interval keeps the minimum, mean and maximum
//! perpendicular position (baseline y) of its returns.

use doorsim_msgs::{
    DoorEntry, DoorKeypoints, LaserScan, OpeningDirection, Point2, Pose2, ViewSide,
};

/// Intervals of the histogram (§5.3.1: 150 × 3 is optimal at 0.5°).
pub const HISTOGRAM_BINS: usize = 150;
/// Length of the subdivided baseline, centred on the prior door centre, metres (§5.3.1).
pub const BASELINE_LENGTH_M: f64 = 1.5;
/// Values per interval: minimum, mean, maximum baseline y.
pub const HISTOGRAM_CHANNELS: usize = 3;
/// Number of auxiliary inputs ([`AuxInputs::to_vec`]).
pub const AUX_INPUTS: usize = 11;
/// Number of regression outputs: x and y of hinge, lock and corner (§5.3.2).
pub const KEYPOINT_OUTPUTS: usize = 6;
/// What an interval without returns holds in all three channels, metres: beyond the
/// crop's −0.35 m, so no return can be mistaken for it.
pub const EMPTY_BIN_M: f32 = -0.5;
/// The crop against the opening direction, metres (§5.1.1).
pub const CROP_BEHIND_M: f64 = 0.35;
/// The crop in the opening direction, in door widths (§5.1.1).
pub const CROP_AHEAD_WIDTHS: f64 = 1.1;

/// The laser frame's view of the baseline frame of one door prior.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaselineFrame {
    /// laser → baseline frame: origin and the images of the laser's unit axes.
    origin: Point2,
    ex: Point2,
    ey: Point2,
    /// The prior's hinge→lock width, metres.
    width_m: f64,
}

impl BaselineFrame {
    /// The baseline frame of `door` (the database prior) seen from a laser at
    /// `map_from_laser`.
    pub fn new(door: &DoorEntry, map_from_laser: Pose2) -> Self {
        let width_m = door.width();
        let to = |p: Point2| {
            let c = door.from_map(map_from_laser.transform_point(p));
            Point2::new(c.x - 0.5 * width_m, c.y)
        };
        let origin = to(Point2::ZERO);
        Self {
            origin,
            ex: to(Point2::new(1.0, 0.0)) - origin,
            ey: to(Point2::new(0.0, 1.0)) - origin,
            width_m,
        }
    }

    /// A laser-frame point in the baseline frame, metres.
    pub fn from_laser(&self, p_in_laser: Point2) -> Point2 {
        self.origin + self.ex.scale(p_in_laser.x) + self.ey.scale(p_in_laser.y)
    }

    /// A baseline-frame point in the laser frame, metres (the map is linear, so its
    /// inverse is the transposed axes: `ex`, `ey` are orthonormal up to a reflection).
    pub fn to_laser(&self, p_in_baseline: Point2) -> Point2 {
        let d = p_in_baseline - self.origin;
        Point2::new(
            d.x * self.ex.x + d.y * self.ex.y,
            d.x * self.ey.x + d.y * self.ey.y,
        )
    }

    /// The prior's hinge→lock width, metres.
    pub fn width_m(&self) -> f64 {
        self.width_m
    }

    /// The laser's origin in the baseline frame, metres.
    pub fn laser_origin(&self) -> Point2 {
        self.origin
    }
}

/// The features of one scan: channel-major `[min; HISTOGRAM_BINS]`, `[mean; …]`,
/// `[max; …]`, baseline y in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct HistogramFeatures {
    /// `HISTOGRAM_CHANNELS × HISTOGRAM_BINS` values, channel-major, metres.
    pub values: Vec<f32>,
    /// Returns that fell into the histogram.
    pub points: usize,
}

/// `scan`'s returns in the §5.1.1 crop (across the baseline from −0.35 m to 1.1 door
/// widths, along it within the [`BASELINE_LENGTH_M`] centred on the prior door centre),
/// in the baseline frame, metres, in beam order.
pub fn crop_points_in_baseline<'a>(
    scan: &'a LaserScan,
    frame: &'a BaselineFrame,
) -> impl Iterator<Item = Point2> + 'a {
    let across = -CROP_BEHIND_M..=CROP_AHEAD_WIDTHS * frame.width_m;
    let along = -0.5 * BASELINE_LENGTH_M..0.5 * BASELINE_LENGTH_M;
    scan.ranges
        .iter()
        .enumerate()
        .filter(|&(_, &range)| scan.is_valid(range))
        .map(|(i, &range)| {
            frame.from_laser(Point2::from_angle(scan.angle(i)).scale(f64::from(range)))
        })
        .filter(move |p| across.contains(&p.y) && along.contains(&p.x))
}

/// The histogram of `scan`'s returns in the §5.1.1 crop over the 1.5 m baseline of
/// `frame`.
pub fn histogram_features(scan: &LaserScan, frame: &BaselineFrame) -> HistogramFeatures {
    let bins = HISTOGRAM_BINS;
    let mut min = vec![f32::INFINITY; bins];
    let mut max = vec![f32::NEG_INFINITY; bins];
    let mut sum = vec![0.0_f64; bins];
    let mut count = vec![0_u32; bins];
    let bin_m = BASELINE_LENGTH_M / bins as f64;
    let mut points = 0;
    for p in crop_points_in_baseline(scan, frame) {
        let b = (((p.x + 0.5 * BASELINE_LENGTH_M) / bin_m) as usize).min(bins - 1);
        let y = p.y as f32;
        min[b] = min[b].min(y);
        max[b] = max[b].max(y);
        sum[b] += p.y;
        count[b] += 1;
        points += 1;
    }
    let mut values = Vec::with_capacity(HISTOGRAM_CHANNELS * bins);
    let empty = |b: usize| count[b] == 0;
    values.extend((0..bins).map(|b| if empty(b) { EMPTY_BIN_M } else { min[b] }));
    values.extend((0..bins).map(|b| {
        if empty(b) {
            EMPTY_BIN_M
        } else {
            (sum[b] / f64::from(count[b])) as f32
        }
    }));
    values.extend((0..bins).map(|b| if empty(b) { EMPTY_BIN_M } else { max[b] }));
    HistogramFeatures { values, points }
}

/// Points DoorPointNet sees per scan (§5.2, Table 2: 144 suffice at 0.5°).
pub const POINT_SET_SIZE: usize = 144;

/// DoorPointNet's input (§5.2): the crop's points in the baseline frame, channel-major
/// `[x; POINT_SET_SIZE]` then `[y; …]`, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSetFeatures {
    /// `2 × POINT_SET_SIZE` coordinates, channel-major, metres.
    pub values: Vec<f32>,
    /// Returns in the crop before subsampling or replication.
    pub points: usize,
}

/// The crop of `scan` as exactly [`POINT_SET_SIZE`] points (§5.2): more are subsampled
/// evenly along the scan, fewer replicated in turn (the paper replicates at random; even
/// and cyclic choices keep inference a function of the scan alone). No point at all gives
/// [`EMPTY_BIN_M`] across at the centre.
pub fn point_set_features(scan: &LaserScan, frame: &BaselineFrame) -> PointSetFeatures {
    let crop: Vec<Point2> = crop_points_in_baseline(scan, frame).collect();
    let n = crop.len();
    let pick = |i: usize| -> Point2 {
        match n {
            0 => Point2::new(0.0, f64::from(EMPTY_BIN_M)),
            n if n >= POINT_SET_SIZE => crop[(2 * i + 1) * n / (2 * POINT_SET_SIZE)],
            n => crop[i % n],
        }
    };
    let chosen: Vec<Point2> = (0..POINT_SET_SIZE).map(pick).collect();
    let mut values = Vec::with_capacity(2 * POINT_SET_SIZE);
    values.extend(chosen.iter().map(|p| p.x as f32));
    values.extend(chosen.iter().map(|p| p.y as f32));
    PointSetFeatures { values, points: n }
}

/// The door-database inputs concatenated after the encoder (§5.2's list, plus the range):
/// opening direction, side of view, angle of view, the geometry of Fig. 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AuxInputs {
    /// +1 DIN right, −1 DIN left.
    pub direction: f32,
    /// +1 seen from inside, −1 from outside (from the prior and the believed pose).
    pub side: f32,
    /// Bearing of the laser from the door centre in the baseline frame, radians.
    pub view_angle_rad: f32,
    /// Distance of the laser from the door centre, metres.
    pub range_m: f32,
    /// Hinge→lock width, width inside, width outside, hinge offset, depth inside, depth
    /// outside, leaf thickness, metres.
    pub geometry_m: [f32; 7],
}

impl AuxInputs {
    /// The inputs for `door` seen through `frame`.
    pub fn new(door: &DoorEntry, frame: &BaselineFrame) -> Self {
        let g = &door.geometry;
        let laser = frame.laser_origin();
        Self {
            direction: match door.direction {
                OpeningDirection::Right => 1.0,
                OpeningDirection::Left => -1.0,
            },
            side: if laser.y >= 0.0 { 1.0 } else { -1.0 },
            view_angle_rad: laser.angle() as f32,
            range_m: laser.norm() as f32,
            geometry_m: [
                frame.width_m() as f32,
                g.width_inside as f32,
                g.width_outside as f32,
                g.hinge_offset as f32,
                g.depth_inside as f32,
                g.depth_outside as f32,
                g.leaf_thickness as f32,
            ],
        }
    }

    /// Side of view as the message type.
    pub fn view_side(&self) -> ViewSide {
        if self.side > 0.0 {
            ViewSide::Inside
        } else {
            ViewSide::Outside
        }
    }

    /// The [`AUX_INPUTS`] values in network order.
    pub fn to_vec(&self) -> [f32; AUX_INPUTS] {
        let g = self.geometry_m;
        [
            self.direction,
            self.side,
            self.view_angle_rad,
            self.range_m,
            g[0],
            g[1],
            g[2],
            g[3],
            g[4],
            g[5],
            g[6],
        ]
    }
}

/// The keypoints as regression targets: baseline-frame coordinates relative to the
/// prior's hinge (−w/2, 0), lock (w/2, 0) and a closed leaf's corner (w/2, 0), metres.
pub fn encode_keypoints(k_in_laser: &DoorKeypoints, frame: &BaselineFrame) -> [f32; 6] {
    let half = 0.5 * frame.width_m();
    let h = frame.from_laser(k_in_laser.hinge);
    let l = frame.from_laser(k_in_laser.lock);
    let c = frame.from_laser(k_in_laser.corner);
    [
        (h.x + half) as f32,
        h.y as f32,
        (l.x - half) as f32,
        l.y as f32,
        (c.x - half) as f32,
        c.y as f32,
    ]
}

/// The inverse of [`encode_keypoints`]: keypoints in the laser frame, metres.
pub fn decode_keypoints(out: &[f32; 6], frame: &BaselineFrame) -> DoorKeypoints {
    let half = 0.5 * frame.width_m();
    let p = |x: f32, y: f32, dx: f64| frame.to_laser(Point2::new(f64::from(x) + dx, f64::from(y)));
    DoorKeypoints {
        hinge: p(out[0], out[1], -half),
        lock: p(out[2], out[3], half),
        corner: p(out[4], out[5], half),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn door(direction: OpeningDirection) -> DoorEntry {
        DoorEntry {
            direction,
            ..crate::laser::test_support::door()
        }
    }

    /// A scan of `ranges` at 0°, 1°, 2°, … from `angle_min_deg`.
    fn scan(angle_min_deg: f64, ranges: &[f32]) -> LaserScan {
        LaserScan {
            stamp_s: 0.0,
            angle_min: angle_min_deg.to_radians(),
            angle_increment: 1f64.to_radians(),
            range_min: 0.05,
            range_max: 10.0,
            ranges: ranges.to_vec(),
            labels: Vec::new(),
        }
    }

    /// Laser 5 mm right of the door centre, 1 m outside, facing the door.
    fn facing_frame(d: &DoorEntry) -> BaselineFrame {
        BaselineFrame::new(d, Pose2::new(0.455, -1.0, std::f64::consts::FRAC_PI_2))
    }

    /// Hand-computed: beams at −1°, 0°, +1° hit a closed leaf on the baseline, one at +2°
    /// a wall 0.2 m in front of it. Laser +x is map +y, so a beam at θ hits the leaf at
    /// baseline x = 0.005 − tan θ.
    #[test]
    fn histogram_bins_hold_min_mean_and_max_of_their_returns() {
        let d = door(OpeningDirection::Right);
        let frame = facing_frame(&d);
        // Seen from outside: baseline y = map y.
        assert!(frame.laser_origin().distance(Point2::new(0.005, -1.0)) < 1e-12);
        let r = |deg: f64, depth: f64| (depth / deg.to_radians().cos()) as f32;
        let s = scan(-1.0, &[r(-1.0, 1.0), r(0.0, 1.0), r(1.0, 1.0), r(2.0, 0.8)]);
        let f = histogram_features(&s, &frame);
        assert_eq!(f.points, 4);
        assert_eq!(f.values.len(), HISTOGRAM_CHANNELS * HISTOGRAM_BINS);
        // x = 0.02245 → bin 77; 0.005 → 75; −0.01245 → 73; the wall −0.02294 → 72.
        for (bin, y) in [(77, 0.0), (75, 0.0), (73, 0.0), (72, -0.2)] {
            for c in 0..HISTOGRAM_CHANNELS {
                let v = f.values[c * HISTOGRAM_BINS + bin];
                assert!(
                    (f64::from(v) - y).abs() < 1e-6,
                    "bin {bin} channel {c}: {v}"
                );
            }
        }
        let filled = (0..HISTOGRAM_BINS)
            .filter(|&b| f.values[HISTOGRAM_BINS + b] != EMPTY_BIN_M)
            .count();
        assert_eq!(filled, 4);
    }

    #[test]
    fn a_bin_with_two_returns_keeps_their_extremes_and_mean() {
        let d = door(OpeningDirection::Right);
        // Two returns along one bearing: the leaf, and a point 0.1 m in front of it.
        let mut s = scan(0.0, &[1.0, 0.9]);
        s.angle_increment = 0.0;
        let f = histogram_features(&s, &facing_frame(&d));
        let b = 75;
        assert!((f.values[b] + 0.1).abs() < 1e-6, "min");
        assert!((f.values[HISTOGRAM_BINS + b] + 0.05).abs() < 1e-6, "mean");
        assert!(f.values[2 * HISTOGRAM_BINS + b].abs() < 1e-6, "max");
    }

    #[test]
    fn returns_outside_the_crop_or_the_baseline_are_left_out() {
        let d = door(OpeningDirection::Right);
        let frame = facing_frame(&d);
        // 0.36 m in front of the baseline (crop −0.35) and 1.0 m behind it (crop 0.99).
        let s = scan(0.0, &[0.64, 2.0]);
        assert_eq!(histogram_features(&s, &frame).points, 0);
        // At 45° the hit lies 1 m to the side (the baseline spans ±0.75 m).
        let s = scan(45.0, &[std::f32::consts::SQRT_2]);
        assert_eq!(histogram_features(&s, &frame).points, 0);
        // Just inside both limits.
        let s = scan(0.0, &[0.66, 1.98]);
        assert_eq!(histogram_features(&s, &frame).points, 2);
    }

    /// Hand-computed: the scan of the first histogram test as a point set; four points
    /// are replicated in turn, x then y channel-major.
    #[test]
    fn a_small_crop_is_replicated_in_turn_to_the_point_set_size() {
        let d = door(OpeningDirection::Right);
        let r = |deg: f64, depth: f64| (depth / deg.to_radians().cos()) as f32;
        let s = scan(-1.0, &[r(-1.0, 1.0), r(0.0, 1.0), r(1.0, 1.0), r(2.0, 0.8)]);
        let f = point_set_features(&s, &facing_frame(&d));
        assert_eq!((f.points, f.values.len()), (4, 2 * POINT_SET_SIZE));
        let expected = [
            (0.005 + 1f64.to_radians().tan(), 0.0),
            (0.005, 0.0),
            (0.005 - 1f64.to_radians().tan(), 0.0),
            (0.005 - 0.8 * 2f64.to_radians().tan(), -0.2),
        ];
        for i in 0..POINT_SET_SIZE {
            let (x, y) = expected[i % 4];
            assert!((f64::from(f.values[i]) - x).abs() < 1e-6, "x {i}");
            assert!(
                (f64::from(f.values[POINT_SET_SIZE + i]) - y).abs() < 1e-6,
                "y {i}"
            );
        }
    }

    #[test]
    fn a_large_crop_is_subsampled_evenly_and_an_empty_one_sits_behind_the_crop() {
        let d = door(OpeningDirection::Right);
        // 288 beams over ±20° all hitting the closed leaf: every second one is kept.
        let n = 2 * POINT_SET_SIZE;
        let step = 40.0 / n as f64;
        let mut s = scan(-20.0, &vec![0.0; n]);
        s.angle_increment = step.to_radians();
        for (i, r) in s.ranges.iter_mut().enumerate() {
            *r = (1.0 / s.angle_min.mul_add(1.0, i as f64 * s.angle_increment).cos()) as f32;
        }
        let frame = facing_frame(&d);
        let f = point_set_features(&s, &frame);
        let all: Vec<Point2> = crop_points_in_baseline(&s, &frame).collect();
        assert_eq!((f.points, all.len()), (n, n));
        for i in 0..POINT_SET_SIZE {
            assert!(
                (f64::from(f.values[i]) - all[2 * i + 1].x).abs() < 1e-6,
                "x {i}"
            );
        }
        let empty = point_set_features(&scan(0.0, &[]), &frame);
        assert_eq!(empty.points, 0);
        assert!(
            empty.values[POINT_SET_SIZE..]
                .iter()
                .all(|&y| y == EMPTY_BIN_M)
        );
    }

    #[test]
    fn keypoints_round_trip_through_the_targets_for_both_directions() {
        for direction in [OpeningDirection::Right, OpeningDirection::Left] {
            let d = door(direction);
            let map_from_laser = Pose2::new(0.3, 1.2, -1.3);
            let frame = BaselineFrame::new(&d, map_from_laser);
            let truth = d
                .keypoints_in_map(0.4)
                .transformed(&map_from_laser.inverse());
            let out = encode_keypoints(&truth, &frame);
            let back = decode_keypoints(&out, &frame);
            assert!(back.mean_distance(&truth) < 1e-6, "{direction:?}");
            // The prior's own closed keypoints encode to (0, 0) for hinge and lock.
            let prior = d
                .keypoints_in_map(0.0)
                .transformed(&map_from_laser.inverse());
            let e = encode_keypoints(&prior, &frame);
            assert!(e[..4].iter().all(|v| v.abs() < 1e-6), "{e:?}");
        }
    }

    #[test]
    fn aux_inputs_name_the_side_the_laser_is_on() {
        let d = door(OpeningDirection::Left);
        let outside = AuxInputs::new(&d, &BaselineFrame::new(&d, Pose2::new(0.45, -1.0, 0.0)));
        let inside = AuxInputs::new(&d, &BaselineFrame::new(&d, Pose2::new(0.45, 1.0, 0.0)));
        // DIN left: the leaf swings to the map's −y, so the laser at −y is inside.
        assert_eq!(outside.view_side(), ViewSide::Inside);
        assert_eq!(inside.view_side(), ViewSide::Outside);
        assert_eq!(outside.direction, -1.0);
        assert!((outside.range_m - 1.0).abs() < 1e-6);
    }
}
