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
use crate::vk::commands::{image_range_barrier, Commands};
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
        let white = white();
        let given: Vec<&Texture> = if scene.textured() {
            scene.textures.iter().map(|t| t.as_ref()).collect()
        } else {
            vec![&white]
        };
        let uv_texels = if scene.textured() {
            triangle_uvs.len()
        } else {
            0
        };
        check_limits(limits, &given, uv_texels)?;
        let (width, height) = (given[0].width(), given[0].height());
        let (layers, levels) = (given.len() as u32, given[0].levels.len() as u32);
        let (bytes, regions) = pack(&given);
        let image = upload_array(gpu, (width, height), (levels, layers), &bytes, &regions)?;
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

/// The one white texel an untextured scene's array holds (never read: no object has a layer).
fn white() -> Texture {
    Texture::with_mips(
        "white".into(),
        Level {
            width: 1,
            height: 1,
            texels: vec![[255; 4]],
        },
    )
}

/// The textures `given` (one size: prepare scaled them) and `uv_texels` texels of triangle
/// texture coordinates against the device's `limits`: each refusal one sentence.
pub(crate) fn check_limits(
    limits: &vk::PhysicalDeviceLimits,
    given: &[&Texture],
    uv_texels: usize,
) -> Result<()> {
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
    if uv_texels > texel_limit {
        return Err(EngineError::Scene(format!(
            "the scene's {} triangles need {uv_texels} texels of texture coordinates, more \
             than this device's maxTexelBufferElements of {texel_limit}",
            uv_texels / UV_TEXELS
        )));
    }
    Ok(())
}

/// Every level of every layer of `given`, tightly packed in the copy's order (layer, level),
/// and the copy's region of each.
fn pack(given: &[&Texture]) -> (Vec<u8>, Vec<vk::BufferImageCopy>) {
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
    (bytes, regions)
}

/// The texture array of `levels` mip levels and `layers` layers (at least 2: a one-layer
/// scene's array has a second, unwritten layer, so that every scene set of one layout binds
/// the same kind of view; it is never read), filled from `bytes` by `regions` and left
/// ready to sample. The copy is submitted, not waited for (as the per-triangle pass: a frame
/// in flight goes on): the draws that sample the array are submitted after it on the one
/// queue, which its barrier orders; the staging buffer and the commands are destroyed once it
/// has run (deferred deletion).
fn upload_array(
    gpu: &Arc<Gpu>,
    (width, height): (u32, u32),
    (levels, layers): (u32, u32),
    bytes: &[u8],
    regions: &[vk::BufferImageCopy],
) -> Result<Image> {
    let staging = Buffer::with_data(
        gpu,
        "texture staging",
        bytes,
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
    let transfer = vk::PipelineStageFlags2::TRANSFER;
    let dst = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
    let written = (transfer, vk::AccessFlags2::TRANSFER_WRITE, dst);
    let nothing = (
        vk::PipelineStageFlags2::NONE,
        vk::AccessFlags2::NONE,
        vk::ImageLayout::UNDEFINED,
    );
    image_range_barrier(gpu, commands.cmd, (image.raw, range), nothing, written);
    // SAFETY: recording outside rendering; the regions lie within the staging buffer and the
    // image (built from the same levels), which is in TRANSFER_DST_OPTIMAL.
    unsafe {
        gpu.device
            .cmd_copy_buffer_to_image(commands.cmd, staging.raw, image.raw, dst, regions)
    };
    let sampled = (
        vk::PipelineStageFlags2::ALL_COMMANDS,
        vk::AccessFlags2::SHADER_SAMPLED_READ,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    );
    image_range_barrier(gpu, commands.cmd, (image.raw, range), written, sampled);
    commands.end()?;
    commands.submit()?;
    Ok(image)
}

#[cfg(test)]
mod packing_tests {
    use super::*;

    fn texture(name: &str, side: u32, value: u8) -> Texture {
        Texture::with_mips(
            name.into(),
            Level {
                width: side,
                height: side,
                texels: vec![[value; 4]; (side * side) as usize],
            },
        )
    }

    #[test]
    fn every_level_of_every_layer_is_packed_in_the_copys_order() {
        let (a, b) = (texture("a", 4, 10), texture("b", 4, 20));
        let (bytes, regions) = pack(&[&a, &b]);
        // 4x4, 2x2, 1x1 per layer: 21 texels of 4 bytes each.
        assert_eq!(bytes.len(), 2 * 21 * 4);
        let layout: Vec<(u32, u32, u64, u32)> = regions
            .iter()
            .map(|r| {
                (
                    r.image_subresource.base_array_layer,
                    r.image_subresource.mip_level,
                    r.buffer_offset,
                    r.image_extent.width,
                )
            })
            .collect();
        assert_eq!(
            layout,
            [
                (0, 0, 0, 4),
                (0, 1, 64, 2),
                (0, 2, 80, 1),
                (1, 0, 84, 4),
                (1, 1, 148, 2),
                (1, 2, 164, 1)
            ]
        );
        assert!(bytes[..84].iter().all(|&x| x == 10) && bytes[84..].iter().all(|&x| x == 20));
    }

    #[test]
    fn the_limits_refuse_what_the_device_cannot_hold_in_one_sentence() {
        let mut limits = vk::PhysicalDeviceLimits {
            max_image_dimension2_d: 16384,
            max_image_array_layers: 2048,
            max_texel_buffer_elements: 1 << 20,
            ..Default::default()
        };
        let t = texture("logo.png", 8, 1);
        assert!(check_limits(&limits, &[&t], 64).is_ok());
        limits.max_image_dimension2_d = 4;
        let e = check_limits(&limits, &[&t], 64).unwrap_err().to_string();
        assert!(
            e.contains("'logo.png' is 8 x 8") && e.contains("maxImageDimension2D of 4"),
            "{e}"
        );
        limits.max_image_dimension2_d = 16384;
        limits.max_image_array_layers = 1;
        let e = check_limits(&limits, &[&t, &t], 64)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("2 textures") && e.contains("maxImageArrayLayers of 1"),
            "{e}"
        );
        limits.max_image_array_layers = 2048;
        limits.max_texel_buffer_elements = 63;
        let e = check_limits(&limits, &[&t], 64).unwrap_err().to_string();
        assert!(e.contains("maxTexelBufferElements of 63"), "{e}");
        let small = texture("small.png", 4, 1);
        assert!(matches!(
            check_limits(&limits, &[&t, &small], 0),
            Err(EngineError::Internal(_))
        ));
    }
}
