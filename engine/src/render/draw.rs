//! The draw pass and the frames the renderer records: a caller's attachments
//! ([`DrawTarget`]), the draw itself (`record_draw`: one indexed draw per object), the
//! renderer's own frame (barriers, timestamps, SSAA's downsample, the readback), and
//! [`Renderer::record`] into a caller's command buffer.
use ash::vk;

use super::frames::{FrameData, Slot};
use super::inputs::FrameInputs;
use super::targets::{SsaaTargets, Targets, COLOR_FORMAT, DEPTH_FORMAT};
use super::{interface, GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::scene::Camera;
use crate::vk::access::{
    BLIT_DST, BLIT_SRC, COLOR_WRITE, COMPUTE_READ, COMPUTE_WRITE, COPY_SRC, DEPTH_WRITE,
    EARLIER_FRAME,
};
use crate::vk::commands::{copy_image_to_buffer, host_read_barrier, image_barrier};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

/// A caller's attachments for [`Renderer::record`]: views of images the caller owns, in
/// COLOR_ATTACHMENT_OPTIMAL and DEPTH_ATTACHMENT_OPTIMAL layouts when the recorded commands
/// run; `resolve` (with more than one sample) receives the average.
#[derive(Clone, Copy, Debug)]
pub struct DrawTarget {
    pub color: vk::ImageView,
    /// The image of `color` (SSAA blits its average into it).
    pub color_image: vk::Image,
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
        };
        record_draw(gpu, cmd, scene, t, pipeline, &slot.data, &target);
        gpu.end_label(cmd);
        queries.end_stats(cmd);
        queries.timestamp(cmd, 1, vk::PipelineStageFlags2::ALL_COMMANDS);
        if let (Some(large), Some(set), Some(down)) =
            (&targets.draw, &targets.downsample, downsample)
        {
            let out = targets.output.raw;
            downsample_into(gpu, cmd, down, set, (large.raw, out), (w, h, key.scale));
            image_barrier(gpu, cmd, out, color, COMPUTE_WRITE, COPY_SRC);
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
    /// buffer `cmd` (recording, outside rendering) and attachments `target`, every mode
    /// included. SSAA draws at s times the size into images of its own kept in `data`,
    /// averages them into a 1x image (the box filter of [`Renderer::render`], so the same
    /// image) and blits that into `target.color_image` (which needs TRANSFER_DST usage); the
    /// colour image is left in COLOR_ATTACHMENT_OPTIMAL as every mode leaves it.
    ///
    /// The contract, which the caller keeps: `data` is in use by no pending frame (one
    /// [`FrameData`] per frame in flight); `scene`, `data` and the attachments outlive the
    /// submission (a [`GpuScene`] and a [`FrameData`] are freed when dropped, not deferred);
    /// the attachments are in the layouts [`DrawTarget`] names. The recorded commands clear
    /// colour and depth.
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        t: &Technique,
        camera: &Camera,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<()> {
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
    ) -> Result<()> {
        self.check(scene.scene(), t)?;
        inputs.check(scene.scene())?;
        if !data.fits(scene.scene().objects.len()) {
            return Err(EngineError::Options(format!(
                "the frame data holds fewer objects than the scene's {}; make it with \
                 Renderer::frame_data for this scene",
                scene.scene().objects.len()
            )));
        }
        let (w, h, s) = (target.extent.width, target.extent.height, t.scale);
        if s > 1 && (target.samples != vk::SampleCountFlags::TYPE_1 || target.resolve.is_some()) {
            return Err(EngineError::Options(
                "ssaa draws into images of its own: give it a single-sampled target without \
                 a resolve"
                    .into(),
            ));
        }
        data.write(scene.scene(), inputs, (w * s, h * s))?;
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
            let pipeline =
                self.pipeline(&mut st, t, formats, target.samples, layouts, scene.chunks)?;
            let downsample = match ssaa {
                Some(x) => Some(self.compute_pipeline(&mut st, "downsample.comp", x.set.layout)?),
                None => None,
            };
            (pipeline, downsample)
        };
        // The caches keep the pipelines alive for as long as the renderer lives.
        let (Some(x), Some(down)) = (ssaa, downsample) else {
            record_draw(&self.gpu, cmd, scene, t, &pipeline, data, target);
            return Ok(());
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
        };
        record_draw(gpu, cmd, scene, t, &pipeline, data, &large);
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
        Ok(())
    }
}

/// SSAA's downsample (shaders/downsample.comp): wait for the draw into `large`, average its
/// s x s blocks into `out` (`w` x `h`), left in GENERAL layout for the compute writes.
fn downsample_into(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    down: &Pipeline,
    set: &DescriptorSet,
    (large, out): (vk::Image, vk::Image),
    (w, h, s): (u32, u32, u32),
) {
    gpu.begin_label(cmd, "downsample");
    let color = vk::ImageAspectFlags::COLOR;
    image_barrier(gpu, cmd, large, color, COLOR_WRITE, COMPUTE_READ);
    image_barrier(gpu, cmd, out, color, EARLIER_FRAME, COMPUTE_WRITE);
    down.dispatch(
        cmd,
        set.set,
        &s.to_ne_bytes(),
        [w.div_ceil(8), h.div_ceil(8), 1],
    );
    gpu.end_label(cmd);
}

/// Copy `src` into `dst`, both `extent` and in TRANSFER_SRC / TRANSFER_DST layouts, through a
/// blit: one texel to one (nearest), converting the format (e.g. f32 radiance to the sRGB
/// encoding of a swapchain image).
fn blit_same_size(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    (src, dst): (vk::Image, vk::Image),
    extent: vk::Extent2D,
) {
    let layer = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let corners = [
        vk::Offset3D::default(),
        vk::Offset3D {
            x: extent.width as i32,
            y: extent.height as i32,
            z: 1,
        },
    ];
    let region = [vk::ImageBlit {
        src_subresource: layer,
        src_offsets: corners,
        dst_subresource: layer,
        dst_offsets: corners,
    }];
    // SAFETY: `cmd` is recording outside rendering; both images are live, in the layouts
    // named, and of formats that support blits (f32 colour and swapchain formats do).
    unsafe {
        gpu.device.cmd_blit_image(
            cmd,
            src,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            dst,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &region,
            vk::Filter::NEAREST,
        )
    };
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
