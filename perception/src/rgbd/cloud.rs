//! Seed 003 §2.1: the depth image as an organised point cloud in the levelled sensor frame,
//! and the Narrow Down Filter (Table 1).
//!
//! The levelled sensor frame has its origin at the optical centre, z forward and
//! horizontal, y down along gravity, x to the right: the Kinect's own axes when it stands
//! upright, as the paper assumes when it projects onto the XZ plane (§3.1). A tilted or
//! rolled sensor is levelled with its mount (`base_from_optical`), so a real robot's frame
//! works the same.

use super::planes::cross;
use doorsim_msgs::Pose3;
use doorsim_msgs::image::DepthImage;

/// What a cell of the organised cloud holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    /// No depth return (nothing within range, a specular or grazing surface).
    NoReturn,
    /// A point outside the Narrow Down Filter's box, kept for the hull: the box's side
    /// cutting a surface is no edge, but a surface ending before a farther one outside the
    /// box is.
    OutsideBox {
        /// Its range from the optical centre, metres.
        range_m: f64,
    },
    /// A point inside the box, levelled sensor frame, metres.
    Point([f64; 3]),
}

impl Cell {
    /// The point, when the cell holds one inside the box.
    pub fn point(&self) -> Option<[f64; 3]> {
        match self {
            Cell::Point(p) => Some(*p),
            _ => None,
        }
    }
}

/// The Narrow Down Filter: a horizontal slab of the levelled sensor frame (Table 1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NarrowDownFilter {
    /// Lateral limits, metres (Table 1: −0.6 to 0.6).
    pub x_m: [f64; 2],
    /// Vertical limits, metres, y down (Table 1: −0.6 to 0.2: from 0.6 m above the sensor
    /// to 0.2 m below it).
    pub y_m: [f64; 2],
    /// Returns beyond this depth are treated as no return, metres (the Kinect v1's
    /// working range ends near 4 m).
    pub max_range_m: f64,
}

impl Default for NarrowDownFilter {
    fn default() -> Self {
        Self {
            x_m: [-0.6, 0.6],
            y_m: [-0.6, 0.2],
            max_range_m: 4.0,
        }
    }
}

impl NarrowDownFilter {
    /// Whether levelled point `p` lies in the box.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (self.x_m[0]..=self.x_m[1]).contains(&p[0]) && (self.y_m[0]..=self.y_m[1]).contains(&p[1])
    }
}

/// An organised cloud: one cell per sampled pixel, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct OrganisedCloud {
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// The cells.
    pub cells: Vec<Cell>,
}

/// `levelled_from_optical`: the rotation taking optical-frame vectors to the levelled
/// sensor frame, from the mount `base_from_optical` (base: x forward, y left, z up).
pub fn levelled_from_optical(base_from_optical: &Pose3) -> [[f64; 3]; 3] {
    let r = base_from_optical.rotation;
    let z_in_base = [r[0][2], r[1][2], r[2][2]];
    let h = z_in_base[0].hypot(z_in_base[1]).max(1e-9);
    let forward = [z_in_base[0] / h, z_in_base[1] / h, 0.0];
    let down = [0.0, 0.0, -1.0];
    // x = y × z for a right-handed (right, down, forward) frame.
    let right = cross(down, forward);
    // Rows: the levelled axes in base coordinates, times base_from_optical.
    let row = |axis: [f64; 3]| {
        [0, 1, 2].map(|c| axis[0] * r[0][c] + axis[1] * r[1][c] + axis[2] * r[2][c])
    };
    [row(right), row(down), row(forward)]
}

impl OrganisedCloud {
    /// The cloud of every `stride`-th pixel of `depth` (nominal intrinsics) in the levelled
    /// sensor frame of a sensor mounted at `base_from_optical`, cells outside `ndf` marked.
    pub fn from_depth(
        depth: &DepthImage,
        base_from_optical: &Pose3,
        stride: usize,
        ndf: &NarrowDownFilter,
    ) -> Self {
        let k = &depth.intrinsics;
        let stride = stride.max(1);
        let (w, h) = (k.width as usize, k.height as usize);
        let (cols, rows) = (w.div_ceil(stride), h.div_ceil(stride));
        let rot = levelled_from_optical(base_from_optical);
        let mut cells = Vec::with_capacity(cols * rows);
        for v in (0..h).step_by(stride) {
            for u in (0..w).step_by(stride) {
                let z = f64::from(depth.depth_m.get(v * w + u).copied().unwrap_or(0.0));
                if !(z > 0.0 && z <= ndf.max_range_m) {
                    cells.push(Cell::NoReturn);
                    continue;
                }
                let [rx, ry, _] = k.ray(u as f64, v as f64);
                let o = [rx * z, ry * z, z];
                let p = [0, 1, 2].map(|i| rot[i][0] * o[0] + rot[i][1] * o[1] + rot[i][2] * o[2]);
                cells.push(if ndf.contains(p) {
                    Cell::Point(p)
                } else {
                    Cell::OutsideBox {
                        range_m: (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt(),
                    }
                });
            }
        }
        Self { cols, rows, cells }
    }

    /// The cell at column `c`, row `r`.
    pub fn at(&self, c: usize, r: usize) -> Cell {
        self.cells[r * self.cols + c]
    }

    /// Indices of the cells holding points in the box.
    pub fn point_indices(&self) -> Vec<usize> {
        (0..self.cells.len())
            .filter(|&i| matches!(self.cells[i], Cell::Point(_)))
            .collect()
    }

    /// The 4-neighbours of cell `i` inside the grid.
    pub fn neighbours4(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (c, r) = (i % self.cols, i / self.cols);
        [
            (c > 0).then(|| i - 1),
            (c + 1 < self.cols).then(|| i + 1),
            (r > 0).then(|| i - self.cols),
            (r + 1 < self.rows).then(|| i + self.cols),
        ]
        .into_iter()
        .flatten()
    }
}
