//! A scene made ready for one render: image size fixed, the subdivision pre-pass run where the
//! mode needs it, the view matrix computed. Shared by the GPU renderer and the CPU reference
//! so that both see exactly the same triangles.
use std::sync::Arc;

use glam::{DMat4, DVec3};

use crate::error::{EngineError, Result};
use crate::options::ShadingOptions;
use crate::render::inputs::ObjectState;
use crate::render::subdivide::{subdivide, SubdivStats};
use crate::scene::range;
use crate::scene::texture::Texture;
use crate::scene::{Camera, Light, Object, Scene, MAX_IMAGE_SIDE};

#[derive(Clone, Debug)]
/// A scene made ready to draw: size fixed, meshes through the subdivision pre-pass where the
/// options read the enlarged field.
pub struct PreparedScene {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The camera every frame starts from.
    pub camera: Camera,
    /// Its world-to-view matrix.
    pub view: DMat4,
    /// Ambient intensity.
    pub ambient: DVec3,
    /// The lights (at most `scene::MAX_LIGHTS`).
    pub lights: Vec<Light>,
    /// The objects, with their meshes as drawn.
    pub objects: Vec<Object>,
    /// What the subdivision pre-pass did.
    pub subdiv: SubdivStats,
    /// The depth of the subdivision pre-pass the meshes went through (`None`: as loaded). A
    /// technique that reads the enlarged field needs it (`Renderer::check` refuses one that
    /// would draw a scene not prepared for it).
    pub subdivision: Option<u32>,
    /// The distinct albedo textures of the objects (one `Arc` each), first use first: the
    /// layers of the GPU's texture array (render/gpu_textures.rs).
    pub textures: Vec<Arc<Texture>>,
    /// Each object's layer in `textures` (None: untextured).
    pub(crate) texture_layers: Vec<Option<u32>>,
    /// Each object's bounding sphere in object space (centre, radius; `scene::range`): frustum
    /// culling and the range checks of every frame.
    pub(crate) bounds: Vec<(DVec3, f64)>,
}

impl PreparedScene {
    /// Every object's state at frame `f` of a sequence where an object spins (scene files'
    /// `spin_deg_per_frame`: [`Object::transform_at`]); none where no object does (the
    /// prepared transforms are every frame's).
    pub fn states_at(&self, f: usize) -> Option<Vec<ObjectState>> {
        self.objects.iter().any(|o| o.spin.is_some()).then(|| {
            let state = |o: &Object| ObjectState {
                transform: o.transform_at(f),
                material: o.material,
            };
            self.objects.iter().map(state).collect()
        })
    }

    /// The same scene seen from `camera`: the meshes shared (their `Arc`s), nothing prepared
    /// again (a moving sequence's truth: one preparation, the camera per frame).
    pub fn seen_from(&self, camera: &Camera) -> PreparedScene {
        PreparedScene {
            camera: camera.clone(),
            view: camera.view(),
            ..self.clone()
        }
    }

    /// Check the scene seen from `camera` (with `inputs`' objects, lights and ambient light
    /// where given) against the range the GPU's f32 arithmetic holds (`scene::range`): every
    /// object's extent and distance from the eye, every point light's distance, the radiance.
    /// `Err` is a sentence naming the object or light.
    pub(crate) fn check_range(
        &self,
        camera: &Camera,
        inputs: Option<&crate::render::FrameInputs>,
    ) -> std::result::Result<(), String> {
        let object = |i: usize| match inputs {
            Some(f) => f.object(self, i),
            None => (self.objects[i].transform, self.objects[i].material),
        };
        for (i, o) in self.objects.iter().enumerate() {
            range::check_object(self.bounds[i], &object(i).0, camera.eye)
                .map_err(|e| format!("object '{}' (objects[{i}]): {e}", o.name))?;
        }
        let lights = inputs.map_or(&self.lights[..], |f| f.lights_of(self));
        let ambient = inputs.map_or(self.ambient, |f| f.ambient_of(self));
        range::check_lights(lights, camera.eye)?;
        range::check_radiance(
            ambient,
            lights,
            (0..self.objects.len()).map(|i| (self.objects[i].name.as_str(), object(i).1)),
        )
    }

    /// [`PreparedScene::check_range`] of objects `rows` alone (as they are), with `lights`
    /// and `ambient`: a live scene's frame where only they changed.
    pub(crate) fn check_range_of(
        &self,
        camera: &Camera,
        rows: &[usize],
        (lights, ambient): (&[Light], DVec3),
    ) -> std::result::Result<(), String> {
        for &i in rows {
            let o = &self.objects[i];
            range::check_object(self.bounds[i], &o.transform, camera.eye)
                .map_err(|e| format!("object '{}' (objects[{i}]): {e}", o.name))?;
        }
        let materials = rows
            .iter()
            .map(|&i| (self.objects[i].name.as_str(), self.objects[i].material));
        range::check_radiance(ambient, lights, materials)
    }

    /// Whether an object has a texture.
    pub(crate) fn textured(&self) -> bool {
        !self.textures.is_empty()
    }

    /// The triangles drawn: every object's.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangle_count()).sum()
    }

    /// The distinct meshes (objects sharing one `Arc` share its upload), first use first.
    pub(crate) fn distinct_meshes(&self) -> Vec<&Arc<crate::scene::mesh::Mesh>> {
        let mut seen = std::collections::HashSet::new();
        self.objects
            .iter()
            .map(|o| &o.mesh)
            .filter(|m| seen.insert(Arc::as_ptr(m)))
            .collect()
    }
}

/// Prepare `scene` once for every technique of a set (`options`, each validated): a viewer or a
/// game that switches between them uploads the result once and draws it with any of them. The
/// meshes are those the most demanding one needs: after the subdivision pre-pass of the
/// deepest `max_subdiv` among those that read the enlarged field, as loaded where none does.
/// A technique that does not read the field then draws the subdivided mesh, the same surface
/// in more triangles, and its image is not the one of the mesh as loaded: Phong's vertex
/// normals are interpolated over the smaller triangles, which moves tight highlights (measured
/// by `a_scene_prepared_for_a_set_of_techniques_serves_each_with_one_upload`, its numbers in
/// the README's "Using the library"). Where that matters, prepare once per mesh it needs
/// (a viewer keeps both uploads: samples/src/viewer.rs).
/// `size` overrides the scene's image size. An empty set is refused.
pub fn prepare_for(
    scene: &Scene,
    options: &[&ShadingOptions],
    size: Option<(u32, u32)>,
) -> Result<Arc<PreparedScene>> {
    for o in options {
        o.validate()?;
    }
    let deepest = options
        .iter()
        .filter(|o| o.subdivides())
        .max_by_key(|o| o.max_subdiv)
        .or(options.first());
    match deepest {
        Some(o) => prepare(scene, o, size),
        None => Err(EngineError::options(
            "prepare_for needs at least one technique's options",
        )),
    }
}

/// Prepare `scene` for `opts`; `size` overrides the scene's image size.
pub fn prepare(
    scene: &Scene,
    opts: &ShadingOptions,
    size: Option<(u32, u32)>,
) -> Result<Arc<PreparedScene>> {
    opts.validate()?;
    let (width, height) = size.unwrap_or((scene.width, scene.height));
    for (name, v) in [("width", width), ("height", height)] {
        if v == 0 || v > MAX_IMAGE_SIDE {
            return Err(EngineError::option(format!(
                "{{the image {name}|--{name}}} {v} is out of range; it must be from 1 to \
                 {MAX_IMAGE_SIDE}"
            )));
        }
    }
    let mut subdiv = SubdivStats {
        input_triangles: scene.triangle_count(),
        ..Default::default()
    };
    let mut objects = scene.objects.clone();
    if opts.subdivides() {
        let mut done: Vec<(
            *const crate::scene::mesh::Mesh,
            Arc<crate::scene::mesh::Mesh>,
            SubdivStats,
        )> = Vec::new();
        for o in &mut objects {
            let key = Arc::as_ptr(&o.mesh);
            let (mesh, s) = match done.iter().find(|(k, _, _)| *k == key) {
                Some((_, m, s)) => (m.clone(), *s),
                None => {
                    let (m, s) = subdivide(&o.mesh, opts.max_subdiv);
                    let m = Arc::new(m);
                    done.push((key, m.clone(), s));
                    (m, s)
                }
            };
            subdiv.split_triangles += s.split_triangles;
            subdiv.unresolved += s.unresolved;
            subdiv.levels = subdiv.levels.max(s.levels);
            subdiv.stopped_at_budget |= s.stopped_at_budget;
            o.mesh = mesh;
        }
    }
    let mut textures: Vec<Arc<Texture>> = Vec::new();
    let texture_layers: Vec<Option<u32>> = objects
        .iter()
        .map(|o| {
            let t = o.texture.as_ref()?;
            let layer = match textures.iter().position(|u| Arc::ptr_eq(u, t)) {
                Some(i) => i,
                None => {
                    textures.push(t.clone());
                    textures.len() - 1
                }
            };
            Some(layer as u32)
        })
        .collect();
    // The GPU's texture array has one size: textures of different sizes are scaled to the
    // largest of them here, once, so that the GPU, the truth and the CPU twin all read the
    // same texels.
    let (tw, th) = textures
        .iter()
        .fold((0, 0), |(w, h), t| (w.max(t.width()), h.max(t.height())));
    if textures.iter().any(|t| (t.width(), t.height()) != (tw, th)) {
        textures = textures
            .iter()
            .map(|t| Arc::new(t.resized(tw, th)))
            .collect();
        for (o, layer) in objects.iter_mut().zip(&texture_layers) {
            if let Some(l) = layer {
                o.texture = Some(textures[*l as usize].clone());
            }
        }
    }
    // Each mesh's sphere once, however many objects share it.
    let mut spheres: Vec<(*const crate::scene::mesh::Mesh, (DVec3, f64))> = Vec::new();
    let bounds: Vec<(DVec3, f64)> = objects
        .iter()
        .map(|o| {
            let key = Arc::as_ptr(&o.mesh);
            match spheres.iter().find(|(k, _)| *k == key) {
                Some((_, b)) => *b,
                None => {
                    let b = range::bounding_sphere(&o.mesh.positions);
                    spheres.push((key, b));
                    b
                }
            }
        })
        .collect();
    let mut prepared = PreparedScene {
        width,
        height,
        camera: scene.camera.clone(),
        view: scene.camera.view(),
        ambient: scene.ambient,
        lights: scene.lights.clone(),
        objects,
        subdiv,
        subdivision: opts.subdivides().then_some(opts.max_subdiv),
        textures,
        texture_layers,
        bounds,
    };
    prepared.subdiv.output_triangles = prepared.triangle_count();
    prepared
        .check_range(&prepared.camera, None)
        .map_err(|e| EngineError::Scene(format!("{}: {e}", scene.path.display())))?;
    Ok(Arc::new(prepared))
}
