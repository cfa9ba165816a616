//! Each grid cell's surface normal from a least-squares plane over a small window of the
//! organised cloud (the per-point normals RANSAC's inlier test compares, [`super::planes`]).
//!
//! A window's fit takes only the points whose range is within a step of the centre's, so
//! no fit spans an occluding edge. Most windows lie inside one surface, where every point
//! passes that test: their moments come from summed-area tables in constant time (ten
//! tables: the count, the three coordinates and their six products). Only windows that
//! straddle a depth step, told by the window's least and greatest range, are summed point
//! by point.

use super::cloud::OrganisedCloud;
use super::planes::{MAX_SURFACE_VARIATION, dot, smallest_eigenvector};

/// Moments of a set of points: count, the sums of x, y, z, and of xx, xy, xz, yy, yz, zz.
type Moments = [f64; 10];

/// The moments of one point `d`.
fn moments_of(d: [f64; 3]) -> Moments {
    [
        1.0,
        d[0],
        d[1],
        d[2],
        d[0] * d[0],
        d[0] * d[1],
        d[0] * d[2],
        d[1] * d[1],
        d[1] * d[2],
        d[2] * d[2],
    ]
}

/// Summed-area tables of the moments of a grid's points about a reference point (the mean
/// of them all, so the sums stay small and the covariance loses few digits).
struct MomentTable {
    /// Columns of the grid; the table has one more row and column.
    cols: usize,
    /// `sums[(r + 1) * (cols + 1) + c + 1]` holds the moments of rows `..=r`, columns `..=c`.
    sums: Vec<Moments>,
}

impl MomentTable {
    /// The table of `points` (row-major, `cols` wide; NaN where there is none) about
    /// `origin`.
    fn new(points: &[[f64; 3]], cols: usize, origin: [f64; 3]) -> Self {
        let rows = points.len() / cols.max(1);
        let stride = cols + 1;
        let mut sums = vec![[0.0; 10]; (rows + 1) * stride];
        for r in 0..rows {
            let mut row = [0.0; 10];
            for c in 0..cols {
                let q = points[r * cols + c];
                if !q[0].is_nan() {
                    let m = moments_of([q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]]);
                    for (s, v) in row.iter_mut().zip(m) {
                        *s += v;
                    }
                }
                let above = sums[r * stride + c + 1];
                let cell = &mut sums[(r + 1) * stride + c + 1];
                for k in 0..10 {
                    cell[k] = above[k] + row[k];
                }
            }
        }
        Self { cols, sums }
    }

    /// The moments of the rectangle of columns `c0..=c1` and rows `r0..=r1`.
    fn window(&self, [c0, c1]: [usize; 2], [r0, r1]: [usize; 2]) -> Moments {
        let stride = self.cols + 1;
        let at = |r: usize, c: usize| &self.sums[r * stride + c];
        let (a, b, c, d) = (
            at(r1 + 1, c1 + 1),
            at(r0, c1 + 1),
            at(r1 + 1, c0),
            at(r0, c0),
        );
        std::array::from_fn(|k| a[k] - b[k] - c[k] + d[k])
    }
}

/// Each cell's least and greatest range over the window `[columns, rows]` cells to either
/// side (NaN ranges, cells without a point, left out), by a row pass then a column pass.
fn window_range_extremes(ranges: &[f64], cols: usize, window: [usize; 2]) -> Vec<[f64; 2]> {
    let rows = ranges.len() / cols.max(1);
    let mut along_rows = vec![[f64::INFINITY, f64::NEG_INFINITY]; ranges.len()];
    for r in 0..rows {
        let row = &ranges[r * cols..(r + 1) * cols];
        for (c, out) in along_rows[r * cols..(r + 1) * cols].iter_mut().enumerate() {
            for &v in &row[c.saturating_sub(window[0])..=(c + window[0]).min(cols - 1)] {
                // `min` and `max` return the other operand for NaN.
                *out = [out[0].min(v), out[1].max(v)];
            }
        }
    }
    let mut extremes = vec![[f64::INFINITY, f64::NEG_INFINITY]; ranges.len()];
    for r in 0..rows {
        for rr in r.saturating_sub(window[1])..=(r + window[1]).min(rows - 1) {
            let source = &along_rows[rr * cols..(rr + 1) * cols];
            for (out, v) in extremes[r * cols..(r + 1) * cols].iter_mut().zip(source) {
                *out = [out[0].min(v[0]), out[1].max(v[1])];
            }
        }
    }
    extremes
}

/// The covariance of the points whose moments are `m` (at least one point).
fn covariance(m: &Moments) -> [[f64; 3]; 3] {
    let n = m[0];
    let mean = [m[1] / n, m[2] / n, m[3] / n];
    let second = [[m[4], m[5], m[6]], [m[5], m[7], m[8]], [m[6], m[8], m[9]]];
    std::array::from_fn(|a| std::array::from_fn(|b| second[a][b] / n - mean[a] * mean[b]))
}

/// The mean of the points that are not NaN (the origin when there are none).
fn mean_point(points: &[[f64; 3]]) -> [f64; 3] {
    let (mut sum, mut n) = ([0.0; 3], 0.0);
    for q in points.iter().filter(|q| !q[0].is_nan()) {
        sum = [sum[0] + q[0], sum[1] + q[1], sum[2] + q[2]];
        n += 1.0;
    }
    if n > 0.0 {
        sum.map(|s| s / n)
    } else {
        [0.0; 3]
    }
}

/// Each cell's surface normal (unit, facing the sensor): the least-squares plane of the
/// points within `window` = [columns, rows] cells of it whose range differs from its own by
/// at most `step_m` (so no fit spans an occluding edge); `None` for cells without a point,
/// with fewer than six such neighbours, or whose window spans a crease (its points vary
/// more than [`MAX_SURFACE_VARIATION`] off their plane).
pub fn grid_normals(
    cloud: &OrganisedCloud,
    window: [usize; 2],
    step_m: f64,
) -> Vec<Option<[f64; 3]>> {
    let mut normals = vec![None; cloud.cells.len()];
    // The rectangle that holds every point: cells outside it have none, so windows clipped
    // to it hold the same points.
    let Some(crop) = Crop::of(cloud) else {
        return normals;
    };
    let grid = Grid::new(cloud, &crop, window);
    for (k, i) in crop.cells().enumerate() {
        normals[i] = grid.normal_at(k, step_m);
    }
    normals
}

/// The cropped grid's points and what the windows are summed from.
struct Grid {
    /// Row-major, NaN where there is no point.
    points: Vec<[f64; 3]>,
    /// Their ranges from the sensor, metres (NaN where there is no point).
    ranges: Vec<f64>,
    cols: usize,
    rows: usize,
    /// The point the moments are taken about.
    origin: [f64; 3],
    table: MomentTable,
    /// The window, cells to either side: [columns, rows].
    window: [usize; 2],
    /// Each window's least and greatest range.
    extremes: Vec<[f64; 2]>,
}

impl Grid {
    fn new(cloud: &OrganisedCloud, crop: &Crop, window: [usize; 2]) -> Self {
        let cols = crop.cols();
        let points: Vec<[f64; 3]> = crop
            .cells()
            .map(|i| cloud.cells[i].point().unwrap_or([f64::NAN; 3]))
            .collect();
        let ranges: Vec<f64> = points.iter().map(|p| dot(*p, *p).sqrt()).collect();
        let origin = mean_point(&points);
        Self {
            table: MomentTable::new(&points, cols, origin),
            extremes: window_range_extremes(&ranges, cols, window),
            window,
            rows: points.len() / cols,
            points,
            ranges,
            cols,
            origin,
        }
    }

    /// The normal of cell `i` (see [`grid_normals`]): its window's moments from the table
    /// when every point in it is near its range, else point by point.
    fn normal_at(&self, i: usize, step_m: f64) -> Option<[f64; 3]> {
        let (p, window) = (self.points[i], self.window);
        if p[0].is_nan() {
            return None;
        }
        let (c, r) = (i % self.cols, i / self.cols);
        let columns = [
            c.saturating_sub(window[0]),
            (c + window[0]).min(self.cols - 1),
        ];
        let rows = [
            r.saturating_sub(window[1]),
            (r + window[1]).min(self.rows - 1),
        ];
        let [lo, hi] = self.extremes[i];
        let range = self.ranges[i];
        let m = if lo >= range - step_m && hi <= range + step_m {
            self.table.window(columns, rows)
        } else {
            self.near_moments(columns, rows, range, step_m)
        };
        if m[0] < 6.0 {
            return None;
        }
        let (normal, curvature) = smallest_eigenvector(covariance(&m))?;
        // Facing the sensor (at the origin): n · p < 0.
        let normal = if dot(normal, p) > 0.0 {
            normal.map(|x| -x)
        } else {
            normal
        };
        (curvature <= MAX_SURFACE_VARIATION).then_some(normal)
    }

    /// The moments, about the origin, of the points within the window of `columns` and
    /// `rows` (inclusive) whose range is within `step_m` of `centre_range`.
    fn near_moments(
        &self,
        columns: [usize; 2],
        rows: [usize; 2],
        centre_range: f64,
        step_m: f64,
    ) -> Moments {
        let o = self.origin;
        let mut sums = [0.0; 10];
        for rr in rows[0]..=rows[1] {
            for j in rr * self.cols + columns[0]..=rr * self.cols + columns[1] {
                // NaN (no point) fails the comparison and is skipped.
                if (self.ranges[j] - centre_range).abs() <= step_m {
                    let q = self.points[j];
                    let m = moments_of([q[0] - o[0], q[1] - o[1], q[2] - o[2]]);
                    for (s, v) in sums.iter_mut().zip(m) {
                        *s += v;
                    }
                }
            }
        }
        sums
    }
}

/// The rectangle of grid cells (inclusive bounds) that holds every point of a cloud.
struct Crop {
    grid_cols: usize,
    columns: [usize; 2],
    rows: [usize; 2],
}

impl Crop {
    /// The bounds of `cloud`'s points; `None` when it has none.
    fn of(cloud: &OrganisedCloud) -> Option<Self> {
        let mut bounds: Option<([usize; 2], [usize; 2])> = None;
        for (i, _) in cloud
            .cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.point().is_some())
        {
            let (c, r) = (i % cloud.cols, i / cloud.cols);
            let ([c0, c1], [r0, r1]) = bounds.unwrap_or(([c, c], [r, r]));
            bounds = Some(([c0.min(c), c1.max(c)], [r0.min(r), r1.max(r)]));
        }
        bounds.map(|(columns, rows)| Self {
            grid_cols: cloud.cols,
            columns,
            rows,
        })
    }

    fn cols(&self) -> usize {
        self.columns[1] - self.columns[0] + 1
    }

    /// The grid indices of its cells, row-major.
    fn cells(&self) -> impl Iterator<Item = usize> + '_ {
        (self.rows[0]..=self.rows[1]).flat_map(move |r| {
            (self.columns[0]..=self.columns[1]).map(move |c| r * self.grid_cols + c)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rgbd::cloud::Cell;

    /// A grid whose left half is a plane tilted in depth, its right half a wall 0.5 m
    /// behind: every window straddling the step is summed point by point.
    fn stepped_cloud() -> OrganisedCloud {
        let (cols, rows) = (24, 16);
        let cells = (0..cols * rows)
            .map(|i| {
                let (c, r) = ((i % cols) as f64, (i / cols) as f64);
                let (x, y) = (0.01 * (c - 12.0), 0.01 * (r - 8.0));
                if i % 37 == 5 {
                    Cell::NoReturn
                } else if c < 12.0 {
                    Cell::Point([x, y, 1.5 + 0.3 * x + 0.1 * y])
                } else {
                    Cell::Point([x, y, 2.0 + 0.0002 * ((i * 7919) % 13) as f64])
                }
            })
            .collect();
        OrganisedCloud { cols, rows, cells }
    }

    /// The covariance of the near points of cell `i`'s window, directly.
    fn direct(cloud: &OrganisedCloud, i: usize, window: [usize; 2], step_m: f64) -> Moments {
        let p = cloud.cells[i].point().unwrap_or([0.0; 3]);
        let (c, r) = (i % cloud.cols, i / cloud.cols);
        let mut sums = [0.0; 10];
        for (j, cell) in cloud.cells.iter().enumerate() {
            let (cj, rj) = (j % cloud.cols, j / cloud.cols);
            let inside = cj.abs_diff(c) <= window[0] && rj.abs_diff(r) <= window[1];
            if let (true, Some(q)) = (inside, cell.point())
                && (dot(q, q).sqrt() - dot(p, p).sqrt()).abs() <= step_m
            {
                for (s, v) in sums.iter_mut().zip(moments_of(q)) {
                    *s += v;
                }
            }
        }
        sums
    }

    #[test]
    fn table_windows_and_stepped_windows_give_the_direct_covariance() {
        let cloud = stepped_cloud();
        let (window, step_m) = ([2, 4], 0.04);
        let normals = grid_normals(&cloud, window, step_m);
        let mut checked = 0;
        for (i, normal) in normals.iter().enumerate() {
            let m = direct(&cloud, i, window, step_m);
            if cloud.cells[i].point().is_none() || m[0] < 6.0 {
                assert!(normal.is_none(), "cell {i}");
                continue;
            }
            let expected = smallest_eigenvector(covariance(&m))
                .filter(|(_, curvature)| *curvature <= MAX_SURFACE_VARIATION);
            match (normal, expected) {
                (Some(n), Some((e, _))) => {
                    assert!(
                        dot(*n, e).abs() > 1.0 - 1e-9,
                        "cell {i}: {n:?} against {e:?}"
                    );
                    checked += 1;
                }
                (None, None) => {}
                other => panic!("cell {i}: {other:?}"),
            }
        }
        assert!(checked > 300, "{checked}");
    }

    #[test]
    fn the_range_extremes_leave_out_cells_without_a_point() {
        let ranges = [1.0, f64::NAN, 3.0, 2.0, f64::NAN, 0.5];
        let e = window_range_extremes(&ranges, 3, [1, 0]);
        assert_eq!(e[0], [1.0, 1.0]);
        assert_eq!(e[1], [1.0, 3.0]);
        assert_eq!(e[4], [0.5, 2.0]);
    }
}
