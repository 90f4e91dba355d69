//! Graphics pipelines, declared as data: a `PipelineDesc` names the shader stages, their
//! specialization constants and the attachment formats; `Pipeline::new` builds it.
use std::sync::Arc;

use ash::vk;

use super::device::Gpu;
use super::shader::ShaderModule;
use crate::error::{EngineError, Result};

/// Push constants shared by every stage (see shaders/include/frame.glsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct PushConstants {
    pub object: u32,
    /// Footprint disk radius in pixels.
    pub radius: f32,
    /// Epsilon of the barycentric inside test (3).
    pub bary_eps: f32,
    /// Geometric specular AA: variance scale and clamp.
    pub specaa_sigma2: f32,
    pub specaa_kappa: f32,
    /// Footprint: the longest allowed ratio of the ellipse's axes.
    pub max_anisotropy: f32,
    pub _pad: [u32; 2],
}

/// One shader stage and its specialization constants (constant_id = index).
#[derive(Clone, Debug)]
pub struct StageDesc {
    pub shader: &'static str,
    pub constants: Vec<u32>,
    /// Preprocessor definitions (`#define NAME 1`), for variants that change declarations
    /// (interpolation qualifiers), which specialization constants cannot.
    pub defines: Vec<&'static str>,
}

impl StageDesc {
    pub fn new(shader: &'static str, constants: Vec<u32>) -> StageDesc {
        StageDesc {
            shader,
            constants,
            defines: Vec::new(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct PipelineDesc {
    pub name: String,
    pub vertex: StageDesc,
    pub geometry: Option<StageDesc>,
    pub fragment: StageDesc,
    pub color_format: vk::Format,
    pub depth_format: vk::Format,
    /// Rasterisation samples (1 or 4).
    pub samples: vk::SampleCountFlags,
    /// Shade every sample (sample-rate shading, minSampleShading = 1).
    pub sample_shading: bool,
}

pub struct Pipeline {
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    gpu: Arc<Gpu>,
}

impl Pipeline {
    pub fn new(
        gpu: &Arc<Gpu>,
        desc: &PipelineDesc,
        set_layout: vk::DescriptorSetLayout,
    ) -> Result<Pipeline> {
        let layout = pipeline_layout(
            gpu,
            set_layout,
            vk::ShaderStageFlags::ALL_GRAPHICS,
            std::mem::size_of::<PushConstants>() as u32,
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
            .map(|(_, s)| ShaderModule::new(gpu, s.shader, &s.defines))
            .collect::<Result<Vec<_>>>()?;
        let entries: Vec<Vec<vk::SpecializationMapEntry>> = stages
            .iter()
            .map(|(_, s)| {
                (0..s.constants.len() as u32)
                    .map(|i| vk::SpecializationMapEntry {
                        constant_id: i,
                        offset: i * 4,
                        size: 4,
                    })
                    .collect()
            })
            .collect();
        let data: Vec<Vec<u8>> = stages
            .iter()
            .map(|(_, s)| s.constants.iter().flat_map(|c| c.to_ne_bytes()).collect())
            .collect();
        let spec: Vec<vk::SpecializationInfo> = entries
            .iter()
            .zip(&data)
            .map(|(e, d)| vk::SpecializationInfo::default().map_entries(e).data(d))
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

        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: 24,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attributes = [
            vk::VertexInputAttributeDescription {
                location: 0,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 0,
            },
            vk::VertexInputAttributeDescription {
                location: 1,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 12,
            },
        ];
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
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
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
                .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
        };
        pipeline.raw =
            created.map_err(|(_, e)| EngineError::vk("vkCreateGraphicsPipelines")(e))?[0];
        gpu.set_name(pipeline.raw, &desc.name);
        Ok(pipeline)
    }
}

impl Pipeline {
    /// Bind this compute pipeline and its one descriptor set on `cmd`.
    pub fn bind_compute(&self, cmd: vk::CommandBuffer, set: vk::DescriptorSet) {
        let d = &self.gpu.device;
        // SAFETY: `cmd` is recording; the caller keeps the pipeline and the set alive until
        // the submit's fence wait.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.raw);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[set],
                &[],
            );
        }
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // SAFETY: no pending command buffer uses the pipeline.
        unsafe {
            if self.raw != vk::Pipeline::null() {
                self.gpu.device.destroy_pipeline(self.raw, None);
            }
            self.gpu.device.destroy_pipeline_layout(self.layout, None);
        }
    }
}

/// A pipeline layout with one descriptor set and one push-constant block of `push_size` bytes
/// (none when 0).
fn pipeline_layout(
    gpu: &Gpu,
    set_layout: vk::DescriptorSetLayout,
    stages: vk::ShaderStageFlags,
    push_size: u32,
) -> Result<vk::PipelineLayout> {
    let push = [vk::PushConstantRange {
        stage_flags: stages,
        offset: 0,
        size: push_size,
    }];
    let set_layouts = [set_layout];
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(&set_layouts)
        .push_constant_ranges(if push_size == 0 { &[] } else { &push });
    // SAFETY: valid create info.
    unsafe { gpu.device.create_pipeline_layout(&info, None) }
        .map_err(EngineError::vk("vkCreatePipelineLayout"))
}

impl Pipeline {
    /// A compute pipeline with one descriptor set and a push-constant block.
    pub fn compute(
        gpu: &Arc<Gpu>,
        shader: &'static str,
        set_layout: vk::DescriptorSetLayout,
        push_size: u32,
    ) -> Result<Pipeline> {
        let layout = pipeline_layout(gpu, set_layout, vk::ShaderStageFlags::COMPUTE, push_size)?;
        let mut pipeline = Pipeline {
            raw: vk::Pipeline::null(),
            layout,
            gpu: gpu.clone(),
        };
        let module = ShaderModule::new(gpu, shader, &[])?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw)
            .name(c"main");
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout)];
        // SAFETY: the module and layout are alive across the call.
        let created = unsafe {
            gpu.device
                .create_compute_pipelines(vk::PipelineCache::null(), &info, None)
        };
        pipeline.raw = created.map_err(|(_, e)| EngineError::vk("vkCreateComputePipelines")(e))?[0];
        gpu.set_name(pipeline.raw, shader);
        Ok(pipeline)
    }
}
