//! Render a scene on the GPU.
use super::*;

/// The flags of `anisophong render`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    image: ImageArgs,
    /// With --samples auto: write each pixel's sample count as a heat map with a colour
    /// bar (a render of the last frame's view with the shaders writing K).
    #[arg(long)]
    k_map: Option<PathBuf>,
    /// Timed frames after one warm-up frame.
    #[arg(long, default_value_t = 1, value_parser = anisophong_samples::whole::<usize, 1, 10000>)]
    frames: usize,
    /// Turn the camera by DEG degrees over the timed frames, about the axis through the
    /// target along `up` (counter-clockwise seen from above); frame i of N is at
    /// DEG * i / N, and --out/--exr write the last.
    #[arg(long, default_value_t = 0.0, value_parser = finite_degrees)]
    orbit: f64,
    #[command(flatten)]
    gpu: DeviceArgs,
}

pub fn run(
    Args {
        image,
        k_map,
        frames,
        orbit,
        gpu: device,
    }: Args,
    limits: &InputLimits,
) -> anyhow::Result<()> {
    let (mut opts, source) = image.begin(&[("--k-map", &k_map)])?;
    let stats = &image.stats;
    if k_map.is_some() && !opts.adaptive {
        return Err(anisophong_samples::usage_error(
            "--k-map needs --samples auto (a fixed K is the same everywhere)",
        ));
    }
    let cache = device.pipeline_cache()?;
    let scene = source.load(limits)?;
    let gpu = device.gpu()?;
    // What the device and the scene's files leave out, said in the stats.
    let mut notes: Vec<String> = scene.notes.clone();
    let cache_notes = anisophong_samples::load_pipeline_cache(&gpu, cache.as_deref())?;
    notes.extend(cache_notes);
    let compiled_before = anisophong::render::shaders_compiled();
    notes.extend(anisophong_samples::fit_stage(
        &mut opts,
        image.shading.stage.is_some(),
        &gpu,
    )?);
    let prepared = prepare(&scene, &opts, Some(image.size(&scene)))?;
    let counts = gpu.validation_counts();
    let masked = gpu.masked.clone();
    let renderer = Renderer::new(gpu);
    let technique = Technique::new(&opts)?;
    renderer.check(&prepared, &technique)?;
    let uploaded = renderer.upload(&prepared)?;
    let (frame, render_stats) =
        renderer.render_frames(&uploaded, &technique, &FramePlan::orbit(frames, orbit))?;
    // Every output is staged and renamed into place only when the whole render,
    // validation included, has succeeded.
    let mut outputs = Outputs::new();
    image.stage_images(&frame, &mut outputs)?;
    println!("{}", summary(&source.display(), &opts, &render_stats));
    for n in &notes {
        eprintln!("note: {n}");
    }
    let adaptive = match opts.adaptive && (stats.is_some() || k_map.is_some()) {
        true => {
            let k_frame = (&renderer, &prepared, &technique, orbit);
            Some(what_auto_chose(
                k_frame,
                &opts,
                k_map.as_deref(),
                &mut outputs,
            )?)
        }
        false => None,
    };
    if let Some(p) = stats {
        let mut json = serde_json::json!({
            "adaptive": adaptive,
            "scene": source.display(),
            "device": render_stats.device,
            "driver": render_stats.driver,
            "mode": opts.mode,
            "options": opts,
            "width": render_stats.width,
            "height": render_stats.height,
            "triangles": render_stats.triangles,
            "record_chunks": uploaded.record_chunks().count,
            "subdivision": prepared.subdiv,
            "orbit_deg": orbit,
            "stage": opts.uses_footprint_pipeline().then_some(opts.stage),
            "geometry_stage_components": technique.geometry_stage_components(),
            "triangle_setup_ms": uploaded.triangle_setup_ms,
            "textures": render_stats.textures,
            "setup": render_stats.setup,
            "frames": render_stats.frames,
            "masked_features": masked,
            "pipeline_cache": { "file": cache,
                                "shaders_compiled": anisophong::render::shaders_compiled() - compiled_before },
            "validation": { "enabled": device.validation_on(),
                            "warnings": counts.warnings(), "errors": counts.errors(),
                            "messages": counts.messages().iter().map(|m| m.to_string()).collect::<Vec<_>>() },
        });
        timings_or_notes(&mut json, &render_stats, &mut notes);
        json["notes"] = serde_json::json!(notes);
        outputs.json(&json, p)?;
    }
    drop(uploaded);
    // Taken while the device lives, written after its teardown's messages are counted.
    let taken = anisophong_samples::take_pipeline_cache(renderer.gpu(), cache.as_deref());
    drop(renderer);
    if counts.errors() > 0 {
        let summary = counts.summary().unwrap_or_default();
        anyhow::bail!("{summary}; no output was written");
    }
    outputs.commit()?;
    if let Some(note) = taken.and_then(|t| t.write()) {
        eprintln!("note: {note}");
    }
    Ok(())
}

/// The line a render prints: the scene, mode, size, device, triangles, GPU times and
/// fragment invocations ("n/a" where the device has no timestamps or statistics).
fn summary(scene: &str, opts: &ShadingOptions, render_stats: &anisophong::RenderStats) -> String {
    let t = render_stats.gpu_ms.as_ref();
    let ms = |f: fn(&anisophong::render::Timing) -> f64| {
        t.map_or("n/a".into(), |t| format!("{:.3}", f(t)))
    };
    format!(
        "{scene}: {} {}x{} on '{}': {} triangles, GPU ms median {} (min {}, max {}, {} frames), {} fragment invocations",
        opts.mode,
        render_stats.width,
        render_stats.height,
        render_stats.device,
        render_stats.triangles,
        ms(|t| t.median_ms),
        ms(|t| t.min_ms),
        ms(|t| t.max_ms),
        t.map_or(0, |t| t.frames),
        render_stats.pipeline.map_or("n/a".into(), |p| p.fragment_shader_invocations.to_string()),
    )
}

/// What `--samples auto` chose: a render of the last frame's view (the orbit's end) with the
/// shaders writing K (compiled with K_MAP), its statistics printed, and with `k_map` its
/// heat map staged in `outputs`.
fn what_auto_chose(
    (renderer, prepared, technique, orbit): (
        &Renderer,
        &std::sync::Arc<anisophong::PreparedScene>,
        &Technique,
        f64,
    ),
    opts: &ShadingOptions,
    k_map: Option<&std::path::Path>,
    outputs: &mut Outputs,
) -> anyhow::Result<anisophong_samples::kmap::AdaptiveStats> {
    let writing_k = anisophong_samples::kmap::renderer(renderer.gpu());
    let up = writing_k.upload(prepared)?;
    let (kframe, _) = writing_k.render_frames(&up, technique, &FramePlan::orbit(1, orbit))?;
    let s = anisophong_samples::kmap::stats(&kframe, opts.samples, opts.tolerance);
    if let Some(p) = k_map {
        anisophong_samples::labels::register_font()?;
        let img = anisophong_samples::kmap::image(&kframe, opts.samples, &s)?;
        outputs.rgb_png(&img, p)?;
    }
    println!(
        "adaptive: mean K {:.2}, most {}, histogram {:?}",
        s.mean_samples, s.max_samples, s.histogram
    );
    Ok(s)
}

/// The stats' GPU times and pipeline statistics; where the device has no timestamps or
/// statistics queries, their fields are left out and a note says why.
fn timings_or_notes(
    json: &mut serde_json::Value,
    render_stats: &anisophong::RenderStats,
    notes: &mut Vec<String>,
) {
    match &render_stats.gpu_ms {
        Some(t) => {
            json["gpu_ms"] = serde_json::json!(t);
            if let Some((draw, after)) = &render_stats.gpu_passes_ms {
                // The draw (the visibility pass when deferred) and the pass after it.
                json["gpu_passes_ms"] = serde_json::json!({"draw": draw, "after_draw": after});
                // The deferred candidate walk's wavefront passes, by name.
                for p in &render_stats.shading_passes_ms {
                    json["gpu_passes_ms"][p.pass.as_str()] = serde_json::json!(p.timing);
                }
            }
        }
        None => notes.push(format!(
            "'{}' has no timestamps on its graphics queue: gpu_ms is left out",
            render_stats.device
        )),
    }
    match render_stats.pipeline {
        Some(p) => {
            json["pipeline_statistics"] = serde_json::json!(p);
            json["fragment_shader_invocations"] = serde_json::json!(p.fragment_shader_invocations);
            json["primitives"] = serde_json::json!(p.input_assembly_primitives);
        }
        None => notes.push(format!(
            "'{}' has no pipeline statistics queries: pipeline_statistics, \
             fragment_shader_invocations and primitives are left out",
            render_stats.device
        )),
    }
}
