//! Samplers: the filtering a texture fetch does.
use std::sync::Arc;

use ash::vk;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// A sampler, destroyed on drop (once no submission that may use it is pending).
pub struct Sampler {
    /// The Vulkan handle.
    pub raw: vk::Sampler,
    gpu: Arc<Gpu>,
}

impl Sampler {
    /// A repeating, trilinear sampler over every mip level, with anisotropic filtering of up
    /// to `max_anisotropy` where that is above 1 (the device must have samplerAnisotropy: the
    /// caller's).
    pub fn repeat_trilinear(gpu: &Arc<Gpu>, name: &str, max_anisotropy: f32) -> Result<Sampler> {
        let repeat = vk::SamplerAddressMode::REPEAT;
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .address_mode_u(repeat)
            .address_mode_v(repeat)
            .address_mode_w(repeat)
            .anisotropy_enable(max_anisotropy > 1.0)
            .max_anisotropy(max_anisotropy.max(1.0))
            .min_lod(0.0)
            .max_lod(vk::LOD_CLAMP_NONE);
        // SAFETY: valid create info; anisotropy only where the device enabled it (the caller).
        let raw = unsafe { gpu.device.create_sampler(&info, None) }
            .map_err(EngineError::vk("vkCreateSampler"))?;
        gpu.set_name(raw, name);
        Ok(Sampler {
            raw,
            gpu: gpu.clone(),
        })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        let raw = self.raw;
        // SAFETY: deferred until no submission that may use the sampler is pending.
        self.gpu
            .destroy_later(move |gpu| unsafe { gpu.device.destroy_sampler(raw, None) });
    }
}
