//! Seed 003 (Souto et al., stairs and doors recognition from clouds of 3D edge points): a
//! depth image, its nominal intrinsics and the sensor's mount in, the landmark in view out —
//! an open, semi-open or closed door or a flight of stairs, with its centroid.
//!
//! Stage 1, identification (§2, Fig. 1): the organised cloud in the levelled sensor frame
//! and the Narrow Down Filter ([`cloud`]), the major planes by RANSAC ([`planes`]), their
//! hulls, Hoppe normals, the band-pass filter and the edge points ([`edges`]). Stage 2,
//! recognition (§3, Fig. 5): projection, cluster travelling, jump classification and the
//! final recognition ([`recognise`]), the clusters placed by the smoothed-ℓ0 mode of
//! Algorithm 1 ([`sl0`]). In the loop, [`estimator`] corrects the door database's pose with
//! the recognised door and gates the traversal by its state and by stairs.

pub mod cloud;
pub mod edges;
pub mod estimator;
pub mod normals;
pub mod planes;
pub mod recognise;
pub mod sl0;

#[cfg(test)]
mod tests;

pub use cloud::{Cell, NarrowDownFilter, OrganisedCloud, levelled_from_optical};
pub use edges::{EdgeConfig, EdgeKind, EdgePoint, edge_points};
pub use estimator::{RgbdDoorEstimator, RgbdEstimatorConfig, RgbdGate, face_centre_in_door};
pub use planes::{Plane, RansacConfig, major_planes};
pub use recognise::{
    Cluster, ClusterShape, CutByBox, Jump, Landmark, RecogniseConfig, RecognisedDoor, Recognition,
};
pub use sl0::{Sl0Params, sl0, sparse_mode};

use doorsim_msgs::Pose3;
use doorsim_msgs::image::DepthImage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Every setting of the recogniser.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RgbdConfig {
    /// Every this many pixels along rows and columns become a cloud point.
    pub stride: usize,
    /// The Narrow Down Filter (Table 1).
    pub ndf: NarrowDownFilter,
    /// Plane estimation.
    pub ransac: RansacConfig,
    /// Hull, normals, band-pass filter and edge points.
    pub edges: EdgeConfig,
    /// Recognition.
    pub recognise: RecogniseConfig,
    /// Seed of RANSAC's samples (each frame draws the same way: a frame's answer is a
    /// function of the frame).
    pub seed: u64,
}

impl Default for RgbdConfig {
    fn default() -> Self {
        Self {
            stride: 2,
            ndf: NarrowDownFilter::default(),
            ransac: RansacConfig::default(),
            edges: EdgeConfig::default(),
            recognise: RecogniseConfig::default(),
            seed: 3,
        }
    }
}

/// What the stages made of one frame, for recordings and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbdResult {
    /// The cloud after the Narrow Down Filter.
    pub cloud: OrganisedCloud,
    /// The major planes.
    pub planes: Vec<Plane>,
    /// Hull points before the band-pass filter.
    pub hull_points: usize,
    /// The edge points.
    pub edges: Vec<EdgePoint>,
    /// The recognition.
    pub recognition: Recognition,
}

/// Seed 003's two stages on `depth` from a sensor mounted at `base_from_optical`.
pub fn recognise_depth(
    depth: &DepthImage,
    base_from_optical: &Pose3,
    config: &RgbdConfig,
) -> RgbdResult {
    let cloud = OrganisedCloud::from_depth(depth, base_from_optical, config.stride, &config.ndf);
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let planes = major_planes(&cloud, &config.ransac, &mut rng);
    let (hull_points, edges) = edge_points(&cloud, &planes, &config.edges);
    let point = |i: usize| cloud.cells[i].point().unwrap_or([0.0; 3]);
    let recognition =
        recognise::recognise(&edges, &planes, &point, config.ndf.x_m, &config.recognise);
    RgbdResult {
        cloud,
        planes,
        hull_points,
        edges,
        recognition,
    }
}
