//! Live objects (issue 42, item 2): a [`LiveScene`] is a GPU scene whose objects a game adds,
//! removes, moves, re-materials and hides between frames through [`ObjectHandle`]s, and
//! [`Renderer::record_live`] draws it writing only what changed.
//!
//! The meshes stay as uploaded (an added object is an instance of a mesh the scene has: its
//! vertices, indices and per-triangle records are shared, so instancing is kept); an object is
//! a row of the scene's per-object tables (transform, material, bounds, draw), and a removed
//! one is hidden and its row reused. Every change bumps the scene's version and is logged;
//! each frame in flight ([`LiveFrame`]) remembers the version, camera, lights and draw order
//! its buffers hold, so a frame where nothing changed writes no object record and culls
//! nothing again (the draws of the last cull are kept), and a frame where some objects changed
//! writes only theirs (the dirty range of that frame in flight) where the draw order stayed.
//! What rewrites every record: a camera that moved (the records hold each object's model-view
//! matrix), a change of the draw order (an object added, removed, hidden, shown, or culled
//! differently), and TAA, whose jitter turns the camera every frame (its frames go through
//! `record_inputs`' path: docs/benchmarks/game-loop.md, "Live objects").
use std::collections::VecDeque;

use ash::vk;
use glam::{DMat4, DVec3};

use super::draw::{runs_instances, visible_objects, DrawTarget, Frustum, ObjectDraw, RecordStats};
use super::frames::FrameData;
use super::inputs::{FrameInputs, ObjectState};
use super::record::check_target;
use super::{GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::scene::{Camera, Light, Material};

/// The changes a live scene remembers; a frame in flight older than the oldest is rewritten
/// whole.
const LOG_CHANGES: usize = 4096;

/// One object of a [`LiveScene`]: its row and the generation of the row when it was made (a
/// handle to a removed object, whose row may hold another since, is refused).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ObjectHandle {
    row: u32,
    generation: u32,
}

impl ObjectHandle {
    /// The object's row in the scene's per-object tables (its index in the prepared scene's
    /// objects).
    pub fn index(&self) -> usize {
        self.row as usize
    }
}

/// The last cull: the camera, size and scene version it was made for, its draws (in draw
/// order) and each row's place among them.
struct Cull {
    key: (Camera, (u32, u32), u64),
    draws: Vec<ObjectDraw>,
    instanced: bool,
    /// Row -> draw position (`u32::MAX`: not drawn).
    position: Vec<u32>,
    /// Bumped when a cull's draw order differs from the one before.
    order: u64,
}

/// The live scenes made so far: each one's id, so that a frame in flight made for one is
/// rewritten whole, not patched, when it records another.
static LIVE_SCENES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A GPU scene whose objects change between frames (the module's note).
pub struct LiveScene {
    id: u64,
    scene: GpuScene,
    generations: Vec<u32>,
    free: Vec<u32>,
    version: u64,
    /// The version of the last change of which objects there are or which are drawn (an add,
    /// a remove, a visibility): a cull or a range check made since stands but for the rows
    /// changed after it.
    set_version: u64,
    /// (version, row) of the last changes, oldest first; `log_start`: the version before the
    /// oldest kept.
    log: VecDeque<(u64, u32)>,
    log_start: u64,
    lights: Vec<Light>,
    ambient: DVec3,
    lights_version: u64,
    cull: Option<Cull>,
    /// The (options, camera, version, lights version) last checked against the device and the
    /// range the shaders hold.
    checked: Option<(crate::options::ShadingOptions, Camera, u64, u64)>,
}

/// One frame in flight of a live scene: its buffers and what they hold.
pub struct LiveFrame {
    data: FrameData,
    written: Option<Written>,
    records_written: usize,
}

/// What a frame in flight's buffers hold: the records of the scene at `version` seen from
/// `camera` on a target of `size`, in the draw order of cull `order` (the frame block, with
/// the lights, is written every frame).
struct Written {
    scene: u64,
    camera: Camera,
    size: (u32, u32),
    version: u64,
    order: u64,
}

impl LiveFrame {
    /// Objects whose records the last frame wrote (its dirty range; every drawn object when
    /// the frame was rewritten whole).
    pub fn records_written(&self) -> usize {
        self.records_written
    }
}

impl LiveScene {
    /// A live scene of `scene`'s objects (their handles: [`LiveScene::handles`]).
    pub fn new(scene: GpuScene) -> LiveScene {
        let prepared = scene.scene().clone();
        let n = prepared.objects.len();
        LiveScene {
            id: LIVE_SCENES.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            generations: vec![0; n],
            free: Vec::new(),
            version: 0,
            set_version: 0,
            log: VecDeque::new(),
            log_start: 0,
            lights: prepared.lights.clone(),
            ambient: prepared.ambient,
            lights_version: 0,
            cull: None,
            checked: None,
            scene,
        }
    }

    /// The GPU scene it draws.
    pub fn gpu_scene(&self) -> &GpuScene {
        &self.scene
    }

    /// Per-frame buffers for one frame in flight of this scene (one per frame in flight).
    pub fn frame(&self, renderer: &Renderer) -> Result<LiveFrame> {
        Ok(LiveFrame {
            data: renderer.frame_data(&self.scene)?,
            written: None,
            records_written: 0,
        })
    }

    /// The handles of the objects it holds, in row order.
    pub fn handles(&self) -> Vec<ObjectHandle> {
        let free: std::collections::HashSet<u32> = self.free.iter().copied().collect();
        (0..self.generations.len())
            .filter(|&r| !free.contains(&(r as u32)))
            .map(|r| ObjectHandle {
                row: r as u32,
                generation: self.generations[r],
            })
            .collect()
    }

    /// Objects it holds (hidden ones included; removed ones not).
    pub fn len(&self) -> usize {
        self.generations.len() - self.free.len()
    }

    /// Whether it holds no object.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The objects drawn (neither hidden nor removed), in row order, as a prepared scene of
    /// their own seen from `camera`: a fresh upload of it draws what [`Renderer::record_live`]
    /// draws (the truth of a live frame, or a snapshot to keep).
    pub fn snapshot(&self, camera: &Camera) -> super::PreparedScene {
        let p = self.scene.scene();
        let keep: Vec<usize> = (0..p.objects.len())
            .filter(|&r| !self.scene.hidden[r])
            .collect();
        super::PreparedScene {
            objects: keep.iter().map(|&r| p.objects[r].clone()).collect(),
            texture_layers: keep.iter().map(|&r| p.texture_layers[r]).collect(),
            bounds: keep.iter().map(|&r| p.bounds[r]).collect(),
            lights: self.lights.clone(),
            ambient: self.ambient,
            ..p.seen_from(camera)
        }
    }

    /// The scene's version: bumped by every change of its objects (a frame that finds it and
    /// its camera unchanged writes no record; the lights are in the frame block, written
    /// every frame).
    pub fn version(&self) -> u64 {
        self.version
    }

    fn row(&self, h: ObjectHandle) -> Result<usize> {
        let r = h.row as usize;
        match self.generations.get(r) {
            // A removed row's generation moved on (remove), so no handle names it until an add
            // reuses it and hands out the new generation.
            Some(&g) if g == h.generation => Ok(r),
            _ => Err(EngineError::options(format!(
                "object handle {} (generation {}) names no object of this live scene (it was \
                 removed)",
                h.row, h.generation
            ))),
        }
    }

    /// Note a change of row `r` (None: of which objects there are or are drawn).
    fn changed(&mut self, r: Option<usize>) {
        self.version += 1;
        if r.is_none() {
            self.set_version = self.version;
        }
        if let Some(r) = r {
            self.log.push_back((self.version, r as u32));
            if self.log.len() > LOG_CHANGES {
                if let Some((v, _)) = self.log.pop_front() {
                    self.log_start = v;
                }
            }
        }
    }

    /// The object's transform and material.
    pub fn state(&self, h: ObjectHandle) -> Result<ObjectState> {
        let o = &self.scene.scene().objects[self.row(h)?];
        Ok(ObjectState {
            transform: o.transform,
            material: o.material,
        })
    }

    /// Move object `h` (object to world): refused where a number is beyond f32 or the
    /// transform is singular, as `FrameInputs::check` refuses them.
    pub fn set_transform(&mut self, h: ObjectHandle, transform: DMat4) -> Result<()> {
        let r = self.row(h)?;
        let material = self.scene.scene().objects[r].material;
        check_state(
            r,
            &ObjectState {
                transform,
                material,
            },
        )?;
        std::sync::Arc::make_mut(&mut self.scene.scene).objects[r].transform = transform;
        self.changed(Some(r));
        Ok(())
    }

    /// Give object `h` a material (its texture stays): refused where a coefficient is negative
    /// or beyond f32.
    pub fn set_material(&mut self, h: ObjectHandle, material: Material) -> Result<()> {
        let r = self.row(h)?;
        let transform = self.scene.scene().objects[r].transform;
        check_state(
            r,
            &ObjectState {
                transform,
                material,
            },
        )?;
        std::sync::Arc::make_mut(&mut self.scene.scene).objects[r].material = material;
        self.changed(Some(r));
        Ok(())
    }

    /// Show or hide object `h` (a hidden object keeps its row and state).
    pub fn set_visible(&mut self, h: ObjectHandle, visible: bool) -> Result<()> {
        let r = self.row(h)?;
        if self.scene.hidden[r] == visible {
            self.set_hidden(r, !visible);
            self.changed(None);
        }
        Ok(())
    }

    /// Hide or show row `r`, keeping the count of hidden rows.
    fn set_hidden(&mut self, r: usize, hidden: bool) {
        if self.scene.hidden[r] != hidden {
            self.scene.hidden[r] = hidden;
            if hidden {
                self.scene.hidden_count += 1;
            } else {
                self.scene.hidden_count -= 1;
            }
        }
    }

    /// Add an object of `like`'s mesh (and texture) at `transform` with `material`: a row
    /// reused from a removed object, or a new one. Its frames in flight grow their buffers
    /// when they next record.
    pub fn add(
        &mut self,
        like: ObjectHandle,
        transform: DMat4,
        material: Material,
    ) -> Result<ObjectHandle> {
        let from = self.row(like)?;
        let r = self
            .free
            .last()
            .map_or(self.generations.len(), |&r| r as usize);
        check_state(
            r,
            &ObjectState {
                transform,
                material,
            },
        )?;
        let prepared = std::sync::Arc::make_mut(&mut self.scene.scene);
        let mut object = prepared.objects[from].clone();
        (object.transform, object.material, object.spin) = (transform, material, None);
        let (layer, bounds) = (prepared.texture_layers[from], prepared.bounds[from]);
        let (draw, storage) = (self.scene.draws[from], self.scene.storage_draws[from]);
        let gpu_bounds = self.scene.bounds[from];
        if r == self.generations.len() {
            prepared.objects.push(object);
            prepared.texture_layers.push(layer);
            prepared.bounds.push(bounds);
            self.scene.draws.push(draw);
            self.scene.storage_draws.push(storage);
            self.scene.bounds.push(gpu_bounds);
            self.scene.hidden.push(false);
            self.generations.push(0);
        } else {
            self.free.pop();
            prepared.objects[r] = object;
            prepared.texture_layers[r] = layer;
            prepared.bounds[r] = bounds;
            self.scene.draws[r] = draw;
            self.scene.storage_draws[r] = storage;
            self.scene.bounds[r] = gpu_bounds;
            self.set_hidden(r, false);
        }
        self.changed(Some(r));
        // A row more is drawn: the next cull is a whole one.
        self.set_version = self.version;
        Ok(ObjectHandle {
            row: r as u32,
            generation: self.generations[r],
        })
    }

    /// Remove object `h`: it is no longer drawn, its handle is refused from now on, and its
    /// row serves the next [`LiveScene::add`].
    pub fn remove(&mut self, h: ObjectHandle) -> Result<()> {
        let r = self.row(h)?;
        self.set_hidden(r, true);
        self.generations[r] = self.generations[r].wrapping_add(1);
        self.free.push(r as u32);
        self.changed(None);
        Ok(())
    }

    /// The lights every frame shades with from now on (at most `MAX_LIGHTS`), checked as
    /// `FrameInputs::check` checks them.
    pub fn set_lights(&mut self, lights: &[Light]) -> Result<()> {
        FrameInputs::check_lights(lights)
            .map_err(|e| EngineError::options(format!("LiveScene: {e}")))?;
        self.lights = lights.to_vec();
        // The lights are in the frame block, written every frame: no record, no cull changes;
        // the next frame checks the range again (`check_live`).
        self.lights_version += 1;
        Ok(())
    }

    /// The frame's inputs seen from `camera`: the scene's objects as they are, its lights.
    fn inputs<'a>(&'a self, camera: &'a Camera) -> FrameInputs<'a> {
        FrameInputs {
            camera,
            objects: None,
            lights: Some(&self.lights),
            ambient: Some(self.ambient),
        }
    }

    /// Cull for a frame seen from `camera` on a `size` target, where the camera, the size or
    /// the scene changed since the last cull (`self.cull` then holds the new draws).
    fn cull(&mut self, camera: &Camera, size: (u32, u32), t: &Technique) {
        if self
            .cull
            .as_ref()
            .is_some_and(|c| c.key.0 == *camera && c.key.1 == size && c.key.2 == self.version)
        {
            return;
        }
        if let Some(c) = self.cull.as_mut() {
            // The same camera and size, and since that cull only rows moved or re-materialled:
            // those rows culled again, and where each is drawn as it was (or not drawn as it
            // was not), the draws stand.
            if c.key.0 == *camera
                && c.key.1 == size
                && self.set_version <= c.key.2
                && c.key.2 >= self.log_start
            {
                let frustum = Frustum::new(camera, size);
                let prepared = self.scene.scene();
                let from = self.log.partition_point(|(when, _)| *when <= c.key.2);
                let stands = self.log.range(from..).all(|&(_, r)| {
                    let r = r as usize;
                    let o = &prepared.objects[r];
                    let now = frustum.object(&self.scene, r, (o.transform, o.material));
                    match (now, c.position.get(r).copied().unwrap_or(u32::MAX)) {
                        (None, p) => p == u32::MAX,
                        (Some(d), p) => {
                            p != u32::MAX && c.draws[p as usize].cull_back == d.cull_back
                        }
                    }
                });
                if stands {
                    c.key.2 = self.version;
                    return;
                }
            }
        }
        let key = (camera.clone(), size, self.version);
        let draws = visible_objects(&self.scene, &self.inputs(camera), size);
        let instanced = t.deferred || runs_instances(&self.scene, &draws);
        let old = self.cull.take();
        let same_order = old.as_ref().is_some_and(|c| {
            c.draws.len() == draws.len()
                && c.draws
                    .iter()
                    .zip(&draws)
                    .all(|(a, b)| a.object == b.object && a.cull_back == b.cull_back)
        });
        let order = old.as_ref().map_or(0, |c| c.order + (!same_order) as u64);
        let mut position = vec![u32::MAX; self.generations.len()];
        for (k, d) in draws.iter().enumerate() {
            position[d.object] = k as u32;
        }
        self.cull = Some(Cull {
            key,
            draws,
            instanced,
            position,
            order,
        });
    }
}

/// An object's state checked as `FrameInputs::check` checks one, naming its row.
fn check_state(r: usize, s: &ObjectState) -> Result<()> {
    FrameInputs::check_object(r, s).map_err(|e| EngineError::options(format!("LiveScene: {e}")))
}

impl Renderer {
    /// The checks of a live frame: the technique against the scene and the device, and the
    /// range the shaders hold seen from `camera` (scene/range.rs), where either changed since
    /// the last frame checked: of every object where the options, the camera, the lights or
    /// which objects there are changed, of the rows changed alone otherwise.
    fn check_live(&self, live: &mut LiveScene, t: &Technique, camera: &Camera) -> Result<()> {
        let prepared = live.scene.scene();
        let key = (live.version, live.lights_version);
        let rows = match &live.checked {
            Some((o, c, v, l)) if o == t.options() && c == camera && *l == key.1 => {
                if *v == key.0 {
                    return Ok(());
                }
                (live.set_version <= *v && *v >= live.log_start).then(|| {
                    let from = live.log.partition_point(|(when, _)| when <= v);
                    live.log
                        .range(from..)
                        .map(|&(_, r)| r as usize)
                        .collect::<Vec<_>>()
                })
            }
            _ => None,
        };
        match rows {
            Some(rows) => prepared
                .check_range_of(camera, &rows, (&live.lights, live.ambient))
                .map_err(|e| EngineError::Scene(format!("this frame's camera and inputs: {e}")))?,
            None => {
                self.check_technique(prepared, t)?;
                live.inputs(camera).check(prepared)?;
            }
        }
        live.checked = Some((t.options().clone(), camera.clone(), key.0, key.1));
        Ok(())
    }

    /// Record the draw of `live` with `t`, seen from `camera`, into the caller's command buffer
    /// and attachments, as [`Renderer::record_inputs`] does with the live scene's objects and
    /// lights, writing into `frame` only what changed since `frame` last recorded (the
    /// module's note). TAA records through `record_inputs`' path (every record every frame).
    ///
    /// # Safety
    /// As [`Renderer::record`]: `cmd` is a command buffer of this renderer's device, begun
    /// and outside a render pass, submitted on its queue or never; `target`'s images are alive
    /// until the submission has finished and in the layouts [`DrawTarget`] names; `frame` is
    /// in use by no pending frame.
    pub unsafe fn record_live(
        &self,
        cmd: vk::CommandBuffer,
        live: &mut LiveScene,
        t: &Technique,
        camera: &Camera,
        target: &DrawTarget,
        frame: &mut LiveFrame,
    ) -> Result<RecordStats> {
        let rows = live.generations.len();
        if !frame.data.fits(rows) {
            // The scene grew past the frame's buffers: new ones (this frame is in no pending
            // submission, the caller's promise), written whole.
            frame.data = self.frame_data(&live.scene)?;
            frame.written = None;
        }
        self.check_live(live, t, camera)?;
        if t.options().taa.is_some() {
            frame.written = None;
            frame.records_written = rows - live.scene.hidden_count;
            let inputs = live.inputs(camera);
            // SAFETY: the caller keeps record's contract, which is record_inputs's.
            return unsafe {
                self.record_inputs(cmd, &live.scene, t, &inputs, target, &mut frame.data)
            };
        }
        check_target(t, target)?;
        let (w, h, s) = (target.extent.width, target.extent.height, t.scale);
        let size = (w * s, h * s);
        let version = live.version;
        live.cull(camera, (w, h), t);
        let live = &*live;
        let cull = live
            .cull
            .as_ref()
            .ok_or_else(|| EngineError::Internal("the live scene's cull is missing".into()))?;
        // The rows changed since the frame last wrote, where its camera, size and draw order
        // still hold: their records alone (None: every record).
        let dirty = match &frame.written {
            Some(Written {
                scene,
                camera: c,
                size: sz,
                version: v,
                order: o,
            }) if *scene == live.id && c == camera && *sz == size && *o == cull.order => {
                (*v >= live.log_start).then(|| {
                    // The log is in version order: the changes after v are its tail.
                    let from = live.log.partition_point(|(when, _)| when <= v);
                    let mut at: Vec<(usize, usize)> = live
                        .log
                        .range(from..)
                        .filter_map(|&(_, r)| {
                            let p = *cull.position.get(r as usize)?;
                            (p != u32::MAX).then_some((p as usize, r as usize))
                        })
                        .collect();
                    at.sort_unstable();
                    at.dedup();
                    at
                })
            }
            _ => None,
        };
        frame.written = Some(Written {
            scene: live.id,
            camera: camera.clone(),
            size,
            version,
            order: cull.order,
        });
        let prepared = live.scene.scene();
        let inputs = live.inputs(camera);
        frame.data.write_frame(prepared, &inputs, size)?;
        match dirty {
            Some(at) => {
                frame.records_written = at.len();
                frame.data.write_records_at(prepared, &inputs, &at)?;
            }
            None => {
                let order: Vec<usize> = cull.draws.iter().map(|d| d.object).collect();
                frame.records_written = order.len();
                frame.data.write(prepared, &inputs, size, &order)?;
            }
        }
        let draws = (&live.scene, &cull.draws[..], cull.instanced);
        self.record_written(cmd, draws, t, target, &mut frame.data)
    }
}
