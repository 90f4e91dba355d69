//! Graphics pipelines, declared as data: a `PipelineDesc` names the shader stages, their
//! specialization constants and the attachment formats; `Pipeline::new` builds it.
use std::sync::Arc;

use ash::vk;

use super::device::Gpu;
use super::shader::{ShaderLibrary, ShaderModule};
use crate::error::{EngineError, Result};

/// Specialization constants of one stage: map entries (constant id, byte offset) into `data`,
/// each 4 bytes. Built from a `#[repr(C)]` struct of u32 fields whose ids are explicit (see
/// `render::interface`), never from positions in a list.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Specialization {
    /// (constant id, byte offset) of each constant.
    pub entries: Vec<(u32, u32)>,
    /// The constants' bytes.
    pub data: Vec<u8>,
}

impl Specialization {
    /// Its map entries for a `vk::SpecializationInfo` (each constant 4 bytes).
    fn map_entries(&self) -> Vec<vk::SpecializationMapEntry> {
        self.entries
            .iter()
            .map(|&(constant_id, offset)| vk::SpecializationMapEntry {
                constant_id,
                offset,
                size: 4,
            })
            .collect()
    }
}

/// One shader stage and its specialization constants.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct StageDesc {
    /// The shader's file name in the library.
    pub shader: &'static str,
    /// Its specialization constants.
    pub constants: Specialization,
    /// Preprocessor definitions (`#define NAME 1`), for variants that change declarations
    /// (interpolation qualifiers), which specialization constants cannot.
    pub defines: Vec<String>,
}

impl StageDesc {
    /// A stage of `shader` with `constants` and no defines.
    pub fn new(shader: &'static str, constants: Specialization) -> StageDesc {
        StageDesc {
            shader,
            constants,
            defines: Vec::new(),
        }
    }
}

/// A compute pipeline's description: its shader stage and its push-constant block (its set
/// layouts are given where it is built: every set of one shape binds to it); with
/// [`PipelineDesc`], a key of the renderer's one pipeline cache.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct ComputeDesc {
    /// Where the shader's source comes from.
    pub library: ShaderLibrary,
    /// The compute stage: its shader, specialization constants and defines.
    pub stage: StageDesc,
    /// The push-constant block's size in bytes.
    pub push_size: u32,
}

/// A graphics pipeline described as data; equal descriptions build equal pipelines, so the
/// description is the key of a pipeline cache.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PipelineDesc {
    /// A name for messages and debuggers.
    pub name: String,
    /// Where the stages' sources come from.
    pub library: ShaderLibrary,
    /// The vertex stage.
    pub vertex: StageDesc,
    /// The geometry stage, if any.
    pub geometry: Option<StageDesc>,
    /// The fragment stage.
    pub fragment: StageDesc,
    /// The colour attachment's format.
    pub color_format: vk::Format,
    /// The depth attachment's format.
    pub depth_format: vk::Format,
    /// Rasterisation samples (1 or 4).
    pub samples: vk::SampleCountFlags,
    /// Shade every sample (sample-rate shading, minSampleShading = 1).
    pub sample_shading: bool,
    /// Bytes of the push-constant block every graphics stage sees.
    pub push_size: u32,
    /// The vertices carry a third attribute, a uint at location 2 (the storage stage's
    /// triangle index, render::provoking): 28-byte vertices instead of 24.
    pub triangle_attribute: bool,
    /// The vertex stage reads the normal at location 1 (not the footprint pipeline's, which
    /// takes its normals from the per-triangle record); the stride stays that of the buffer.
    pub normal_attribute: bool,
    /// The vertex stage reads texture coordinates (two f32) at location 3 from a second
    /// vertex buffer, binding 1 (a textured scene's interpolated pipelines).
    pub uv_attribute: bool,
}

/// A pipeline and its layout, freed on drop (once no submission uses them).
pub struct Pipeline {
    /// The pipeline.
    pub raw: vk::Pipeline,
    /// Its layout.
    pub layout: vk::PipelineLayout,
    gpu: Arc<Gpu>,
}

impl Pipeline {
    /// A graphics pipeline whose layout has `set_layouts` (set 0, 1, ...).
    pub fn new(
        gpu: &Arc<Gpu>,
        desc: &PipelineDesc,
        set_layouts: &[vk::DescriptorSetLayout],
    ) -> Result<Pipeline> {
        let layout = pipeline_layout(
            gpu,
            set_layouts,
            vk::ShaderStageFlags::ALL_GRAPHICS,
            desc.push_size,
        )?;
        let mut pipeline = Pipeline {
            raw: vk::Pipeline::null(),
            layout,
            gpu: gpu.clone(),
        };

        let mut stages = vec![(vk::ShaderStageFlags::VERTEX, &desc.vertex)];
        if let Some(g) = &desc.geometry {
            stages.push((vk::ShaderStageFlags::GEOMETRY, g));
        }
        stages.push((vk::ShaderStageFlags::FRAGMENT, &desc.fragment));
        let modules = stages
            .iter()
            .map(|(_, s)| {
                let defines: Vec<&str> = s.defines.iter().map(String::as_str).collect();
                ShaderModule::new(gpu, desc.library, s.shader, &defines)
            })
            .collect::<Result<Vec<_>>>()?;
        let entries: Vec<Vec<vk::SpecializationMapEntry>> = stages
            .iter()
            .map(|(_, s)| s.constants.map_entries())
            .collect();
        let spec: Vec<vk::SpecializationInfo> = entries
            .iter()
            .zip(&stages)
            .map(|(e, (_, s))| {
                vk::SpecializationInfo::default()
                    .map_entries(e)
                    .data(&s.constants.data)
            })
            .collect();
        let stage_infos: Vec<vk::PipelineShaderStageCreateInfo> = stages
            .iter()
            .zip(&modules)
            .zip(&spec)
            .map(|(((stage, _), module), spec)| {
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(*stage)
                    .module(module.raw)
                    .name(c"main")
                    .specialization_info(spec)
            })
            .collect();

        let (bindings, attributes) = vertex_layout(desc);
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(desc.samples)
            .sample_shading_enable(desc.sample_shading)
            .min_sample_shading(if desc.sample_shading { 1.0 } else { 0.0 });
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(vk::CompareOp::LESS);
        let blend_attachment = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
        // Cull mode and front face are set per draw (a one-sided material culls its back
        // faces): Vulkan 1.3 core dynamic state, so one pipeline serves both.
        let dynamic_states = [
            vk::DynamicState::VIEWPORT,
            vk::DynamicState::SCISSOR,
            vk::DynamicState::CULL_MODE,
            vk::DynamicState::FRONT_FACE,
        ];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats = [desc.color_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(desc.depth_format);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stage_infos)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .push_next(&mut rendering)];
        // SAFETY: every pointer in `info` refers to locals alive across the call; the device
        // has the features the stages need (checked by the renderer).
        let created = unsafe {
            gpu.device
                .create_graphics_pipelines(gpu.pipeline_cache(), &info, None)
        };
        pipeline.raw =
            created.map_err(|(_, e)| EngineError::vk("vkCreateGraphicsPipelines")(e))?[0];
        gpu.set_name(pipeline.raw, &desc.name);
        Ok(pipeline)
    }
}

impl Pipeline {
    /// Bind this compute pipeline and its descriptor sets (sets 0, 1, ..., with the dynamic
    /// offsets of their dynamic buffers) on `cmd`, push `push` (its push-constant block;
    /// empty for none) and dispatch `groups` workgroups.
    pub fn dispatch(
        &self,
        cmd: vk::CommandBuffer,
        sets: (&[vk::DescriptorSet], &[u32]),
        push: &[u8],
        groups: [u32; 3],
    ) {
        self.bind(cmd, sets, push);
        // SAFETY: as `bind`'s.
        unsafe {
            self.gpu
                .device
                .cmd_dispatch(cmd, groups[0], groups[1], groups[2])
        };
    }

    /// As [`Pipeline::dispatch`], with the workgroup counts read by the device from `buffer`
    /// at `offset` (a `VkDispatchIndirectCommand` written by an earlier pass, made visible to
    /// DRAW_INDIRECT by the caller's barrier).
    pub fn dispatch_indirect(
        &self,
        cmd: vk::CommandBuffer,
        sets: (&[vk::DescriptorSet], &[u32]),
        push: &[u8],
        (buffer, offset): (vk::Buffer, vk::DeviceSize),
    ) {
        self.bind(cmd, sets, push);
        // SAFETY: as `bind`'s; `buffer` was made with INDIRECT_BUFFER usage and holds a
        // VkDispatchIndirectCommand at the 4-aligned `offset` (the caller's).
        unsafe { self.gpu.device.cmd_dispatch_indirect(cmd, buffer, offset) };
    }

    /// Bind this compute pipeline, its sets and its push constants on `cmd`.
    fn bind(
        &self,
        cmd: vk::CommandBuffer,
        (sets, dynamic_offsets): (&[vk::DescriptorSet], &[u32]),
        push: &[u8],
    ) {
        let d = &self.gpu.device;
        // SAFETY: `cmd` is recording outside rendering; the caller keeps the pipeline, the sets
        // and what they bind alive until the submission has finished; `push` is within the
        // block the layout declares and the sets match its set layouts.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.raw);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                sets,
                dynamic_offsets,
            );
            if !push.is_empty() {
                d.cmd_push_constants(cmd, self.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            }
        }
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        let (raw, layout) = (self.raw, self.layout);
        // SAFETY: deferred until no submission that may use the pipeline is pending.
        self.gpu.destroy_later(move |gpu| unsafe {
            if raw != vk::Pipeline::null() {
                gpu.device.destroy_pipeline(raw, None);
            }
            gpu.device.destroy_pipeline_layout(layout, None);
        });
    }
}

/// The vertex buffers a graphics pipeline of `desc` reads: binding 0 the interleaved vertex
/// (position, normal where the stage reads it, and the storage stage's triangle index),
/// binding 1 the texture coordinates where it reads them.
fn vertex_layout(
    desc: &PipelineDesc,
) -> (
    Vec<vk::VertexInputBindingDescription>,
    Vec<vk::VertexInputAttributeDescription>,
) {
    let all_bindings = [
        vk::VertexInputBindingDescription {
            binding: 0,
            stride: if desc.triangle_attribute { 28 } else { 24 },
            input_rate: vk::VertexInputRate::VERTEX,
        },
        vk::VertexInputBindingDescription {
            binding: 1,
            stride: 8,
            input_rate: vk::VertexInputRate::VERTEX,
        },
    ];
    let bindings = all_bindings[..if desc.uv_attribute { 2 } else { 1 }].to_vec();
    let attribute =
        |location: u32, format: vk::Format, offset: u32| vk::VertexInputAttributeDescription {
            location,
            binding: 0,
            format,
            offset,
        };
    let all_attributes = [
        attribute(0, vk::Format::R32G32B32_SFLOAT, 0),
        attribute(1, vk::Format::R32G32B32_SFLOAT, 12),
        attribute(2, vk::Format::R32_UINT, 24),
    ];
    let mut attributes: Vec<_> = all_attributes[..if desc.triangle_attribute { 3 } else { 2 }]
        .iter()
        .filter(|a| a.location != 1 || desc.normal_attribute)
        .copied()
        .collect();
    if desc.uv_attribute {
        attributes.push(vk::VertexInputAttributeDescription {
            location: 3,
            binding: 1,
            format: vk::Format::R32G32_SFLOAT,
            offset: 0,
        });
    }
    (bindings, attributes)
}

/// A pipeline layout with descriptor sets `set_layouts` and one push-constant block of
/// `push_size` bytes (none when 0).
fn pipeline_layout(
    gpu: &Gpu,
    set_layouts: &[vk::DescriptorSetLayout],
    stages: vk::ShaderStageFlags,
    push_size: u32,
) -> Result<vk::PipelineLayout> {
    let push = [vk::PushConstantRange {
        stage_flags: stages,
        offset: 0,
        size: push_size,
    }];
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(set_layouts)
        .push_constant_ranges(if push_size == 0 { &[] } else { &push });
    // SAFETY: valid create info.
    unsafe { gpu.device.create_pipeline_layout(&info, None) }
        .map_err(EngineError::vk("vkCreatePipelineLayout"))
}

impl Pipeline {
    /// A compute pipeline with one descriptor set and a push-constant block, its shader from
    /// `library` with `defines`.
    pub fn compute(
        gpu: &Arc<Gpu>,
        source: (ShaderLibrary, &'static str, &[&str]),
        set_layout: vk::DescriptorSetLayout,
        push_size: u32,
    ) -> Result<Pipeline> {
        let none = Specialization::default();
        Self::compute_with(gpu, source, &[set_layout], push_size, &none)
    }

    /// The compute pipeline `desc` with the descriptor sets `set_layouts` (set 0, 1, ...).
    pub fn compute_from(
        gpu: &Arc<Gpu>,
        desc: &ComputeDesc,
        set_layouts: &[vk::DescriptorSetLayout],
    ) -> Result<Pipeline> {
        let defines: Vec<&str> = desc.stage.defines.iter().map(String::as_str).collect();
        let source = (desc.library, desc.stage.shader, &defines[..]);
        Self::compute_with(gpu, source, set_layouts, desc.push_size, &desc.stage.constants)
    }

    /// A compute pipeline with the descriptor sets `set_layouts` (set 0, 1, ...), a
    /// push-constant block of `push_size` bytes and specialization `constants`.
    pub fn compute_with(
        gpu: &Arc<Gpu>,
        (library, shader, defines): (ShaderLibrary, &'static str, &[&str]),
        set_layouts: &[vk::DescriptorSetLayout],
        push_size: u32,
        constants: &Specialization,
    ) -> Result<Pipeline> {
        let layout = pipeline_layout(gpu, set_layouts, vk::ShaderStageFlags::COMPUTE, push_size)?;
        let mut pipeline = Pipeline {
            raw: vk::Pipeline::null(),
            layout,
            gpu: gpu.clone(),
        };
        let module = ShaderModule::new(gpu, library, shader, defines)?;
        let entries = constants.map_entries();
        let spec = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&constants.data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw)
            .name(c"main")
            .specialization_info(&spec);
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout)];
        // SAFETY: the module and layout are alive across the call.
        let created = unsafe {
            gpu.device
                .create_compute_pipelines(gpu.pipeline_cache(), &info, None)
        };
        pipeline.raw = created.map_err(|(_, e)| EngineError::vk("vkCreateComputePipelines")(e))?[0];
        gpu.set_name(pipeline.raw, shader);
        Ok(pipeline)
    }
}
