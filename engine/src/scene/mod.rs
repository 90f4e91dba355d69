//! Scene files (TOML): camera, ambient light, lights and objects with materials. Unknown keys
//! are rejected; every error names the file and the line or key. Paths are relative to the
//! scene file.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat3, DMat4, DVec3};
use serde::Deserialize;

pub mod builder;
pub mod builtin;
pub mod gltf_file;
pub mod input;
pub mod mesh;
pub mod range;
pub mod surface;
pub mod texture;

use crate::error::{EngineError, Result};
pub use builder::{ObjectDesc, SceneBuilder};
use builtin::BuiltinParams;
use mesh::{Mesh, ObjFile, ObjMaterial};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    width: Option<u32>,
    height: Option<u32>,
    camera: RawCamera,
    ambient: Option<RawAmbient>,
    #[serde(default)]
    lights: Vec<RawLight>,
    #[serde(default)]
    objects: Vec<RawObject>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    eye: [f64; 3],
    target: [f64; 3],
    up: [f64; 3],
    fov_y_deg: f64,
    near: Option<f64>,
    far: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAmbient {
    intensity: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    #[serde(rename = "type")]
    kind: String,
    direction: Option<[f64; 3]>,
    position: Option<[f64; 3]>,
    intensity: [f64; 3],
    /// Point lights: "none" (the default) or "inverse_square".
    falloff: Option<String>,
    /// Point lights with inverse-square falloff: the distance at which the light ends.
    range: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    mesh: String,
    translate: Option<[f64; 3]>,
    rotate_deg: Option<[f64; 3]>,
    scale: Option<f64>,
    params: Option<BuiltinParams>,
    /// Optional where the mesh's OBJ file gives its parts materials (`mtllib`); each term
    /// given here overrides the file's.
    material: Option<RawMaterial>,
    /// A mesh a [`SceneBuilder`] caller made itself (never in a file): used as it is, checked
    /// as a file's mesh is.
    #[serde(skip)]
    given: Option<Arc<Mesh>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    ka: Option<[f64; 3]>,
    kd: Option<[f64; 3]>,
    ks: Option<[f64; 3]>,
    shininess: Option<f64>,
    double_sided: Option<bool>,
    /// An albedo texture (PNG or JPEG, beside the scene file), which replaces the file's.
    texture: Option<String>,
}

/// The most lights a scene may have: the size of the shaders' light array, which lives in
/// the frame's uniform block (16 x 32 bytes) so that every fragment loops over the same
/// uniform count and reads its lights at constant offsets; more lights would need a light
/// list per tile (clustered shading), which the engine does not have.
pub const MAX_LIGHTS: usize = 16;

/// The nearest distance at which a point light's inverse-square falloff is evaluated (scene
/// units): nearer points, the light's own position included, are lit as at this distance, so
/// that 1 / d^2 stays finite (at most 10^4 times the intensity). Mirrors MIN_LIGHT_DISTANCE
/// in shaders/include/shading.glsl.
pub const MIN_LIGHT_DISTANCE: f64 = 1e-2;
/// The largest image side accepted from a scene or the command line (device limits may be
/// lower; the renderer checks them too).
pub const MAX_IMAGE_SIDE: u32 = 16384;

#[derive(Clone, Debug)]
/// A perspective camera.
pub struct Camera {
    /// Where it is (world space).
    pub eye: DVec3,
    /// The point it looks at.
    pub target: DVec3,
    /// Up, roughly (not parallel to the view direction).
    pub up: DVec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_y_deg: f64,
    /// Near plane distance, positive.
    pub near: f64,
    /// Far plane distance, beyond `near`.
    pub far: f64,
}

impl Camera {
    /// World -> view (right-handed; the camera looks down -z with y up).
    pub fn view(&self) -> DMat4 {
        let f = (self.target - self.eye).normalize();
        let s = f.cross(self.up).normalize();
        let u = s.cross(f);
        DMat4::from_cols(
            glam::DVec4::new(s.x, u.x, -f.x, 0.0),
            glam::DVec4::new(s.y, u.y, -f.y, 0.0),
            glam::DVec4::new(s.z, u.z, -f.z, 0.0),
            glam::DVec4::new(-s.dot(self.eye), -u.dot(self.eye), f.dot(self.eye), 1.0),
        )
    }

    /// (sx, sy) = (tan(fov/2) * aspect, tan(fov/2)): a view-space ray through NDC (x, y) is
    /// (x sx, -y sy, -1).
    /// This camera turned by `deg` degrees about the axis through `target` along `up`,
    /// right-handed: counter-clockwise seen from above (looking down along -up). The target
    /// and `up` stay.
    pub fn orbited(&self, deg: f64) -> Camera {
        let r = DMat3::from_axis_angle(self.up.normalize(), deg.to_radians());
        Camera {
            eye: self.target + r * (self.eye - self.target),
            ..self.clone()
        }
    }

    /// (sx, sy) = (tan(fov/2) * aspect, tan(fov/2)): a view-space ray through NDC (x, y) is (x sx,
    /// -y sy, -1).
    pub fn ray_scale(&self, width: u32, height: u32) -> (f64, f64) {
        let sy = (self.fov_y_deg.to_radians() * 0.5).tan();
        (sy * width as f64 / height as f64, sy)
    }

    /// View -> clip for Vulkan (y down, depth 0..1), consistent with `ray_scale`.
    pub fn projection(&self, width: u32, height: u32) -> DMat4 {
        let (sx, sy) = self.ray_scale(width, height);
        let (n, f) = (self.near, self.far);
        DMat4::from_cols_array(&[
            1.0 / sx,
            0.0,
            0.0,
            0.0,
            0.0,
            -1.0 / sy,
            0.0,
            0.0,
            0.0,
            0.0,
            f / (n - f),
            -1.0,
            0.0,
            0.0,
            n * f / (n - f),
            0.0,
        ])
    }
}

#[derive(Clone, Copy, Debug)]
/// A light's kind and where it is.
pub enum LightKind {
    /// Unit direction from the surface towards the light (world space).
    Directional(DVec3),
    /// World-space position (its falloff is the light's).
    Point(DVec3),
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
    /// Directional or point.
    pub kind: LightKind,
    /// Its intensity per channel (not negative).
    pub intensity: DVec3,
    /// How a point light falls off with distance ([`Falloff::None`] for a directional one).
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
}

/// A Phong material (formula (1)).
#[derive(Clone, Copy, Debug)]
pub struct Material {
    /// Ambient reflectance.
    pub ka: DVec3,
    /// Diffuse reflectance.
    pub kd: DVec3,
    /// Specular reflectance.
    pub ks: DVec3,
    /// Phong exponent.
    pub shininess: f64,
    /// Both faces are drawn (the default); `false`: back faces are culled (a closed mesh
    /// looks the same, with fewer fragments shaded).
    pub double_sided: bool,
}

impl Material {
    /// This material with an albedo texture's value `a` applied: kd and ka times it.
    pub fn with_albedo(&self, a: DVec3) -> Material {
        Material {
            ka: self.ka * a,
            kd: self.kd * a,
            ..*self
        }
    }
}

#[derive(Clone, Debug)]
/// A mesh placed in the scene with a material.
pub struct Object {
    /// Its mesh's name (for messages).
    pub name: String,
    /// The mesh (objects may share one).
    pub mesh: Arc<Mesh>,
    /// Object -> world.
    pub transform: DMat4,
    /// Its material.
    pub material: Material,
    /// Its albedo texture (scene/texture.rs), which multiplies the material's kd and ka at
    /// the mesh's texture coordinates (which it then has); None: untextured.
    pub texture: Option<Arc<texture::Texture>>,
}

#[derive(Clone, Debug)]
/// A scene: camera, lights and objects, checked (from a file or a `SceneBuilder`).
pub struct Scene {
    /// The file it came from (for messages).
    pub path: PathBuf,
    /// Default image width.
    pub width: u32,
    /// Default image height.
    pub height: u32,
    /// The camera.
    pub camera: Camera,
    /// Ambient intensity.
    pub ambient: DVec3,
    /// The lights (at most `MAX_LIGHTS`).
    pub lights: Vec<Light>,
    /// The objects (at least one).
    pub objects: Vec<Object>,
    /// What the scene's files give that the engine does not use (an OBJ material's terms
    /// besides Ka, Kd, Ks and Ns), one line each, for the stats.
    pub notes: Vec<String>,
}

/// Where a scene's OBJ meshes come from.
#[derive(Clone, Copy, Debug)]
pub enum MeshFiles<'a> {
    /// Files (regular files of at most `cap` bytes).
    Disk {
        /// The most bytes one OBJ file may have.
        cap: u64,
    },
    /// Contents by file name, e.g. `("teapot.obj", bytes)`: a binary's embedded models (and
    /// their material files and textures), found by the file name of the path the scene gives.
    Embedded(&'a [(&'a str, &'a [u8])]),
}

impl MeshFiles<'_> {
    /// The text of `path` (an OBJ file, or an MTL file its `mtllib` names: `what`).
    fn text(&self, path: &Path, what: &str) -> Result<String> {
        let bytes = self.bytes(path, what)?;
        String::from_utf8(bytes).map_err(|e| {
            EngineError::Scene(format!(
                "{}: the {what} is not UTF-8 text (byte {} is not)",
                path.display(),
                e.utf8_error().valid_up_to()
            ))
        })
    }

    /// The bytes of `path` (a mesh file, or a file it names: `what`).
    fn bytes(&self, path: &Path, what: &str) -> Result<Vec<u8>> {
        match *self {
            MeshFiles::Disk { cap } => {
                let how = " (--max-mesh-mib raises it)";
                input::read_bytes(path, what, cap, how)
            }
            MeshFiles::Embedded(texts) => {
                let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
                let (_, text) = texts.iter().find(|(n, _)| *n == name).ok_or_else(|| {
                    EngineError::Scene(format!(
                        "{}: no such {what} among the embedded models",
                        path.display()
                    ))
                })?;
                Ok(text.to_vec())
            }
        }
    }

    /// The mesh file `path` in its parts: an OBJ file (its `mtllib` read from beside it), or
    /// by its extension a glTF file (`.gltf`, `.glb`; its external buffers from beside it);
    /// the texture files either names through `textures`.
    fn load(&self, path: &Path, textures: &TextureFiles) -> Result<ObjFile> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        let texture = |file: &Path| textures.get(self, file);
        if ext.eq_ignore_ascii_case("gltf") || ext.eq_ignore_ascii_case("glb") {
            let bytes = self.bytes(path, "mesh")?;
            return gltf_file::parse(&bytes, path, &|f| self.bytes(f, "glTF buffer"), &texture);
        }
        let text = self.text(path, "mesh")?;
        Mesh::parse_obj_parts(
            &text,
            path,
            &|mtl| match self.exists(mtl) {
                true => self.text(mtl, "material file").map(Some),
                false => Ok(None),
            },
            &texture,
        )
    }

    /// Whether `path` is there to be read (a file, or an embedded model's name); a file that
    /// is there but cannot be read is read, and refused in its own words.
    fn exists(&self, path: &Path) -> bool {
        match *self {
            MeshFiles::Disk { .. } => !matches!(
                std::fs::metadata(path),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound
            ),
            MeshFiles::Embedded(texts) => {
                let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
                texts.iter().any(|(n, _)| *n == name)
            }
        }
    }
}

/// A scene's texture files, each read and decoded once however many materials, mesh files and
/// objects name it (one `Arc`: one layer of the GPU's texture array).
#[derive(Default)]
struct TextureFiles(std::cell::RefCell<Vec<(PathBuf, Arc<texture::Texture>)>>);

impl TextureFiles {
    /// The texture file `path`, read from `meshes` on first use.
    fn get(&self, meshes: &MeshFiles, path: &Path) -> Result<Arc<texture::Texture>> {
        if let Some((_, t)) = self.0.borrow().iter().find(|(p, _)| p == path) {
            return Ok(t.clone());
        }
        let bytes = meshes.bytes(path, "texture")?;
        let t = Arc::new(texture::Texture::decode(
            &bytes,
            &path.display().to_string(),
        )?);
        self.0.borrow_mut().push((path.to_path_buf(), t.clone()));
        Ok(t)
    }
}

/// The checks of one scene file's values: each refusal names the file and the key.
struct Checker {
    file: String,
}

impl Checker {
    fn key_err(&self, key: &str, why: String) -> EngineError {
        EngineError::Scene(format!("{}: key '{key}' {why}", self.file))
    }

    /// Three finite numbers, finite as f32 too: every number reaches the GPU as f32, and one
    /// finite in f64 but not in f32 (1e300) would be an inf there (a black image, or inf
    /// pixels), so it is refused here.
    fn vec3(&self, key: &str, v: [f64; 3]) -> Result<DVec3> {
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
    fn num(&self, key: &str, v: f64) -> Result<f64> {
        if !v.is_finite() {
            Err(self.key_err(key, format!("is not a finite number: {v}")))
        } else if !finite_f32(v) {
            Err(self.key_err(key, format!("is beyond f32's range (3.4e38): {v:e}")))
        } else {
            Ok(v)
        }
    }

    /// A light's falloff and range (`point`: a point light; a directional one has none).
    fn falloff(&self, k: &dyn Fn(&str) -> String, l: &RawLight, point: bool) -> Result<Falloff> {
        let inverse_square = match l.falloff.as_deref() {
            None | Some("none") => false,
            Some("inverse_square") if point => true,
            Some("inverse_square") => {
                return Err(self.key_err(
                    &k("falloff"),
                    "is for point lights; a directional light has none".into(),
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

    fn non_negative(&self, key: &str, v: DVec3) -> Result<DVec3> {
        if v.min_element() >= 0.0 {
            Ok(v)
        } else {
            Err(self.key_err(key, format!("must not be negative: {v:?}")))
        }
    }

    /// The camera, each number checked.
    fn camera(&self, c: RawCamera) -> Result<Camera> {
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
    fn lights(&self, raw: &[RawLight]) -> Result<Vec<Light>> {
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
                    LightKind::Point(
                        self.vec3(
                            &k("position"),
                            l.position
                                .ok_or_else(|| self.key_err(&k("position"), "is missing".into()))?,
                        )?,
                    )
                }
                other => {
                    return Err(self.key_err(
                        &k("type"),
                        format!("must be \"directional\" or \"point\", got \"{other}\""),
                    ))
                }
            };
            let falloff = self.falloff(&k, l, matches!(kind, LightKind::Point(_)))?;
            lights.push(Light {
                kind,
                intensity,
                falloff,
            });
        }

        Ok(lights)
    }

    /// The objects: their materials and transforms checked, their meshes built or read
    /// (each file once), the positions after the transform checked as f32.
    fn objects(
        &self,
        raw: &[RawObject],
        base: &Path,
        meshes: &MeshFiles,
    ) -> Result<(Vec<Object>, Vec<String>)> {
        let mut objects = Vec::new();
        let mut notes = Vec::new();
        // Each file (or builtin with its parameters) once: its parts.
        // With the material files the mesh file names that are missing.
        type Parts = (Vec<(String, Arc<Mesh>, Option<ObjMaterial>)>, Vec<PathBuf>);
        let mut cache: Vec<(String, String, Parts)> = Vec::new();
        let textures = TextureFiles::default();
        for (i, o) in raw.iter().enumerate() {
            let k = |s: &str| format!("objects[{i}].{s}");
            let translate = self.vec3(&k("translate"), o.translate.unwrap_or([0.0; 3]))?;
            let rot = self.vec3(&k("rotate_deg"), o.rotate_deg.unwrap_or([0.0; 3]))?;
            let scale = self.num(&k("scale"), o.scale.unwrap_or(1.0))?;
            if scale <= 0.0 {
                return Err(self.key_err(&k("scale"), format!("must be positive, got {scale}")));
            }
            let rotation = DMat3::from_rotation_z(rot.z.to_radians())
                * DMat3::from_rotation_y(rot.y.to_radians())
                * DMat3::from_rotation_x(rot.x.to_radians());
            let transform = DMat4::from_translation(translate)
                * DMat4::from_mat3(rotation)
                * DMat4::from_scale(DVec3::splat(scale));

            let params_key = format!("{:?}", o.params);
            let what = format!(
                "{}: objects[{i}].mesh '{}'",
                self.file,
                input::clip(&o.mesh)
            );
            let parts: Parts = if let Some(given) = &o.given {
                given.validate(&what)?;
                (vec![(o.mesh.clone(), given.clone(), None)], Vec::new())
            } else if let Some((_, _, p)) = cache
                .iter()
                .find(|(n, p, _)| *n == o.mesh && *p == params_key)
            {
                p.clone()
            } else {
                let parts: Parts = if let Some(name) = o.mesh.strip_prefix("builtin:") {
                    let mesh = builtin::build(
                        name,
                        &o.params.clone().unwrap_or_default(),
                        &format!("{}: objects[{i}]", self.file),
                    )?;
                    (vec![(o.mesh.clone(), Arc::new(mesh), None)], Vec::new())
                } else {
                    if o.params.is_some() {
                        return Err(
                            self.key_err(&k("params"), "applies only to builtin meshes".into())
                        );
                    }
                    let file = meshes.load(&base.join(&o.mesh), &textures)?;
                    notes.extend(file.notes);
                    let single = file.parts.len() == 1;
                    let parts = file
                        .parts
                        .into_iter()
                        .map(|part| {
                            // One part: the object keeps the file's name; several: each its
                            // group's after it.
                            let name = match single {
                                true => o.mesh.clone(),
                                false => format!("{}:{}", o.mesh, part.name),
                            };
                            (name, Arc::new(part.mesh), part.material)
                        })
                        .collect();
                    (parts, file.missing_materials)
                };
                for (_, mesh, _) in &parts.0 {
                    mesh.validate(&what)?;
                }
                cache.push((o.mesh.clone(), params_key, parts.clone()));
                parts
            };
            let (parts, missing) = parts;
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
                });
            }
        }
        if objects.is_empty() {
            return Err(EngineError::Scene(format!(
                "{}: the scene has no objects ([[objects]] in a file)",
                self.file
            )));
        }
        Ok((objects, notes))
    }

    /// An object's material: each term from the scene's `[objects.material]` where it gives
    /// it, else from the material the mesh file gives the part (`file`), checked as a scene
    /// file's value is (finite as f32, not negative).
    fn material(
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
    fn scene(&self, raw: RawScene, path: &Path, base: &Path, meshes: &MeshFiles) -> Result<Scene> {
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

        let lights = self.lights(&raw.lights)?;
        let (objects, notes) = self.objects(&raw.objects, base, meshes)?;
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

/// Whether `x` is finite as the f32 the GPU receives.
fn finite_f32(x: f64) -> bool {
    (x as f32).is_finite()
}

impl Scene {
    /// Load a scene file and its meshes with the default [`input::InputLimits`].
    pub fn load(path: &Path) -> Result<Scene> {
        Scene::load_with(path, &input::InputLimits::default())
    }

    /// Load a scene file and its meshes, each a regular file within `limits`.
    pub fn load_with(path: &Path, limits: &input::InputLimits) -> Result<Scene> {
        let text = input::read_text(path, "scene file", limits.scene_bytes, "")?;
        let base = path.parent().unwrap_or(Path::new("."));
        Scene::parse_with(&text, path, base, limits)
    }

    /// Parse scene text; `path` names it in messages, `base` resolves mesh paths.
    pub fn parse(text: &str, path: &Path, base: &Path) -> Result<Scene> {
        Scene::parse_with(text, path, base, &input::InputLimits::default())
    }

    /// [`Scene::parse`], reading meshes within `limits`.
    pub fn parse_with(
        text: &str,
        path: &Path,
        base: &Path,
        limits: &input::InputLimits,
    ) -> Result<Scene> {
        let meshes = MeshFiles::Disk {
            cap: limits.mesh_bytes,
        };
        Scene::parse_from(text, path, base, &meshes)
    }

    /// [`Scene::parse`] with the OBJ meshes taken from `meshes` (files, or texts embedded in a
    /// binary).
    pub fn parse_from(text: &str, path: &Path, base: &Path, meshes: &MeshFiles) -> Result<Scene> {
        let file = path.display().to_string();
        let raw: RawScene = toml::from_str(text).map_err(|e| {
            let msg = input::clip(&e.message().trim().replace('\n', " ")).into_owned();
            match e.span() {
                Some(span) => {
                    let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                    EngineError::Scene(format!("{file}:{line}: {msg}"))
                }
                None => EngineError::Scene(format!("{file}: {msg}")),
            }
        })?;
        Checker { file }.scene(raw, path, base, meshes)
    }

    /// The triangles of every object.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangle_count()).sum()
    }
}
