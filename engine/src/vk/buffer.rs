//! Buffers and their memory (gpu-allocator). A `Buffer` destroys its handle, then frees its
//! allocation, when dropped. A `BufferView` (a typed view for texel-buffer descriptors) is
//! dropped before the buffer it views.
use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// A buffer and its memory, freed on drop (once no submission uses it).
pub struct Buffer {
    /// The Vulkan handle.
    pub raw: vk::Buffer,
    /// Its size in bytes.
    pub size: u64,
    allocation: Option<Allocation>,
    gpu: Arc<Gpu>,
}

impl Buffer {
    /// A buffer of `size` bytes in `location`; CPU-visible locations come mapped.
    pub fn new(
        gpu: &Arc<Gpu>,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Buffer> {
        super::injected_failure(name)?;
        let size = size.max(4);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { gpu.device.create_buffer(&info, None) }
            .map_err(EngineError::vk("vkCreateBuffer"))?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { gpu.device.get_buffer_memory_requirements(raw) };
        let allocation = gpu.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the buffer is unused and unbound.
                unsafe { gpu.device.destroy_buffer(raw, None) };
                return Err(EngineError::Allocation {
                    name: name.into(),
                    source,
                });
            }
        };
        // SAFETY: the allocation satisfies `requirements` and is bound once.
        let bound = unsafe {
            gpu.device
                .bind_buffer_memory(raw, allocation.memory(), allocation.offset())
        };
        let buffer = Buffer {
            raw,
            size,
            allocation: Some(allocation),
            gpu: gpu.clone(),
        };
        bound.map_err(EngineError::vk("vkBindBufferMemory"))?;
        gpu.set_name(raw, name);
        Ok(buffer)
    }

    /// A CPU-to-GPU buffer filled with `data`.
    pub fn with_data<T: Copy>(
        gpu: &Arc<Gpu>,
        name: &str,
        data: &[T],
        usage: vk::BufferUsageFlags,
    ) -> Result<Buffer> {
        let bytes = std::mem::size_of_val(data);
        let mut buffer = Buffer::new(gpu, name, bytes as u64, usage, MemoryLocation::CpuToGpu)?;
        buffer.write(data)?;
        Ok(buffer)
    }

    /// Copy `data` into a mapped buffer at `stride` bytes per element (at least the element's
    /// size; the gaps are left as they are): an array of dynamic uniform-buffer records, each
    /// at an offset the device's alignment allows.
    pub fn write_strided<T: Copy>(&mut self, data: &[T], stride: usize) -> Result<()> {
        let size = std::mem::size_of::<T>();
        let bytes = (data.len().max(1) - 1) * stride + size;
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .filter(|s| stride >= size && (data.is_empty() || s.len() >= bytes))
            .ok_or_else(|| EngineError::options("buffer is not mapped or too small"))?;
        for (i, d) in data.iter().enumerate() {
            // SAFETY: `T: Copy` is plain data; element i's `size` bytes at i * stride lie within
            // the slice (checked above) and do not overlap `data`.
            unsafe {
                std::ptr::copy_nonoverlapping(
                    d as *const T as *const u8,
                    slice.as_mut_ptr().add(i * stride),
                    size,
                )
            };
        }
        Ok(())
    }

    /// Copy `data` into a mapped buffer at byte `offset`.
    pub fn write_at<T: Copy>(&mut self, offset: usize, data: &[T]) -> Result<()> {
        let bytes = std::mem::size_of_val(data);
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .filter(|s| offset.checked_add(bytes).is_some_and(|end| s.len() >= end))
            .ok_or_else(|| EngineError::options("buffer is not mapped or too small"))?;
        // SAFETY: `T: Copy` is plain data; the destination holds `bytes` bytes from `offset`
        // (checked above) and does not overlap `data`.
        unsafe {
            std::ptr::copy_nonoverlapping(
                data.as_ptr() as *const u8,
                slice.as_mut_ptr().add(offset),
                bytes,
            )
        };
        Ok(())
    }

    /// Copy `data` into the start of a mapped buffer.
    pub fn write<T: Copy>(&mut self, data: &[T]) -> Result<()> {
        let bytes = std::mem::size_of_val(data);
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .filter(|s| s.len() >= bytes)
            .ok_or_else(|| EngineError::options("buffer is not mapped or too small"))?;
        // SAFETY: `T: Copy` is plain data; the destination holds at least `bytes` bytes and
        // does not overlap `data`.
        unsafe {
            std::ptr::copy_nonoverlapping(data.as_ptr() as *const u8, slice.as_mut_ptr(), bytes)
        };
        Ok(())
    }

    /// The mapped contents of a CPU-visible buffer.
    pub fn mapped(&self) -> Option<&[u8]> {
        self.allocation.as_ref().and_then(|a| a.mapped_slice())
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        let (raw, allocation) = (self.raw, self.allocation.take());
        self.gpu.destroy_later(move |gpu| {
            // SAFETY: deferred until no submission that may use the buffer is pending; the
            // handle is destroyed before its memory is freed.
            unsafe { gpu.device.destroy_buffer(raw, None) };
            if let Some(a) = allocation {
                if let Err(e) = gpu.allocator().free(a) {
                    log::warn!("freeing buffer memory failed: {e}");
                }
            }
        });
    }
}

/// A typed view of a whole buffer, for a texel-buffer descriptor.
pub struct BufferView {
    /// The Vulkan handle.
    pub raw: vk::BufferView,
    gpu: Arc<Gpu>,
}

impl BufferView {
    /// A view of all of `buffer` as texels of `format` (the buffer was created with a
    /// texel-buffer usage).
    pub fn new(gpu: &Arc<Gpu>, buffer: &Buffer, format: vk::Format) -> Result<BufferView> {
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.raw)
            .format(format)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        // SAFETY: valid create info for a live buffer.
        let raw = unsafe { gpu.device.create_buffer_view(&info, None) }
            .map_err(EngineError::vk("vkCreateBufferView"))?;
        Ok(BufferView {
            raw,
            gpu: gpu.clone(),
        })
    }
}

impl Drop for BufferView {
    fn drop(&mut self) {
        let raw = self.raw;
        // SAFETY: deferred until no submission that may use the view is pending.
        self.gpu
            .destroy_later(move |gpu| unsafe { gpu.device.destroy_buffer_view(raw, None) });
    }
}
