//! Presentation: a window's surface (VK_KHR_surface and the platform's extension, through
//! ash-window) and its swapchain (VK_KHR_swapchain). The window itself belongs to the caller
//! (winit in the viewer); the engine only sees its raw handles.
use std::sync::Arc;

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// A window's Vulkan surface. Destroyed before the instance (it holds the `Gpu`).
pub struct Surface {
    /// The Vulkan handle.
    pub raw: vk::SurfaceKHR,
    loader: ash::khr::surface::Instance,
    gpu: Arc<Gpu>,
}

impl Surface {
    /// The surface of a window, checked for presentation from the device's queue.
    ///
    /// # Safety
    /// `display` and `window` must be the handles of a live window that outlives the surface.
    pub unsafe fn new(
        gpu: &Arc<Gpu>,
        display: RawDisplayHandle,
        window: RawWindowHandle,
    ) -> Result<Surface> {
        if !gpu.presentation {
            return Err(EngineError::MissingFeature {
                device: gpu.name.clone(),
                feature: "presentation (VK_KHR_swapchain, or the window system's surface \
                          extension)",
                needed_by: "a window".into(),
            });
        }
        let instance = &gpu.instance;
        // SAFETY: the caller guarantees live handles; the instance was created with the
        // extensions ash-window names for this display (GpuDesc::display).
        let raw = unsafe {
            ash_window::create_surface(&instance.entry, &instance.raw, display, window, None)
        }
        .map_err(EngineError::vk("vkCreate*SurfaceKHR"))?;
        let loader = ash::khr::surface::Instance::new(&instance.entry, &instance.raw);
        let surface = Surface {
            raw,
            loader,
            gpu: gpu.clone(),
        };
        // SAFETY: plain query on a live surface and the device's own queue family.
        let supported = unsafe {
            surface.loader.get_physical_device_surface_support(
                gpu.physical,
                gpu.queue_family,
                surface.raw,
            )
        }
        .map_err(EngineError::vk("vkGetPhysicalDeviceSurfaceSupportKHR"))?;
        if !supported {
            return Err(EngineError::MissingFeature {
                device: gpu.name.clone(),
                feature: "presentation to this window from its graphics queue",
                needed_by: "the viewer".into(),
            });
        }
        Ok(surface)
    }

    /// The present modes the surface offers.
    pub fn present_modes(&self) -> Result<Vec<vk::PresentModeKHR>> {
        // SAFETY: plain query on a live surface.
        unsafe {
            self.loader
                .get_physical_device_surface_present_modes(self.gpu.physical, self.raw)
        }
        .map_err(EngineError::vk("vkGetPhysicalDeviceSurfacePresentModesKHR"))
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: every swapchain of this surface was destroyed first (they borrow it).
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}

/// A swapchain and the views of its images.
pub struct Swapchain {
    loader: ash::khr::swapchain::Device,
    /// The Vulkan handle.
    pub raw: vk::SwapchainKHR,
    /// Its images.
    pub images: Vec<vk::Image>,
    /// A view of each.
    pub views: Vec<vk::ImageView>,
    /// Their format.
    pub format: vk::Format,
    /// Their size.
    pub extent: vk::Extent2D,
    /// How it presents.
    pub present_mode: vk::PresentModeKHR,
    gpu: Arc<Gpu>,
}

/// Whether a swapchain call says the swapchain must be made again.
fn out_of_date(r: vk::Result) -> bool {
    r == vk::Result::ERROR_OUT_OF_DATE_KHR || r == vk::Result::SUBOPTIMAL_KHR
}

impl Swapchain {
    /// A swapchain for `surface` of about `size` pixels (the surface's own extent where it
    /// has one), sRGB colour where offered, images usable as colour attachments and as copy
    /// sources (screenshots) and destinations. `old` is retired by the new one; the caller
    /// waits until the device no longer uses it. `None` while the surface has no area (a
    /// minimised window).
    pub fn new(
        gpu: &Arc<Gpu>,
        surface: &Surface,
        size: (u32, u32),
        present_mode: vk::PresentModeKHR,
        old: Option<&Swapchain>,
    ) -> Result<Option<Swapchain>> {
        // SAFETY: plain queries on a live surface.
        let caps = unsafe {
            surface
                .loader
                .get_physical_device_surface_capabilities(gpu.physical, surface.raw)
        }
        .map_err(EngineError::vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))?;
        let formats = unsafe {
            surface
                .loader
                .get_physical_device_surface_formats(gpu.physical, surface.raw)
        }
        .map_err(EngineError::vk("vkGetPhysicalDeviceSurfaceFormatsKHR"))?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: size
                    .0
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: size
                    .1
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        let chosen = formats
            .iter()
            .find(|f| {
                matches!(
                    f.format,
                    vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB
                ) && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
            })
            .or(formats.first())
            .copied()
            .ok_or_else(|| EngineError::NoDevice("the window's surface offers no format".into()))?;
        let wanted = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::TRANSFER_DST;
        if !caps.supported_usage_flags.contains(wanted) {
            return Err(EngineError::MissingFeature {
                device: gpu.name.clone(),
                feature: "swapchain images usable as colour attachments and copy sources",
                needed_by: "the viewer (drawing and screenshots)".into(),
            });
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let loader = ash::khr::swapchain::Device::new(&gpu.instance.raw, &gpu.device);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(count)
            .image_format(chosen.format)
            .image_color_space(chosen.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(wanted)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.raw));
        // SAFETY: the surface is live; `old`, if any, is not in use by pending presents that
        // the caller has not waited for.
        let raw = unsafe { loader.create_swapchain(&info, None) }
            .map_err(EngineError::vk("vkCreateSwapchainKHR"))?;
        let mut swapchain = Swapchain {
            loader,
            raw,
            images: Vec::new(),
            views: Vec::new(),
            format: chosen.format,
            extent,
            present_mode,
            gpu: gpu.clone(),
        };
        // SAFETY: `raw` was just created.
        swapchain.images = unsafe { swapchain.loader.get_swapchain_images(raw) }
            .map_err(EngineError::vk("vkGetSwapchainImagesKHR"))?;
        for (i, &image) in swapchain.images.clone().iter().enumerate() {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(chosen.format)
                .subresource_range(color_range());
            // SAFETY: `image` belongs to the live swapchain; the view is destroyed before it.
            let view = unsafe { gpu.device.create_image_view(&view_info, None) }
                .map_err(EngineError::vk("vkCreateImageView"))?;
            gpu.set_name(view, &format!("swapchain image {i}"));
            swapchain.views.push(view);
        }
        Ok(Some(swapchain))
    }

    /// Acquire the next image, signalling `ready` when it may be drawn. `None`: the
    /// swapchain no longer matches its surface and must be made again.
    pub fn acquire(&self, ready: vk::Semaphore) -> Result<Option<u32>> {
        // SAFETY: `ready` is unsignalled with no pending wait (the caller's frame protocol).
        match unsafe {
            self.loader
                .acquire_next_image(self.raw, u64::MAX, ready, vk::Fence::null())
        } {
            Ok((index, _suboptimal)) => Ok(Some(index)),
            Err(r) if out_of_date(r) => Ok(None),
            Err(r) => Err(EngineError::vk("vkAcquireNextImageKHR")(r)),
        }
    }

    /// Present image `index` once `done` is signalled; true where the swapchain should be
    /// made again (out of date, or suboptimal for its surface).
    pub fn present(&self, index: u32, done: vk::Semaphore) -> Result<bool> {
        let swapchains = [self.raw];
        let indices = [index];
        let waits = [done];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the queue lock is held for the call; the image was acquired and its
        // drawing submitted with `done` to signal.
        let r = self
            .gpu
            .with_queue(|queue| unsafe { self.loader.queue_present(queue, &info) });
        match r {
            Ok(suboptimal) => Ok(suboptimal),
            Err(r) if out_of_date(r) => Ok(true),
            Err(r) => Err(EngineError::vk("vkQueuePresentKHR")(r)),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // SAFETY: the owner waited for the device to finish with the images (the viewer waits
        // for the queue before making a swapchain again and before quitting).
        unsafe {
            for &v in &self.views {
                self.gpu.device.destroy_image_view(v, None);
            }
            self.loader.destroy_swapchain(self.raw, None);
        }
    }
}

/// The colour aspect of a single-level, single-layer image.
pub fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}
