//! Formula (1), Blinn-Phong, in f64: the CPU twin of shaders/include/shading.glsl.
use glam::DVec3;

use crate::scene::{LightKind, Material};

/// A light in view space.
#[derive(Clone, Copy, Debug)]
pub enum ViewLight {
    Directional { dir: DVec3, intensity: DVec3 },
    Point { pos: DVec3, intensity: DVec3 },
}

impl ViewLight {
    pub fn from_world(kind: LightKind, intensity: DVec3, view: &glam::DMat4) -> ViewLight {
        match kind {
            LightKind::Directional(d) => ViewLight::Directional {
                dir: view.transform_vector3(d).normalize(),
                intensity,
            },
            LightKind::Point(p) => ViewLight::Point {
                pos: view.transform_point3(p),
                intensity,
            },
        }
    }
}

/// I = Ia ka + sum Il (kd max(N.L,0) + ks max(N.H,0)^n), specular 0 where N.L <= 0.
/// `p` is the view-space point (eye at the origin), `n` the unit normal.
pub fn shade(p: DVec3, n: DVec3, m: &Material, ambient: DVec3, lights: &[ViewLight]) -> DVec3 {
    let v = (-p).normalize_or_zero();
    let mut color = ambient * m.ka;
    for l in lights {
        let (dir, intensity) = match *l {
            ViewLight::Directional { dir, intensity } => (dir, intensity),
            ViewLight::Point { pos, intensity } => ((pos - p).normalize_or_zero(), intensity),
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
