//! A ROS occupancy grid (the nav2 map server's `map.yaml` and its PGM or PNG image) as
//! the walls of a scenario.
//!
//! The map's cells are read as nav2's map server reads them (`mode: trinary` or `scale`:
//! occupancy `p = (255 − v) / 255`, or `v / 255` with `negate: 1`; occupied when
//! `p > occupied_thresh`), the cells of each user-given door opening are cleared, and the
//! occupied cells become axis-aligned rectangles — runs along each image row, merged with
//! identical runs in the rows below — each written as one `[[walls]]` segment along its
//! longer side with its shorter side as thickness. Cell (column i, row j) of a W × H image
//! covers x ∈ [i, i + 1)·resolution and y ∈ [H − 1 − j, H − j)·resolution of the grid frame
//! (row 0 is the top, as in nav2), whose origin is the lower-left pixel's lower-left corner
//! and which the map server's `origin: [x, y, yaw]` places in the map (`map_from_grid`:
//! yaw turns the grid counter-clockwise about that corner). The rest of the scenario —
//! doors, robot, task — comes from the user's TOML, copied as written, in the map frame.

use doorsim_msgs::{Point2, Pose2};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use yaml_rust2::{Yaml, YamlLoader};

/// Why a map could not be imported: the place (file, file:key) and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{place}: {message}")]
pub struct ImportError {
    /// The file, or `file: key`.
    pub place: String,
    /// What is wrong.
    pub message: String,
}

fn error(place: impl Into<String>, message: impl Into<String>) -> ImportError {
    ImportError {
        place: place.into(),
        message: message.into(),
    }
}

/// How the map server turns a pixel into occupancy (`mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapMode {
    /// `trinary` (the default) and `scale`: thresholds on `p`.
    Thresholds,
    /// `raw`: the pixel value is the occupancy in percent.
    Raw,
}

/// `map.yaml`, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct MapYaml {
    /// The image, resolved against the YAML file's folder.
    pub image: PathBuf,
    /// Metres per cell.
    pub resolution_m: f64,
    /// The grid in the map: the lower-left pixel's lower-left corner (metres) and the
    /// grid's counter-clockwise turn (radians), the map server's `origin: [x, y, yaw]`.
    pub map_from_grid: Pose2,
    /// Whether white is occupied.
    pub negate: bool,
    /// Occupancy above which a cell is occupied, in [0, 1].
    pub occupied_thresh: f64,
    /// The pixel mode.
    pub mode: MapMode,
}

impl MapYaml {
    /// Parses `text` (the file `path`); the image is resolved against `path`'s folder.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ImportError> {
        let file = path.display().to_string();
        let docs = YamlLoader::load_from_str(text).map_err(|e| error(&file, e.to_string()))?;
        let doc = docs
            .first()
            .ok_or_else(|| error(&file, "empty YAML: expected the map server's keys"))?;
        let place = |key: &str| format!("{file}: {key}");
        let number = |key: &str| -> Result<Option<f64>, ImportError> {
            match &doc[key] {
                Yaml::BadValue => Ok(None),
                Yaml::Real(_) | Yaml::Integer(_) => {
                    Ok(doc[key].as_f64().or(doc[key].as_i64().map(|i| i as f64)))
                }
                other => Err(error(
                    place(key),
                    format!("expected a number, got {other:?}"),
                )),
            }
        };
        let image = doc["image"]
            .as_str()
            .ok_or_else(|| error(place("image"), "missing: the map image's file name"))?;
        let resolution_m = number("resolution")?
            .filter(|r| r.is_finite() && *r > 0.0)
            .ok_or_else(|| error(place("resolution"), "must be a number of metres > 0"))?;
        let map_from_grid = match doc["origin"].as_vec().map(|v| v.as_slice()) {
            Some([x, y, yaw]) => {
                let f = |v: &Yaml| v.as_f64().or(v.as_i64().map(|i| i as f64));
                match (f(x), f(y), f(yaw)) {
                    (Some(x), Some(y), Some(yaw))
                        if x.is_finite() && y.is_finite() && yaw.is_finite() =>
                    {
                        Pose2::new(x, y, yaw)
                    }
                    _ => {
                        return Err(error(
                            place("origin"),
                            "must be [x, y, yaw] finite numbers (metres, metres, radians)",
                        ));
                    }
                }
            }
            _ => return Err(error(place("origin"), "must be [x, y, yaw]")),
        };
        let negate = match &doc["negate"] {
            Yaml::BadValue => false,
            v => match v.as_i64().or(v.as_bool().map(i64::from)) {
                Some(0) => false,
                Some(1) => true,
                _ => return Err(error(place("negate"), "must be 0 or 1")),
            },
        };
        let occupied_thresh = number("occupied_thresh")?.unwrap_or(0.65);
        if !(0.0..=1.0).contains(&occupied_thresh) {
            return Err(error(place("occupied_thresh"), "must be in [0, 1]"));
        }
        let mode = match doc["mode"].as_str() {
            None | Some("trinary") | Some("scale") => MapMode::Thresholds,
            Some("raw") => MapMode::Raw,
            Some(other) => {
                return Err(error(
                    place("mode"),
                    format!("`{other}`: expected trinary, scale or raw"),
                ));
            }
        };
        let folder = path.parent().unwrap_or(Path::new("."));
        Ok(Self {
            image: folder.join(image),
            resolution_m,
            map_from_grid,
            negate,
            occupied_thresh,
            mode,
        })
    }

    /// Whether a pixel of grey level `value` (0–255) is occupied.
    pub fn occupied(&self, value: u8) -> bool {
        let v = f64::from(value);
        match self.mode {
            MapMode::Raw => v >= 100.0 * self.occupied_thresh && value <= 100,
            MapMode::Thresholds => {
                let p = if self.negate {
                    v / 255.0
                } else {
                    (255.0 - v) / 255.0
                };
                p > self.occupied_thresh
            }
        }
    }
}

/// An occupancy grid: `occupied[row * width + column]`, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Whether each cell is occupied.
    pub occupied: Vec<bool>,
    /// Metres per cell.
    pub resolution_m: f64,
    /// The grid frame (origin at the lower-left corner of the bottom-left cell, x along
    /// the rows) in the map frame.
    pub map_from_grid: Pose2,
}

impl Grid {
    /// The grid `yaml` describes, from its image (PGM or PNG, converted to grey).
    pub fn load(yaml: &MapYaml) -> Result<Self, ImportError> {
        let place = yaml.image.display().to_string();
        let image = image::open(&yaml.image)
            .map_err(|e| error(&place, e.to_string()))?
            .into_luma8();
        let (width, height) = (image.width() as usize, image.height() as usize);
        Ok(Self {
            width,
            height,
            occupied: image.pixels().map(|p| yaml.occupied(p.0[0])).collect(),
            resolution_m: yaml.resolution_m,
            map_from_grid: yaml.map_from_grid,
        })
    }

    /// The centre of cell (`column`, `row`), map frame, metres.
    pub fn cell_centre(&self, column: usize, row: usize) -> Point2 {
        self.map_from_grid
            .transform_point(self.cell_centre_in_grid(column, row))
    }

    /// The centre of cell (`column`, `row`), grid frame, metres.
    fn cell_centre_in_grid(&self, column: usize, row: usize) -> Point2 {
        let r = self.resolution_m;
        Point2::new(
            (column as f64 + 0.5) * r,
            ((self.height - 1 - row) as f64 + 0.5) * r,
        )
    }

    /// Frees the cells whose centres lie in the opening from `hinge_in_map` to
    /// `lock_in_map` (metres), up to `half_depth_m` either side of the line: the door's
    /// frame goes there.
    pub fn clear_opening(&mut self, hinge_in_map: Point2, lock_in_map: Point2, half_depth_m: f64) {
        let grid_from_map = self.map_from_grid.inverse();
        let hinge = grid_from_map.transform_point(hinge_in_map);
        let lock = grid_from_map.transform_point(lock_in_map);
        let Some(along) = (lock - hinge).normalized() else {
            return;
        };
        let width_m = hinge.distance(lock);
        // Only the cells under the band's bounding box can be in it.
        let normal = Point2::new(-along.y, along.x).scale(half_depth_m);
        let corners = [hinge + normal, hinge - normal, lock + normal, lock - normal];
        let [columns, rows] = self.cells_under(&corners);
        for row in rows {
            for column in columns.clone() {
                let d = self.cell_centre_in_grid(column, row) - hinge;
                let s = d.dot(along);
                if (0.0..=width_m).contains(&s) && d.cross(along).abs() <= half_depth_m {
                    self.occupied[row * self.width + column] = false;
                }
            }
        }
    }

    /// The column and row ranges of the cells whose centres may lie in the bounding box
    /// of `points` (grid frame, metres), clamped to the grid.
    fn cells_under(&self, points: &[Point2]) -> [std::ops::Range<usize>; 2] {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            lo = [lo[0].min(p.x), lo[1].min(p.y)];
            hi = [hi[0].max(p.x), hi[1].max(p.y)];
        }
        let r = self.resolution_m;
        let cell = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n);
        let (x0, x1) = (lo[0] / r, hi[0] / r);
        // Rows count down from the top edge.
        let top = self.height as f64;
        let (y0, y1) = (lo[1] / r, hi[1] / r);
        [
            cell(x0, self.width)..cell(x1 + 1.0, self.width),
            cell(top - y1, self.height)..cell(top - y0 + 1.0, self.height),
        ]
    }

    /// The occupied cells as rectangles of cells: `(column, row, columns, rows)`, rows
    /// counted down from the top; each cell in exactly one.
    pub fn rectangles(&self) -> Vec<[usize; 4]> {
        let mut done: Vec<[usize; 4]> = Vec::new();
        // Open rectangles by their column span, growing down row by row.
        let mut open: Vec<[usize; 4]> = Vec::new();
        for row in 0..self.height {
            let runs = self.runs(row);
            let (grown, closed): (Vec<[usize; 4]>, Vec<[usize; 4]>) =
                open.into_iter().partition(|r| runs.contains(&(r[0], r[2])));
            done.extend(closed);
            open = runs
                .iter()
                .map(|&(c, n)| {
                    grown
                        .iter()
                        .find(|r| (r[0], r[2]) == (c, n))
                        .map_or([c, row, n, 1], |r| [r[0], r[1], r[2], r[3] + 1])
                })
                .collect();
        }
        done.extend(open);
        done.sort_unstable_by_key(|r| (r[1], r[0]));
        done
    }

    /// The runs of occupied cells in `row`: (first column, length).
    fn runs(&self, row: usize) -> Vec<(usize, usize)> {
        let cells = &self.occupied[row * self.width..(row + 1) * self.width];
        let mut runs = Vec::new();
        let mut start = None;
        for (c, &occupied) in cells.iter().chain([&false]).enumerate() {
            match (occupied, start) {
                (true, None) => start = Some(c),
                (false, Some(s)) => {
                    runs.push((s, c - s));
                    start = None;
                }
                _ => {}
            }
        }
        runs
    }

    /// A rectangle of cells as a wall: its two end points along the longer side and its
    /// thickness (map frame, metres).
    pub fn wall(&self, [column, row, columns, rows]: [usize; 4]) -> ([Point2; 2], f64) {
        let r = self.resolution_m;
        let x0 = column as f64 * r;
        let x1 = x0 + columns as f64 * r;
        let y1 = (self.height - row) as f64 * r;
        let y0 = y1 - rows as f64 * r;
        let (ends_in_grid, thickness) = if columns >= rows {
            let y = 0.5 * (y0 + y1);
            ([Point2::new(x0, y), Point2::new(x1, y)], y1 - y0)
        } else {
            let x = 0.5 * (x0 + x1);
            ([Point2::new(x, y0), Point2::new(x, y1)], x1 - x0)
        };
        (
            ends_in_grid.map(|p| self.map_from_grid.transform_point(p)),
            thickness,
        )
    }
}

/// Widths a gap in a straight wall must have to count as a doorway, metres.
pub const DOORWAY_WIDTH_M: [f64; 2] = [0.6, 1.3];

/// A doorway found in the map: a gap of door width between two collinear pieces of one
/// straight wall, its ends on the wall's centre line (map frame, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Doorway {
    /// One end of the gap (the door's hinge side).
    pub hinge: Point2,
    /// The other end (the lock side).
    pub lock: Point2,
}

impl Grid {
    /// The gaps of `width_m` (metres, [min, max]) between two wall rectangles of one band
    /// — the same rows for walls along x, the same columns for walls along y — whose
    /// cells between are all free, in the order of `rectangles`.
    pub fn doorways(&self, width_m: [f64; 2]) -> Vec<Doorway> {
        let rects = self.rectangles();
        let mut out = Vec::new();
        for along_x in [true, false] {
            // (band start, band size, start along, length along) in cells.
            let mut pieces: Vec<[usize; 4]> = rects
                .iter()
                // A square piece may end a wall either way.
                .filter(|[_, _, n, m]| n == m || (n > m) == along_x)
                .map(|&[c, r, n, m]| if along_x { [r, m, c, n] } else { [c, n, r, m] })
                .collect();
            pieces.sort_unstable();
            for pair in pieces.windows(2) {
                let ([band, size, a0, an], [band2, size2, b0, _]) = (pair[0], pair[1]);
                if (band, size) != (band2, size2) || b0 <= a0 + an {
                    continue;
                }
                let gap_m = (b0 - a0 - an) as f64 * self.resolution_m;
                let free =
                    (band..band + size).all(|k| (a0 + an..b0).all(|j| !self.cell(along_x, k, j)));
                if free && gap_m >= width_m[0] && gap_m <= width_m[1] {
                    out.push(self.doorway(along_x, band, size, [a0 + an, b0]));
                }
            }
        }
        out
    }

    /// Whether the cell at band index `k` and position `j` along the wall is occupied.
    fn cell(&self, along_x: bool, k: usize, j: usize) -> bool {
        let (row, column) = if along_x { (k, j) } else { (j, k) };
        self.occupied[row * self.width + column]
    }

    /// The doorway between cells `[from, to)` along a wall of `size` cells from `band`, in
    /// the map frame.
    fn doorway(&self, along_x: bool, band: usize, size: usize, [from, to]: [usize; 2]) -> Doorway {
        let r = self.resolution_m;
        let [hinge, lock] = if along_x {
            let y = (self.height as f64 - band as f64 - 0.5 * size as f64) * r;
            let x = |c: usize| c as f64 * r;
            [Point2::new(x(from), y), Point2::new(x(to), y)]
        } else {
            let x = (band as f64 + 0.5 * size as f64) * r;
            // Rows count down from the top: the gap's upper end is row `from`.
            let y = |row: usize| (self.height - row) as f64 * r;
            [Point2::new(x, y(to)), Point2::new(x, y(from))]
        };
        Doorway {
            hinge: self.map_from_grid.transform_point(hinge),
            lock: self.map_from_grid.transform_point(lock),
        }
    }
}

/// The `[[doors]]` of `doorways`: ids `G1`, `G2`, … in order, `preset`, fully open.
pub fn doorway_doors(doorways: &[Doorway], preset: &str) -> String {
    let mut out = String::new();
    for (i, d) in doorways.iter().enumerate() {
        let [hx, hy, lx, ly] = [d.hinge.x, d.hinge.y, d.lock.x, d.lock.y].map(micrometres);
        let _ = write!(
            out,
            "\n[[doors]]  # a gap of {} m found in the map\nid = \"G{}\"\npreset = \"{preset}\"\n\
             hinge = [{hx}, {hy}]\nlock = [{lx}, {ly}]\ndirection = \"left\"\nstate = \"fully_open\"\n",
            micrometres(d.hinge.distance(d.lock)),
            i + 1
        );
    }
    out
}

/// The doors of the user's TOML (`[[doors]]`: `hinge`, `lock`), map frame, metres.
fn door_openings(origin: &str, text: &str) -> Result<Vec<[Point2; 2]>, ImportError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| error(origin, e.to_string()))?;
    let Some(doors) = table.get("doors") else {
        return Ok(Vec::new());
    };
    let doors = doors
        .as_array()
        .ok_or_else(|| error(format!("{origin}: doors"), "must be [[doors]] tables"))?;
    doors
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let point = |key: &str| -> Result<Point2, ImportError> {
                let v = d.get(key).and_then(|v| v.as_array());
                let xy: Option<Vec<f64>> = v.map(|a| {
                    a.iter()
                        .filter_map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                        .collect()
                });
                match xy.as_deref() {
                    Some([x, y]) => Ok(Point2::new(*x, *y)),
                    _ => Err(error(
                        format!("{origin}: doors[{i}].{key}"),
                        "must be [x, y] in metres",
                    )),
                }
            };
            Ok([point("hinge")?, point("lock")?])
        })
        .collect()
}

/// Half the depth (metres) of the band cleared around a door's line: walls up to 0.5 m
/// thick.
pub const OPENING_HALF_DEPTH_M: f64 = 0.25;

/// The scenario text for `grid` with the user's `rest` (doors, robot, task; the file
/// `rest_origin`): `rest` as written, then, with `detect_doors` (a door preset name), a
/// fully open door in every doorway the map shows ([`Grid::doorways`]), then one
/// `[[walls]]` per occupied rectangle, the user's door openings cleared first. `map` names
/// the map in the header comment.
pub fn scenario_text(
    mut grid: Grid,
    map: &str,
    rest_origin: &str,
    rest: &str,
    detect_doors: Option<&str>,
) -> Result<String, ImportError> {
    for [hinge, lock] in door_openings(rest_origin, rest)? {
        grid.clear_opening(hinge, lock, OPENING_HALF_DEPTH_M);
    }
    let found = detect_doors.map(|preset| doorway_doors(&grid.doorways(DOORWAY_WIDTH_M), preset));
    let rectangles = grid.rectangles();
    let mut out = format!(
        "# Imported by `doorsim import map` from {map} ({} × {} cells of {} m): the walls\n\
         # below are its occupied cells; everything above them is {rest_origin}.\n\n",
        grid.width, grid.height, grid.resolution_m
    );
    out.push_str(rest.trim_end());
    out.push('\n');
    out.push_str(&found.unwrap_or_default());
    for r in rectangles {
        let ([a, b], thickness) = grid.wall(r);
        let [ax, ay, bx, by, t] = [a.x, a.y, b.x, b.y, thickness].map(micrometres);
        let _ = write!(
            out,
            "\n[[walls]]\npoints = [[{ax}, {ay}], [{bx}, {by}]]\nthickness_m = {t}\n"
        );
    }
    Ok(out)
}

/// `metres` rounded to the micrometre, for files people read (cell edges are sums of
/// cell sizes: −0.09999999999999987 is −0.1).
fn micrometres(metres: f64) -> f64 {
    (metres * 1e6).round() / 1e6
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> Grid {
        let width = rows[0].len();
        Grid {
            width,
            height: rows.len(),
            occupied: rows
                .iter()
                .flat_map(|r| r.chars().map(|c| c == '#'))
                .collect(),
            resolution_m: 0.1,
            map_from_grid: Pose2::new(-1.0, -2.0, 0.0),
        }
    }

    #[test]
    fn the_map_server_thresholds_decide_occupancy() {
        let yaml = MapYaml::parse(
            Path::new("maps/office.yaml"),
            "image: office.pgm\nresolution: 0.05\norigin: [-10.0, -5.0, 0.0]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\n",
        )
        .unwrap();
        assert_eq!(yaml.image, Path::new("maps/office.pgm"));
        assert_eq!(yaml.map_from_grid, Pose2::new(-10.0, -5.0, 0.0));
        // p = (255 − v) / 255: black (0) occupied, white free, 89 → p = 0.651 occupied,
        // 90 → p = 0.647 not.
        assert!(yaml.occupied(0) && yaml.occupied(89));
        assert!(!yaml.occupied(90) && !yaml.occupied(254) && !yaml.occupied(205));
        let negated = MapYaml {
            negate: true,
            ..yaml.clone()
        };
        assert!(negated.occupied(255) && !negated.occupied(0));
    }

    #[test]
    fn bad_map_yaml_names_the_key() {
        let bad = |text: &str| MapYaml::parse(Path::new("m.yaml"), text).unwrap_err().place;
        assert_eq!(
            bad("resolution: 0.05\norigin: [0, 0, 0]\n"),
            "m.yaml: image"
        );
        assert_eq!(
            bad("image: a.pgm\nresolution: -1\norigin: [0, 0, 0]\n"),
            "m.yaml: resolution"
        );
        assert_eq!(
            bad("image: a.pgm\nresolution: 0.05\norigin: [0, 0]\n"),
            "m.yaml: origin"
        );
        assert_eq!(
            bad("image: a.pgm\nresolution: 0.05\norigin: [0, 0, .nan]\n"),
            "m.yaml: origin"
        );
        let mode = "image: a.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n";
        assert_eq!(bad(mode), "m.yaml: mode");
    }

    #[test]
    fn occupied_cells_become_rectangles_covering_each_cell_once() {
        let g = grid(&["######", "#....#", "#....#", "######"]);
        let rects = g.rectangles();
        let mut covered = vec![0; g.occupied.len()];
        for [c, r, n, m] in &rects {
            for row in *r..r + m {
                for col in *c..c + n {
                    covered[row * g.width + col] += 1;
                }
            }
        }
        let expected: Vec<i32> = g.occupied.iter().map(|&o| i32::from(o)).collect();
        assert_eq!(covered, expected);
        // Top row, the two sides (two rows each), the bottom row.
        assert_eq!(
            rects,
            [[0, 0, 6, 1], [0, 1, 1, 2], [5, 1, 1, 2], [0, 3, 6, 1]]
        );
    }

    #[test]
    fn a_rectangle_is_a_wall_along_its_longer_side_in_map_metres() {
        let g = grid(&["######", "#....#", "#....#", "######"]);
        // Top row: x from −1.0 to −0.4, y from −1.7 to −1.6.
        let ([a, b], t) = g.wall([0, 0, 6, 1]);
        assert!((a.x + 1.0).abs() < 1e-12 && (b.x + 0.4).abs() < 1e-12);
        assert!((a.y + 1.65).abs() < 1e-12 && (t - 0.1).abs() < 1e-12);
        // Left side, rows 1–2: x −1.0..−0.9, y −1.9..−1.7, upright.
        let ([a, b], t) = g.wall([0, 1, 1, 2]);
        assert!((a.x + 0.95).abs() < 1e-12 && (a.y + 1.9).abs() < 1e-12);
        assert!((b.y + 1.7).abs() < 1e-12 && (t - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_door_opening_is_cleared_before_the_walls_are_made() {
        // A wall across the middle row; a door from x = −0.76 to −0.46 on it (cell centres
        // −0.75, −0.65, −0.55 inside, none on its ends).
        let mut g = grid(&["......", "######", "......"]);
        let y = g.cell_centre(0, 1).y;
        g.clear_opening(Point2::new(-0.76, y), Point2::new(-0.46, y), 0.05);
        let row: String = (0..6)
            .map(|c| if g.occupied[6 + c] { '#' } else { '.' })
            .collect();
        assert_eq!(row, "##...#");
    }

    #[test]
    fn a_gap_of_door_width_in_a_straight_wall_is_a_doorway() {
        // 0.1 m cells: a wall along x with a 0.8 m gap, a wall along y with a 0.9 m gap,
        // and a 0.3 m gap (too narrow) in the first wall.
        let mut rows = vec!["#######........###...#####".to_string()];
        rows.extend((0..12).map(|_| format!("#{}", ".".repeat(25))));
        let mut g = grid(&rows.iter().map(String::as_str).collect::<Vec<_>>());
        // The wall along y (column 0) has a gap in rows 3..12 (0.9 m).
        for row in 3..12 {
            g.occupied[row * g.width] = false;
        }
        let found = g.doorways(DOORWAY_WIDTH_M);
        assert_eq!(found.len(), 2, "{found:?}");
        let along_x = found[0];
        // Top row (y from −0.7 to −0.6 with 13 rows): the gap is columns 7..15.
        assert!(
            (along_x.hinge.x - (-1.0 + 0.7)).abs() < 1e-12,
            "{along_x:?}"
        );
        assert!((along_x.hinge.distance(along_x.lock) - 0.8).abs() < 1e-12);
        assert!((along_x.hinge.y - (-2.0 + 1.25)).abs() < 1e-12);
        let along_y = found[1];
        assert!(
            (along_y.hinge.distance(along_y.lock) - 0.9).abs() < 1e-12,
            "{along_y:?}"
        );
        assert!((along_y.hinge.x - (-0.95)).abs() < 1e-12);
        // Rows 3..12 of 13 from the top: y from −2.0 + 0.1 to −2.0 + 1.0.
        assert!(
            (along_y.hinge.y - (-1.9)).abs() < 1e-12 && (along_y.lock.y - (-1.0)).abs() < 1e-12
        );
    }

    #[test]
    fn a_turned_map_turns_its_walls_doorways_and_openings_about_its_origin() {
        // The map server's origin [−1, −2, 90°]: the grid's x axis points along the map's
        // y, its y axis along the map's −x.
        let rows = [
            "#######........###",
            "..................",
            "..................",
        ];
        let mut turned = grid(&rows);
        turned.map_from_grid = Pose2::new(-1.0, -2.0, std::f64::consts::FRAC_PI_2);
        let grid_point = |x: f64, y: f64| Point2::new(-1.0 - y, -2.0 + x);
        let close = |a: Point2, b: Point2| a.distance(b) < 1e-12;
        // The first wall: grid x 0..0.7 at grid y 0.25 (the top row of 3).
        let ([a, b], t) = turned.wall([0, 0, 7, 1]);
        assert!(
            close(a, grid_point(0.0, 0.25)) && close(b, grid_point(0.7, 0.25)),
            "{a:?} {b:?}"
        );
        assert!((t - 0.1).abs() < 1e-12);
        let found = turned.doorways(DOORWAY_WIDTH_M);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(close(found[0].hinge, grid_point(0.7, 0.25)), "{found:?}");
        assert!(close(found[0].lock, grid_point(1.5, 0.25)), "{found:?}");
        // An opening given in map coordinates clears the grid cells under it.
        turned.clear_opening(grid_point(0.18, 0.25), grid_point(0.48, 0.25), 0.05);
        let top: String = (0..7)
            .map(|c| if turned.occupied[c] { '#' } else { '.' })
            .collect();
        assert_eq!(top, "##...##");
        assert!(close(turned.cell_centre(0, 0), grid_point(0.05, 0.25)));
    }

    #[test]
    fn doors_of_the_users_file_must_give_hinge_and_lock() {
        let ok = door_openings("d.toml", "[[doors]]\nhinge = [0, 1.5]\nlock = [0.9, 1.5]\n");
        assert_eq!(ok.unwrap()[0][1], Point2::new(0.9, 1.5));
        let bad = door_openings("d.toml", "[[doors]]\nhinge = [0, 1.5]\n").unwrap_err();
        assert_eq!(bad.place, "d.toml: doors[0].lock");
    }
}
