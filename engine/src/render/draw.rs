//! The draw pass and the frames the renderer records: a caller's attachments
//! ([`DrawTarget`]), the draw itself (`record_draw`: one indexed draw per object), the
//! renderer's own frame (barriers, timestamps, SSAA's downsample, the readback), and
//! [`Renderer::record`] into a caller's command buffer.
use ash::vk;

use super::frames::{FrameData, Slot};
use super::targets::{Targets, COLOR_FORMAT, DEPTH_FORMAT};
use super::{interface, GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::scene::Camera;
use crate::vk::access::{
    COLOR_WRITE, COMPUTE_READ, COMPUTE_WRITE, COPY_SRC, DEPTH_WRITE, EARLIER_FRAME,
};
use crate::vk::commands::{copy_image_to_buffer, host_read_barrier, image_barrier};
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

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

impl Renderer {
    /// Record one frame of the renderer's own: barriers, the draw (timed), SSAA's
    /// downsample, and on the last frame the copy into the readback buffer.
    pub(super) fn record_frame(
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
            let extent = vk::Extent2D {
                width: w,
                height: h,
            };
            // Only the last frame of a sequence writes the readback buffer (w * h * 16 bytes).
            copy_image_to_buffer(gpu, cmd, targets.output.raw, &targets.readback, extent);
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
