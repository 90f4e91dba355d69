//! Lights: directional, point and spot (KHR_lights_punctual's), and how a point or spot
//! light's intensity falls off with distance. The shaders' twin is light_at in
//! shaders/include/shading.glsl.
use glam::DVec3;

/// The nearest distance at which a point light's inverse-square falloff is evaluated (scene
/// units): nearer points, the light's own position included, are lit as at this distance, so
/// that 1 / d^2 stays finite (at most 10^4 times the intensity). Mirrors MIN_LIGHT_DISTANCE
/// in shaders/include/shading.glsl.
pub const MIN_LIGHT_DISTANCE: f64 = 1e-2;

#[derive(Clone, Copy, Debug)]
/// A light's kind and where it is.
pub enum LightKind {
    /// Unit direction from the surface towards the light (world space).
    Directional(DVec3),
    /// World-space position (its falloff is the light's).
    Point(DVec3),
    /// A point light that shines in a cone (KHR_lights_punctual's spot light): its falloff is
    /// the light's, times the cone's angular attenuation ([`Spot::attenuation`]).
    Spot(Spot),
}

/// The smallest cos(inner) - cos(outer) a spot light's angular scale divides by:
/// KHR_lights_punctual's own bound (its implementation note's `max(0.001, ...)`).
pub const SPOT_MIN_COS_GAP: f64 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq)]
/// A spot light's place and cone, as KHR_lights_punctual defines them: full intensity within
/// `inner_cone_deg` of `direction`, none beyond `outer_cone_deg`, and between them the square
/// of a ramp linear in the cosine of the angle ([`Spot::attenuation`]).
pub struct Spot {
    /// World-space position.
    pub position: DVec3,
    /// Where the cone points: a unit world-space direction from the light (glTF's node -z).
    /// (A directional light's `direction` points the other way, towards the light.)
    pub direction: DVec3,
    /// The inner cone's half-angle in degrees (as the scene files' `inner_cone_deg`; glTF's
    /// are radians), at least 0 and below `outer_cone_deg`.
    pub inner_cone_deg: f64,
    /// The outer cone's half-angle in degrees, above `inner_cone_deg` and at most 90.
    pub outer_cone_deg: f64,
}

impl Spot {
    /// Check the cone as KHR_lights_punctual bounds it: 0 <= inner < outer <= 90 degrees
    /// (a NaN fails every bound). `Err` names the field that fails, as the scene files' key
    /// (`inner_cone_deg`, `outer_cone_deg`), and says why: the one place the bounds are
    /// written (scene files, `FrameInputs`, glTF lights).
    pub fn check_cone(&self) -> Result<(), (&'static str, String)> {
        let (inner, outer) = (self.inner_cone_deg, self.outer_cone_deg);
        if !(outer > 0.0 && outer <= 90.0) {
            Err((
                "outer_cone_deg",
                format!("must be in (0, 90] degrees, got {outer}"),
            ))
        } else if !(inner >= 0.0 && inner < outer) {
            Err((
                "inner_cone_deg",
                format!(
                    "must be at least 0 and below outer_cone_deg ({outer} degrees), got {inner}"
                ),
            ))
        } else {
            Ok(())
        }
    }

    /// KHR_lights_punctual's `lightAngleScale`, 1 / max(1e-3, cos(inner) - cos(outer)).
    pub fn angle_scale(&self) -> f64 {
        // Guard (SPOT_CONE): inner -> outer (allowed: only inner < outer is asked) makes the
        // ramp's width cos(inner) - cos(outer) -> 0 and its scale 1 / 0; the specification's
        // bound keeps the scale at most 1000, a ramp 1e-3 wide in the cosine: a hard edge.
        let cos = |deg: f64| deg.to_radians().cos();
        1.0 / (cos(self.inner_cone_deg) - cos(self.outer_cone_deg)).max(SPOT_MIN_COS_GAP)
    }

    /// KHR_lights_punctual's `lightAngleOffset`, -cos(outer) times the scale.
    pub fn angle_offset(&self) -> f64 {
        -self.outer_cone_deg.to_radians().cos() * self.angle_scale()
    }

    /// The angular attenuation towards `to_surface`, the unit direction from the light to the
    /// lit point (world space): a = clamp(dot(direction, to_surface) scale + offset, 0, 1)^2.
    pub fn attenuation(&self, to_surface: DVec3) -> f64 {
        spot_attenuation(
            self.direction,
            to_surface,
            self.angle_scale(),
            self.angle_offset(),
        )
    }
}

/// KHR_lights_punctual's angular attenuation, clamp(dot(direction, to_surface) scale +
/// offset, 0, 1)^2, for unit vectors in any one space (f64 twin of light_at in
/// shaders/include/shading.glsl, which folds the scale into the direction).
pub fn spot_attenuation(direction: DVec3, to_surface: DVec3, scale: f64, offset: f64) -> f64 {
    let a = (direction.dot(to_surface) * scale + offset).clamp(0.0, 1.0);
    a * a
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
/// How a point light's intensity falls off with the distance d from it.
pub enum Falloff {
    /// None: the intensity at any distance (the scene files' default, and a directional
    /// light's only falloff).
    #[default]
    None,
    /// Inverse-square, I / d^2 (d at least [`MIN_LIGHT_DISTANCE`]), and with a range r
    /// windowed to 0 at r by (1 - (d / r)^4)^2 clamped to [0, 1] (the window of Karis 2013,
    /// Unreal Engine 4; Frostbite likewise): the light ends smoothly at r instead of lighting
    /// the whole scene faintly.
    InverseSquare {
        /// The range r (positive), or none: the light never ends.
        range: Option<f64>,
    },
}

impl Falloff {
    /// The factor on the intensity at squared distance `d2` (f64 twin of light_falloff in
    /// shaders/include/shading.glsl).
    pub fn factor(&self, d2: f64) -> f64 {
        match *self {
            Falloff::None => 1.0,
            Falloff::InverseSquare { range } => {
                // Guard (LIGHT_DISTANCE, as in the shader): a point at the light.
                let d2 = d2.max(MIN_LIGHT_DISTANCE * MIN_LIGHT_DISTANCE);
                let window = range.map_or(1.0, |r| {
                    let q = d2.sqrt() / r;
                    let w = (1.0 - q * q * q * q).clamp(0.0, 1.0);
                    w * w
                });
                window / d2
            }
        }
    }

    /// Its code in the GPU's light record (`Light.intensity.w`): 0 none, the range r > 0,
    /// or -1 for inverse-square without a range.
    pub fn code(&self) -> f32 {
        match *self {
            Falloff::None => 0.0,
            Falloff::InverseSquare { range: Some(r) } => r as f32,
            Falloff::InverseSquare { range: None } => -1.0,
        }
    }
}

#[derive(Clone, Copy, Debug)]
/// A light.
pub struct Light {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// Its intensity per channel (not negative).
    pub intensity: DVec3,
    /// How a point or spot light falls off with distance ([`Falloff::None`] for a directional
    /// one).
    pub falloff: Falloff,
}

impl Light {
    /// A directional light: `direction` from the surface towards the light (world space).
    pub fn directional(direction: DVec3, intensity: DVec3) -> Light {
        Light {
            kind: LightKind::Directional(direction),
            intensity,
            falloff: Falloff::None,
        }
    }

    /// A point light at `position` (world space) with `falloff`.
    pub fn point(position: DVec3, intensity: DVec3, falloff: Falloff) -> Light {
        Light {
            kind: LightKind::Point(position),
            intensity,
            falloff,
        }
    }

    /// A spot light with `falloff` (KHR_lights_punctual's are inverse-square, with a range or
    /// without).
    pub fn spot(spot: Spot, intensity: DVec3, falloff: Falloff) -> Light {
        Light {
            kind: LightKind::Spot(spot),
            intensity,
            falloff,
        }
    }

    /// Where it is: a point or spot light's position (none for a directional light).
    pub fn position(&self) -> Option<DVec3> {
        match self.kind {
            LightKind::Directional(_) => None,
            LightKind::Point(p) => Some(p),
            LightKind::Spot(s) => Some(s.position),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cone(inner_deg: f64, outer_deg: f64) -> Spot {
        Spot {
            position: DVec3::ZERO,
            direction: DVec3::NEG_Y,
            inner_cone_deg: inner_deg,
            outer_cone_deg: outer_deg,
        }
    }

    /// The unit direction at `deg` from -y (the cone's axis), in the x-y plane.
    fn at(deg: f64) -> DVec3 {
        let a = deg.to_radians();
        DVec3::new(a.sin(), -a.cos(), 0.0)
    }

    #[test]
    fn the_cone_is_full_inside_none_outside_and_squared_linear_in_the_cosine_between() {
        let s = cone(20.0, 40.0);
        assert_eq!(s.attenuation(at(0.0)), 1.0);
        assert_eq!(s.attenuation(at(19.9)), 1.0);
        assert_eq!(s.attenuation(at(40.1)), 0.0);
        assert_eq!(s.attenuation(DVec3::Y), 0.0);
        // Between: ((cos t - cos outer) / (cos inner - cos outer))^2, written out.
        let cos = |deg: f64| deg.to_radians().cos();
        let (ci, co, ct) = (cos(20.0), cos(40.0), cos(30.0));
        let x = (ct - co) / (ci - co);
        assert!((s.attenuation(at(30.0)) - x * x).abs() < 1e-12);
    }

    #[test]
    fn a_cone_whose_inner_angle_meets_its_outer_one_has_a_hard_finite_edge() {
        // SPOT_CONE: cos(inner) - cos(outer) -> 0; the scale stops at 1 / 1e-3.
        for gap in [0.0, 1e-12, 1e-6] {
            let s = cone(30.0 - gap, 30.0);
            assert!(s.angle_scale().is_finite() && s.angle_scale() <= 1.0 / SPOT_MIN_COS_GAP);
            assert_eq!(s.attenuation(at(29.0)), 1.0);
            assert_eq!(s.attenuation(at(30.5)), 0.0);
            let edge = s.attenuation(at(30.0));
            assert!(edge.is_finite() && (0.0..=1.0).contains(&edge), "{edge}");
        }
    }
}
