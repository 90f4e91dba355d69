//! The renderer's own render targets: the 1x radiance image that is read back, depth, the
//! large image of SSAA or the multisampled image of MSAA, SSAA's downsample set, TAA's
//! histories, and the readback buffer. Reused while the size, scale and sample count stay.
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::deferred::{shading_set, VisibilitySamples};
use super::ssaa::supersampled;
use super::taa::TaaHistory;
use crate::error::Result;
use crate::vk::buffer::Buffer;
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};

/// The format of the renderer's colour targets: linear f32 radiance.
pub const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// The format of its depth targets.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// What a set of targets is made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetKey {
    pub width: u32,
    pub height: u32,
    /// SSAA's factor per axis (1 otherwise).
    pub scale: u32,
    pub samples: vk::SampleCountFlags,
    /// The deferred pipeline's visibility image and shading set are wanted.
    pub deferred: bool,
    /// The deferred candidate walk's multisampled visibility pass (1: none).
    pub visibility_samples: vk::SampleCountFlags,
    /// TAA's histories are wanted (the output read as a storage image, the depth sampled).
    pub taa: bool,
}

/// The set layouts of the passes after the draw (None: the targets have no such pass).
#[derive(Clone, Copy, Debug, Default)]
pub struct PassLayouts {
    /// SSAA's downsample.
    pub downsample: Option<vk::DescriptorSetLayout>,
    /// The deferred shading pass's visibility set.
    pub shading: Option<vk::DescriptorSetLayout>,
    /// TAA's resolve (each parity's set has this layout).
    pub taa: Option<vk::DescriptorSetLayout>,
}

pub struct Targets {
    pub key: TargetKey,
    /// What the draw writes when it is not `output`: the large image of SSAA, or the
    /// multisampled image of MSAA (resolved into `output` at the end of rendering).
    pub draw: Option<Image>,
    pub output: Image,
    pub depth: Image,
    /// SSAA's downsample pass: large image in, output written.
    pub downsample: Option<DescriptorSet>,
    /// The deferred pipeline's visibility image (`VISIBILITY_FORMAT`) and the shading
    /// pass's set (the visibility image read, `output` written, and the visibility samples
    /// read where there are any).
    pub visibility: Option<(Image, DescriptorSet)>,
    /// The deferred candidate walk's visibility samples (`--msaa N`).
    pub visibility_samples: Option<VisibilitySamples>,
    /// TAA's histories and the resolve's sets (reading `output` and `depth`).
    pub taa: Option<TaaHistory>,
    pub readback: Buffer,
}

impl Targets {
    pub fn new(gpu: &Arc<Gpu>, key: TargetKey) -> Result<Targets> {
        let (w, h, s) = (key.width, key.height, key.scale);
        let mut out_desc = ImageDesc::color_target(w, h, COLOR_FORMAT);
        if s > 1 || key.deferred || key.taa {
            out_desc.usage |= vk::ImageUsageFlags::STORAGE;
        }
        let output = Image::new(gpu, "radiance output", out_desc)?;
        let visibility_samples = match key.deferred {
            true => VisibilitySamples::new(gpu, (w, h), key.visibility_samples)?,
            false => None,
        };
        let visibility = match key.deferred {
            true => {
                let mut d = ImageDesc::color_target(w, h, super::technique::VISIBILITY_FORMAT);
                d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
                let ids = Image::new(gpu, "visibility", d)?;
                let set = shading_set(gpu, &ids, &output, visibility_samples.as_ref())?;
                Some((ids, set))
            }
            false => None,
        };
        let mut depth_desc = ImageDesc::depth_target(w * s, h * s);
        depth_desc.samples = key.samples;
        if key.taa {
            depth_desc.usage |= vk::ImageUsageFlags::SAMPLED;
        }
        let depth = Image::new(gpu, "depth target", depth_desc)?;
        let taa = match key.taa {
            true => Some(TaaHistory::new(gpu, (w, h), output.view, depth.view)?),
            false => None,
        };
        let (draw, downsample) = if s > 1 {
            let (large, set) = supersampled(gpu, (w, h, s), &output)?;
            (Some(large), Some(set))
        } else if key.samples != vk::SampleCountFlags::TYPE_1 {
            let mut d = ImageDesc::color_target(w, h, COLOR_FORMAT);
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            d.samples = key.samples;
            (Some(Image::new(gpu, "multisampled target", d)?), None)
        } else {
            (None, None)
        };
        let readback = Buffer::new(
            gpu,
            "readback",
            w as u64 * h as u64 * 16,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(Targets {
            key,
            draw,
            output,
            depth,
            downsample,
            visibility,
            visibility_samples,
            taa,
            readback,
        })
    }

    /// The layouts of the sets of the passes after the draw that these targets have.
    pub fn pass_layouts(&self) -> PassLayouts {
        PassLayouts {
            downsample: self.downsample.as_ref().map(|d| d.layout),
            shading: self.visibility.as_ref().map(|(_, set)| set.layout),
            taa: self.taa.as_ref().map(|x| x.sets[0].layout),
        }
    }

    /// The colour image the draw writes: the visibility image (deferred), SSAA's large image,
    /// MSAA's multisampled one, or the output.
    pub fn draw_image(&self) -> &Image {
        match &self.visibility {
            Some((ids, _)) => ids,
            None => self.draw.as_ref().unwrap_or(&self.output),
        }
    }
}
