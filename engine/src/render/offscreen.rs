//! Images a caller's own frame draws into with [`Renderer::record`](super::Renderer::record):
//! colour (f32 radiance, readable and an SSAA blit's destination), the multisampled colour an
//! MSAA technique draws into and resolves from, and depth; with the barriers that put them in
//! the layouts [`DrawTarget`] names and the copy of the colour image into a buffer. An engine
//! with images of its own does the same with them.
use std::sync::Arc;

use ash::vk;

use super::draw::DrawTarget;
use super::targets::{COLOR_FORMAT, DEPTH_FORMAT};
use super::Technique;
use crate::error::{EngineError, Result};
use crate::vk::access::{COLOR_WRITE, COPY_SRC, DEPTH_WRITE, EARLIER_FRAME};
use crate::vk::buffer::Buffer;
use crate::vk::commands::{copy_image_to_buffer, host_read_barrier, image_barrier};
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};

/// A caller's render target for one technique and size.
pub struct OffscreenTarget {
    /// The image the frame ends in (the resolve of MSAA, the blit of SSAA).
    pub(crate) color: Image,
    /// The multisampled colour image of an MSAA technique.
    pub(crate) multisampled: Option<Image>,
    /// Depth, with the technique's samples.
    pub(crate) depth: Image,
    /// The size.
    pub extent: vk::Extent2D,
    gpu: Arc<Gpu>,
}

impl OffscreenTarget {
    /// Images for `t` at `width` x `height` (RGBA f32 colour, the renderer's depth format).
    pub fn new(gpu: &Arc<Gpu>, t: &Technique, size: (u32, u32)) -> Result<Self> {
        OffscreenTarget::with_formats(gpu, t, size, (COLOR_FORMAT, DEPTH_FORMAT))
    }

    /// Images for `t` at `width` x `height` in the colour and depth `formats` (a caller's own,
    /// such as a swapchain's: what `Renderer::warm` builds the pipelines for).
    pub fn with_formats(
        gpu: &Arc<Gpu>,
        t: &Technique,
        (width, height): (u32, u32),
        (color_format, depth_format): (vk::Format, vk::Format),
    ) -> Result<Self> {
        let mut desc = ImageDesc::color_target(width, height, color_format);
        desc.usage |= vk::ImageUsageFlags::TRANSFER_DST;
        let color = Image::new(gpu, "offscreen colour", desc)?;
        let multisampled = if t.samples != vk::SampleCountFlags::TYPE_1 {
            let mut desc = ImageDesc::color_target(width, height, color_format);
            (desc.samples, desc.usage) = (t.samples, vk::ImageUsageFlags::COLOR_ATTACHMENT);
            Some(Image::new(gpu, "offscreen multisampled colour", desc)?)
        } else {
            None
        };
        let mut desc = ImageDesc::depth_target(width, height);
        (desc.samples, desc.format) = (t.samples, depth_format);
        let depth = Image::new(gpu, "offscreen depth", desc)?;
        Ok(OffscreenTarget {
            color,
            multisampled,
            depth,
            extent: vk::Extent2D { width, height },
            gpu: gpu.clone(),
        })
    }

    /// The attachments to record into (both cleared by the draw; set `clear_color` or
    /// `clear_depth` to `false` to draw over what an earlier pass left).
    pub fn draw_target(&self) -> DrawTarget {
        let drawn = self.multisampled.as_ref().unwrap_or(&self.color);
        DrawTarget {
            color: drawn.view,
            color_image: drawn.raw,
            color_format: drawn.desc.format,
            depth: self.depth.view,
            depth_format: self.depth.desc.format,
            extent: self.extent,
            samples: drawn.desc.samples,
            resolve: self.multisampled.as_ref().map(|_| self.color.view),
            clear_color: true,
            clear_depth: true,
        }
    }

    /// Record, before the draw, the transitions into the layouts the draw expects, after
    /// whatever an earlier frame did with the images (their contents discarded).
    pub fn begin(&self, cmd: vk::CommandBuffer) {
        let (gpu, colour) = (&self.gpu, vk::ImageAspectFlags::COLOR);
        image_barrier(gpu, cmd, self.color.raw, colour, EARLIER_FRAME, COLOR_WRITE);
        if let Some(m) = &self.multisampled {
            image_barrier(gpu, cmd, m.raw, colour, EARLIER_FRAME, COLOR_WRITE);
        }
        let depth = vk::ImageAspectFlags::DEPTH;
        image_barrier(gpu, cmd, self.depth.raw, depth, EARLIER_FRAME, DEPTH_WRITE);
    }

    /// Record, after the draw, the copy of the colour image into `buffer` (RGBA f32,
    /// width x height x 16 bytes, host-visible), made visible to the host once the submission
    /// has finished.
    pub fn copy_to(&self, cmd: vk::CommandBuffer, buffer: &Buffer) {
        let gpu = &self.gpu;
        let colour = vk::ImageAspectFlags::COLOR;
        image_barrier(gpu, cmd, self.color.raw, colour, COLOR_WRITE, COPY_SRC);
        copy_image_to_buffer(gpu, cmd, self.color.raw, buffer, self.extent);
        let (stage, access) = (
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        host_read_barrier(gpu, cmd, stage, access);
    }
}

/// A readback buffer's RGBA f32 pixels (the buffer's submission has finished).
pub fn read_pixels(buffer: &Buffer) -> Result<Vec<[f32; 4]>> {
    let bytes = buffer
        .mapped()
        .ok_or_else(|| EngineError::Internal("the readback buffer is not mapped".into()))?;
    Ok(bytes
        .chunks_exact(16)
        .map(|px| {
            std::array::from_fn(|c| {
                f32::from_ne_bytes([px[4 * c], px[4 * c + 1], px[4 * c + 2], px[4 * c + 3]])
            })
        })
        .collect())
}
