//! The renderer's own render targets: the 1x radiance image that is read back, depth, the
//! large image of SSAA or the multisampled image of MSAA, SSAA's downsample set, TAA's
//! histories, and the readback buffer. Reused while the size, scale and sample count stay.
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::deferred::{shading_set, VisibilitySamples};
use super::ssaa::supersampled;
use super::taa::TaaHistory;
use super::wavefront::{WavefrontBuffers, WavefrontSize};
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
    /// The deferred candidate walk's wavefront buffers (render/wavefront.rs; None: the fused
    /// shading pass, or not deferred).
    pub wavefront: Option<WavefrontSize>,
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

/// What a render path adds to the renderer's targets: the images its draw writes when that is
/// not the output, and the sets of its pass after the draw.
// One per set of targets (a renderer holds one or two): the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub enum PathTargets {
    /// Forward: with MSAA the multisampled image the draw writes (resolved into the output at
    /// the end of rendering); without, the draw writes the output.
    Forward {
        /// MSAA's image.
        multisampled: Option<Image>,
    },
    /// SSAA: the large image the draw writes at s times the size, and the downsample's set
    /// (the large image in, the output written).
    Ssaa {
        /// The draw's image.
        large: Image,
        /// The downsample pass's set.
        downsample: DescriptorSet,
    },
    /// Deferred: the visibility image the draw writes (`VISIBILITY_FORMAT`), the shading
    /// pass's set (the visibility image read, the output written, the visibility samples
    /// read where there are any, the wavefront buffers where the passes are those), the
    /// candidate walk's visibility samples (`--msaa N`) and its wavefront buffers.
    Deferred {
        /// The visibility pass's image.
        visibility: Image,
        /// The shading pass's set.
        shading: DescriptorSet,
        /// The multisampled visibility pass's images.
        samples: Option<VisibilitySamples>,
        /// The wavefront passes' buffers (bound in the shading set).
        wavefront: Option<WavefrontBuffers>,
    },
}

pub struct Targets {
    pub key: TargetKey,
    /// The path's own images and sets.
    pub path: PathTargets,
    pub output: Image,
    pub depth: Image,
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
        // The technique makes the paths exclusive: deferred draws one sample at 1x, SSAA has
        // no MSAA.
        let path = if key.deferred {
            let samples = VisibilitySamples::new(gpu, (w, h), key.visibility_samples)?;
            let mut d = ImageDesc::color_target(w, h, super::technique::VISIBILITY_FORMAT);
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
            let visibility = Image::new(gpu, "visibility", d)?;
            let wavefront = match key.wavefront {
                Some(size) => Some(WavefrontBuffers::new(gpu, (w, h), size)?),
                None => None,
            };
            let images = (&visibility, &output, samples.as_ref());
            let shading = shading_set(gpu, images, wavefront.as_ref())?;
            PathTargets::Deferred {
                visibility,
                shading,
                samples,
                wavefront,
            }
        } else if s > 1 {
            let (large, downsample) = supersampled(gpu, (w, h, s), &output)?;
            PathTargets::Ssaa { large, downsample }
        } else if key.samples != vk::SampleCountFlags::TYPE_1 {
            let mut d = ImageDesc::color_target(w, h, COLOR_FORMAT);
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            d.samples = key.samples;
            let multisampled = Some(Image::new(gpu, "multisampled target", d)?);
            PathTargets::Forward { multisampled }
        } else {
            PathTargets::Forward { multisampled: None }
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
            path,
            output,
            depth,
            taa,
            readback,
        })
    }

    /// The layouts of the sets of the passes after the draw that these targets have.
    pub fn pass_layouts(&self) -> PassLayouts {
        let (downsample, shading) = match &self.path {
            PathTargets::Ssaa { downsample, .. } => (Some(downsample.layout), None),
            PathTargets::Deferred { shading, .. } => (None, Some(shading.layout)),
            PathTargets::Forward { .. } => (None, None),
        };
        PassLayouts {
            downsample,
            shading,
            taa: self.taa.as_ref().map(|x| x.sets[0].layout),
        }
    }

    /// The colour image the draw writes: the visibility image (deferred), SSAA's large image,
    /// MSAA's multisampled one, or the output.
    pub fn draw_image(&self) -> &Image {
        match &self.path {
            PathTargets::Deferred { visibility, .. } => visibility,
            PathTargets::Ssaa { large, .. } => large,
            PathTargets::Forward { multisampled } => multisampled.as_ref().unwrap_or(&self.output),
        }
    }
}
