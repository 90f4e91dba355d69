//! Descriptor sets. A `DescriptorSet` owns its layout, a pool sized for it and the one set;
//! named constructors build the two the renderer binds: the frame set (binding 0 the frame
//! uniform buffer, binding 1 the per-object storage buffer) and the storage-image pair of
//! the SSAA downsample pass, plus the guard probe's storage buffers.
use std::sync::Arc;

use ash::vk;

use super::buffer::Buffer;
use super::device::Gpu;
use crate::error::{EngineError, Result};

pub struct DescriptorSet {
    pub layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    pub set: vk::DescriptorSet,
    gpu: Arc<Gpu>,
}

impl DescriptorSet {
    /// A layout with one descriptor per binding (binding i = `types[i]`), a pool for one set
    /// of it, and the set.
    fn with_bindings(
        gpu: &Arc<Gpu>,
        types: &[vk::DescriptorType],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        Self::with_bindings_from(gpu, 0, types, stages)
    }

    /// As `with_bindings`, numbering the bindings from `first`.
    fn with_bindings_from(
        gpu: &Arc<Gpu>,
        first: u32,
        types: &[vk::DescriptorType],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        let bindings: Vec<_> = types
            .iter()
            .enumerate()
            .map(|(i, &ty)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(first + i as u32)
                    .descriptor_type(ty)
                    .descriptor_count(1)
                    .stage_flags(stages)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create info.
        let layout = unsafe { gpu.device.create_descriptor_set_layout(&info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorSetLayout"))?;
        let mut d = DescriptorSet {
            layout,
            pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
            gpu: gpu.clone(),
        };
        let sizes: Vec<_> = types
            .iter()
            .map(|&ty| vk::DescriptorPoolSize {
                ty,
                descriptor_count: 1,
            })
            .collect();
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid create info.
        d.pool = unsafe { gpu.device.create_descriptor_pool(&pool_info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorPool"))?;
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(d.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for exactly this set.
        d.set = unsafe { gpu.device.allocate_descriptor_sets(&alloc) }
            .map_err(EngineError::vk("vkAllocateDescriptorSets"))?[0];
        Ok(d)
    }

    /// The frame set: binding 0 `frame` (uniform), binding 1 `objects` (storage).
    pub fn frame(gpu: &Arc<Gpu>, frame: &Buffer, objects: &Buffer) -> Result<DescriptorSet> {
        let mut stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        if gpu.features.geometry_shader {
            stages |= vk::ShaderStageFlags::GEOMETRY;
        }
        let d = Self::with_bindings(
            gpu,
            &[
                vk::DescriptorType::UNIFORM_BUFFER,
                vk::DescriptorType::STORAGE_BUFFER,
            ],
            stages,
        )?;
        let infos = [frame, objects].map(|b| {
            [vk::DescriptorBufferInfo {
                buffer: b.raw,
                offset: 0,
                range: vk::WHOLE_SIZE,
            }]
        });
        let types = [
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER,
        ];
        let writes: Vec<_> = infos
            .iter()
            .zip(types)
            .enumerate()
            .map(|(b, (info, ty))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(b as u32)
                    .descriptor_type(ty)
                    .buffer_info(info)
            })
            .collect();
        // SAFETY: the set is not in use; the buffers are live and have the right usage.
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }

    /// Storage buffers for a compute shader at bindings `first`, `first + 1`, ... (the guard
    /// probe's, after the frame set's two bindings that its includes declare).
    pub fn storage_buffers(
        gpu: &Arc<Gpu>,
        first: u32,
        buffers: &[&Buffer],
    ) -> Result<DescriptorSet> {
        let ty = vk::DescriptorType::STORAGE_BUFFER;
        let types = vec![ty; buffers.len()];
        let d = Self::with_bindings_from(gpu, first, &types, vk::ShaderStageFlags::COMPUTE)?;
        let infos: Vec<_> = buffers
            .iter()
            .map(|b| {
                [vk::DescriptorBufferInfo {
                    buffer: b.raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }]
            })
            .collect();
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(first + i as u32)
                    .descriptor_type(ty)
                    .buffer_info(info)
            })
            .collect();
        // SAFETY: the set is not in use; the buffers are live storage buffers.
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }

    /// Two storage images in GENERAL layout: binding 0 read, binding 1 written.
    pub fn storage_image_pair(
        gpu: &Arc<Gpu>,
        read: vk::ImageView,
        write: vk::ImageView,
    ) -> Result<DescriptorSet> {
        let ty = vk::DescriptorType::STORAGE_IMAGE;
        let d = Self::with_bindings(gpu, &[ty, ty], vk::ShaderStageFlags::COMPUTE)?;
        let infos = [read, write].map(|view| {
            [vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: view,
                image_layout: vk::ImageLayout::GENERAL,
            }]
        });
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(b, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(b as u32)
                    .descriptor_type(ty)
                    .image_info(info)
            })
            .collect();
        // SAFETY: the set is unused; the views are live storage-capable image views.
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: no pending command buffer uses the set; destroying the pool frees it.
        unsafe {
            if self.pool != vk::DescriptorPool::null() {
                self.gpu.device.destroy_descriptor_pool(self.pool, None);
            }
            self.gpu
                .device
                .destroy_descriptor_set_layout(self.layout, None);
        }
    }
}
