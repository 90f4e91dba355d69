//! Sample placement in the unit disk: a golden-angle (Vogel) spiral, optionally rotated per
//! pixel by a hash. The same integer hash as shaders/include/sample_pattern.glsl.
use glam::DVec2;

pub const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653_3;

/// Sample i of k; k = 1 is the disk's centre.
pub fn disk_sample(i: u32, k: u32, rotation: f64) -> DVec2 {
    if k == 1 {
        return DVec2::ZERO;
    }
    let r = ((i as f64 + 0.5) / k as f64).sqrt();
    let t = i as f64 * GOLDEN_ANGLE + rotation;
    DVec2::new(t.cos(), t.sin()) * r
}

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
    fn spiral_stays_in_the_disk_and_is_centred() {
        for k in [2u32, 4, 16, 64] {
            let mut mean = DVec2::ZERO;
            for i in 0..k {
                let s = disk_sample(i, k, 0.3);
                assert!(s.length() <= 1.0);
                mean += s / k as f64;
            }
            assert!(mean.length() < 0.6 / (k as f64).sqrt(), "k = {k}: {mean:?}");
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
