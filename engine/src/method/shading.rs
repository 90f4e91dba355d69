//! Formula (1), Blinn-Phong, in f64: the CPU twin of shaders/include/shading.glsl.
use glam::DVec3;

use crate::scene::light::spot_attenuation;
use crate::scene::{Falloff, Light, LightKind, Material};

/// A light in view space.
#[derive(Clone, Copy, Debug)]
pub enum ViewLight {
    /// A light from direction `dir` (unit, towards the light).
    Directional {
        /// Unit direction from the surface towards the light.
        dir: DVec3,
        /// Intensity per channel.
        intensity: DVec3,
    },
    /// A light at `pos`.
    Point {
        /// View-space position.
        pos: DVec3,
        /// Intensity per channel.
        intensity: DVec3,
        /// How it falls off with distance.
        falloff: Falloff,
        /// A spot light's cone: the view-space unit direction it points and
        /// KHR_lights_punctual's angular scale and offset ([`crate::scene::Spot`]); none for
        /// a point light.
        cone: Option<(DVec3, f64, f64)>,
    },
}

impl ViewLight {
    /// The view-space form of a world-space light.
    pub fn from_world(light: &Light, view: &glam::DMat4) -> ViewLight {
        let intensity = light.intensity;
        match light.kind {
            LightKind::Directional(d) => ViewLight::Directional {
                dir: view.transform_vector3(d).normalize(),
                intensity,
            },
            LightKind::Point(p) => ViewLight::Point {
                pos: view.transform_point3(p),
                intensity,
                falloff: light.falloff,
                cone: None,
            },
            LightKind::Spot(s) => ViewLight::Point {
                pos: view.transform_point3(s.position),
                intensity,
                falloff: light.falloff,
                cone: Some((
                    view.transform_vector3(s.direction).normalize(),
                    s.angle_scale(),
                    s.angle_offset(),
                )),
            },
        }
    }

    /// The unit direction towards the light from view-space point `p` and the intensity that
    /// reaches `p` (a point light's falloff applied, and a spot light's cone); none where `p`
    /// is at a point or spot light (twin of light_at in shaders/include/shading.glsl).
    pub fn at(&self, p: DVec3) -> Option<(DVec3, DVec3)> {
        match *self {
            ViewLight::Directional { dir, intensity } => Some((dir, intensity)),
            ViewLight::Point {
                pos,
                intensity,
                falloff,
                cone,
            } => {
                let d = pos - p;
                let d2 = d.length_squared();
                // Guard (LIGHT_AT_POINT, as in the shader): no direction at the light.
                // (A NaN d^2 is refused too: the inputs' checks keep positions finite.)
                if d2.is_nan() || d2 <= MIN_LIGHT_DIRECTION2 {
                    return None;
                }
                // d times 1 / |d|, as glam normalises.
                let l = d * d2.sqrt().recip();
                let cone = cone.map_or(1.0, |(dir, scale, offset)| {
                    spot_attenuation(dir, -l, scale, offset)
                });
                Some((l, intensity * falloff.factor(d2) * cone))
            }
        }
    }
}

/// The nearest squared distance at which a point light has a direction (MIN_LIGHT_DIRECTION2
/// in shaders/include/shading.glsl).
pub const MIN_LIGHT_DIRECTION2: f64 = 1e-24;

/// I = Ia ka + sum Il (kd max(N.L,0) + ks max(N.H,0)^n), specular 0 where N.L <= 0.
/// `p` is the view-space point (eye at the origin), `n` the unit normal.
pub fn shade(p: DVec3, n: DVec3, m: &Material, ambient: DVec3, lights: &[ViewLight]) -> DVec3 {
    let v = (-p).normalize_or_zero();
    let mut color = ambient * m.ka;
    for l in lights {
        let Some((dir, intensity)) = l.at(p) else {
            continue;
        };
        let ndl = n.dot(dir);
        if ndl <= 0.0 {
            continue;
        }
        let lv = dir + v;
        let lv2 = lv.length_squared();
        // Guard (as in the shader): L + V = 0 leaves H undefined; no highlight.
        let spec = if lv2 > 1e-12 {
            let ndh = n.dot(lv / lv2.sqrt()).max(0.0);
            // Guard: 0^0 taken as 1 (shininess 0), as in the shader.
            if ndh > 0.0 {
                ndh.powf(m.shininess)
            } else if m.shininess == 0.0 {
                1.0
            } else {
                0.0
            }
        } else {
            0.0
        };
        color += intensity * (m.kd * ndl + m.ks * spec);
    }
    color
}

/// Geometric specular antialiasing, twin of `specaa_shininess` in shaders/include/shading.glsl:
/// alpha'^2 = min(2 / (n + 2) + min(sigma2 variance, kappa), 1), returned as the widened
/// shininess n' = 2 / alpha'^2 - 2 (the clamps as in the shader: SPECAA_KAPPA, SPECAA_ROUGHEST).
pub fn specaa_shininess(n: f64, variance: f64, sigma2: f64, kappa: f64) -> f64 {
    let alpha2 = (2.0 / (n + 2.0) + (sigma2 * variance).min(kappa)).min(1.0);
    2.0 / alpha2 - 2.0
}

/// The energy the widened lobe keeps, (n' + 2) / (n + 2): the ratio of the normalisations
/// 2 pi / (n + 2) of the lobe (N.H)^n (derived in shaders/include/shading.glsl). n >= 0
/// (scenes reject a negative shininess), so the denominator is at least 2.
pub fn specaa_energy(n: f64, widened: f64) -> f64 {
    (widened + 2.0) / (n + 2.0)
}

/// The material of formula (1) with the specaa lobe for a unit normal whose screen-space
/// variance is `variance`: shininess n', ks scaled by the energy ratio.
pub fn specaa_material(m: &Material, variance: f64, sigma2: f64, kappa: f64) -> Material {
    let widened = specaa_shininess(m.shininess, variance, sigma2, kappa);
    Material {
        ks: m.ks * specaa_energy(m.shininess, widened),
        shininess: widened,
        ..*m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specaa_keeps_the_lobe_energy() {
        // No variance: the lobe of (1) unchanged.
        assert_eq!(specaa_shininess(200.0, 0.0, 0.16, 0.18), 200.0);
        assert_eq!(specaa_energy(200.0, 200.0), 1.0);
        // A widened lobe: ks (N.H)^n' integrated against the projected measure equals the
        // original lobe's 2 pi / (n + 2), checked by quadrature over theta.
        for (n, var) in [(600.0, 0.01), (50.0, 0.5), (0.0, 1.0), (1e5, 0.002)] {
            let widened = specaa_shininess(n, var, 1.0 / (2.0 * std::f64::consts::PI), 0.18);
            assert!(widened < n || n == 0.0, "{n} {widened}");
            let lobe = |e: f64| {
                let steps = 200_000;
                (0..steps)
                    .map(|i| {
                        let th = (i as f64 + 0.5) / steps as f64 * std::f64::consts::FRAC_PI_2;
                        th.cos().powf(e) * th.cos() * th.sin()
                    })
                    .sum::<f64>()
                    * std::f64::consts::FRAC_PI_2
                    / steps as f64
                    * std::f64::consts::TAU
            };
            let kept = specaa_energy(n, widened) * lobe(widened);
            let original = lobe(n);
            assert!(
                (kept / original - 1.0).abs() < 1e-3,
                "n {n}: energy {kept} against {original}"
            );
        }
    }
}
