//! What modules hand over to be drawn in a recording: the one interface between estimators,
//! controllers and the recorder. Modules describe shapes in one of the robot's frames; the
//! recorder (in `scenarios`) places them in the world and writes them out. No recording
//! library here, so perception and control stay light.

use crate::Point2;

/// The frame a drawn shape's coordinates are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DrawFrame {
    /// The map, metres.
    Map,
    /// The robot base at its true pose (REP-103: x forward, y left), metres.
    Base,
    /// The LiDAR at its true pose, metres.
    Laser,
    /// The latest camera image, pixels (u right, v down).
    Image,
}

/// An RGBA colour, 8 bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    /// Opaque red.
    pub const RED: Rgba = Rgba([230, 60, 50, 255]);
    /// Opaque green.
    pub const GREEN: Rgba = Rgba([60, 190, 80, 255]);
    /// Opaque blue.
    pub const BLUE: Rgba = Rgba([60, 110, 230, 255]);
    /// Opaque orange.
    pub const ORANGE: Rgba = Rgba([245, 150, 40, 255]);
    /// Opaque grey.
    pub const GREY: Rgba = Rgba([150, 150, 150, 255]);
    /// Opaque magenta.
    pub const MAGENTA: Rgba = Rgba([200, 60, 200, 255]);
    /// Opaque cyan.
    pub const CYAN: Rgba = Rgba([40, 190, 210, 255]);
}

/// A shape to draw.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Points with a radius in metres.
    Points {
        /// Positions, metres.
        points: Vec<Point2>,
        /// Colour.
        colour: Rgba,
        /// Radius, metres.
        radius_m: f64,
        /// A label per point (may be empty).
        labels: Vec<String>,
    },
    /// Connected line strips.
    Lines {
        /// Strips of points, metres.
        strips: Vec<Vec<Point2>>,
        /// Colour.
        colour: Rgba,
    },
    /// A text log line at the current time.
    Text(String),
    /// A scalar at the current time (plotted against time).
    Scalar(f64),
}

/// Where shapes go: implemented by the recorder, and by [`NullCanvas`] when nothing records.
pub trait Canvas {
    /// Draws `shape` at `path` (a `/`-separated name below the frame), in `frame`.
    fn draw(&mut self, frame: DrawFrame, path: &str, shape: Shape);
}

/// A canvas that drops everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NullCanvas;

impl Canvas for NullCanvas {
    fn draw(&mut self, _frame: DrawFrame, _path: &str, _shape: Shape) {}
}

/// A canvas that keeps every shape, for tests.
#[derive(Debug, Clone, Default)]
pub struct CollectingCanvas {
    /// Everything drawn, in order.
    pub drawn: Vec<(DrawFrame, String, Shape)>,
}

impl Canvas for CollectingCanvas {
    fn draw(&mut self, frame: DrawFrame, path: &str, shape: Shape) {
        self.drawn.push((frame, path.to_string(), shape));
    }
}
