//! The adaptive sample count (`--samples auto`), in f64; the twin of
//! shaders/include/adaptive.glsl. From the pixel centre's data: how far the normal turns over
//! the footprint, how much shading (1) can vary for that, and the smallest power of two K
//! whose estimated error (that range over K) is within the tolerance.
use glam::DVec3;

use super::shading::ViewLight;
use crate::scene::Material;

/// The cosines of the ends of [theta - delta, theta + delta] clipped to [0, pi], from
/// x = cos theta and (cos delta, sin delta): cos(theta -+ delta) = x cos delta +- sin theta
/// sin delta, 1 where theta <= delta and -1 where theta + delta >= pi. The shader's form (no
/// acos or cos).
pub fn cone_ends(x: f64, (cd, sd): (f64, f64)) -> (f64, f64) {
    let st = (1.0 - x * x).max(0.0).sqrt();
    let lo = if x >= cd { 1.0 } else { x * cd + st * sd };
    let hi = if x <= -cd { -1.0 } else { x * cd - st * sd };
    (lo, hi)
}

/// The range of max(cos t, 0)^p for t between a cone's ends (their cosines, from
/// [`cone_ends`]); 0 where cos <= 0, so p = 0 is a constant 1 in front of the surface.
pub fn lobe_range((lo, hi): (f64, f64), p: f64) -> f64 {
    let f = |c: f64| if c > 0.0 { c.powf(p) } else { 0.0 };
    f(lo) - f(hi)
}

/// The range of a spot light's cone factor clamp(x, 0, 1)^2 over a footprint within `reach`
/// of the lit point, for the light at distance `dist` in unit direction `l` (towards it) with
/// its cone `(dir, scale, offset)`: x moves by at most scale * reach / dist either way (the
/// angle the footprint spans seen from the light). Twin of spot_range in
/// shaders/include/adaptive.glsl.
pub fn spot_range((dir, scale, offset): (DVec3, f64, f64), l: DVec3, dist: f64, reach: f64) -> f64 {
    let x = dir.dot(-l) * scale + offset;
    // No guard on dist, as in the shader: the caller's light is lit (ViewLight::at), so
    // dist^2 > MIN_LIGHT_DIRECTION2 and dx is finite; the clamps bound the range by 1.
    let dx = scale * reach / dist;
    let (lo, hi) = ((x - dx).clamp(0.0, 1.0), (x + dx).clamp(0.0, 1.0));
    hi * hi - lo * lo
}

/// How far formula (1) can vary (the largest channel) at view-space point `p` for unit
/// normals within the angle delta of `n`, given as `cos_delta` (the smallest cosine between
/// `n` and the normals at the ends of the footprint's axes), over a footprint within `reach`
/// of `p`: the diffuse and specular lobes' ranges per light, and for a spot light its cone
/// factor's range over the footprint ([`spot_range`]) times kd + ks and the falloff at `p`.
pub fn shading_range(
    p: DVec3,
    n: DVec3,
    cos_delta: f64,
    reach: f64,
    m: &Material,
    lights: &[ViewLight],
) -> f64 {
    let v = (-p).normalize_or_zero();
    let cd = cos_delta.clamp(-1.0, 1.0);
    let cone = (cd, (1.0 - cd * cd).sqrt());
    let mut range = 0.0;
    for l in lights {
        let Some((dir, intensity)) = l.at(p) else {
            continue;
        };
        let ends_l = cone_ends(n.dot(dir).clamp(-1.0, 1.0), cone);
        range += (m.kd * intensity).max_element() * lobe_range(ends_l, 1.0);
        let lv = dir + v;
        // No highlight where the light is behind the whole cone (the nearer end's cosine is
        // not positive), or opposite the eye.
        if ends_l.0 > 0.0 && lv.length_squared() > 1e-12 {
            let ends_h = cone_ends(n.dot(lv.normalize()).clamp(-1.0, 1.0), cone);
            range += (m.ks * intensity).max_element() * lobe_range(ends_h, m.shininess);
        }
        if let ViewLight::Point {
            pos,
            intensity,
            falloff,
            cone: Some(cone),
        } = *l
        {
            let d2 = (pos - p).length_squared();
            let lit = ((m.kd + m.ks) * intensity * falloff.factor(d2)).max_element();
            range += lit * spot_range(cone, dir, d2.sqrt(), reach);
        }
    }
    range
}

/// The smallest power of two K in 1..=max_k with range / K within `tolerance`.
pub fn adaptive_samples(range: f64, tolerance: f64, max_k: u32) -> u32 {
    if range.is_nan() {
        return max_k;
    }
    let mut k = 1;
    while k < max_k && k as f64 * tolerance < range {
        k *= 2;
    }
    k.min(max_k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn material(ks: f64, n: f64) -> Material {
        Material {
            ka: DVec3::splat(0.1),
            kd: DVec3::splat(0.5),
            ks: DVec3::splat(ks),
            shininess: n,
            double_sided: true,
        }
    }

    #[test]
    fn a_normal_that_does_not_turn_needs_one_sample() {
        let lights = [ViewLight::Directional {
            dir: DVec3::new(0.3, 0.9, 0.3).normalize(),
            intensity: DVec3::ONE,
        }];
        let r = shading_range(
            DVec3::new(0.0, 0.0, -3.0),
            DVec3::Y,
            1.0,
            0.01,
            &material(0.8, 200.0),
            &lights,
        );
        assert_eq!(r, 0.0);
        assert_eq!(adaptive_samples(r, 1e-3, 64), 1);
    }

    #[test]
    fn a_spot_lights_edge_in_the_footprint_needs_samples_where_a_flat_normal_needs_none() {
        // A flat plane y = 0 (view space here) under a spot 1 above it pointing down, with a
        // hard edge at 20-21 degrees: the point on the edge, one well inside, one well outside.
        let spot = crate::scene::Spot {
            position: DVec3::Y,
            direction: DVec3::NEG_Y,
            inner_cone_deg: 20.0,
            outer_cone_deg: 21.0,
        };
        let light = ViewLight::from_world(
            &crate::scene::Light::spot(spot, DVec3::ONE, crate::scene::Falloff::None),
            &glam::DMat4::IDENTITY,
        );
        let m = material(0.5, 50.0);
        let at = |deg: f64, reach: f64| {
            let p = DVec3::new(deg.to_radians().tan(), 0.0, 0.0);
            shading_range(p, DVec3::Y, 1.0, reach, &m, &[light])
        };
        // The edge within a footprint of 0.01: the whole of kd + ks (the factor from 0 to 1).
        assert!((at(20.5, 0.01) - 1.0).abs() < 1e-9, "{}", at(20.5, 0.01));
        assert_eq!(adaptive_samples(at(20.5, 0.01), 0.04, 16), 16);
        // Inside and outside, away from the edge by more than the footprint: nothing varies.
        assert_eq!(at(10.0, 0.01), 0.0);
        assert_eq!(at(30.0, 0.01), 0.0);
        // A footprint of no size sees no edge; the nearest lit distance (1e-12) keeps the
        // range within [0, 1].
        assert_eq!(at(20.5, 0.0), 0.0);
        let cone = (DVec3::NEG_Y, spot.angle_scale(), spot.angle_offset());
        let r = spot_range(cone, DVec3::Y, 1e-12, 0.5);
        assert!(r.is_finite() && (0.0..=1.0).contains(&r), "{r}");
    }

    #[test]
    fn a_highlight_in_the_cone_needs_more_samples_than_none() {
        // The half vector 2 degrees off the centre normal; the cone 3 degrees wide.
        let p = DVec3::new(0.0, 0.0, -3.0);
        let n = DVec3::Z;
        let h_off = 2f64.to_radians();
        let l = DVec3::new(2.0 * h_off.sin(), 0.0, 1.0).normalize();
        let lights = [ViewLight::Directional {
            dir: l,
            intensity: DVec3::ONE,
        }];
        let cone = 3f64.to_radians().cos();
        let near = shading_range(p, n, cone, 0.01, &material(0.8, 800.0), &lights);
        let none = shading_range(p, n, cone, 0.01, &material(0.0, 800.0), &lights);
        assert!(near > 0.5, "{near}");
        assert!(none < 0.01, "{none}");
        assert!(adaptive_samples(near, 0.02, 64) > adaptive_samples(none, 0.02, 64));
        assert_eq!(adaptive_samples(near, 0.02, 16), 16);
    }

    #[test]
    fn the_lobe_range_is_that_of_the_clipped_cosine_power() {
        let ends = |theta: f64, delta: f64| cone_ends(theta.cos(), (delta.cos(), delta.sin()));
        let close = |a: f64, b: f64| (a - b).abs() < 1e-15;
        assert!(close(
            lobe_range(ends(0.3, 0.1), 1.0),
            0.2f64.cos() - 0.4f64.cos()
        ));
        // The cone's ends as cos(theta -+ delta), clipped to [0, pi], over a grid of angles.
        for i in 0..=40 {
            for j in 0..=20 {
                let (theta, delta) = (i as f64 * PI / 40.0, j as f64 * PI / 20.0);
                let (lo, hi) = ends(theta, delta);
                assert!(
                    (lo - (theta - delta).max(0.0).cos()).abs() < 1e-12,
                    "{theta} {delta}"
                );
                assert!(
                    (hi - (theta + delta).min(PI).cos()).abs() < 1e-12,
                    "{theta} {delta}"
                );
            }
        }
        // Straddling the horizon: the part behind counts as 0.
        assert!(close(lobe_range(ends(1.5, 0.2), 1.0), 1.3f64.cos()));
        // p = 0: constant in front, no 0^0.
        assert_eq!(lobe_range(ends(0.5, 0.1), 0.0), 0.0);
        assert!(adaptive_samples(f64::NAN, 0.1, 32) == 32);
    }
}
