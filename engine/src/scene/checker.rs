//! The checks of a scene's values: the raw TOML a scene file (or a `SceneBuilder`) gives, each
//! value checked into the scene's types, every refusal one sentence naming the file and the
//! key. Split from scene/mod.rs, which holds the types they become.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DVec3};
use serde::Deserialize;

use super::builtin::{self, BuiltinParams};
use super::mesh::Mesh;
use super::obj_parts::ObjMaterial;
use super::{
    input, Camera, Falloff, Light, LightKind, Material, MeshFiles, Object, Scene, Spin, Spot,
    TextureFiles, MAX_IMAGE_SIDE, MAX_LIGHTS,
};
use crate::error::{EngineError, Result};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    pub(super) width: Option<u32>,
    pub(super) height: Option<u32>,
    pub(super) camera: RawCamera,
    pub(super) ambient: Option<RawAmbient>,
    #[serde(default)]
    pub(super) lights: Vec<RawLight>,
    #[serde(default)]
    pub(super) objects: Vec<RawObject>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    pub(super) eye: [f64; 3],
    pub(super) target: [f64; 3],
    pub(super) up: [f64; 3],
    pub(super) fov_y_deg: f64,
    pub(super) near: Option<f64>,
    pub(super) far: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAmbient {
    pub(super) intensity: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLight {
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) direction: Option<[f64; 3]>,
    pub(super) position: Option<[f64; 3]>,
    pub(super) intensity: [f64; 3],
    /// Point lights: "none" (the default) or "inverse_square".
    pub(super) falloff: Option<String>,
    /// Point lights with inverse-square falloff: the distance at which the light ends.
    pub(super) range: Option<f64>,
    /// Spot lights: the inner cone's half-angle (degrees; 0 when not given, as
    /// KHR_lights_punctual's default).
    pub(super) inner_cone_deg: Option<f64>,
    /// Spot lights: the outer cone's half-angle (degrees; 45 when not given, as
    /// KHR_lights_punctual's default).
    pub(super) outer_cone_deg: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObject {
    pub(super) mesh: String,
    pub(super) translate: Option<[f64; 3]>,
    pub(super) rotate_deg: Option<[f64; 3]>,
    pub(super) scale: Option<f64>,
    /// Degrees per frame about the object's y axis (frame f: rotate_deg's y plus f times it).
    pub(super) spin_deg_per_frame: Option<f64>,
    pub(super) params: Option<BuiltinParams>,
    /// Optional where the mesh's OBJ file gives its parts materials (`mtllib`); each term
    /// given here overrides the file's.
    pub(super) material: Option<RawMaterial>,
    /// A mesh a [`SceneBuilder`] caller made itself (never in a file): used as it is, checked
    /// as a file's mesh is.
    #[serde(skip)]
    pub(super) given: Option<Arc<Mesh>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaterial {
    pub(super) ka: Option<[f64; 3]>,
    pub(super) kd: Option<[f64; 3]>,
    pub(super) ks: Option<[f64; 3]>,
    pub(super) shininess: Option<f64>,
    pub(super) double_sided: Option<bool>,
    /// An albedo texture (PNG or JPEG, beside the scene file), which replaces the file's.
    pub(super) texture: Option<String>,
}

/// An object's mesh in its parts (name, mesh, the file's material), with the material files
/// its mesh file names that are missing and the lights it places (a glTF file's, in its
/// coordinates).
type Parts = (
    Vec<(String, Arc<Mesh>, Option<ObjMaterial>)>,
    Vec<PathBuf>,
    Vec<Light>,
);

/// The checks of one scene file's values: each refusal names the file and the key.
pub(super) struct Checker {
    pub(super) file: String,
}

impl Checker {
    pub(super) fn key_err(&self, key: &str, why: String) -> EngineError {
        EngineError::Scene(format!("{}: key '{key}' {why}", self.file))
    }

    /// Three finite numbers, finite as f32 too: every number reaches the GPU as f32, and one
    /// finite in f64 but not in f32 (1e300) would be an inf there (a black image, or inf
    /// pixels), so it is refused here.
    pub(super) fn vec3(&self, key: &str, v: [f64; 3]) -> Result<DVec3> {
        if !v.iter().all(|x| x.is_finite()) {
            Err(self.key_err(key, format!("has a non-finite number: {v:?}")))
        } else if !v.iter().all(|&x| finite_f32(x)) {
            Err(self.key_err(
                key,
                format!("has a number beyond f32's range (3.4e38): {v:?}"),
            ))
        } else {
            Ok(DVec3::from_array(v))
        }
    }

    /// A finite number, finite as f32 too (as `vec3`).
    pub(super) fn num(&self, key: &str, v: f64) -> Result<f64> {
        if !v.is_finite() {
            Err(self.key_err(key, format!("is not a finite number: {v}")))
        } else if !finite_f32(v) {
            Err(self.key_err(key, format!("is beyond f32's range (3.4e38): {v:e}")))
        } else {
            Ok(v)
        }
    }

    /// A light's falloff and range (`point`: a point or spot light; a directional one has
    /// none).
    pub(super) fn falloff(
        &self,
        k: &dyn Fn(&str) -> String,
        l: &RawLight,
        point: bool,
    ) -> Result<Falloff> {
        let inverse_square = match l.falloff.as_deref() {
            None | Some("none") => false,
            Some("inverse_square") if point => true,
            Some("inverse_square") => {
                return Err(self.key_err(
                    &k("falloff"),
                    "is for point and spot lights; a directional light has none".into(),
                ))
            }
            Some(other) => {
                return Err(self.key_err(
                    &k("falloff"),
                    format!("must be \"none\" or \"inverse_square\", got \"{other}\""),
                ))
            }
        };
        let range = match l.range {
            None => None,
            Some(_) if !inverse_square => {
                return Err(self.key_err(
                    &k("range"),
                    "needs falloff = \"inverse_square\" (a light without falloff has no end)"
                        .into(),
                ))
            }
            Some(r) => {
                let r = self.num(&k("range"), r)?;
                if r <= 0.0 {
                    return Err(self.key_err(&k("range"), format!("must be positive, got {r}")));
                }
                Some(r)
            }
        };
        Ok(match inverse_square {
            true => Falloff::InverseSquare { range },
            false => Falloff::None,
        })
    }

    pub(super) fn non_negative(&self, key: &str, v: DVec3) -> Result<DVec3> {
        if v.min_element() >= 0.0 {
            Ok(v)
        } else {
            Err(self.key_err(key, format!("must not be negative: {v:?}")))
        }
    }

    /// The camera, each number checked.
    pub(super) fn camera(&self, c: RawCamera) -> Result<Camera> {
        let eye = self.vec3("camera.eye", c.eye)?;
        let target = self.vec3("camera.target", c.target)?;
        let up = self.vec3("camera.up", c.up)?;
        let fov = self.num("camera.fov_y_deg", c.fov_y_deg)?;
        if !(fov > 0.0 && fov < 180.0) {
            return Err(self.key_err(
                "camera.fov_y_deg",
                format!("must be in (0, 180), got {fov}"),
            ));
        }
        let near = self.num("camera.near", c.near.unwrap_or(0.01))?;
        let far = self.num("camera.far", c.far.unwrap_or(100.0))?;
        if !(near > 0.0 && far > near) {
            return Err(self.key_err(
                "camera.near",
                format!("and 'camera.far' must satisfy 0 < near < far, got {near} and {far}"),
            ));
        }
        let forward = target - eye;
        if forward.length() == 0.0 {
            return Err(self.key_err("camera.target", "must differ from 'camera.eye'".into()));
        }
        if up.length() == 0.0 {
            return Err(self.key_err("camera.up", "must not be zero-length".into()));
        }
        if forward.normalize().cross(up.normalize()).length() < 1e-9 {
            return Err(self.key_err(
                "camera.up",
                "must not be parallel to the view direction".into(),
            ));
        }
        let camera = Camera {
            eye,
            target,
            up,
            fov_y_deg: fov,
            near,
            far,
        };

        Ok(camera)
    }

    /// The lights (at most `MAX_LIGHTS`), each checked; directions normalised.
    pub(super) fn lights(&self, raw: &[RawLight]) -> Result<Vec<Light>> {
        if raw.len() > MAX_LIGHTS {
            return Err(self.key_err(
                "lights",
                format!("has {} entries; at most {MAX_LIGHTS}", raw.len()),
            ));
        }
        let mut lights = Vec::new();
        for (i, l) in raw.iter().enumerate() {
            let k = |s: &str| format!("lights[{i}].{s}");
            let intensity =
                self.non_negative(&k("intensity"), self.vec3(&k("intensity"), l.intensity)?)?;
            let kind = match l.kind.as_str() {
                "directional" => {
                    if l.position.is_some() {
                        return Err(self
                            .key_err(&k("position"), "is not used by a directional light".into()));
                    }
                    let d = self.vec3(
                        &k("direction"),
                        l.direction
                            .ok_or_else(|| self.key_err(&k("direction"), "is missing".into()))?,
                    )?;
                    LightKind::Directional(d.try_normalize().ok_or_else(|| {
                        self.key_err(&k("direction"), "must not be zero-length".into())
                    })?)
                }
                "point" => {
                    if l.direction.is_some() {
                        return Err(
                            self.key_err(&k("direction"), "is not used by a point light".into())
                        );
                    }
                    LightKind::Point(self.light_position(&k, l)?)
                }
                "spot" => LightKind::Spot(self.spot(&k, l)?),
                other => {
                    return Err(self.key_err(
                        &k("type"),
                        format!("must be \"directional\", \"point\" or \"spot\", got \"{other}\""),
                    ))
                }
            };
            if !matches!(kind, LightKind::Spot(_)) {
                for (key, v) in [
                    ("inner_cone_deg", l.inner_cone_deg),
                    ("outer_cone_deg", l.outer_cone_deg),
                ] {
                    if v.is_some() {
                        return Err(self.key_err(&k(key), "is for spot lights".into()));
                    }
                }
            }
            let falloff = self.falloff(&k, l, !matches!(kind, LightKind::Directional(_)))?;
            lights.push(Light {
                kind,
                intensity,
                falloff,
            });
        }

        Ok(lights)
    }

    /// A point or spot light's `position`.
    fn light_position(&self, k: &dyn Fn(&str) -> String, l: &RawLight) -> Result<DVec3> {
        let p = l
            .position
            .ok_or_else(|| self.key_err(&k("position"), "is missing".into()))?;
        self.vec3(&k("position"), p)
    }

    /// A spot light's place and cone: `position`, `direction` (where the cone points, not
    /// zero), `inner_cone_deg` (0 by default) and `outer_cone_deg` (45 by default), with
    /// KHR_lights_punctual's bounds 0 <= inner < outer <= 90.
    fn spot(&self, k: &dyn Fn(&str) -> String, l: &RawLight) -> Result<Spot> {
        let position = self.light_position(k, l)?;
        let d = l
            .direction
            .ok_or_else(|| self.key_err(&k("direction"), "is missing".into()))?;
        let direction = self
            .vec3(&k("direction"), d)?
            .try_normalize()
            .ok_or_else(|| self.key_err(&k("direction"), "must not be zero-length".into()))?;
        let inner = self.num(&k("inner_cone_deg"), l.inner_cone_deg.unwrap_or(0.0))?;
        let outer = self.num(&k("outer_cone_deg"), l.outer_cone_deg.unwrap_or(45.0))?;
        let spot = Spot {
            position,
            direction,
            inner_cone_deg: inner,
            outer_cone_deg: outer,
        };
        spot.check_cone().map_err(|(key, why)| {
            self.key_err(&k(key), format!("{why} (KHR_lights_punctual's bounds)"))
        })?;
        Ok(spot)
    }

    /// The objects: their materials and transforms checked, their meshes built or read
    /// (each file once), the positions after the transform checked as f32.
    pub(super) fn objects(
        &self,
        raw: &[RawObject],
        base: &Path,
        meshes: &MeshFiles,
    ) -> Result<(Vec<Object>, Vec<Light>, Vec<String>)> {
        let mut objects = Vec::new();
        let mut lights = Vec::new();
        let mut notes = Vec::new();
        let mut cache: Vec<(String, String, Parts)> = Vec::new();
        let textures = TextureFiles::default();
        for (i, o) in raw.iter().enumerate() {
            let k = |s: &str| format!("objects[{i}].{s}");
            let (transform, spin) = self.transform(&k, o)?;
            let (parts, missing, file_lights) =
                self.parts(i, o, (base, meshes, &textures), &mut cache, &mut notes)?;
            lights.extend(file_lights.iter().map(|l| placed_light(l, &transform)));
            for (name, mesh, file_material) in parts {
                let material = self.material(
                    &k,
                    o.material.as_ref(),
                    (file_material.as_ref(), &missing),
                    &name,
                )?;
                let key = k("material.texture");
                let texture = match o.material.as_ref().and_then(|m| m.texture.as_ref()) {
                    Some(file) => Some(textures.get(meshes, &base.join(file)).map_err(|e| {
                        EngineError::Scene(format!("{}: key '{key}': {e}", self.file))
                    })?),
                    None => file_material.as_ref().and_then(|m| m.texture.clone()),
                };
                if texture.is_some() && mesh.texcoords.is_empty() {
                    return Err(self.key_err(
                        &key,
                        format!(
                            "gives a texture, but the mesh '{name}' has no texture coordinates"
                        ),
                    ));
                }
                // The positions after the transform, as the GPU gets them (model-view aside:
                // the camera is checked as f32 too): a scale or translation that takes one
                // beyond f32.
                if let Some(p) = mesh
                    .positions
                    .iter()
                    .map(|&p| transform.transform_point3(p))
                    .find(|p| !p.to_array().iter().all(|&x| finite_f32(x)))
                {
                    return Err(self.key_err(
                        &k("scale"),
                        format!(
                            "and 'translate' take the mesh beyond f32's range (3.4e38): a \
                             vertex lands at {p:?}"
                        ),
                    ));
                }
                objects.push(Object {
                    name,
                    mesh,
                    transform,
                    material,
                    texture,
                    spin,
                });
            }
        }
        if objects.is_empty() {
            return Err(EngineError::Scene(format!(
                "{}: the scene has no objects ([[objects]] in a file)",
                self.file
            )));
        }
        Ok((objects, lights, notes))
    }

    /// An object's transform from its `translate`, `rotate_deg` and `scale` (`k` names its
    /// keys), each checked, and its spin from `spin_deg_per_frame` (finite, at most 180
    /// degrees a frame either way: more is the same motion the other way round, aliased; none
    /// where not given or 0) about those same values.
    fn transform(
        &self,
        k: &dyn Fn(&str) -> String,
        o: &RawObject,
    ) -> Result<(DMat4, Option<Spin>)> {
        let translate = self.vec3(&k("translate"), o.translate.unwrap_or([0.0; 3]))?;
        let rotate_deg = self.vec3(&k("rotate_deg"), o.rotate_deg.unwrap_or([0.0; 3]))?;
        let scale = self.num(&k("scale"), o.scale.unwrap_or(1.0))?;
        if scale <= 0.0 {
            return Err(self.key_err(&k("scale"), format!("must be positive, got {scale}")));
        }
        let deg = self.num(
            &k("spin_deg_per_frame"),
            o.spin_deg_per_frame.unwrap_or(0.0),
        )?;
        if deg.abs() > 180.0 {
            return Err(self.key_err(
                &k("spin_deg_per_frame"),
                format!("must be within [-180, 180] degrees a frame, got {deg}"),
            ));
        }
        let spin = (deg != 0.0).then_some(Spin {
            deg_per_frame: deg,
            translate,
            rotate_deg,
            scale,
        });
        Ok((super::placement(translate, rotate_deg, scale), spin))
    }

    /// The parts of object `i`'s mesh: given in code, a builtin, or a file's groups (each file,
    /// or builtin with its parameters, read once: `cache`); its files' notes added to `notes`.
    fn parts(
        &self,
        i: usize,
        o: &RawObject,
        (base, meshes, textures): (&Path, &MeshFiles, &TextureFiles),
        cache: &mut Vec<(String, String, Parts)>,
        notes: &mut Vec<String>,
    ) -> Result<Parts> {
        let params_key = format!("{:?}", o.params);
        let what = format!(
            "{}: objects[{i}].mesh '{}'",
            self.file,
            input::clip(&o.mesh)
        );
        if let Some(given) = &o.given {
            given.validate(&what)?;
            return Ok((
                vec![(o.mesh.clone(), given.clone(), None)],
                Vec::new(),
                Vec::new(),
            ));
        }
        if let Some((_, _, p)) = cache
            .iter()
            .find(|(n, p, _)| *n == o.mesh && *p == params_key)
        {
            return Ok(p.clone());
        }
        let parts: Parts = if let Some(name) = o.mesh.strip_prefix("builtin:") {
            let mesh = builtin::build(
                name,
                &o.params.clone().unwrap_or_default(),
                &format!("{}: objects[{i}]", self.file),
            )?;
            (
                vec![(o.mesh.clone(), Arc::new(mesh), None)],
                Vec::new(),
                Vec::new(),
            )
        } else {
            if o.params.is_some() {
                return Err(self.key_err(
                    &format!("objects[{i}].params"),
                    "applies only to builtin meshes".into(),
                ));
            }
            let file = meshes.load(&base.join(&o.mesh), textures)?;
            notes.extend(file.notes);
            let single = file.parts.len() == 1;
            let parts = file
                .parts
                .into_iter()
                .map(|part| {
                    // One part: the object keeps the file's name; several: each its group's
                    // after it.
                    let name = match single {
                        true => o.mesh.clone(),
                        false => format!("{}:{}", o.mesh, part.name),
                    };
                    (name, Arc::new(part.mesh), part.material)
                })
                .collect();
            (parts, file.missing_materials, file.lights)
        };
        for (_, mesh, _) in &parts.0 {
            mesh.validate(&what)?;
        }
        cache.push((o.mesh.clone(), params_key, parts.clone()));
        Ok(parts)
    }

    /// An object's material: each term from the scene's `[objects.material]` where it gives
    /// it, else from the material the mesh file gives the part (`file`), checked as a scene
    /// file's value is (finite as f32, not negative).
    pub(super) fn material(
        &self,
        k: &dyn Fn(&str) -> String,
        raw: Option<&RawMaterial>,
        (file, missing_files): (Option<&ObjMaterial>, &[PathBuf]),
        part: &str,
    ) -> Result<Material> {
        let part = input::clip(part);
        let missing = |term: &str| {
            let key = k(&format!("material.{term}"));
            match (file, missing_files.first()) {
                (None, Some(mtl)) => self.key_err(
                    &key,
                    format!(
                        "is missing, and the mesh '{part}' has no material of its own: the \
                         material file '{}' it names is missing",
                        input::clip(&mtl.display().to_string())
                    ),
                ),
                (None, None) => self.key_err(
                    &key,
                    format!(
                        "is missing, and the mesh '{part}' has no material of its own (an OBJ \
                         file's mtllib / usemtl)"
                    ),
                ),
                (Some(m), _) => self.key_err(
                    &key,
                    format!("is missing, and the file's material '{}' has none", m.name),
                ),
            }
        };
        let file_err = |m: &ObjMaterial, term: &str, why: &str| {
            EngineError::Scene(format!(
                "{}: {part}: the file's material '{}' has {term} {why}",
                self.file, m.name
            ))
        };
        let colour = |term: &str, mtl: &str, given: Option<[f64; 3]>, of_file: Option<DVec3>| {
            let key = k(&format!("material.{term}"));
            match (given, file) {
                (Some(v), _) => self.non_negative(&key, self.vec3(&key, v)?),
                (None, Some(m)) => match of_file {
                    Some(v) if !v.to_array().iter().all(|&x| finite_f32(x)) => {
                        Err(file_err(m, mtl, "a number that is not finite"))
                    }
                    Some(v) if v.min_element() < 0.0 => Err(file_err(m, mtl, "a negative value")),
                    Some(v) => Ok(v),
                    None => Err(missing(term)),
                },
                (None, None) => Err(missing(term)),
            }
        };
        let ka = colour("ka", "Ka", raw.and_then(|r| r.ka), file.and_then(|m| m.ka))?;
        let kd = colour("kd", "Kd", raw.and_then(|r| r.kd), file.and_then(|m| m.kd))?;
        let ks = colour("ks", "Ks", raw.and_then(|r| r.ks), file.and_then(|m| m.ks))?;
        let key = k("material.shininess");
        let shininess = match (raw.and_then(|r| r.shininess), file) {
            (Some(n), _) => self.num(&key, n)?,
            (None, Some(m)) => match m.shininess {
                Some(n) if !finite_f32(n) => {
                    return Err(file_err(m, "Ns", "a number that is not finite"))
                }
                Some(n) => n,
                None => return Err(missing("shininess")),
            },
            (None, None) => return Err(missing("shininess")),
        };
        if shininess < 0.0 {
            return Err(self.key_err(&key, format!("must not be negative, got {shininess}")));
        }
        Ok(Material {
            ka,
            kd,
            ks,
            shininess,
            double_sided: raw.and_then(|r| r.double_sided).unwrap_or(true),
        })
    }

    /// The whole scene, each value checked: what a scene file and a [`SceneBuilder`] both
    /// become.
    pub(super) fn scene(
        &self,
        raw: RawScene,
        path: &Path,
        base: &Path,
        meshes: &MeshFiles,
    ) -> Result<Scene> {
        let width = raw.width.unwrap_or(512);
        let height = raw.height.unwrap_or(512);
        for (key, v) in [("width", width), ("height", height)] {
            if v == 0 || v > MAX_IMAGE_SIDE {
                return Err(
                    self.key_err(key, format!("must be from 1 to {MAX_IMAGE_SIDE}, got {v}"))
                );
            }
        }
        let camera = self.camera(raw.camera)?;
        let ambient = match raw.ambient {
            Some(a) => self.non_negative(
                "ambient.intensity",
                self.vec3("ambient.intensity", a.intensity)?,
            )?,
            None => DVec3::ZERO,
        };

        let mut lights = self.lights(&raw.lights)?;
        let (objects, file_lights, notes) = self.objects(&raw.objects, base, meshes)?;
        // The mesh files' lights (glTF's KHR_lights_punctual) after the scene's own.
        if lights.len() + file_lights.len() > MAX_LIGHTS {
            return Err(self.key_err(
                "lights",
                format!(
                    "has {} entries and the objects' glTF files place {} more; at most \
                     {MAX_LIGHTS} in all",
                    lights.len(),
                    file_lights.len()
                ),
            ));
        }
        lights.extend(file_lights);
        Ok(Scene {
            path: path.to_path_buf(),
            width,
            height,
            camera,
            ambient,
            lights,
            objects,
            notes,
        })
    }
}

/// A mesh file's light `l` placed by its object's `transform` (a rotation, a uniform scale and
/// a translation): its position and direction moved, its range scaled with the distances.
fn placed_light(l: &Light, transform: &DMat4) -> Light {
    let scale = transform.transform_vector3(DVec3::X).length();
    let falloff = match l.falloff {
        Falloff::InverseSquare { range } => Falloff::InverseSquare {
            range: range.map(|r| r * scale),
        },
        f => f,
    };
    let turn = |d: DVec3| transform.transform_vector3(d).normalize();
    let kind = match l.kind {
        LightKind::Directional(d) => LightKind::Directional(turn(d)),
        LightKind::Point(p) => LightKind::Point(transform.transform_point3(p)),
        LightKind::Spot(s) => LightKind::Spot(Spot {
            position: transform.transform_point3(s.position),
            direction: turn(s.direction),
            ..s
        }),
    };
    Light {
        kind,
        falloff,
        ..*l
    }
}

/// Whether `x` is finite as the f32 the GPU receives.
pub(super) fn finite_f32(x: f64) -> bool {
    (x as f32).is_finite()
}
