//! The headless renderer: uploads a prepared scene, draws it offscreen into linear radiance
//! (R32G32B32A32_SFLOAT) with depth, times the pass with GPU timestamps and pipeline
//! statistics, and reads the image back.
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;
use serde::Serialize;

use crate::error::{EngineError, Result};
use crate::gpu_data::{self, GpuVertex};
use crate::options::{Mode, Normals, ShadingOptions};
use crate::prepare::PreparedScene;
use crate::vk::buffer::Buffer;
use crate::vk::commands::{host_read_barrier, image_barrier, Commands};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};
use crate::vk::pipeline::{Pipeline, PipelineDesc, PushConstants, StageDesc};
use crate::vk::query::{PipelineStats, Queries};

pub const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// A rendered image: RGBA linear radiance, alpha = coverage, row 0 at the top.
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub radiance: Vec<[f32; 4]>,
}

/// GPU time of the method (the draw pass, plus SSAA's downsample) over the timed frames.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    pub frames: usize,
    /// Every timed frame's draw-pass time, in submission order.
    pub samples_ms: Vec<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct RenderStats {
    pub device: String,
    pub driver: String,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    /// GPU time of the method; `None` where the device has no timestamps.
    pub gpu_ms: Option<Timing>,
    pub pipeline: Option<PipelineStats>,
}

/// How many frames to render: one untimed warm-up, then `frames` timed.
#[derive(Clone, Copy, Debug)]
pub struct FrameCount(pub usize);

/// Renders prepared scenes on one device.
pub struct Renderer {
    gpu: Arc<Gpu>,
}

/// Specialization constants of anisotropic.frag (see its header).
fn footprint_constants(o: &ShadingOptions) -> Vec<u32> {
    vec![
        o.effective_samples(),
        (o.normals == Normals::Quadratic) as u32,
        o.edge as u32,
        o.footprint as u32,
        o.pattern as u32,
        o.bary as u32,
        (o.mode == Mode::Specaa) as u32,
    ]
}

fn msaa_samples(o: &ShadingOptions) -> vk::SampleCountFlags {
    if o.mode == Mode::Msaa4 {
        vk::SampleCountFlags::TYPE_4
    } else {
        vk::SampleCountFlags::TYPE_1
    }
}

/// The pipeline a mode draws with: the footprint pipeline for the method (and Phong or SSAA
/// with the quadratic field), the interpolated one otherwise.
fn pipeline_desc(o: &ShadingOptions) -> PipelineDesc {
    let samples = msaa_samples(o);
    if o.uses_footprint_pipeline() {
        return PipelineDesc {
            name: format!("{} footprint pipeline", o.mode),
            vertex: StageDesc::new("mesh.vert", vec![0]),
            geometry: Some(StageDesc::new("enlarged_triangle.geom", vec![])),
            fragment: StageDesc::new("anisotropic.frag", footprint_constants(o)),
            color_format: COLOR_FORMAT,
            depth_format: DEPTH_FORMAT,
            samples,
            sample_shading: false,
        };
    }
    let gouraud = (o.mode == Mode::Gouraud) as u32;
    let frag_mode = match o.mode {
        Mode::Gouraud => 0,
        Mode::Specaa => 2,
        _ => 1,
    };
    let mut fragment = StageDesc::new("interpolated.frag", vec![frag_mode]);
    if o.mode == Mode::Msaa4 {
        fragment.defines.push("PER_SAMPLE");
    }
    PipelineDesc {
        name: format!("{} pipeline", o.mode),
        vertex: StageDesc::new("mesh.vert", vec![gouraud]),
        geometry: None,
        fragment,
        color_format: COLOR_FORMAT,
        depth_format: DEPTH_FORMAT,
        samples,
        sample_shading: o.mode == Mode::Msaa4,
    }
}

type Access = (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout);
const UNDEFINED: Access = (
    vk::PipelineStageFlags2::TOP_OF_PIPE,
    vk::AccessFlags2::NONE,
    vk::ImageLayout::UNDEFINED,
);
const COLOR_WRITE: Access = (
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
);
const COPY_SRC: Access = (
    vk::PipelineStageFlags2::COPY,
    vk::AccessFlags2::TRANSFER_READ,
    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
);
const COMPUTE_READ: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_STORAGE_READ,
    vk::ImageLayout::GENERAL,
);
const COMPUTE_WRITE: Access = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_STORAGE_WRITE,
    vk::ImageLayout::GENERAL,
);
const DEPTH_WRITE: Access = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw(),
    ),
    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
);

/// The images one mode renders into; `output` is the 1x image that is read back.
struct Targets {
    /// What the draw writes when it is not `output`: the large image of SSAA, or the 4x image
    /// of MSAA (resolved into `output` at the end of rendering).
    draw: Option<Image>,
    output: Image,
    depth: Image,
    /// SSAA's downsample pass.
    downsample: Option<(DescriptorSet, Pipeline)>,
}

impl Targets {
    fn new(gpu: &Arc<Gpu>, o: &ShadingOptions, w: u32, h: u32) -> Result<Targets> {
        let s = o.scale();
        let samples = msaa_samples(o);
        let mut out_desc = ImageDesc::color_target(w, h, COLOR_FORMAT);
        if s > 1 {
            out_desc.usage |= vk::ImageUsageFlags::STORAGE;
        }
        let output = Image::new(gpu, "radiance output", out_desc)?;
        let mut depth_desc = ImageDesc::depth_target(w * s, h * s);
        depth_desc.samples = samples;
        let depth = Image::new(gpu, "depth target", depth_desc)?;
        let (draw, downsample) = if s > 1 {
            let mut d = ImageDesc::color_target(w * s, h * s, COLOR_FORMAT);
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
            let large = Image::new(gpu, "supersampled target", d)?;
            let set = DescriptorSet::storage_image_pair(gpu, large.view, output.view)?;
            let pipeline = Pipeline::compute(gpu, "downsample.comp", set.layout, 4)?;
            (Some(large), Some((set, pipeline)))
        } else if samples != vk::SampleCountFlags::TYPE_1 {
            let mut d = ImageDesc::color_target(w, h, COLOR_FORMAT);
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            d.samples = samples;
            (Some(Image::new(gpu, "multisampled target", d)?), None)
        } else {
            (None, None)
        };
        Ok(Targets {
            draw,
            output,
            depth,
            downsample,
        })
    }

    fn draw_image(&self) -> &Image {
        self.draw.as_ref().unwrap_or(&self.output)
    }
}

/// A render needs `bytes` of device memory: refuse it, before any GPU work, when that is more
/// than half of the largest heap (`heap` bytes) of `device`.
pub fn check_memory(bytes: u64, heap: u64, device: &str) -> Result<()> {
    if bytes > heap / 2 {
        return Err(EngineError::Options(format!(
            "the scene's meshes and render targets need {} MiB, more than half of the largest \
             memory heap ({} MiB) of '{device}'",
            bytes >> 20,
            heap >> 20
        )));
    }
    Ok(())
}

impl Renderer {
    pub fn new(gpu: Arc<Gpu>) -> Renderer {
        Renderer { gpu }
    }

    pub fn gpu(&self) -> &Arc<Gpu> {
        &self.gpu
    }

    /// Check sizes and features before any GPU work.
    pub fn check(&self, scene: &PreparedScene, o: &ShadingOptions) -> Result<()> {
        o.validate()?;
        let limits = &self.gpu.properties.limits;
        let max = limits
            .max_image_dimension2_d
            .min(limits.max_framebuffer_width)
            .min(limits.max_framebuffer_height);
        let scale = o.scale() as u64;
        let (rw, rh) = (scene.width as u64 * scale, scene.height as u64 * scale);
        if rw > max as u64 || rh > max as u64 {
            return Err(EngineError::Options(format!(
                "render size {rw}x{rh} exceeds the device limit of {max} pixels per side on '{}'",
                self.gpu.name
            )));
        }
        if o.uses_footprint_pipeline() && !self.gpu.features.geometry_shader {
            return Err(EngineError::MissingFeature {
                device: self.gpu.name.clone(),
                feature: "geometry shaders",
                needed_by: format!("mode {} with {} normals", o.mode, o.normals),
            });
        }
        if o.mode == Mode::Msaa4 {
            let both =
                limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
            if !both.contains(vk::SampleCountFlags::TYPE_4)
                || !self.gpu.features.sample_rate_shading
            {
                return Err(EngineError::MissingFeature {
                    device: self.gpu.name.clone(),
                    feature: "4x MSAA with sample-rate shading",
                    needed_by: "mode msaa4".into(),
                });
            }
        }
        let vertices: usize = scene.objects.iter().map(|o| o.mesh.positions.len()).sum();
        let mesh_bytes = vertices as u64 * 24 + scene.triangle_count() as u64 * 12;
        let target_bytes = rw * rh * (16 + 4) * if o.mode == Mode::Msaa4 { 4 } else { 1 };
        check_memory(
            mesh_bytes + target_bytes,
            self.largest_device_heap(),
            &self.gpu.name,
        )?;
        Ok(())
    }

    fn largest_device_heap(&self) -> u64 {
        // SAFETY: plain query on a live physical device.
        let mem = unsafe {
            self.gpu
                .instance
                .raw
                .get_physical_device_memory_properties(self.gpu.physical)
        };
        mem.memory_heaps[..mem.memory_heap_count as usize]
            .iter()
            .map(|h| h.size)
            .max()
            .unwrap_or(0)
    }

    /// Render `scene` with `o`: one warm-up frame, then `frames.0` timed frames (at least 1).
    pub fn render(
        &self,
        scene: &PreparedScene,
        o: &ShadingOptions,
        frames: FrameCount,
    ) -> Result<(Frame, RenderStats)> {
        self.check(scene, o)?;
        let gpu = &self.gpu;
        let (w, h) = (scene.width, scene.height);
        let (rw, rh) = (w * o.scale(), h * o.scale());

        // Geometry: all objects in one vertex and one index buffer.
        let mut vertices = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut draws = Vec::new();
        for obj in &scene.objects {
            let m = &obj.mesh;
            let base = vertices.len() as i32;
            let first = indices.len() as u32;
            vertices.extend(m.positions.iter().zip(&m.normals).map(|(p, n)| GpuVertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
            }));
            indices.extend(m.indices.iter().flatten());
            draws.push((first, (m.indices.len() * 3) as u32, base));
        }
        let vbuf = Buffer::with_data(
            gpu,
            "vertices",
            &vertices,
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        let ibuf = Buffer::with_data(gpu, "indices", &indices, vk::BufferUsageFlags::INDEX_BUFFER)?;
        let frame_data = gpu_data::frame(scene, rw, rh);
        let frame_buf = Buffer::with_data(
            gpu,
            "frame",
            &[frame_data],
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        )?;
        let object_buf = Buffer::with_data(
            gpu,
            "objects",
            &gpu_data::objects(scene),
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;
        let descriptors = DescriptorSet::frame(gpu, &frame_buf, &object_buf)?;
        let pipeline = Pipeline::new(gpu, &pipeline_desc(o), descriptors.layout)?;
        let targets = Targets::new(gpu, o, w, h)?;
        let readback = Buffer::new(
            gpu,
            "readback",
            w as u64 * h as u64 * 16,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let queries = Queries::new(gpu, 4)?;
        let commands = Commands::new(gpu, "frame commands")?;

        let cmd = commands.cmd;
        let d = &gpu.device;
        commands.begin()?;
        queries.reset(cmd);
        let draw_image = targets.draw_image();
        image_barrier(
            gpu,
            cmd,
            draw_image.raw,
            vk::ImageAspectFlags::COLOR,
            UNDEFINED,
            COLOR_WRITE,
        );
        if o.mode == Mode::Msaa4 {
            image_barrier(
                gpu,
                cmd,
                targets.output.raw,
                vk::ImageAspectFlags::COLOR,
                UNDEFINED,
                COLOR_WRITE,
            );
        }
        image_barrier(
            gpu,
            cmd,
            targets.depth.raw,
            vk::ImageAspectFlags::DEPTH,
            UNDEFINED,
            DEPTH_WRITE,
        );
        queries.timestamp(cmd, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        queries.begin_stats(cmd);
        gpu.begin_label(cmd, &format!("draw ({})", o.mode));
        let mut color_att = vk::RenderingAttachmentInfo::default()
            .image_view(draw_image.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue { float32: [0.0; 4] },
            });
        if o.mode == Mode::Msaa4 {
            color_att = color_att
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(targets.output.view)
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        let color_att = [color_att];
        let depth_att = vk::RenderingAttachmentInfo::default()
            .image_view(targets.depth.view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            });
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: vk::Extent2D {
                width: rw,
                height: rh,
            },
        };
        let rendering = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&color_att)
            .depth_attachment(&depth_att);
        let push_base = PushConstants {
            object: 0,
            radius: o.radius as f32,
            bary_eps: o.bary_eps as f32,
            specaa_sigma2: o.specaa_sigma2 as f32,
            specaa_kappa: o.specaa_kappa as f32,
            max_anisotropy: o.max_anisotropy as f32,
            _pad: [0; 2],
        };
        // SAFETY: `cmd` is recording; every handle used below is alive until the fence wait at
        // the end of this function; attachments are in the layouts the barriers above set.
        unsafe {
            d.cmd_begin_rendering(cmd, &rendering);
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
            let viewport = vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: rw as f32,
                height: rh as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            };
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[area]);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.layout,
                0,
                &[descriptors.set],
                &[],
            );
            d.cmd_bind_vertex_buffers(cmd, 0, &[vbuf.raw], &[0]);
            d.cmd_bind_index_buffer(cmd, ibuf.raw, 0, vk::IndexType::UINT32);
            for (i, &(first, count, base)) in draws.iter().enumerate() {
                let push = PushConstants {
                    object: i as u32,
                    ..push_base
                };
                let bytes = std::slice::from_raw_parts(
                    &push as *const PushConstants as *const u8,
                    std::mem::size_of::<PushConstants>(),
                );
                d.cmd_push_constants(
                    cmd,
                    pipeline.layout,
                    vk::ShaderStageFlags::ALL_GRAPHICS,
                    0,
                    bytes,
                );
                d.cmd_draw_indexed(cmd, count, 1, first, base, 0);
            }
            d.cmd_end_rendering(cmd);
        }
        gpu.end_label(cmd);
        queries.end_stats(cmd);
        queries.timestamp(cmd, 1, vk::PipelineStageFlags2::ALL_COMMANDS);
        if let (Some(large), Some((set, down))) = (&targets.draw, &targets.downsample) {
            gpu.begin_label(cmd, "downsample");
            image_barrier(
                gpu,
                cmd,
                large.raw,
                vk::ImageAspectFlags::COLOR,
                COLOR_WRITE,
                COMPUTE_READ,
            );
            image_barrier(
                gpu,
                cmd,
                targets.output.raw,
                vk::ImageAspectFlags::COLOR,
                UNDEFINED,
                COMPUTE_WRITE,
            );
            let factor = o.scale();
            down.bind_compute(cmd, set.set);
            // SAFETY: both images are in GENERAL layout for storage access; the set and the
            // pipeline live until the fence wait.
            unsafe {
                d.cmd_push_constants(
                    cmd,
                    down.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    &factor.to_ne_bytes(),
                );
                d.cmd_dispatch(cmd, w.div_ceil(8), h.div_ceil(8), 1);
            }
            image_barrier(
                gpu,
                cmd,
                targets.output.raw,
                vk::ImageAspectFlags::COLOR,
                COMPUTE_WRITE,
                COPY_SRC,
            );
            gpu.end_label(cmd);
        } else {
            image_barrier(
                gpu,
                cmd,
                targets.output.raw,
                vk::ImageAspectFlags::COLOR,
                COLOR_WRITE,
                COPY_SRC,
            );
        }
        queries.timestamp(cmd, 2, vk::PipelineStageFlags2::ALL_COMMANDS);
        gpu.begin_label(cmd, "readback");
        let region = [vk::BufferImageCopy {
            buffer_offset: 0,
            buffer_row_length: 0,
            buffer_image_height: 0,
            image_subresource: vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            },
            image_offset: vk::Offset3D::default(),
            image_extent: vk::Extent3D {
                width: w,
                height: h,
                depth: 1,
            },
        }];
        // SAFETY: the image is in TRANSFER_SRC layout and the buffer holds w*h*16 bytes.
        unsafe {
            d.cmd_copy_image_to_buffer(
                cmd,
                targets.output.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback.raw,
                &region,
            )
        };
        gpu.end_label(cmd);
        queries.timestamp(cmd, 3, vk::PipelineStageFlags2::ALL_COMMANDS);
        // Make the copy visible to the host.
        host_read_barrier(
            gpu,
            cmd,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        commands.end()?;

        let timed = frames.0.max(1);
        let mut times = Vec::with_capacity(timed);
        for i in 0..=timed {
            commands.submit_and_wait()?;
            if i > 0 {
                // The method's cost: the draw plus SSAA's downsample (timestamps 0 to 2).
                if let Some(ms) = queries.read_ms()? {
                    times.push(ms[2]);
                }
            }
        }
        let pipeline_stats = queries.read_stats()?;
        let bytes = readback
            .mapped()
            .ok_or_else(|| EngineError::Options("readback buffer is not mapped".into()))?;
        let radiance = bytes
            .chunks_exact(16)
            .map(|px| {
                std::array::from_fn(|c| {
                    f32::from_ne_bytes([px[4 * c], px[4 * c + 1], px[4 * c + 2], px[4 * c + 3]])
                })
            })
            .collect();
        let gpu_ms = (!times.is_empty()).then(|| {
            let mut sorted = times.clone();
            sorted.sort_by(f64::total_cmp);
            let n = sorted.len();
            let median = if n % 2 == 1 {
                sorted[n / 2]
            } else {
                0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
            };
            Timing {
                median_ms: median,
                min_ms: sorted[0],
                max_ms: sorted[n - 1],
                frames: n,
                samples_ms: times,
            }
        });
        let stats = RenderStats {
            device: gpu.name.clone(),
            driver: gpu.driver.clone(),
            width: w,
            height: h,
            triangles: scene.triangle_count(),
            gpu_ms,
            pipeline: pipeline_stats,
        };
        Ok((
            Frame {
                width: w,
                height: h,
                radiance,
            },
            stats,
        ))
    }
}
