//! Named image accesses for barriers (`commands::image_barrier`): each a pipeline stage,
//! an access and the layout the image is in for it, as the renderer and the presenter use
//! them.
use ash::vk;

/// (stages, accesses, layout) of one use of an image.
pub type Access = (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout);

/// Whatever an earlier frame did with a target (frames in flight share them): wait for all
/// of its writes, discard the contents.
pub const EARLIER_FRAME: Access = (
    vk::PipelineStageFlags2::ALL_COMMANDS,
    vk::AccessFlags2::MEMORY_WRITE,
    vk::ImageLayout::UNDEFINED,
);
/// An earlier frame's colour or transfer work on the image: an execution dependency on
/// those stages (nothing to make visible), contents discarded.
pub const NOTHING: Access = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT.as_raw()
            | vk::PipelineStageFlags2::TRANSFER.as_raw(),
    ),
    vk::AccessFlags2::empty(),
    vk::ImageLayout::UNDEFINED,
);
/// Written as a colour attachment.
pub const COLOR_WRITE: Access = (
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
);
/// The previous frame's depth writes, contents discarded.
pub const EARLIER_DEPTH: Access = (
    vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
    vk::ImageLayout::UNDEFINED,
);
/// Read and written as the depth attachment.
pub const DEPTH_WRITE: Access = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw(),
    ),
    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
);
/// Read by a copy.
pub const COPY_SRC: Access = (
    vk::PipelineStageFlags2::COPY,
    vk::AccessFlags2::TRANSFER_READ,
    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
);
/// Read by a blit.
pub const BLIT_SRC: Access = (
    vk::PipelineStageFlags2::BLIT,
    vk::AccessFlags2::TRANSFER_READ,
    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
);
/// Written by a blit.
pub const BLIT_DST: Access = (
    vk::PipelineStageFlags2::BLIT,
    vk::AccessFlags2::TRANSFER_WRITE,
    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
);
/// Read by a compute shader as a storage image.
pub const COMPUTE_READ: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_STORAGE_READ,
    vk::ImageLayout::GENERAL,
);
/// Written by a compute shader as a storage image.
pub const COMPUTE_WRITE: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_STORAGE_WRITE,
    vk::ImageLayout::GENERAL,
);
/// Read by a compute shader as a sampled colour image (texelFetch), left in GENERAL.
pub const COMPUTE_SAMPLED: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_SAMPLED_READ,
    vk::ImageLayout::GENERAL,
);
/// Read by a compute shader as a sampled depth image (texelFetch).
pub const DEPTH_SAMPLED: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_SAMPLED_READ,
    vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
);
/// Written by a compute shader as a storage image and perhaps then copied or blitted out, left
/// in GENERAL (a history that the next frame reads).
pub const COMPUTE_WRITTEN: Access = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags2::COPY.as_raw()
            | vk::PipelineStageFlags2::BLIT.as_raw(),
    ),
    vk::AccessFlags2::SHADER_STORAGE_WRITE,
    vk::ImageLayout::GENERAL,
);
/// Handed to the presentation engine.
pub const PRESENT: Access = (
    vk::PipelineStageFlags2::BOTTOM_OF_PIPE,
    vk::AccessFlags2::empty(),
    vk::ImageLayout::PRESENT_SRC_KHR,
);
