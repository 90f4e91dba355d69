//! List every Vulkan device with the features and limits the engine uses, and what each
//! mode needs of them.
use super::*;

/// The flags of `anisophong devices`.
#[derive(clap::Args)]
pub struct Args {
    /// Also write the list as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

pub fn run(Args { json }: Args, _limits: &InputLimits) -> anyhow::Result<()> {
    check_outputs(&[("--json", &json)])?;
    let reports = anisophong::render::survey::survey()?;
    if reports.is_empty() {
        println!("no Vulkan device found (run `make deps` for lavapipe)");
    }
    for r in &reports {
        println!(
            "{} ({}, Vulkan {}, {}){}",
            r.name,
            r.device_type,
            r.api_version,
            r.driver,
            r.unusable_because
                .as_ref()
                .map_or(String::new(), |w| format!(": NOT usable, {w}"))
        );
        let yes = |b: bool| if b { "yes" } else { "no" };
        println!(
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
        );
        let counts: Vec<String> = r.msaa_sample_counts.iter().map(|n| n.to_string()).collect();
        println!(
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
        );
        // What the heap holds at the upload's bound per triangle (vertices aside).
        let per_triangle = anisophong::render::upload_bytes(0, 1);
        println!(
            "  per-triangle records: {} triangles per chunk, at most {} triangles by the \
             descriptor limits; the largest heap holds about {} ({per_triangle} bytes \
             each at most)",
            r.triangles_per_record_chunk,
            r.max_scene_triangles,
            r.largest_heap_bytes / per_triangle
        );
        if !r.masked.is_empty() {
            println!(
                "  treated as absent (ANISOPHONG_MASK_FEATURES): {}",
                r.masked.join(", ")
            );
        }
        for (mode, can) in &r.modes {
            println!("  {mode}: {can}");
        }
    }
    if let Some(p) = &json {
        let mut o = Outputs::new();
        o.json(&reports, p)?;
        o.commit()?;
    }
    Ok(())
}
