//! A prepared scene uploaded once: every object's vertices in one vertex buffer and its
//! triangles in one index buffer, the draw of each object, and the footprint pipeline's
//! per-triangle records (object space), computed at upload by a compute pass
//! (shaders/triangle_setup.comp) and bound as the scene set (a uniform texel buffer: on
//! llvmpipe a storage-buffer load runs lane by lane, a texel fetch is one gather), with each triangle's neighbours
//! (welded by position, built here on the CPU) for `--edge walk`. Camera, lights and the
//! per-object matrices change per frame and live in the renderer's per-frame buffers.
use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;
use glam::DVec3;

use gpu_allocator::MemoryLocation;

use super::gpu_textures::GpuTextures;
use super::interface::{self, GpuCorners, GpuStorageVertex, GpuTriangle, GpuVertex};
use super::prepare::PreparedScene;
use super::provoking;
use crate::error::{EngineError, Result};
use crate::method::walk;
use crate::scene::mesh::Mesh;
use crate::vk::buffer::{Buffer, BufferView};
use crate::vk::commands::{memory_barrier, Commands};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

/// One object's indexed draw (equal for objects that share a mesh).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    /// Each object's bounding sphere in object space (centre, radius): frustum culling.
    pub(crate) bounds: Vec<(DVec3, f64)>,
    /// Objects not drawn (a live scene's removed or hidden objects: render/live.rs), and how
    /// many.
    pub(crate) hidden: Vec<bool>,
    pub(crate) hidden_count: usize,
    /// The set (set 1) that binds the per-triangle records, and the records' texel views and
    /// buffers, one per chunk (kept alive for it, dropped after it in this order).
    pub(crate) set: DescriptorSet,
    /// How the records are split.
    pub(crate) chunks: RecordChunks,
    _records_views: Vec<BufferView>,
    /// The albedo textures and texture coordinates (bound in `set` too).
    pub(crate) textures: GpuTextures,
    _triangles: Vec<Buffer>,
    pub(crate) scene: Arc<PreparedScene>,
    /// The meshes uploaded: one per distinct mesh (`Arc`) of the scene, however many objects
    /// share it.
    pub mesh_uploads: usize,
    /// CPU milliseconds the upload took: the buffers written, the per-triangle pass
    /// submitted (the upload does not wait for it, nor for frames in flight).
    pub upload_ms: f64,
    /// Of which the per-triangle compute pass's recording and submission.
    pub triangle_setup_ms: f64,
}

impl GpuScene {
    /// Upload `scene`; `setup_pipeline` gives the per-triangle pass's pipeline for the layout
    /// of its descriptor set (the renderer builds it once and keeps it).
    pub(crate) fn upload(
        gpu: &Arc<Gpu>,
        scene: &Arc<PreparedScene>,
        max_chunk: Option<u32>,
        setup_pipeline: &dyn Fn(vk::DescriptorSetLayout) -> Result<Arc<Pipeline>>,
    ) -> Result<GpuScene> {
        let start = std::time::Instant::now();
        let mut streams = Streams::default();
        let (mut draws, mut storage_draws, mut bounds) = (Vec::new(), Vec::new(), Vec::new());
        // A mesh shared by several objects (one `Arc`) is uploaded once: its draws, records
        // and adjacency serve every object that uses it (the records are in object space).
        let mut uploaded: HashMap<*const Mesh, (Draw, Draw)> = HashMap::new();
        for (obj, sphere) in scene.objects.iter().zip(&scene.bounds) {
            let key = Arc::as_ptr(&obj.mesh);
            let (draw, storage) = match uploaded.get(&key) {
                Some(d) => *d,
                None => {
                    let d = streams.add(&obj.mesh, scene.textured());
                    uploaded.insert(key, d);
                    d
                }
            };
            draws.push(draw);
            storage_draws.push(storage);
            bounds.push(*sphere);
        }
        let (vertex, index) = (
            vk::BufferUsageFlags::VERTEX_BUFFER,
            vk::BufferUsageFlags::INDEX_BUFFER,
        );
        let vertices = Buffer::with_data(gpu, "vertices", &streams.vertices, vertex)?;
        let indices = Buffer::with_data(gpu, "indices", &streams.indices, index)?;
        let storage_vertices = Buffer::with_data(
            gpu,
            "storage-stage vertices",
            &streams.storage_vertices,
            vertex,
        )?;
        let storage_indices = Buffer::with_data(
            gpu,
            "storage-stage indices",
            &streams.storage_indices,
            index,
        )?;
        let chunks = RecordChunks::for_device(gpu, streams.corners.len(), max_chunk)?;
        let setup_start = std::time::Instant::now();
        let triangles = triangle_setup(gpu, &streams.corners, chunks, setup_pipeline)?;
        let triangle_setup_ms = setup_start.elapsed().as_secs_f64() * 1e3;
        let views = triangles
            .iter()
            .map(|b| BufferView::new(gpu, b, vk::Format::R32G32B32A32_UINT))
            .collect::<Result<Vec<_>>>()?;
        let textures = GpuTextures::upload(gpu, scene, &streams.vertex_uvs, &streams.triangle_uvs)?;
        let set = interface::scene_set(gpu, &views, &textures)?;
        Ok(GpuScene {
            vertices,
            indices,
            draws,
            storage_vertices,
            storage_indices,
            storage_draws,
            hidden: vec![false; bounds.len()],
            hidden_count: 0,
            bounds,
            set,
            chunks,
            _records_views: views,
            textures,
            _triangles: triangles,
            scene: scene.clone(),
            mesh_uploads: uploaded.len(),
            upload_ms: start.elapsed().as_secs_f64() * 1e3,
            triangle_setup_ms,
        })
    }

    /// The prepared scene it was uploaded from (its camera is the default of every frame).
    pub fn scene(&self) -> &Arc<PreparedScene> {
        &self.scene
    }

    /// How its per-triangle records are split.
    pub fn record_chunks(&self) -> RecordChunks {
        self.chunks
    }

    /// What of the scene changes its pipelines' shaders.
    pub(crate) fn shape(&self) -> super::variant::SceneShape {
        super::variant::SceneShape {
            chunks: self.chunks,
            textured: self.scene.textured(),
        }
    }

    /// The triangles drawn (every object's).
    pub fn triangles(&self) -> usize {
        self.scene.triangle_count()
    }
}

/// What an upload writes, mesh after mesh: the vertices and indices of the interpolated and
/// footprint pipelines' draws, the storage stage's stream (render::provoking), the
/// per-triangle corners of the set-up pass, and in a textured scene the texture coordinates
/// per vertex and per triangle (render/gpu_textures.rs; a mesh without them gets zeros, never
/// read: its objects have no texture).
#[derive(Default)]
struct Streams {
    vertices: Vec<GpuVertex>,
    indices: Vec<u32>,
    corners: Vec<GpuCorners>,
    storage_vertices: Vec<GpuStorageVertex>,
    storage_indices: Vec<u32>,
    vertex_uvs: Vec<[f32; 2]>,
    triangle_uvs: Vec<[f32; 4]>,
}

impl Streams {
    /// Append mesh `m`; its draw and its storage-stage draw.
    fn add(&mut self, m: &Mesh, textured: bool) -> (Draw, Draw) {
        let vertex_offset = self.vertices.len() as i32;
        let first_index = self.indices.len() as u32;
        let first_triangle = self.corners.len() as u32;
        // A neighbour or provoking triangle index into the scene's records (no neighbour and
        // not provoking are both u32::MAX, kept as they are).
        let global = |n: u32| {
            if n == walk::NONE || n == provoking::NONE {
                n
            } else {
                first_triangle + n
            }
        };
        let adjacency = walk::adjacency(&m.positions, &m.indices);
        for (t, a) in m.indices.iter().zip(&adjacency) {
            self.corners.push(GpuCorners {
                p: t.map(|i| m.positions[i as usize].as_vec3().extend(0.0)),
                n: t.map(|i| m.normals[i as usize].as_vec3().extend(0.0)),
                adjacency: [global(a[0]), global(a[1]), global(a[2]), 0],
            });
        }
        if textured {
            let uv = |v: u32| {
                m.texcoords
                    .get(v as usize)
                    .map_or([0.0; 2], |t| t.as_vec2().to_array())
            };
            self.vertex_uvs
                .extend((0..m.positions.len() as u32).map(uv));
            for t in &m.indices {
                let [a, b, c] = t.map(uv);
                self.triangle_uvs.push([a[0], a[1], b[0], b[1]]);
                self.triangle_uvs.push([c[0], c[1], 0.0, 0.0]);
            }
        }
        self.vertices
            .extend(m.positions.iter().zip(&m.normals).map(|(p, n)| GpuVertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
            }));
        self.indices.extend(m.indices.iter().flatten());
        let draw = Draw {
            first_index,
            first_triangle,
            index_count: (m.indices.len() * 3) as u32,
            vertex_offset,
        };
        let stream = provoking::provoking_stream(m.positions.len(), &m.indices);
        let storage = Draw {
            first_index: self.storage_indices.len() as u32,
            first_triangle,
            index_count: (stream.indices.len() * 3) as u32,
            vertex_offset: self.storage_vertices.len() as i32,
        };
        self.storage_vertices
            .extend(
                stream
                    .source
                    .iter()
                    .zip(&stream.triangle)
                    .map(|(&v, &t)| GpuStorageVertex {
                        position: m.positions[v as usize].as_vec3().to_array(),
                        normal: m.normals[v as usize].as_vec3().to_array(),
                        triangle: global(t),
                    }),
            );
        self.storage_indices.extend(stream.indices.iter().flatten());
        (draw, storage)
    }
}

/// How a scene's per-triangle records are split, so that no descriptor range exceeds a device
/// limit. A chunk holds `1 << shift` triangles (a power of two: the shaders find a record's
/// chunk by a shift) in a buffer of its own, read through one uniform texel buffer view
/// (`maxTexelBufferElements`, and one buffer and allocation: `maxBufferSize`,
/// `maxMemoryAllocationSize`); the set-up pass writes a chunk in dispatches of
/// `1 << dispatch_shift` triangles, each through two storage-buffer ranges
/// (`maxStorageBufferRange`). A scene of one chunk compiles the shaders without a define, as a
/// scene always did; more chunks are separate bindings (at most `MAX_RECORD_CHUNKS`) chosen by a
/// branch in include/triangle_data.glsl, which needs no descriptor-indexing feature (llvmpipe
/// has none). `anisophong devices` prints each device's chunk; the split's cost is in
/// docs/benchmarks/large-scenes.md ("Scenes past one descriptor range").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RecordChunks {
    /// Number of chunks (1 to `MAX_RECORD_CHUNKS`).
    pub count: u32,
    /// log2 of the triangles per chunk.
    pub shift: u32,
    /// log2 of the triangles per dispatch of the set-up pass (at most `shift`).
    pub dispatch_shift: u32,
}

/// The most chunks a scene's records may take (the bindings triangle_data.glsl declares; the
/// Vulkan minimum of maxPerStageDescriptorSampledImages is 16).
pub const MAX_RECORD_CHUNKS: u32 = 16;

/// Bytes of one triangle's corners (the set-up pass's input).
const CORNER_BYTES: u64 = std::mem::size_of::<GpuCorners>() as u64;
/// Bytes of one triangle's record.
const RECORD_BYTES: u64 = std::mem::size_of::<GpuTriangle>() as u64;

/// The largest power of two at most `n`, as its log2 (None for 0).
fn floor_log2(n: u64) -> Option<u32> {
    (n > 0).then(|| 63 - n.leading_zeros())
}

impl RecordChunks {
    /// The split for devices with these limits: `max_storage` (bytes of one storage-buffer
    /// range), `max_texels` (of one texel view), `max_buffer` (bytes of one buffer or
    /// allocation); `cap`: at most that many triangles per chunk, written in dispatches of a
    /// quarter of a chunk (tests split small scenes with it). None where not even one record
    /// fits.
    pub fn for_limits(
        triangles: usize,
        max_storage: u64,
        max_texels: u64,
        max_buffer: u64,
        cap: Option<u32>,
    ) -> Option<RecordChunks> {
        let per_range = max_storage / RECORD_BYTES.max(CORNER_BYTES);
        let by_view =
            (max_buffer / RECORD_BYTES).min(max_texels / interface::TRIANGLE_TEXELS as u64);
        let shift = floor_log2(by_view.min(cap.map_or(u64::MAX, u64::from)).min(1 << 31))?;
        // Capped (tests), a chunk is written in four dispatches where it can be, so that a
        // small scene takes both splits.
        let dispatch_cap = cap.map_or(u64::MAX, |_| (1u64 << shift) / 4).max(1);
        let dispatch_shift = floor_log2(per_range.min(dispatch_cap))?.min(shift);
        let count = (triangles.max(1) as u64).div_ceil(1 << shift);
        Some(RecordChunks {
            count: count.min(u32::MAX as u64) as u32,
            shift,
            dispatch_shift,
        })
    }

    /// The split of `triangles` records for `gpu`'s limits (`cap` as in
    /// [`RecordChunks::for_limits`]), refused in one sentence where a chunk cannot hold one
    /// record or the records need more than `MAX_RECORD_CHUNKS` chunks.
    pub fn for_device(gpu: &Gpu, triangles: usize, cap: Option<u32>) -> Result<RecordChunks> {
        let l = &gpu.properties.limits;
        let b = &gpu.buffer_limits;
        let max_buffer = b.max_buffer.min(b.max_allocation);
        let chunks = Self::for_limits(
            triangles,
            l.max_storage_buffer_range as u64,
            l.max_texel_buffer_elements as u64,
            max_buffer,
            cap,
        )
        .ok_or_else(|| {
            EngineError::Scene(format!(
                "'{}' cannot hold one per-triangle record ({RECORD_BYTES} bytes) in a storage \
                 buffer range of {} bytes, a texel buffer of {} texels and a buffer of {} bytes",
                gpu.name, l.max_storage_buffer_range, l.max_texel_buffer_elements, max_buffer
            ))
        })?;
        let most = MAX_RECORD_CHUNKS.min(l.max_per_stage_descriptor_sampled_images);
        if chunks.count > most {
            return Err(EngineError::option(format!(
                "the scene's {triangles} triangles need {} chunks of per-triangle records \
                 ({} triangles each, by the limits of '{}'), more than the {most} the engine \
                 binds; use fewer triangles or {{max_subdiv}} 0",
                chunks.count,
                chunks.per_chunk(),
                gpu.name
            )));
        }
        Ok(chunks)
    }

    /// Triangles per chunk.
    pub fn per_chunk(&self) -> usize {
        1 << self.shift
    }
}

/// Run shaders/triangle_setup.comp over every triangle's corners, chunk by chunk, each in
/// dispatches whose storage ranges fit the device's; returns the records, a buffer per chunk.
fn triangle_setup(
    gpu: &Arc<Gpu>,
    corners: &[GpuCorners],
    chunks: RecordChunks,
    setup_pipeline: &dyn Fn(vk::DescriptorSetLayout) -> Result<Arc<Pipeline>>,
) -> Result<Vec<Buffer>> {
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let empty = [GpuCorners::default()];
    let parts: Vec<&[GpuCorners]> = if corners.is_empty() {
        // An empty scene still binds one record.
        vec![&empty]
    } else {
        corners.chunks(chunks.per_chunk()).collect()
    };
    let per_dispatch = 1usize << chunks.dispatch_shift;
    let mut inputs = Vec::with_capacity(parts.len());
    let mut records = Vec::with_capacity(parts.len());
    // (set, triangles) of every dispatch.
    let mut dispatches = Vec::new();
    for part in &parts {
        let input = Buffer::with_data(gpu, "triangle corners", part, storage)?;
        let output = Buffer::new(
            gpu,
            "triangle records",
            part.len() as u64 * RECORD_BYTES,
            storage | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
            MemoryLocation::GpuOnly,
        )?;
        for first in (0..part.len()).step_by(per_dispatch) {
            let n = per_dispatch.min(part.len() - first) as u64;
            // The offsets are multiples of 2^dispatch_shift (at least 2^18) records, far
            // beyond any minStorageBufferOffsetAlignment (at most 256 bytes).
            let ranges = [
                (&input, first as u64 * CORNER_BYTES, n * CORNER_BYTES),
                (&output, first as u64 * RECORD_BYTES, n * RECORD_BYTES),
            ];
            let set = DescriptorSet::storage_ranges(gpu, &ranges)?;
            let count = if corners.is_empty() { 0 } else { n as u32 };
            dispatches.push((set, count));
        }
        inputs.push(input);
        records.push(output);
    }
    let pipeline = setup_pipeline(dispatches[0].0.layout)?;
    let commands = Commands::new(gpu, "triangle setup")?;
    commands.begin()?;
    let cmd = commands.cmd;
    for (set, n) in &dispatches {
        pipeline.dispatch(
            cmd,
            (&[set.set], &[]),
            &n.to_ne_bytes(),
            [n.div_ceil(64).max(1), 1, 1],
        );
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
    // Not waited for: a frame in flight goes on, and the draws that read the records are
    // submitted after this on the one queue (the barrier above orders them). The commands,
    // the corners and their sets are dropped here; the device destroys them once the pass
    // has run (deferred deletion).
    commands.submit()?;
    drop(dispatches);
    drop(inputs);
    drop(commands);
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_chunks_fit_every_limit_as_powers_of_two() {
        let split = |t, storage, texels, buffer, cap| {
            RecordChunks::for_limits(t, storage, texels, buffer, cap)
                .map(|c| (c.count, c.shift, c.dispatch_shift))
        };
        // llvmpipe: a 128 MiB storage range, 2^27 texels, 2 GiB allocations: chunks of 2^22
        // (6,391,320 records of 336 bytes fit 2 GiB), dispatches of 2^18 (399,457 fit the
        // range); the 2M-triangle grid is one chunk, 5M two.
        assert_eq!(
            split(2_097_152, 1 << 27, 1 << 27, 1 << 31, None),
            Some((1, 22, 18))
        );
        assert_eq!(
            split(5_000_000, 1 << 27, 1 << 27, 1 << 31, None),
            Some((2, 22, 18))
        );
        // The Vulkan minimum texel count (65,536): 3,120 records, chunks of 2^11 and the
        // dispatches no larger than a chunk.
        assert_eq!(
            split(10_000, 1 << 27, 65_536, 1 << 31, None),
            Some((5, 11, 11))
        );
        // A cap (the tests' small chunks) binds where it is lower; an empty scene is one chunk.
        assert_eq!(
            split(200, 1 << 27, 1 << 27, 1 << 31, Some(100)),
            Some((4, 6, 4))
        );
        assert_eq!(split(0, 1 << 27, 1 << 27, 1 << 31, None), Some((1, 22, 18)));
        // Not one record fits a view, or a storage range: no split.
        let per = interface::TRIANGLE_TEXELS as u64;
        assert_eq!(split(1, 1 << 27, per - 1, 1 << 31, None), None);
        assert_eq!(split(1, RECORD_BYTES - 1, 1 << 27, 1 << 31, None), None);
        assert_eq!(split(1, 1 << 27, 1 << 27, RECORD_BYTES - 1, None), None);
    }
}
