//! The checks a render passes before any GPU work: sizes against the device's limits, the
//! features a technique needs, the split of the per-triangle records, and memory against the
//! largest heap.
use ash::vk;

use super::prepare::PreparedScene;
use super::{interface, RecordChunks, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::vk::device::Gpu;

/// A render needs at most `bytes` of device memory (an upper bound: `upload_bytes`,
/// `texture_bytes` and the targets): refuse it, before any GPU work, when that is more than
/// the largest heap (`heap` bytes) of `device` holds. Descriptor limits never refuse a scene: its records are split
/// (`RecordChunks`).
pub fn check_memory(bytes: u64, heap: u64, device: &str) -> Result<()> {
    if bytes > heap {
        return Err(EngineError::options(format!(
            "the scene's meshes, textures and render targets need up to {} MiB, more than the \
             largest memory heap ({} MiB) of '{device}' holds",
            bytes >> 20,
            heap >> 20
        )));
    }
    Ok(())
}

/// An upper bound of the device memory an upload of `vertices` and `triangles` takes: the
/// vertex and index buffers, the storage stage's stream (at most three 28-byte vertices and
/// 12 bytes of indices per triangle), the set-up pass's corners (freed after it) and the
/// per-triangle records.
pub fn upload_bytes(vertices: u64, triangles: u64) -> u64 {
    let per_vertex = std::mem::size_of::<interface::GpuVertex>() as u64;
    let per_triangle = 12
        + 3 * std::mem::size_of::<interface::GpuStorageVertex>() as u64
        + 12
        + std::mem::size_of::<interface::GpuCorners>() as u64
        + std::mem::size_of::<interface::GpuTriangle>() as u64;
    vertices * per_vertex + triangles * per_triangle
}

/// An upper bound of the device memory a scene's textures take (render/gpu_textures.rs): the
/// array of every layer (one size: `prepare` scaled them), its mip chain (at most a third
/// more) and its staging copy (freed after the upload), the texture coordinates per vertex (8
/// bytes) and per triangle (32 bytes); 0 for an untextured scene.
pub fn texture_bytes(scene: &PreparedScene, vertices: usize, triangles: usize) -> u64 {
    let Some(first) = scene.textures.first() else {
        return 0;
    };
    let (w, h) = (first.width() as u64, first.height() as u64);
    let layers = (scene.textures.len() as u64).max(2);
    let array = w * h * 4 * layers * 4 / 3;
    2 * array + 8 * vertices as u64 + 32 * triangles as u64
}

/// A scene prepared for options `o`: a technique that reads the enlarged field draws the meshes after
/// the subdivision pre-pass of at least its depth (else it would draw, silently, the
/// triangles whose enlarged normals the pre-pass splits); and no more lights than the shaders'
/// light array holds (a scene changed in code after its checks).
pub fn check_prepared(scene: &PreparedScene, o: &crate::options::ShadingOptions) -> Result<()> {
    if o.subdivides() && !scene.subdivision.is_some_and(|d| d >= o.max_subdiv) {
        return Err(EngineError::options(format!(
            "the scene was prepared {}, but mode {} with these options reads the enlarged \
             normal field after the subdivision pre-pass of depth {}: prepare it with the \
             options it is drawn with",
            match scene.subdivision {
                None => "without the subdivision pre-pass".to_string(),
                Some(d) => format!("with the subdivision pre-pass of depth {d}"),
            },
            o.mode,
            o.max_subdiv
        )));
    }
    if scene.lights.len() > crate::scene::MAX_LIGHTS {
        return Err(EngineError::options(format!(
            "the scene has {} lights; the shaders hold at most {} (scene::MAX_LIGHTS)",
            scene.lights.len(),
            crate::scene::MAX_LIGHTS
        )));
    }
    Ok(())
}

/// The size of the device's largest memory heap.
pub(crate) fn largest_device_heap(gpu: &Gpu) -> u64 {
    // SAFETY: plain query on a live physical device.
    let mem = unsafe {
        gpu.instance
            .raw
            .get_physical_device_memory_properties(gpu.physical)
    };
    mem.memory_heaps[..mem.memory_heap_count as usize]
        .iter()
        .map(|h| h.size)
        .max()
        .unwrap_or(0)
}

impl Renderer {
    /// Check sizes and features before any GPU work, and that `scene` was prepared for `t`;
    /// and that its upload fits: the split of its records and the memory it and the targets
    /// take.
    pub fn check(&self, scene: &PreparedScene, t: &Technique) -> Result<()> {
        let (rw, rh) = self.check_technique(scene, t)?;
        // What is uploaded: each distinct mesh once.
        let meshes = scene.distinct_meshes();
        let triangles: usize = meshes.iter().map(|m| m.triangle_count()).sum();
        RecordChunks::for_device(&self.gpu, triangles, self.desc.max_records_per_chunk)?;
        // The texture array's limits (its size, its layers, the triangles' coordinates).
        if scene.textured() {
            let given: Vec<&crate::scene::texture::Texture> =
                scene.textures.iter().map(|t| t.as_ref()).collect();
            let uv_texels = triangles * super::gpu_textures::UV_TEXELS;
            super::gpu_textures::check_limits(&self.gpu.properties.limits, &given, uv_texels)?;
        }
        let vertices: usize = meshes.iter().map(|m| m.positions.len()).sum();
        let mesh_bytes = upload_bytes(vertices as u64, triangles as u64);
        let samples = t.samples.as_raw() as u64;
        let mut target_bytes = rw * rh * (16 + 4) * samples;
        if let Some(size) = self.wavefront_size(t) {
            // The wavefront passes' buffers: a band of rows of each.
            let rows = size.band_rows((rw as u32, rh as u32), &self.gpu.properties.limits)?;
            let per_pixel: u64 = size.bytes_per_pixel().iter().sum();
            target_bytes += rows as u64 * rw * per_pixel;
        }
        check_memory(
            mesh_bytes + target_bytes + texture_bytes(scene, vertices, triangles),
            self.largest_heap,
            &self.gpu.name,
        )
    }

    /// The part of [`Renderer::check`] a scene already uploaded still needs before each draw
    /// with `t`: its preparation, the size at `t`'s scale and the features `t` uses. Returns
    /// that size.
    pub(crate) fn check_technique(
        &self,
        scene: &PreparedScene,
        t: &Technique,
    ) -> Result<(u64, u64)> {
        check_prepared(scene, t.options())?;
        let limits = &self.gpu.properties.limits;
        let max = limits
            .max_image_dimension2_d
            .min(limits.max_framebuffer_width)
            .min(limits.max_framebuffer_height);
        let scale = t.scale as u64;
        let (rw, rh) = (scene.width as u64 * scale, scene.height as u64 * scale);
        if rw > max as u64 || rh > max as u64 {
            return Err(EngineError::options(format!(
                "render size {rw}x{rh} exceeds the device limit of {max} pixels per side on '{}'",
                self.gpu.name
            )));
        }
        if t.uses_geometry_stage() && !self.gpu.features.geometry_shader {
            return Err(EngineError::MissingFeature {
                device: self.gpu.name.clone(),
                feature: "geometry shaders",
                needed_by: format!("mode {} with {} normals", t.mode(), t.normals()),
            });
        }
        if !self.gpu.features.fragment_stores && self.desc.instrumentation.count_fragments {
            return Err(EngineError::MissingFeature {
                device: self.gpu.name.clone(),
                feature: "fragment stores and atomics",
                needed_by: "the fragment counter (Instrumentation::count_fragments)".into(),
            });
        }
        if t.sample_shading() {
            let both =
                limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
            if !both.contains(t.samples) || !self.gpu.features.sample_rate_shading {
                return Err(EngineError::MissingFeature {
                    device: self.gpu.name.clone(),
                    feature: "4x MSAA with sample-rate shading",
                    needed_by: "mode sample-shading".into(),
                });
            }
        } else if t.visibility_samples != vk::SampleCountFlags::TYPE_1 {
            // The deferred candidate walk's visibility samples: integer ids rasterised at N
            // samples with depth, read back by texelFetch at the standard locations the twin
            // casts its rays through.
            let n = t.visibility_samples;
            let all = limits.framebuffer_color_sample_counts
                & limits.framebuffer_depth_sample_counts
                & limits.sampled_image_integer_sample_counts;
            if !all.contains(n) || limits.standard_sample_locations == vk::FALSE {
                return Err(EngineError::MissingFeature {
                    device: self.gpu.name.clone(),
                    feature: "integer multisampled images at the standard sample locations",
                    needed_by: format!(
                        "msaa {} with the deferred candidate walk (its visibility samples)",
                        n.as_raw()
                    ),
                });
            }
        } else if t.samples != vk::SampleCountFlags::TYPE_1 {
            let both =
                limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
            if !both.contains(t.samples) {
                let offered: Vec<String> = crate::options::MSAA_COUNTS
                    .iter()
                    .filter(|&&n| both.contains(vk::SampleCountFlags::from_raw(n)))
                    .map(|n| n.to_string())
                    .collect();
                return Err(EngineError::option(format!(
                    "{{msaa}} {} is not supported by '{}' for colour and depth together; it \
                     supports {}",
                    t.samples.as_raw(),
                    self.gpu.name,
                    offered.join(", ")
                )));
            }
        }
        Ok((rw, rh))
    }
}
