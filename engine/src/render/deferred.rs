//! The deferred path (`--pipeline deferred`): its own images for a frame recorded into a
//! caller's target ([`DeferredTargets`]), the multisampled visibility pass of the candidate
//! walk (`--msaa N`: [`VisibilitySamples`]), the shading pass over the screen
//! (shaders/deferred_shading.comp) and what it reads and writes, and `Renderer::record`'s
//! deferred frame. The visibility pass itself is the draw pass (draw.rs) with the
//! visibility pipeline; the renderer's own frames keep their images in `Targets`.
use std::sync::Arc;

use ash::vk;

use super::draw::{record_draw, DrawPipelines, DrawTarget, ObjectDraw};
use super::frames::FrameData;
use super::graph::FrameImages;
use super::passes::blit_into_target;
use super::pipelines::PostPass;
use super::targets::{COLOR_FORMAT, DEPTH_FORMAT};
use super::wavefront::{record_wavefront, WavefrontBuffers, WavefrontSize, FIRST_BINDING};
use super::{GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::vk::access::{
    COLOR_WRITE, COMPUTE_READ, COMPUTE_SAMPLED, COMPUTE_WRITE, DEPTH_WRITE, EARLIER_FRAME,
};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};
use crate::vk::pipeline::Pipeline;
use crate::vk::query::Queries;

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
/// written (1), both storage images in GENERAL, the visibility samples read with texelFetch
/// (2, a sampled image in GENERAL) where there are any, and the wavefront passes' buffers
/// (from binding 3, render/wavefront.rs) where the pass is those.
pub(super) fn shading_set(
    gpu: &Arc<Gpu>,
    (ids, output, samples): (&Image, &Image, Option<&VisibilitySamples>),
    wavefront: Option<&WavefrontBuffers>,
) -> Result<DescriptorSet> {
    let (storage, general) = (vk::DescriptorType::STORAGE_IMAGE, vk::ImageLayout::GENERAL);
    let mut images = vec![
        (storage, ids.view, general),
        (storage, output.view, general),
    ];
    if let Some(x) = samples {
        images.push((vk::DescriptorType::SAMPLED_IMAGE, x.ids.view, general));
    }
    match wavefront {
        Some(b) => {
            let (buffers, texels) = b.bindings();
            let bindings = (FIRST_BINDING, &buffers[..], &texels[..]);
            DescriptorSet::images_buffers_texels(gpu, &images, bindings)
        }
        None => DescriptorSet::images(gpu, &images),
    }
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
    /// The wavefront passes' buffers, and their sizes (the key's part).
    pub wavefront: Option<WavefrontBuffers>,
}

impl DeferredTargets {
    pub fn new(
        gpu: &Arc<Gpu>,
        (w, h): (u32, u32),
        samples: vk::SampleCountFlags,
        wavefront: Option<WavefrontSize>,
    ) -> Result<DeferredTargets> {
        let mut d = ImageDesc::color_target(w, h, super::technique::VISIBILITY_FORMAT);
        d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
        let visibility = Image::new(gpu, "deferred visibility", d)?;
        let mut out_desc = ImageDesc::color_target(w, h, COLOR_FORMAT);
        out_desc.usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let output = Image::new(gpu, "deferred radiance", out_desc)?;
        let samples = VisibilitySamples::new(gpu, (w, h), samples)?;
        let wavefront = match wavefront {
            Some(size) => Some(WavefrontBuffers::new(gpu, (w, h), size)?),
            None => None,
        };
        let set = shading_set(
            gpu,
            (&visibility, &output, samples.as_ref()),
            wavefront.as_ref(),
        )?;
        Ok(DeferredTargets {
            key: (w, h),
            visibility,
            output,
            set,
            samples,
            wavefront,
        })
    }

    /// Its visibility samples per pixel (1: none).
    pub fn sample_count(&self) -> vk::SampleCountFlags {
        self.samples
            .as_ref()
            .map_or(vk::SampleCountFlags::TYPE_1, |x| x.samples)
    }

    /// The sizes of its wavefront buffers (None: none).
    pub fn wavefront_size(&self) -> Option<WavefrontSize> {
        self.wavefront.as_ref().map(|b| b.size)
    }
}

/// The deferred candidate walk's multisampled visibility pass (`--msaa N`): every run drawn
/// again with `pipeline` into `x`'s images at N samples (cleared: ids 0, depth 1), which the
/// shading pass then reads (texelFetch: [`shading_uses`]). Returns the draw calls recorded.
pub(super) fn record_visibility_samples(
    (gpu, cmd, images): (&Gpu, vk::CommandBuffer, &mut FrameImages),
    (scene, objects): (&GpuScene, &[ObjectDraw]),
    t: &Technique,
    pipeline: &Pipeline,
    data: &FrameData,
    (x, extent): (&VisibilitySamples, vk::Extent2D),
) -> Result<usize> {
    let (color, depth) = (vk::ImageAspectFlags::COLOR, vk::ImageAspectFlags::DEPTH);
    // This frame's previous use of them has finished (the frame data's contract, or the
    // renderer's own slot): their contents are discarded.
    images.enter(x.ids.raw, color, EARLIER_FRAME);
    images.enter(x.depth.raw, depth, EARLIER_FRAME);
    images.pass(&[(x.ids.raw, COLOR_WRITE), (x.depth.raw, DEPTH_WRITE)])?;
    gpu.begin_label(cmd, "visibility samples");
    let target = DrawTarget {
        color: x.ids.view,
        color_image: x.ids.raw,
        color_format: super::technique::VISIBILITY_FORMAT,
        depth: x.depth.view,
        depth_format: DEPTH_FORMAT,
        extent,
        samples: x.samples,
        resolve: None,
        clear_color: true,
        clear_depth: true,
    };
    let pipelines = DrawPipelines {
        single: pipeline,
        instanced: Some(pipeline),
        every_run: true,
        samples: None,
    };
    let n = record_draw(gpu, cmd, (scene, objects), t, pipelines, data, &target);
    gpu.end_label(cmd);
    Ok(n)
}

/// The deferred shading pass's uses, stated to `images`: the visibility image `ids` read, the
/// radiance `out` written, and the multisampled visibility ids `samples` (`--msaa N`) sampled.
pub(super) fn shading_uses(
    images: &mut FrameImages,
    (ids, out): (vk::Image, vk::Image),
    samples: Option<vk::Image>,
) -> Result<()> {
    images.pass(&[(ids, COMPUTE_READ), (out, COMPUTE_WRITE)])?;
    match samples {
        Some(s) => images.pass(&[(s, COMPUTE_SAMPLED)]),
        None => Ok(()),
    }
}

/// The deferred shading pass over `w` x `h` pixels: the fused pass
/// (shaders/deferred_shading.comp) in 8 x 8 tiles, or the wavefront passes
/// (render/wavefront.rs) with `wavefront`'s buffers; with the frame set (its object record
/// offset 0: the passes read the records by index), the scene's records, and the shading set
/// (the visibility image read and the output written, in GENERAL). The wavefront passes are
/// timed where `queries` are given: returns the timestamps they wrote
/// (render/wavefront.rs, `record_wavefront`).
pub(super) fn shading_pass(
    (gpu, cmd, queries): (&Gpu, vk::CommandBuffer, Option<&Queries>),
    pass: &PostPass,
    sets: [&DescriptorSet; 3],
    t: &Technique,
    ((w, h), wavefront): ((u32, u32), Option<&WavefrontBuffers>),
) -> Result<u32> {
    match (pass, wavefront) {
        (PostPass::Shading(fused), None) => {
            let [frame, scene, images] = sets;
            let sets = [frame.set, scene.set, images.set];
            let groups = [w.div_ceil(8), h.div_ceil(8), 1];
            fused.dispatch(cmd, (&sets, &[0]), t.push.bytes(), groups);
            Ok(0)
        }
        (PostPass::Wavefront(passes), Some(buffers)) => {
            let frame = (gpu, cmd, queries);
            Ok(record_wavefront(frame, passes, sets, t, ((w, h), buffers)))
        }
        _ => Err(EngineError::Internal(
            "the deferred shading pass and its targets disagree on the wavefront passes".into(),
        )),
    }
}

impl Renderer {
    /// The sizes of `t`'s wavefront buffers with this renderer's band limit (None: `t` has
    /// no wavefront passes).
    pub(super) fn wavefront_size(&self, t: &Technique) -> Option<WavefrontSize> {
        t.wavefront().map(|size| WavefrontSize {
            max_rows: self.desc.max_wavefront_rows,
            max_samples: self.desc.max_wavefront_samples,
            ..size
        })
    }

    /// `record`'s deferred frame: the visibility pass into `data`'s own visibility image
    /// (with the caller's depth), the shading pass into its own radiance image, and that
    /// blitted into `target.color_image` (left in COLOR_ATTACHMENT_OPTIMAL). Returns the draw
    /// calls recorded.
    pub(super) fn record_deferred(
        &self,
        cmd: vk::CommandBuffer,
        (scene, draws): (&GpuScene, &[ObjectDraw]),
        t: &Technique,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<usize> {
        let (w, h) = (target.extent.width, target.extent.height);
        let wanted = |x: &DeferredTargets| {
            x.key == (w, h)
                && x.sample_count() == t.visibility_samples
                && x.wavefront_size() == self.wavefront_size(t)
        };
        if !data.deferred.as_ref().is_some_and(wanted) {
            // The frame's previous images: free now, as `data` is in no pending frame.
            data.deferred = Some(DeferredTargets::new(
                &self.gpu,
                (w, h),
                t.visibility_samples,
                self.wavefront_size(t),
            )?);
        }
        let data = &*data;
        let x = data
            .deferred
            .as_ref()
            .ok_or_else(|| EngineError::Internal("the deferred images are missing".into()))?;
        let (visibility, samples, pass) = {
            let mut st = self.lock();
            let formats = (target.color_format, target.depth_format);
            let layouts = [data.set.layout, scene.set.layout];
            let (p, _) = self.pipelines(
                &mut st,
                t,
                (formats, target.samples),
                layouts,
                scene.shape(),
                true,
            )?;
            let samples = self.visibility_samples_pipeline(
                &mut st,
                t,
                (target.color_format, DEPTH_FORMAT),
                layouts,
                scene.shape(),
            )?;
            let layouts = [data.set.layout, scene.set.layout, x.set.layout];
            let pass = self.shading_pass(&mut st, t, layouts, scene.shape())?;
            (p, samples, pass)
        };
        let pass = pass.ok_or_else(|| EngineError::Internal("no shading pass".into()))?;
        let gpu: &Gpu = &self.gpu;
        let color = vk::ImageAspectFlags::COLOR;
        let mut images = FrameImages::new(gpu, cmd);
        // The frame data's images are this frame's (the contract): their contents discarded.
        // The caller's colour image is an attachment, its depth the visibility pass's.
        images.enter(x.visibility.raw, color, EARLIER_FRAME);
        images.enter(x.output.raw, color, EARLIER_FRAME);
        images.enter(target.color_image, color, COLOR_WRITE);
        images.pass(&[(x.visibility.raw, COLOR_WRITE)])?;
        let ids = DrawTarget {
            color: x.visibility.view,
            color_image: x.visibility.raw,
            color_format: super::technique::VISIBILITY_FORMAT,
            resolve: None,
            clear_color: true,
            ..*target
        };
        let pipelines = DrawPipelines {
            single: &visibility,
            instanced: Some(&visibility),
            every_run: true,
            samples: None,
        };
        let mut draw_calls = record_draw(gpu, cmd, (scene, draws), t, pipelines, data, &ids);
        if let (Some(s), Some(p)) = (&x.samples, samples.as_deref()) {
            let extent = target.extent;
            let frame = (gpu, cmd, &mut images);
            draw_calls +=
                record_visibility_samples(frame, (scene, draws), t, p, data, (s, extent))?;
        }
        let samples = x.samples.as_ref().map(|s| s.ids.raw);
        shading_uses(&mut images, (x.visibility.raw, x.output.raw), samples)?;
        let sets = [&data.set, &scene.set, &x.set];
        shading_pass(
            (gpu, cmd, None),
            &pass,
            sets,
            t,
            ((w, h), x.wavefront.as_ref()),
        )?;
        blit_into_target((gpu, cmd, &mut images), x.output.raw, target)?;
        Ok(draw_calls)
    }
}
