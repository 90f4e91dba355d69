//! Descriptor set layout, pool and the one set the renderer binds: the frame uniform buffer
//! (binding 0) and the per-object storage buffer (binding 1).
use std::sync::Arc;

use ash::vk;

use super::buffer::Buffer;
use super::device::Gpu;
use crate::error::{EngineError, Result};

pub struct FrameDescriptors {
    pub layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    pub set: vk::DescriptorSet,
    gpu: Arc<Gpu>,
}

impl FrameDescriptors {
    pub fn layout(gpu: &Gpu) -> Result<vk::DescriptorSetLayout> {
        let stages = vk::ShaderStageFlags::VERTEX
            | vk::ShaderStageFlags::GEOMETRY
            | vk::ShaderStageFlags::FRAGMENT;
        let stages = if gpu.features.geometry_shader {
            stages
        } else {
            stages & !vk::ShaderStageFlags::GEOMETRY
        };
        let bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(1)
                .stage_flags(stages),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(stages),
        ];
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create info.
        unsafe { gpu.device.create_descriptor_set_layout(&info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorSetLayout"))
    }

    pub fn new(gpu: &Arc<Gpu>, frame: &Buffer, objects: &Buffer) -> Result<FrameDescriptors> {
        let layout = Self::layout(gpu)?;
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: 1,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 1,
            },
        ];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        let mut d = FrameDescriptors {
            layout,
            pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
            gpu: gpu.clone(),
        };
        // SAFETY: valid create info.
        d.pool = unsafe { gpu.device.create_descriptor_pool(&info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorPool"))?;
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(d.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for exactly this set.
        d.set = unsafe { gpu.device.allocate_descriptor_sets(&alloc) }
            .map_err(EngineError::vk("vkAllocateDescriptorSets"))?[0];
        let frame_info = [vk::DescriptorBufferInfo {
            buffer: frame.raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let object_info = [vk::DescriptorBufferInfo {
            buffer: objects.raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_set(d.set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&frame_info),
            vk::WriteDescriptorSet::default()
                .dst_set(d.set)
                .dst_binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&object_info),
        ];
        // SAFETY: the set is not in use; the buffers are live and have the right usage.
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }
}

impl Drop for FrameDescriptors {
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

/// Two storage images (binding 0 read, binding 1 write) for the downsample compute pass.
pub struct StorageImagePair {
    pub layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    pub set: vk::DescriptorSet,
    gpu: Arc<Gpu>,
}

impl StorageImagePair {
    pub fn new(
        gpu: &Arc<Gpu>,
        read: vk::ImageView,
        write: vk::ImageView,
    ) -> Result<StorageImagePair> {
        let bindings: Vec<_> = (0..2)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create info.
        let layout = unsafe { gpu.device.create_descriptor_set_layout(&info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorSetLayout"))?;
        let mut d = StorageImagePair {
            layout,
            pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
            gpu: gpu.clone(),
        };
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_IMAGE,
            descriptor_count: 2,
        }];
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
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                    .image_info(info)
            })
            .collect();
        // SAFETY: the set is unused; the views are live storage-capable image views.
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(d)
    }
}

impl Drop for StorageImagePair {
    fn drop(&mut self) {
        // SAFETY: no pending command buffer uses the set.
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
