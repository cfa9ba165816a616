//! Seed 003 §2.1: the major planes of the filtered cloud by RANSAC, largest inlier count
//! first, each refined by a least-squares fit (nalgebra) over its inliers. Planes with
//! fewer inliers than the configured minimum — movable objects such as a chair (Fig. 2) —
//! are not taken.

use super::cloud::{Cell, OrganisedCloud};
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

    /// Whether the plane stands upright (its normal within 20° of horizontal).
    pub fn is_vertical(&self) -> bool {
        self.normal[1].abs() < 20f64.to_radians().sin()
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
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

/// Three points of the pool for a hypothesis: one drawn from the pool, two from the pool
/// cells within `window` cells of it on the grid (sampling near each other, as NAPSAC does,
/// finds a plane that holds few of the points — a jamb's strip of wall — as readily as a
/// large one); `None` when the neighbourhood is empty.
fn local_sample<R: Rng + ?Sized>(
    cloud: &OrganisedCloud,
    pool: &[usize],
    in_pool: &[bool],
    window: usize,
    rng: &mut R,
) -> Option<[usize; 3]> {
    let &first = pool.choose(rng)?;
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
                return Some(picked);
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
    let mut planes = Vec::new();
    while planes.len() < config.max_planes && pool.len() >= config.min_inliers.max(3) {
        let subset: Vec<usize> = pool
            .choose_multiple(rng, config.score_points.min(pool.len()))
            .copied()
            .collect();
        let mut in_pool = vec![false; cloud.cells.len()];
        pool.iter().for_each(|&i| in_pool[i] = true);
        let mut best: Option<(usize, [f64; 3], f64)> = None;
        for _ in 0..config.iterations {
            let Some(s) = local_sample(cloud, &pool, &in_pool, config.sample_window, rng) else {
                continue;
            };
            let Some((n, d)) = through(point(s[0]), point(s[1]), point(s[2])) else {
                continue;
            };
            let score = subset
                .iter()
                .filter(|&&i| (dot(n, point(i)) - d).abs() <= config.distance_m)
                .count();
            if best.is_none_or(|b| score > b.0) {
                best = Some((score, n, d));
            }
        }
        let Some((_, n, d)) = best else { break };
        let near =
            |n: [f64; 3], d: f64, i: usize| (dot(n, point(i)) - d).abs() <= config.distance_m;
        let first: Vec<usize> = pool.iter().copied().filter(|&i| near(n, d, i)).collect();
        let Some((n, d)) = fit_plane(first.iter().map(|&i| point(i))) else {
            break;
        };
        let inliers: Vec<usize> = pool.iter().copied().filter(|&i| near(n, d, i)).collect();
        if inliers.len() < config.min_inliers {
            break;
        }
        pool.retain(|&i| !near(n, d, i));
        planes.push(Plane {
            normal: n,
            d,
            inliers,
        });
    }
    planes
}

/// The angle between two planes' normals, radians in [0, π/2].
pub fn angle_between(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(a, b).abs().min(1.0).acos()
}
