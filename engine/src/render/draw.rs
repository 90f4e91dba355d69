//! The draw pass and the frames the renderer records: a caller's attachments
//! ([`DrawTarget`]), the draw itself (`record_draw`: one instanced draw per run of one mesh),
//! the renderer's own frame (barriers, timestamps, the passes after the draw in `passes.rs`,
//! the readback), and [`Renderer::record`] into a caller's command buffer.
use ash::vk;

use super::frames::{FrameData, Slot};
use super::inputs::FrameInputs;
use super::passes::{blit_same_size, downsample_into, shading_pass};
use super::taa::{resolve, TaaFrame};
use super::targets::{
    DeferredTargets, SsaaTargets, Targets, VisibilitySamples, COLOR_FORMAT, DEPTH_FORMAT,
};
use super::{interface, GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::scene::Camera;
use crate::vk::access::{
    BLIT_DST, BLIT_SRC, COLOR_WRITE, COMPUTE_READ, COMPUTE_SAMPLED, COMPUTE_WRITE, COPY_SRC,
    DEPTH_WRITE, EARLIER_FRAME,
};
use crate::vk::commands::{copy_image_to_buffer, host_read_barrier, image_barrier, memory_barrier};
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

/// A caller's attachments for [`Renderer::record`]: views of images the caller owns, in
/// COLOR_ATTACHMENT_OPTIMAL and DEPTH_ATTACHMENT_OPTIMAL layouts when the recorded commands
/// run; `resolve` (with more than one sample) receives the average.
#[derive(Clone, Copy, Debug)]
pub struct DrawTarget {
    /// The colour attachment (the multisampled image with MSAA).
    pub color: vk::ImageView,
    /// The image of `color` (SSAA blits its average into it).
    pub color_image: vk::Image,
    /// Its format (part of the pipeline's key).
    pub color_format: vk::Format,
    /// The depth attachment, with as many samples as `color`.
    pub depth: vk::ImageView,
    /// Its format.
    pub depth_format: vk::Format,
    /// The size drawn.
    pub extent: vk::Extent2D,
    /// Rasterisation samples of `color` and `depth`.
    pub samples: vk::SampleCountFlags,
    /// Where an MSAA draw resolves to (single-sampled, COLOR_ATTACHMENT_OPTIMAL).
    pub resolve: Option<vk::ImageView>,
    /// Clear colour to 0 first; `false`: draw over what the attachment holds.
    pub clear_color: bool,
    /// Clear depth to 1 first; `false`: test against what it holds (a caller's depth
    /// pre-pass, earlier passes).
    pub clear_depth: bool,
}

/// What [`Renderer::record`] drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct RecordStats {
    /// The scene's objects.
    pub objects: usize,
    /// Of which drawn.
    pub drawn: usize,
    /// Of which culled: wholly outside the view frustum (the bounding sphere, widened by the
    /// footprint's reach of a few pixels).
    pub culled: usize,
    /// Of those drawn, with back faces culled (one-sided materials).
    pub one_sided: usize,
    /// The draw calls recorded: one per run of drawn objects that share a mesh and a cull
    /// mode (an instanced draw; SSAA and MSAA alike), so 2 for any number of instances of
    /// two one-sided meshes.
    pub draw_calls: usize,
}

/// The renderer's own images a frame draws into (its frame loop's, or TAA's in
/// `Renderer::record`), the frame's buffers, and its queries (None: untimed).
pub(super) struct OwnFrame<'a> {
    pub targets: &'a Targets,
    pub data: &'a FrameData,
    pub queries: Option<&'a crate::vk::query::Queries>,
}

/// A history left in GENERAL after a transfer read it, for the next frame's resolve.
const HISTORY_KEPT: crate::vk::access::Access = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COPY.as_raw() | vk::PipelineStageFlags2::BLIT.as_raw(),
    ),
    vk::AccessFlags2::empty(),
    vk::ImageLayout::GENERAL,
);

/// One object's draw in a frame: its index, and whether its back faces are culled.
#[derive(Clone, Copy, Debug)]
struct ObjectDraw {
    object: usize,
    cull_back: bool,
}

/// Every object of `scene`, drawn as its prepared material says (the renderer's own frames:
/// no frustum culling, so that its timings stay those of the whole scene).
fn every_object(scene: &GpuScene) -> Vec<ObjectDraw> {
    let objects = &scene.scene().objects;
    objects
        .iter()
        .enumerate()
        .map(|(object, o)| ObjectDraw {
            object,
            cull_back: !o.material.double_sided,
        })
        .collect()
}

/// The objects of `scene` a frame with `inputs` on a `size` target draws: those whose
/// bounding sphere is not wholly outside the view frustum.
fn visible_objects(scene: &GpuScene, inputs: &FrameInputs, size: (u32, u32)) -> Vec<ObjectDraw> {
    let prepared = scene.scene();
    let camera = inputs.camera;
    let view = camera.view();
    let (sx, sy) = camera.ray_scale(size.0, size.1);
    // The footprint (and the geometry stage's enlarged triangle) reaches a few pixels past a
    // triangle: 4 pixels at the sphere's depth, per unit depth.
    let reach = 4.0 * 2.0 * sy / size.1 as f64;
    let mut visible: Vec<ObjectDraw> = (0..prepared.objects.len())
        .filter_map(|i| {
            let (transform, material) = inputs.object(prepared, i);
            let (centre, radius) = scene.bounds[i];
            let c = (view * transform).transform_point3(centre);
            let scale = transform
                .x_axis
                .truncate()
                .length()
                .max(transform.y_axis.truncate().length())
                .max(transform.z_axis.truncate().length());
            let depth = -c.z;
            let r = radius * scale + reach * depth.max(0.0);
            // The side planes u = +-k depth (u = x with k = sx, u = y with k = sy): the signed
            // distance of the centre beyond one, against the radius.
            let sides = [(c.x, sx), (-c.x, sx), (c.y, sy), (-c.y, sy)];
            let outside = depth + r < camera.near
                || depth - r > camera.far
                || sides
                    .iter()
                    .any(|&(u, k)| (u - k * depth) / (1.0 + k * k).sqrt() > r);
            (!outside).then_some(ObjectDraw {
                object: i,
                cull_back: !material.double_sided,
            })
        })
        .collect();
    // Instances of one mesh drawn one after another, so that the draw's push constants (the
    // mesh's first triangle) are set once per mesh. The order changes only which of two
    // surfaces at exactly equal depth wins (the depth test is LESS).
    visible.sort_by_key(|d| (scene.draws[d.object].first_triangle, d.cull_back));
    visible
}

impl Renderer {
    /// Record one frame of the renderer's own: barriers, the draw (timed), SSAA's
    /// downsample or the deferred shading pass, TAA's resolve, and where `read_back` says
    /// the copy into the readback buffer.
    pub(super) fn record_frame(
        &self,
        slot: &Slot,
        targets: &Targets,
        scene: &GpuScene,
        t: &Technique,
        (pipelines, downsample): (DrawPipelines, Option<&Pipeline>),
        (taa, read_back): (Option<&TaaFrame>, bool),
    ) -> Result<()> {
        let cmd = slot.commands.cmd;
        slot.commands.begin()?;
        slot.queries.reset(cmd);
        let draws = every_object(scene);
        let own = OwnFrame {
            targets,
            data: &slot.data,
            queries: Some(&slot.queries),
        };
        self.record_own(cmd, &own, (scene, &draws), t, (pipelines, downsample), taa)?;
        if read_back {
            self.record_readback(cmd, targets, taa);
        }
        slot.queries
            .timestamp(cmd, 3, vk::PipelineStageFlags2::ALL_COMMANDS);
        slot.commands.end()
    }

    /// The body of a frame into the renderer's own targets: barriers, the draw (`draws`),
    /// SSAA's downsample or the deferred shading pass, TAA's resolve; timed where `queries`
    /// are given (timestamps 0 to 2). The image it leaves is the output, or with TAA the
    /// history the frame wrote (in GENERAL). Returns the draw calls recorded.
    fn record_own(
        &self,
        cmd: vk::CommandBuffer,
        own: &OwnFrame,
        (scene, draws): (&GpuScene, &[ObjectDraw]),
        t: &Technique,
        (pipelines, downsample): (DrawPipelines, Option<&Pipeline>),
        taa: Option<&TaaFrame>,
    ) -> Result<usize> {
        let gpu = &self.gpu;
        let targets = own.targets;
        let timestamp = |i: u32, stage| {
            if let Some(q) = own.queries {
                q.timestamp(cmd, i, stage);
            }
        };
        let key = targets.key;
        let (w, h) = (key.width, key.height);
        let (rw, rh) = (w * key.scale, h * key.scale);
        let multisampled = key.samples != vk::SampleCountFlags::TYPE_1;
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
        timestamp(0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        if let Some(q) = own.queries {
            q.begin_stats(cmd);
        }
        gpu.begin_label(cmd, &format!("draw ({})", t.mode()));
        let target = DrawTarget {
            color: draw_image.view,
            color_image: draw_image.raw,
            color_format: COLOR_FORMAT,
            depth: targets.depth.view,
            depth_format: DEPTH_FORMAT,
            extent: vk::Extent2D {
                width: rw,
                height: rh,
            },
            samples: key.samples,
            resolve: multisampled.then_some(targets.output.view),
            clear_color: true,
            clear_depth: true,
        };
        let mut draw_calls = record_draw(gpu, cmd, (scene, draws), t, pipelines, own.data, &target);
        if let (Some(x), Some(p)) = (&targets.visibility_samples, pipelines.samples) {
            let extent = target.extent;
            draw_calls +=
                record_visibility_samples(gpu, cmd, (scene, draws), t, p, own.data, (x, extent));
        }
        gpu.end_label(cmd);
        if let Some(q) = own.queries {
            q.end_stats(cmd);
        }
        timestamp(1, vk::PipelineStageFlags2::ALL_COMMANDS);
        // How the output was last written: by the draw (or MSAA's resolve), or by a pass.
        let mut written = COLOR_WRITE;
        if let (Some(large), Some(set), Some(down)) =
            (&targets.draw, &targets.downsample, downsample)
        {
            let out = targets.output.raw;
            downsample_into(gpu, cmd, down, set, (large.raw, out), (w, h, key.scale));
            written = COMPUTE_WRITE;
        } else if let (Some((ids, set)), Some(shade)) = (&targets.visibility, downsample) {
            let out = targets.output.raw;
            gpu.begin_label(cmd, "shading pass");
            image_barrier(gpu, cmd, ids.raw, color, COLOR_WRITE, COMPUTE_READ);
            image_barrier(gpu, cmd, out, color, EARLIER_FRAME, COMPUTE_WRITE);
            shading_pass(cmd, shade, [&own.data.set, &scene.set, set], t, (w, h));
            written = COMPUTE_WRITE;
            gpu.end_label(cmd);
        }
        match taa {
            Some(f) => {
                let out = (targets.output.raw, written);
                resolve(gpu, cmd, f, out, targets.depth.raw, (w, h));
            }
            None => {
                image_barrier(gpu, cmd, targets.output.raw, color, written, COPY_SRC);
            }
        }
        timestamp(2, vk::PipelineStageFlags2::ALL_COMMANDS);
        Ok(draw_calls)
    }

    /// Copy the frame's image (the output, or TAA's history; see `record_own`) into the
    /// readback buffer, visible to the host once the frame's fence is waited on.
    fn record_readback(&self, cmd: vk::CommandBuffer, targets: &Targets, taa: Option<&TaaFrame>) {
        let gpu = &self.gpu;
        let color = vk::ImageAspectFlags::COLOR;
        let result = match taa {
            Some(f) => {
                let result = f.history.colour[f.index % 2].raw;
                image_barrier(gpu, cmd, result, color, COMPUTE_WRITE, COPY_SRC);
                result
            }
            None => targets.output.raw,
        };
        gpu.begin_label(cmd, "readback");
        let extent = vk::Extent2D {
            width: targets.key.width,
            height: targets.key.height,
        };
        // Only the frames read back write the readback buffer (w * h * 16 bytes).
        copy_image_to_buffer(gpu, cmd, result, &targets.readback, extent);
        if taa.is_some() {
            // Back to GENERAL for the next frame's resolve, which reads it as its history.
            image_barrier(gpu, cmd, result, color, COPY_SRC, HISTORY_KEPT);
        }
        gpu.end_label(cmd);
        // Make the copy visible to the host.
        host_read_barrier(
            gpu,
            cmd,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
    }

    /// Per-frame buffers for drawing `scene` with [`Renderer::record`]; keep one per frame in
    /// flight and reuse it only after the frame that used it has finished.
    pub fn frame_data(&self, scene: &GpuScene) -> Result<FrameData> {
        FrameData::new(&self.gpu, scene.scene().objects.len())
    }

    /// Record the draw of `scene` with `t`, seen from `camera`, into the caller's command
    /// buffer `cmd` (recording, outside rendering) and attachments `target`, every mode
    /// included. SSAA draws at s times the size into images of its own kept in `data`,
    /// averages them into a 1x image (the box filter of [`Renderer::render`], so the same
    /// image) and blits that into `target.color_image` (which needs TRANSFER_DST usage); the
    /// colour image is left in COLOR_ATTACHMENT_OPTIMAL as every mode leaves it. With TAA
    /// (`ShadingOptions::taa`) successive calls accumulate: the frame is drawn into the
    /// renderer's own targets and its history blitted into `target.color_image` (a
    /// single-sampled, cleared target: [`Technique::target_samples`]); the frames are
    /// submitted in order on the renderer's queue.
    ///
    /// The contract, which the caller keeps: `data` is in use by no pending frame (one
    /// [`FrameData`] per frame in flight); the attachments are in the layouts [`DrawTarget`]
    /// names. Dropping the scene, `data` or the renderer while the submission runs is safe
    /// (the device defers their destruction). Objects wholly outside the view frustum are not
    /// drawn; the returned [`RecordStats`] counts them.
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        t: &Technique,
        camera: &Camera,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<RecordStats> {
        let inputs = FrameInputs::camera(camera);
        self.record_inputs(cmd, scene, t, &inputs, target, data)
    }

    /// [`Renderer::record`] with every per-frame input: the camera, each object's transform
    /// and material, the lights and the ambient light, written into `data` (no upload; the
    /// meshes and their records stay), after [`FrameInputs::check`].
    pub fn record_inputs(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        t: &Technique,
        inputs: &FrameInputs,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<RecordStats> {
        // The scene is uploaded (its records split, its memory held): what remains to check
        // is the technique against it and the device.
        self.check_technique(scene.scene(), t)?;
        inputs.check(scene.scene())?;
        if !data.fits(scene.scene().objects.len()) {
            return Err(EngineError::Options(format!(
                "the frame data holds fewer objects than the scene's {}; make it with \
                 Renderer::frame_data for this scene",
                scene.scene().objects.len()
            )));
        }
        if let Some(o) = t.options().taa {
            return self.record_taa(cmd, (scene, t, &o), inputs, target, data);
        }
        let (w, h, s) = (target.extent.width, target.extent.height, t.scale);
        if s > 1 && (target.samples != vk::SampleCountFlags::TYPE_1 || target.resolve.is_some()) {
            return Err(EngineError::Options(
                "ssaa draws into images of its own: give it a single-sampled target without \
                 a resolve"
                    .into(),
            ));
        }
        if t.deferred && (target.samples != vk::SampleCountFlags::TYPE_1 || !target.clear_color) {
            return Err(EngineError::option(
                "{pipeline} deferred shades every pixel of the target into images of its own: \
                 give it a single-sampled target whose colour is cleared",
            ));
        }
        if s > 1 && !(target.clear_color && target.clear_depth) {
            return Err(EngineError::Options(
                "ssaa draws into images of its own and cannot draw over the target's \
                 contents: give it a target that is cleared"
                    .into(),
            ));
        }
        let draws = visible_objects(scene, inputs, (w, h));
        // The deferred visibility pass draws every run instanced.
        let instanced = t.deferred || runs_instances(scene, &draws);
        let mut stats = RecordStats {
            objects: scene.scene().objects.len(),
            drawn: draws.len(),
            culled: scene.scene().objects.len() - draws.len(),
            one_sided: draws.iter().filter(|d| d.cull_back).count(),
            draw_calls: 0, // counted as recorded
        };
        let order: Vec<usize> = draws.iter().map(|d| d.object).collect();
        data.write(scene.scene(), inputs, (w * s, h * s), &order)?;
        if t.deferred {
            stats.draw_calls = self.record_deferred(cmd, (scene, &draws), t, target, data)?;
            return Ok(stats);
        }
        if s > 1 && !data.ssaa.as_ref().is_some_and(|x| x.key == (w, h, s)) {
            // The frame's previous SSAA images: free now, as `data` is in no pending frame.
            data.ssaa = Some(SsaaTargets::new(&self.gpu, (w, h, s))?);
        }
        let ssaa = data.ssaa.as_ref().filter(|_| s > 1);
        let (pipeline, downsample) = {
            let mut st = self.lock();
            let formats = match ssaa {
                Some(_) => (COLOR_FORMAT, DEPTH_FORMAT),
                None => (target.color_format, target.depth_format),
            };
            let layouts = [data.set.layout, scene.set.layout];
            let pipelines = self.pipelines(
                &mut st,
                t,
                (formats, target.samples),
                layouts,
                scene.shape(),
                instanced,
            )?;
            let downsample = match ssaa {
                Some(x) => Some(self.compute_pipeline(&mut st, "downsample.comp", x.set.layout)?),
                None => None,
            };
            (pipelines, downsample)
        };
        let pipelines = DrawPipelines {
            single: &pipeline.0,
            instanced: pipeline.1.as_deref(),
            every_run: false,
            samples: None,
        };
        // The caches keep the pipelines alive for as long as the renderer lives.
        let (Some(x), Some(down)) = (ssaa, downsample) else {
            stats.draw_calls =
                record_draw(&self.gpu, cmd, (scene, &draws), t, pipelines, data, target);
            return Ok(stats);
        };
        let gpu = &self.gpu;
        let color = vk::ImageAspectFlags::COLOR;
        // This frame data's previous frame has finished (the contract): its images' contents
        // are discarded.
        image_barrier(gpu, cmd, x.large.raw, color, EARLIER_FRAME, COLOR_WRITE);
        let depth = vk::ImageAspectFlags::DEPTH;
        image_barrier(gpu, cmd, x.depth.raw, depth, EARLIER_FRAME, DEPTH_WRITE);
        let large = DrawTarget {
            color: x.large.view,
            color_image: x.large.raw,
            color_format: COLOR_FORMAT,
            depth: x.depth.view,
            depth_format: DEPTH_FORMAT,
            extent: vk::Extent2D {
                width: w * s,
                height: h * s,
            },
            samples: vk::SampleCountFlags::TYPE_1,
            resolve: None,
            clear_color: true,
            clear_depth: true,
        };
        stats.draw_calls = record_draw(gpu, cmd, (scene, &draws), t, pipelines, data, &large);
        downsample_into(
            gpu,
            cmd,
            &down,
            &x.set,
            (x.large.raw, x.output.raw),
            (w, h, s),
        );
        image_barrier(gpu, cmd, x.output.raw, color, COMPUTE_WRITE, BLIT_SRC);
        image_barrier(gpu, cmd, target.color_image, color, COLOR_WRITE, BLIT_DST);
        blit_same_size(gpu, cmd, (x.output.raw, target.color_image), target.extent);
        image_barrier(gpu, cmd, target.color_image, color, BLIT_DST, COLOR_WRITE);
        Ok(stats)
    }
}

/// `Renderer::record`'s TAA: the renderer's own targets (as its frame loop's, with the
/// histories), the frames recorded since the history started, and the last frame's camera
/// (unjittered) and options (a change of either size, technique or options starts the history
/// again; so does [`Renderer::restart_history`]).
pub(super) struct RecordTaa {
    pub targets: Targets,
    pub frame: usize,
    pub previous: Option<crate::scene::Camera>,
    pub options: String,
}

impl Renderer {
    /// Start `Renderer::record`'s TAA history again at the next frame (a camera cut, a
    /// teleport): that frame is drawn alone.
    pub fn restart_history(&self) {
        if let Some(r) = self.lock().record_taa.as_mut() {
            (r.frame, r.previous) = (0, None);
        }
    }

    /// `record` with `--taa`: the frame drawn into the renderer's own targets (as its frame
    /// loop draws them, SSAA, MSAA and deferred included) from the camera turned by this
    /// frame's offset, resolved into the history, and the history blitted into
    /// `target.color_image` (left in COLOR_ATTACHMENT_OPTIMAL). The history is shared by the
    /// frames in flight: the caller submits them in order on the renderer's queue (whose
    /// barriers order one frame's use of it after the last's). The caller's depth attachment
    /// is not written.
    fn record_taa(
        &self,
        cmd: vk::CommandBuffer,
        (scene, t, o): (&GpuScene, &Technique, &crate::options::Taa),
        inputs: &FrameInputs,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<RecordStats> {
        if target.samples != vk::SampleCountFlags::TYPE_1
            || target.resolve.is_some()
            || !(target.clear_color && target.clear_depth)
        {
            return Err(EngineError::option(
                "{taa} draws into images of its own and keeps a history there: give it a \
                 single-sampled target without a resolve, cleared",
            ));
        }
        let (w, h) = (target.extent.width, target.extent.height);
        let key = super::targets::TargetKey {
            width: w,
            height: h,
            scale: t.scale,
            samples: t.samples,
            deferred: t.deferred,
            visibility_samples: t.visibility_samples,
            taa: true,
        };
        let options = format!("{:?}", t.options());
        let mut guard = self.lock();
        let st = &mut *guard;
        if !st
            .record_taa
            .as_ref()
            .is_some_and(|r| r.targets.key == key && r.options == options)
        {
            // The old targets, which frames in flight may still use, are destroyed by the
            // device when those frames are done (deferred deletion).
            st.record_taa = Some(RecordTaa {
                targets: Targets::new(&self.gpu, key)?,
                frame: 0,
                previous: None,
                options,
            });
        }
        let (i, previous) = match &st.record_taa {
            Some(r) => (r.frame, r.previous.clone()),
            None => return Err(EngineError::Internal("TAA's targets are missing".into())),
        };
        let camera = inputs.camera;
        let drawn = super::taa::drawn_camera(Some(o), camera, i, (w, h));
        let push = super::taa::TaaPush::new(o, (previous.as_ref(), camera), (w, h), t.scale);
        let jittered = FrameInputs {
            camera: &drawn,
            ..*inputs
        };
        let draws = visible_objects(scene, &jittered, (w, h));
        let order: Vec<usize> = draws.iter().map(|d| d.object).collect();
        data.write(scene.scene(), &jittered, (w * t.scale, h * t.scale), &order)?;
        let instanced = t.deferred || runs_instances(scene, &draws);
        let layouts = [data.set.layout, scene.set.layout];
        let formats = (COLOR_FORMAT, DEPTH_FORMAT);
        let (pipeline, instanced) = self.pipelines(
            st,
            t,
            (formats, t.samples),
            layouts,
            scene.shape(),
            instanced,
        )?;
        let samples = self.visibility_samples_pipeline(st, t, formats, layouts, scene.shape())?;
        let pass_layouts = st.record_taa.as_ref().map(|r| r.targets.pass_layouts());
        let (post, resolve_pipeline) = self.pass_pipelines(
            st,
            t,
            pass_layouts.unwrap_or_default(),
            layouts,
            scene.shape(),
        )?;
        let resolve_pipeline = resolve_pipeline
            .ok_or_else(|| EngineError::Internal("TAA's histories are missing".into()))?;
        let r = st
            .record_taa
            .as_mut()
            .ok_or_else(|| EngineError::Internal("TAA's targets are missing".into()))?;
        (r.frame, r.previous) = (i + 1, Some(camera.clone()));
        let history = r
            .targets
            .taa
            .as_ref()
            .ok_or_else(|| EngineError::Internal("TAA's histories are missing".into()))?;
        let frame = TaaFrame {
            pipeline: &resolve_pipeline,
            history,
            index: i,
            push,
        };
        let own = OwnFrame {
            targets: &r.targets,
            data,
            queries: None,
        };
        let pipelines = DrawPipelines {
            single: &pipeline,
            instanced: instanced.as_deref(),
            every_run: t.deferred,
            samples: samples.as_deref(),
        };
        let draw_calls = self.record_own(
            cmd,
            &own,
            (scene, &draws),
            t,
            (pipelines, post.as_deref()),
            Some(&frame),
        )?;
        let gpu = &self.gpu;
        let color = vk::ImageAspectFlags::COLOR;
        let result = history.colour[i % 2].raw;
        image_barrier(gpu, cmd, result, color, COMPUTE_WRITE, BLIT_SRC);
        image_barrier(gpu, cmd, target.color_image, color, COLOR_WRITE, BLIT_DST);
        blit_same_size(gpu, cmd, (result, target.color_image), target.extent);
        image_barrier(gpu, cmd, target.color_image, color, BLIT_DST, COLOR_WRITE);
        // Back to GENERAL for the next frame's resolve, which reads it as its history.
        image_barrier(gpu, cmd, result, color, BLIT_SRC, HISTORY_KEPT);
        Ok(RecordStats {
            objects: scene.scene().objects.len(),
            drawn: draws.len(),
            culled: scene.scene().objects.len() - draws.len(),
            one_sided: draws.iter().filter(|d| d.cull_back).count(),
            draw_calls,
        })
    }

    /// `record`'s deferred frame: the visibility pass into `data`'s own visibility image
    /// (with the caller's depth), the shading pass into its own radiance image, and that
    /// blitted into `target.color_image` (left in COLOR_ATTACHMENT_OPTIMAL). Returns the draw
    /// calls recorded.
    fn record_deferred(
        &self,
        cmd: vk::CommandBuffer,
        (scene, draws): (&GpuScene, &[ObjectDraw]),
        t: &Technique,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<usize> {
        let (w, h) = (target.extent.width, target.extent.height);
        let wanted =
            |x: &DeferredTargets| x.key == (w, h) && x.sample_count() == t.visibility_samples;
        if !data.deferred.as_ref().is_some_and(wanted) {
            // The frame's previous images: free now, as `data` is in no pending frame.
            data.deferred = Some(DeferredTargets::new(
                &self.gpu,
                (w, h),
                t.visibility_samples,
            )?);
        }
        let data = &*data;
        let x = data
            .deferred
            .as_ref()
            .ok_or_else(|| EngineError::Internal("the deferred images are missing".into()))?;
        let (visibility, samples, pass) = {
            let mut st = self.lock();
            let formats = (target.color_format, target.depth_format);
            let layouts = [data.set.layout, scene.set.layout];
            let (p, _) = self.pipelines(
                &mut st,
                t,
                (formats, target.samples),
                layouts,
                scene.shape(),
                true,
            )?;
            let samples = self.visibility_samples_pipeline(
                &mut st,
                t,
                (target.color_format, DEPTH_FORMAT),
                layouts,
                scene.shape(),
            )?;
            let layouts = [data.set.layout, scene.set.layout, x.set.layout];
            let pass = self.shading_pass(&mut st, t, layouts, scene.shape())?;
            (p, samples, pass)
        };
        let pass = pass.ok_or_else(|| EngineError::Internal("no shading pass".into()))?;
        let gpu = &self.gpu;
        let color = vk::ImageAspectFlags::COLOR;
        image_barrier(
            gpu,
            cmd,
            x.visibility.raw,
            color,
            EARLIER_FRAME,
            COLOR_WRITE,
        );
        let ids = DrawTarget {
            color: x.visibility.view,
            color_image: x.visibility.raw,
            color_format: super::technique::VISIBILITY_FORMAT,
            resolve: None,
            clear_color: true,
            ..*target
        };
        let pipelines = DrawPipelines {
            single: &visibility,
            instanced: Some(&visibility),
            every_run: true,
            samples: None,
        };
        let mut draw_calls = record_draw(gpu, cmd, (scene, draws), t, pipelines, data, &ids);
        if let (Some(s), Some(p)) = (&x.samples, samples.as_deref()) {
            let extent = target.extent;
            draw_calls +=
                record_visibility_samples(gpu, cmd, (scene, draws), t, p, data, (s, extent));
        }
        image_barrier(gpu, cmd, x.visibility.raw, color, COLOR_WRITE, COMPUTE_READ);
        image_barrier(gpu, cmd, x.output.raw, color, EARLIER_FRAME, COMPUTE_WRITE);
        shading_pass(cmd, &pass, [&data.set, &scene.set, &x.set], t, (w, h));
        image_barrier(gpu, cmd, x.output.raw, color, COMPUTE_WRITE, BLIT_SRC);
        image_barrier(gpu, cmd, target.color_image, color, COLOR_WRITE, BLIT_DST);
        blit_same_size(gpu, cmd, (x.output.raw, target.color_image), target.extent);
        image_barrier(gpu, cmd, target.color_image, color, BLIT_DST, COLOR_WRITE);
        Ok(draw_calls)
    }
}

/// The pipelines a draw pass binds: the technique's, and its instanced variant where some
/// mesh has consecutive draws (None: every draw by itself).
#[derive(Clone, Copy)]
pub(super) struct DrawPipelines<'a> {
    pub single: &'a Pipeline,
    pub instanced: Option<&'a Pipeline>,
    /// Every run instanced, lone draws too (the deferred visibility pass, whose fragments
    /// write the instance's record index).
    pub every_run: bool,
    /// The deferred candidate walk's multisampled visibility pass (`--msaa N`), drawn after
    /// the centres' (record_visibility_samples).
    pub samples: Option<&'a Pipeline>,
}

/// The deferred candidate walk's multisampled visibility pass (`--msaa N`): every run drawn
/// again with `pipeline` into `x`'s images at N samples (cleared: ids 0, depth 1), then
/// made readable to the shading pass's texelFetch. Returns the draw calls recorded.
fn record_visibility_samples(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    (scene, objects): (&GpuScene, &[ObjectDraw]),
    t: &Technique,
    pipeline: &Pipeline,
    data: &FrameData,
    (x, extent): (&VisibilitySamples, vk::Extent2D),
) -> usize {
    let color = vk::ImageAspectFlags::COLOR;
    // This frame's previous use of them has finished (the frame data's contract, or the
    // renderer's own slot): their contents are discarded.
    image_barrier(gpu, cmd, x.ids.raw, color, EARLIER_FRAME, COLOR_WRITE);
    let depth = vk::ImageAspectFlags::DEPTH;
    image_barrier(gpu, cmd, x.depth.raw, depth, EARLIER_FRAME, DEPTH_WRITE);
    gpu.begin_label(cmd, "visibility samples");
    let target = DrawTarget {
        color: x.ids.view,
        color_image: x.ids.raw,
        color_format: super::technique::VISIBILITY_FORMAT,
        depth: x.depth.view,
        depth_format: DEPTH_FORMAT,
        extent,
        samples: x.samples,
        resolve: None,
        clear_color: true,
        clear_depth: true,
    };
    let pipelines = DrawPipelines {
        single: pipeline,
        instanced: Some(pipeline),
        every_run: true,
        samples: None,
    };
    let n = record_draw(gpu, cmd, (scene, objects), t, pipelines, data, &target);
    gpu.end_label(cmd);
    image_barrier(gpu, cmd, x.ids.raw, color, COLOR_WRITE, COMPUTE_SAMPLED);
    n
}

/// Consecutive draws of one mesh with one cull mode: `count` draws from `start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Run {
    start: usize,
    count: usize,
}

/// `objects` split into runs of one mesh (its draw range) and one cull mode, each drawn as
/// one instanced draw; with `instancing` false, runs of one.
fn runs(draws: &[super::gpu_scene::Draw], objects: &[ObjectDraw], instancing: bool) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for (k, o) in objects.iter().enumerate() {
        let same = |r: &Run| {
            let first = &objects[r.start];
            first.cull_back == o.cull_back && draws[first.object] == draws[o.object]
        };
        match runs.last_mut() {
            Some(r) if instancing && same(r) => r.count += 1,
            _ => runs.push(Run { start: k, count: 1 }),
        }
    }
    runs
}

/// Whether `objects` has consecutive draws of one mesh (an instanced pipeline is wanted).
fn runs_instances(scene: &GpuScene, objects: &[ObjectDraw]) -> bool {
    runs(&scene.draws, objects, true)
        .iter()
        .any(|r| r.count > 1)
}

/// The draw pass: begin rendering (colour and depth cleared or loaded), bind, one indexed draw
/// per run of one mesh (instanced, or a lone draw with its object record at the frame set's
/// dynamic offset) with its push constants, end rendering. Returns the draw calls recorded.
fn record_draw(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    (scene, objects): (&GpuScene, &[ObjectDraw]),
    t: &Technique,
    pipelines: DrawPipelines,
    data: &FrameData,
    target: &DrawTarget,
) -> usize {
    let load = |clear: bool| {
        if clear {
            vk::AttachmentLoadOp::CLEAR
        } else {
            vk::AttachmentLoadOp::LOAD
        }
    };
    let mut color_att = vk::RenderingAttachmentInfo::default()
        .image_view(target.color)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(load(target.clear_color))
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        });
    if let Some(resolve) = target.resolve {
        // The samples are stored as well as resolved: a later pass may load them (another
        // GpuScene drawn over this one, `clear_color` false), and the resolve then averages
        // both passes' samples.
        color_att = color_att
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(resolve)
            .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    }
    let color_att = [color_att];
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(target.depth)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(load(target.clear_depth))
        // Kept: a later pass may test against it (another GpuScene drawn over this one,
        // `clear_depth` false), or read it.
        .store_op(vk::AttachmentStoreOp::STORE)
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
    if !(target.clear_color && target.clear_depth) {
        // Drawing over an earlier pass (the caller's, or another GpuScene's record): its
        // attachment writes made visible to this pass's loads, depth tests and writes.
        let attachments = (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
                | vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
                | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        );
        let loads = (
            attachments.0,
            attachments.1
                | vk::AccessFlags2::COLOR_ATTACHMENT_READ
                | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
        );
        memory_barrier(gpu, cmd, attachments, loads);
    }
    let d = &gpu.device;
    // SAFETY: `cmd` is recording; the pipeline, the set and the scene's buffers outlive the
    // submission (the renderer waits for its frames; `record`'s caller promises it), and the
    // attachments are in the layouts named above.
    unsafe {
        d.cmd_begin_rendering(cmd, &rendering);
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
            pipelines.single.layout,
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
        // A textured scene's interpolated pipelines read the UVs beside the vertices (the
        // same vertex offsets: one UV per vertex of `scene.vertices`).
        if let Some(uvs) = &scene.textures.vertex_uvs {
            if t.reads_vertex_uvs(true) {
                d.cmd_bind_vertex_buffers(cmd, 1, &[uvs.raw], &[0]);
            }
        }
        d.cmd_bind_index_buffer(cmd, indices.raw, 0, vk::IndexType::UINT32);
        // A front face winds counter-clockwise seen from outside, in view space (y up); the
        // projection's y flip meets Vulkan's framebuffer y, which points down, so it is
        // counter-clockwise there too (tests/tests/retained.rs checks a closed sphere).
        d.cmd_set_front_face(cmd, vk::FrontFace::COUNTER_CLOCKWISE);
        // Consecutive draws of one mesh with one cull mode are one instanced draw (their
        // records are consecutive: the frame writes them in draw order), a lone draw binds
        // its record by dynamic offset. The cull mode and the push constants (whose per-draw
        // part is the mesh's first triangle; `object` is read by no shader) are set only when
        // they change: the calls per draw are what recording many objects costs.
        let mut state: Option<(bool, u32)> = None;
        let mut bound: Option<vk::Pipeline> = None;
        let runs = runs(draws, objects, pipelines.instanced.is_some());
        for &run in &runs {
            let draw = &draws[objects[run.start].object];
            let cull_back = objects[run.start].cull_back;
            let instanced = pipelines
                .instanced
                .filter(|_| run.count > 1 || pipelines.every_run);
            let p = instanced.unwrap_or(pipelines.single);
            if bound != Some(p.raw) {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.raw);
                bound = Some(p.raw);
                // Both pipelines' layouts are made from the same set layouts and push range,
                // so bound sets and pushed constants stay valid; pushed again to be plain.
                state = None;
            }
            if !state.is_some_and(|(cull, _)| cull == cull_back) {
                d.cmd_set_cull_mode(
                    cmd,
                    if cull_back {
                        vk::CullModeFlags::BACK
                    } else {
                        vk::CullModeFlags::NONE
                    },
                );
            }
            if !state.is_some_and(|(_, first)| first == draw.first_triangle) {
                let push = interface::PushConstants {
                    object: run.start as u32,
                    first_triangle: draw.first_triangle,
                    ..t.push
                };
                d.cmd_push_constants(
                    cmd,
                    p.layout,
                    vk::ShaderStageFlags::ALL_GRAPHICS,
                    0,
                    push.bytes(),
                );
            }
            state = Some((cull_back, draw.first_triangle));
            // An instanced draw's instances read records run.start.. by gl_InstanceIndex
            // (first_instance = run.start); a lone draw's record is bound at its offset.
            let (offset, first_instance) = match instanced {
                Some(_) => (0, run.start as u32),
                None => (run.start as u32 * data.object_stride, 0),
            };
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                p.layout,
                0,
                &[data.set.set],
                &[offset],
            );
            d.cmd_draw_indexed(
                cmd,
                draw.index_count,
                run.count as u32,
                draw.first_index,
                draw.vertex_offset,
                first_instance,
            );
        }
        d.cmd_end_rendering(cmd);
        runs.len()
    }
}
