//! The range of a scene's numbers within which the GPU's f32 arithmetic stays finite, derived
//! from the shaders' formulas, and the checks that refuse a scene beyond it before any GPU work
//! (`render::prepare`) and a frame beyond it before it is recorded (`FrameData::write`).
//! Being finite as f32 is not enough: the formulas square and cube lengths, so coordinates far
//! inside f32's range already overflow in them.
//!
//! **Lengths.** The footprint pipeline computes in eye-relative object space
//! (shaders/anisotropic.frag: each object's own coordinates, its origin moved to the eye), and
//! the largest power of a length it takes is the fourth:
//! - triangle_setup.comp: the plane's `n = (B - A) x (C - A)` and `|n|^2` (barycentric.glsl,
//!   `plane_gradients`), and the degenerate test's `|B - A|^2 |C - A|^2`: fourth powers of the
//!   edges, which are at most the object's extent D (its bounding sphere's diameter); the
//!   gradients `n x (A - C) / |n|^2` are cubes over fourth powers;
//! - the footprint (footprint.glsl): the Jacobian dP/ds is a length (the distance t times the
//!   pixel's ray derivative), its Gram matrix's entries a, b, c squares, and the anisotropy
//!   clamp's `(a - c)^2` and `b^2` fourth powers of the footprint's size, at most the distance
//!   R of the object's farthest point from the eye;
//! - the paper's barycentric form: `a^2 b^2`, fourth powers of a sample's distances to the
//!   corners (at most R + D); the walks' track `-c0 / cd` and `plane_barycentric` of the ray's
//!   points are ratios of lengths (walk.glsl).
//!
//! So every such length L must keep L^4 within f32's range (2^-126 to 2^128) with a margin for
//! the constant factors (sums of three products, `1e-10 *`, the enlarged triangle's 3x edges):
//! D and R are at most [`MAX_LENGTH`] = 2^30 (L^4 <= 2^120). At the other end a fourth power
//! below 2^-126 flushes to zero (llvmpipe flushes denormals): every triangle then reads as
//! having no plane and the footprint as a point, a wrong image without a NaN. The footprint's
//! size is the distance times the pixel's angle (about 2^-9 at 512 pixels), so the extent is at
//! least [`MIN_EXTENT`] = 2^-20. Measured before these checks (at dce2a73; a square of
//! half-width h scaled to unit size by its object's `scale`, seen from 3.2 units at 64 x 48,
//! `--mode aniso` against the unit square's image): within 1e-7 for extents from 2.8e-8 to
//! 2.8e9; 8.9e-4 off at 2.8e-9; 0.07 off at 2.8e-10 and at 2.8e10; NaN pixels at 2.8e-19 and
//! from 2.8e15. At the bounds every mode is within 1.2e-7 of its f64 twin (docs/stability.md,
//! "coordinate range").
//!
//! **View-space distances.** Shading (shading.glsl) squares view-space vectors: `V =
//! normalize(-P)` and a point light's `d = light - P`, `d . d`. The object's farthest point and
//! each point light are at most [`MAX_VIEW_DISTANCE`] = 2^60 from the eye (d^2 <= 2^122).
//!
//! **Radiance.** The largest value formula (1) can give a pixel is `ambient * ka + sum over
//! lights of intensity * falloff * (kd + ks)` (the falloff at most 10^4, at
//! `MIN_LIGHT_DISTANCE`; the specular factor, the widened lobe's energy and a texture's albedo
//! at most 1). The passes after shading sum such values (K = 64 footprint samples, SSAA's 8 x 8,
//! the deferred resolve) and TAA squares them (the variance box's second moment over nine
//! pixels, taa.comp): the bound is at most [`MAX_RADIANCE`] = 2^60 (9 x 2^120 < 2^128).
use std::cmp::Ordering::{Equal, Less};

use glam::{DMat4, DVec3};

use super::{Falloff, Light, LightKind, Material, MIN_LIGHT_DISTANCE};

/// The longest length in eye-relative object space: an object's extent and the distance of its
/// farthest point from the eye, in its own coordinates (the module's derivation: fourth powers
/// stay below 2^120).
pub const MAX_LENGTH: f64 = (1u64 << 30) as f64;

/// The smallest extent of an object in its own coordinates (the module's derivation: the
/// footprint's fourth powers stay above f32's smallest normal number).
pub const MIN_EXTENT: f64 = 1.0 / (1u64 << 20) as f64;

/// The farthest an object's point or a point light may be from the eye (view space).
pub const MAX_VIEW_DISTANCE: f64 = (1u64 << 60) as f64;

/// The largest radiance formula (1) may reach at a pixel.
pub const MAX_RADIANCE: f64 = (1u64 << 60) as f64;

/// A sphere holding every point of `positions`: the centre of their box, and the largest
/// distance from it (an empty list: the origin and 0).
pub fn bounding_sphere(positions: &[DVec3]) -> (DVec3, f64) {
    if positions.is_empty() {
        return (DVec3::ZERO, 0.0);
    }
    let lo = positions
        .iter()
        .fold(DVec3::splat(f64::MAX), |a, &p| a.min(p));
    let hi = positions
        .iter()
        .fold(DVec3::splat(f64::MIN), |a, &p| a.max(p));
    let centre = (lo + hi) * 0.5;
    let radius = positions
        .iter()
        .map(|p| p.distance(centre))
        .fold(0.0, f64::max);
    (centre, radius)
}

/// A number for a sentence: three significant digits.
fn num(x: f64) -> String {
    format!("{x:.3e}")
}

/// Check one object, its object-space bounding sphere `(centre, radius)` placed by `transform`
/// (object to world) and seen from `eye` (world): its extent, and its farthest point's
/// distance from the eye in its own coordinates and in view space. `Err` says what is out of
/// range, in a sentence that begins with the object's extent or distance (the caller names the
/// object).
pub(crate) fn check_object(
    (centre, radius): (DVec3, f64),
    transform: &DMat4,
    eye: DVec3,
) -> Result<(), String> {
    let extent = 2.0 * radius;
    if extent > MAX_LENGTH {
        return Err(format!(
            "its extent in its own coordinates (its mesh's bounding sphere's diameter, before \
             the object's scale) is {}, beyond 2^30 = {}, where the footprint pipeline's f32 \
             arithmetic overflows (it takes fourth powers of lengths, e.g. a triangle's |n|^2); \
             give the mesh smaller coordinates and the object a larger scale",
            num(extent),
            num(MAX_LENGTH)
        ));
    }
    // An object of one point (extent 0) is not refused here: its triangles have no plane,
    // which the shaders' ZERO_AREA guard handles as for any degenerate triangle.
    if extent > 0.0 && extent < MIN_EXTENT {
        return Err(format!(
            "its extent in its own coordinates (its mesh's bounding sphere's diameter, before \
             the object's scale) is {}, below 2^-20 = {}, where the fourth powers of lengths \
             the footprint pipeline takes underflow f32 (every triangle would read as having \
             no plane); give the mesh larger coordinates and the object a smaller scale",
            num(extent),
            num(MIN_EXTENT)
        ));
    }
    // The transform is a similarity in a scene file (rotation, uniform scale, translation);
    // for any other the axes' longest and shortest lengths bound how far a world distance
    // is in object units.
    let axes =
        [transform.x_axis, transform.y_axis, transform.z_axis].map(|a| a.truncate().length());
    let (shortest, longest) = (
        axes.iter().copied().fold(f64::MAX, f64::min),
        axes.iter().copied().fold(0.0, f64::max),
    );
    let world = eye.distance(transform.transform_point3(centre)) + radius * longest;
    if world > MAX_VIEW_DISTANCE {
        return Err(format!(
            "its farthest point is {} from the eye, beyond 2^60 = {}, where shading's squared \
             view-space distances overflow f32; move the camera nearer",
            num(world),
            num(MAX_VIEW_DISTANCE)
        ));
    }
    // Guard: a transform with a zero axis (FrameInputs and the scene files refuse singular
    // ones) would make the distance infinite; it is refused as out of range, not divided by.
    let own = if shortest > 0.0 {
        world / shortest
    } else {
        f64::INFINITY
    };
    if own > MAX_LENGTH {
        return Err(format!(
            "its farthest point is {} from the eye in its own coordinates (the distance over \
             the object's scale), beyond 2^30 = {}, where the footprint pipeline's f32 \
             arithmetic overflows (fourth powers of lengths); move the camera nearer, or give \
             the mesh larger coordinates and the object a smaller scale",
            num(own),
            num(MAX_LENGTH)
        ));
    }
    Ok(())
}

/// The factor a light's falloff can reach: 1 without one, the inverse-square's at
/// `MIN_LIGHT_DISTANCE` (10^4) with one (its window is at most 1).
fn largest_falloff(l: &Light) -> f64 {
    match l.falloff {
        Falloff::None => 1.0,
        Falloff::InverseSquare { .. } => 1.0 / (MIN_LIGHT_DISTANCE * MIN_LIGHT_DISTANCE),
    }
}

/// Check the lights seen from `eye`: each point light within [`MAX_VIEW_DISTANCE`]. `Err`
/// names the light by its index.
pub(crate) fn check_lights(lights: &[Light], eye: DVec3) -> Result<(), String> {
    for (i, l) in lights.iter().enumerate() {
        if let Some(p) = l.position() {
            let d = p.distance(eye);
            let kind = if matches!(l.kind, LightKind::Spot(_)) {
                "spot"
            } else {
                "point"
            };
            if d > MAX_VIEW_DISTANCE {
                return Err(format!(
                    "lights[{i}] (a {kind} light) is {} from the eye, beyond 2^60 = {}, where \
                     shading's squared distances to it overflow f32",
                    num(d),
                    num(MAX_VIEW_DISTANCE)
                ));
            }
        }
    }
    Ok(())
}

/// The lights' intensities at their largest falloffs, summed per channel.
fn largest_light(lights: &[Light]) -> DVec3 {
    lights
        .iter()
        .map(|l| l.intensity * largest_falloff(l))
        .sum()
}

/// Check that no object's radiance can pass [`MAX_RADIANCE`]: `materials` gives each object's
/// name and material. `Err` names the object whose bound is the largest, and the bound.
pub(crate) fn check_radiance<'a>(
    ambient: DVec3,
    lights: &[Light],
    materials: impl Iterator<Item = (&'a str, Material)>,
) -> Result<(), String> {
    // The lights summed once (a frame checks every object).
    let lit = largest_light(lights);
    let worst = materials
        .map(|(name, m)| (name, (ambient * m.ka + lit * (m.kd + m.ks)).max_element()))
        .fold(None::<(&str, f64)>, |w, (name, b)| match w {
            // NaN cannot arise (every term is finite and not negative), but a NaN bound is
            // kept as the worst, so that it is refused rather than compared away.
            Some((_, wb)) if !(b > wb || b.is_nan()) => w,
            _ => Some((name, b)),
        });
    match worst {
        // A NaN bound is refused too (it is not at most the bound).
        Some((name, b)) if !matches!(b.partial_cmp(&MAX_RADIANCE), Some(Less | Equal)) => {
            Err(format!(
                "the object '{name}' can reach radiance {} (the ambient light times ka, plus the \
             lights' intensities times their largest falloff times kd + ks, summed), beyond \
             2^60 = {}, where the sums and squares of radiance that the averages and TAA take \
             overflow f32; lower the lights' intensities or the material's terms",
                num(b),
                num(MAX_RADIANCE)
            ))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn material(k: f64) -> Material {
        Material {
            ka: DVec3::splat(k),
            kd: DVec3::splat(k),
            ks: DVec3::splat(k),
            shininess: 10.0,
            double_sided: true,
        }
    }

    #[test]
    fn lengths_are_refused_just_outside_the_bounds_and_kept_just_inside() {
        let eye = DVec3::new(0.0, 0.0, 3.0);
        let one = DMat4::IDENTITY;
        // The extent is the diameter: radius MAX_LENGTH / 2 is at the bound. Seen from inside
        // its sphere (the farthest point then within MAX_LENGTH of the eye too).
        let r = MAX_LENGTH / 2.0;
        let scaled = DMat4::from_scale(DVec3::splat(1.0 / MAX_LENGTH));
        let near = DVec3::new(0.0, 0.0, 0.25);
        assert!(check_object((DVec3::ZERO, r * 0.999), &scaled, near).is_ok());
        let e = check_object((DVec3::ZERO, r * 1.001), &scaled, near).unwrap_err();
        assert!(e.contains("extent") && e.contains("beyond 2^30"), "{e}");
        let small = MIN_EXTENT / 2.0;
        assert!(check_object((DVec3::ZERO, small * 1.001), &one, eye).is_ok());
        let e = check_object((DVec3::ZERO, small * 0.999), &one, eye).unwrap_err();
        assert!(e.contains("below 2^-20"), "{e}");
        // A single point is a degenerate mesh, not an out-of-range one.
        assert!(check_object((DVec3::ZERO, 0.0), &one, eye).is_ok());
        // The eye far in the object's own units: a unit mesh scaled down by 2^31 seen from 3
        // units away is 3 * 2^31 of its units away.
        let tiny = DMat4::from_scale(DVec3::splat(1.0 / (1u64 << 31) as f64));
        let e = check_object((DVec3::ZERO, 1.0), &tiny, eye).unwrap_err();
        assert!(
            e.contains("in its own coordinates") && e.contains("nearer"),
            "{e}"
        );
        // Far in view space.
        let far = DMat4::from_translation(DVec3::new(MAX_VIEW_DISTANCE * 2.0, 0.0, 0.0))
            * DMat4::from_scale(DVec3::splat(MAX_VIEW_DISTANCE));
        let e = check_object((DVec3::ZERO, 0.5), &far, eye).unwrap_err();
        assert!(e.contains("beyond 2^60"), "{e}");
        // A zero axis (not invertible): out of range, not a division by zero.
        let flat = DMat4::from_scale(DVec3::new(1.0, 1.0, 0.0));
        assert!(check_object((DVec3::ZERO, 1.0), &flat, eye).is_err());
    }

    #[test]
    fn radiance_is_refused_where_the_sum_of_the_lights_passes_the_bound() {
        let half = MAX_RADIANCE / 2.0;
        let light = |i: f64| Light::directional(DVec3::Z, DVec3::splat(i));
        // Each light alone within the bound, the two together beyond it (kd + ks = 1).
        let m = material(0.5);
        let lights = [light(half * 1.01), light(half * 1.01)];
        assert!(check_radiance(DVec3::ZERO, &lights[..1], [("o", m)].into_iter()).is_ok());
        let e = check_radiance(DVec3::ZERO, &lights, [("o", m)].into_iter()).unwrap_err();
        assert!(e.contains("'o'") && e.contains("beyond 2^60"), "{e}");
        // A point light's falloff counts at its largest, 10^4.
        let point = Light::point(
            DVec3::ZERO,
            DVec3::splat(MAX_RADIANCE * 2e-4),
            Falloff::InverseSquare { range: None },
        );
        assert!(check_radiance(DVec3::ZERO, &[point], [("o", m)].into_iter()).is_err());
        let point = Light {
            intensity: DVec3::splat(MAX_RADIANCE * 0.5e-4),
            ..point
        };
        assert!(check_radiance(DVec3::ZERO, &[point], [("o", m)].into_iter()).is_ok());
        // The ambient term counts too, and the worst of several objects is named.
        let e = check_radiance(
            DVec3::splat(MAX_RADIANCE),
            &[],
            [("dim", material(0.5)), ("bright", material(2.0))].into_iter(),
        )
        .unwrap_err();
        assert!(e.contains("'bright'"), "{e}");
        // Lights beyond 2^60 from the eye.
        let far = Light::point(
            DVec3::new(MAX_VIEW_DISTANCE * 1.01, 0.0, 0.0),
            DVec3::ONE,
            Falloff::None,
        );
        assert!(check_lights(&[far], DVec3::ZERO)
            .unwrap_err()
            .contains("lights[0]"));
        assert!(check_lights(&[far], DVec3::new(1e17, 0.0, 0.0)).is_ok());
    }
}
