//! Scene files (TOML): camera, ambient light, lights and objects with materials. Unknown keys
//! are rejected; every error names the file and the line or key. Paths are relative to the
//! scene file.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat3, DMat4, DVec3};

pub mod builder;
internal!(gltf_file, obj_parts);
pub mod builtin;
mod checker;
pub mod input;
pub mod light;
pub mod mesh;
pub mod range;
pub mod surface;
pub mod texture;

use crate::error::{EngineError, Result};
pub use builder::{ObjectDesc, SceneBuilder};
use checker::Checker;
use checker::{RawAmbient, RawCamera, RawLight, RawMaterial, RawObject, RawScene};
pub use light::{Falloff, Light, LightKind, Spot, MIN_LIGHT_DISTANCE};
use mesh::Mesh;
use obj_parts::ObjFile;

/// The most lights a scene may have: the size of the shaders' light array, which lives in
/// the frame's uniform block (16 x 48 bytes) so that every fragment loops over the same
/// uniform count and reads its lights at constant offsets; more lights would need a light
/// list per tile (clustered shading), which the engine does not have.
pub const MAX_LIGHTS: usize = 16;

/// The largest image side accepted from a scene or the command line (device limits may be
/// lower; the renderer checks them too).
pub const MAX_IMAGE_SIDE: u32 = 16384;

#[derive(Clone, Debug, PartialEq)]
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

    /// This camera moved to frame the box `bounds` (world space, min and max) in an image of
    /// `aspect` (width over height): the same view direction, up and field of view, the
    /// target at the box's centre and the eye back along the view direction until the box's
    /// bounding sphere fits the narrower of the vertical and horizontal fields of view; near
    /// and far around the sphere. A box of no size is framed as a sphere of radius 1e-3.
    pub fn fitted(&self, (min, max): (DVec3, DVec3), aspect: f64) -> Camera {
        let centre = (min + max) * 0.5;
        // Guard (FIT_POINT): a box of one point has radius 0, the distance 0 and near = far;
        // the smallest radius keeps a usable frustum (the scene checks refuse smaller extents).
        let r = ((max - min).length() * 0.5).max(1e-3);
        let half_y = (self.fov_y_deg.to_radians() * 0.5).tan();
        let half = half_y.min(half_y * aspect).atan();
        let distance = r / half.sin();
        let forward = (self.target - self.eye).normalize();
        Camera {
            eye: centre - forward * distance,
            target: centre,
            near: ((distance - r) * 0.5).max(distance * 1e-4),
            far: (distance + r) * 2.0,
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
    /// It turns about its own y axis from frame to frame (`spin_deg_per_frame`); None: it
    /// stays at `transform`.
    pub spin: Option<Spin>,
}

/// An object turning about its y axis from frame to frame: frame f's transform is that of
/// `rotate_deg = [rx, ry + f * deg_per_frame, rz]` with its translation and scale (a scene
/// file's `spin_deg_per_frame`; frame 0 is the warm-up frame, the last of `--frames N` is N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spin {
    /// Degrees per frame about the object's y axis (after its x rotation, before its z one).
    pub deg_per_frame: f64,
    /// The object's translation.
    pub translate: DVec3,
    /// Its rotations about x, y and z, degrees, at frame 0.
    pub rotate_deg: DVec3,
    /// Its uniform scale.
    pub scale: f64,
}

impl Spin {
    /// The transform of frame `f`.
    pub fn transform(&self, f: f64) -> DMat4 {
        let r = self.rotate_deg + DVec3::new(0.0, f * self.deg_per_frame, 0.0);
        placement(self.translate, r, self.scale)
    }
}

/// Object to world from a translation, rotations about x, then y, then z (degrees) and a
/// uniform scale, as scene files give them.
pub fn placement(translate: DVec3, rotate_deg: DVec3, scale: f64) -> DMat4 {
    let rotation = DMat3::from_rotation_z(rotate_deg.z.to_radians())
        * DMat3::from_rotation_y(rotate_deg.y.to_radians())
        * DMat3::from_rotation_x(rotate_deg.x.to_radians());
    DMat4::from_translation(translate)
        * DMat4::from_mat3(rotation)
        * DMat4::from_scale(DVec3::splat(scale))
}

impl Object {
    /// Its transform at frame `f` (its spin applied).
    pub fn transform_at(&self, f: usize) -> DMat4 {
        self.spin.map_or(self.transform, |s| s.transform(f as f64))
    }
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

impl Scene {
    /// This scene as frame `f` of a sequence shows it, still: each spinning object at its
    /// frame-`f` transform, without its spin (the truth of that frame).
    pub fn at_frame(&self, f: usize) -> Scene {
        let mut s = self.clone();
        for o in &mut s.objects {
            o.transform = o.transform_at(f);
            o.spin = None;
        }
        s
    }

    /// The world-space axis-aligned box around every object's vertices (its transform
    /// applied): min and max; none where no object has a vertex.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let points = self.objects.iter().flat_map(|o| {
            o.mesh
                .positions
                .iter()
                .map(move |&p| o.transform.transform_point3(p))
        });
        points.fold(None, |b, p| match b {
            None => Some((p, p)),
            Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
        })
    }

    /// The camera moved to frame [`Scene::bounds`] at the scene's aspect ([`Camera::fitted`]):
    /// a model whose file sits far off the origin comes into view.
    pub fn fit_camera(&mut self) {
        if let Some(b) = self.bounds() {
            self.camera = self
                .camera
                .fitted(b, self.width as f64 / self.height as f64);
        }
    }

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
