//! Seed 003 §2.1–2.2: each plane's hull, the normals of its points (Hoppe et al.'s local
//! plane fit over the k nearest inliers, a `kiddo` k-d tree), the band-pass outlier
//! filter, and the edge points.
//!
//! On the organised cloud the concave hull of a plane's inliers is the outline of its cells:
//! the inlier cells with a 4-neighbour that is not on the plane. Where that neighbour is
//! cut by the Narrow Down Filter's box or is off the image, the outline is the filter's, not
//! the landmark's, and yields no edge. Otherwise a hull point is an edge point when
//! - its normal and the normal of the plane of a neighbouring cell differ by more than
//!   45° (§2.2: a crease, where a jamb's reveal meets the wall or a riser its tread), or
//! - its plane ends there in front of a farther surface or of no return at all (an
//!   occluding boundary: the jamb of an open door seen square on, whose reveal is
//!   edge-on and holds no plane).
//!
//! The occluded side of a depth step (the far surface's cells next to it) is a shadow, not
//! an edge. Points whose normal is not within the band-pass tolerance of their plane's
//! (§2.2: 1 − |n · n_plane| > σ_min) are outliers and dropped first.

use super::cloud::{Cell, OrganisedCloud};
use super::planes::{Plane, angle_between, fit_plane};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use serde::{Deserialize, Serialize};
use std::num::NonZero;

/// Settings of the hull and edge-point steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EdgeConfig {
    /// Inliers in each hull point's local plane fit (Hoppe et al.).
    pub normal_neighbours: usize,
    /// The band-pass filter: a point is an outlier when 1 − |n · n_plane| exceeds this
    /// (§2.2: σ_min = 0.01, about 8°).
    pub band_pass_sigma_min: f64,
    /// Normals differing by more than this make a crease, degrees (§2.2: 45°).
    pub crease_deg: f64,
    /// A range step larger than this between neighbouring cells is a depth discontinuity,
    /// metres.
    pub step_m: f64,
}

impl Default for EdgeConfig {
    fn default() -> Self {
        Self {
            normal_neighbours: 48,
            band_pass_sigma_min: 0.01,
            crease_deg: 45.0,
            step_m: 0.05,
        }
    }
}

/// How a hull point makes an edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EdgeKind {
    /// Two planes meet at an angle over 45°.
    Crease,
    /// The plane ends before a farther surface or none.
    Occluding,
}

/// An edge point, levelled sensor frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EdgePoint {
    /// Position, metres.
    pub p: [f64; 3],
    /// Its local normal (unit).
    pub normal: [f64; 3],
    /// The plane it bounds (index into the planes).
    pub plane: usize,
    /// For a crease, the plane it meets.
    pub other: Option<usize>,
    /// How it makes an edge.
    pub kind: EdgeKind,
    /// Whether its edge runs upright in the image: its plane ends towards a left or right
    /// neighbour only, not one above or below. A level sensor sees a vertical edge (a
    /// jamb, a stair's side) upright and a horizontal one (a nosing) across.
    #[serde(default)]
    pub upright: bool,
}

/// What the hull step found at a hull cell.
#[derive(Debug, Clone, Copy, PartialEq)]
enum HullKind {
    /// Against a farther surface or no return.
    Occluding,
    /// Where the plane meets another surface without a step: the plane there, if any.
    Meets(Option<usize>),
}

fn range(p: [f64; 3]) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

/// A hull cell: its index, its plane, what lies beyond it, and whether its edge runs
/// upright in the image (see [`EdgePoint::upright`]).
type HullCell = (usize, usize, HullKind, bool);

/// Each plane's hull cells and what lies beyond them (`label[i]`: the plane of cell `i`).
fn hull_cells(
    cloud: &OrganisedCloud,
    label: &[Option<usize>],
    config: &EdgeConfig,
) -> Vec<HullCell> {
    let mut hull = Vec::new();
    for (i, plane) in label.iter().enumerate() {
        let (Some(plane), Cell::Point(p)) = (*plane, cloud.cells[i]) else {
            continue;
        };
        let mut kind = None;
        let (mut across_row, mut across_column) = (false, false);
        for j in cloud.neighbours4(i) {
            if label[j] == Some(plane) {
                continue;
            }
            let beyond = match cloud.cells[j] {
                Cell::NoReturn => Some(HullKind::Occluding),
                Cell::OutsideBox { range_m } => {
                    (range_m - range(p) > config.step_m).then_some(HullKind::Occluding)
                }
                Cell::Point(q) => {
                    let step = range(q) - range(p);
                    if step > config.step_m
                        || (label[j].is_none() && steps_past(cloud, i, j, config))
                    {
                        Some(HullKind::Occluding)
                    } else if step >= -config.step_m {
                        Some(HullKind::Meets(label[j]))
                    } else {
                        None
                    }
                }
            };
            let Some(beyond) = beyond else { continue };
            if j + 1 == i || i + 1 == j {
                across_row = true;
            } else {
                across_column = true;
            }
            kind = match (kind, beyond) {
                (_, HullKind::Occluding) | (Some(HullKind::Occluding), _) => {
                    Some(HullKind::Occluding)
                }
                (Some(HullKind::Meets(Some(k))), HullKind::Meets(_)) => {
                    Some(HullKind::Meets(Some(k)))
                }
                (_, meets) => Some(meets),
            };
        }
        if let Some(kind) = kind {
            hull.push((i, plane, kind, across_row && !across_column));
        }
    }
    hull
}

/// Cells at a depth step this many deep beyond a hull cell may belong to no plane: their
/// normal windows straddle the step, and the Kinect's mixed pixels lie between the two
/// surfaces.
const STEP_BAND_CELLS: usize = 3;

/// Whether the range steps up by more than the configured step within
/// [`STEP_BAND_CELLS`] cells past hull cell `i`, in the direction of its neighbour `j`
/// (an unlabelled cell within a step of it): the plane then ends before a farther
/// surface, and `j` is the band at that step, not a surface it meets.
fn steps_past(cloud: &OrganisedCloud, i: usize, j: usize, config: &EdgeConfig) -> bool {
    let Some(p) = cloud.cells[i].point() else {
        return false;
    };
    let (ci, ri) = ((i % cloud.cols) as isize, (i / cloud.cols) as isize);
    let (dc, dr) = (
        (j % cloud.cols) as isize - ci,
        (j / cloud.cols) as isize - ri,
    );
    (2..=STEP_BAND_CELLS as isize).any(|k| {
        let (c, r) = (ci + k * dc, ri + k * dr);
        if c < 0 || r < 0 || c >= cloud.cols as isize || r >= cloud.rows as isize {
            return false;
        }
        match cloud.at(c as usize, r as usize) {
            Cell::Point(q) => range(q) - range(p) > config.step_m,
            Cell::NoReturn => true,
            Cell::OutsideBox { range_m } => range_m - range(p) > config.step_m,
        }
    })
}

/// Hoppe normals of `cells` from the k nearest inliers of their plane, per plane.
fn local_normals(
    cloud: &OrganisedCloud,
    planes: &[Plane],
    hull: &[HullCell],
    k: usize,
) -> Vec<Option<[f64; 3]>> {
    let point = |i: usize| cloud.cells[i].point().unwrap_or([0.0; 3]);
    let trees: Vec<(Vec<[f64; 3]>, ImmutableKdTree<f64, 3>)> = planes
        .iter()
        .map(|pl| {
            let pts: Vec<[f64; 3]> = pl.inliers.iter().map(|&i| point(i)).collect();
            let tree = ImmutableKdTree::new_from_slice(&pts);
            (pts, tree)
        })
        .collect();
    let k = NonZero::new(k.max(3)).unwrap_or(NonZero::<usize>::MIN);
    hull.iter()
        .map(|&(i, plane, _, _)| {
            let (pts, tree) = &trees[plane];
            let near = k_nearest(tree, &point(i), k);
            fit_plane(near.iter().map(|n| pts[n.item as usize])).map(|(n, _)| n)
        })
        .collect()
}

/// The search radius for the `k` nearest inliers, as a fraction of the query's range: the
/// grid's cells lie about range × stride / f apart (0.4 % of the range for the Kinect's
/// 525 px at stride 2), so a radius of 4 % holds some 330 cells of a surface square on and
/// still more than 48 of one seen at 60°.
const NEAREST_RADIUS_FRACTION: f64 = 0.04;

/// The `k` nearest points of `tree` to `query` (squared distance and index, in no order):
/// every point within [`NEAREST_RADIUS_FRACTION`] of the query's range, where the search
/// prunes every farther branch from the start, cut to the `k` nearest; over the whole tree
/// where fewer than `k` lie that close. The answer is always the exact `k` nearest (up to
/// ties at the `k`-th distance).
fn k_nearest(
    tree: &ImmutableKdTree<f64, 3>,
    query: &[f64; 3],
    k: NonZero<usize>,
) -> Vec<kiddo::NearestNeighbour<f64, u64>> {
    let radius = NEAREST_RADIUS_FRACTION * range(*query);
    let mut near = tree.nearest_n_within::<SquaredEuclidean>(query, radius * radius, k, false);
    if near.len() < k.get() {
        return tree.nearest_n::<SquaredEuclidean>(query, k);
    }
    near.select_nth_unstable_by(k.get() - 1, |a, b| a.distance.total_cmp(&b.distance));
    near.truncate(k.get());
    near
}

/// The edge points of `planes` in `cloud`: the hull, its normals, the band-pass filter,
/// then the crease and occluding tests (see the module).
pub fn edge_points(
    cloud: &OrganisedCloud,
    planes: &[Plane],
    config: &EdgeConfig,
) -> (usize, Vec<EdgePoint>) {
    let mut label = vec![None; cloud.cells.len()];
    for (k, pl) in planes.iter().enumerate() {
        for &i in &pl.inliers {
            label[i] = Some(k);
        }
    }
    let hull = hull_cells(cloud, &label, config);
    let normals = local_normals(cloud, planes, &hull, config.normal_neighbours);
    // The band-pass filter.
    let kept: Vec<(HullCell, [f64; 3])> = hull
        .iter()
        .zip(&normals)
        .filter_map(|(&cell, n)| {
            let n = (*n)?;
            let cos = angle_between(n, planes[cell.1].normal).cos();
            (1.0 - cos <= config.band_pass_sigma_min).then_some((cell, n))
        })
        .collect();
    let crease = config.crease_deg.to_radians();
    let edges = kept
        .iter()
        .filter_map(|&((i, plane, kind, upright), n)| {
            let (edge, other) = match kind {
                HullKind::Occluding => Some((EdgeKind::Occluding, None)),
                HullKind::Meets(Some(other)) => (angle_between(n, planes[other].normal) > crease)
                    .then_some((EdgeKind::Crease, Some(other))),
                HullKind::Meets(None) => None,
            }?;
            Some(EdgePoint {
                p: cloud.cells[i].point().unwrap_or([0.0; 3]),
                normal: n,
                plane,
                other,
                kind: edge,
                upright,
            })
        })
        .collect();
    (hull.len(), edges)
}
