//! Error metrics of an image against a truth image, over covered pixels, and error heat maps.
use serde::{Deserialize, Serialize};

use crate::render::Frame;

#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
/// Error metrics of an image against its ground truth.
pub struct Metrics {
    /// Pixels covered by the truth or the image.
    pub covered_pixels: usize,
    /// Root-mean-square error over covered pixels and the three channels.
    pub rmse: f64,
    /// 10 log10(1 / MSE): peak radiance taken as 1 (radiance above 1 is possible).
    pub psnr_db: f64,
    /// Mean absolute error over covered pixels and channels.
    pub mean_abs: f64,
    /// Largest absolute error of any channel.
    pub max_abs: f64,
    /// 99.9th percentile of the per-pixel error (RMS over the channels).
    pub p999: f64,
    /// RMSE restricted to pixels within 2 px of a silhouette of the truth.
    pub silhouette_rmse: f64,
    /// Pixels in that silhouette band.
    pub silhouette_pixels: usize,
    /// RMSE over covered pixels outside that band: the shading error, without coverage
    /// antialiasing (which the paper leaves to MSAA).
    pub interior_rmse: f64,
}

/// Per-pixel error: the RMS over R, G, B of image - truth.
pub fn pixel_errors(image: &Frame, truth: &Frame) -> Vec<f64> {
    image
        .radiance
        .iter()
        .zip(&truth.radiance)
        .map(|(a, b)| {
            let s: f64 = (0..3).map(|c| (a[c] as f64 - b[c] as f64).powi(2)).sum();
            (s / 3.0).sqrt()
        })
        .collect()
}

/// Pixels within `band` pixels of a silhouette: a truth pixel with partial coverage, or whose
/// coverage differs from a neighbour's.
pub fn silhouette_band(truth: &Frame, band: i32) -> Vec<bool> {
    let (w, h) = (truth.width as i32, truth.height as i32);
    let cov = |x: i32, y: i32| truth.radiance[(y * w + x) as usize][3];
    let mut edge = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let c = cov(x, y);
            let partial = c > 0.0 && c < 1.0;
            let differs = [(1, 0), (0, 1), (-1, 0), (0, -1)].iter().any(|(dx, dy)| {
                let (xx, yy) = (x + dx, y + dy);
                xx >= 0 && yy >= 0 && xx < w && yy < h && (cov(xx, yy) > 0.0) != (c > 0.0)
            });
            edge[(y * w + x) as usize] = partial || differs;
        }
    }
    let mut out = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            out[(y * w + x) as usize] = (-band..=band).any(|dy| {
                (-band..=band).any(|dx| {
                    let (xx, yy) = (x + dx, y + dy);
                    xx >= 0 && yy >= 0 && xx < w && yy < h && edge[(yy * w + xx) as usize]
                })
            });
        }
    }
    out
}

/// The metrics of `image` against `truth` (same size).
pub fn compare(image: &Frame, truth: &Frame) -> Metrics {
    let errors = pixel_errors(image, truth);
    let band = silhouette_band(truth, 2);
    let mut m = Metrics::default();
    let (mut sq, mut abs, mut band_sq) = (0.0f64, 0.0f64, 0.0f64);
    let (mut interior_sq, mut interior_n) = (0.0f64, 0usize);
    let mut covered_errors = Vec::new();
    for (i, (a, b)) in image.radiance.iter().zip(&truth.radiance).enumerate() {
        if a[3] <= 0.0 && b[3] <= 0.0 {
            continue;
        }
        m.covered_pixels += 1;
        for c in 0..3 {
            let d = (a[c] as f64 - b[c] as f64).abs();
            sq += d * d;
            abs += d;
            m.max_abs = m.max_abs.max(d);
        }
        covered_errors.push(errors[i]);
        if band[i] {
            m.silhouette_pixels += 1;
            band_sq += 3.0 * errors[i] * errors[i];
        } else {
            interior_n += 1;
            interior_sq += 3.0 * errors[i] * errors[i];
        }
    }
    let n = (m.covered_pixels * 3).max(1) as f64;
    m.rmse = (sq / n).sqrt();
    m.psnr_db = if sq > 0.0 {
        10.0 * (n / sq).log10()
    } else {
        f64::INFINITY
    };
    m.mean_abs = abs / n;
    covered_errors.sort_by(f64::total_cmp);
    if !covered_errors.is_empty() {
        let k = ((covered_errors.len() as f64 * 0.999).ceil() as usize)
            .clamp(1, covered_errors.len())
            - 1;
        m.p999 = covered_errors[k];
    }
    m.silhouette_rmse = (band_sq / (3 * m.silhouette_pixels).max(1) as f64).sqrt();
    m.interior_rmse = (interior_sq / (3 * interior_n).max(1) as f64).sqrt();
    m
}

/// A heat map of the per-pixel error: black (0) through purple and orange to yellow (`scale`
/// and above).
pub fn error_map(image: &Frame, truth: &Frame, scale: f64) -> image::RgbImage {
    let errors = pixel_errors(image, truth);
    image::RgbImage::from_fn(image.width, image.height, |x, y| {
        let t = (errors[(y * image.width + x) as usize] / scale.max(1e-12)).clamp(0.0, 1.0);
        image::Rgb(heat_colour(t))
    })
}

/// The heat maps' colour of `t` in [0, 1]: black through purple and orange to yellow.
pub fn heat_colour(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.34, 0.06, 0.43],
        [0.73, 0.21, 0.33],
        [0.98, 0.55, 0.04],
        [0.99, 1.0, 0.64],
    ];
    let f = t * (STOPS.len() - 1) as f64;
    let i = (f.floor() as usize).min(STOPS.len() - 2);
    let u = f - i as f64;
    std::array::from_fn(|c| ((STOPS[i][c] * (1.0 - u) + STOPS[i + 1][c] * u) * 255.0).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Frame {
        Frame {
            width: w,
            height: h,
            radiance: (0..w * h).map(|i| f(i % w, i / w)).collect(),
        }
    }

    #[test]
    fn identical_images_have_zero_error_and_one_pixel_off_is_found() {
        let t = frame(8, 8, |x, _| {
            if x < 6 {
                [0.5, 0.5, 0.5, 1.0]
            } else {
                [0.0; 4]
            }
        });
        let m = compare(&t, &t);
        assert_eq!(m.rmse, 0.0);
        assert_eq!(m.covered_pixels, 48);
        let mut a = t.clone();
        a.radiance[9] = [0.6, 0.5, 0.5, 1.0];
        let m = compare(&a, &t);
        assert!((m.max_abs - 0.1).abs() < 1e-6);
        assert!((m.rmse - (0.01f64 / 144.0).sqrt()).abs() < 1e-6);
        assert!((m.p999 - (0.01f64 / 3.0).sqrt()).abs() < 1e-6);
        // The silhouette pixels are x = 5 and 6; within 2 px of them and covered: x = 3, 4, 5.
        assert_eq!(m.silhouette_pixels, 3 * 8);
    }
}
