//! Sample placement in the unit disk: a golden-angle (Vogel) spiral of antithetic pairs,
//! optionally rotated per pixel by a hash. The same integer hash as shaders/include/sample_pattern.glsl.
use glam::DVec2;

/// The golden angle in radians, pi (3 - sqrt 5): the spiral pattern's turn per sample.
pub const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653_3;

/// Sample i of k. Samples 2j and 2j+1 are opposite points of a golden-angle spiral with equal
/// area per sample, so the pattern's mean is the centre: shading that varies linearly over the
/// footprint is averaged exactly (a plain spiral of 2 points is off-centre and worse than one
/// centre sample). For odd k the last sample is the centre (k = 1: the centre alone) and the
/// pairs share the rest of the disk.
pub fn disk_sample(i: u32, k: u32, rotation: f64) -> DVec2 {
    let pairs = k / 2;
    if i >= 2 * pairs {
        return DVec2::ZERO;
    }
    let j = i / 2;
    let inner = if k % 2 == 1 { 1.0 / k as f64 } else { 0.0 };
    let r = (inner + (1.0 - inner) * (j as f64 + 0.5) / pairs as f64).sqrt();
    let t = j as f64 * GOLDEN_ANGLE
        + rotation
        + if i % 2 == 1 {
            std::f64::consts::PI
        } else {
            0.0
        };
    DVec2::new(t.cos(), t.sin()) * r
}

/// A per-pixel hash (as the shader's) that rotates the pattern per pixel.
pub fn pixel_hash(x: u32, y: u32) -> u32 {
    let mut v = x
        .wrapping_mul(1_664_525)
        .wrapping_add(y.wrapping_mul(22_695_477))
        .wrapping_add(1_013_904_223);
    v = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    v = ((v >> ((v >> 28) + 4)) ^ v).wrapping_mul(277_803_737);
    (v >> 22) ^ v
}

/// Rotation in [0, 2 pi) for pixel (x, y).
pub fn pixel_rotation(x: u32, y: u32) -> f64 {
    (pixel_hash(x, y) >> 8) as f64 * (std::f64::consts::TAU / 16_777_216.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spiral_stays_in_the_disk_is_centred_and_spreads_equal_area() {
        for k in 1..=64u32 {
            let mut mean = DVec2::ZERO;
            let mut second = 0.0;
            for i in 0..k {
                let s = disk_sample(i, k, 0.3);
                assert!(s.length() <= 1.0);
                mean += s / k as f64;
                second += s.length_squared() / k as f64;
            }
            assert!(mean.length() < 1e-12, "k = {k}: {mean:?}");
            // The mean of r^2 over a uniform unit disk is 1/2; equal-area radii hit it exactly
            // when every sample is on a ring (even k; odd k puts one at the centre).
            if k % 2 == 0 {
                assert!((second - 0.5).abs() < 1e-12, "k = {k}: {second}");
            }
        }
        assert_eq!(disk_sample(0, 1, 1.0), DVec2::ZERO);
    }

    #[test]
    fn rotation_varies_per_pixel() {
        let a = pixel_rotation(10, 20);
        assert!((0.0..std::f64::consts::TAU).contains(&a));
        assert_ne!(a, pixel_rotation(11, 20));
    }
}
