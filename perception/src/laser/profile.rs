//! Lateral localisation of a closed leaf by its frame's depth profile: a matched filter
//! along the door line.
//!
//! Seed 000 §5.1.2 places a closed door along its line by the first outlier walking out
//! from the leaf's middle, and §6 notes that a leaf nearly flush with its frame is the hard
//! case. Seen from the stops' side, a flush office door's leaf lies a couple of
//! centimetres behind the frame's faces (`depth_outside`): at the TIM571's 1 cm noise one
//! return barely shows that step, and the first-outlier walk takes noise for an edge. All
//! returns together show it well: the database's frame and leaf pieces give the depth
//! profile the scan should see along the line, and the position along the line that
//! explains most of the returns' variance is the door's (a matched filter, with the line's
//! own offset as the one nuisance, fitted in closed form). Where the profile is flat (a
//! leaf flush on the side it is seen from) the fit explains nothing and reports so.

use super::line::Line2;
use doorsim_msgs::{DoorGeometry, Point2, ViewSide};

/// One piece of the expected depth profile: along the door line from `x0_m` to `x1_m`
/// (canonical x, from the hinge pivot), standing `height_m` towards the viewer from the
/// leaf's inside face (canonical y = 0), metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    x0_m: f64,
    x1_m: f64,
    height_m: f64,
}

/// The best placement of the profile on the door line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ProfileFit {
    /// The hinge pivot's coordinate along the line (the line oriented to canonical +x),
    /// metres.
    pub hinge_s_m: f64,
    /// The hinge pivot on the leaf's inside face, canonical frame, metres.
    pub hinge: Point2,
    /// The line offset of the leaf's inside face (canonical y = 0), metres.
    pub face_offset_m: f64,
}

/// What the fit needs beyond the returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ProfileSettings {
    /// Grid step of the search along the line, metres.
    pub step_m: f64,
    /// Least explained variance accepted, in noise variances.
    pub min_energy: f64,
    /// Placements further than this from the best must explain at most
    /// [`Self::max_rival_ratio`] of its variance, metres.
    pub rival_distance_m: f64,
    /// See [`Self::rival_distance_m`].
    pub max_rival_ratio: f64,
}

impl Default for ProfileSettings {
    fn default() -> Self {
        Self {
            step_m: 0.002,
            min_energy: 16.0,
            rival_distance_m: 0.08,
            max_rival_ratio: 0.5,
        }
    }
}

/// The closed door's depth profile as a viewer on `side` sees it: the upper envelope of
/// the frame pieces (`frame_rects`, canonical `[x0, x1, y0, y1]`) and the leaf, as
/// heights towards the viewer.
pub(crate) fn profile(
    geometry: &DoorGeometry,
    frame_rects: &[[f64; 4]],
    side: ViewSide,
) -> Vec<Piece> {
    let towards = |y: f64| match side {
        ViewSide::Inside => y,
        ViewSide::Outside => -y,
    };
    let leaf = [
        geometry.hinge_offset,
        geometry.leaf_reach(),
        -geometry.leaf_thickness,
        0.0,
    ];
    let rects: Vec<[f64; 4]> = frame_rects.iter().copied().chain([leaf]).collect();
    let mut xs: Vec<f64> = rects.iter().flat_map(|r| [r[0], r[1]]).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let mut pieces: Vec<Piece> = Vec::new();
    for w in xs.windows(2) {
        let mid = 0.5 * (w[0] + w[1]);
        let height = rects
            .iter()
            .filter(|r| r[0] <= mid && mid <= r[1])
            .map(|r| towards(r[2]).max(towards(r[3])))
            .fold(f64::NEG_INFINITY, f64::max);
        if !height.is_finite() {
            continue;
        }
        match pieces.last_mut() {
            Some(p) if p.x1_m == w[0] && p.height_m == height => p.x1_m = w[1],
            _ => pieces.push(Piece {
                x0_m: w[0],
                x1_m: w[1],
                height_m: height,
            }),
        }
    }
    pieces
}

/// Whether a profile has relief a fit can place: neighbouring pieces at
/// least 1 cm wide whose heights differ by at least 1 cm.
pub(crate) fn has_relief(pieces: &[Piece]) -> bool {
    const MIN_M: f64 = 0.01;
    let wide: Vec<f64> = pieces
        .iter()
        .filter(|p| p.x1_m - p.x0_m >= MIN_M)
        .map(|p| p.height_m)
        .collect();
    wide.windows(2).any(|w| (w[0] - w[1]).abs() >= MIN_M)
}

/// Prefix sums of the returns' offsets, sorted along the line.
struct Sums {
    s: Vec<f64>,
    o: Vec<f64>,
    o2: Vec<f64>,
}

impl Sums {
    fn new(mut points: Vec<(f64, f64)>) -> Self {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut sums = Self {
            s: Vec::with_capacity(points.len()),
            o: vec![0.0],
            o2: vec![0.0],
        };
        for (s, o) in points {
            sums.s.push(s);
            let (last, last2) = (sums.o[sums.o.len() - 1], sums.o2[sums.o2.len() - 1]);
            sums.o.push(last + o);
            sums.o2.push(last2 + o * o);
        }
        sums
    }

    /// Count, Σo and Σo² of the returns with s in `[a, b)`.
    fn range(&self, a: f64, b: f64) -> (f64, f64, f64) {
        let i = self.s.partition_point(|&s| s < a);
        let j = self.s.partition_point(|&s| s < b);
        (
            (j - i) as f64,
            self.o[j] - self.o[i],
            self.o2[j] - self.o2[i],
        )
    }
}

/// Variance explained by the profile with its hinge pivot at `a` (in the same units as
/// the offsets squared), and the fitted offset of the y = 0 face; `viewer` is +1 when the
/// viewer lies on the line's left (positive offsets).
fn explained(sums: &Sums, pieces: &[Piece], a: f64, viewer: f64) -> Option<(f64, f64)> {
    let (mut n, mut so, mut so2, mut sh, mut sho, mut sh2) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for p in pieces {
        let (k, o, o2) = sums.range(a + p.x0_m, a + p.x1_m);
        let h = viewer * p.height_m;
        n += k;
        so += o;
        so2 += o2;
        sh += h * k;
        sho += h * o;
        sh2 += h * h * k;
    }
    if n < 3.0 {
        return None;
    }
    // Flat: o = c. Profile: o = c + h, c = mean(o − h).
    let flat = so2 - so * so / n;
    let q2 = so2 - 2.0 * sho + sh2;
    let q = so - sh;
    let profiled = q2 - q * q / n;
    Some((flat - profiled, q / n))
}

/// The closed door placed along `line` by its depth profile `pieces` ([`profile`]), from
/// the returns `points` and the laser at `laser` (both canonical frame, metres); `noise_m`
/// is the range noise's standard deviation, metres. `None` when the profile explains too
/// little or a rival placement explains nearly as much.
pub(crate) fn fit_closed_profile(
    points: &[Point2],
    line: &Line2,
    laser: Point2,
    pieces: &[Piece],
    noise_m: f64,
    settings: &ProfileSettings,
) -> Option<ProfileFit> {
    let line = if line.direction.x < 0.0 {
        line.reversed()
    } else {
        *line
    };
    let (lo, hi) = (pieces.first()?.x0_m, pieces.last()?.x1_m);
    let sums = Sums::new(
        points
            .iter()
            .map(|&p| (line.along(p), line.offset(p)))
            .collect(),
    );
    let viewer = line.offset(laser).signum();
    let (first, last) = (*sums.s.first()?, *sums.s.last()?);
    // Placements whose middle lies on the returns.
    let middle = 0.5 * (lo + hi);
    let steps = ((last - first) / settings.step_m).ceil() as usize;
    let scored: Vec<(f64, f64, f64)> = (0..=steps)
        .filter_map(|k| {
            let a = first - middle + k as f64 * settings.step_m;
            explained(&sums, pieces, a, viewer).map(|(e, c)| (a, e, c))
        })
        .collect();
    let &(a, energy, c) = scored.iter().max_by(|x, y| x.1.total_cmp(&y.1))?;
    let variance = noise_m.max(1e-4).powi(2);
    let rival = scored
        .iter()
        .filter(|(b, _, _)| (b - a).abs() > settings.rival_distance_m)
        .map(|(_, e, _)| *e)
        .fold(0.0, f64::max);
    let unique = rival <= settings.max_rival_ratio * energy;
    (energy >= settings.min_energy * variance && unique).then_some(ProfileFit {
        hinge_s_m: a,
        hinge: line.at(a) + line.direction.perp().scale(c),
        face_offset_m: c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser::test_support::gaussian;
    use rand::SeedableRng;

    fn office() -> DoorGeometry {
        DoorGeometry {
            width_inside: 0.942,
            width_outside: 0.902,
            hinge_offset: 0.004,
            depth_inside: 0.0,
            depth_outside: 0.020,
            leaf_thickness: 0.045,
            jamb_width: 0.050,
            frame_wall_gap: 0.004,
            casing_width: 0.0,
            casing_thickness: 0.0,
            handle_offset: 0.06,
            handle_height: 1.0,
        }
    }

    /// `office()`'s frame pieces as `DoorEntry::frame_rects` builds them: the jambs and
    /// the stops, canonical `[x0, x1, y0, y1]`, metres.
    const OFFICE_FRAME: [[f64; 4]; 4] = [
        [-0.05, 0.0, -0.065, 0.0],
        [0.95, 1.0, -0.065, 0.0],
        [0.0, 0.024, -0.065, -0.047],
        [0.926, 0.95, -0.065, -0.047],
    ];

    #[test]
    fn the_outside_profile_of_a_flush_office_door_is_a_leaf_recessed_between_its_stops() {
        let g = office();
        let door = doorsim_msgs::DoorEntry {
            id: "office".into(),
            hinge: Point2::new(0.0, 0.0),
            lock: Point2::new(0.95, 0.0),
            direction: doorsim_msgs::OpeningDirection::Left,
            geometry: g.clone(),
        };
        let built = door.frame_rects();
        assert_eq!(built.len(), OFFICE_FRAME.len());
        for (b, o) in built.iter().zip(&OFFICE_FRAME) {
            assert!(
                b.iter().zip(o).all(|(x, y)| (x - y).abs() < 1e-9),
                "{b:?} vs {o:?}"
            );
        }
        let rects = OFFICE_FRAME;
        let p = profile(&g, &rects, ViewSide::Outside);
        let heights: Vec<(f64, f64, f64)> =
            p.iter().map(|p| (p.x0_m, p.x1_m, p.height_m)).collect();
        assert_eq!(
            heights,
            vec![
                (-0.05, 0.024, 0.065),
                (0.024, 0.926, 0.045),
                (0.926, 1.0, 0.065)
            ]
        );
        // From inside, frame and leaf are one flat face but for the 4 mm gaps between.
        let inside = profile(&g, &rects, ViewSide::Inside);
        assert!(
            inside
                .iter()
                .all(|p| p.height_m == 0.0 || p.x1_m - p.x0_m < 0.005),
            "{inside:?}"
        );
    }

    /// Returns of a laser at `laser` (canonical) on the profile with its pivot at
    /// `hinge_x`, orthographic, every 6 mm, with 1 cm noise.
    fn returns(pieces: &[Piece], hinge_x: f64, seed: u64) -> Vec<Point2> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut points = Vec::new();
        let mut x = -1.0;
        while x < 2.0 {
            let h = pieces
                .iter()
                .find(|p| p.x0_m <= x - hinge_x && x - hinge_x < p.x1_m)
                .map_or(0.05, |p| p.height_m);
            points.push(Point2::new(x, -h + gaussian(&mut rng, 0.01)));
            x += 0.006;
        }
        points
    }

    #[test]
    fn a_recessed_leaf_in_one_centimetre_noise_is_placed_within_a_centimetre() {
        let g = office();
        let rects = OFFICE_FRAME;
        let pieces = profile(&g, &rects, ViewSide::Outside);
        let line = Line2 {
            point: Point2::new(0.0, -0.05),
            direction: Point2::new(1.0, 0.0),
        };
        let laser = Point2::new(0.5, -1.5);
        for (seed, hinge_x) in [(1, 0.0), (2, 0.31), (3, -0.27)] {
            let points = returns(&pieces, hinge_x, seed);
            let fit = fit_closed_profile(
                &points,
                &line,
                laser,
                &pieces,
                0.01,
                &ProfileSettings::default(),
            );
            let fit = fit.unwrap_or_else(|| panic!("no fit for {hinge_x}"));
            assert!(
                (fit.hinge_s_m - hinge_x).abs() < 0.01,
                "{fit:?} vs {hinge_x}"
            );
            // The inside face lies 4.5 cm behind the leaf's outside face at y = −0.045,
            // offset −0.045 + 0.05 from the line at y = −0.05, i.e. at line offset +0.05.
            assert!((fit.face_offset_m - 0.05).abs() < 0.005, "{fit:?}");
        }
        // A flat wall has no such profile.
        let flat: Vec<Point2> = returns(&[], 0.0, 4);
        let none = fit_closed_profile(
            &flat,
            &line,
            laser,
            &pieces,
            0.01,
            &ProfileSettings::default(),
        );
        assert_eq!(none, None);
    }
}
