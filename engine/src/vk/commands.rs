//! Command pools, command buffers and the fence that a submit waits on.
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use ash::vk;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// A command pool with one primary command buffer and a fence, for record-once,
/// submit-many headless work.
pub struct Commands {
    /// The pool.
    pub pool: vk::CommandPool,
    /// Its one command buffer.
    pub cmd: vk::CommandBuffer,
    /// Signalled when a submission of the buffer has finished.
    pub fence: vk::Fence,
    /// The deferred-deletion timeline's value of the submission not yet waited for (0: none;
    /// the fence is in use until it is waited for).
    submitted: AtomicU64,
    gpu: Arc<Gpu>,
}

impl Commands {
    /// A pool, a buffer and an unsignalled fence; `name` labels them.
    pub fn new(gpu: &Arc<Gpu>, name: &str) -> Result<Commands> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(gpu.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create info for the device's graphics family.
        let pool = unsafe { gpu.device.create_command_pool(&info, None) }
            .map_err(EngineError::vk("vkCreateCommandPool"))?;
        let mut commands = Commands {
            pool,
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            submitted: AtomicU64::new(0),
            gpu: gpu.clone(),
        };
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live; one buffer is requested.
        commands.cmd = unsafe { gpu.device.allocate_command_buffers(&alloc) }
            .map_err(EngineError::vk("vkAllocateCommandBuffers"))?[0];
        // SAFETY: plain fence creation.
        commands.fence = unsafe {
            gpu.device
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .map_err(EngineError::vk("vkCreateFence"))?;
        gpu.set_name(pool, name);
        gpu.set_name(commands.cmd, name);
        Ok(commands)
    }

    /// Begin recording (the buffer may be submitted several times).
    pub fn begin(&self) -> Result<()> {
        // SAFETY: the buffer is not pending (its owner waits on the fence before recording).
        unsafe {
            self.gpu
                .device
                .begin_command_buffer(self.cmd, &vk::CommandBufferBeginInfo::default())
        }
        .map_err(EngineError::vk("vkBeginCommandBuffer"))
    }

    /// End recording.
    pub fn end(&self) -> Result<()> {
        // SAFETY: the buffer is recording.
        unsafe { self.gpu.device.end_command_buffer(self.cmd) }
            .map_err(EngineError::vk("vkEndCommandBuffer"))
    }

    /// Submit the recorded buffer (the queue's lock is taken by `Gpu::submit`); its fence
    /// signals when it is done. Call `wait` before recording it again.
    pub fn submit(&self) -> Result<()> {
        let cmds = [self.cmd];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        let value = self.gpu.submit(&submit, self.fence)?;
        self.track(value);
        Ok(())
    }

    /// A submission of this buffer with this fence made through [`Gpu::submit`], which
    /// returned `value`: `wait` then also waits for it to pass the deferred-deletion timeline.
    pub fn track(&self, value: u64) {
        self.submitted.store(value, Ordering::SeqCst);
    }

    /// Wait for the last submit to finish and reset the fence (and, for a submission it
    /// knows the value of, for the deferred-deletion timeline: see [`Commands::track`]).
    pub fn wait(&self) -> Result<()> {
        // SAFETY: the fence belongs to this device; it was submitted with the buffer.
        unsafe {
            let d = &self.gpu.device;
            d.wait_for_fences(&[self.fence], true, u64::MAX)
                .map_err(EngineError::vk("vkWaitForFences"))?;
            d.reset_fences(&[self.fence])
                .map_err(EngineError::vk("vkResetFences"))?;
        }
        // What was dropped while the submission ran is destroyed now, not at some later
        // submission.
        match self.submitted.swap(0, Ordering::SeqCst) {
            0 => Ok(()),
            value => self.gpu.wait_for_submission(value),
        }
    }

    /// Submit the recorded buffer and wait for it to finish.
    pub fn submit_and_wait(&self) -> Result<()> {
        self.submit()?;
        self.wait()
    }
}

impl Drop for Commands {
    fn drop(&mut self) {
        let (fence, pool) = (self.fence, self.pool);
        let unwaited = self.submitted.load(Ordering::SeqCst) != 0;
        // SAFETY: deferred until the buffer's submission (if any) has finished; a fence
        // submitted and never waited for is waited for first (it has signalled or is about
        // to: its submission is done), so that it is not destroyed while in use; destroying
        // the pool frees its command buffer.
        self.gpu.destroy_later(move |gpu| unsafe {
            if fence != vk::Fence::null() {
                if unwaited {
                    let _ = gpu.device.wait_for_fences(&[fence], true, u64::MAX);
                }
                gpu.device.destroy_fence(fence, None);
            }
            gpu.device.destroy_command_pool(pool, None);
        });
    }
}

/// An image layout transition (synchronization2) of the first mip level and layer.
pub fn image_barrier(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
) {
    let range = super::image::Image::range(aspect);
    image_range_barrier(gpu, cmd, (image, range), src, dst);
}

/// An image layout transition (synchronization2) of the subresources `range` (every level and
/// layer of a texture array, say).
pub fn image_range_barrier(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    (image, range): (vk::Image, vk::ImageSubresourceRange),
    (src_stage, src_access, old): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
    (dst_stage, dst_access, new): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
) {
    let barrier = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .old_layout(old)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .new_layout(new)
        .image(image)
        .subresource_range(range)];
    let dep = vk::DependencyInfo::default().image_memory_barriers(&barrier);
    // SAFETY: `cmd` is recording; the barrier names a live image of this device.
    unsafe { gpu.device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// Make writes by `src_stage` (`src_access`) visible to the host once the submit's fence is
/// waited on.
pub fn host_read_barrier(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    src_stage: vk::PipelineStageFlags2,
    src_access: vk::AccessFlags2,
) {
    let host = (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ);
    memory_barrier(gpu, cmd, (src_stage, src_access), host);
}

/// A global memory barrier: writes by `src` made visible to `dst`, in this command buffer and
/// in every later submission on the queue.
pub fn memory_barrier(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    (src_stage, src_access): (vk::PipelineStageFlags2, vk::AccessFlags2),
    (dst_stage, dst_access): (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let barrier = [vk::MemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)];
    let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
    // SAFETY: `cmd` is recording.
    unsafe { gpu.device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// Copy the whole colour image `image` (mip 0, layer 0, `extent`), in TRANSFER_SRC_OPTIMAL
/// layout, to the start of `buffer`, tightly packed (the caller sized it for the format).
pub fn copy_image_to_buffer(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    buffer: &super::buffer::Buffer,
    extent: vk::Extent2D,
) {
    let region = [vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        },
    }];
    // SAFETY: `cmd` is recording outside rendering; the image is a copy source in
    // TRANSFER_SRC_OPTIMAL layout and the buffer holds the whole image (the caller's).
    unsafe {
        gpu.device.cmd_copy_image_to_buffer(
            cmd,
            image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer.raw,
            &region,
        )
    };
}
