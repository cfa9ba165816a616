//! Seed 003 §2.1: the major planes of the filtered cloud by RANSAC, largest inlier count
//! first, each refined by a least-squares fit (nalgebra) over its inliers. Planes with
//! fewer inliers than the configured minimum — movable objects such as a chair (Fig. 2) —
//! are not taken.
//!
//! A point is an inlier when it lies near the plane *and* its own surface normal (a
//! least-squares fit over a small window of the organised grid, [`grid_normals`]) agrees
//! with the plane's, as PCL's `SACSegmentationFromNormals` does. Distance alone lets one
//! plane run diagonally through a jamb: its wall face, reveal and stop are strips of
//! 5–15 cm, which an L-shape of them fits within a 2 cm band at 20–45° to both.

use super::cloud::{Cell, OrganisedCloud};
use super::normals::grid_normals;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rand::Rng;
use rand::seq::IndexedRandom;
use serde::{Deserialize, Serialize};

/// RANSAC settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RansacConfig {
    /// A point within this of a plane is its inlier, metres.
    pub distance_m: f64,
    /// Hypotheses drawn per plane.
    pub iterations: usize,
    /// Points each hypothesis is scored on (a random subset; the winner is counted on all).
    pub score_points: usize,
    /// A plane needs this many inliers (cells of the sampled grid).
    pub min_inliers: usize,
    /// At most this many planes.
    pub max_planes: usize,
    /// A hypothesis's second and third points lie within this many grid cells of its
    /// first.
    pub sample_window: usize,
    /// A point whose surface normal is known is an inlier only if it lies within this
    /// angle of the plane's normal, degrees.
    #[serde(default = "default_normal_max_deg")]
    pub normal_max_deg: f64,
    /// The window each point's surface normal is fitted over: this many grid cells to
    /// either side along a row, and along a column. Only cells whose range is near the
    /// centre's take part, so on a surface seen edge-on (a jamb's reveal, a few cells
    /// wide) the fit keeps to the surface.
    #[serde(default = "default_normal_window")]
    pub normal_window: [usize; 2],
}

fn default_normal_max_deg() -> f64 {
    25.0
}

fn default_normal_window() -> [usize; 2] {
    [2, 4]
}

impl Default for RansacConfig {
    fn default() -> Self {
        Self {
            distance_m: 0.02,
            iterations: 200,
            score_points: 600,
            min_inliers: 120,
            max_planes: 8,
            sample_window: 12,
            normal_max_deg: default_normal_max_deg(),
            normal_window: default_normal_window(),
        }
    }
}

/// A plane n·p = d in the levelled sensor frame (n unit, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    /// Unit normal, pointing to the sensor's side of the plane (so d ≤ 0).
    pub normal: [f64; 3],
    /// Offset: n·p = d on the plane, metres.
    pub d: f64,
    /// The cloud cells on it.
    pub inliers: Vec<usize>,
}

impl Plane {
    /// Signed distance of `p` from the plane, metres.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        dot(self.normal, p) - self.d
    }

    /// Its unit normal on the floor plane (x, z), `None` for a level plane.
    pub fn floor_normal(&self) -> Option<[f64; 2]> {
        let n = self.normal[0].hypot(self.normal[2]);
        (n > 1e-9).then(|| [self.normal[0] / n, self.normal[2] / n])
    }

    /// Whether the plane stands upright (its normal within 20° of horizontal).
    pub fn is_vertical(&self) -> bool {
        self.normal[1].abs() < 20f64.to_radians().sin()
    }
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product a × b.
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The plane through three points, oriented to face the sensor (d ≤ 0); `None` when they
/// are nearly collinear.
fn through(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Option<([f64; 3], f64)> {
    let n = cross(
        [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
        [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
    );
    let len = dot(n, n).sqrt();
    if len < 1e-6 {
        return None;
    }
    let n = n.map(|x| x / len);
    let d = dot(n, a);
    Some(if d > 0.0 { (n.map(|x| -x), -d) } else { (n, d) })
}

/// The least-squares plane of `points` (the covariance's smallest eigenvector through
/// their mean: Hoppe et al.'s local fit), facing the sensor; `None` for fewer than three.
pub fn fit_plane(points: impl Iterator<Item = [f64; 3]>) -> Option<([f64; 3], f64)> {
    let (mut sum, mut outer, mut n) = (Vector3::zeros(), Matrix3::zeros(), 0usize);
    for p in points {
        let v = Vector3::from(p);
        sum += v;
        outer += v * v.transpose();
        n += 1;
    }
    if n < 3 {
        return None;
    }
    let mean = sum / n as f64;
    let cov = outer / n as f64 - mean * mean.transpose();
    let eig = SymmetricEigen::new(cov);
    let (k, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let normal: [f64; 3] = eig.eigenvectors.column(k).into_owned().into();
    let d = dot(normal, mean.into());
    Some(if d > 0.0 {
        (normal.map(|x| -x), -d)
    } else {
        (normal, d)
    })
}

/// The unit eigenvector of the symmetric `cov` with the smallest eigenvalue λ₀, and the
/// surface variation λ₀ / (λ₀ + λ₁ + λ₂); closed form (the trigonometric solution of the
/// characteristic cubic, then the largest cross product of two rows of cov − λ₀I), some
/// twenty times faster than an iterative solver for the thousands of windows a frame has.
/// `None` for a degenerate (all-zero) `cov`.
pub(crate) fn smallest_eigenvector(cov: [[f64; 3]; 3]) -> Option<([f64; 3], f64)> {
    let a = cov;
    let trace = a[0][0] + a[1][1] + a[2][2];
    if trace.is_nan() || trace <= 0.0 {
        return None;
    }
    let p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let q = trace / 3.0;
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let smallest = if p < 1e-300 {
        q
    } else {
        let b = [0, 1, 2].map(|i| [0, 1, 2].map(|j| (a[i][j] - if i == j { q } else { 0.0 }) / p));
        let det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
            - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
            + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
        let phi = (0.5 * det).clamp(-1.0, 1.0).acos() / 3.0;
        q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos()
    };
    let m = [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i][j] - if i == j { smallest } else { 0.0 }));
    let candidates = [cross(m[0], m[1]), cross(m[0], m[2]), cross(m[1], m[2])];
    let best = candidates
        .into_iter()
        .max_by(|x, y| dot(*x, *x).total_cmp(&dot(*y, *y)))?;
    let len = dot(best, best).sqrt();
    if len.is_nan() || len <= 0.0 {
        return None;
    }
    Some((best.map(|x| x / len), smallest.max(0.0) / trace))
}

/// A window whose points vary more than this off their plane (surface variation) spans a
/// crease: its normal belongs to neither surface. Kinect-v1 noise on a flat wall at 2 m
/// gives a few hundredths.
pub(crate) const MAX_SURFACE_VARIATION: f64 = 0.05;

/// A plane hypothesis from the pool: through a point drawn from it along that point's own
/// surface normal where it has one (one sample suffices, so a jamb's strip of a few cells
/// is hit as often as its share of the pool), else through it and two pool points within
/// `window` grid cells of it (NAPSAC-style local sampling); `None` when that neighbourhood
/// is empty or the three are collinear.
fn hypothesis<R: Rng + ?Sized>(
    cloud: &OrganisedCloud,
    pool: &[usize],
    in_pool: &[bool],
    normals: &[Option<[f64; 3]>],
    window: usize,
    rng: &mut R,
) -> Option<([f64; 3], f64, usize)> {
    let &first = pool.choose(rng)?;
    let p = cloud.cells[first].point()?;
    if let Some(n) = normals[first] {
        return Some((n, dot(n, p), first));
    }
    let (c, r) = ((first % cloud.cols) as i64, (first / cloud.cols) as i64);
    let w = window.max(1) as i64;
    let mut picked = [first; 3];
    let mut found = 1;
    for _ in 0..24 {
        let (dc, dr) = (rng.random_range(-w..=w), rng.random_range(-w..=w));
        let (cc, rr) = (c + dc, r + dr);
        if cc < 0 || rr < 0 || cc >= cloud.cols as i64 || rr >= cloud.rows as i64 {
            continue;
        }
        let j = rr as usize * cloud.cols + cc as usize;
        if in_pool[j] && !picked[..found].contains(&j) {
            picked[found] = j;
            found += 1;
            if found == 3 {
                let q = picked.map(|k| cloud.cells[k].point().unwrap_or([0.0; 3]));
                return through(q[0], q[1], q[2]).map(|(n, d)| (n, d, first));
            }
        }
    }
    None
}

/// The major planes of `cloud`, largest first: each the best of `iterations` three-point
/// hypotheses (sampled locally) scored on a random subset of the points left, refined on
/// its inliers, whose inliers then leave the pool. `rng` draws the samples.
pub fn major_planes<R: Rng + ?Sized>(
    cloud: &OrganisedCloud,
    config: &RansacConfig,
    rng: &mut R,
) -> Vec<Plane> {
    let mut pool = cloud.point_indices();
    let point = |i: usize| match cloud.cells[i] {
        Cell::Point(p) => p,
        _ => [0.0; 3],
    };
    let normals = grid_normals(cloud, config.normal_window, 2.0 * config.distance_m);
    let cos_max = config.normal_max_deg.to_radians().cos();
    let near = |n: [f64; 3], d: f64, i: usize| {
        (dot(n, point(i)) - d).abs() <= config.distance_m
            && normals[i].is_none_or(|m| dot(n, m).abs() >= cos_max)
    };
    let mut planes = Vec::new();
    let mut refused = 0;
    while planes.len() < config.max_planes && pool.len() >= config.min_inliers.max(3) {
        let subset: Vec<usize> = pool
            .choose_multiple(rng, config.score_points.min(pool.len()))
            .copied()
            .collect();
        let mut in_pool = vec![false; cloud.cells.len()];
        pool.iter().for_each(|&i| in_pool[i] = true);
        let mut best: Option<(usize, [f64; 3], f64, usize)> = None;
        for _ in 0..config.iterations {
            let Some((n, d, seed)) =
                hypothesis(cloud, &pool, &in_pool, &normals, config.sample_window, rng)
            else {
                continue;
            };
            let score = subset.iter().filter(|&&i| near(n, d, i)).count();
            if best.is_none_or(|b| score > b.0) {
                best = Some((score, n, d, seed));
            }
        }
        let Some((_, n, d, seed)) = best else { break };
        let first: Vec<usize> = pool.iter().copied().filter(|&i| near(n, d, i)).collect();
        // Refitted on the surface the seed lies on: two parallel strips a few centimetres
        // apart (a jamb's reveal and its stop's side) would pull the fit askew between them.
        let surface = connected_from(cloud, &first, seed);
        let refit = fit_plane(surface.iter().map(|&i| point(i)));
        let inliers: Vec<usize> = refit.map_or_else(Vec::new, |(n, d)| {
            pool.iter().copied().filter(|&i| near(n, d, i)).collect()
        });
        let Some((n, d)) = refit.filter(|_| inliers.len() >= config.min_inliers) else {
            // The best-scoring hypothesis was scattered points (the depth layers a wall's
            // quantised returns leave beside its plane) whose connected surface holds too
            // few: they leave the pool, and a smaller real surface (a jamb's reveal seen
            // at 45°) still gets its turn.
            refused += 1;
            if refused > MAX_REFUSED {
                break;
            }
            pool.retain(|i| first.binary_search(i).is_err());
            continue;
        };
        pool.retain(|&i| !near(n, d, i));
        planes.push(Plane {
            normal: n,
            d,
            inliers,
        });
    }
    absorb_seams(cloud, &mut planes, &pool, config.distance_m);
    planes
}

/// Hypotheses whose surface is too small that [`major_planes`] passes over before it stops.
const MAX_REFUSED: usize = 3;

/// The cells of `members` 4-connected to `seed` on the grid through other members (all of
/// `members` when the seed is not one).
fn connected_from(cloud: &OrganisedCloud, members: &[usize], seed: usize) -> Vec<usize> {
    let mut member = vec![false; cloud.cells.len()];
    members.iter().for_each(|&i| member[i] = true);
    if !member[seed] {
        return members.to_vec();
    }
    let mut reached = vec![seed];
    member[seed] = false;
    let mut next = 0;
    while next < reached.len() {
        let i = reached[next];
        next += 1;
        for j in cloud.neighbours4(i) {
            if member[j] {
                member[j] = false;
                reached.push(j);
            }
        }
    }
    reached
}

/// Gives the points left between planes — within a cell or two of a crease, where the
/// normal's window spans both surfaces and so agrees with neither — to the plane they touch
/// on the grid and lie nearest within `distance_m`, so that the planes' outlines meet at
/// their crease. The planes' fits are kept: only their membership grows.
fn absorb_seams(cloud: &OrganisedCloud, planes: &mut [Plane], left: &[usize], distance_m: f64) {
    let mut label: Vec<Option<usize>> = vec![None; cloud.cells.len()];
    for (k, p) in planes.iter().enumerate() {
        p.inliers.iter().for_each(|&i| label[i] = Some(k));
    }
    let mut left: Vec<usize> = left.to_vec();
    for _ in 0..2 {
        let taken: Vec<(usize, usize)> = left
            .iter()
            .filter_map(|&i| {
                let p = cloud.cells[i].point()?;
                cloud
                    .neighbours4(i)
                    .filter_map(|j| label[j])
                    .map(|k| (k, planes[k].distance(p).abs()))
                    .filter(|&(_, e)| e <= distance_m)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(k, _)| (i, k))
            })
            .collect();
        if taken.is_empty() {
            break;
        }
        for &(i, k) in &taken {
            label[i] = Some(k);
            planes[k].inliers.push(i);
        }
        left.retain(|&i| label[i].is_none());
    }
    planes.iter_mut().for_each(|p| p.inliers.sort_unstable());
}

/// The angle between two planes' normals, radians in [0, π/2].
pub fn angle_between(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(a, b).abs().min(1.0).acos()
}
