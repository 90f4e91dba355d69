//! What `--samples auto` did: the k-map (each pixel's sample count, from a render of the
//! shaders compiled with `K_MAP`, which write K instead of the radiance) as a heat map with a
//! colour bar, and its statistics (mean, most, histogram) for the stats JSON.
use std::path::Path;

use anisophong::eval::metrics::heat_colour;
use anisophong::Frame;
use image::{Rgb, RgbImage};
use serde::Serialize;

use crate::labels::{draw_labels, label, Label};

/// The adaptive count's statistics over the covered pixels.
#[derive(Clone, Debug, Serialize)]
pub struct AdaptiveStats {
    pub max_samples_allowed: u32,
    pub tolerance: f64,
    pub mean_samples: f64,
    pub max_samples: u32,
    /// Covered pixels per bucket K = 1, 2, 4, ..., up to the most allowed: a bucket counts
    /// the pixels whose K is above the previous bucket's and at most its own (the two-stage
    /// variant's 4 + K2 falls between), the last also those above it.
    pub histogram: Vec<(u32, u64)>,
}

/// K of a k-map pixel: the red channel, rounded (MSAA's resolve can average two triangles'
/// counts at an edge), at least 1. The two-stage variant takes up to 4 more than the most
/// allowed.
fn pixel_k(v: f32, max_k: u32) -> u32 {
    (v.max(1.0).round() as u32).min(max_k.max(1) + 4)
}

/// The histogram bucket of K (the smallest power of two at least K, at most the last).
fn bucket(k: u32, max_k: u32) -> u32 {
    let last = 1u32 << (31 - max_k.max(1).leading_zeros());
    k.next_power_of_two().min(last)
}

pub fn stats(kmap: &Frame, max_k: u32, tolerance: f64) -> AdaptiveStats {
    let mut histogram: Vec<(u32, u64)> = std::iter::successors(Some(1u32), |k| Some(k * 2))
        .take_while(|k| *k <= max_k.max(1))
        .map(|k| (k, 0))
        .collect();
    let (mut sum, mut n, mut most) = (0.0, 0u64, 0u32);
    for p in kmap.radiance.iter().filter(|p| p[3] > 0.0) {
        let k = pixel_k(p[0], max_k);
        if let Some(h) = histogram.iter_mut().find(|h| h.0 == bucket(k, max_k)) {
            h.1 += 1;
        }
        sum += k as f64;
        n += 1;
        most = most.max(k);
    }
    AdaptiveStats {
        max_samples_allowed: max_k,
        tolerance,
        mean_samples: sum / n.max(1) as f64,
        max_samples: most,
        histogram,
    }
}

/// A renderer on `gpu` whose shaders write each pixel's sample count K instead of its radiance
/// (what `--samples auto` chose: the k-map and the adaptive statistics).
pub fn renderer(gpu: &std::sync::Arc<anisophong::Gpu>) -> anisophong::Renderer {
    anisophong::Renderer::with_desc(
        gpu.clone(),
        anisophong::render::RendererDesc {
            instrumentation: anisophong::render::Instrumentation {
                sample_count_output: true,
                ..Default::default()
            },
            ..Default::default()
        },
    )
}

/// Write the k-map as a PNG: log2 K on the heat scale (black = 1), background white, a colour
/// bar with its K under the image, and the mean.
pub fn write(kmap: &Frame, max_k: u32, s: &AdaptiveStats, path: &Path) -> anyhow::Result<()> {
    anisophong::output::write_rgb_png(&image(kmap, max_k, s)?, path)?;
    Ok(())
}

/// The heat map of [`write`] as an image.
pub fn image(kmap: &Frame, max_k: u32, s: &AdaptiveStats) -> anyhow::Result<RgbImage> {
    let (w, h) = (kmap.width, kmap.height);
    let bar_h = 44;
    let width = w.max(260);
    let mut img = RgbImage::from_pixel(width, h + bar_h, Rgb([255, 255, 255]));
    let top = (max_k.max(2) as f64).log2();
    let colour = |k: u32| heat_colour((k as f64).log2() / top);
    for y in 0..h {
        for x in 0..w {
            let p = kmap.radiance[(y * w + x) as usize];
            if p[3] > 0.0 {
                img.put_pixel(x, y, Rgb(colour(pixel_k(p[0], max_k).min(max_k.max(1)))));
            }
        }
    }
    let mut labels: Vec<Label> = Vec::new();
    let cells = s.histogram.len() as u32;
    let cell = (width - 20) / cells.max(1);
    for (i, (k, _)) in s.histogram.iter().enumerate() {
        let x0 = 10 + i as u32 * cell;
        for y in h + 4..h + 18 {
            for x in x0..x0 + cell {
                img.put_pixel(x, y, Rgb(colour(*k)));
            }
        }
        labels.push(label(format!("K={k}"), (x0, h + 20), 11.0));
    }
    labels.push(label(
        format!("mean K {:.2}, tolerance {}", s.mean_samples, s.tolerance),
        (10, h + 31),
        11.0,
    ));
    draw_labels(&mut img, &labels)?;
    Ok(img)
}
