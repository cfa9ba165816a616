//! Corners by Good Features to Track (Shi and Tomasi, "Good Features to Track", CVPR
//! 1994), which seed 002 §3.2 uses for the door frame's corners.
//!
//! The response of a pixel is the smaller eigenvalue of the structure tensor summed over a
//! `block × block` window of 3 × 3 Sobel derivatives; a corner is a local maximum of it
//! (3 × 3) above `quality` times the image's largest, the strongest first, none nearer
//! than `min_distance_px` to a stronger one. Scaling, borders (reflect-101) and the order
//! of ties follow OpenCV's `cornerMinEigenVal` and `goodFeaturesToTrack`, against which
//! the tests check (`tests/reference/shi_tomasi_opencv.py`). imageproc has Harris-like
//! and FAST corners but not this one.

/// Settings of [`good_features_to_track`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerConfig {
    /// Most corners returned.
    pub max_corners: usize,
    /// A corner's response is at least this fraction of the image's largest.
    pub quality: f32,
    /// No two corners nearer than this, pixels.
    pub min_distance_px: f32,
    /// Side of the window the structure tensor sums over, pixels (odd).
    pub block: usize,
}

impl Default for CornerConfig {
    fn default() -> Self {
        Self {
            max_corners: 500,
            quality: 0.01,
            min_distance_px: 5.0,
            block: 3,
        }
    }
}

/// A corner: pixel column and row, and its minimum-eigenvalue response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// Column, pixels.
    pub u: usize,
    /// Row, pixels.
    pub v: usize,
    /// Smaller eigenvalue of the structure tensor (OpenCV's scale: grey levels / 255).
    pub response: f32,
}

/// A grey image view: `width × height` bytes, row-major, top row first.
#[derive(Debug, Clone, Copy)]
pub struct GreyView<'a> {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Grey levels; `width · height` of them.
    pub grey: &'a [u8],
}

/// Reflect-101 index into `0..n` (…, 2, 1 | 0, 1, …, n−1 | n−2, …).
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let mut i = i;
    while i < 0 || i >= n {
        i = if i < 0 { -i } else { 2 * (n - 1) - i };
    }
    i as usize
}

/// The minimum-eigenvalue response of every pixel (OpenCV's `cornerMinEigenVal` with a
/// 3 × 3 Sobel aperture), row-major. Empty for an image whose size does not match.
pub fn min_eigen_response(image: GreyView<'_>, block: usize) -> Vec<f32> {
    let (w, h) = (image.width, image.height);
    if w == 0 || h == 0 || image.grey.len() != w * h {
        return Vec::new();
    }
    let grey: Vec<f32> = image.grey.iter().map(|&g| f32::from(g)).collect();
    let p = pad(&grey, w, h, 1);
    let pw = w + 2;
    // OpenCV scales the derivatives by 1 / (2^(aperture − 1) · block · 255).
    let scale = 1.0 / (4.0 * block as f32 * 255.0);
    let mut tensor = Vec::with_capacity(w * h);
    for v in 0..h {
        // Rows v − 1, v, v + 1 of the image are rows v, v + 1, v + 2 of the padding.
        let (up, mid, down) = (&p[v * pw..], &p[(v + 1) * pw..], &p[(v + 2) * pw..]);
        for u in 0..w {
            // Column u ± 1 of the image is column u + 1 ± 1 of the padding.
            let (l, c, r) = (u, u + 1, u + 2);
            let dx = (up[r] - up[l]) + 2.0 * (mid[r] - mid[l]) + (down[r] - down[l]);
            let dy = (down[l] - up[l]) + 2.0 * (down[c] - up[c]) + (down[r] - up[r]);
            let (dx, dy) = (dx * scale, dy * scale);
            tensor.push([dx * dx, dx * dy, dy * dy]);
        }
    }
    let summed = box_sum(&tensor, w, h, block);
    summed
        .iter()
        .map(|[a, b, c]| {
            let (a, c) = (0.5 * a, 0.5 * c);
            (a + c) - ((a - c) * (a - c) + b * b).sqrt()
        })
        .collect()
}

/// `values` (`w × h`, row-major) inside an `r`-pixel reflect-101 border:
/// `(w + 2r) × (h + 2r)`.
fn pad<T: Copy>(values: &[T], w: usize, h: usize, r: usize) -> Vec<T> {
    let (pw, ph) = (w + 2 * r, h + 2 * r);
    let mut out = Vec::with_capacity(pw * ph);
    for y in 0..ph {
        let v = reflect(y as isize - r as isize, h);
        out.extend((0..pw).map(|x| values[v * w + reflect(x as isize - r as isize, w)]));
    }
    out
}

/// Unnormalised `block × block` sums of each channel, reflect-101 borders: rows first,
/// then columns, each window summed from its first element on (OpenCV's order).
fn box_sum(values: &[[f32; 3]], w: usize, h: usize, block: usize) -> Vec<[f32; 3]> {
    let r = block / 2;
    let block = 2 * r + 1;
    let p = pad(values, w, h, r);
    let pw = w + 2 * r;
    let add = |acc: &mut [f32; 3], x: &[f32; 3]| {
        acc[0] += x[0];
        acc[1] += x[1];
        acc[2] += x[2];
    };
    // Whole rows at a time (so that the adds vectorise), window elements in order.
    let mut rows = vec![[0.0f32; 3]; w * (h + 2 * r)];
    for y in 0..h + 2 * r {
        let row = &p[y * pw..(y + 1) * pw];
        let sums = &mut rows[y * w..(y + 1) * w];
        for d in 0..block {
            for (o, x) in sums.iter_mut().zip(&row[d..d + w]) {
                add(o, x);
            }
        }
    }
    let mut out = vec![[0.0f32; 3]; w * h];
    for (v, sums) in out.chunks_exact_mut(w).enumerate() {
        for y in v..v + block {
            for (o, x) in sums.iter_mut().zip(&rows[y * w..(y + 1) * w]) {
                add(o, x);
            }
        }
    }
    out
}

/// Good Features to Track: local maxima of the minimum-eigenvalue response, strongest
/// first (ties: the later pixel first, as OpenCV), thinned to `min_distance_px`.
pub fn good_features_to_track(image: GreyView<'_>, cfg: &CornerConfig) -> Vec<Corner> {
    let (w, h) = (image.width, image.height);
    let mut eig = min_eigen_response(image, cfg.block);
    if eig.is_empty() {
        return Vec::new();
    }
    let max = eig.iter().copied().fold(0.0f32, f32::max);
    let threshold = max * cfg.quality;
    for e in &mut eig {
        if *e <= threshold {
            *e = 0.0;
        }
    }
    let mut candidates: Vec<(usize, f32)> = Vec::new();
    for v in 1..h.saturating_sub(1) {
        for u in 1..w.saturating_sub(1) {
            let i = v * w + u;
            let value = eig[i];
            let local_max = [i - w, i, i + w]
                .iter()
                .all(|&row| eig[row - 1..=row + 1].iter().all(|&e| e <= value));
            if value > 0.0 && local_max {
                candidates.push((i, value));
            }
        }
    }
    candidates.sort_by(|a, b| b.1.total_cmp(&a.1).then(b.0.cmp(&a.0)));
    thin(&candidates, w, h, cfg)
}

/// The candidates in order, each kept unless a kept one lies nearer than the minimum
/// distance (a grid of `min_distance_px` cells), at most `max_corners`.
fn thin(candidates: &[(usize, f32)], w: usize, h: usize, cfg: &CornerConfig) -> Vec<Corner> {
    let d = cfg.min_distance_px.max(0.0);
    let cell = (d.round() as usize).max(1);
    let (gw, gh) = (w.div_ceil(cell), h.div_ceil(cell));
    let mut grid: Vec<Vec<(usize, usize)>> = vec![Vec::new(); gw * gh];
    let mut kept = Vec::new();
    for &(i, response) in candidates {
        if kept.len() >= cfg.max_corners {
            break;
        }
        let (u, v) = (i % w, i / w);
        let (gx, gy) = (u / cell, v / cell);
        let near = (gy.saturating_sub(1)..=(gy + 1).min(gh - 1))
            .flat_map(|y| (gx.saturating_sub(1)..=(gx + 1).min(gw - 1)).map(move |x| y * gw + x))
            .flat_map(|k| grid[k].iter())
            .any(|&(x, y)| {
                let (dx, dy) = (x as f32 - u as f32, y as f32 - v as f32);
                dx * dx + dy * dy < d * d
            });
        if !near {
            grid[gy * gw + gx].push((u, v));
            kept.push(Corner { u, v, response });
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 64;
    const H: usize = 48;

    /// The image of `tests/reference/shi_tomasi_opencv.py`.
    fn image() -> Vec<u8> {
        let mut img = vec![40u8; W * H];
        for v in 0..H {
            for u in 0..W {
                let p = &mut img[v * W + u];
                if (16..40).contains(&u) && (12..30).contains(&v) {
                    *p = 200;
                }
                if u >= 44 && v >= 30 && (u - 44) <= (v - 30) {
                    *p = 120;
                }
                if (4..12).contains(&u) && (34..42).contains(&v) && (u / 2 + v / 2) % 2 == 0 {
                    *p = 250;
                }
            }
        }
        img
    }

    fn view(img: &[u8]) -> GreyView<'_> {
        GreyView {
            width: W,
            height: H,
            grey: img,
        }
    }

    #[test]
    fn the_response_matches_opencvs_corner_min_eigen_val() {
        // OpenCV 4.10 `cornerMinEigenVal(img, 3, 3)`.
        let reference = [
            (16, 12, 0.09842370450496674),
            (39, 29, 0.09842370450496674),
            (16, 29, 0.09842370450496674),
            (28, 12, 0.0),
            (28, 20, 0.0),
            (44, 30, 0.0215618833899498),
            (6, 36, 0.1507112979888916),
            (0, 0, 0.0),
            (63, 47, 0.0016015348955988884),
        ];
        let img = image();
        let eig = min_eigen_response(view(&img), 3);
        for (u, v, expected) in reference {
            let got = f64::from(eig[v * W + u]);
            assert!(
                (got - expected).abs() < 1e-6,
                "({u}, {v}): {got} vs {expected}"
            );
        }
    }

    #[test]
    fn a_synthetic_corner_has_the_analytic_response() {
        // A step corner: 255 for u ≥ 8 and v ≥ 8 in a 16 × 16 image. At (8, 8) the 3 × 3
        // window sees Sobel responses of 255·{1, 3, 4} on each axis; the tensor's smaller
        // eigenvalue follows from its sums.
        let img: Vec<u8> = (0..256)
            .map(|i| if i % 16 >= 8 && i / 16 >= 8 { 255 } else { 0 })
            .collect();
        let eig = min_eigen_response(
            GreyView {
                width: 16,
                height: 16,
                grey: &img,
            },
            3,
        );
        // By hand: Sobel dx in the window rows v = 7, 8, 9 at u = 7, 8, 9 is
        // (1, 1, 0), (3, 3, 0), (4, 4, 0) × 255 (and dy the transpose); scaled by 1/(12·255).
        let s = 1.0 / 12.0;
        let dx = [[1.0, 1.0, 0.0], [3.0, 3.0, 0.0], [4.0, 4.0, 0.0]];
        let (mut a, mut b, mut c) = (0.0f64, 0.0f64, 0.0f64);
        for (r, row) in dx.iter().enumerate() {
            for (q, &d) in row.iter().enumerate() {
                let gx = d * s;
                let gy = dx[q][r] * s;
                a += gx * gx;
                b += gx * gy;
                c += gy * gy;
            }
        }
        let expected = (a + c) / 2.0 - (((a - c) / 2.0).powi(2) + b * b).sqrt();
        let got = f64::from(eig[8 * 16 + 8]);
        assert!((got - expected).abs() < 1e-6, "{got} vs {expected}");
        assert!(got > 0.0);
    }

    #[test]
    fn good_features_match_opencvs_corners_in_order() {
        // OpenCV 4.10 `goodFeaturesToTrack(img, 20, 0.01, 5, blockSize=3)`.
        let reference = [
            (4, 41),
            (11, 34),
            (9, 40),
            (6, 35),
            (39, 29),
            (16, 29),
            (39, 12),
            (16, 12),
            (44, 30),
        ];
        let img = image();
        let cfg = CornerConfig {
            max_corners: 20,
            ..CornerConfig::default()
        };
        let corners = good_features_to_track(view(&img), &cfg);
        assert_eq!(corners.len(), reference.len(), "{corners:?}");
        // Where two candidates' responses tie up to float rounding (the checker's
        // mirror-image corners differ by 1.5e-8 in OpenCV's sums), either may come first.
        let eig = min_eigen_response(view(&img), 3);
        for (c, (u, v)) in corners.iter().zip(reference) {
            let tie = (eig[c.v * W + c.u] - eig[v * W + u]).abs() < 1e-6;
            assert!(
                (c.u, c.v) == (u, v) || tie,
                "{:?} vs ({u}, {v})",
                (c.u, c.v)
            );
        }
        assert_eq!((corners[4].u, corners[4].v), (39, 29));
        assert!(corners.windows(2).all(|p| p[0].response >= p[1].response));
    }

    #[test]
    fn a_flat_or_malformed_image_has_no_corners() {
        let flat = vec![128u8; W * H];
        assert!(good_features_to_track(view(&flat), &CornerConfig::default()).is_empty());
        let short = GreyView {
            width: W,
            height: H,
            grey: &flat[..10],
        };
        assert!(min_eigen_response(short, 3).is_empty());
        assert!(good_features_to_track(short, &CornerConfig::default()).is_empty());
    }
}
