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
use crate::vk::commands::{image_barrier, Commands};
use crate::vk::descriptors::FrameDescriptors;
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

/// GPU time of the draw pass over the timed frames.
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
    /// GPU time of the draw pass; `None` where the device has no timestamps.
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
    ]
}

fn pipeline_desc(o: &ShadingOptions) -> PipelineDesc {
    let gouraud = (o.mode == Mode::Gouraud) as u32;
    if o.uses_footprint_pipeline() {
        PipelineDesc {
            name: format!("{} footprint pipeline", o.mode),
            vertex: StageDesc {
                shader: "mesh.vert",
                constants: vec![0],
            },
            geometry: Some(StageDesc {
                shader: "enlarged_triangle.geom",
                constants: vec![],
            }),
            fragment: StageDesc {
                shader: "anisotropic.frag",
                constants: footprint_constants(o),
            },
            color_format: COLOR_FORMAT,
            depth_format: DEPTH_FORMAT,
        }
    } else {
        PipelineDesc {
            name: format!("{} pipeline", o.mode),
            vertex: StageDesc {
                shader: "mesh.vert",
                constants: vec![gouraud],
            },
            geometry: None,
            fragment: StageDesc {
                shader: "interpolated.frag",
                constants: vec![1 - gouraud],
            },
            color_format: COLOR_FORMAT,
            depth_format: DEPTH_FORMAT,
        }
    }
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
        if scene.width > max || scene.height > max {
            return Err(EngineError::Options(format!(
                "image size {}x{} exceeds the device limit of {max} pixels per side on '{}'",
                scene.width, scene.height, self.gpu.name
            )));
        }
        if o.uses_footprint_pipeline() && !self.gpu.features.geometry_shader {
            return Err(EngineError::MissingFeature {
                device: self.gpu.name.clone(),
                feature: "geometry shaders",
                needed_by: format!("mode {} with {} normals", o.mode, o.normals),
            });
        }
        let vertices: usize = scene.objects.iter().map(|o| o.mesh.positions.len()).sum();
        let bytes = vertices as u64 * 24 + scene.triangle_count() as u64 * 12;
        let heap = self.largest_device_heap();
        if bytes > heap / 2 {
            return Err(EngineError::Options(format!(
                "the scene's meshes need {} MiB, more than half of the largest memory heap ({} MiB) of '{}'",
                bytes >> 20, heap >> 20, self.gpu.name
            )));
        }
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
        let frame_buf = Buffer::with_data(
            gpu,
            "frame",
            &[gpu_data::frame(scene)],
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        )?;
        let object_buf = Buffer::with_data(
            gpu,
            "objects",
            &gpu_data::objects(scene),
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;
        let descriptors = FrameDescriptors::new(gpu, &frame_buf, &object_buf)?;
        let pipeline = Pipeline::new(gpu, &pipeline_desc(o), descriptors.layout)?;

        let color = Image::new(
            gpu,
            "radiance target",
            ImageDesc::color_target(w, h, COLOR_FORMAT),
        )?;
        let depth = Image::new(gpu, "depth target", ImageDesc::depth_target(w, h))?;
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
        image_barrier(
            gpu,
            cmd,
            color.raw,
            vk::ImageAspectFlags::COLOR,
            (
                vk::PipelineStageFlags2::TOP_OF_PIPE,
                vk::AccessFlags2::NONE,
                vk::ImageLayout::UNDEFINED,
            ),
            (
                vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            ),
        );
        image_barrier(
            gpu,
            cmd,
            depth.raw,
            vk::ImageAspectFlags::DEPTH,
            (
                vk::PipelineStageFlags2::TOP_OF_PIPE,
                vk::AccessFlags2::NONE,
                vk::ImageLayout::UNDEFINED,
            ),
            (
                vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                    | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            ),
        );
        queries.timestamp(cmd, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        queries.begin_stats(cmd);
        gpu.begin_label(cmd, &format!("draw ({})", o.mode));
        let color_att = [vk::RenderingAttachmentInfo::default()
            .image_view(color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue { float32: [0.0; 4] },
            })];
        let depth_att = vk::RenderingAttachmentInfo::default()
            .image_view(depth.view)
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
                width: w,
                height: h,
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
            _pad: 0,
        };
        // SAFETY: `cmd` is recording; every handle used below is alive until the fence wait at
        // the end of this function; attachments are in the layouts the barriers above set.
        unsafe {
            d.cmd_begin_rendering(cmd, &rendering);
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
            d.cmd_set_viewport(
                cmd,
                0,
                &[vk::Viewport {
                    x: 0.0,
                    y: 0.0,
                    width: w as f32,
                    height: h as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                }],
            );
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
        image_barrier(
            gpu,
            cmd,
            color.raw,
            vk::ImageAspectFlags::COLOR,
            (
                vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            ),
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            ),
        );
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
                color.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback.raw,
                &region,
            )
        };
        gpu.end_label(cmd);
        queries.timestamp(cmd, 3, vk::PipelineStageFlags2::ALL_COMMANDS);
        // Make the copy visible to the host.
        let host = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        // SAFETY: `cmd` is recording.
        unsafe {
            d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&host))
        };
        commands.end()?;

        let timed = frames.0.max(1);
        let mut times = Vec::with_capacity(timed);
        for i in 0..=timed {
            commands.submit_and_wait()?;
            if i > 0 {
                if let Some(ms) = queries.read_ms()? {
                    times.push(ms[0]);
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
