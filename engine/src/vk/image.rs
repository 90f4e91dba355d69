//! Images, their views and memory. Described by plain `ImageDesc` values.
use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// What an image is; doubles as a cache key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Its format.
    pub format: vk::Format,
    /// Its usage.
    pub usage: vk::ImageUsageFlags,
    /// The aspect its view shows.
    pub aspect: vk::ImageAspectFlags,
    /// Samples per pixel.
    pub samples: vk::SampleCountFlags,
}

impl ImageDesc {
    /// A linear-radiance color target that can be copied out.
    pub fn color_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            width,
            height,
            format,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
            samples: vk::SampleCountFlags::TYPE_1,
        }
    }

    /// A single-sampled D32 depth attachment.
    pub fn depth_target(width: u32, height: u32) -> ImageDesc {
        ImageDesc {
            width,
            height,
            format: vk::Format::D32_SFLOAT,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            aspect: vk::ImageAspectFlags::DEPTH,
            samples: vk::SampleCountFlags::TYPE_1,
        }
    }
}

/// A 2D image, its view and its memory, freed on drop (once no submission uses it).
pub struct Image {
    /// The Vulkan handle.
    pub raw: vk::Image,
    /// Its view (the whole image).
    pub view: vk::ImageView,
    /// What it is.
    pub desc: ImageDesc,
    allocation: Option<Allocation>,
    gpu: Arc<Gpu>,
}

impl Image {
    /// An image made as `desc` says; `name` labels it.
    pub fn new(gpu: &Arc<Gpu>, name: &str, desc: ImageDesc) -> Result<Image> {
        Image::with_levels(gpu, name, desc, (1, 1))
    }

    /// An image made as `desc` says with `levels` mip levels and `layers` array layers (a
    /// 2D-array view over all of them where `layers` > 1 or `levels` > 1: a texture array).
    pub fn with_levels(
        gpu: &Arc<Gpu>,
        name: &str,
        desc: ImageDesc,
        (levels, layers): (u32, u32),
    ) -> Result<Image> {
        super::injected_failure(name)?;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: 1,
            })
            .mip_levels(levels)
            .array_layers(layers)
            .samples(desc.samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; sizes were checked against device limits by the caller.
        let raw = unsafe { gpu.device.create_image(&info, None) }
            .map_err(EngineError::vk("vkCreateImage"))?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { gpu.device.get_image_memory_requirements(raw) };
        let allocation = match gpu.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the image is unused and unbound.
                unsafe { gpu.device.destroy_image(raw, None) };
                return Err(EngineError::Allocation {
                    name: name.into(),
                    source,
                });
            }
        };
        // SAFETY: the allocation satisfies the image's requirements and is bound once.
        let bound = unsafe {
            gpu.device
                .bind_image_memory(raw, allocation.memory(), allocation.offset())
        };
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            desc,
            allocation: Some(allocation),
            gpu: gpu.clone(),
        };
        bound.map_err(EngineError::vk("vkBindImageMemory"))?;
        let array = levels > 1 || layers > 1;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(if array {
                vk::ImageViewType::TYPE_2D_ARRAY
            } else {
                vk::ImageViewType::TYPE_2D
            })
            .format(desc.format)
            .subresource_range(vk::ImageSubresourceRange {
                level_count: levels,
                layer_count: layers,
                ..Self::range(desc.aspect)
            });
        // SAFETY: the image is bound to memory and the view matches its format and aspect.
        image.view = unsafe { gpu.device.create_image_view(&view_info, None) }
            .map_err(EngineError::vk("vkCreateImageView"))?;
        gpu.set_name(raw, name);
        gpu.set_name(image.view, &format!("{name} view"));
        Ok(image)
    }

    /// The whole of one mip level and layer of `aspect`.
    pub fn range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: aspect,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        }
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        let (raw, view, allocation) = (self.raw, self.view, self.allocation.take());
        self.gpu.destroy_later(move |gpu| {
            // SAFETY: deferred until no submission that may use the image is pending; view,
            // then image, then memory.
            unsafe {
                if view != vk::ImageView::null() {
                    gpu.device.destroy_image_view(view, None);
                }
                gpu.device.destroy_image(raw, None);
            }
            if let Some(a) = allocation {
                if let Err(e) = gpu.allocator().free(a) {
                    log::warn!("freeing image memory failed: {e}");
                }
            }
        });
    }
}
