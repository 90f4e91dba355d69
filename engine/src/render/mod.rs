//! The GPU renderer, split by lifetime: a [`GpuScene`] is uploaded once; pipelines are built
//! once per renderer, keyed by their typed description; render targets are reused while the
//! size, scale and sample count stay; frames run two in flight (each slot with its command
//! buffer, fence, per-frame buffers and queries), and a resource replaced while a frame may use
//! it is freed only after that frame has finished. Everything is drawn offscreen into linear
//! radiance (R32G32B32A32_SFLOAT) with depth, timed with GPU timestamps and pipeline
//! statistics. [`Renderer::record`] draws a GPU scene into a caller's command buffer and
//! images instead.
internal! {
    frames, gpu_scene, gpu_textures, inputs, interface, motion, offscreen, prepare, present,
    provoking, shaders, subdivide, survey, taa, technique, variant,
}
mod checks;
mod deferred;
mod draw;
mod graph;
mod live;
mod passes;
mod pipelines;
mod record;
mod ssaa;
mod stats;
mod targets;
mod warm;
mod wavefront;

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use crate::error::{EngineError, Result};
use crate::options::ShadingOptions;
use crate::scene::Camera;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;
use crate::vk::query::PipelineStats;
#[cfg(feature = "eval")]
pub(crate) use checks::check_prepared;
use checks::largest_device_heap;
pub use checks::{check_memory, texture_bytes, upload_bytes};
use draw::DrawPipelines;
pub use draw::{DrawTarget, RecordStats};
pub use frames::FrameData;
use frames::{InFlight, Slot};
pub use gpu_scene::{GpuScene, RecordChunks};
pub use inputs::{FrameInputs, ObjectState};
pub use live::{LiveFrame, LiveScene, ObjectHandle};
pub use offscreen::{read_pixels, OffscreenTarget};
use prepare::PreparedScene;
pub use present::{Presented, Presenter};
use stats::median_timing;
pub use stats::{
    CandidateStats, FrameRecord, PassTiming, RenderStats, SetupStats, TextureStats, Timing,
};
pub use subdivide::SubdivStats;
pub use survey::{survey, DeviceReport};
use targets::{TargetKey, Targets};
pub use targets::{COLOR_FORMAT, DEPTH_FORMAT};
pub use technique::Technique;
pub use variant::Instrumentation;
pub use warm::{load_pipeline_cache, pipeline_cache_contents, shaders_compiled, PipelineCacheLoad};

/// A rendered image: RGBA linear radiance, alpha = coverage, row 0 at the top.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGBA radiance, rows from the top; alpha is coverage.
    pub radiance: Vec<[f32; 4]>,
}

/// How many frames to render: one untimed warm-up, then `frames` timed.
#[derive(Clone, Copy, Debug)]
pub struct FrameCount(pub usize);

/// The frames of one sequence: a warm-up frame, then `timed` timed frames; with `orbit_deg`
/// the eye turns about the axis through the target along `up` (right-handed), frame i of
/// 1..=timed at `orbit_deg * i / timed`, so the last frame is at `orbit_deg`.
#[derive(Clone, Copy, Debug)]
pub struct FramePlan {
    /// Timed frames, after one warm-up frame.
    pub timed: usize,
    /// Degrees the camera turns over the timed frames (0: still).
    pub orbit_deg: f64,
}

impl FramePlan {
    /// `timed` frames from the scene's camera.
    pub fn still(timed: usize) -> FramePlan {
        FramePlan {
            timed: timed.max(1),
            orbit_deg: 0.0,
        }
    }

    /// `timed` frames turning the camera by `deg` degrees (`Camera::orbited`).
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

/// The net under the scene's range checks (scene/range.rs): a read-back image with a NaN or
/// an infinity in any channel is an error naming the render (`o`) and the frame (`frame`: its
/// index among `of`), never an image written as if it were right.
fn check_finite(
    radiance: &[[f32; 4]],
    width: u32,
    o: &ShadingOptions,
    (frame, of): (usize, usize),
) -> Result<()> {
    let bad = radiance
        .iter()
        .filter(|p| !p.iter().all(|c| c.is_finite()))
        .count();
    let Some(first) = radiance
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    else {
        return Ok(());
    };
    let (x, y) = (first as u32 % width.max(1), first as u32 / width.max(1));
    let which = if of > 1 {
        format!(" in frame {frame} of {of}")
    } else {
        String::new()
    };
    Err(EngineError::NonFinite(format!(
        "the render ({}) wrote {bad} non-finite pixel(s) (NaN or infinity; the first at x {x}, \
         y {y}){which}; nothing is written: the scene passed the range checks, so this is a \
         bug in the engine, please report it with the scene",
        o.summary()
    )))
}

/// What a sequence of frames gave: the images read back, each timed frame's GPU ms (the draw,
/// and the whole frame), each frame's CPU record, and the last frame's pipeline statistics and
/// counters (fragments, and the candidate walk's counts).
struct Sequence {
    images: Vec<Vec<[f32; 4]>>,
    times: Vec<FrameTimes>,
    records: Vec<FrameRecord>,
    pipeline: Option<PipelineStats>,
    counted: Option<(u64, stats::CandidateStats)>,
}

/// The pipelines of the passes after a draw: SSAA's downsample or the deferred shading pass,
/// and TAA's resolve (None: not drawn).
type PassPipelines = (Option<pipelines::PostPass>, Option<Arc<Pipeline>>);

/// How a renderer is set up.
#[derive(Clone, Debug)]
pub struct RendererDesc {
    /// Frames recorded ahead of the GPU (at least 1; default 2).
    pub frames_in_flight: usize,
    /// What its shaders compute besides the image: each pixel's sample count instead of its
    /// radiance, a fragment counter, guards compiled out (tests; `tests/tests/guards.rs`).
    pub instrumentation: Instrumentation,
    /// At most this many triangles per chunk of per-triangle records (a power of two is
    /// taken); `None`: as many as the device's limits allow. Tests split small scenes with it
    /// to check that a split scene renders as one that is not.
    pub max_records_per_chunk: Option<u32>,
    /// At most this many rows per band of the deferred candidate walk's wavefront passes (a
    /// multiple of 8 is taken); `None`: as many as the device's limits allow. Tests split
    /// small images with it to check that a split image renders as one that is not.
    pub max_wavefront_rows: Option<u32>,
    /// At most this many entries in the wavefront passes' sample list (and their results and
    /// walk queue); `None`: as many as a band can ask for. Tests undersize the list with it:
    /// the pixels whose samples do not fit are refused whole by the shaders' guard.
    pub max_wavefront_samples: Option<u64>,
}

impl Default for RendererDesc {
    fn default() -> Self {
        RendererDesc {
            frames_in_flight: 2,
            instrumentation: Instrumentation::default(),
            max_records_per_chunk: None,
            max_wavefront_rows: None,
            max_wavefront_samples: None,
        }
    }
}

/// Mutable state, behind one lock: the renderer may be shared between threads.
#[derive(Default)]
struct State {
    slots: Vec<Slot>,
    targets: Option<Targets>,
    /// Every pipeline the renderer has built, by its typed description (render/pipelines.rs).
    pipelines: HashMap<pipelines::PipelineKey, Arc<Pipeline>>,
    /// `record`'s TAA: its own targets and history.
    record_taa: Option<taa::RecordTaa>,
    /// The last frame's draw pipelines (render/pipelines.rs).
    draw_memo: pipelines::DrawMemo,
    /// While `Renderer::warm` records its scratch frame: the draws' instanced pipelines are
    /// built whether or not that frame's camera shows runs of one mesh.
    every_variant: bool,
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

/// Wait for slot `k`'s frame, if it has one, and unless it was the warm-up frame add its times:
/// the draw (timestamps 0 to 1) and the draw with the pass after it (SSAA's downsample, the
/// deferred shading pass; 0 to 2).
fn finish_slot(s: &mut State, k: usize, times: &mut Vec<FrameTimes>) -> Result<()> {
    if let Some(done) = s.slots[k].wait()? {
        if done.index > 0 {
            let slot = &s.slots[k];
            let written = frames::FRAME_TIMESTAMPS + slot.pass_timestamps.get();
            if let Some(ms) = slot.queries.read_first_ms(written)? {
                times.push(FrameTimes {
                    draw: ms[1],
                    total: ms[2],
                    passes: wavefront::pass_times(&ms),
                });
            }
        }
    }
    Ok(())
}

/// One timed frame's GPU milliseconds: from its start to the draw's end and to the pass
/// after it's end, and each wavefront pass's (None: none timed).
struct FrameTimes {
    draw: f64,
    total: f64,
    passes: Option<[f64; wavefront::PASSES]>,
}

/// The wavefront passes' timings over the frames that timed them all (empty: none did).
fn shading_pass_timings(times: &[FrameTimes]) -> Vec<PassTiming> {
    let timed: Vec<&[f64; wavefront::PASSES]> =
        times.iter().filter_map(|t| t.passes.as_ref()).collect();
    if timed.len() < times.len() || timed.is_empty() {
        return Vec::new();
    }
    (wavefront::PASS_NAMES.iter().enumerate())
        .filter_map(|(i, name)| {
            let timing = median_timing(timed.iter().map(|t| t[i]).collect())?;
            Some(PassTiming {
                pass: name.to_string(),
                timing,
            })
        })
        .collect()
}

impl Renderer {
    /// A renderer on `gpu` with the default description.
    pub fn new(gpu: Arc<Gpu>) -> Renderer {
        Renderer::with_desc(gpu, RendererDesc::default())
    }

    /// A renderer on `gpu` made as `desc` says.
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

    /// The device it renders on.
    pub fn gpu(&self) -> &Arc<Gpu> {
        &self.gpu
    }

    /// How it was made.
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
            self.triangle_setup_pipeline(&mut s, layout)
        })?;
        let mut s = self.lock();
        s.setup.scene_uploads += 1;
        s.setup.upload_ms += uploaded.upload_ms;
        Ok(uploaded)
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
        let (mut frames, stats) = self.run_sequence(scene, t, plan, false)?;
        let frame = frames
            .pop()
            .ok_or_else(|| EngineError::Internal("a sequence of frames read none back".into()))?;
        Ok((frame, stats))
    }

    /// [`Renderer::render_frames`], reading every frame back, the warm-up frame first (`plan.
    /// timed + 1` images): the frames of a sequence that accumulates (`--taa`) as the
    /// benchmark measures them. Each frame is waited for before the next is recorded (one
    /// readback buffer), so the GPU times are those of frames one at a time.
    pub fn render_sequence(
        &self,
        scene: &GpuScene,
        t: &Technique,
        plan: &FramePlan,
    ) -> Result<(Vec<Frame>, RenderStats)> {
        self.run_sequence(scene, t, plan, true)
    }

    fn run_sequence(
        &self,
        scene: &GpuScene,
        t: &Technique,
        plan: &FramePlan,
        every: bool,
    ) -> Result<(Vec<Frame>, RenderStats)> {
        let prepared = scene.scene().clone();
        self.check(&prepared, t)?;
        let mut guard = self.lock();
        let s = &mut *guard;
        let result = self.run_frames(s, scene, t, plan, every);
        // Whatever happened, nothing this call submitted is left running.
        let drained = self.drain(s);
        let Sequence {
            images,
            times,
            records,
            pipeline,
            counted,
        } = result?;
        let counted_fragments = counted.as_ref().map(|c| c.0);
        let counted_candidates = counted
            .filter(|_| t.options().candidate_walk())
            .map(|c| c.1);
        drained?;
        let (w, h) = (prepared.width, prepared.height);
        // A renderer with guards compiled out (tests/guards.rs) renders what they prevent: its
        // NaNs are the test's finding, not an error.
        if self.desc.instrumentation.removed_guards.is_empty() {
            for (i, image) in images.iter().enumerate() {
                check_finite(image, w, t.options(), (i, images.len()))?;
            }
        }
        Ok((
            images
                .into_iter()
                .map(|radiance| Frame {
                    width: w,
                    height: h,
                    radiance,
                })
                .collect(),
            RenderStats {
                device: self.gpu.name.clone(),
                driver: self.gpu.driver.clone(),
                width: w,
                height: h,
                triangles: prepared.triangle_count(),
                gpu_ms: median_timing(times.iter().map(|t| t.total).collect()),
                gpu_passes_ms: median_timing(times.iter().map(|t| t.draw).collect()).zip(
                    median_timing(times.iter().map(|t| t.total - t.draw).collect()),
                ),
                shading_passes_ms: shading_pass_timings(&times),
                pipeline,
                setup: s.setup,
                frames: records,
                counted_fragments,
                counted_candidates,
                textures: scene.textures.stats(prepared.textured()),
            },
        ))
    }

    /// Wait for every slot's frame.
    fn drain(&self, s: &mut State) -> Result<()> {
        let mut first_error = None;
        for slot in &mut s.slots {
            if let Err(e) = slot.wait() {
                first_error = first_error.or(Some(e));
            }
        }
        first_error.map_or(Ok(()), Err)
    }

    fn run_frames(
        &self,
        s: &mut State,
        scene: &GpuScene,
        t: &Technique,
        plan: &FramePlan,
        every: bool,
    ) -> Result<Sequence> {
        let prepared = scene.scene();
        let key = TargetKey {
            width: prepared.width,
            height: prepared.height,
            scale: t.scale,
            samples: t.samples,
            deferred: t.deferred,
            visibility_samples: t.visibility_samples,
            wavefront: self.wavefront_size(t),
            taa: t.options().taa.is_some(),
        };
        if s.targets.as_ref().map(|x| x.key) != Some(key) {
            // Targets of another size; the old ones, which frames in flight may still use, are
            // destroyed by the device when those frames are done (deferred deletion).
            s.targets = Some(Targets::new(&self.gpu, key)?);
        }
        let total = plan.timed + 1;
        let mut seq = Sequence {
            images: Vec::new(),
            times: Vec::with_capacity(plan.timed),
            records: Vec::with_capacity(total),
            pipeline: None,
            counted: None,
        };
        let mut last_slot = 0;
        // TAA: the previous frame's unjittered camera (None: this frame starts the history).
        let mut previous: Option<Camera> = None;
        for i in 0..total {
            last_slot = self.run_frame(
                s,
                (scene, t, key),
                (plan, i, every),
                &mut previous,
                &mut seq,
            )?;
        }
        // The remaining frames, oldest first.
        let n = s.slots.len();
        for j in 1..=n {
            finish_slot(s, (last_slot + j) % n, &mut seq.times)?;
        }
        seq.pipeline = s.slots[last_slot].queries.read_stats()?;
        seq.counted = self.desc.instrumentation.count_fragments.then(|| {
            let data = &s.slots[last_slot].data;
            (data.counted_fragments(), data.counted_candidates())
        });
        let targets = s
            .targets
            .as_ref()
            .ok_or_else(|| EngineError::Internal("render targets are missing".into()))?;
        if !every {
            seq.images.push(offscreen::read_pixels(&targets.readback)?);
        }
        Ok(seq)
    }

    /// Frame `i` of `plan` (of `t` drawing `scene` into the targets of `key`): wait for its
    /// slot's previous frame, write its inputs, record and submit it, and with `every` read it
    /// back (its time then too). `previous` is the last frame's camera (TAA's reprojection).
    /// Returns the slot it was recorded in.
    fn run_frame(
        &self,
        s: &mut State,
        (scene, t, key): (&GpuScene, &Technique, TargetKey),
        (plan, i, every): (&FramePlan, usize, bool),
        previous: &mut Option<Camera>,
        seq: &mut Sequence,
    ) -> Result<usize> {
        let prepared = scene.scene();
        let objects = prepared.objects.len();
        let total = plan.timed + 1;
        let taa_options = t.options().taa;
        let k = i % self.desc.frames_in_flight;
        if s.slots.len() <= k {
            s.slots.push(Slot::new(&self.gpu, objects)?);
        }
        // The slot's previous frame: wait for it and take its time.
        finish_slot(s, k, &mut seq.times)?;
        let start = Instant::now();
        if !s.slots[k].data.fits(objects) {
            s.slots[k].data = FrameData::new(&self.gpu, objects)?;
        }
        let layouts = [s.slots[k].data.set.layout, scene.set.layout];
        let formats = (COLOR_FORMAT, DEPTH_FORMAT);
        // The renderer's own frames draw each object by itself, as their GPU time is what
        // they measure: an instanced draw's fragments read their record by texel fetches,
        // per lane on llvmpipe, which costs GPU time (docs/benchmarks/game-loop.md, "A game loop");
        // `record`, whose callers pay for every call on the CPU, instances. The
        // deferred visibility pass draws every run instanced (its fragments write the
        // instance's record index).
        let (pipeline, instanced) = self.pipelines(
            s,
            t,
            (formats, t.samples),
            layouts,
            scene.shape(),
            t.deferred,
        )?;
        let samples = self.visibility_samples_pipeline(s, t, formats, layouts, scene.shape())?;
        let pass_layouts = s.targets.as_ref().map(Targets::pass_layouts);
        let (post, taa_pipeline) = self.pass_pipelines(
            s,
            t,
            pass_layouts.unwrap_or_default(),
            layouts,
            scene.shape(),
        )?;
        let camera = plan.camera(&prepared.camera, i);
        let drawn = taa::drawn_camera(taa_options.as_ref(), &camera, i, (key.width, key.height));
        let taa_push = taa_options.map(|o| {
            taa::TaaPush::new(
                &o,
                (previous.as_ref(), &camera),
                (key.width, key.height),
                key.scale,
            )
        });
        // This frame's objects: a spinning one at its frame-i transform.
        let states = prepared.states_at(i);
        let before = previous.clone().filter(|_| taa_options.is_some());
        let inputs = |camera| FrameInputs {
            objects: states.as_deref(),
            ..FrameInputs::camera(camera)
        };
        // This frame's camera (an orbit moves it) and objects within the range the shaders
        // hold.
        inputs(&camera).check(prepared)?;
        *previous = Some(camera.clone());
        let size = (key.width * key.scale, key.height * key.scale);
        // Every object the frame draws (a live scene's hidden ones left out), in the order
        // record_frame draws them.
        let draws = draw::every_object(scene);
        let order: Vec<usize> = draws.iter().map(|d| d.object).collect();
        s.slots[k]
            .data
            .write(prepared, &inputs(&drawn), size, &order)?;
        let cameras = (before.as_ref(), &camera);
        let frame = (i, cameras, (key.width, key.height));
        let motion_pass = self.sequence_motion(s, k, (scene, &draws), frame)?;
        let slot = &mut s.slots[k];
        let targets = s
            .targets
            .as_ref()
            .ok_or_else(|| EngineError::Internal("render targets are missing".into()))?;
        let taa = match (&targets.taa, &taa_pipeline, taa_push) {
            (Some(history), Some(pipeline), Some(push)) => Some(taa::TaaFrame {
                pipeline,
                history,
                index: i,
                push: taa::TaaPush {
                    motion: motion_pass.is_some() as u32,
                    ..push
                },
                motion: motion_pass,
            }),
            _ => None,
        };
        self.record_frame(
            slot,
            targets,
            (scene, &draws),
            t,
            (
                DrawPipelines {
                    single: &pipeline,
                    instanced: instanced.as_deref(),
                    every_run: t.deferred,
                    samples: samples.as_deref(),
                },
                post.as_ref(),
            ),
            (taa.as_ref(), every || i + 1 == total),
        )?;
        slot.commands.submit()?;
        slot.pending = Some(InFlight { index: i });
        seq.records.push(FrameRecord {
            cpu_ms: start.elapsed().as_secs_f64() * 1e3,
            allocations: self.gpu.live_allocations(),
        });
        if every {
            // One readback buffer: this frame's image is read before the next is drawn.
            finish_slot(s, k, &mut seq.times)?;
            if let Some(tg) = &s.targets {
                seq.images.push(offscreen::read_pixels(&tg.readback)?);
            }
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_pixel_is_an_error_naming_the_render_and_where() {
        let o = ShadingOptions::new(crate::Mode::Aniso);
        let mut image = vec![[0.5f32, 0.5, 0.5, 1.0]; 12];
        assert!(check_finite(&image, 4, &o, (0, 1)).is_ok());
        image[6][1] = f32::NAN;
        image[9][3] = f32::INFINITY;
        let e = check_finite(&image, 4, &o, (2, 5)).unwrap_err().to_string();
        assert!(
            e.contains("--mode aniso")
                && e.contains("--samples 16")
                && e.contains("2 non-finite pixel(s)")
                && e.contains("x 2, y 1")
                && e.contains("frame 2 of 5"),
            "{e}"
        );
    }
}
