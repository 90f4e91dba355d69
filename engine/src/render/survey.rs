//! Every physical device, with the features and limits the engine uses and what each mode
//! needs of them (`anisophong devices`). Reads properties only: no logical device is made. It
//! lives with the renderer, whose needs (the record chunks) it reports; vk/ knows nothing above
//! it.
use ash::vk;
use serde::Serialize;

use super::gpu_scene::MAX_RECORD_CHUNKS;
use super::RecordChunks;
use crate::error::{EngineError, Result};
use crate::vk::device::{driver_and_buffer_limits, feature_mask, offered, Features};
use crate::vk::instance::Instance;

/// One physical device as the engine sees it: its name and whether the engine can use it;
/// the rest (features, limits, what each mode needs) in its `Display` (the lines of
/// `anisophong devices`) and its JSON.
#[derive(Clone, Debug, Serialize)]
pub struct DeviceReport {
    /// Its name.
    pub name: String,
    /// Discrete, integrated, virtual, CPU or other.
    pub(crate) device_type: String,
    /// The Vulkan version it offers.
    pub(crate) api_version: String,
    /// Its driver.
    pub(crate) driver: String,
    /// Whether the engine can use it (Vulkan 1.3, a graphics queue, dynamic rendering and
    /// synchronization2), and if not, why.
    pub usable: bool,
    /// Why it cannot be used.
    pub unusable_because: Option<String>,
    /// Geometry shaders.
    pub(crate) geometry_shader: bool,
    /// Pipeline statistics queries.
    pub(crate) pipeline_statistics_query: bool,
    /// Sample-rate shading.
    pub(crate) sample_rate_shading: bool,
    /// Stores and atomics in fragment shaders.
    pub(crate) fragment_stores_and_atomics: bool,
    /// Anisotropic texture filtering (`--texture-filter anisotropic`; trilinear without).
    pub(crate) sampler_anisotropy: bool,
    /// timestampValidBits of the graphics queue family (0: no timestamps).
    pub(crate) timestamp_valid_bits: u32,
    /// Nanoseconds per timestamp tick.
    pub(crate) timestamp_period_ns: f32,
    /// Sample counts offered for colour and depth together.
    pub(crate) msaa_sample_counts: Vec<u32>,
    /// maxStorageBufferRange.
    pub(crate) max_storage_buffer_range: u32,
    /// maxTexelBufferElements.
    pub(crate) max_texel_buffer_elements: u32,
    /// maxMemoryAllocationSize.
    pub(crate) max_memory_allocation_size: u64,
    /// maxBufferSize.
    pub(crate) max_buffer_size: u64,
    /// maxImageDimension2D.
    pub(crate) max_image_dimension_2d: u32,
    /// The largest memory heap, bytes.
    pub(crate) largest_heap_bytes: u64,
    /// Triangles per chunk of per-triangle records, and the most triangles a scene may have.
    pub(crate) triangles_per_record_chunk: u64,
    /// The most triangles a scene may have (record chunks times their size).
    pub(crate) max_scene_triangles: u64,
    /// Features `ANISOPHONG_MASK_FEATURES` makes the engine treat as absent.
    pub(crate) masked: Vec<String>,
    /// Per mode and option: "yes", or what is missing.
    pub(crate) modes: Vec<(String, String)>,
}

impl std::fmt::Display for DeviceReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = self;
        writeln!(
            f,
            "{} ({}, Vulkan {}, {}){}",
            r.name,
            r.device_type,
            r.api_version,
            r.driver,
            r.unusable_because
                .as_ref()
                .map_or(String::new(), |w| format!(": NOT usable, {w}"))
        )?;
        let yes = |b: bool| if b { "yes" } else { "no" };
        writeln!(
            f,
            "  geometryShader {}, pipelineStatisticsQuery {}, sampleRateShading {}, \
             fragmentStoresAndAtomics {}, samplerAnisotropy {}, timestamps {} ({} valid bits, \
             {} ns per tick)",
            yes(r.geometry_shader),
            yes(r.pipeline_statistics_query),
            yes(r.sample_rate_shading),
            yes(r.fragment_stores_and_atomics),
            yes(r.sampler_anisotropy),
            yes(r.timestamp_valid_bits > 0),
            r.timestamp_valid_bits,
            r.timestamp_period_ns
        )?;
        let counts: Vec<String> = r.msaa_sample_counts.iter().map(|n| n.to_string()).collect();
        writeln!(
            f,
            "  sample counts {}; maxStorageBufferRange {} MiB, maxTexelBufferElements {}, \
             maxMemoryAllocationSize {} MiB, maxBufferSize {} MiB, largest heap {} MiB, \
             images up to {} px",
            counts.join(", "),
            r.max_storage_buffer_range >> 20,
            r.max_texel_buffer_elements,
            r.max_memory_allocation_size >> 20,
            r.max_buffer_size >> 20,
            r.largest_heap_bytes >> 20,
            r.max_image_dimension_2d
        )?;
        // What the heap holds at the upload's bound per triangle (vertices aside).
        let per_triangle = super::upload_bytes(0, 1);
        writeln!(
            f,
            "  per-triangle records: {} triangles per chunk, at most {} triangles by the \
             descriptor limits; the largest heap holds about {} ({per_triangle} bytes \
             each at most)",
            r.triangles_per_record_chunk,
            r.max_scene_triangles,
            r.largest_heap_bytes / per_triangle
        )?;
        if !r.masked.is_empty() {
            writeln!(
                f,
                "  treated as absent (ANISOPHONG_MASK_FEATURES): {}",
                r.masked.join(", ")
            )?;
        }
        for (mode, can) in &r.modes {
            writeln!(f, "  {mode}: {can}")?;
        }
        Ok(())
    }
}

fn version(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

/// What each mode and option needs, on a device with `f` and these sample counts.
fn modes(f: &Features, samples: &[u32]) -> Vec<(String, String)> {
    let need = |ok: bool, what: &str| {
        if ok {
            "yes".to_string()
        } else {
            format!("no: needs {what}")
        }
    };
    let msaa: Vec<String> = samples
        .iter()
        .filter(|&&n| n > 1)
        .map(|n| n.to_string())
        .collect();
    vec![
        ("gouraud, phong, specaa, ssaa".into(), "yes".into()),
        (
            "aniso (and --normals quadratic), --stage geometry".into(),
            need(f.geometry_shader, "geometryShader"),
        ),
        (
            "aniso (and --normals quadratic), --stage storage".into(),
            "yes (the default where there is no geometry shader)".into(),
        ),
        (
            "sample-shading".into(),
            need(
                f.sample_rate_shading && samples.contains(&4),
                "sampleRateShading and 4x MSAA",
            ),
        ),
        (
            "--msaa N".into(),
            if msaa.is_empty() {
                "no: no sample count above 1".into()
            } else {
                format!("N = {}", msaa.join(", "))
            },
        ),
        (
            "gpu_ms in --stats".into(),
            need(f.timestamps, "timestamps on the graphics queue"),
        ),
        (
            "pipeline_statistics in --stats".into(),
            need(f.pipeline_statistics, "pipelineStatisticsQuery"),
        ),
        (
            "the fragment counter (COUNT_FRAGMENTS)".into(),
            need(f.fragment_stores, "fragmentStoresAndAtomics"),
        ),
    ]
}

/// Every physical device the Vulkan loader lists.
pub fn survey() -> Result<Vec<DeviceReport>> {
    let instance = Instance::new(false, None)?;
    let raw = &instance.raw;
    // SAFETY: plain queries on a live instance.
    let physicals = unsafe { raw.enumerate_physical_devices() }
        .map_err(EngineError::vk("vkEnumeratePhysicalDevices"))?;
    let mask = feature_mask()?;
    let mut reports = Vec::new();
    for pd in physicals {
        // SAFETY: `pd` was returned by this instance.
        let (props, mem) = unsafe {
            (
                raw.get_physical_device_properties(pd),
                raw.get_physical_device_memory_properties(pd),
            )
        };
        let offer = offered(raw, pd);
        let (driver, limits) = driver_and_buffer_limits(raw, pd);
        let name = props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let features = offer.features.without(&mask);
        let bits = offer.timestamp_bits;
        let unusable_because = if props.api_version < vk::API_VERSION_1_3 {
            Some("no Vulkan 1.3".to_string())
        } else if offer.graphics_family.is_none() {
            Some("no graphics queue".into())
        } else if !offer.dynamic_rendering {
            Some("no dynamic rendering / synchronization2".into())
        } else {
            None
        };
        let l = &props.limits;
        let both = l.framebuffer_color_sample_counts & l.framebuffer_depth_sample_counts;
        let samples: Vec<u32> = [1u32, 2, 4, 8, 16, 32, 64]
            .into_iter()
            .filter(|&n| both.contains(vk::SampleCountFlags::from_raw(n)))
            .collect();
        let chunks = RecordChunks::for_limits(
            1,
            l.max_storage_buffer_range as u64,
            l.max_texel_buffer_elements as u64,
            limits.max_buffer.min(limits.max_allocation),
            None,
        );
        let per = chunks.map_or(0, |c| c.per_chunk() as u64);
        let most = MAX_RECORD_CHUNKS.min(l.max_per_stage_descriptor_sampled_images) as u64;
        reports.push(DeviceReport {
            device_type: format!("{:?}", props.device_type),
            api_version: version(props.api_version),
            driver,
            usable: unusable_because.is_none(),
            unusable_because,
            geometry_shader: features.geometry_shader,
            pipeline_statistics_query: features.pipeline_statistics,
            sample_rate_shading: features.sample_rate_shading,
            fragment_stores_and_atomics: features.fragment_stores,
            sampler_anisotropy: features.sampler_anisotropy,
            timestamp_valid_bits: if features.timestamps { bits } else { 0 },
            timestamp_period_ns: l.timestamp_period,
            max_storage_buffer_range: l.max_storage_buffer_range,
            max_texel_buffer_elements: l.max_texel_buffer_elements,
            max_memory_allocation_size: limits.max_allocation,
            max_buffer_size: limits.max_buffer,
            max_image_dimension_2d: l.max_image_dimension2_d,
            largest_heap_bytes: mem.memory_heaps[..mem.memory_heap_count as usize]
                .iter()
                .map(|h| h.size)
                .max()
                .unwrap_or(0),
            triangles_per_record_chunk: per,
            max_scene_triangles: per * most,
            masked: mask.iter().map(|s| s.to_string()).collect(),
            modes: modes(&features, &samples),
            msaa_sample_counts: samples,
            name,
        });
    }
    Ok(reports)
}
