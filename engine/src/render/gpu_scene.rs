//! A prepared scene uploaded once: every object's vertices in one vertex buffer and its
//! triangles in one index buffer, and the draw of each object. Camera, lights and the
//! per-object matrices change per frame and live in the renderer's per-frame buffers.
use std::sync::Arc;

use ash::vk;

use super::interface::GpuVertex;
use super::prepare::PreparedScene;
use crate::error::Result;
use crate::vk::buffer::Buffer;
use crate::vk::device::Gpu;

/// One object's indexed draw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Draw {
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
}

/// A scene on the GPU. It must outlive every command buffer that draws it (the renderer's
/// own renders wait for their frames before returning).
pub struct GpuScene {
    pub(crate) vertices: Buffer,
    pub(crate) indices: Buffer,
    pub(crate) draws: Vec<Draw>,
    scene: Arc<PreparedScene>,
    /// CPU milliseconds the upload took.
    pub upload_ms: f64,
}

impl GpuScene {
    pub(crate) fn upload(gpu: &Arc<Gpu>, scene: &Arc<PreparedScene>) -> Result<GpuScene> {
        let start = std::time::Instant::now();
        let mut vertices = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut draws = Vec::new();
        for obj in &scene.objects {
            let m = &obj.mesh;
            let vertex_offset = vertices.len() as i32;
            let first_index = indices.len() as u32;
            vertices.extend(m.positions.iter().zip(&m.normals).map(|(p, n)| GpuVertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
            }));
            indices.extend(m.indices.iter().flatten());
            draws.push(Draw {
                first_index,
                index_count: (m.indices.len() * 3) as u32,
                vertex_offset,
            });
        }
        let vertices = Buffer::with_data(
            gpu,
            "vertices",
            &vertices,
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        let indices =
            Buffer::with_data(gpu, "indices", &indices, vk::BufferUsageFlags::INDEX_BUFFER)?;
        Ok(GpuScene {
            vertices,
            indices,
            draws,
            scene: scene.clone(),
            upload_ms: start.elapsed().as_secs_f64() * 1e3,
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
