//! The renderer's own render targets: the 1x radiance image that is read back, depth, the
//! large image of SSAA or the multisampled image of MSAA, SSAA's downsample set, TAA's
//! histories, and the readback buffer. Reused while the size, scale and sample count stay.
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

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

/// SSAA's large colour image at s times `w` x `h`, and the downsample's set reading it and
/// writing `output` (made with STORAGE usage).
fn supersampled(
    gpu: &Arc<Gpu>,
    (w, h, s): (u32, u32, u32),
    output: &Image,
) -> Result<(Image, DescriptorSet)> {
    let mut d = ImageDesc::color_target(w * s, h * s, COLOR_FORMAT);
    d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
    let large = Image::new(gpu, "supersampled target", d)?;
    let set = DescriptorSet::storage_image_pair(gpu, large.view, output.view)?;
    Ok((large, set))
}

/// SSAA's own images for a frame that [`Renderer::record`](super::Renderer::record) draws
/// into a caller's target: the large image and its depth at s times the size, the 1x average
/// the downsample writes (then blitted into the caller's image), and the downsample's set.
/// Kept in the frame's [`FrameData`](super::FrameData), so they are used by one frame at a time.
pub struct SsaaTargets {
    /// (width, height, s) of the caller's target and the factor.
    pub key: (u32, u32, u32),
    pub large: Image,
    pub depth: Image,
    pub output: Image,
    pub set: DescriptorSet,
}

impl SsaaTargets {
    pub fn new(gpu: &Arc<Gpu>, (w, h, s): (u32, u32, u32)) -> Result<SsaaTargets> {
        let mut out_desc = ImageDesc::color_target(w, h, COLOR_FORMAT);
        out_desc.usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let output = Image::new(gpu, "ssaa average", out_desc)?;
        let depth = Image::new(gpu, "ssaa depth", ImageDesc::depth_target(w * s, h * s))?;
        let (large, set) = supersampled(gpu, (w, h, s), &output)?;
        Ok(SsaaTargets {
            key: (w, h, s),
            large,
            depth,
            output,
            set,
        })
    }
}

/// The deferred candidate walk's multisampled visibility pass (`--msaa N`): its ids at N
/// samples per pixel (`VISIBILITY_FORMAT`, read by the shading pass with texelFetch) and its
/// own depth at N samples (the centres' pass keeps the single-sampled depth).
pub struct VisibilitySamples {
    pub samples: vk::SampleCountFlags,
    pub ids: Image,
    pub depth: Image,
}

impl VisibilitySamples {
    /// The images for `w` x `h` at `samples` (None for one sample: no such pass).
    pub fn new(
        gpu: &Arc<Gpu>,
        (w, h): (u32, u32),
        samples: vk::SampleCountFlags,
    ) -> Result<Option<VisibilitySamples>> {
        if samples == vk::SampleCountFlags::TYPE_1 {
            return Ok(None);
        }
        let mut d = ImageDesc::color_target(w, h, super::technique::VISIBILITY_FORMAT);
        d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED;
        d.samples = samples;
        let ids = Image::new(gpu, "visibility samples", d)?;
        let mut dd = ImageDesc::depth_target(w, h);
        dd.samples = samples;
        let depth = Image::new(gpu, "visibility samples depth", dd)?;
        Ok(Some(VisibilitySamples {
            samples,
            ids,
            depth,
        }))
    }
}

/// The deferred shading pass's set: the visibility image read (binding 0), the radiance
/// written (1), both storage images in GENERAL, and the visibility samples read with
/// texelFetch (2, a sampled image in GENERAL) where there are any.
fn shading_set(
    gpu: &Arc<Gpu>,
    ids: &Image,
    output: &Image,
    samples: Option<&VisibilitySamples>,
) -> Result<DescriptorSet> {
    let (storage, general) = (vk::DescriptorType::STORAGE_IMAGE, vk::ImageLayout::GENERAL);
    let mut images = vec![
        (storage, ids.view, general),
        (storage, output.view, general),
    ];
    if let Some(x) = samples {
        images.push((vk::DescriptorType::SAMPLED_IMAGE, x.ids.view, general));
    }
    DescriptorSet::images(gpu, &images)
}

/// The deferred pipeline's own images for a frame that [`Renderer::record`](super::Renderer::record)
/// draws into a caller's target: the visibility image, the radiance the shading pass writes
/// (then blitted into the caller's image), and the shading pass's set. Kept in the frame's
/// [`FrameData`](super::FrameData).
pub struct DeferredTargets {
    /// (width, height) of the caller's target.
    pub key: (u32, u32),
    pub visibility: Image,
    pub output: Image,
    pub set: DescriptorSet,
    /// The visibility samples' images (`--msaa N`), and their count (the key's part).
    pub samples: Option<VisibilitySamples>,
}

impl DeferredTargets {
    pub fn new(
        gpu: &Arc<Gpu>,
        (w, h): (u32, u32),
        samples: vk::SampleCountFlags,
    ) -> Result<DeferredTargets> {
        let mut d = ImageDesc::color_target(w, h, super::technique::VISIBILITY_FORMAT);
        d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
        let visibility = Image::new(gpu, "deferred visibility", d)?;
        let mut out_desc = ImageDesc::color_target(w, h, COLOR_FORMAT);
        out_desc.usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let output = Image::new(gpu, "deferred radiance", out_desc)?;
        let samples = VisibilitySamples::new(gpu, (w, h), samples)?;
        let set = shading_set(gpu, &visibility, &output, samples.as_ref())?;
        Ok(DeferredTargets {
            key: (w, h),
            visibility,
            output,
            set,
            samples,
        })
    }

    /// Its visibility samples per pixel (1: none).
    pub fn sample_count(&self) -> vk::SampleCountFlags {
        self.samples
            .as_ref()
            .map_or(vk::SampleCountFlags::TYPE_1, |x| x.samples)
    }
}
