//! The GPU renderer, split by lifetime: a [`GpuScene`] is uploaded once; pipelines are built
//! once per renderer, keyed by their typed description; render targets are reused while the
//! size, scale and sample count stay; frames run two in flight (each slot with its command
//! buffer, fence, per-frame buffers and queries), and a resource replaced while a frame may use
//! it is freed only after that frame has finished. Everything is drawn offscreen into linear
//! radiance (R32G32B32A32_SFLOAT) with depth, timed with GPU timestamps and pipeline
//! statistics. [`Renderer::record`] draws a GPU scene into a caller's command buffer and
//! images instead.
pub mod frames;
pub mod gpu_scene;
pub mod interface;
pub mod prepare;
pub mod provoking;
pub mod shaders;
pub mod subdivide;
pub mod targets;
pub mod technique;

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use ash::vk;
use serde::Serialize;

use crate::error::{EngineError, Result};
use crate::options::ShadingOptions;
use crate::scene::Camera;
use crate::vk::commands::{host_read_barrier, image_barrier};
use crate::vk::device::Gpu;
use crate::vk::pipeline::{Pipeline, PipelineDesc};
use crate::vk::query::PipelineStats;
pub use frames::FrameData;
use frames::{InFlight, Retired, Slot};
pub use gpu_scene::{GpuScene, RecordChunks};
use prepare::PreparedScene;
use targets::{TargetKey, Targets};
pub use targets::{COLOR_FORMAT, DEPTH_FORMAT};
pub use technique::Technique;

/// A rendered image: RGBA linear radiance, alpha = coverage, row 0 at the top.
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub radiance: Vec<[f32; 4]>,
}

/// GPU time of the method (the draw pass, plus SSAA's downsample) over the timed frames.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    pub frames: usize,
    /// Every timed frame's draw-pass time, in submission order.
    pub samples_ms: Vec<f64>,
}

/// What the renderer has set up so far (cumulative over its life).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SetupStats {
    pub scene_uploads: usize,
    /// Graphics pipelines built (one per distinct technique and attachment set); the compute
    /// passes' (per-triangle set-up, SSAA's downsample) are built once each and not counted.
    pub pipelines_built: usize,
    /// CPU milliseconds spent uploading scenes and building pipelines.
    pub upload_ms: f64,
    pub pipeline_ms: f64,
}

/// One frame of a sequence, seen from the CPU.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FrameRecord {
    /// Milliseconds to write its buffers, record and submit it.
    pub cpu_ms: f64,
    /// Live GPU memory allocations after its submit.
    pub allocations: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct RenderStats {
    pub device: String,
    pub driver: String,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    /// GPU time of the method; `None` where the device has no timestamps.
    pub gpu_ms: Option<Timing>,
    pub pipeline: Option<PipelineStats>,
    pub setup: SetupStats,
    /// Every frame of the sequence, the warm-up frame first.
    pub frames: Vec<FrameRecord>,
    /// Fragment-shader invocations of the last frame as the shaders count them themselves
    /// (a renderer made with the `COUNT_FRAGMENTS` define; helper invocations do not count):
    /// the number to compare where a driver's pipeline statistic counts otherwise (lavapipe
    /// counts every covered sample under MSAA).
    pub counted_fragments: Option<u64>,
}

/// How many frames to render: one untimed warm-up, then `frames` timed.
#[derive(Clone, Copy, Debug)]
pub struct FrameCount(pub usize);

/// The frames of one sequence: a warm-up frame, then `timed` timed frames; with `orbit_deg`
/// the eye turns about the axis through the target along `up` (right-handed), frame i of
/// 1..=timed at `orbit_deg * i / timed`, so the last frame is at `orbit_deg`.
#[derive(Clone, Copy, Debug)]
pub struct FramePlan {
    pub timed: usize,
    pub orbit_deg: f64,
}

impl FramePlan {
    pub fn still(timed: usize) -> FramePlan {
        FramePlan {
            timed: timed.max(1),
            orbit_deg: 0.0,
        }
    }

    pub fn orbit(timed: usize, deg: f64) -> FramePlan {
        FramePlan {
            timed: timed.max(1),
            orbit_deg: deg,
        }
    }

    /// The camera of frame `i` (0 = the warm-up frame, at the start).
    pub fn camera(&self, base: &Camera, i: usize) -> Camera {
        if self.orbit_deg == 0.0 {
            base.clone()
        } else {
            base.orbited(self.orbit_deg * i as f64 / self.timed as f64)
        }
    }
}

/// How a renderer is set up.
#[derive(Clone, Debug)]
pub struct RendererDesc {
    /// Frames recorded ahead of the GPU (at least 1; default 2).
    pub frames_in_flight: usize,
    /// Preprocessor definitions added to every shader this renderer compiles (tests compile
    /// guards out with `NO_GUARD_<NAME>`; see `tests/tests/guards.rs`).
    pub shader_defines: Vec<String>,
    /// At most this many triangles per chunk of per-triangle records (a power of two is
    /// taken); `None`: as many as the device's limits allow. Tests split small scenes with it
    /// to check that a split scene renders as one that is not.
    pub max_records_per_chunk: Option<u32>,
}

impl Default for RendererDesc {
    fn default() -> Self {
        RendererDesc {
            frames_in_flight: 2,
            shader_defines: Vec::new(),
            max_records_per_chunk: None,
        }
    }
}

/// A caller's attachments for [`Renderer::record`]: views of images the caller owns, in
/// COLOR_ATTACHMENT_OPTIMAL and DEPTH_ATTACHMENT_OPTIMAL layouts when the recorded commands
/// run; `resolve` (with more than one sample) receives the average.
#[derive(Clone, Copy, Debug)]
pub struct DrawTarget {
    pub color: vk::ImageView,
    pub color_format: vk::Format,
    pub depth: vk::ImageView,
    pub depth_format: vk::Format,
    pub extent: vk::Extent2D,
    pub samples: vk::SampleCountFlags,
    pub resolve: Option<vk::ImageView>,
}

/// Mutable state, behind one lock: the renderer may be shared between threads.
#[derive(Default)]
struct State {
    slots: Vec<Slot>,
    /// Frames submitted so far; frame numbers start at 1.
    submitted: u64,
    /// Every frame up to this one has finished.
    completed: u64,
    targets: Option<Targets>,
    pipelines: HashMap<PipelineDesc, Arc<Pipeline>>,
    /// Compute passes' pipelines by shader name.
    compute: Vec<(&'static str, Arc<Pipeline>)>,
    retired: Retired,
    setup: SetupStats,
}

/// Renders GPU scenes on one device.
pub struct Renderer {
    gpu: Arc<Gpu>,
    desc: RendererDesc,
    /// The device's largest memory heap, bytes (queried once).
    largest_heap: u64,
    state: Mutex<State>,
}

type Access = (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout);
/// Whatever an earlier frame did with a target (frames in flight share them): wait for all
/// of its writes, discard the contents.
const EARLIER_FRAME: Access = (
    vk::PipelineStageFlags2::ALL_COMMANDS,
    vk::AccessFlags2::MEMORY_WRITE,
    vk::ImageLayout::UNDEFINED,
);
const COLOR_WRITE: Access = (
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
);
const COPY_SRC: Access = (
    vk::PipelineStageFlags2::COPY,
    vk::AccessFlags2::TRANSFER_READ,
    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
);
const COMPUTE_READ: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_STORAGE_READ,
    vk::ImageLayout::GENERAL,
);
const COMPUTE_WRITE: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_STORAGE_WRITE,
    vk::ImageLayout::GENERAL,
);
const DEPTH_WRITE: Access = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw(),
    ),
    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
);

/// A render needs at most `bytes` of device memory (an upper bound: `upload_bytes` and the
/// targets): refuse it, before any GPU work, when that is more than the largest heap (`heap`
/// bytes) of `device` holds. Descriptor limits never refuse a scene: its records are split
/// (`RecordChunks`).
pub fn check_memory(bytes: u64, heap: u64, device: &str) -> Result<()> {
    if bytes > heap {
        return Err(EngineError::Options(format!(
            "the scene's meshes and render targets need up to {} MiB, more than the largest \
             memory heap ({} MiB) of '{device}' holds",
            bytes >> 20,
            heap >> 20
        )));
    }
    Ok(())
}

/// An upper bound of the device memory an upload of `vertices` and `triangles` takes: the
/// vertex and index buffers, the storage stage's stream (at most three 28-byte vertices and
/// 12 bytes of indices per triangle), the set-up pass's corners (freed after it) and the
/// per-triangle records.
pub fn upload_bytes(vertices: u64, triangles: u64) -> u64 {
    let per_vertex = std::mem::size_of::<interface::GpuVertex>() as u64;
    let per_triangle = 12
        + 3 * std::mem::size_of::<interface::GpuStorageVertex>() as u64
        + 12
        + std::mem::size_of::<interface::GpuCorners>() as u64
        + std::mem::size_of::<interface::GpuTriangle>() as u64;
    vertices * per_vertex + triangles * per_triangle
}

/// Wait for slot `k`'s frame, if it has one: mark it completed and, unless it was the
/// warm-up frame, add its time (the draw plus SSAA's downsample, timestamps 0 to 2).
fn finish_slot(s: &mut State, k: usize, times: &mut Vec<f64>) -> Result<()> {
    if let Some(done) = s.slots[k].wait()? {
        s.completed = s.completed.max(done.frame);
        if done.index > 0 {
            if let Some(ms) = s.slots[k].queries.read_ms()? {
                times.push(ms[2]);
            }
        }
    }
    Ok(())
}

/// The size of the device's largest memory heap.
fn largest_device_heap(gpu: &Gpu) -> u64 {
    // SAFETY: plain query on a live physical device.
    let mem = unsafe {
        gpu.instance
            .raw
            .get_physical_device_memory_properties(gpu.physical)
    };
    mem.memory_heaps[..mem.memory_heap_count as usize]
        .iter()
        .map(|h| h.size)
        .max()
        .unwrap_or(0)
}

fn median_timing(times: Vec<f64>) -> Option<Timing> {
    if times.is_empty() {
        return None;
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    Some(Timing {
        median_ms: median,
        min_ms: sorted[0],
        max_ms: sorted[n - 1],
        frames: n,
        samples_ms: times,
    })
}

impl Renderer {
    pub fn new(gpu: Arc<Gpu>) -> Renderer {
        Renderer::with_desc(gpu, RendererDesc::default())
    }

    pub fn with_desc(gpu: Arc<Gpu>, desc: RendererDesc) -> Renderer {
        Renderer {
            largest_heap: largest_device_heap(&gpu),
            gpu,
            desc: RendererDesc {
                frames_in_flight: desc.frames_in_flight.max(1),
                ..desc
            },
            state: Mutex::new(State::default()),
        }
    }

    pub fn gpu(&self) -> &Arc<Gpu> {
        &self.gpu
    }

    pub fn desc(&self) -> &RendererDesc {
        &self.desc
    }

    /// What this renderer has set up so far.
    pub fn setup_stats(&self) -> SetupStats {
        self.lock().setup
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while the lock was held leaves at worst a cache entry missing.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Upload a prepared scene once; draw it as often as wanted.
    pub fn upload(&self, scene: &Arc<PreparedScene>) -> Result<GpuScene> {
        let cap = self.desc.max_records_per_chunk;
        let uploaded = GpuScene::upload(&self.gpu, scene, cap, &|layout| {
            let mut s = self.lock();
            self.compute_pipeline(&mut s, "triangle_setup.comp", layout)
        })?;
        let mut s = self.lock();
        s.setup.scene_uploads += 1;
        s.setup.upload_ms += uploaded.upload_ms;
        Ok(uploaded)
    }

    /// Check sizes and features before any GPU work.
    pub fn check(&self, scene: &PreparedScene, t: &Technique) -> Result<()> {
        let limits = &self.gpu.properties.limits;
        let max = limits
            .max_image_dimension2_d
            .min(limits.max_framebuffer_width)
            .min(limits.max_framebuffer_height);
        let scale = t.scale as u64;
        let (rw, rh) = (scene.width as u64 * scale, scene.height as u64 * scale);
        if rw > max as u64 || rh > max as u64 {
            return Err(EngineError::Options(format!(
                "render size {rw}x{rh} exceeds the device limit of {max} pixels per side on '{}'",
                self.gpu.name
            )));
        }
        if t.uses_geometry_stage() && !self.gpu.features.geometry_shader {
            return Err(EngineError::MissingFeature {
                device: self.gpu.name.clone(),
                feature: "geometry shaders",
                needed_by: format!("mode {} with {} normals", t.mode(), t.normals()),
            });
        }
        if !self.gpu.features.fragment_stores
            && self
                .desc
                .shader_defines
                .iter()
                .any(|d| d == "COUNT_FRAGMENTS")
        {
            return Err(EngineError::MissingFeature {
                device: self.gpu.name.clone(),
                feature: "fragment stores and atomics",
                needed_by: "the fragment counter (COUNT_FRAGMENTS)".into(),
            });
        }
        if t.sample_shading() {
            let both =
                limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
            if !both.contains(t.samples) || !self.gpu.features.sample_rate_shading {
                return Err(EngineError::MissingFeature {
                    device: self.gpu.name.clone(),
                    feature: "4x MSAA with sample-rate shading",
                    needed_by: "mode sample-shading".into(),
                });
            }
        } else if t.samples != vk::SampleCountFlags::TYPE_1 {
            let both =
                limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
            if !both.contains(t.samples) {
                let offered: Vec<String> = crate::options::MSAA_COUNTS
                    .iter()
                    .filter(|&&n| both.contains(vk::SampleCountFlags::from_raw(n)))
                    .map(|n| n.to_string())
                    .collect();
                return Err(EngineError::Options(format!(
                    "--msaa {} is not supported by '{}' for colour and depth together; it \
                     supports {}",
                    t.samples.as_raw(),
                    self.gpu.name,
                    offered.join(", ")
                )));
            }
        }
        let triangles = scene.triangle_count();
        RecordChunks::for_device(&self.gpu, triangles, self.desc.max_records_per_chunk)?;
        let vertices: usize = scene.objects.iter().map(|o| o.mesh.positions.len()).sum();
        let mesh_bytes = upload_bytes(vertices as u64, triangles as u64);
        let samples = t.samples.as_raw() as u64;
        let target_bytes = rw * rh * (16 + 4) * samples;
        check_memory(mesh_bytes + target_bytes, self.largest_heap, &self.gpu.name)?;
        Ok(())
    }

    /// The pipeline of `t` for these attachments, built on first use; its layout has the
    /// frame set (0) and the scene set (1).
    fn pipeline(
        &self,
        s: &mut State,
        t: &Technique,
        formats: (vk::Format, vk::Format),
        samples: vk::SampleCountFlags,
        set_layouts: [vk::DescriptorSetLayout; 2],
        chunks: RecordChunks,
    ) -> Result<Arc<Pipeline>> {
        // A scene whose records are split reads them through an array (its own variant).
        let mut defines = self.desc.shader_defines.clone();
        defines.extend(chunks.defines());
        let desc = t.pipeline_desc(formats, samples, &defines);
        if let Some(p) = s.pipelines.get(&desc) {
            return Ok(p.clone());
        }
        let start = Instant::now();
        // Every frame set has the same layout, and so has every scene set of one split of the
        // records (whose defines are in the key), so a pipeline made with one binds them all.
        let p = Arc::new(Pipeline::new(&self.gpu, &desc, &set_layouts)?);
        s.setup.pipelines_built += 1;
        s.setup.pipeline_ms += start.elapsed().as_secs_f64() * 1e3;
        s.pipelines.insert(desc, p.clone());
        Ok(p)
    }

    /// A compute pass's pipeline (SSAA's downsample, the per-triangle set-up), built once; its
    /// layout has one set of `set_layout`'s shape and a 4-byte push-constant block.
    fn compute_pipeline(
        &self,
        s: &mut State,
        shader: &'static str,
        set_layout: vk::DescriptorSetLayout,
    ) -> Result<Arc<Pipeline>> {
        if let Some((_, p)) = s.compute.iter().find(|(name, _)| *name == shader) {
            return Ok(p.clone());
        }
        let start = Instant::now();
        let defines: Vec<&str> = self
            .desc
            .shader_defines
            .iter()
            .map(String::as_str)
            .collect();
        let p = Arc::new(Pipeline::compute(
            &self.gpu,
            (shaders::LIBRARY, shader, &defines),
            set_layout,
            4,
        )?);
        s.setup.pipeline_ms += start.elapsed().as_secs_f64() * 1e3;
        s.compute.push((shader, p.clone()));
        Ok(p)
    }

    /// Render `scene` with `o`: one warm-up frame, then `frames.0` timed frames (at least 1).
    /// The scene is uploaded for this call; to draw one upload many times, use
    /// [`Renderer::upload`] and [`Renderer::render_frames`].
    pub fn render(
        &self,
        scene: &PreparedScene,
        o: &ShadingOptions,
        frames: FrameCount,
    ) -> Result<(Frame, RenderStats)> {
        let t = Technique::new(o)?;
        self.check(scene, &t)?;
        let gpu_scene = self.upload(&Arc::new(scene.clone()))?;
        self.render_frames(&gpu_scene, &t, &FramePlan::still(frames.0))
    }

    /// Render the frames of `plan` from one uploaded scene, two in flight, and read the last
    /// one back.
    pub fn render_frames(
        &self,
        scene: &GpuScene,
        t: &Technique,
        plan: &FramePlan,
    ) -> Result<(Frame, RenderStats)> {
        let prepared = scene.scene().clone();
        self.check(&prepared, t)?;
        let mut guard = self.lock();
        let s = &mut *guard;
        let result = self.run_frames(s, scene, t, plan);
        // Whatever happened, nothing this call submitted is left running.
        let drained = self.drain(s);
        let (radiance, times, records, (pipeline, counted_fragments)) = result?;
        drained?;
        let (w, h) = (prepared.width, prepared.height);
        Ok((
            Frame {
                width: w,
                height: h,
                radiance,
            },
            RenderStats {
                device: self.gpu.name.clone(),
                driver: self.gpu.driver.clone(),
                width: w,
                height: h,
                triangles: prepared.triangle_count(),
                gpu_ms: median_timing(times),
                pipeline,
                setup: s.setup,
                frames: records,
                counted_fragments,
            },
        ))
    }

    /// Wait for every slot's frame; free what was retired.
    fn drain(&self, s: &mut State) -> Result<()> {
        let mut first_error = None;
        for slot in &mut s.slots {
            match slot.wait() {
                Ok(Some(f)) => s.completed = s.completed.max(f.frame),
                Ok(None) => {}
                Err(e) => first_error = first_error.or(Some(e)),
            }
        }
        s.retired.collect(s.completed);
        first_error.map_or(Ok(()), Err)
    }

    #[allow(clippy::type_complexity)]
    fn run_frames(
        &self,
        s: &mut State,
        scene: &GpuScene,
        t: &Technique,
        plan: &FramePlan,
    ) -> Result<(
        Vec<[f32; 4]>,
        Vec<f64>,
        Vec<FrameRecord>,
        (Option<PipelineStats>, Option<u64>),
    )> {
        let prepared = scene.scene();
        let key = TargetKey {
            width: prepared.width,
            height: prepared.height,
            scale: t.scale,
            samples: t.samples,
        };
        if s.targets.as_ref().map(|x| x.key) != Some(key) {
            // Targets of another size: retired until the frames that used them are done.
            if let Some(old) = s.targets.take() {
                s.retired.retire(s.submitted, Box::new(old));
            }
            s.targets = Some(Targets::new(&self.gpu, key)?);
        }
        let objects = prepared.objects.len();
        let total = plan.timed + 1;
        let mut times = Vec::with_capacity(plan.timed);
        let mut records = Vec::with_capacity(total);
        let mut last_slot = 0;
        for i in 0..total {
            let k = i % self.desc.frames_in_flight;
            if s.slots.len() <= k {
                s.slots.push(Slot::new(&self.gpu, objects)?);
            }
            // The slot's previous frame: wait for it and take its time.
            finish_slot(s, k, &mut times)?;
            s.retired.collect(s.completed);
            let start = Instant::now();
            if !s.slots[k].data.fits(objects) {
                s.slots[k].data = FrameData::new(&self.gpu, objects)?;
            }
            let layouts = [s.slots[k].data.set.layout, scene.set.layout];
            let formats = (COLOR_FORMAT, DEPTH_FORMAT);
            let pipeline = self.pipeline(s, t, formats, t.samples, layouts, scene.chunks)?;
            let downsample = match &s.targets {
                Some(tg) if tg.downsample.is_some() => {
                    let layout = tg.downsample.as_ref().map(|d| d.layout);
                    Some(self.compute_pipeline(s, "downsample.comp", layout.unwrap_or_default())?)
                }
                _ => None,
            };
            let camera = plan.camera(&prepared.camera, i);
            let size = (key.width * key.scale, key.height * key.scale);
            let slot = &mut s.slots[k];
            slot.data.write(prepared, &camera, size)?;
            let targets = s.targets.as_ref().ok_or_else(|| {
                EngineError::Options("internal: render targets are missing".into())
            })?;
            self.record_frame(
                slot,
                targets,
                scene,
                t,
                (&pipeline, downsample.as_deref()),
                i + 1 == total,
            )?;
            slot.commands.submit()?;
            s.submitted += 1;
            slot.pending = Some(InFlight {
                frame: s.submitted,
                index: i,
            });
            records.push(FrameRecord {
                cpu_ms: start.elapsed().as_secs_f64() * 1e3,
                allocations: self.gpu.live_allocations(),
            });
            last_slot = k;
        }
        // The remaining frames, oldest first.
        let n = s.slots.len();
        for j in 1..=n {
            finish_slot(s, (last_slot + j) % n, &mut times)?;
        }
        let pipeline_stats = s.slots[last_slot].queries.read_stats()?;
        let counted = self
            .desc
            .shader_defines
            .iter()
            .any(|d| d == "COUNT_FRAGMENTS")
            .then(|| s.slots[last_slot].data.counted_fragments());
        let targets = s
            .targets
            .as_ref()
            .ok_or_else(|| EngineError::Options("internal: render targets are missing".into()))?;
        let bytes = targets
            .readback
            .mapped()
            .ok_or_else(|| EngineError::Options("readback buffer is not mapped".into()))?;
        let radiance = bytes
            .chunks_exact(16)
            .map(|px| {
                std::array::from_fn(|c| {
                    f32::from_ne_bytes([px[4 * c], px[4 * c + 1], px[4 * c + 2], px[4 * c + 3]])
                })
            })
            .collect();
        Ok((radiance, times, records, (pipeline_stats, counted)))
    }

    /// Record one frame of the renderer's own: barriers, the draw (timed), SSAA's
    /// downsample, and on the last frame the copy into the readback buffer.
    fn record_frame(
        &self,
        slot: &Slot,
        targets: &Targets,
        scene: &GpuScene,
        t: &Technique,
        (pipeline, downsample): (&Pipeline, Option<&Pipeline>),
        read_back: bool,
    ) -> Result<()> {
        let gpu = &self.gpu;
        let cmd = slot.commands.cmd;
        let queries = &slot.queries;
        let key = targets.key;
        let (w, h) = (key.width, key.height);
        let (rw, rh) = (w * key.scale, h * key.scale);
        let multisampled = key.samples != vk::SampleCountFlags::TYPE_1;
        slot.commands.begin()?;
        queries.reset(cmd);
        let draw_image = targets.draw_image();
        let color = vk::ImageAspectFlags::COLOR;
        image_barrier(gpu, cmd, draw_image.raw, color, EARLIER_FRAME, COLOR_WRITE);
        if multisampled {
            let out = targets.output.raw;
            image_barrier(gpu, cmd, out, color, EARLIER_FRAME, COLOR_WRITE);
        }
        let depth = vk::ImageAspectFlags::DEPTH;
        image_barrier(
            gpu,
            cmd,
            targets.depth.raw,
            depth,
            EARLIER_FRAME,
            DEPTH_WRITE,
        );
        queries.timestamp(cmd, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        queries.begin_stats(cmd);
        gpu.begin_label(cmd, &format!("draw ({})", t.mode()));
        let target = DrawTarget {
            color: draw_image.view,
            color_format: COLOR_FORMAT,
            depth: targets.depth.view,
            depth_format: DEPTH_FORMAT,
            extent: vk::Extent2D {
                width: rw,
                height: rh,
            },
            samples: key.samples,
            resolve: multisampled.then_some(targets.output.view),
        };
        record_draw(gpu, cmd, scene, t, pipeline, &slot.data, &target);
        gpu.end_label(cmd);
        queries.end_stats(cmd);
        queries.timestamp(cmd, 1, vk::PipelineStageFlags2::ALL_COMMANDS);
        if let (Some(large), Some(set), Some(down)) =
            (&targets.draw, &targets.downsample, downsample)
        {
            gpu.begin_label(cmd, "downsample");
            image_barrier(gpu, cmd, large.raw, color, COLOR_WRITE, COMPUTE_READ);
            let out = targets.output.raw;
            image_barrier(gpu, cmd, out, color, EARLIER_FRAME, COMPUTE_WRITE);
            down.bind_compute(cmd, set.set);
            // SAFETY: both images are in GENERAL layout for storage access; the set and the
            // pipeline live until the frame's fence is waited on.
            unsafe {
                gpu.device.cmd_push_constants(
                    cmd,
                    down.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    &key.scale.to_ne_bytes(),
                );
                gpu.device
                    .cmd_dispatch(cmd, w.div_ceil(8), h.div_ceil(8), 1);
            }
            image_barrier(gpu, cmd, out, color, COMPUTE_WRITE, COPY_SRC);
            gpu.end_label(cmd);
        } else {
            image_barrier(gpu, cmd, targets.output.raw, color, COLOR_WRITE, COPY_SRC);
        }
        queries.timestamp(cmd, 2, vk::PipelineStageFlags2::ALL_COMMANDS);
        if read_back {
            gpu.begin_label(cmd, "readback");
            let region = [vk::BufferImageCopy {
                buffer_offset: 0,
                buffer_row_length: 0,
                buffer_image_height: 0,
                image_subresource: vk::ImageSubresourceLayers {
                    aspect_mask: color,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: 1,
                },
                image_offset: vk::Offset3D::default(),
                image_extent: vk::Extent3D {
                    width: w,
                    height: h,
                    depth: 1,
                },
            }];
            // SAFETY: the image is in TRANSFER_SRC layout and the buffer holds w*h*16 bytes;
            // only the last frame of a sequence writes it.
            unsafe {
                gpu.device.cmd_copy_image_to_buffer(
                    cmd,
                    targets.output.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    targets.readback.raw,
                    &region,
                )
            };
            gpu.end_label(cmd);
            // Make the copy visible to the host.
            host_read_barrier(
                gpu,
                cmd,
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_WRITE,
            );
        }
        queries.timestamp(cmd, 3, vk::PipelineStageFlags2::ALL_COMMANDS);
        slot.commands.end()
    }

    /// Per-frame buffers for drawing `scene` with [`Renderer::record`]; keep one per frame in
    /// flight and reuse it only after the frame that used it has finished.
    pub fn frame_data(&self, scene: &GpuScene) -> Result<FrameData> {
        FrameData::new(&self.gpu, scene.scene().objects.len())
    }

    /// Record the draw of `scene` with `t`, seen from `camera`, into the caller's command
    /// buffer `cmd` (recording) and attachments `target`. The caller owns synchronisation:
    /// `data` must not be in use by a pending frame, and `scene` and `data` must outlive the
    /// submission. Supersampling (which draws into a larger target of its own and
    /// downsamples) is not a single draw; render it at s times the size instead.
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        t: &Technique,
        camera: &Camera,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<()> {
        if t.scale != 1 {
            return Err(EngineError::Options(
                "ssaa draws into its own larger target and downsamples; record the draw of \
                 its technique at s times the size, or use Renderer::render_frames"
                    .into(),
            ));
        }
        self.check(scene.scene(), t)?;
        if !data.fits(scene.scene().objects.len()) {
            return Err(EngineError::Options(format!(
                "the frame data holds fewer objects than the scene's {}; make it with \
                 Renderer::frame_data for this scene",
                scene.scene().objects.len()
            )));
        }
        data.write(
            scene.scene(),
            camera,
            (target.extent.width, target.extent.height),
        )?;
        let pipeline = {
            let mut s = self.lock();
            self.pipeline(
                &mut s,
                t,
                (target.color_format, target.depth_format),
                target.samples,
                [data.set.layout, scene.set.layout],
                scene.chunks,
            )?
        };
        record_draw(&self.gpu, cmd, scene, t, &pipeline, data, target);
        // The cache keeps the pipeline alive for as long as the renderer lives.
        Ok(())
    }
}

/// The draw pass: begin rendering (colour cleared to 0, depth to 1), bind, one indexed draw
/// per object with its object record (the frame set's dynamic offset) and push constants, end
/// rendering.
fn record_draw(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    scene: &GpuScene,
    t: &Technique,
    pipeline: &Pipeline,
    data: &FrameData,
    target: &DrawTarget,
) {
    let mut color_att = vk::RenderingAttachmentInfo::default()
        .image_view(target.color)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        });
    if let Some(resolve) = target.resolve {
        color_att = color_att
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(resolve)
            .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    }
    let color_att = [color_att];
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(target.depth)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        });
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: target.extent,
    };
    let rendering = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&color_att)
        .depth_attachment(&depth_att);
    let d = &gpu.device;
    // SAFETY: `cmd` is recording; the pipeline, the set and the scene's buffers outlive the
    // submission (the renderer waits for its frames; `record`'s caller promises it), and the
    // attachments are in the layouts named above.
    unsafe {
        d.cmd_begin_rendering(cmd, &rendering);
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: target.extent.width as f32,
            height: target.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        d.cmd_set_viewport(cmd, 0, &[viewport]);
        d.cmd_set_scissor(cmd, 0, &[area]);
        d.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::GRAPHICS,
            pipeline.layout,
            1,
            &[scene.set.set],
            &[],
        );
        // The storage stage draws the stream whose vertices carry their triangle's index.
        let (vertices, indices, draws) = if t.pulls_triangle_index() {
            (
                &scene.storage_vertices,
                &scene.storage_indices,
                &scene.storage_draws,
            )
        } else {
            (&scene.vertices, &scene.indices, &scene.draws)
        };
        d.cmd_bind_vertex_buffers(cmd, 0, &[vertices.raw], &[0]);
        d.cmd_bind_index_buffer(cmd, indices.raw, 0, vk::IndexType::UINT32);
        for (i, draw) in draws.iter().enumerate() {
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.layout,
                0,
                &[data.set.set],
                &[i as u32 * data.object_stride],
            );
            let push = interface::PushConstants {
                object: i as u32,
                first_triangle: draw.first_triangle,
                ..t.push
            };
            d.cmd_push_constants(
                cmd,
                pipeline.layout,
                vk::ShaderStageFlags::ALL_GRAPHICS,
                0,
                push.bytes(),
            );
            d.cmd_draw_indexed(
                cmd,
                draw.index_count,
                1,
                draw.first_index,
                draw.vertex_offset,
                0,
            );
        }
        d.cmd_end_rendering(cmd);
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // Frames a caller recorded with `record` may still use the cached pipelines.
        self.gpu.wait_idle();
    }
}
