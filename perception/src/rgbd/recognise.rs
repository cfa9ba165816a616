//! Seed 003 §3: recognition on the edge points. The points are projected onto the floor
//! plane (§3.1, the XZ plane of the levelled sensor frame); travelling them (§3.2) gathers
//! clusters — grown point by point through neighbours within a few centimetres (a `kiddo`
//! k-d tree), a cluster counting once its first 15 points are visited — and leaving a
//! cluster for the next is a jump. A door's vertical edges project to dots and a
//! staircase's nosings to lines (Fig. 7); each cluster's position is its smoothed-ℓ0 mode
//! (Algorithm 1), which strays do not pull. Jumps are classified (§3.3): between two dots
//! along a wall a door's width apart (0.60–1.15 m, §4) a door jump, between parallel lines
//! a step's run apart a stairs jump. The final recognition (§3.3, step 4) takes the stairs
//! when there is a stairs jump, else the door jump nearest the sensor (the opening's
//! front, whose mid-point is the door's centroid); the door's
//! state is read from the planes in its opening: a leaf parallel to the wall filling it is
//! closed, a leaf at 10–75° to the wall or a leaf edge inside the opening semi-open, none
//! open.

use super::edges::EdgePoint;
use super::planes::{Plane, angle_between};
use super::sl0::{Sl0Params, sparse_mode};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use serde::{Deserialize, Serialize};

/// What the recogniser can answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Landmark {
    /// A fully opened door.
    OpenDoor,
    /// A door partly open.
    SemiOpenDoor,
    /// A closed door.
    ClosedDoor,
    /// A flight of stairs.
    Stairs,
}

impl Landmark {
    /// Every class, in Table 2's order.
    pub const ALL: [Landmark; 4] = [
        Landmark::OpenDoor,
        Landmark::SemiOpenDoor,
        Landmark::ClosedDoor,
        Landmark::Stairs,
    ];

    /// Table 2's name.
    pub fn name(self) -> &'static str {
        match self {
            Landmark::OpenDoor => "open door",
            Landmark::SemiOpenDoor => "semi-open door",
            Landmark::ClosedDoor => "closed door",
            Landmark::Stairs => "stairs",
        }
    }
}

/// Settings of the recognition stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecogniseConfig {
    /// Points this near on the floor plane travel into one cluster, metres.
    pub travel_radius_m: f64,
    /// Points a cluster needs before it counts (§3.2: 15).
    pub warm_up_points: usize,
    /// A dot is at most this long on the floor plane, metres.
    pub dot_max_m: f64,
    /// … and spans at least this height (a vertical edge), metres.
    pub dot_min_height_m: f64,
    /// A line is at least this long, metres.
    pub line_min_m: f64,
    /// Distances between a door's two jamb edges, metres: §4's doors are 0.60–1.15 m
    /// wide, and the edges lie that far apart where they are the frame's inner corners,
    /// but up to a jamb's width (5 cm) further out on each side where they are the wall's
    /// own corners (the near jamb seen at 45° occludes its frame), with a few centimetres
    /// of tolerance for an edge's position. With 1.22 every door wider than 1.10 m seen at
    /// 45° had gone unrecognised.
    pub door_width_m: [f64; 2],
    /// Distances between consecutive nosings along their normal that make a stairs jump,
    /// metres (§4: runs of about 0.3 m).
    pub stair_run_m: [f64; 2],
    /// Algorithm 1's constants for the clusters' modes.
    pub sl0: Sl0Params,
}

impl Default for RecogniseConfig {
    fn default() -> Self {
        Self {
            travel_radius_m: 0.04,
            warm_up_points: 15,
            dot_max_m: 0.12,
            dot_min_height_m: 0.3,
            line_min_m: 0.3,
            door_width_m: [0.55, 1.30],
            stair_run_m: [0.18, 0.5],
            sl0: Sl0Params::default(),
        }
    }
}

/// A cluster's shape on the floor plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClusterShape {
    /// A vertical edge: compact on the floor plane, tall.
    Dot,
    /// A horizontal edge: long on the floor plane.
    Line,
    /// Neither.
    Other,
}

/// A cluster of projected edge points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cluster {
    /// Its position on the floor plane (x, z), metres: the smoothed-ℓ0 mode of its points
    /// (for a line, its mid-point with the mode across it).
    pub centre_m: [f64; 2],
    /// Unit direction of its principal axis on the floor plane (x, z).
    pub axis: [f64; 2],
    /// Its extent along that axis (5th to 95th percentile), metres.
    pub length_m: f64,
    /// The height its points span (5th to 95th percentile of y), metres.
    pub height_m: f64,
    /// Points in it.
    pub points: usize,
    /// Its shape.
    pub shape: ClusterShape,
}

/// A jump between two clusters that §3.3 classifies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Jump {
    /// Indices of the two clusters.
    pub between: [usize; 2],
    /// Whether it is a stairs jump (else a door jump).
    pub stairs: bool,
    /// Their distance (door: along the wall; stairs: along the nosings' normal), metres.
    pub distance_m: f64,
}

/// The recogniser's answer for one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recognition {
    /// The landmark, if one was recognised.
    pub landmark: Option<Landmark>,
    /// Its centroid on the floor plane, levelled sensor frame: lateral x and depth z,
    /// metres.
    pub centroid_m: Option<[f64; 2]>,
    /// The door nearest the sensor, also when stairs won the frame (§3.3's final
    /// recognition names one landmark; a robot passing a door with stairs beyond it
    /// needs both).
    pub door: Option<RecognisedDoor>,
    /// The clusters travelled.
    pub clusters: Vec<Cluster>,
    /// The classified jumps.
    pub jumps: Vec<Jump>,
}

/// A door the recognition found: its state, centroid and jambs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecognisedDoor {
    /// Open, semi-open or closed.
    pub state: Landmark,
    /// The opening's front mid-point on the floor plane, levelled sensor frame (x, z),
    /// metres.
    pub centroid_m: [f64; 2],
    /// Its jambs on the floor plane (x, z), metres, the one with the smaller x first:
    /// the door jump, which also gives the wall's direction.
    pub jambs_m: [[f64; 2]; 2],
    /// The unit normal (x, z) of the wall plane the jambs stand in, towards the sensor,
    /// when one was found: the wall's direction from thousands of points, not two.
    pub wall_normal: Option<[f64; 2]>,
    /// The wall plane's inliers (0 without one): how well its normal is known.
    pub wall_inliers: usize,
    /// A semi-open leaf's angle to its wall, radians, when the leaf's plane was found in
    /// the opening (a leaf seen only by its edge gives none).
    pub leaf_angle_rad: Option<f64>,
    /// Where the door's far jamb lies beyond the Narrow Down Filter's box: the jamb seen
    /// and the width the centroid assumes (`jambs_m` then holds the jamb seen and where
    /// its wall leaves the box; see [`recognise`]).
    #[serde(default)]
    pub cut: Option<CutByBox>,
}

/// How a door whose far jamb the box cuts off was placed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CutByBox {
    /// The jamb seen, on the floor plane (x, z), metres.
    pub seen_jamb_m: [f64; 2],
    /// The opening's width the centroid assumes (the middle of the widths the door can
    /// have), metres: the centroid lies half of it from the seen jamb along the wall.
    pub assumed_width_m: f64,
}

/// The 5th–95th percentile span of `values`.
fn span(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    at(0.95) - at(0.05)
}

/// The fraction of the opening that positions `ts` (0 at one jamb, 1 at the other) cover,
/// in bins of a twentieth: a leaf covers its part of the opening without gaps, where the
/// two jambs' stops, in one plane parallel to the wall, hold only its two ends.
fn coverage(ts: impl Iterator<Item = f64>) -> f64 {
    const BINS: usize = 20;
    let mut count = [0usize; BINS];
    for t in ts.filter(|t| (0.0..1.0).contains(t)) {
        count[((t * BINS as f64) as usize).min(BINS - 1)] += 1;
    }
    count.iter().filter(|&&n| n >= 2).count() as f64 / BINS as f64
}

/// At most 48 evenly spaced values of `values` (Algorithm 1's pseudo-inverse is cubic).
fn thinned(values: &[f64]) -> Vec<f64> {
    let step = values.len().div_ceil(48).max(1);
    values.iter().step_by(step).copied().collect()
}

/// Travels the projected points: clusters grown through neighbours within the radius and
/// of the same `group`, visited in the points' order; those with fewer than the warm-up
/// count are dropped.
fn travel(xz: &[[f64; 2]], group: &[usize], config: &RecogniseConfig) -> Vec<Vec<usize>> {
    if xz.is_empty() {
        return Vec::new();
    }
    let tree = ImmutableKdTree::<f64, 2>::new_from_slice(xz);
    let r2 = config.travel_radius_m * config.travel_radius_m;
    let mut cluster_of = vec![usize::MAX; xz.len()];
    let mut clusters = Vec::new();
    for seed in 0..xz.len() {
        if cluster_of[seed] != usize::MAX {
            continue;
        }
        let id = clusters.len();
        let mut members = vec![seed];
        cluster_of[seed] = id;
        let mut next = 0;
        while next < members.len() {
            let p = members[next];
            next += 1;
            for n in tree.within_unsorted::<SquaredEuclidean>(&xz[p], r2) {
                let q = n.item as usize;
                if cluster_of[q] == usize::MAX && group[q] == group[p] {
                    cluster_of[q] = id;
                    members.push(q);
                }
            }
        }
        clusters.push(members);
    }
    clusters.retain(|c| c.len() >= config.warm_up_points);
    clusters
}

/// Where the traces of two upright planes cross on the floor plane (x, z), if they are
/// not nearly parallel.
fn corner(a: &Plane, b: &Plane) -> Option<[f64; 2]> {
    if !(a.is_vertical() && b.is_vertical()) {
        return None;
    }
    let ([ax, _, az], [bx, _, bz]) = (a.normal, b.normal);
    let det = ax * bz - az * bx;
    (det.abs() > 0.3).then(|| [(a.d * bz - az * b.d) / det, (ax * b.d - a.d * bx) / det])
}

/// The crease corner most of a dot's points lie on: where the two planes they join cross.
fn crease_corner(edges: &[EdgePoint], members: &[usize], planes: &[Plane]) -> Option<[f64; 2]> {
    let mut pairs: Vec<(usize, usize)> = members
        .iter()
        .filter_map(|&i| {
            edges[i]
                .other
                .map(|o| (edges[i].plane.min(o), edges[i].plane.max(o)))
        })
        .collect();
    if pairs.len() * 2 < members.len() {
        return None;
    }
    pairs.sort_unstable();
    let mut best = (0, pairs[0]);
    let mut run = 0;
    for k in 0..pairs.len() {
        run = if k > 0 && pairs[k] == pairs[k - 1] {
            run + 1
        } else {
            1
        };
        if run > best.0 {
            best = (run, pairs[k]);
        }
    }
    let (a, b) = best.1;
    corner(planes.get(a)?, planes.get(b)?)
}

/// A cluster's shape and robust position: a dot on a crease at the corner of its two
/// planes, otherwise the smoothed-ℓ0 mode of its points.
fn describe(
    edges: &[EdgePoint],
    members: &[usize],
    planes: &[Plane],
    config: &RecogniseConfig,
) -> Cluster {
    let xz: Vec<[f64; 2]> = members
        .iter()
        .map(|&i| [edges[i].p[0], edges[i].p[2]])
        .collect();
    let n = xz.len() as f64;
    let mean = [
        xz.iter().map(|p| p[0]).sum::<f64>() / n,
        xz.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
    for p in &xz {
        let (dx, dz) = (p[0] - mean[0], p[1] - mean[1]);
        sxx += dx * dx;
        sxz += dx * dz;
        szz += dz * dz;
    }
    let theta = 0.5 * (2.0 * sxz).atan2(sxx - szz);
    let axis = [theta.cos(), theta.sin()];
    let along: Vec<f64> = xz.iter().map(|p| p[0] * axis[0] + p[1] * axis[1]).collect();
    let across: Vec<f64> = xz
        .iter()
        .map(|p| -p[0] * axis[1] + p[1] * axis[0])
        .collect();
    let mut along_sorted = along.clone();
    let length_m = span(&mut along_sorted);
    let mut heights: Vec<f64> = members.iter().map(|&i| edges[i].p[1]).collect();
    let height_m = span(&mut heights);
    let shape = if length_m <= config.dot_max_m && height_m >= config.dot_min_height_m {
        ClusterShape::Dot
    } else if length_m >= config.line_min_m {
        ClusterShape::Line
    } else {
        ClusterShape::Other
    };
    let mode = |v: &[f64], fallback: f64| {
        sparse_mode(&thinned(v), &config.sl0).map_or(fallback, |(mu, _)| mu)
    };
    let mid_along = {
        let a = &along_sorted;
        0.5 * (a[(a.len() - 1) / 20] + a[(a.len() - 1) * 19 / 20])
    };
    let (u, w) = match shape {
        ClusterShape::Line => (mid_along, mode(&across, 0.0)),
        _ => (mode(&along, mid_along), mode(&across, 0.0)),
    };
    let mode_centre = [u * axis[0] - w * axis[1], u * axis[1] + w * axis[0]];
    let centre_m = match shape {
        ClusterShape::Dot => crease_corner(edges, members, planes)
            .filter(|c| (c[0] - mode_centre[0]).hypot(c[1] - mode_centre[1]) < 0.05)
            .unwrap_or(mode_centre),
        _ => mode_centre,
    };
    Cluster {
        centre_m,
        axis,
        length_m,
        height_m,
        points: members.len(),
        shape,
    }
}

/// A flight's nosings run parallel within this, radians; its side lines lie this close to
/// their normal.
const NOSINGS_PARALLEL_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// Stairs jumps: consecutive parallel lines, ordered along their normal, a run apart.
fn stairs_jumps(clusters: &[Cluster], config: &RecogniseConfig) -> Vec<Jump> {
    let lines: Vec<usize> = (0..clusters.len())
        .filter(|&i| clusters[i].shape == ClusterShape::Line)
        .collect();
    let Some(&first) = lines.iter().max_by_key(|&&i| clusters[i].points) else {
        return Vec::new();
    };
    let a = clusters[first].axis;
    let normal = [-a[1], a[0]];
    let parallel = |i: usize| {
        let b = clusters[i].axis;
        (a[0] * b[0] + a[1] * b[1]).abs() > NOSINGS_PARALLEL_RAD.cos()
    };
    let offset = |i: usize| {
        let c = clusters[i].centre_m;
        c[0] * normal[0] + c[1] * normal[1]
    };
    let mut ordered: Vec<usize> = lines.into_iter().filter(|&i| parallel(i)).collect();
    ordered.sort_by(|&i, &j| offset(i).total_cmp(&offset(j)));
    ordered
        .windows(2)
        .filter_map(|w| {
            let d = (offset(w[1]) - offset(w[0])).abs();
            (config.stair_run_m[0]..=config.stair_run_m[1])
                .contains(&d)
                .then_some(Jump {
                    between: [w[0], w[1]],
                    stairs: true,
                    distance_m: d,
                })
        })
        .collect()
}

/// The wall a pair of dots stands in: of the upright planes passing within 15 cm of both
/// (at the sensor's height) that run on beside the opening ([`runs_on_beside`]), the one
/// they lie nearest (a closed leaf recessed 10–15 cm behind the jambs passes near them
/// too); with it the farther dot's distance from it, metres.
fn wall_of<'p>(
    planes: &'p [Plane],
    a: [f64; 2],
    b: [f64; 2],
    view: &View<'_>,
) -> Option<(usize, &'p Plane, f64)> {
    let off = |p: &Plane| {
        [a, b]
            .iter()
            .map(|c| p.distance([c[0], 0.0, c[1]]).abs())
            .fold(0.0, f64::max)
    };
    planes
        .iter()
        .enumerate()
        .filter(|(_, p)| p.is_vertical() && off(p) < 0.15)
        .filter(|(_, p)| faces_sensor(p, [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]))
        .filter(|(_, p)| runs_on_beside(p, a, b, view))
        .map(|(k, p)| (k, p, off(p)))
        .min_by(|x, y| x.2.total_cmp(&y.2))
}

/// A door's wall is seen at most this far off its normal, radians: further, its face is
/// a grazing streak of depth noise, and what stands there edge-on is a reveal, a leaf
/// opened towards the sensor's line of sight or the side of a chair.
const WALL_MAX_INCIDENCE_RAD: f64 = 70.0 * std::f64::consts::PI / 180.0;

/// Whether `wall` faces the sensor at `at` (floor plane, metres) within
/// [`WALL_MAX_INCIDENCE_RAD`].
fn faces_sensor(wall: &Plane, at: [f64; 2]) -> bool {
    let Some([nx, nz]) = wall.floor_normal() else {
        return false;
    };
    let r = at[0].hypot(at[1]).max(1e-9);
    ((nx * at[0] + nz * at[1]) / r).abs() >= WALL_MAX_INCIDENCE_RAD.cos()
}

/// Beside an opening its wall runs on past a jamb for at least this, metres, or to the
/// Narrow Down Filter box's edge: more than a reveal's depth (§4's walls are 0.10–0.15 m
/// thick).
const WALL_BESIDE_M: f64 = 0.2;

/// Beside a jamb the wall must hold at least this fraction of its own inliers per metre:
/// the few stray cells by a semi-open leaf's hinge that fit the leaf's plane are no wall
/// running on, and the leaf between its hinge jamb and its free edge had read as a closed
/// door in its own plane.
const WALL_BESIDE_DENSITY: f64 = 0.3;

/// Whether `wall` goes on past jamb `a` or `b`, away from the other, for
/// [`WALL_BESIDE_M`] or to within 3 cm of the box's edge. A jamb the box leaves under 8 cm
/// beside cannot tell (its reveal may fill them); with neither able to, the wall is taken.
/// A jamb's reveal, or an open leaf seen edge-on in line with it, ends a door's width
/// from the far dot: two dots at its ends are no door.
fn runs_on_beside(wall: &Plane, a: [f64; 2], b: [f64; 2], view: &View<'_>) -> bool {
    let width = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-9);
    let u = [(b[0] - a[0]) / width, (b[1] - a[1]) / width];
    // The wall's inliers (thinned) on the floor plane, once.
    let floor: Vec<[f64; 2]> = wall
        .inliers
        .iter()
        .step_by(3)
        .map(|&i| view.cloud_point(i))
        .map(|q| [q[0], q[2]])
        .collect();
    // Metres past `jamb` along `dir` of each inlier beyond it.
    let past = |jamb: [f64; 2], dir: [f64; 2]| -> Vec<f64> {
        floor
            .iter()
            .map(|q| (q[0] - jamb[0]) * dir[0] + (q[1] - jamb[1]) * dir[1])
            .filter(|&t| t > 0.01)
            .collect()
    };
    let mut told = [(a, [-u[0], -u[1]]), (b, u)]
        .into_iter()
        .map(|(jamb, dir)| {
            (
                jamb,
                dir,
                WALL_BESIDE_M.min(view.room_from(jamb, dir) - 0.03),
            )
        })
        .filter(|&(_, _, need)| need > 0.05)
        .peekable();
    // The wall's (thinned) inliers per metre along the opening's line.
    let mut along: Vec<f64> = floor.iter().map(|q| q[0] * u[0] + q[1] * u[1]).collect();
    let per_m = floor.len() as f64 / span(&mut along).max(0.05);
    told.peek().is_none()
        || told.any(|(jamb, dir, need)| {
            let mut beyond = past(jamb, dir);
            let dense = beyond.len() as f64 >= (WALL_BESIDE_DENSITY * per_m * need).max(10.0);
            dense && quantile(&mut beyond, 0.98) >= need
        })
}

/// The `q`-quantile of `values` (sorted in place), 0 for none.
fn quantile(values: &mut [f64], q: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    values
        .get(((values.len().max(1) - 1) as f64 * q) as usize)
        .copied()
        .unwrap_or(0.0)
}

/// What the recognition sees beyond the edge points: the cloud's cells and the Narrow
/// Down Filter box's lateral limits.
pub(crate) struct View<'a> {
    /// The position of a cloud cell, levelled sensor frame, metres.
    pub cloud_point: &'a dyn Fn(usize) -> [f64; 3],
    /// The box's lateral limits (x), metres.
    pub box_x_m: [f64; 2],
}

impl View<'_> {
    /// The position of cloud cell `i`, levelled sensor frame, metres.
    fn cloud_point(&self, i: usize) -> [f64; 3] {
        (self.cloud_point)(i)
    }

    /// Metres from `at` along the floor-plane unit `dir` to the box's lateral edge
    /// (infinite when `dir` runs parallel to it).
    fn room_from(&self, at: [f64; 2], dir: [f64; 2]) -> f64 {
        if dir[0] > 1e-3 {
            (self.box_x_m[1] - at[0]) / dir[0]
        } else if dir[0] < -1e-3 {
            (self.box_x_m[0] - at[0]) / dir[0]
        } else {
            f64::INFINITY
        }
    }
}

/// Door jumps: pairs of dots a door's width apart in one wall.
fn door_jumps(
    clusters: &[Cluster],
    planes: &[Plane],
    view: &View<'_>,
    config: &RecogniseConfig,
) -> Vec<Jump> {
    let dots: Vec<usize> = (0..clusters.len())
        .filter(|&i| clusters[i].shape == ClusterShape::Dot)
        .collect();
    let mut jumps = Vec::new();
    for (k, &i) in dots.iter().enumerate() {
        for &j in &dots[k + 1..] {
            let (a, b) = (clusters[i].centre_m, clusters[j].centre_m);
            let d = (a[0] - b[0]).hypot(a[1] - b[1]);
            if (config.door_width_m[0]..=config.door_width_m[1]).contains(&d)
                && wall_of(planes, a, b, view).is_some()
            {
                jumps.push(Jump {
                    between: [i, j],
                    stairs: false,
                    distance_m: d,
                });
            }
        }
    }
    jumps
}

/// A plane in a door's opening is its leaf only if its points there span at least this
/// height, metres (Table 1's band is 0.8 m tall; a stair's riser 0.2 m).
const LEAF_MIN_HEIGHT_M: f64 = 0.4;

/// … and reach across at least this fraction of the opening (a leaf at 75° spans a
/// quarter of it).
const LEAF_MIN_ACROSS: f64 = 0.2;

/// A leaf's free edge lies at least this far behind the wall's face, metres: deeper than
/// the frame's corners (§4: 0.10–0.15 m deep, and the stop a leaf's thickness more); a
/// 0.6 m leaf at 25° reaches 0.25 m.
const LEAF_EDGE_MIN_BEHIND_M: f64 = 0.22;

/// A leaf edge seen behind the opening at least this steeply from its hinge is an open
/// leaf's, radians: §4's semi-open leaves stand at 25–60°, its open ones at 85–100°,
/// and seen from the wall's face corner (a stop's width before the hinge) an open leaf's
/// edge lies 5–10° flatter.
const LEAF_EDGE_OPEN_RAD: f64 = 70.0 * std::f64::consts::PI / 180.0;

/// A dot within this of an open leaf's plane is that leaf's edge, metres.
const OPEN_LEAF_EDGE_M: f64 = 0.03;

/// The door's state from the planes and dots in the opening between `a` and `b` of `wall`,
/// and a semi-open leaf's angle to the wall (radians) when its plane was seen.
fn door_state(
    planes: &[Plane],
    wall: usize,
    clusters: &[Cluster],
    a: [f64; 2],
    b: [f64; 2],
    view: &View<'_>,
) -> (Landmark, Option<f64>) {
    let w = &planes[wall];
    let along = [(b[0] - a[0]), (b[1] - a[1])];
    let width = along[0].hypot(along[1]).max(1e-9);
    let along = [along[0] / width, along[1] / width];
    let t = |p: [f64; 2]| ((p[0] - a[0]) * along[0] + (p[1] - a[1]) * along[1]) / width;
    // Behind the wall: the side away from the sensor (the normal faces the sensor).
    let behind = |p: [f64; 2]| -w.distance([p[0], 0.0, p[1]]);
    // The plane the jambs lie in counts too: when the pair is the leaf's corners (the
    // wall's face beside them out of the filter's box), the leaf is that plane.
    let mut open_leaves = Vec::new();
    for p in planes.iter().filter(|p| p.is_vertical()) {
        let in_opening_3d: Vec<[f64; 3]> = p
            .inliers
            .iter()
            .map(|&i| view.cloud_point(i))
            .filter(|q| {
                let q = [q[0], q[2]];
                (0.05..=0.95).contains(&t(q)) && (-0.05..=1.3).contains(&behind(q))
            })
            .collect();
        // A leaf stands as tall as the filter's band; a stair's riser behind an open door
        // (0.2 m) does not.
        let tall =
            span(&mut in_opening_3d.iter().map(|q| q[1]).collect::<Vec<_>>()) >= LEAF_MIN_HEIGHT_M;
        if in_opening_3d.len() < 30 || !tall {
            continue;
        }
        let in_opening: Vec<[f64; 2]> = in_opening_3d.iter().map(|q| [q[0], q[2]]).collect();
        let angle = angle_between(p.normal, w.normal).to_degrees();
        let covered = coverage(in_opening.iter().map(|q| t(*q)));
        if angle < 10.0 && covered >= 0.5 {
            return (Landmark::ClosedDoor, None);
        }
        // A leaf reaches across the opening; a jamb's reveal (its noisy, narrow strip
        // often fitted 20–50° off) hugs one side.
        if (10.0..=75.0).contains(&angle) && covered >= LEAF_MIN_ACROSS {
            return (Landmark::SemiOpenDoor, Some(angle.to_radians()));
        }
        if angle > 75.0 {
            open_leaves.push(p);
        }
    }
    // A leaf seen only by its free edge: a dot behind the opening, at an angle short of
    // an open leaf's from the hinge (the jamb about a leaf's width from it), and not on a
    // plane standing open across the wall in the opening (an open leaf's own edge: where
    // a rail or its far end cuts it, a dot on it lies nearer its hinge than a leaf's width,
    // and against the other jamb it had looked like a semi-open leaf's free edge).
    let on_open_leaf = |c: [f64; 2]| {
        open_leaves
            .iter()
            .any(|p| p.distance([c[0], 0.0, c[1]]).abs() <= OPEN_LEAF_EDGE_M)
    };
    let leaf_edge = clusters.iter().any(|c| {
        let (t, behind) = (t(c.centre_m), behind(c.centre_m));
        let from = |j: [f64; 2]| (c.centre_m[0] - j[0]).hypot(c.centre_m[1] - j[1]);
        let beside_m = if (from(a) - width).abs() <= (from(b) - width).abs() {
            t * width
        } else {
            (1.0 - t) * width
        };
        c.shape == ClusterShape::Dot
            && (0.15..=0.85).contains(&t)
            && behind > LEAF_EDGE_MIN_BEHIND_M
            && behind.atan2(beside_m.abs()) < LEAF_EDGE_OPEN_RAD
            && !on_open_leaf(c.centre_m)
    });
    let state = if leaf_edge {
        Landmark::SemiOpenDoor
    } else {
        Landmark::OpenDoor
    };
    (state, None)
}

/// The jambs' mid-point moved onto the wall's face when the pair `a`, `b` are corners behind
/// it: the nearest upright plane parallel to `wall` 2–30 cm before them with points beside
/// the opening (outside the jambs).
fn on_wall_face(
    planes: &[Plane],
    wall: usize,
    a: [f64; 2],
    b: [f64; 2],
    view: &View<'_>,
) -> [f64; 2] {
    let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
    let w = &planes[wall];
    let (width, along) = {
        let d = [b[0] - a[0], b[1] - a[1]];
        let n = d[0].hypot(d[1]).max(1e-9);
        (n, [d[0] / n, d[1] / n])
    };
    let t = |q: [f64; 2]| ((q[0] - a[0]) * along[0] + (q[1] - a[1]) * along[1]) / width;
    let in_front = |p: &Plane| p.distance([mid[0], 0.0, mid[1]]);
    let face = planes
        .iter()
        .filter(|p| p.is_vertical() && angle_between(p.normal, w.normal) < 10f64.to_radians())
        .filter(|p| (0.02..=0.3).contains(&-in_front(p)))
        .filter(|p| {
            p.inliers
                .iter()
                .map(|&i| view.cloud_point(i))
                .filter(|q| !(-0.02..=1.02).contains(&t([q[0], q[2]])))
                .count()
                >= 30
        })
        .min_by(|x, y| in_front(y).total_cmp(&in_front(x)));
    match face {
        // Along the plane's normal (towards the sensor) onto the plane.
        Some(p) => {
            let d = -in_front(p);
            [mid[0] + d * p.normal[0], mid[1] + d * p.normal[2]]
        }
        None => forward_to_reveals_front(planes, wall, [a, b], mid, view),
    }
}

/// `mid` moved along `wall`'s normal (towards the sensor) to the front of the jambs'
/// reveals when the wall's face beside the opening is out of the box: the reveals, upright
/// planes across the wall at a jamb, run from the jamb's back corner to the face, the
/// wall's thickness (§4: 0.10–0.15 m) in front of it. Unmoved without a reveal in front.
fn forward_to_reveals_front(
    planes: &[Plane],
    wall: usize,
    jambs: [[f64; 2]; 2],
    mid: [f64; 2],
    view: &View<'_>,
) -> [f64; 2] {
    match (
        reveals_depth_m(planes, wall, jambs, view),
        planes[wall].floor_normal(),
    ) {
        (Some(front), Some([nx, nz])) => [mid[0] + front * nx, mid[1] + front * nz],
        _ => mid,
    }
}

/// How far the jambs' reveals reach in front of `wall` (along its normal, towards the
/// sensor), metres, when that is 2–30 cm: the wall's thickness.
fn reveals_depth_m(
    planes: &[Plane],
    wall: usize,
    jambs: [[f64; 2]; 2],
    view: &View<'_>,
) -> Option<f64> {
    let w = &planes[wall];
    let [nx, nz] = w.floor_normal()?;
    let along = [-nz, nx];
    let front = planes
        .iter()
        .filter(|p| p.is_vertical() && angle_between(p.normal, w.normal) > 70f64.to_radians())
        .filter_map(|p| {
            let mut ahead: Vec<f64> = p
                .inliers
                .iter()
                .step_by(2)
                .map(|&i| view.cloud_point(i))
                .filter(|q| {
                    jambs
                        .iter()
                        .any(|j| ((q[0] - j[0]) * along[0] + (q[2] - j[1]) * along[1]).abs() < 0.06)
                })
                .map(|q| w.distance(q))
                .filter(|&d| (-0.05..=0.35).contains(&d))
                .collect();
            (ahead.len() >= 20).then(|| quantile(&mut ahead, 0.95))
        })
        .fold(0.0, f64::max);
    (0.02..=0.3).contains(&front).then_some(front)
}

/// §3: the landmark in `edges` (levelled sensor frame) among `planes`; `cloud_point`
/// gives the position of a cloud cell.
pub fn recognise(
    edges: &[EdgePoint],
    planes: &[Plane],
    cloud_point: &dyn Fn(usize) -> [f64; 3],
    box_x_m: [f64; 2],
    config: &RecogniseConfig,
) -> Recognition {
    let xz: Vec<[f64; 2]> = edges.iter().map(|e| [e.p[0], e.p[2]]).collect();
    // Upright edges (jambs, a stair's sides) travel together; a horizontal edge only with
    // the others of its own plane. On the floor plane a flight's side meets every nosing
    // and its top outline runs from one nosing to the next: one cluster would take them
    // all.
    let group: Vec<usize> = edges
        .iter()
        .map(|e| if e.upright { usize::MAX } else { e.plane })
        .collect();
    let clusters: Vec<Cluster> = travel(&xz, &group, config)
        .iter()
        .map(|members| describe(edges, members, planes, config))
        .collect();
    let stairs = stairs_jumps(&clusters, config);
    let view = View {
        cloud_point,
        box_x_m,
    };
    let doors = door_jumps(&clusters, planes, &view, config);
    let mut jumps = stairs.clone();
    jumps.extend(doors.iter().copied());
    let door = nearest_door(&doors, &clusters, planes, &view)
        .or_else(|| cut_door(&clusters, planes, &view, config));
    let (landmark, centroid_m) = if stairs.is_empty() {
        (door.map(|d| d.state), door.map(|d| d.centroid_m))
    } else {
        (
            Some(Landmark::Stairs),
            Some(stairs_centroid(&stairs, &clusters)),
        )
    };
    Recognition {
        landmark,
        centroid_m,
        door,
        clusters,
        jumps,
    }
}

/// The stairs' centroid: on the mean of the nosings' lines, midway between the flight's
/// ends.
///
/// An end is the flight's side where it is seen: a line across the nosings (a side face's
/// or stringer's sloping edge, in the floor projection a line along the flight) at the end
/// of their extent. Elsewhere it is where the union of the nosings' extents stops. The
/// field of view and Table 1's box cut each nosing elsewhere, the nearer ones shorter, so
/// at 45° the mean of each nosing's own midpoint slid towards the side the near nosings
/// keep and came some 4 cm too close; one end seen on one nosing is that end on all. The
/// nosings' own ends read a few centimetres off at 45° (the one by the visible side face
/// runs on past it, the far one stops short of its occluding edge), which the side's line
/// does not.
fn stairs_centroid(stairs: &[Jump], clusters: &[Cluster]) -> [f64; 2] {
    let mut nosings: Vec<usize> = stairs.iter().flat_map(|j| j.between).collect();
    nosings.sort_unstable();
    nosings.dedup();
    let Some(&first) = nosings.first() else {
        return [0.0, 0.0];
    };
    let along = clusters[first].axis;
    let across = [-along[1], along[0]];
    let dot = |p: [f64; 2], q: [f64; 2]| p[0] * q[0] + p[1] * q[1];
    let (mut lo, mut hi, mut offsets) = (f64::INFINITY, f64::NEG_INFINITY, Vec::new());
    for &i in &nosings {
        let line = &clusters[i];
        let u = dot(line.centre_m, along);
        // Half its whole extent along the common axis (the nosings are parallel within
        // `NOSINGS_PARALLEL_RAD`): the 5th to 95th percentile spans nine tenths of evenly
        // spread points.
        let half = 0.5 * line.length_m / 0.9 * dot(line.axis, along).abs();
        lo = lo.min(u - half);
        hi = hi.max(u + half);
        offsets.push(dot(line.centre_m, across));
    }
    let v = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let (v_lo, v_hi) = offsets
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &o| {
            (a.min(o), b.max(o))
        });
    // Lines across the nosings that span at least half their depth: the flight's sides.
    let sides: Vec<f64> = clusters
        .iter()
        .filter(|c| {
            c.shape == ClusterShape::Line && dot(c.axis, across).abs() > NOSINGS_PARALLEL_RAD.cos()
        })
        .filter(|c| {
            let o = dot(c.centre_m, across);
            let half = 0.5 * c.length_m;
            (o + half).min(v_hi) - (o - half).max(v_lo) >= 0.5 * (v_hi - v_lo)
        })
        .map(|c| dot(c.centre_m, along))
        .collect();
    let side_near = |end: f64| {
        sides
            .iter()
            .copied()
            .filter(|u| (u - end).abs() <= SIDE_REACH_M)
            .min_by(|a, b| (a - end).abs().total_cmp(&(b - end).abs()))
            .unwrap_or(end)
    };
    let u = 0.5 * (side_near(lo) + side_near(hi));
    [u * along[0] + v * across[0], u * along[1] + v * across[1]]
}

/// A line across the nosings is the flight's side when it lies this close to the end of
/// their extent, metres.
const SIDE_REACH_M: f64 = 0.1;

/// A door jump loses to another across the same bearings whose dots stand in their wall
/// more than this better, metres.
const WALL_FIT_SLACK_M: f64 = 0.03;

/// The door of the jump nearest the sensor (the opening's front), its state and centroid.
/// A jump is passed over when another across the same bearings from the sensor stands in
/// its wall better by more than [`WALL_FIT_SLACK_M`]: a chair's corner before a door and a
/// jamb behind it make a jump nearer the sensor than the door's own, in the chair's face,
/// and the jamb lies centimetres off that face. (A door beside it in view does not
/// compete so, nor one seen through it: the near door is then open, its jambs on its
/// wall's face.)
fn nearest_door(
    doors: &[Jump],
    clusters: &[Cluster],
    planes: &[Plane],
    view: &View<'_>,
) -> Option<RecognisedDoor> {
    // Each jump's dots, the one with the smaller x first, and its wall.
    let ends = |j: &Jump| {
        let [a, b] = j.between.map(|i| clusters[i].centre_m);
        if a[0] <= b[0] { [a, b] } else { [b, a] }
    };
    let range = |j: &Jump| ends(j).iter().map(|c| c[0].hypot(c[1])).sum::<f64>();
    let walls: Vec<_> = doors
        .iter()
        .map(|j| {
            let [a, b] = ends(j);
            wall_of(planes, a, b, view)
        })
        .collect();
    let offsets: Vec<f64> = walls
        .iter()
        .map(|w| w.map_or(f64::INFINITY, |w| w.2))
        .collect();
    let bearings = |j: &Jump| {
        let [a, b] = ends(j).map(|c| c[0].atan2(c[1]));
        [a.min(b), a.max(b)]
    };
    let overlap = |x: &Jump, y: &Jump| {
        let ([x0, x1], [y0, y1]) = (bearings(x), bearings(y));
        x0 <= y1 && y0 <= x1
    };
    let beaten = |k: usize| {
        (0..doors.len())
            .any(|m| offsets[m] + WALL_FIT_SLACK_M < offsets[k] && overlap(&doors[k], &doors[m]))
    };
    let door = (0..doors.len())
        .filter(|&k| !beaten(k))
        .min_by(|&x, &y| range(&doors[x]).total_cmp(&range(&doors[y])))?;
    let [a, b] = ends(&doors[door]);
    let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
    let wall = walls[door];
    let wall_normal = wall.and_then(|(_, p, _)| p.floor_normal());
    let ((state, leaf_angle_rad), centroid_m) =
        wall.map_or(((Landmark::OpenDoor, None), mid), |(wall, _, _)| {
            (
                door_state(planes, wall, clusters, a, b, view),
                on_wall_face(planes, wall, a, b, view),
            )
        });
    Some(RecognisedDoor {
        state,
        centroid_m,
        jambs_m: [a, b],
        wall_normal,
        wall_inliers: wall.map_or(0, |(_, p, _)| p.inliers.len()),
        leaf_angle_rad,
        cut: None,
    })
}

/// A jamb's dot stands on the wall's face if it lies within this of the wall plane, metres.
const ON_FACE_M: f64 = 0.03;

/// The door whose far jamb the Narrow Down Filter's box cuts off (`box_x_m`: its lateral
/// limits, levelled sensor frame): a dot on the face of an upright wall plane, the wall
/// continuing on one side of it and open or recessed on the other up to the box's edge, at
/// least [`RecogniseConfig::door_width_m`]'s lower end and at most its upper end away. A
/// door 1.15 m wide seen from 1.5 m leaves a few centimetres of wall beside each jamb
/// inside Table 1's 1.2 m box, or none; §4's doors are 0.60–1.15 m wide. Its width is
/// taken as the middle of those it can have (from the box's edge to the widest door), so
/// the centroid's lateral error is at most a quarter of that range.
fn cut_door(
    clusters: &[Cluster],
    planes: &[Plane],
    view: &View<'_>,
    config: &RecogniseConfig,
) -> Option<RecognisedDoor> {
    let mut dots: Vec<&Cluster> = clusters
        .iter()
        .filter(|c| c.shape == ClusterShape::Dot)
        .collect();
    dots.sort_by(|a, b| {
        let r = |c: &Cluster| c.centre_m[0].hypot(c.centre_m[1]);
        r(a).total_cmp(&r(b))
    });
    let opening = dots.iter().find_map(|dot| {
        cut_opening_at(dot.centre_m, planes, view, config)
            .or_else(|| revealed_opening_at(dot.centre_m, planes, view, config))
    })?;
    Some(opening.door(planes, clusters, view, config.door_width_m[1]))
}

/// The opening at the dot `jamb` whose wall's face the box cuts off beside it: a jamb's
/// reveal (an upright plane across the leaf's, 5–30 cm deep towards the sensor) meets a
/// leaf or stop plane there, and that plane runs on from the jamb to the box's edge, a
/// door's width or less away ([`CutOpening::door`] reads its state and centroid).
fn revealed_opening_at(
    jamb: [f64; 2],
    planes: &[Plane],
    view: &View<'_>,
    config: &RecogniseConfig,
) -> Option<CutOpening> {
    let [w_min, w_max] = config.door_width_m;
    let on = |p: &Plane| p.distance([jamb[0], 0.0, jamb[1]]).abs() <= ON_FACE_M;
    let (k, back) = planes
        .iter()
        .enumerate()
        .filter(|(_, p)| p.is_vertical() && on(p) && faces_sensor(p, jamb))
        .max_by_key(|(_, p)| p.inliers.len())?;
    let [nx, nz] = back.floor_normal()?;
    if reveals_depth_m(planes, k, [jamb, jamb], view)? < 0.05 {
        return None;
    }
    // The opening runs along the back plane on the side most of its points lie.
    let at = |q: [f64; 3]| (q[0] - jamb[0]) * -nz + (q[2] - jamb[1]) * nx;
    let (ahead, all) = back
        .inliers
        .iter()
        .step_by(3)
        .fold((0usize, 0usize), |(ahead, all), &i| {
            (ahead + usize::from(at(view.cloud_point(i)) > 0.05), all + 1)
        });
    let side = if 2 * ahead >= all { 1.0 } else { -1.0 };
    let along = [side * -nz, side * nx];
    let open_m = view.room_from(jamb, along);
    if !(w_min..=w_max).contains(&open_m) {
        return None;
    }
    Some(CutOpening {
        plane: k,
        jamb,
        along,
        open_m,
        centre_along: along,
    })
}

/// An opening the box cuts off: from the dot `jamb` on `plane` along the floor-plane unit
/// `along` for `open_m` to the box's edge; the centroid lies half the door's assumed
/// width from the jamb along `centre_along` (the wall's direction).
struct CutOpening {
    plane: usize,
    jamb: [f64; 2],
    along: [f64; 2],
    open_m: f64,
    centre_along: [f64; 2],
}

impl CutOpening {
    /// The door: its state from the planes in the opening; its width the middle of those it
    /// can have (from the box's edge to the narrower of `w_max` and §4's widest, 1.15 m),
    /// the centroid moved forward to the reveals' front.
    fn door(
        &self,
        planes: &[Plane],
        clusters: &[Cluster],
        view: &View<'_>,
        w_max: f64,
    ) -> RecognisedDoor {
        let (jamb, along, open_m) = (self.jamb, self.along, self.open_m);
        let edge = [jamb[0] + open_m * along[0], jamb[1] + open_m * along[1]];
        let (a, b) = if jamb[0] <= edge[0] {
            (jamb, edge)
        } else {
            (edge, jamb)
        };
        let (state, leaf_angle_rad) = door_state(planes, self.plane, clusters, a, b, view);
        let width = 0.5 * (open_m.max(0.6) + w_max.min(1.15));
        let c = self.centre_along;
        let centre = [jamb[0] + 0.5 * width * c[0], jamb[1] + 0.5 * width * c[1]];
        let wall = &planes[self.plane];
        RecognisedDoor {
            state,
            centroid_m: forward_to_reveals_front(planes, self.plane, [jamb, jamb], centre, view),
            jambs_m: [a, b],
            wall_normal: wall.floor_normal(),
            wall_inliers: wall.inliers.len(),
            leaf_angle_rad,
            cut: Some(CutByBox {
                seen_jamb_m: jamb,
                assumed_width_m: width,
            }),
        }
    }
}

/// The direction along `wall` on the floor plane (the sense of `along`) from the largest
/// upright plane parallel to it within 10°: a closed leaf holds far more points than a
/// strip of wall beside a jamb.
fn wall_direction(planes: &[Plane], wall: &Plane, along: [f64; 2]) -> [f64; 2] {
    planes
        .iter()
        .filter(|p| p.is_vertical() && angle_between(p.normal, wall.normal) < 0.17)
        .max_by_key(|p| p.inliers.len())
        .and_then(Plane::floor_normal)
        .map_or(along, |[nx, nz]| {
            let s = (-nz * along[0] + nx * along[1]).signum();
            [-s * nz, s * nx]
        })
}

/// [`cut_door`]'s opening at the dot `jamb` on a wall's face, trying the wall planes it
/// stands on and both sides.
fn cut_opening_at(
    jamb: [f64; 2],
    planes: &[Plane],
    view: &View<'_>,
    config: &RecogniseConfig,
) -> Option<CutOpening> {
    let [w_min, w_max] = config.door_width_m;
    for (k, wall) in planes.iter().enumerate() {
        if !wall.is_vertical()
            || wall.distance([jamb[0], 0.0, jamb[1]]).abs() > ON_FACE_M
            || !faces_sensor(wall, jamb)
        {
            continue;
        }
        let Some([nx, nz]) = wall.floor_normal() else {
            continue;
        };
        for side in [-1.0, 1.0] {
            // Along the wall's trace, towards the side of the box's edge `side`.
            let along = [side * -nz, side * nx];
            if along[0].abs() < 0.3 {
                continue;
            }
            let edge_x = if along[0] > 0.0 {
                view.box_x_m[1]
            } else {
                view.box_x_m[0]
            };
            let open_m = (edge_x - jamb[0]) / along[0];
            if !(w_min..=w_max).contains(&open_m) {
                continue;
            }
            let at = |q: [f64; 3]| (q[0] - jamb[0]) * along[0] + (q[2] - jamb[1]) * along[1];
            let wall_at: Vec<f64> = wall
                .inliers
                .iter()
                .map(|&i| at(view.cloud_point(i)))
                .collect();
            // The wall goes on behind the jamb and leaves the opening free to the edge.
            let behind = wall_at
                .iter()
                .filter(|&&t| (-0.15..-0.005).contains(&t))
                .count();
            let across = coverage(wall_at.iter().map(|t| (t / open_m - 0.05) / 0.95));
            if behind < 30 || across > 0.1 {
                continue;
            }
            return Some(CutOpening {
                plane: k,
                jamb,
                along,
                open_m,
                centre_along: wall_direction(planes, wall, along),
            });
        }
    }
    None
}

#[cfg(test)]
#[path = "recognise_tests.rs"]
mod tests;
