//! The scene's albedo textures on the GPU (issue 27): one 2D array image of sRGB RGBA8 texels
//! with the mip chains built at load (scene/texture.rs), a layer per distinct texture, and the
//! texture coordinates twice: per vertex for the interpolated pipelines (a second vertex
//! buffer) and per triangle for the footprint pipeline and the deferred shading pass (a
//! uniform texel buffer, two RGBA32F texels per triangle: (uA, vA, uB, vB), (uC, vC, 0, 0),
//! read by include/texture.glsl at a sample's coordinates on whatever triangle it is shaded
//! on, walks included). Bound in the scene set (render/interface.rs, scene_set) at
//! [`UV_BINDING`], [`TRILINEAR_BINDING`] and [`ANISOTROPIC_BINDING`].
//!
//! All layers of an array have one size: a scene's textures are scaled (bilinear, in linear
//! light) to the largest width and height among them when it is prepared
//! (render/prepare.rs), so the truth and the CPU twin read the same texels (one texture, the
//! usual case, is as loaded). An untextured scene binds a 1 x 1 white layer and one empty
//! record, which its shaders (compiled without TEXTURED) never read.
use std::sync::Arc;

use ash::vk;

use super::prepare::PreparedScene;
use crate::error::{EngineError, Result};
use crate::scene::texture::{Level, Texture};
use crate::vk::buffer::{Buffer, BufferView};
use crate::vk::commands::Commands;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};
use crate::vk::sampler::Sampler;

/// The scene set's binding of the per-triangle texture coordinates.
pub const UV_BINDING: u32 = 16;
/// The scene set's binding of the texture array with the trilinear sampler.
pub const TRILINEAR_BINDING: u32 = 17;
/// The scene set's binding of the texture array with the anisotropic sampler (the trilinear
/// one where the device has no anisotropic filtering).
pub const ANISOTROPIC_BINDING: u32 = 18;

/// The anisotropy asked for (`--texture-filter anisotropic`): 16, the usual top setting, or
/// the device's limit where that is lower.
pub const MAX_ANISOTROPY: f32 = 16.0;

/// Texels per triangle in the per-triangle texture coordinates.
pub const UV_TEXELS: usize = 2;

/// A scene's textures and texture coordinates on the GPU.
pub struct GpuTextures {
    /// The texture array (its view: every level and layer).
    pub(crate) image: Image,
    pub(crate) trilinear: Sampler,
    pub(crate) anisotropic: Sampler,
    /// The anisotropy of `anisotropic` (1: the device has none).
    pub anisotropy: f32,
    /// The per-triangle texture coordinates and their texel view (dropped before it).
    pub(crate) uv_view: BufferView,
    _uv_records: Buffer,
    /// The per-vertex texture coordinates (vertex buffer binding 1), where the scene is
    /// textured.
    pub(crate) vertex_uvs: Option<Buffer>,
    /// Layers and their size.
    pub layers: u32,
    /// Level 0's size of every layer.
    pub size: (u32, u32),
    /// Mip levels.
    pub levels: u32,
}

impl GpuTextures {
    /// What the stats say of it (None for an untextured scene's one white layer).
    pub fn stats(&self, textured: bool) -> Option<super::stats::TextureStats> {
        textured.then_some(super::stats::TextureStats {
            layers: self.layers,
            width: self.size.0,
            height: self.size.1,
            levels: self.levels,
            anisotropy: self.anisotropy,
        })
    }

    /// Upload `scene`'s textures with the texture coordinates gathered by the scene upload:
    /// `vertex_uvs` parallel to its vertex buffer, `triangle_uvs` parallel to its records.
    pub(crate) fn upload(
        gpu: &Arc<Gpu>,
        scene: &PreparedScene,
        vertex_uvs: &[[f32; 2]],
        triangle_uvs: &[[f32; 4]],
    ) -> Result<GpuTextures> {
        let limits = &gpu.properties.limits;
        let white = Texture::with_mips(
            "white".into(),
            Level {
                width: 1,
                height: 1,
                texels: vec![[255; 4]],
            },
        );
        let given: Vec<&Texture> = if scene.textured() {
            scene.textures.iter().map(|t| t.as_ref()).collect()
        } else {
            vec![&white]
        };
        // One size (prepare scaled the textures to it).
        let (width, height) = (given[0].width(), given[0].height());
        if given
            .iter()
            .any(|t| (t.width(), t.height()) != (width, height))
        {
            return Err(EngineError::Internal(
                "the scene's textures were not scaled to one size when it was prepared".into(),
            ));
        }
        if width.max(height) > limits.max_image_dimension2_d {
            return Err(EngineError::Scene(format!(
                "the texture '{}' is {width} x {height} texels, more than this device's \
                 maxImageDimension2D of {}",
                given[0].name, limits.max_image_dimension2_d
            )));
        }
        let layers = given.len() as u32;
        if layers > limits.max_image_array_layers {
            return Err(EngineError::Scene(format!(
                "the scene has {layers} textures, more than this device's maxImageArrayLayers \
                 of {}",
                limits.max_image_array_layers
            )));
        }
        let texel_limit = limits.max_texel_buffer_elements as usize;
        if scene.textured() && triangle_uvs.len() > texel_limit {
            return Err(EngineError::Scene(format!(
                "the scene's {} triangles need {} texels of texture coordinates, more than \
                 this device's maxTexelBufferElements of {texel_limit}",
                triangle_uvs.len() / UV_TEXELS,
                triangle_uvs.len()
            )));
        }
        let levels = given[0].levels.len() as u32;
        // Every level of every layer, tightly packed, in the copy's order (layer, level).
        let mut bytes: Vec<u8> = Vec::new();
        let mut regions = Vec::new();
        for (layer, t) in given.iter().enumerate() {
            for (level, l) in t.levels.iter().enumerate() {
                regions.push(vk::BufferImageCopy {
                    buffer_offset: bytes.len() as u64,
                    buffer_row_length: 0,
                    buffer_image_height: 0,
                    image_subresource: vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: level as u32,
                        base_array_layer: layer as u32,
                        layer_count: 1,
                    },
                    image_offset: vk::Offset3D::default(),
                    image_extent: vk::Extent3D {
                        width: l.width,
                        height: l.height,
                        depth: 1,
                    },
                });
                bytes.extend(l.texels.iter().flatten());
            }
        }
        let staging = Buffer::with_data(
            gpu,
            "texture staging",
            &bytes,
            vk::BufferUsageFlags::TRANSFER_SRC,
        )?;
        let desc = ImageDesc {
            width,
            height,
            format: vk::Format::R8G8B8A8_SRGB,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            aspect: vk::ImageAspectFlags::COLOR,
            samples: vk::SampleCountFlags::TYPE_1,
        };
        let image = Image::with_levels(gpu, "albedo textures", desc, (levels, layers.max(2)))?;
        let commands = Commands::new(gpu, "texture upload")?;
        commands.begin()?;
        let range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: levels,
            base_array_layer: 0,
            layer_count: layers.max(2),
        };
        let barrier =
            |src: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
             dst: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout)| {
                let b = [vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(src.0)
                    .src_access_mask(src.1)
                    .old_layout(src.2)
                    .dst_stage_mask(dst.0)
                    .dst_access_mask(dst.1)
                    .new_layout(dst.2)
                    .image(image.raw)
                    .subresource_range(range)];
                let dep = vk::DependencyInfo::default().image_memory_barriers(&b);
                // SAFETY: the command buffer is recording; the barrier names this live image.
                unsafe { gpu.device.cmd_pipeline_barrier2(commands.cmd, &dep) };
            };
        let transfer = vk::PipelineStageFlags2::TRANSFER;
        let dst = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
        barrier(
            (
                vk::PipelineStageFlags2::NONE,
                vk::AccessFlags2::NONE,
                vk::ImageLayout::UNDEFINED,
            ),
            (transfer, vk::AccessFlags2::TRANSFER_WRITE, dst),
        );
        // SAFETY: recording outside rendering; the regions lie within the staging buffer and
        // the image (built from the same levels), which is in TRANSFER_DST_OPTIMAL.
        unsafe {
            gpu.device
                .cmd_copy_buffer_to_image(commands.cmd, staging.raw, image.raw, dst, &regions)
        };
        // A one-layer scene's array has a second, unwritten layer (an array view of one
        // layer would be a different view type from a many-layer scene's: every scene set of
        // one layout binds the same kind of view); it is never read.
        barrier(
            (transfer, vk::AccessFlags2::TRANSFER_WRITE, dst),
            (
                vk::PipelineStageFlags2::ALL_COMMANDS,
                vk::AccessFlags2::SHADER_SAMPLED_READ,
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            ),
        );
        commands.end()?;
        // Not waited for (as the per-triangle pass: a frame in flight goes on): the draws that
        // sample the array are submitted after this on the one queue, which the barrier above
        // orders; the staging buffer and the commands are destroyed once it has run
        // (deferred deletion).
        commands.submit()?;
        drop(staging);
        drop(commands);
        let trilinear = Sampler::repeat_trilinear(gpu, "albedo trilinear", 1.0)?;
        let anisotropy = if gpu.features.sampler_anisotropy {
            MAX_ANISOTROPY.min(limits.max_sampler_anisotropy)
        } else {
            1.0
        };
        let anisotropic = Sampler::repeat_trilinear(gpu, "albedo anisotropic", anisotropy)?;
        let empty = [[0.0f32; 4]; UV_TEXELS];
        let records = if triangle_uvs.is_empty() || !scene.textured() {
            &empty[..]
        } else {
            triangle_uvs
        };
        let uv_records = Buffer::with_data(
            gpu,
            "triangle texture coordinates",
            records,
            vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        )?;
        let uv_view = BufferView::new(gpu, &uv_records, vk::Format::R32G32B32A32_SFLOAT)?;
        let vertex_uvs = match scene.textured() {
            true => Some(Buffer::with_data(
                gpu,
                "vertex texture coordinates",
                vertex_uvs,
                vk::BufferUsageFlags::VERTEX_BUFFER,
            )?),
            false => None,
        };
        Ok(GpuTextures {
            image,
            trilinear,
            anisotropic,
            anisotropy,
            uv_view,
            _uv_records: uv_records,
            vertex_uvs,
            layers,
            size: (width, height),
            levels,
        })
    }
}
