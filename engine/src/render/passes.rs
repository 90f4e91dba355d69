//! The blits that copy an image into a caller's or a swapchain's (the passes of the paths live
//! with them: SSAA's downsample in ssaa.rs, the deferred shading pass in deferred.rs, TAA's
//! resolve in taa.rs).
use ash::vk;

use super::draw::DrawTarget;
use super::graph::FrameImages;
use crate::error::Result;
use crate::vk::access::{BLIT_DST, BLIT_SRC, COLOR_WRITE};
use crate::vk::device::Gpu;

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

/// Blit `src` into the caller's colour image (which entered `images`), left in
/// COLOR_ATTACHMENT_OPTIMAL as every mode leaves it; `src` is left a blit's source.
pub(super) fn blit_into_target(
    (gpu, cmd, images): (&Gpu, vk::CommandBuffer, &mut FrameImages),
    src: vk::Image,
    target: &DrawTarget,
) -> Result<()> {
    images.pass(&[(src, BLIT_SRC), (target.color_image, BLIT_DST)])?;
    blit_same_size(gpu, cmd, (src, target.color_image), target.extent);
    images.leave(target.color_image, COLOR_WRITE)
}
