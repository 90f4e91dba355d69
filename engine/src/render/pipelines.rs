//! The renderer's one pipeline cache (issue 39, item 1). Every pipeline a frame's passes use
//! (the draw or the deferred visibility pass, its multisampled twin, SSAA's downsample, the
//! deferred shading pass, TAA's resolve) and the upload's per-triangle set-up is built here
//! on first use, keyed by its typed description ([`PipelineDesc`] for a draw, [`ComputeDesc`]
//! for a compute pass; every define comes from a `ShaderVariant`), timed and counted in one
//! place, and created through the device's `VkPipelineCache` (vk/pipeline_cache.rs).
use std::sync::Arc;
use std::time::Instant;

use ash::vk;

use super::interface::PushConstants;
use super::taa::TaaPush;
use super::targets::PassLayouts;
use super::variant::{SceneShape, ShaderVariant, StageKind};
use super::wavefront::WavefrontPasses;
use super::{shaders, PassPipelines, Renderer, State, Technique};
use crate::error::{EngineError, Result};
use crate::vk::pipeline::{ComputeDesc, Pipeline, PipelineDesc, Specialization, StageDesc};

/// What [`Renderer::pipelines`]' memo of the last frame's draw pipelines is keyed by.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DrawMemoKey {
    options: crate::options::ShadingOptions,
    formats: (vk::Format, vk::Format),
    samples: vk::SampleCountFlags,
    shape: SceneShape,
    instanced: bool,
}

/// The last frame's draw pipelines and what they were asked for.
pub(crate) type DrawMemo = Option<(DrawMemoKey, (Arc<Pipeline>, Option<Arc<Pipeline>>))>;

/// What a pipeline of the cache is keyed by.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum PipelineKey {
    /// A draw's: shaders, specialization constants, formats, samples, vertex layout (boxed:
    /// ten times a compute pass's size).
    Draw(Box<PipelineDesc>),
    /// A compute pass's: shader, defines, specialization constants, push-constant size.
    Compute(ComputeDesc),
}

/// The pass after a draw: SSAA's downsample, the deferred shading pass, or the deferred
/// candidate walk's wavefront passes (render/wavefront.rs).
pub(crate) enum PostPass {
    Downsample(Arc<Pipeline>),
    Shading(Arc<Pipeline>),
    Wavefront(Box<WavefrontPasses>),
}

/// Whether a built pipeline counts in `SetupStats::pipelines_built`: the upload's per-triangle
/// set-up is part of the upload (its time is the upload's), every pass's pipeline counts.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Counted {
    Yes,
    InUpload,
}

impl Renderer {
    /// The cache's pipeline for `key`, built with the set layouts `layouts` on first use. Every
    /// set of one shape binds to a pipeline made with any of them (the frame sets, the scene
    /// sets of one split of the records, whose defines are in the key), so the layouts are not
    /// part of the key.
    fn cached(
        &self,
        s: &mut State,
        key: PipelineKey,
        layouts: &[vk::DescriptorSetLayout],
        counted: Counted,
    ) -> Result<Arc<Pipeline>> {
        if let Some(p) = s.pipelines.get(&key) {
            return Ok(p.clone());
        }
        let start = Instant::now();
        let p = Arc::new(match &key {
            PipelineKey::Draw(desc) => Pipeline::new(&self.gpu, desc, layouts)?,
            PipelineKey::Compute(desc) => Pipeline::compute_from(&self.gpu, desc, layouts)?,
        });
        if counted == Counted::Yes {
            s.setup.pipelines_built += 1;
        }
        s.setup.pipeline_ms += start.elapsed().as_secs_f64() * 1e3;
        s.pipelines.insert(key, p.clone());
        Ok(p)
    }

    /// A compute pass of `shader` in `variant` (the renderer's instrumentation and what the
    /// pass adds), with no specialization constants and a push-constant block of `push_size`
    /// bytes.
    fn compute_desc(
        &self,
        shader: &'static str,
        variant: ShaderVariant,
        push_size: u32,
    ) -> ComputeDesc {
        let defines = variant.defines(StageKind::Compute);
        ComputeDesc {
            library: shaders::LIBRARY,
            stage: StageDesc {
                shader,
                constants: Specialization::default(),
                defines,
            },
            push_size,
        }
    }

    /// The pipeline of `t` for these attachments, and with `instanced` its instanced variant
    /// too, built on first use; their layouts have the frame set (0) and the scene set (1).
    pub(super) fn pipelines(
        &self,
        s: &mut State,
        t: &Technique,
        (formats, samples): ((vk::Format, vk::Format), vk::SampleCountFlags),
        set_layouts: [vk::DescriptorSetLayout; 2],
        shape: SceneShape,
        instanced: bool,
    ) -> Result<(Arc<Pipeline>, Option<Arc<Pipeline>>)> {
        // The last frame's pipelines where this one asks for the same: building a
        // description and hashing it was most of an unchanged live frame's CPU time
        // (docs/benchmarks/game-loop.md, "Live objects").
        let key = DrawMemoKey {
            options: t.options().clone(),
            formats,
            samples,
            shape,
            instanced: instanced || s.every_variant,
        };
        if let Some((k, p)) = &s.draw_memo {
            if *k == key {
                return Ok(p.clone());
            }
        }
        let p = self.pipelines_uncached(s, t, (formats, samples), set_layouts, shape, instanced)?;
        s.draw_memo = Some((key, p.clone()));
        Ok(p)
    }

    /// [`Renderer::pipelines`] without the last frame's memo.
    fn pipelines_uncached(
        &self,
        s: &mut State,
        t: &Technique,
        (formats, samples): ((vk::Format, vk::Format), vk::SampleCountFlags),
        set_layouts: [vk::DescriptorSetLayout; 2],
        shape: SceneShape,
        instanced: bool,
    ) -> Result<(Arc<Pipeline>, Option<Arc<Pipeline>>)> {
        if t.deferred {
            // The visibility pass: instanced only (every draw writes its instance's index).
            let p = self.pipeline(s, t, (formats, samples), set_layouts, (shape, true))?;
            return Ok((p.clone(), Some(p)));
        }
        let single = self.pipeline(s, t, (formats, samples), set_layouts, (shape, false))?;
        let instanced = match instanced || s.every_variant {
            true => Some(self.pipeline(s, t, (formats, samples), set_layouts, (shape, true))?),
            false => None,
        };
        Ok((single, instanced))
    }

    /// The deferred candidate walk's multisampled visibility pass of `t` (`--msaa N`; None
    /// without one), built on first use: the visibility pass's pipeline at N samples.
    pub(super) fn visibility_samples_pipeline(
        &self,
        s: &mut State,
        t: &Technique,
        formats: (vk::Format, vk::Format),
        set_layouts: [vk::DescriptorSetLayout; 2],
        shape: SceneShape,
    ) -> Result<Option<Arc<Pipeline>>> {
        // (A forward technique has none: its MSAA is its targets'.)
        if t.visibility_samples == vk::SampleCountFlags::TYPE_1 {
            return Ok(None);
        }
        let samples = (formats, t.visibility_samples);
        self.pipeline(s, t, samples, set_layouts, (shape, true))
            .map(Some)
    }

    /// One pipeline of `t` (instanced or not), built on first use.
    fn pipeline(
        &self,
        s: &mut State,
        t: &Technique,
        (formats, samples): ((vk::Format, vk::Format), vk::SampleCountFlags),
        set_layouts: [vk::DescriptorSetLayout; 2],
        variant: (SceneShape, bool),
    ) -> Result<Arc<Pipeline>> {
        // A scene whose records are split reads them through its own variant.
        let desc = t.pipeline_desc(formats, samples, &self.desc.instrumentation, variant);
        self.cached(
            s,
            PipelineKey::Draw(Box::new(desc)),
            &set_layouts,
            Counted::Yes,
        )
    }

    /// The deferred shading pass of `t` (None: forward), built on first use: the fused pass,
    /// or the candidate walk's wavefront passes ([`Technique::wavefront`]); their layout has
    /// the frame set (0), the scene set (1) and the shading set (2), and the draws' push
    /// constants.
    pub(super) fn shading_pass(
        &self,
        s: &mut State,
        t: &Technique,
        set_layouts: [vk::DescriptorSetLayout; 3],
        shape: SceneShape,
    ) -> Result<Option<PostPass>> {
        let push_size = std::mem::size_of::<PushConstants>() as u32;
        let mut build = |stage| {
            let desc = ComputeDesc {
                library: shaders::LIBRARY,
                stage,
                push_size,
            };
            self.cached(s, PipelineKey::Compute(desc), &set_layouts, Counted::Yes)
        };
        if let Some(stages) = t.wavefront_passes(&self.desc.instrumentation, shape) {
            let mut built = Vec::with_capacity(stages.len());
            for stage in stages {
                built.push(build(stage)?);
            }
            let [pixels, sample_groups, samples, walk_groups, walks, resolve]: [Arc<Pipeline>; 6] =
                built
                    .try_into()
                    .map_err(|_| EngineError::Internal("the wavefront passes are six".into()))?;
            return Ok(Some(PostPass::Wavefront(Box::new(WavefrontPasses {
                pixels,
                sample_groups,
                samples,
                walk_groups,
                walks,
                resolve,
            }))));
        }
        match t.shading_pass(&self.desc.instrumentation, shape) {
            Some(stage) => Ok(Some(PostPass::Shading(build(stage)?))),
            None => Ok(None),
        }
    }

    /// The pipelines of the passes after the draw into targets whose sets have `layouts`
    /// ([`Targets::pass_layouts`](super::targets::Targets::pass_layouts)): SSAA's downsample
    /// or the deferred shading pass (whose layout adds the visibility set to the draw's
    /// `frame_layouts`), and TAA's resolve.
    pub(super) fn pass_pipelines(
        &self,
        s: &mut State,
        t: &Technique,
        layouts: PassLayouts,
        frame_layouts: [vk::DescriptorSetLayout; 2],
        shape: SceneShape,
    ) -> Result<PassPipelines> {
        let post = match (layouts.downsample, layouts.shading) {
            (Some(l), _) => Some(PostPass::Downsample(self.downsample_pipeline(s, l)?)),
            (None, Some(l)) => {
                self.shading_pass(s, t, [frame_layouts[0], frame_layouts[1], l], shape)?
            }
            _ => None,
        };
        let resolve = match layouts.taa {
            Some(l) => {
                let multisampled = t.samples != vk::SampleCountFlags::TYPE_1;
                Some(self.taa_pipeline(s, multisampled, l)?)
            }
            None => None,
        };
        Ok((post, resolve))
    }

    /// SSAA's downsample (one set of `set_layout`'s shape, a 4-byte push-constant block).
    pub(super) fn downsample_pipeline(
        &self,
        s: &mut State,
        set_layout: vk::DescriptorSetLayout,
    ) -> Result<Arc<Pipeline>> {
        self.one_set_pass(s, "downsample.comp", set_layout, Counted::Yes)
    }

    /// A presented frame's output transform (shaders/output_transform.comp: one set of
    /// `set_layout`'s shape, the radiance read and the display values written, and an 8-byte
    /// push-constant block: the exposure's scale and the curve).
    pub(super) fn output_transform_pipeline(
        &self,
        s: &mut State,
        set_layout: vk::DescriptorSetLayout,
    ) -> Result<Arc<Pipeline>> {
        let variant = ShaderVariant::compute(&self.desc.instrumentation);
        let desc = self.compute_desc("output_transform.comp", variant, 8);
        self.cached(s, PipelineKey::Compute(desc), &[set_layout], Counted::Yes)
    }

    /// The upload's per-triangle set-up pass (likewise); counted in the upload, not in
    /// `pipelines_built`.
    pub(super) fn triangle_setup_pipeline(
        &self,
        s: &mut State,
        set_layout: vk::DescriptorSetLayout,
    ) -> Result<Arc<Pipeline>> {
        self.one_set_pass(s, "triangle_setup.comp", set_layout, Counted::InUpload)
    }

    /// A compute pass of `shader` with the renderer's instrumentation, one set of
    /// `set_layout`'s shape and a 4-byte push-constant block.
    fn one_set_pass(
        &self,
        s: &mut State,
        shader: &'static str,
        set_layout: vk::DescriptorSetLayout,
        counted: Counted,
    ) -> Result<Arc<Pipeline>> {
        let variant = ShaderVariant::compute(&self.desc.instrumentation);
        let desc = self.compute_desc(shader, variant, 4);
        self.cached(s, PipelineKey::Compute(desc), &[set_layout], counted)
    }

    /// TAA's resolve (its depth read as a multisampled image or not; the renderer's
    /// instrumentation, so that tests/guards.rs can compile the guards out).
    /// TAA's motion pass (render/motion.rs), built on first use; its layout has the motion
    /// records' set (0).
    pub(super) fn motion_pipeline(
        &self,
        s: &mut State,
        layout: vk::DescriptorSetLayout,
    ) -> Result<Arc<Pipeline>> {
        let desc = PipelineDesc {
            name: "taa motion pass".into(),
            library: shaders::LIBRARY,
            vertex: StageDesc::new("motion.vert", Specialization::default()),
            geometry: None,
            fragment: StageDesc::new("motion.frag", Specialization::default()),
            color_format: super::motion::MOTION_FORMAT,
            depth_format: super::targets::DEPTH_FORMAT,
            samples: vk::SampleCountFlags::TYPE_1,
            sample_shading: false,
            push_size: 0,
            triangle_attribute: false,
            normal_attribute: false,
            uv_attribute: false,
        };
        let key = PipelineKey::Draw(Box::new(desc));
        self.cached(s, key, &[layout], Counted::Yes)
    }

    pub(super) fn taa_pipeline(
        &self,
        s: &mut State,
        multisampled_depth: bool,
        layout: vk::DescriptorSetLayout,
    ) -> Result<Arc<Pipeline>> {
        let variant = ShaderVariant {
            depth_multisampled: multisampled_depth,
            ..ShaderVariant::compute(&self.desc.instrumentation)
        };
        let push = std::mem::size_of::<TaaPush>() as u32;
        let desc = self.compute_desc("taa.comp", variant, push);
        self.cached(s, PipelineKey::Compute(desc), &[layout], Counted::Yes)
    }
}
