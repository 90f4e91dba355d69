//! A prepared scene uploaded once: every object's vertices in one vertex buffer and its
//! triangles in one index buffer, the draw of each object, and the footprint pipeline's
//! per-triangle records (object space), computed at upload by a compute pass
//! (shaders/triangle_setup.comp) and bound as the scene set (a uniform texel buffer: on
//! llvmpipe a storage-buffer load runs lane by lane, a texel fetch is one gather), with each triangle's neighbours
//! (welded by position, built here on the CPU) for `--edge walk`. Camera, lights and the
//! per-object matrices change per frame and live in the renderer's per-frame buffers.
use std::sync::Arc;

use ash::vk;

use gpu_allocator::MemoryLocation;

use super::interface::{self, GpuCorners, GpuStorageVertex, GpuTriangle, GpuVertex};
use super::prepare::PreparedScene;
use super::provoking;
use crate::error::{EngineError, Result};
use crate::method::walk;
use crate::vk::buffer::{Buffer, BufferView};
use crate::vk::commands::{memory_barrier, Commands};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

/// One object's indexed draw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Draw {
    pub first_index: u32,
    /// The object's first triangle in the per-triangle records.
    pub first_triangle: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
}

/// A scene on the GPU. It must outlive every command buffer that draws it (the renderer's
/// own renders wait for their frames before returning).
pub struct GpuScene {
    pub(crate) vertices: Buffer,
    pub(crate) indices: Buffer,
    pub(crate) draws: Vec<Draw>,
    /// The storage stage's stream (render::provoking): every triangle starts with its own
    /// vertex, which carries the triangle's index; with its draws.
    pub(crate) storage_vertices: Buffer,
    pub(crate) storage_indices: Buffer,
    pub(crate) storage_draws: Vec<Draw>,
    /// The set (set 1) that binds the per-triangle records, and the records' texel view and
    /// buffer (kept alive for it, dropped after it in this order).
    pub(crate) set: DescriptorSet,
    _records_view: BufferView,
    _triangles: Buffer,
    scene: Arc<PreparedScene>,
    /// CPU milliseconds the upload took, the per-triangle pass included.
    pub upload_ms: f64,
    /// Of which the per-triangle compute pass (recorded, submitted and waited for).
    pub triangle_setup_ms: f64,
}

impl GpuScene {
    /// Upload `scene`; `setup_pipeline` gives the per-triangle pass's pipeline for the layout
    /// of its descriptor set (the renderer builds it once and keeps it).
    pub(crate) fn upload(
        gpu: &Arc<Gpu>,
        scene: &Arc<PreparedScene>,
        setup_pipeline: &dyn Fn(vk::DescriptorSetLayout) -> Result<Arc<Pipeline>>,
    ) -> Result<GpuScene> {
        let start = std::time::Instant::now();
        let mut vertices = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut corners = Vec::new();
        let mut draws = Vec::new();
        let mut storage_vertices = Vec::new();
        let mut storage_indices: Vec<u32> = Vec::new();
        let mut storage_draws = Vec::new();
        for obj in &scene.objects {
            let m = &obj.mesh;
            let vertex_offset = vertices.len() as i32;
            let first_index = indices.len() as u32;
            let first_triangle = corners.len() as u32;
            let adjacency = walk::adjacency(&m.positions, &m.indices);
            for (t, a) in m.indices.iter().zip(&adjacency) {
                let global = |n: u32| {
                    if n == walk::NONE {
                        n
                    } else {
                        first_triangle + n
                    }
                };
                corners.push(GpuCorners {
                    p: t.map(|i| m.positions[i as usize].as_vec3().extend(0.0)),
                    n: t.map(|i| m.normals[i as usize].as_vec3().extend(0.0)),
                    adjacency: [global(a[0]), global(a[1]), global(a[2]), 0],
                });
            }
            vertices.extend(m.positions.iter().zip(&m.normals).map(|(p, n)| GpuVertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
            }));
            indices.extend(m.indices.iter().flatten());
            draws.push(Draw {
                first_index,
                first_triangle,
                index_count: (m.indices.len() * 3) as u32,
                vertex_offset,
            });
            let stream = provoking::provoking_stream(m.positions.len(), &m.indices);
            storage_draws.push(Draw {
                first_index: storage_indices.len() as u32,
                first_triangle,
                index_count: (stream.indices.len() * 3) as u32,
                vertex_offset: storage_vertices.len() as i32,
            });
            storage_vertices.extend(stream.source.iter().zip(&stream.triangle).map(|(&v, &t)| {
                GpuStorageVertex {
                    position: m.positions[v as usize].as_vec3().to_array(),
                    normal: m.normals[v as usize].as_vec3().to_array(),
                    triangle: if t == provoking::NONE {
                        t
                    } else {
                        first_triangle + t
                    },
                }
            }));
            storage_indices.extend(stream.indices.iter().flatten());
        }
        let vertices = Buffer::with_data(
            gpu,
            "vertices",
            &vertices,
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        let indices =
            Buffer::with_data(gpu, "indices", &indices, vk::BufferUsageFlags::INDEX_BUFFER)?;
        let storage_vertices = Buffer::with_data(
            gpu,
            "storage-stage vertices",
            &storage_vertices,
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        let storage_indices = Buffer::with_data(
            gpu,
            "storage-stage indices",
            &storage_indices,
            vk::BufferUsageFlags::INDEX_BUFFER,
        )?;
        records_fit(
            corners.len(),
            gpu.properties.limits.max_texel_buffer_elements,
        )?;
        let setup_start = std::time::Instant::now();
        let triangles = triangle_setup(gpu, &corners, setup_pipeline)?;
        let triangle_setup_ms = setup_start.elapsed().as_secs_f64() * 1e3;
        let view = BufferView::new(gpu, &triangles, vk::Format::R32G32B32A32_UINT)?;
        let set = interface::scene_set(gpu, &view)?;
        Ok(GpuScene {
            vertices,
            indices,
            draws,
            storage_vertices,
            storage_indices,
            storage_draws,
            set,
            _records_view: view,
            _triangles: triangles,
            scene: scene.clone(),
            upload_ms: start.elapsed().as_secs_f64() * 1e3,
            triangle_setup_ms,
        })
    }

    /// The prepared scene it was uploaded from (its camera is the default of every frame).
    pub fn scene(&self) -> &Arc<PreparedScene> {
        &self.scene
    }

    pub fn triangles(&self) -> usize {
        self.scene.triangle_count()
    }
}

/// Whether `triangles` records fit one texel buffer of at most `limit` texels (the device's
/// maxTexelBufferElements: 134,217,728 on llvmpipe, 6.4 million triangles at 21 texels each;
/// the Vulkan minimum 65,536 would be 3,120). The sentence names both numbers and what to do.
fn records_fit(triangles: usize, limit: u32) -> Result<()> {
    let texels = triangles.max(1) as u64 * interface::TRIANGLE_TEXELS as u64;
    if texels > limit as u64 {
        return Err(EngineError::Scene(format!(
            "the scene's {triangles} triangles (after subdivision) need {texels} texels of \
             per-triangle records, more than this device's maxTexelBufferElements ({limit}); \
             use fewer triangles or --max-subdiv 0"
        )));
    }
    Ok(())
}

/// Run shaders/triangle_setup.comp over every triangle's corners; returns the records.
fn triangle_setup(
    gpu: &Arc<Gpu>,
    corners: &[GpuCorners],
    setup_pipeline: &dyn Fn(vk::DescriptorSetLayout) -> Result<Arc<Pipeline>>,
) -> Result<Buffer> {
    let count = corners.len().max(1);
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let input = if corners.is_empty() {
        Buffer::with_data(gpu, "triangle corners", &[GpuCorners::default()], storage)?
    } else {
        Buffer::with_data(gpu, "triangle corners", corners, storage)?
    };
    let records = Buffer::new(
        gpu,
        "triangle records",
        (count * std::mem::size_of::<GpuTriangle>()) as u64,
        storage | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        MemoryLocation::GpuOnly,
    )?;
    let set = DescriptorSet::storage_buffers(gpu, 0, &[&input, &records])?;
    let pipeline = setup_pipeline(set.layout)?;
    let commands = Commands::new(gpu, "triangle setup")?;
    commands.begin()?;
    let cmd = commands.cmd;
    pipeline.bind_compute(cmd, set.set);
    let n = corners.len() as u32;
    // SAFETY: `cmd` is recording; the pipeline, the set and its buffers live until the fence
    // wait below.
    unsafe {
        gpu.device.cmd_push_constants(
            cmd,
            pipeline.layout,
            vk::ShaderStageFlags::COMPUTE,
            0,
            &n.to_ne_bytes(),
        );
        gpu.device.cmd_dispatch(cmd, n.div_ceil(64).max(1), 1, 1);
    }
    // The draws that read the records are submitted later on the same queue: the barrier's
    // second scope covers them.
    let mut readers = vk::PipelineStageFlags2::FRAGMENT_SHADER;
    if gpu.features.geometry_shader {
        readers |= vk::PipelineStageFlags2::GEOMETRY_SHADER;
    }
    memory_barrier(
        gpu,
        cmd,
        (
            vk::PipelineStageFlags2::COMPUTE_SHADER,
            vk::AccessFlags2::SHADER_STORAGE_WRITE,
        ),
        (readers, vk::AccessFlags2::SHADER_SAMPLED_READ),
    );
    commands.end()?;
    commands.submit_and_wait()?;
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_beyond_the_texel_limit_are_refused_in_one_sentence() {
        let per = interface::TRIANGLE_TEXELS as u32;
        let most = (65_536 / per) as usize;
        assert!(records_fit(most, 65_536).is_ok());
        let e = records_fit(most + 1, 65_536).unwrap_err().to_string();
        assert!(
            e.contains(&format!("{} triangles", most + 1)) && e.contains("(65536)"),
            "{e}"
        );
        // An empty scene still binds one record.
        assert!(records_fit(0, per).is_ok());
        assert!(records_fit(0, per - 1).is_err());
    }
}
