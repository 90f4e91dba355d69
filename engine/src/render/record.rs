//! A caller's frame: [`Renderer::record`] and [`Renderer::record_inputs`] into the caller's
//! command buffer and attachments, every mode included (SSAA, the deferred passes and TAA into
//! images of the renderer's own, the result blitted into the caller's colour image).
use ash::vk;

use super::draw::{
    record_draw, record_visibility_samples, runs_instances, visible_objects, DrawPipelines,
    DrawTarget, ObjectDraw, OwnFrame, RecordStats, HISTORY_KEPT,
};
use super::frames::FrameData;
use super::inputs::FrameInputs;
use super::passes::{blit_same_size, downsample_into, shading_pass};
use super::taa::TaaFrame;
use super::targets::{DeferredTargets, SsaaTargets, Targets, COLOR_FORMAT, DEPTH_FORMAT};
use super::{GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::scene::Camera;
use crate::vk::access::{
    BLIT_DST, BLIT_SRC, COLOR_WRITE, COMPUTE_READ, COMPUTE_WRITE, DEPTH_WRITE, EARLIER_FRAME,
};
use crate::vk::commands::image_barrier;
use crate::vk::device::Gpu;

impl Renderer {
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
    ///
    /// # Safety
    /// `cmd` is a command buffer of this renderer's device (allocated from a pool of the
    /// queue family [`Renderer::gpu`] submits on), begun and outside a render pass; it is
    /// submitted on that queue (`Gpu::submit`, which orders it with the renderer's own
    /// submissions) or never; `target`'s images and views are alive until that submission has
    /// finished, and in the layouts [`DrawTarget`] names. The engine cannot check a raw
    /// handle: a command buffer of another device, or images freed before the submission ends,
    /// is undefined behaviour in the driver, not an error.
    pub unsafe fn record(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        t: &Technique,
        camera: &Camera,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<RecordStats> {
        let inputs = FrameInputs::camera(camera);
        // SAFETY: the caller keeps record's contract, which is record_inputs's.
        unsafe { self.record_inputs(cmd, scene, t, &inputs, target, data) }
    }

    /// [`Renderer::record`] with every per-frame input: the camera, each object's transform
    /// and material, the lights and the ambient light, written into `data` (no upload; the
    /// meshes and their records stay), after [`FrameInputs::check`].
    ///
    /// # Safety
    /// `cmd` is a command buffer of this renderer's device (allocated from a pool of the
    /// queue family [`Renderer::gpu`] submits on), begun and outside a render pass; it is
    /// submitted on that queue (`Gpu::submit`, which orders it with the renderer's own
    /// submissions) or never; `target`'s images and views are alive until that submission has
    /// finished, and in the layouts [`DrawTarget`] names. The engine cannot check a raw
    /// handle: a command buffer of another device, or images freed before the submission ends,
    /// is undefined behaviour in the driver, not an error.
    pub unsafe fn record_inputs(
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
            return Err(EngineError::options(format!(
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
            return Err(EngineError::options(
                "ssaa draws into images of its own: give it a single-sampled target without \
                 a resolve",
            ));
        }
        if t.deferred && (target.samples != vk::SampleCountFlags::TYPE_1 || !target.clear_color) {
            return Err(EngineError::option(
                "{pipeline} deferred shades every pixel of the target into images of its own: \
                 give it a single-sampled target whose colour is cleared",
            ));
        }
        if s > 1 && !(target.clear_color && target.clear_depth) {
            return Err(EngineError::options(
                "ssaa draws into images of its own and cannot draw over the target's \
                 contents: give it a target that is cleared",
            ));
        }
        let draws = visible_objects(scene, inputs, (w, h));
        // The deferred visibility pass draws every run instanced.
        let instanced = t.deferred || runs_instances(scene, &draws);
        // The draw calls are counted as they are recorded.
        let mut stats = record_stats(scene, &draws, 0);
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
        blit_into_target(gpu, cmd, x.output.raw, target);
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

    /// `record`'s TAA targets for `key` and `options` (made anew, and the history started,
    /// where either changed): the frame index of the history and the last frame's camera.
    fn record_taa_targets(
        &self,
        st: &mut super::State,
        key: super::targets::TargetKey,
        options: String,
    ) -> Result<(usize, Option<Camera>)> {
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
        match &st.record_taa {
            Some(r) => Ok((r.frame, r.previous.clone())),
            None => Err(EngineError::Internal("TAA's targets are missing".into())),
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
        let (i, previous) = self.record_taa_targets(st, key, options)?;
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
        blit_into_target(gpu, cmd, result, target);
        // Back to GENERAL for the next frame's resolve, which reads it as its history.
        image_barrier(gpu, cmd, result, color, BLIT_SRC, HISTORY_KEPT);
        Ok(record_stats(scene, &draws, draw_calls))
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
        blit_into_target(gpu, cmd, x.output.raw, target);
        Ok(draw_calls)
    }
}

/// What a recorded frame drew of `scene`: its objects, those `draws` drew (and culled, and
/// one-sided), and `draw_calls`.
fn record_stats(scene: &GpuScene, draws: &[ObjectDraw], draw_calls: usize) -> RecordStats {
    RecordStats {
        objects: scene.scene().objects.len(),
        drawn: draws.len(),
        culled: scene.scene().objects.len() - draws.len(),
        one_sided: draws.iter().filter(|d| d.cull_back).count(),
        draw_calls,
    }
}

/// Blit `src` (written by a compute pass) into the caller's colour image, which is left in
/// COLOR_ATTACHMENT_OPTIMAL as every mode leaves it; `src` is left a blit's source.
fn blit_into_target(gpu: &Gpu, cmd: vk::CommandBuffer, src: vk::Image, target: &DrawTarget) {
    let color = vk::ImageAspectFlags::COLOR;
    image_barrier(gpu, cmd, src, color, COMPUTE_WRITE, BLIT_SRC);
    image_barrier(gpu, cmd, target.color_image, color, COLOR_WRITE, BLIT_DST);
    blit_same_size(gpu, cmd, (src, target.color_image), target.extent);
    image_barrier(gpu, cmd, target.color_image, color, BLIT_DST, COLOR_WRITE);
}
