//! The pixel's footprint on the triangle's plane, in f64 (twin of
//! shaders/include/footprint.glsl). A screen point s (pixels) sees the plane point
//! P(s) = t(s) d(s) with d(s) the view-space ray and t = (nh.A) / (nh.d).
use glam::{DVec2, DVec3};

/// The image and its view-space ray scale: a ray through pixel position s is
/// (sx (2 s.x / w - 1), -sy (2 s.y / h - 1), -1).
#[derive(Clone, Copy, Debug)]
pub struct Screen {
    /// Image width in pixels.
    pub width: f64,
    /// Image height in pixels.
    pub height: f64,
    /// Horizontal ray scale: tan(fov / 2) times the aspect ratio.
    pub sx: f64,
    /// Vertical ray scale: tan(fov / 2).
    pub sy: f64,
}

impl Screen {
    /// The screen of `camera` on an image of `width` x `height` pixels.
    pub fn of(camera: &crate::scene::Camera, width: u32, height: u32) -> Screen {
        let (sx, sy) = camera.ray_scale(width, height);
        Screen {
            width: width as f64,
            height: height as f64,
            sx,
            sy,
        }
    }

    /// The view-space ray (not normalised) through pixel position `s`.
    pub fn ray(&self, s: DVec2) -> DVec3 {
        DVec3::new(
            self.sx * (2.0 * s.x / self.width - 1.0),
            -self.sy * (2.0 * s.y / self.height - 1.0),
            -1.0,
        )
    }
}

/// Exact back-projection of screen point `s` onto the plane through `a` with unit normal
/// `nh`. Guards as in the shader: a ray (nearly) parallel to the plane, or one that meets it
/// behind the eye or beyond 1e30, gives `None` (the sample is dropped).
pub fn backproject(screen: &Screen, s: DVec2, a: DVec3, nh: DVec3) -> Option<DVec3> {
    backproject_ray(screen.ray(s), a, nh)
}

/// The same for a ray from the eye (the origin) with direction `d` (footprint.glsl's
/// backproject_ray): PARALLEL_RAY below 1e-7 rad, RAY_RANGE behind the eye or beyond 1e30.
pub fn backproject_ray(d: DVec3, a: DVec3, nh: DVec3) -> Option<DVec3> {
    let nd = nh.dot(d);
    if nd.abs() < 1e-7 * d.length() {
        return None;
    }
    let t = nh.dot(a) / nd;
    if t.is_nan() || t <= 0.0 || t > 1e30 {
        return None;
    }
    Some(d * t)
}

/// dP/ds at the pixel centre s0 with plane point p0: columns d/dx, d/dy.
pub fn plane_jacobian(screen: &Screen, s0: DVec2, p0: DVec3, nh: DVec3) -> [DVec3; 2] {
    let d = screen.ray(s0);
    let t = -p0.z;
    let ddx = DVec3::new(2.0 * screen.sx / screen.width, 0.0, 0.0);
    let ddy = DVec3::new(0.0, -2.0 * screen.sy / screen.height, 0.0);
    let nd = nh.dot(d);
    // Guard EDGE_ON_PLANE (as in the shader, where f32 cannot resolve the angle): a plane seen
    // within 1e-7 rad of edge-on gets a zero Jacobian, every sample on the centre.
    if nd.abs() < 1e-7 * d.length() {
        return [DVec3::ZERO; 2];
    }
    [
        (ddx - d * (nh.dot(ddx) / nd)) * t,
        (ddy - d * (nh.dot(ddy) / nd)) * t,
    ]
}

/// dc/ds (columns d/dx, d/dy; components c1, c2, c3): c_i has gradient n x (Pk - Pj) / |n|^2.
pub fn barycentric_jacobian(dp: [DVec3; 2], a: DVec3, b: DVec3, c: DVec3) -> [DVec3; 2] {
    let n = (b - a).cross(c - a);
    let inv = 1.0 / n.length_squared();
    let g = [
        n.cross(c - b) * inv,
        n.cross(a - c) * inv,
        n.cross(b - a) * inv,
    ];
    dp.map(|col| DVec3::new(g[0].dot(col), g[1].dot(col), g[2].dot(col)))
}

/// The anisotropy clamp (twin of the shader's): where the axes' ratio of dP/ds exceeds
/// `max_aniso`, offsets are shrunk by `s` along the screen direction `v` that maps to the
/// major axis, so that the ratio becomes `max_aniso`. Returns (s, v); s = 1 means no clamp.
pub fn anisotropy_clamp(dp: [DVec3; 2], max_aniso: f64) -> (f64, DVec2) {
    let (a, b, c) = (dp[0].dot(dp[0]), dp[0].dot(dp[1]), dp[1].dot(dp[1]));
    // As in the shader: the major semi-axis squared, l1, from the Gram matrix; the product of
    // the semi-axes from the parallelogram's area (no cancellation).
    let l1 = 0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let area = dp[0].cross(dp[1]).length();
    if l1 <= max_aniso * area || l1.is_nan() {
        return (1.0, DVec2::X);
    }
    // Guard MAJOR_AXIS (as in the shader): of the two forms of the major eigenvector, the
    // longer (the other cancels near the y axis, and is 0 with axes along x and y).
    let (v1, v2) = (DVec2::new(l1 - c, b), DVec2::new(b, l1 - a));
    let v = if v2.length_squared() > v1.length_squared() {
        v2
    } else {
        v1
    }
    .normalize();
    (max_aniso * area / l1, v)
}

/// An offset with the clamp applied.
pub fn clamp_offset(off: DVec2, (s, v): (f64, DVec2)) -> DVec2 {
    off - v * ((1.0 - s) * v.dot(off))
}

/// The footprint ellipse's semi-axes (pixels of radius r -> plane units): the singular
/// values of dP/ds times r. Their ratio is the footprint's anisotropy.
pub fn ellipse_axes(dp: [DVec3; 2], r: f64) -> (f64, f64) {
    let (a, b, c) = (dp[0].dot(dp[0]), dp[0].dot(dp[1]), dp[1].dot(dp[1]));
    let mean = 0.5 * (a + c);
    let dev = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    ((mean + dev).sqrt() * r, (mean - dev).max(0.0).sqrt() * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::barycentric;

    fn screen() -> Screen {
        Screen {
            width: 64.0,
            height: 48.0,
            sx: 0.55,
            sy: 0.41,
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_of_exact_backprojection() {
        let sc = screen();
        let (a, b, c) = (
            DVec3::new(-1.0, -0.5, -2.0),
            DVec3::new(1.5, -0.4, -4.0),
            DVec3::new(0.2, 1.0, -3.0),
        );
        let nh = (b - a).cross(c - a).normalize();
        let s0 = DVec2::new(30.5, 20.5);
        let p0 = backproject(&sc, s0, a, nh).unwrap();
        let dp = plane_jacobian(&sc, s0, p0, nh);
        let dc = barycentric_jacobian(dp, a, b, c);
        let h = 1e-4;
        for (k, e) in [DVec2::X, DVec2::Y].into_iter().enumerate() {
            let pp = backproject(&sc, s0 + e * h, a, nh).unwrap();
            let pm = backproject(&sc, s0 - e * h, a, nh).unwrap();
            let fd = (pp - pm) / (2.0 * h);
            assert!((fd - dp[k]).length() < 1e-7 * fd.length().max(1.0));
            let cfd =
                (barycentric::signed(pp, a, b, c) - barycentric::signed(pm, a, b, c)) / (2.0 * h);
            assert!((cfd - dc[k]).length() < 1e-7, "{cfd:?} vs {:?}", dc[k]);
            // The coordinates sum to 1, so their derivatives sum to 0.
            assert!(dc[k].element_sum().abs() < 1e-12);
        }
    }

    #[test]
    fn backprojection_guards_drop_rays_that_miss() {
        let sc = screen();
        // A plane seen exactly edge-on: every ray runs inside it or parallel.
        let a = DVec3::new(0.0, -1.0, -2.0);
        assert!(backproject(&sc, DVec2::new(32.0, 40.0), a, DVec3::Y).is_some());
        // A ray pointing above the horizon of the floor plane y = -1 never meets it (t < 0).
        assert!(backproject(&sc, DVec2::new(32.0, 1.0), a, DVec3::Y).is_none());
        // Parallel: plane x = 0 and a ray in it.
        assert!(backproject(
            &sc,
            DVec2::new(32.0, 10.0),
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::X
        )
        .is_none());
    }

    #[test]
    fn clamp_limits_the_ratio_of_the_axes() {
        let sc = screen();
        let a = DVec3::new(0.0, -1.0, -2.0);
        let s0 = DVec2::new(32.0, 24.6);
        let p0 = backproject(&sc, s0, a, DVec3::Y).unwrap();
        let dp = plane_jacobian(&sc, s0, p0, DVec3::Y);
        let (major, minor) = ellipse_axes(dp, 1.0);
        assert!(major / minor > 50.0, "{major} {minor}");
        let clamp = anisotropy_clamp(dp, 16.0);
        assert!(clamp.0 < 1.0);
        // The clamped map: dP applied to clamped offsets.
        let m = |off: DVec2| {
            let o = clamp_offset(off, clamp);
            dp[0] * o.x + dp[1] * o.y
        };
        let clamped = [m(DVec2::X), m(DVec2::Y)];
        let (cmaj, cmin) = ellipse_axes(clamped, 1.0);
        assert!((cmaj / cmin - 16.0).abs() < 1e-6 * 16.0, "{}", cmaj / cmin);
        assert!((cmin - minor).abs() < 1e-9 * minor.max(1e-12));
        // No clamp below the limit.
        assert_eq!(anisotropy_clamp(dp, 1e6).0, 1.0);
    }

    #[test]
    fn axes_of_a_grazing_footprint_are_elongated() {
        let sc = screen();
        let a = DVec3::new(0.0, -1.0, -2.0);
        let s0 = DVec2::new(32.0, 25.0);
        let p0 = backproject(&sc, s0, a, DVec3::Y).unwrap();
        let (major, minor) = ellipse_axes(plane_jacobian(&sc, s0, p0, DVec3::Y), 1.0);
        assert!(major / minor > 10.0, "{major} {minor}");
    }
}
