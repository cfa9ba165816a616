//! Summed-area tables of a grey image and of its squares.

/// Integral images of grey levels and squared grey levels, `(width + 1) × (height + 1)`,
/// so that any rectangle's sum is four lookups.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegralImage {
    width: usize,
    height: usize,
    sum: Vec<i64>,
    squares: Vec<i64>,
}

impl IntegralImage {
    /// The tables of a `width × height` row-major image (top row first). Rows beyond
    /// `grey.len()` read as 0.
    pub fn new(width: usize, height: usize, grey: &[u8]) -> Self {
        let stride = width + 1;
        let mut sum = vec![0i64; stride * (height + 1)];
        let mut squares = vec![0i64; stride * (height + 1)];
        for y in 0..height {
            let (mut row, mut row_sq) = (0i64, 0i64);
            for x in 0..width {
                let g = i64::from(grey.get(y * width + x).copied().unwrap_or(0));
                row += g;
                row_sq += g * g;
                let i = (y + 1) * stride + x + 1;
                sum[i] = sum[i - stride] + row;
                squares[i] = squares[i - stride] + row_sq;
            }
        }
        Self {
            width,
            height,
            sum,
            squares,
        }
    }

    /// Image width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    fn lookup(table: &[i64], stride: usize, u: usize, v: usize, w: usize, h: usize) -> i64 {
        table[(v + h) * stride + u + w] - table[v * stride + u + w] - table[(v + h) * stride + u]
            + table[v * stride + u]
    }

    /// Whether the rectangle lies inside the image.
    pub fn contains(&self, u: usize, v: usize, w: usize, h: usize) -> bool {
        u + w <= self.width && v + h <= self.height
    }

    /// Sum of the grey levels in the `w × h` rectangle at `(u, v)`; 0 outside the image.
    pub fn rect_sum(&self, u: usize, v: usize, w: usize, h: usize) -> i64 {
        if !self.contains(u, v, w, h) {
            return 0;
        }
        Self::lookup(&self.sum, self.width + 1, u, v, w, h)
    }

    /// Standard deviation of the grey levels in the rectangle (at least 1 grey level), or
    /// `None` for an empty rectangle or one leaving the image.
    pub fn std_dev(&self, u: usize, v: usize, w: usize, h: usize) -> Option<f32> {
        if w == 0 || h == 0 || !self.contains(u, v, w, h) {
            return None;
        }
        let n = (w * h) as f64;
        let s = Self::lookup(&self.sum, self.width + 1, u, v, w, h) as f64;
        let sq = Self::lookup(&self.squares, self.width + 1, u, v, w, h) as f64;
        let var = (sq / n - (s / n) * (s / n)).max(0.0);
        Some(var.sqrt().max(1.0) as f32)
    }
}
