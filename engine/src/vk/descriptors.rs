//! Descriptor sets. A `DescriptorSet` owns its layout, a pool sized for it and the one set;
//! constructors build sets of buffers (each binding its own descriptor type and range), texel
//! buffers and combined image samplers at given bindings, and a pair of storage images. Which buffers a shader expects is the renderer's business
//! (`render::interface::frame_set`).
use std::sync::Arc;

use ash::vk;

use super::buffer::{Buffer, BufferView};
use super::device::Gpu;
use crate::error::{EngineError, Result};

/// A descriptor set with its own layout and pool, freed on drop.
pub struct DescriptorSet {
    /// Its layout.
    pub layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    /// The set.
    pub set: vk::DescriptorSet,
    gpu: Arc<Gpu>,
}

impl DescriptorSet {
    /// A layout with a descriptor array per binding (binding first + i = `types[i]`: its
    /// type and count), a pool for one set of it, and the set.
    fn with_bindings(
        gpu: &Arc<Gpu>,
        first: u32,
        types: &[(vk::DescriptorType, u32)],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        let numbered: Vec<_> = types
            .iter()
            .enumerate()
            .map(|(i, &(ty, count))| (first + i as u32, ty, count))
            .collect();
        Self::with_numbered_bindings(gpu, &numbered, stages)
    }

    /// A layout of the bindings `types` names (binding, type, count), a pool for one set of
    /// it, and the set.
    fn with_numbered_bindings(
        gpu: &Arc<Gpu>,
        types: &[(u32, vk::DescriptorType, u32)],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        let bindings: Vec<_> = types
            .iter()
            .map(|&(binding, ty, count)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(binding)
                    .descriptor_type(ty)
                    .descriptor_count(count)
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
            .map(|&(_, ty, descriptor_count)| vk::DescriptorPoolSize {
                ty,
                descriptor_count,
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

    /// Buffers at bindings `first`, `first + 1`, ..., each of its descriptor type, seen
    /// through `range` bytes from its start (`vk::WHOLE_SIZE`, or one record of a dynamic
    /// uniform buffer, whose offset is given at bind time).
    pub fn buffers(
        gpu: &Arc<Gpu>,
        first: u32,
        buffers: &[(vk::DescriptorType, &Buffer, vk::DeviceSize)],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        Self::buffers_and_texels(gpu, first, buffers, &[], stages)
    }

    /// Storage-buffer ranges (buffer, offset, bytes) for a compute shader at bindings 0, 1, ...
    /// (offsets aligned to minStorageBufferOffsetAlignment, ranges within
    /// maxStorageBufferRange: the caller's).
    pub fn storage_ranges(
        gpu: &Arc<Gpu>,
        ranges: &[(&Buffer, vk::DeviceSize, vk::DeviceSize)],
    ) -> Result<DescriptorSet> {
        let ty = vk::DescriptorType::STORAGE_BUFFER;
        let typed: Vec<_> = ranges
            .iter()
            .map(|&(b, offset, range)| (ty, b, offset, range))
            .collect();
        Self::buffers_then_texels(gpu, 0, &typed, &[], vk::ShaderStageFlags::COMPUTE)
    }

    /// Buffers at bindings `first`, `first + 1`, ... (as [`DescriptorSet::buffers`]), then
    /// uniform texel buffers at the bindings after them, one per view.
    pub fn buffers_and_texels(
        gpu: &Arc<Gpu>,
        first: u32,
        buffers: &[(vk::DescriptorType, &Buffer, vk::DeviceSize)],
        texels: &[&BufferView],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        let ranges: Vec<_> = buffers
            .iter()
            .map(|&(ty, b, range)| (ty, b, 0, range))
            .collect();
        Self::buffers_then_texels(gpu, first, &ranges, texels, stages)
    }

    /// Buffer ranges at bindings `first`, `first + 1`, ..., then uniform texel buffers.
    fn buffers_then_texels(
        gpu: &Arc<Gpu>,
        first: u32,
        buffers: &[(vk::DescriptorType, &Buffer, vk::DeviceSize, vk::DeviceSize)],
        texels: &[&BufferView],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        let texel = vk::DescriptorType::UNIFORM_TEXEL_BUFFER;
        let counted: Vec<_> = buffers
            .iter()
            .map(|&(ty, ..)| (ty, 1))
            .chain(texels.iter().map(|_| (texel, 1)))
            .collect();
        let d = Self::with_bindings(gpu, first, &counted, stages)?;
        let views: Vec<[vk::BufferView; 1]> = texels.iter().map(|v| [v.raw]).collect();
        let texel_writes: Vec<_> = views
            .iter()
            .enumerate()
            .map(|(i, view)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(first + (buffers.len() + i) as u32)
                    .descriptor_type(texel)
                    .texel_buffer_view(view)
            })
            .collect();
        let infos: Vec<_> = buffers
            .iter()
            .map(|&(_, b, offset, range)| {
                [vk::DescriptorBufferInfo {
                    buffer: b.raw,
                    offset,
                    range,
                }]
            })
            .collect();
        let writes: Vec<_> = infos
            .iter()
            .zip(buffers)
            .enumerate()
            .map(|(i, (info, &(ty, ..)))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(first + i as u32)
                    .descriptor_type(ty)
                    .buffer_info(info)
            })
            .chain(texel_writes)
            .collect();
        // SAFETY: the set is not in use; the buffers and views are live, have the right
        // usage, and the ranges lie within them.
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
        let typed: Vec<_> = buffers
            .iter()
            .map(|b| (vk::DescriptorType::STORAGE_BUFFER, *b, vk::WHOLE_SIZE))
            .collect();
        Self::buffers(gpu, first, &typed, vk::ShaderStageFlags::COMPUTE)
    }

    /// Uniform texel buffers and combined image samplers (in SHADER_READ_ONLY_OPTIMAL) at the
    /// bindings given: the scene set (render::interface::scene_set).
    pub fn texels_and_samplers(
        gpu: &Arc<Gpu>,
        texels: &[(u32, &BufferView)],
        samplers: &[(u32, vk::ImageView, vk::Sampler)],
        stages: vk::ShaderStageFlags,
    ) -> Result<DescriptorSet> {
        let (texel, sampled) = (
            vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        );
        let types: Vec<_> = texels
            .iter()
            .map(|&(b, _)| (b, texel, 1))
            .chain(samplers.iter().map(|&(b, ..)| (b, sampled, 1)))
            .collect();
        let d = Self::with_numbered_bindings(gpu, &types, stages)?;
        let views: Vec<[vk::BufferView; 1]> = texels.iter().map(|(_, v)| [v.raw]).collect();
        let images: Vec<[vk::DescriptorImageInfo; 1]> = samplers
            .iter()
            .map(|&(_, image_view, sampler)| {
                [vk::DescriptorImageInfo {
                    sampler,
                    image_view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }]
            })
            .collect();
        let writes: Vec<_> = views
            .iter()
            .zip(texels)
            .map(|(view, &(b, _))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(b)
                    .descriptor_type(texel)
                    .texel_buffer_view(view)
            })
            .chain(images.iter().zip(samplers).map(|(info, &(b, ..))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(b)
                    .descriptor_type(sampled)
                    .image_info(info)
            }))
            .collect();
        // SAFETY: the set is unused; the views and samplers are live, the images sampled and
        // in SHADER_READ_ONLY_OPTIMAL whenever the set is used (the caller's).
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }

    /// Images for a compute shader at bindings 0, 1, ...: each its descriptor type (storage or
    /// sampled image; a sampled image is read with texelFetch, without a sampler), view and
    /// the layout it is in when the set is used.
    pub fn images(
        gpu: &Arc<Gpu>,
        images: &[(vk::DescriptorType, vk::ImageView, vk::ImageLayout)],
    ) -> Result<DescriptorSet> {
        Self::images_buffers_texels(gpu, images, (0, &[], &[]))
    }

    /// Images for a compute shader at bindings 0, 1, ... (as [`DescriptorSet::images`]), then
    /// whole storage buffers at bindings `first_buffer`, `first_buffer + 1`, ..., then uniform
    /// texel buffers at the bindings after them, one per view.
    pub fn images_buffers_texels(
        gpu: &Arc<Gpu>,
        images: &[(vk::DescriptorType, vk::ImageView, vk::ImageLayout)],
        (first_buffer, buffers, texels): (u32, &[&Buffer], &[&BufferView]),
    ) -> Result<DescriptorSet> {
        let (storage, texel) = (
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        );
        let first_texel = first_buffer + buffers.len() as u32;
        let types: Vec<_> = (images.iter().enumerate())
            .map(|(b, &(ty, ..))| (b as u32, ty, 1))
            .chain((0..buffers.len()).map(|i| (first_buffer + i as u32, storage, 1)))
            .chain((0..texels.len()).map(|i| (first_texel + i as u32, texel, 1)))
            .collect();
        let d = Self::with_numbered_bindings(gpu, &types, vk::ShaderStageFlags::COMPUTE)?;
        let image_infos: Vec<_> = images
            .iter()
            .map(|&(_, image_view, image_layout)| {
                [vk::DescriptorImageInfo {
                    sampler: vk::Sampler::null(),
                    image_view,
                    image_layout,
                }]
            })
            .collect();
        let buffer_infos: Vec<_> = buffers
            .iter()
            .map(|b| [vk::DescriptorBufferInfo::default().buffer(b.raw).range(vk::WHOLE_SIZE)])
            .collect();
        let views: Vec<[vk::BufferView; 1]> = texels.iter().map(|v| [v.raw]).collect();
        let writes: Vec<_> = (image_infos.iter().zip(images).enumerate())
            .map(|(b, (info, &(ty, ..)))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(b as u32)
                    .descriptor_type(ty)
                    .image_info(info)
            })
            .chain(buffer_infos.iter().enumerate().map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(first_buffer + i as u32)
                    .descriptor_type(storage)
                    .buffer_info(info)
            }))
            .chain(views.iter().enumerate().map(|(i, view)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(d.set)
                    .dst_binding(first_texel + i as u32)
                    .descriptor_type(texel)
                    .texel_buffer_view(view)
            }))
            .collect();
        // SAFETY: the set is unused; the views and buffers are live and made with the usage
        // their descriptor types need (the caller's).
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }

    /// Two storage images in GENERAL layout: binding 0 read, binding 1 written.
    pub fn storage_image_pair(
        gpu: &Arc<Gpu>,
        read: vk::ImageView,
        write: vk::ImageView,
    ) -> Result<DescriptorSet> {
        let (ty, general) = (vk::DescriptorType::STORAGE_IMAGE, vk::ImageLayout::GENERAL);
        Self::images(gpu, &[(ty, read, general), (ty, write, general)])
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        let (pool, layout) = (self.pool, self.layout);
        // SAFETY: deferred until no submission that may use the set is pending; destroying
        // the pool frees the set.
        self.gpu.destroy_later(move |gpu| unsafe {
            if pool != vk::DescriptorPool::null() {
                gpu.device.destroy_descriptor_pool(pool, None);
            }
            gpu.device.destroy_descriptor_set_layout(layout, None);
        });
    }
}
