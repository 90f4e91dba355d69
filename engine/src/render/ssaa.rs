//! The SSAA path (`--mode ssaa`): its own images for a frame recorded into a caller's target
//! ([`SsaaTargets`]; the renderer's own frames keep theirs in `Targets`), the downsample pass
//! that box-averages the s x s draw (shaders/downsample.comp), and `Renderer::record`'s SSAA
//! frame: the draw at s times the size, the downsample, the blit into the caller's image.
use std::sync::Arc;

use ash::vk;

use super::draw::{record_draw, DrawPipelines, DrawTarget, ObjectDraw};
use super::frames::FrameData;
use super::graph::FrameImages;
use super::passes::blit_into_target;
use super::targets::{COLOR_FORMAT, DEPTH_FORMAT};
use super::{GpuScene, Technique};
use crate::error::Result;
use crate::vk::access::{COLOR_WRITE, COMPUTE_READ, COMPUTE_WRITE, DEPTH_WRITE, EARLIER_FRAME};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};
use crate::vk::pipeline::Pipeline;

/// SSAA's large colour image at s times `w` x `h`, and the downsample's set reading it and
/// writing `output` (made with STORAGE usage).
pub(super) fn supersampled(
    gpu: &Arc<Gpu>,
    (w, h, s): (u32, u32, u32),
    output: &Image,
) -> Result<(Image, DescriptorSet)> {
    let mut d = ImageDesc::color_target(w * s, h * s, COLOR_FORMAT);
    d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
    let large = Image::new(gpu, "supersampled target", d)?;
    let set = DescriptorSet::storage_image_pair(gpu, large.view, output.view)?;
    Ok((large, set))
}

/// SSAA's own images for a frame that [`Renderer::record`](super::Renderer::record) draws
/// into a caller's target: the large image and its depth at s times the size, the 1x average
/// the downsample writes (then blitted into the caller's image), and the downsample's set.
/// Kept in the frame's [`FrameData`](super::FrameData), so they are used by one frame at a time.
pub struct SsaaTargets {
    /// (width, height, s) of the caller's target and the factor.
    pub key: (u32, u32, u32),
    pub large: Image,
    pub depth: Image,
    pub output: Image,
    pub set: DescriptorSet,
}

impl SsaaTargets {
    pub fn new(gpu: &Arc<Gpu>, (w, h, s): (u32, u32, u32)) -> Result<SsaaTargets> {
        let mut out_desc = ImageDesc::color_target(w, h, COLOR_FORMAT);
        out_desc.usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let output = Image::new(gpu, "ssaa average", out_desc)?;
        let depth = Image::new(gpu, "ssaa depth", ImageDesc::depth_target(w * s, h * s))?;
        let (large, set) = supersampled(gpu, (w, h, s), &output)?;
        Ok(SsaaTargets {
            key: (w, h, s),
            large,
            depth,
            output,
            set,
        })
    }
}

/// SSAA's downsample (shaders/downsample.comp): `large` read, its s x s blocks averaged into
/// `out` (`w` x `h`), written in GENERAL layout.
pub(super) fn downsample_into(
    (gpu, cmd, images): (&Gpu, vk::CommandBuffer, &mut FrameImages),
    down: &Pipeline,
    set: &DescriptorSet,
    (large, out): (vk::Image, vk::Image),
    (w, h, s): (u32, u32, u32),
) -> Result<()> {
    gpu.begin_label(cmd, "downsample");
    images.pass(&[(large, COMPUTE_READ), (out, COMPUTE_WRITE)])?;
    down.dispatch(
        cmd,
        (&[set.set], &[]),
        &s.to_ne_bytes(),
        [w.div_ceil(8), h.div_ceil(8), 1],
    );
    gpu.end_label(cmd);
    Ok(())
}

/// `Renderer::record`'s SSAA frame: the draw into `x`'s large image and depth (s times the
/// target's size, cleared), its downsample into `x`'s 1x image with `down`, and that blitted
/// into the caller's colour image. Returns the draw calls recorded.
pub(super) fn record_supersampled(
    (gpu, cmd): (&Gpu, vk::CommandBuffer),
    (scene, draws, pipelines): (&GpuScene, &[ObjectDraw], DrawPipelines),
    t: &Technique,
    (x, down): (&SsaaTargets, &Pipeline),
    data: &FrameData,
    target: &DrawTarget,
) -> Result<usize> {
    let (w, h, s) = x.key;
    let (color, depth) = (vk::ImageAspectFlags::COLOR, vk::ImageAspectFlags::DEPTH);
    let mut images = FrameImages::new(gpu, cmd);
    // This frame data's previous frame has finished (the contract): its images' contents
    // are discarded. The caller's colour image is an attachment (the contract).
    images.enter(x.large.raw, color, EARLIER_FRAME);
    images.enter(x.depth.raw, depth, EARLIER_FRAME);
    images.enter(x.output.raw, color, EARLIER_FRAME);
    images.enter(target.color_image, color, COLOR_WRITE);
    images.pass(&[(x.large.raw, COLOR_WRITE), (x.depth.raw, DEPTH_WRITE)])?;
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
    let draw_calls = record_draw(gpu, cmd, (scene, draws), t, pipelines, data, &large);
    let frame = (gpu, cmd, &mut images);
    downsample_into(frame, down, &x.set, (x.large.raw, x.output.raw), (w, h, s))?;
    blit_into_target((gpu, cmd, &mut images), x.output.raw, target)?;
    Ok(draw_calls)
}
