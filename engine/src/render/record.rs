//! A caller's frame: [`Renderer::record`] and [`Renderer::record_inputs`] into the caller's
//! command buffer and attachments, every mode included (SSAA, the deferred passes and TAA into
//! images of the renderer's own, the result blitted into the caller's colour image).
use ash::vk;

use super::draw::{
    record_draw, runs_instances, visible_objects, DrawPipelines, DrawTarget, ObjectDraw,
    RecordStats,
};
use super::frames::FrameData;
use super::inputs::FrameInputs;
use super::ssaa::{record_supersampled, SsaaTargets};
use super::targets::{COLOR_FORMAT, DEPTH_FORMAT};
use super::{GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::scene::Camera;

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
        check_target(t, target)?;
        let (w, h, s) = (target.extent.width, target.extent.height, t.scale);
        let draws = visible_objects(scene, inputs, (w, h));
        // The deferred visibility pass draws every run instanced.
        let instanced = t.deferred || runs_instances(scene, &draws);
        let order: Vec<usize> = draws.iter().map(|d| d.object).collect();
        data.write(scene.scene(), inputs, (w * s, h * s), &order)?;
        self.record_written(cmd, (scene, &draws, instanced), t, target, data)
    }

    /// The frame of a technique without TAA once its inputs are in `data` (the records of
    /// `draws`, in their order): the forward draw, SSAA or the deferred passes, into
    /// `target` (checked by `check_target`); `instanced`: some run of `draws` is drawn
    /// instanced (or the path draws every run so).
    pub(super) fn record_written(
        &self,
        cmd: vk::CommandBuffer,
        (scene, draws, instanced): (&GpuScene, &[ObjectDraw], bool),
        t: &Technique,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<RecordStats> {
        let (w, h, s) = (target.extent.width, target.extent.height, t.scale);
        // The draw calls are counted as they are recorded.
        let mut stats = record_stats(scene, draws, 0);
        if t.deferred {
            stats.draw_calls = self.record_deferred(cmd, (scene, draws), t, target, data)?;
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
                Some(x) => Some(self.downsample_pipeline(&mut st, x.set.layout)?),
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
                record_draw(&self.gpu, cmd, (scene, draws), t, pipelines, data, target);
            return Ok(stats);
        };
        let frame = (&*self.gpu, cmd);
        let draw = (scene, draws, pipelines);
        stats.draw_calls = record_supersampled(frame, draw, t, (x, &down), data, target)?;
        Ok(stats)
    }
}

/// What a technique without TAA asks of a caller's target (record_inputs's refusals).
pub(super) fn check_target(t: &Technique, target: &DrawTarget) -> Result<()> {
    let s = t.scale;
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
    Ok(())
}

/// What a recorded frame drew of `scene`: its objects, those `draws` drew (and culled, and
/// one-sided), and `draw_calls`.
pub(super) fn record_stats(
    scene: &GpuScene,
    draws: &[ObjectDraw],
    draw_calls: usize,
) -> RecordStats {
    // A live scene's hidden objects are neither drawn nor culled.
    let objects = scene.scene().objects.len() - scene.hidden_count;
    RecordStats {
        objects,
        drawn: draws.len(),
        culled: objects.saturating_sub(draws.len()),
        one_sided: draws.iter().filter(|d| d.cull_back).count(),
        draw_calls,
    }
}
