//! A rendered frame: grey levels, metric depth and, from colour cameras, RGB.

/// One rendered frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Grey levels, row-major, top row first.
    pub grey: Vec<u8>,
    /// Depth along the optical axis, metres, row-major; [`INVALID_DEPTH_M`](crate::INVALID_DEPTH_M) where nothing
    /// was hit. The least significant mantissa bit is set on specular surfaces (see
    /// [`Frame::is_specular`]); that is one ulp, under 0.5 µm up to 8 m.
    pub depth_m: Vec<f32>,
    /// Colour, 8-bit RGB interleaved, row-major; empty unless the frame was rendered in
    /// colour. Its Rec. 601 luma is the grey level up to clamping and noise.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// Depth at pixel (u, v), metres.
    pub fn depth_at(&self, u: u32, v: u32) -> f32 {
        self.depth_m[(v * self.width + u) as usize]
    }

    /// Whether pixel index `i` (row-major) shows a specular surface (a metal handle), on a
    /// frame as rendered; sensor noise clears the flag.
    pub fn is_specular(&self, i: usize) -> bool {
        self.depth_m[i].to_bits() & 1 == 1
    }

    /// Grey level at pixel (u, v).
    pub fn grey_at(&self, u: u32, v: u32) -> u8 {
        self.grey[(v * self.width + u) as usize]
    }

    /// Depth in whole millimetres (saturating at 65.535 m; 0 stays invalid), as 16-bit
    /// depth images store it.
    pub fn depth_mm(&self) -> Vec<u16> {
        self.depth_m
            .iter()
            .map(|d| (f64::from(*d) * 1000.0).round().clamp(0.0, 65535.0) as u16)
            .collect()
    }
}
