//! The passes of a frame around the draw: SSAA's downsample, the deferred pipeline's shading
//! pass, and the blit that copies an image into a caller's.
use ash::vk;

use super::Technique;
use crate::vk::access::{COLOR_WRITE, COMPUTE_READ, COMPUTE_WRITE, EARLIER_FRAME};
use crate::vk::commands::image_barrier;
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

/// SSAA's downsample (shaders/downsample.comp): wait for the draw into `large`, average its
/// s x s blocks into `out` (`w` x `h`), left in GENERAL layout for the compute writes.
pub(super) fn downsample_into(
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
        (&[set.set], &[]),
        &s.to_ne_bytes(),
        [w.div_ceil(8), h.div_ceil(8), 1],
    );
    gpu.end_label(cmd);
}

/// The deferred shading pass (shaders/deferred_shading.comp) over `w` x `h` pixels in 8 x 8
/// tiles: the frame set (its object record offset 0: the pass reads the records by index),
/// the scene's records, and the visibility image read with the output written (GENERAL).
pub(super) fn shading_pass(
    cmd: vk::CommandBuffer,
    pass: &Pipeline,
    [frame, scene, images]: [&DescriptorSet; 3],
    t: &Technique,
    (w, h): (u32, u32),
) {
    let sets = [frame.set, scene.set, images.set];
    pass.dispatch(
        cmd,
        (&sets, &[0]),
        t.push.bytes(),
        [w.div_ceil(8), h.div_ceil(8), 1],
    );
}

/// Copy `src` into `dst`, both `extent` and in TRANSFER_SRC / TRANSFER_DST layouts, through a
/// blit: one texel to one (nearest), converting the format (e.g. f32 radiance to the sRGB
/// encoding of a swapchain image).
pub(super) fn blit_same_size(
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
