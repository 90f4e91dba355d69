//! Scenes built in code, checked exactly as a scene file is: the same limits (at most
//! [`MAX_LIGHTS`](super::MAX_LIGHTS) lights, image sides up to
//! [`MAX_IMAGE_SIDE`](super::MAX_IMAGE_SIDE)), finite numbers that stay finite as f32, a usable
//! camera, meshes checked as OBJ files are. A refusal is one sentence naming the scene and the
//! field, as the loader names the file and the key.
//!
//! ```no_run
//! use anisophong::scene::{builtin::BuiltinParams, Material, ObjectDesc, SceneBuilder};
//! let scene = SceneBuilder::new("a sphere")
//!     .camera([0.0, 1.0, 3.0], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
//!     .directional([0.3, 1.0, 0.5], [1.0; 3])
//!     .object(ObjectDesc::builtin("sphere", BuiltinParams::default(), Material::grey(0.6, 0.3, 50.0)))
//!     .build()?;
//! # Ok::<(), anisophong::EngineError>(())
//! ```
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::builtin::BuiltinParams;
use super::mesh::Mesh;
use super::{
    Checker, Falloff, Light, LightKind, Material, MeshFiles, RawAmbient, RawCamera, RawLight,
    RawMaterial, RawObject, RawScene, Scene,
};
use crate::error::{EngineError, Result};
use crate::scene::input::InputLimits;

/// Where an object's mesh comes from.
#[derive(Clone, Debug)]
pub enum MeshSource {
    /// A procedural mesh ([`super::builtin::NAMES`]) with its parameters.
    Builtin {
        /// One of [`super::builtin::NAMES`].
        name: String,
        /// Its tessellation and shape.
        params: BuiltinParams,
    },
    /// A mesh file, OBJ or glTF 2.0 (`.gltf`, `.glb`) by its extension as in a scene file,
    /// read within the builder's [`InputLimits`] (relative paths from the working directory).
    File(PathBuf),
    /// A mesh the caller made; checked as a file's mesh is.
    Mesh(Arc<Mesh>),
}

/// One object of a [`SceneBuilder`]: a mesh, its placement and its material.
#[derive(Clone, Debug)]
pub struct ObjectDesc {
    /// The mesh.
    pub mesh: MeshSource,
    /// Translation (world units), applied last.
    pub translate: [f64; 3],
    /// Rotations about x, then y, then z, in degrees.
    pub rotate_deg: [f64; 3],
    /// Uniform scale, applied first; positive.
    pub scale: f64,
    /// The Phong material, whose every term replaces the file's; `None`: a file's own
    /// materials (its MTL's or glTF's, group by group; refused in one sentence where the file
    /// gives none).
    pub material: Option<Material>,
    /// An albedo texture (PNG or JPEG; relative paths from the working directory) that
    /// replaces the file's, as a scene file's `material.texture`.
    pub texture: Option<PathBuf>,
    /// Degrees per frame about its y axis ([`super::Spin`]; 0: still).
    pub spin_deg_per_frame: f64,
}

impl ObjectDesc {
    fn with(mesh: MeshSource, material: Option<Material>) -> ObjectDesc {
        ObjectDesc {
            mesh,
            translate: [0.0; 3],
            rotate_deg: [0.0; 3],
            scale: 1.0,
            material,
            texture: None,
            spin_deg_per_frame: 0.0,
        }
    }

    /// A builtin mesh (`name` one of [`super::builtin::NAMES`]).
    pub fn builtin(name: &str, params: BuiltinParams, material: Material) -> ObjectDesc {
        let name = name.to_string();
        ObjectDesc::with(MeshSource::Builtin { name, params }, Some(material))
    }

    /// A mesh file, OBJ or glTF, with the file's own materials (and textures): its MTL's
    /// `Ka`, `Kd`, `Ks`, `Ns`, `map_Kd`, or glTF's metallic-roughness mapped to formula (1).
    /// [`ObjectDesc::material`] replaces them.
    pub fn file(path: impl Into<PathBuf>) -> ObjectDesc {
        ObjectDesc::with(MeshSource::File(path.into()), None)
    }

    /// A mesh file (OBJ or glTF) with `material` replacing the file's: `ObjectDesc::file(path)
    /// .material(material)`.
    pub fn obj(path: impl Into<PathBuf>, material: Material) -> ObjectDesc {
        ObjectDesc::file(path).material(material)
    }

    /// A mesh made in code.
    pub fn mesh(mesh: Arc<Mesh>, material: Material) -> ObjectDesc {
        ObjectDesc::with(MeshSource::Mesh(mesh), Some(material))
    }

    /// With `material`, every term of which replaces the file's.
    pub fn material(mut self, material: Material) -> ObjectDesc {
        self.material = Some(material);
        self
    }

    /// With the albedo texture at `path` (PNG or JPEG), which replaces the file's and needs
    /// the mesh's texture coordinates.
    pub fn texture(mut self, path: impl Into<PathBuf>) -> ObjectDesc {
        self.texture = Some(path.into());
        self
    }

    /// Moved by `t`.
    pub fn translate(mut self, t: [f64; 3]) -> ObjectDesc {
        self.translate = t;
        self
    }

    /// Rotated by `deg` (x, then y, then z).
    pub fn rotate_deg(mut self, deg: [f64; 3]) -> ObjectDesc {
        self.rotate_deg = deg;
        self
    }

    /// Scaled by `s`.
    pub fn scale(mut self, s: f64) -> ObjectDesc {
        self.scale = s;
        self
    }

    /// Turning by `deg` degrees a frame about its y axis (a scene file's
    /// `spin_deg_per_frame`).
    pub fn spin(mut self, deg: f64) -> ObjectDesc {
        self.spin_deg_per_frame = deg;
        self
    }
}

impl Material {
    /// A grey material: ambient 0.1, diffuse `kd`, specular `ks`, exponent `shininess`.
    pub fn grey(kd: f64, ks: f64, shininess: f64) -> Material {
        use glam::DVec3;
        Material {
            ka: DVec3::splat(0.1),
            kd: DVec3::splat(kd),
            ks: DVec3::splat(ks),
            shininess,
            double_sided: true,
        }
    }
}

/// A scene described in code; [`SceneBuilder::build`] checks it as [`Scene::load`] checks a
/// file and returns the same [`Scene`].
#[derive(Clone, Debug)]
pub struct SceneBuilder {
    name: String,
    width: Option<u32>,
    height: Option<u32>,
    camera: Option<RawCamera>,
    near_far: (Option<f64>, Option<f64>),
    ambient: Option<[f64; 3]>,
    lights: Vec<RawLight>,
    objects: Vec<ObjectDesc>,
    limits: InputLimits,
}

impl SceneBuilder {
    /// An empty scene; `name` names it in messages (and becomes [`Scene::path`]).
    pub fn new(name: &str) -> SceneBuilder {
        SceneBuilder {
            name: name.to_string(),
            width: None,
            height: None,
            camera: None,
            near_far: (None, None),
            ambient: None,
            lights: Vec::new(),
            objects: Vec::new(),
            limits: InputLimits::default(),
        }
    }

    /// The image size a renderer uses by default (512 x 512 when not set).
    pub fn size(mut self, width: u32, height: u32) -> SceneBuilder {
        (self.width, self.height) = (Some(width), Some(height));
        self
    }

    /// The camera (required): eye, target, up, vertical field of view in degrees.
    pub fn camera(mut self, eye: [f64; 3], target: [f64; 3], up: [f64; 3], fov_y_deg: f64) -> Self {
        self.camera = Some(RawCamera {
            eye,
            target,
            up,
            fov_y_deg,
            near: None,
            far: None,
        });
        self
    }

    /// The depth range (0.01 to 100 when not set).
    pub fn near_far(mut self, near: f64, far: f64) -> SceneBuilder {
        self.near_far = (Some(near), Some(far));
        self
    }

    /// Ambient light intensity (none when not set).
    pub fn ambient(mut self, intensity: [f64; 3]) -> SceneBuilder {
        self.ambient = Some(intensity);
        self
    }

    /// A directional light; `direction` points from the surface towards the light.
    pub fn directional(mut self, direction: [f64; 3], intensity: [f64; 3]) -> SceneBuilder {
        self.lights.push(RawLight {
            kind: "directional".into(),
            direction: Some(direction),
            position: None,
            intensity,
            falloff: None,
            range: None,
            inner_cone_deg: None,
            outer_cone_deg: None,
        });
        self
    }

    /// A point light (no falloff).
    pub fn point(mut self, position: [f64; 3], intensity: [f64; 3]) -> SceneBuilder {
        self.lights.push(RawLight {
            kind: "point".into(),
            direction: None,
            position: Some(position),
            intensity,
            falloff: None,
            range: None,
            inner_cone_deg: None,
            outer_cone_deg: None,
        });
        self
    }

    /// A light of any kind and falloff ([`Light::directional`], [`Light::point`],
    /// [`Light::spot`]), checked at [`SceneBuilder::build`] as a scene file's `[[lights]]`
    /// entry.
    pub fn light(mut self, light: Light) -> SceneBuilder {
        let (direction, position, cone) = match light.kind {
            LightKind::Directional(d) => (Some(d.to_array()), None, None),
            LightKind::Point(p) => (None, Some(p.to_array()), None),
            LightKind::Spot(s) => (
                Some(s.direction.to_array()),
                Some(s.position.to_array()),
                Some((s.inner_cone_deg, s.outer_cone_deg)),
            ),
        };
        let (falloff, range) = match light.falloff {
            Falloff::None => (None, None),
            Falloff::InverseSquare { range } => (Some("inverse_square".to_string()), range),
        };
        self.lights.push(RawLight {
            kind: match light.kind {
                LightKind::Directional(_) => "directional".into(),
                LightKind::Point(_) => "point".into(),
                LightKind::Spot(_) => "spot".into(),
            },
            direction,
            position,
            intensity: light.intensity.to_array(),
            falloff,
            range,
            inner_cone_deg: cone.map(|c| c.0),
            outer_cone_deg: cone.map(|c| c.1),
        });
        self
    }

    /// An object.
    pub fn object(mut self, object: ObjectDesc) -> SceneBuilder {
        self.objects.push(object);
        self
    }

    /// The caps on mesh files read by [`MeshSource::File`] (the loader's defaults when not
    /// set).
    pub fn limits(mut self, limits: InputLimits) -> SceneBuilder {
        self.limits = limits;
        self
    }

    /// The scene, every value checked as a scene file's are.
    pub fn build(self) -> Result<Scene> {
        let file = format!("scene '{}'", self.name);
        let camera = self.camera.ok_or_else(|| {
            EngineError::Scene(format!(
                "{file}: has no camera (SceneBuilder::camera is required)"
            ))
        })?;
        let objects = self.objects.into_iter().map(raw_object).collect();
        let raw = RawScene {
            width: self.width,
            height: self.height,
            camera: RawCamera {
                near: self.near_far.0,
                far: self.near_far.1,
                ..camera
            },
            ambient: self.ambient.map(|intensity| RawAmbient { intensity }),
            lights: self.lights,
            objects,
        };
        let meshes = MeshFiles::Disk {
            cap: self.limits.mesh_bytes,
        };
        let path = PathBuf::from(&self.name);
        Checker { file }.scene(raw, &path, Path::new(""), &meshes)
    }
}

/// The form a scene file's object takes, so that the file's checks are the builder's.
fn raw_object(o: ObjectDesc) -> RawObject {
    let (mesh, params, given) = match o.mesh {
        MeshSource::Builtin { name, params } => (format!("builtin:{name}"), Some(params), None),
        MeshSource::File(path) => (path.display().to_string(), None, None),
        MeshSource::Mesh(m) => ("(mesh made in code)".to_string(), None, Some(m)),
    };
    let texture = o.texture.map(|t| t.display().to_string());
    let material = match o.material {
        Some(m) => Some(RawMaterial {
            ka: Some(m.ka.to_array()),
            kd: Some(m.kd.to_array()),
            ks: Some(m.ks.to_array()),
            shininess: Some(m.shininess),
            double_sided: Some(m.double_sided),
            texture,
        }),
        None => texture.map(|t| RawMaterial {
            ka: None,
            kd: None,
            ks: None,
            shininess: None,
            double_sided: None,
            texture: Some(t),
        }),
    };
    RawObject {
        mesh,
        translate: Some(o.translate),
        rotate_deg: Some(o.rotate_deg),
        scale: Some(o.scale),
        spin_deg_per_frame: Some(o.spin_deg_per_frame),
        params,
        material,
        given,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Spot;
    use glam::DVec3;

    fn one_sphere() -> SceneBuilder {
        SceneBuilder::new("test")
            .camera([0.0, 1.0, 3.0], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
            .directional([0.3, 1.0, 0.5], [1.0; 3])
            .object(ObjectDesc::builtin(
                "sphere",
                BuiltinParams::default(),
                Material::grey(0.6, 0.3, 50.0),
            ))
    }

    fn refusal(b: SceneBuilder) -> String {
        b.build().expect_err("must be refused").to_string()
    }

    #[test]
    fn more_lights_than_the_shaders_hold_are_refused_in_one_sentence() {
        let mut b = one_sphere();
        for _ in 0..super::super::MAX_LIGHTS {
            b = b.point([0.0, 2.0, 0.0], [0.1; 3]);
        }
        let e = refusal(b);
        assert_eq!(e, "scene 'test': key 'lights' has 17 entries; at most 16");
    }

    #[test]
    fn bad_values_name_the_field() {
        let e = refusal(one_sphere().ambient([f64::NAN, 0.0, 0.0]));
        assert!(
            e.contains("'ambient.intensity' has a non-finite number"),
            "{e}"
        );
        let e = refusal(one_sphere().camera([0.0; 3], [0.0; 3], [0.0, 1.0, 0.0], 45.0));
        assert!(e.contains("'camera.target' must differ"), "{e}");
        let e = refusal(one_sphere().object(ObjectDesc::builtin(
            "sphere",
            BuiltinParams::default(),
            Material::grey(0.5, 0.5, -1.0),
        )));
        assert!(
            e.contains("'objects[1].material.shininess' must not be negative"),
            "{e}"
        );
        let e = refusal(one_sphere().size(0, 10));
        assert!(e.contains("'width' must be from 1"), "{e}");
        let e = refusal(SceneBuilder::new("x").object(ObjectDesc::builtin(
            "cube",
            BuiltinParams::default(),
            Material::grey(0.5, 0.5, 1.0),
        )));
        assert_eq!(
            e,
            "scene 'x': has no camera (SceneBuilder::camera is required)"
        );
        let e = refusal(
            one_sphere().object(
                ObjectDesc::builtin(
                    "cube",
                    BuiltinParams::default(),
                    Material::grey(0.5, 0.5, 1.0),
                )
                .scale(1e39),
            ),
        );
        assert!(e.contains("'objects[1].scale'"), "{e}");
    }

    #[test]
    fn light_falloffs_are_built_and_checked() {
        let lamp = |range| Light::point(DVec3::Y, DVec3::ONE, Falloff::InverseSquare { range });
        let s = one_sphere().light(lamp(Some(4.0))).build().unwrap();
        assert_eq!(
            s.lights[1].falloff,
            Falloff::InverseSquare { range: Some(4.0) }
        );
        let e = refusal(one_sphere().light(lamp(Some(-1.0))));
        assert!(
            e.contains("'lights[1].range' must be positive, got -1"),
            "{e}"
        );
        let e = refusal(one_sphere().light(lamp(Some(f64::NAN))));
        assert!(
            e.contains("'lights[1].range' is not a finite number"),
            "{e}"
        );
        let directional = Light {
            falloff: Falloff::InverseSquare { range: None },
            ..Light::directional(DVec3::Y, DVec3::ONE)
        };
        let e = refusal(one_sphere().light(directional));
        assert!(
            e.contains("'lights[1].falloff' is for point and spot lights"),
            "{e}"
        );
        // The factor: 1 / d^2, windowed by (1 - (d / r)^4)^2, and 1 / 0.01^2 nearer than 0.01.
        let f = |range, d: f64| Falloff::InverseSquare { range }.factor(d * d);
        assert_eq!(f(None, 2.0), 0.25);
        assert_eq!(f(None, 0.0), 1e4);
        assert!((f(Some(1.0), 0.5) - (1.0 - 0.0625f64).powi(2) / 0.25).abs() < 1e-15);
        assert_eq!(f(Some(1.0), 1.0), 0.0);
        assert_eq!(f(Some(1.0), 7.0), 0.0);
        assert_eq!(Falloff::None.factor(0.0), 1.0);
    }

    #[test]
    fn spot_lights_are_built_and_their_cones_checked_in_one_sentence() {
        let spot = |inner: f64, outer: f64, direction: DVec3| {
            let cone = Spot {
                position: DVec3::Y * 2.0,
                direction,
                inner_cone_deg: inner,
                outer_cone_deg: outer,
            };
            Light::spot(cone, DVec3::ONE, Falloff::InverseSquare { range: None })
        };
        // Every bound KHR_lights_punctual allows, 90 degrees included, round trips.
        for (inner, outer) in [(0.0, 45.0), (20.0, 21.0), (89.0, 90.0)] {
            let s = one_sphere()
                .light(spot(inner, outer, DVec3::NEG_Y * 3.0))
                .build()
                .unwrap();
            let LightKind::Spot(c) = s.lights[1].kind else {
                panic!("not a spot: {:?}", s.lights[1].kind);
            };
            assert_eq!((c.inner_cone_deg, c.outer_cone_deg), (inner, outer));
            // The direction is normalised.
            assert!((c.direction - DVec3::NEG_Y).length() < 1e-15);
        }
        for (light, key, why) in [
            (
                spot(30.0, 30.0, DVec3::NEG_Y),
                "inner_cone_deg",
                "below outer_cone_deg (30",
            ),
            (
                spot(-1.0, 30.0, DVec3::NEG_Y),
                "inner_cone_deg",
                "at least 0",
            ),
            (
                spot(10.0, 91.0, DVec3::NEG_Y),
                "outer_cone_deg",
                "must be in (0, 90]",
            ),
            (
                spot(10.0, 30.0, DVec3::ZERO),
                "direction",
                "must not be zero-length",
            ),
        ] {
            let e = refusal(one_sphere().light(light));
            assert!(
                e.contains(&format!("'lights[1].{key}' ")) && e.contains(why),
                "{e}"
            );
        }
    }

    #[test]
    fn a_spin_is_kept_with_the_objects_placement_and_bounded() {
        let sphere = || {
            ObjectDesc::builtin(
                "sphere",
                BuiltinParams::default(),
                Material::grey(0.5, 0.5, 9.0),
            )
            .translate([1.0, 2.0, 3.0])
            .rotate_deg([10.0, 20.0, 30.0])
            .scale(2.0)
        };
        let s = one_sphere().object(sphere().spin(-180.0)).build().unwrap();
        let spin = s.objects[1].spin.expect("a spin");
        assert_eq!(spin.deg_per_frame, -180.0);
        assert_eq!(spin.transform(0.0), s.objects[1].transform);
        // Still objects have none, and 0 is still.
        assert!(s.objects[0].spin.is_none());
        let s = one_sphere().object(sphere().spin(0.0)).build().unwrap();
        assert!(s.objects[1].spin.is_none());
        let e = refusal(one_sphere().object(sphere().spin(180.5)));
        assert!(
            e.contains("'objects[1].spin_deg_per_frame' must be within [-180, 180]"),
            "{e}"
        );
    }

    #[test]
    fn a_mesh_made_in_code_is_checked_as_a_file_mesh_is() {
        let mut mesh = (*one_sphere().build().unwrap().objects[0].mesh).clone();
        mesh.positions[0].x = f64::INFINITY;
        let e = refusal(one_sphere().object(ObjectDesc::mesh(
            Arc::new(mesh),
            Material::grey(0.5, 0.5, 1.0),
        )));
        assert!(
            e.contains("objects[1].mesh '(mesh made in code)': vertex 0 has a non-finite"),
            "{e}"
        );
        let empty = refusal(SceneBuilder::new("e").camera(
            [0.0, 1.0, 3.0],
            [0.0; 3],
            [0.0, 1.0, 0.0],
            45.0,
        ));
        assert!(empty.contains("has no objects"), "{empty}");
    }
}
