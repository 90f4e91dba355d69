//! What a frame may change without an upload: the camera, each object's transform and
//! material, the lights and the ambient light. They are written into the frame's own buffers
//! ([`FrameData`](super::FrameData)) when the frame is recorded; the meshes and their
//! per-triangle records (object space) stay on the GPU.
use glam::{DMat4, DVec3};

use super::prepare::PreparedScene;
use crate::error::{EngineError, Result};
use crate::scene::{Camera, Falloff, Light, LightKind, Material, MAX_LIGHTS};

/// One object's placement and material for a frame.
#[derive(Clone, Copy, Debug)]
pub struct ObjectState {
    /// Object to world.
    pub transform: DMat4,
    /// Its Phong material.
    pub material: Material,
}

/// The inputs of one frame. Each `None` keeps the prepared scene's own value.
#[derive(Clone, Copy, Debug)]
pub struct FrameInputs<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// Every object's state, in the scene's order (one per object).
    pub objects: Option<&'a [ObjectState]>,
    /// The lights (at most [`MAX_LIGHTS`]).
    pub lights: Option<&'a [Light]>,
    /// The ambient intensity.
    pub ambient: Option<DVec3>,
}

impl<'a> FrameInputs<'a> {
    /// Only the camera changes.
    pub fn camera(camera: &'a Camera) -> FrameInputs<'a> {
        FrameInputs {
            camera,
            objects: None,
            lights: None,
            ambient: None,
        }
    }

    /// The lights this frame shades with.
    pub(crate) fn lights_of(&self, scene: &'a PreparedScene) -> &'a [Light] {
        self.lights.unwrap_or(&scene.lights)
    }

    /// The ambient intensity this frame shades with.
    pub(crate) fn ambient_of(&self, scene: &PreparedScene) -> DVec3 {
        self.ambient.unwrap_or(scene.ambient)
    }

    /// Object `i`'s transform and material this frame.
    pub(crate) fn object(&self, scene: &PreparedScene, i: usize) -> (DMat4, Material) {
        match self.objects {
            Some(states) => (states[i].transform, states[i].material),
            None => (scene.objects[i].transform, scene.objects[i].material),
        }
    }

    /// Check the inputs against `scene` as a scene file's values are checked: one state per
    /// object, at most [`MAX_LIGHTS`] lights, every number finite as the f32 the GPU gets,
    /// intensities and material coefficients not negative, transforms invertible; and the
    /// frame within the range the shaders' f32 holds (`scene::range`). A refusal names the
    /// field and the index, or the object or light.
    pub fn check(&self, scene: &PreparedScene) -> Result<()> {
        let bad = |what: String| Err(EngineError::options(format!("FrameInputs: {what}")));
        let finite = |xs: &[f64]| xs.iter().all(|&x| (x as f32).is_finite());
        if let Some(states) = self.objects {
            if states.len() != scene.objects.len() {
                return bad(format!(
                    "objects has {} entries; the scene has {} objects",
                    states.len(),
                    scene.objects.len()
                ));
            }
            for (i, s) in states.iter().enumerate() {
                Self::check_object(i, s).map_err(|what| {
                    EngineError::options(format!("FrameInputs: {what}"))
                })?;
            }
        }
        if let Some(lights) = self.lights {
            Self::check_lights(lights)
                .map_err(|what| EngineError::options(format!("FrameInputs: {what}")))?;
        }
        if let Some(a) = self.ambient {
            if !finite(&a.to_array()) || a.min_element() < 0.0 {
                return bad("ambient must be finite and not negative".into());
            }
        }
        // The range the shaders' f32 holds (scene/range.rs) for this frame: a camera moved far
        // from an object, an object scaled, a brighter light.
        scene
            .check_range(self.camera, Some(self))
            .map_err(|e| EngineError::Scene(format!("this frame's camera and inputs: {e}")))
    }

    /// Object `i`'s state checked as `check` checks each: the sentence naming the field, or
    /// Ok.
    pub(crate) fn check_object(i: usize, s: &ObjectState) -> std::result::Result<(), String> {
        let finite = |xs: &[f64]| xs.iter().all(|&x| (x as f32).is_finite());
        let m = &s.material;
        if !finite(&s.transform.to_cols_array()) {
            return Err(format!("objects[{i}].transform has a number beyond f32"));
        }
        // A singular transform has no normal matrix and no view-to-object inverse (the
        // footprint's rays): refused rather than drawn with infinities.
        if s.transform.determinant().abs() < 1e-30 {
            return Err(format!("objects[{i}].transform is singular"));
        }
        let coefficients = [m.ka.to_array(), m.kd.to_array(), m.ks.to_array()].concat();
        if !finite(&coefficients) || !finite(&[m.shininess]) {
            return Err(format!("objects[{i}].material has a number beyond f32"));
        }
        if coefficients.iter().any(|&c| c < 0.0) || m.shininess < 0.0 {
            return Err(format!("objects[{i}].material has a negative value"));
        }
        Ok(())
    }

    /// `lights` checked as `check` checks a frame's: the sentence naming the light and the
    /// field, or Ok.
    pub(crate) fn check_lights(lights: &[Light]) -> std::result::Result<(), String> {
        let bad = |what: String| Err(what);
        let finite = |xs: &[f64]| xs.iter().all(|&x| (x as f32).is_finite());
        if lights.len() > MAX_LIGHTS {
            return bad(format!(
                "lights has {} entries; the shaders hold at most {MAX_LIGHTS}",
                lights.len()
            ));
        }
        for (i, l) in lights.iter().enumerate() {
            // Its position or direction, and the direction a spot's cone points.
            let (v, direction) = match l.kind {
                LightKind::Directional(d) => (d, Some(d)),
                LightKind::Point(p) => (p, None),
                LightKind::Spot(s) => (s.position, Some(s.direction)),
            };
            let d = direction.unwrap_or(DVec3::ZERO);
            if !finite(&[v.to_array(), d.to_array(), l.intensity.to_array()].concat()) {
                return bad(format!("lights[{i}] has a number beyond f32"));
            }
            if l.intensity.min_element() < 0.0 {
                return bad(format!("lights[{i}].intensity is negative"));
            }
            if direction.is_some_and(|d| d.length() == 0.0) {
                return bad(format!("lights[{i}] has a zero direction"));
            }
            if let LightKind::Spot(s) = l.kind {
                if let Err((key, why)) = s.check_cone() {
                    return bad(format!("lights[{i}].{key} {why}"));
                }
            }
            match (l.kind, l.falloff) {
                (_, Falloff::None) => {}
                (LightKind::Directional(_), _) => {
                    return bad(format!(
                        "lights[{i}] is directional and has a falloff (only point and \
                         spot lights fall off)"
                    ))
                }
                (_, Falloff::InverseSquare { range: Some(r) })
                    if !(r > 0.0 && finite(&[r])) =>
                {
                    return bad(format!(
                        "lights[{i}].falloff has range {r}; it must be positive and finite \
                         as f32"
                    ))
                }
                _ => {}
            }
        }
        Ok(())
    }
}
