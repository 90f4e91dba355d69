//! `anisophong`: render a scene on the GPU, or with the CPU f64 reference.
use std::path::PathBuf;
use std::process::ExitCode;

use anisophong::output::{check_distinct, check_writable, Outputs};
use anisophong::render::{FramePlan, Technique};
use anisophong::scene::input::InputLimits;
use anisophong::{prepare, Gpu, GpuDesc, Renderer, Scene};
use anisophong_samples::{resolve_scene, ShadingArgs};
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "anisophong",
    version,
    about = "Anisotropic Phong shading on raw Vulkan"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The largest mesh file read, in MiB (default 4096); a scene file is capped at 16 MiB.
    #[arg(long, global = true)]
    max_mesh_mib: Option<u64>,
}

#[derive(clap::Args)]
struct ImageArgs {
    /// Scene file, or the name of a shipped scene (samples/scenes/NAME.toml).
    scene: String,
    /// Image width (overrides the scene's).
    #[arg(long)]
    width: Option<u32>,
    /// Image height (overrides the scene's).
    #[arg(long)]
    height: Option<u32>,
    /// Write an sRGB PNG (clamped to [0, 1]).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the linear radiance as OpenEXR float.
    #[arg(long)]
    exr: Option<PathBuf>,
    #[command(flatten)]
    shading: ShadingArgs,
}

#[derive(Subcommand)]
enum Command {
    /// List every Vulkan device with the features and limits the engine uses, and what each
    /// mode needs of them.
    Devices {
        /// Also write the list as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Render a scene on the GPU.
    Render {
        #[command(flatten)]
        image: ImageArgs,
        /// Write statistics (device, timings, counters, validation) as JSON.
        #[arg(long)]
        stats: Option<PathBuf>,
        /// With --samples auto: write each pixel's sample count as a heat map with a colour
        /// bar (a render of the last frame's view with the shaders writing K).
        #[arg(long)]
        k_map: Option<PathBuf>,
        /// Timed frames after one warm-up frame.
        #[arg(long, default_value_t = 1)]
        frames: usize,
        /// Turn the camera by DEG degrees over the timed frames, about the axis through the
        /// target along `up` (counter-clockwise seen from above); frame i of N is at
        /// DEG * i / N, and --out/--exr write the last.
        #[arg(long, default_value_t = 0.0)]
        orbit: f64,
        /// Pick the device whose name contains this.
        #[arg(long)]
        device: Option<String>,
        /// Enable the Vulkan validation layer (also ANISOPHONG_VALIDATION=1).
        #[arg(long)]
        validation: bool,
    },
    /// Open a window and present the scene live (winit, a Vulkan swapchain). Keys: drag to
    /// orbit, wheel to zoom, M next mode, K / J double / halve K (or s), E next edge policy,
    /// G geometry / storage stage, A toggle --msaa 4, Esc quit. The title shows the mode, its
    /// options and the GPU ms from timestamps.
    View {
        /// Scene file, or the name of a shipped scene (samples/scenes/NAME.toml).
        scene: String,
        /// Window width (the scene's by default).
        #[arg(long)]
        width: Option<u32>,
        /// Window height (the scene's by default).
        #[arg(long)]
        height: Option<u32>,
        #[command(flatten)]
        shading: ShadingArgs,
        /// Presentation: fifo (default, vsync), mailbox or immediate, where the device offers
        /// it.
        #[arg(long, default_value = "fifo")]
        present: String,
        /// Present N frames and exit (no person needed).
        #[arg(long)]
        frames: Option<usize>,
        /// With --frames N: turn the camera by DEG over the frames as `render --orbit` does
        /// (frame i of N at DEG * i / N).
        #[arg(long, default_value_t = 0.0)]
        orbit: f64,
        /// Save the last presented frame, read back from the swapchain image, as a PNG.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Write validation counts and frame times as JSON.
        #[arg(long)]
        stats: Option<PathBuf>,
        /// Ask the window for a new size after a frame: FRAME:WIDTHxHEIGHT (scripts, tests).
        #[arg(long)]
        resize_at: Option<String>,
        /// Press these keys, one before each frame from the first (scripts, tests), e.g.
        /// "mmak".
        #[arg(long, default_value = "")]
        keys: String,
        /// Pick the device whose name contains this.
        #[arg(long)]
        device: Option<String>,
        /// Enable the Vulkan validation layer (also ANISOPHONG_VALIDATION=1); any message
        /// makes the viewer exit with an error.
        #[arg(long)]
        validation: bool,
    },
    /// Time every mode and sample count on one warm GPU scene (GPU timestamps and pipeline
    /// statistics): DIR/profile.csv, DIR/profile.json and DIR/profile.png.
    Profile {
        /// Scene file, or the name of a shipped scene.
        scene: String,
        /// Pick the device whose name contains this.
        #[arg(long)]
        device: Option<String>,
        /// Output folder.
        #[arg(long, default_value = "out/profile")]
        out: PathBuf,
        /// Timed frames per configuration, after one warm-up frame.
        #[arg(long, default_value_t = 10)]
        frames: usize,
        #[arg(long)]
        width: Option<u32>,
        #[arg(long)]
        height: Option<u32>,
        /// Enable the Vulkan validation layer (also ANISOPHONG_VALIDATION=1).
        #[arg(long)]
        validation: bool,
    },
    /// The CPU f64 twin of a GPU mode (pixel centres, the same shading decisions): the oracle
    /// of the tests.
    Cpu {
        #[command(flatten)]
        image: ImageArgs,
        /// Write statistics as JSON: the options, the time, and with --edge walk what the
        /// walks did (samples walked, crossings, and the ends by cause).
        #[arg(long)]
        stats: Option<PathBuf>,
    },
    /// Ground truth: a supersampled f64 CPU render (N samples per pixel over a box or disk
    /// pixel filter, each a ray that finds its own triangle).
    Reference {
        /// Scene file, or the name of a shipped scene.
        scene: String,
        /// N: samples per pixel, 1..=65536. The box filter cuts the pixel into N equal-area
        /// strata in floor(sqrt N) rows (the N = S x S grid when N is a square) and jitters one
        /// sample in each; the disk filter places N on the antithetic spiral.
        #[arg(long, default_value_t = 256)]
        spp: u32,
        /// Render the truth on the mesh after the subdivision pre-pass of this depth (what the
        /// footprint pipeline draws with --max-subdiv D); 0 (default): the mesh as loaded.
        #[arg(long, default_value_t = 0)]
        max_subdiv: u32,
        /// Normal field of the truth: linear, quadratic or analytic (builtin surfaces).
        #[arg(long, default_value = "quadratic")]
        truth: String,
        /// Pixel filter: box (the pixel square, stratified and jittered) or disk (radius as
        /// aniso's footprint).
        #[arg(long, default_value = "box")]
        filter: String,
        /// Disk filter radius in pixels (default 1/sqrt(pi)).
        #[arg(long)]
        radius: Option<f64>,
        /// Place samples at stratum centres instead of jittering them.
        #[arg(long)]
        no_jitter: bool,
        /// Seed of the jitter.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        width: Option<u32>,
        #[arg(long)]
        height: Option<u32>,
        /// Write the linear radiance as OpenEXR float (alpha = coverage).
        #[arg(long)]
        exr: Option<PathBuf>,
        /// Write an sRGB PNG.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write statistics (samples per pixel, filter, triangles, CPU seconds) as JSON.
        #[arg(long)]
        stats: Option<PathBuf>,
    },
}

fn size(image: &ImageArgs, scene: &Scene) -> (u32, u32) {
    (
        image.width.unwrap_or(scene.width),
        image.height.unwrap_or(scene.height),
    )
}

/// Every output of a command, named by its flag, checked before any work: each writable, and
/// no file named twice.
fn check_outputs(outputs: &[(&str, &Option<PathBuf>)]) -> anyhow::Result<()> {
    let given: Vec<(&str, &std::path::Path)> = outputs
        .iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p)))
        .collect();
    for (_, p) in &given {
        check_writable(p)?;
    }
    check_distinct(&given)?;
    Ok(())
}

fn validation_on(flag: bool) -> bool {
    flag || std::env::var("ANISOPHONG_VALIDATION").is_ok_and(|v| v == "1" || v == "true")
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let limits = match cli.max_mesh_mib {
        Some(0) => anyhow::bail!("--max-mesh-mib 0 is out of range; it must be at least 1"),
        Some(mib) => InputLimits {
            mesh_bytes: mib.saturating_mul(1 << 20),
            ..Default::default()
        },
        None => InputLimits::default(),
    };
    match cli.command {
        Command::Devices { json } => {
            check_outputs(&[("--json", &json)])?;
            let reports = anisophong::vk::survey::survey()?;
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
                     fragmentStoresAndAtomics {}, timestamps {} ({} valid bits, {} ns per tick)",
                    yes(r.geometry_shader),
                    yes(r.pipeline_statistics_query),
                    yes(r.sample_rate_shading),
                    yes(r.fragment_stores_and_atomics),
                    yes(r.timestamp_valid_bits > 0),
                    r.timestamp_valid_bits,
                    r.timestamp_period_ns
                );
                let counts: Vec<String> =
                    r.msaa_sample_counts.iter().map(|n| n.to_string()).collect();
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
        }
        Command::View {
            scene,
            width,
            height,
            shading,
            present,
            frames,
            orbit,
            screenshot,
            stats,
            resize_at,
            keys,
            device,
            validation,
        } => {
            if !orbit.is_finite() {
                anyhow::bail!("--orbit {orbit} must be a finite number of degrees");
            }
            if let Some(n) = frames {
                if !(1..=1_000_000).contains(&n) {
                    anyhow::bail!("--frames {n} is out of range; it must be from 1 to 1000000");
                }
            }
            let options = shading.options()?;
            let source = resolve_scene(&scene)?;
            check_outputs(&[("--screenshot", &screenshot), ("--stats", &stats)])?;
            // The scene is read here first, so that a bad file gets the sentence `render`
            // gives, before any window opens.
            let loaded = source.load(&limits)?;
            let size = (
                width.unwrap_or(loaded.width),
                height.unwrap_or(loaded.height),
            );
            if size.0 == 0 || size.1 == 0 || size.0 > 16384 || size.1 > 16384 {
                anyhow::bail!(
                    "window size {}x{} is out of range; each side must be from 1 to 16384",
                    size.0,
                    size.1
                );
            }
            anisophong_samples::viewer::run(anisophong_samples::viewer::ViewConfig {
                scene: loaded,
                stage_given: shading.stage.is_some(),
                options,
                size,
                present: anisophong_samples::viewer::present_mode(&present)?,
                frames,
                orbit_deg: orbit,
                screenshot,
                stats,
                resize_at: resize_at
                    .as_deref()
                    .map(anisophong_samples::viewer::resize_at)
                    .transpose()?,
                keys,
                validation,
                device,
            })?;
        }
        Command::Render {
            image,
            stats,
            k_map,
            frames,
            orbit,
            device,
            validation,
        } => {
            if !orbit.is_finite() {
                anyhow::bail!("--orbit {orbit} must be a finite number of degrees");
            }
            let mut opts = image.shading.options()?;
            let source = resolve_scene(&image.scene)?;
            check_outputs(&[
                ("--out", &image.out),
                ("--exr", &image.exr),
                ("--stats", &stats),
                ("--k-map", &k_map),
            ])?;
            if k_map.is_some() && !opts.adaptive {
                anyhow::bail!("--k-map needs --samples auto (a fixed K is the same everywhere)");
            }
            if !(1..=10_000).contains(&frames) {
                anyhow::bail!("--frames {frames} is out of range; it must be from 1 to 10000");
            }
            let scene = source.load(&limits)?;
            let gpu = Gpu::new(&GpuDesc {
                validation,
                device,
                display: None,
            })?;
            // What the device leaves out, said in the stats.
            let mut notes: Vec<String> = Vec::new();
            notes.extend(anisophong_samples::fit_stage(
                &mut opts,
                image.shading.stage.is_some(),
                &gpu,
            )?);
            let prepared = prepare(&scene, &opts, Some(size(&image, &scene)))?;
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
            if let Some(p) = &image.out {
                outputs.png(&frame, p)?;
            }
            if let Some(p) = &image.exr {
                outputs.exr(&frame, p)?;
            }
            let t = render_stats.gpu_ms.as_ref();
            println!(
                "{}: {} {}x{} on '{}': {} triangles, GPU ms median {} (min {}, max {}, {} frames), {} fragment invocations",
                source.display(),
                opts.mode,
                render_stats.width,
                render_stats.height,
                render_stats.device,
                render_stats.triangles,
                t.map_or("n/a".into(), |t| format!("{:.3}", t.median_ms)),
                t.map_or("n/a".into(), |t| format!("{:.3}", t.min_ms)),
                t.map_or("n/a".into(), |t| format!("{:.3}", t.max_ms)),
                t.map_or(0, |t| t.frames),
                render_stats.pipeline.map_or("n/a".into(), |p| p.fragment_shader_invocations.to_string()),
            );
            for n in &notes {
                eprintln!("note: {n}");
            }
            // What --samples auto chose: a render of the last frame's view with the shaders
            // writing K (compiled with K_MAP).
            let adaptive = if opts.adaptive && (stats.is_some() || k_map.is_some()) {
                let writing_k = Renderer::with_desc(
                    renderer.gpu().clone(),
                    anisophong::render::RendererDesc {
                        shader_defines: vec!["K_MAP".into()],
                        ..Default::default()
                    },
                );
                let up = writing_k.upload(&prepared)?;
                let (kframe, _) =
                    writing_k.render_frames(&up, &technique, &FramePlan::orbit(1, orbit))?;
                let s = anisophong_samples::kmap::stats(&kframe, opts.samples, opts.tolerance);
                if let Some(p) = &k_map {
                    anisophong_samples::labels::register_font()?;
                    let img = anisophong_samples::kmap::image(&kframe, opts.samples, &s)?;
                    outputs.rgb_png(&img, p)?;
                }
                println!(
                    "adaptive: mean K {:.2}, most {}, histogram {:?}",
                    s.mean_samples, s.max_samples, s.histogram
                );
                Some(s)
            } else {
                None
            };
            if let Some(p) = &stats {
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
                    "setup": render_stats.setup,
                    "frames": render_stats.frames,
                    "masked_features": masked,
                    "validation": { "enabled": validation_on(validation),
                                    "warnings": counts.warnings(), "errors": counts.errors() },
                });
                // Where the device has no timestamps or pipeline statistics, their fields are
                // left out and a note says why.
                match &render_stats.gpu_ms {
                    Some(t) => json["gpu_ms"] = serde_json::json!(t),
                    None => notes.push(format!(
                        "'{}' has no timestamps on its graphics queue: gpu_ms is left out",
                        render_stats.device
                    )),
                }
                match render_stats.pipeline {
                    Some(p) => {
                        json["pipeline_statistics"] = serde_json::json!(p);
                        json["fragment_shader_invocations"] =
                            serde_json::json!(p.fragment_shader_invocations);
                        json["primitives"] = serde_json::json!(p.input_assembly_primitives);
                    }
                    None => notes.push(format!(
                        "'{}' has no pipeline statistics queries: pipeline_statistics, \
                         fragment_shader_invocations and primitives are left out",
                        render_stats.device
                    )),
                }
                json["notes"] = serde_json::json!(notes);
                outputs.json(&json, p)?;
            }
            drop(uploaded);
            drop(renderer);
            if counts.errors() > 0 {
                anyhow::bail!(
                    "the validation layer reported {} error(s); no output was written",
                    counts.errors()
                );
            }
            outputs.commit()?;
        }
        Command::Reference {
            scene,
            spp,
            max_subdiv,
            truth,
            filter,
            radius,
            no_jitter,
            seed,
            width,
            height,
            exr,
            out,
            stats,
        } => {
            let source = resolve_scene(&scene)?;
            check_outputs(&[("--out", &out), ("--exr", &exr), ("--stats", &stats)])?;
            let mut o = anisophong::eval::truth::TruthOptions {
                spp,
                filter: filter.parse()?,
                normals: truth.parse()?,
                jitter: !no_jitter,
                seed,
                ..Default::default()
            };
            if let Some(r) = radius {
                o.radius = r;
            }
            let s = source.load(&limits)?;
            let size = (width.unwrap_or(s.width), height.unwrap_or(s.height));
            // The truth sees the scene's own triangles, or those of the subdivision pre-pass
            // (the footprint pipeline's mesh) with --max-subdiv D.
            let prepared = anisophong::eval::truth::prepare_mesh(&s, max_subdiv, size)?;
            o.validate(&prepared)?;
            let start = std::time::Instant::now();
            let img = anisophong::eval::truth::render(&prepared, &o, true)?;
            let frame = anisophong::Frame {
                width: img.width,
                height: img.height,
                radiance: img.radiance,
            };
            let mut outputs = Outputs::new();
            if let Some(p) = &out {
                outputs.png(&frame, p)?;
            }
            if let Some(p) = &exr {
                outputs.exr(&frame, p)?;
            }
            println!(
                "{}: truth ({} normals, {} filter, {} spp, {} triangles) {}x{} in {:.2} s",
                source.display(),
                o.normals,
                o.filter,
                o.spp,
                prepared.triangle_count(),
                frame.width,
                frame.height,
                start.elapsed().as_secs_f64()
            );
            if let Some(p) = &stats {
                let json = serde_json::json!({
                    "scene": source.display(),
                    "truth": o,
                    "samples_per_pixel": o.spp,
                    "width": frame.width,
                    "height": frame.height,
                    "triangles": prepared.triangle_count(),
                    "subdivision": prepared.subdiv,
                    "cpu_seconds": start.elapsed().as_secs_f64(),
                });
                outputs.json(&json, p)?;
            }
            outputs.commit()?;
        }
        Command::Profile {
            scene,
            device,
            out,
            frames,
            width,
            height,
            validation,
        } => {
            if !(1..=1000).contains(&frames) {
                anyhow::bail!("--frames {frames} is out of range; it must be from 1 to 1000");
            }
            let source = resolve_scene(&scene)?;
            std::fs::create_dir_all(&out).map_err(|e| {
                anyhow::anyhow!("{}: cannot create the output folder: {e}", out.display())
            })?;
            check_writable(&out.join("profile.csv"))?;
            let s = source.load(&limits)?;
            let size = (width.unwrap_or(s.width), height.unwrap_or(s.height));
            let gpu = Gpu::new(&GpuDesc {
                validation,
                device,
                display: None,
            })?;
            let counts = gpu.validation_counts();
            let renderer = Renderer::new(gpu);
            eprintln!(
                "profile: {} at {}x{} on '{}' ({}), {frames} timed frames per configuration",
                source.display(),
                size.0,
                size.1,
                renderer.gpu().name,
                renderer.gpu().driver
            );
            anisophong_samples::labels::register_font()?;
            let mut warm = anisophong_samples::measure::WarmScene::new(s, size);
            let rows =
                anisophong_samples::profile::run(&renderer, &mut warm, &scene, frames, &out)?;
            let setup = renderer.setup_stats();
            println!(
                "{}: {} configurations on '{}'; {} scene uploads, {} pipelines built; wrote {}/profile.{{csv,json,png}}",
                source.display(),
                rows.len(),
                renderer.gpu().name,
                setup.scene_uploads,
                setup.pipelines_built,
                out.display()
            );
            drop(warm);
            drop(renderer);
            if counts.errors() > 0 {
                anyhow::bail!("the validation layer reported {} error(s)", counts.errors());
            }
        }
        Command::Cpu { image, stats } => {
            let opts = image.shading.options()?;
            let source = resolve_scene(&image.scene)?;
            check_outputs(&[
                ("--out", &image.out),
                ("--exr", &image.exr),
                ("--stats", &stats),
            ])?;
            let scene = source.load(&limits)?;
            let prepared = prepare(&scene, &opts, Some(size(&image, &scene)))?;
            let start = std::time::Instant::now();
            let img = anisophong::eval::reference::render(&prepared, &opts)?;
            let frame = anisophong::Frame {
                width: img.width,
                height: img.height,
                radiance: img.radiance,
            };
            let mut outputs = Outputs::new();
            if let Some(p) = &image.out {
                outputs.png(&frame, p)?;
            }
            if let Some(p) = &image.exr {
                outputs.exr(&frame, p)?;
            }
            let seconds = start.elapsed().as_secs_f64();
            println!(
                "{}: CPU reference {} {}x{} in {seconds:.2} s",
                source.display(),
                opts.mode,
                img.width,
                img.height,
            );
            let w = &img.walk;
            if opts.edge == anisophong::Edge::Walk && w.samples > 0 {
                println!(
                    "walk: {} of {} samples walked ({:.1}%), {:.2} crossings each (max {}), {} \
                     past a silhouette to the surface behind; {} fell back: boundary {}, cap {}, \
                     facing {}, miss {}, degenerate {}, fold {}",
                    w.walked,
                    w.samples,
                    100.0 * w.walked as f64 / w.samples as f64,
                    w.steps as f64 / w.walked.max(1) as f64,
                    w.max_steps,
                    w.passed_over,
                    w.fell_back(),
                    w.boundary,
                    w.cap,
                    w.facing,
                    w.miss,
                    w.degenerate,
                    w.fold
                );
            }
            if let Some(p) = &stats {
                let walk = (opts.edge == anisophong::Edge::Walk).then_some(w);
                outputs.json(
                    &serde_json::json!({
                        "scene": source.display(),
                        "options": opts,
                        "width": img.width,
                        "height": img.height,
                        "seconds": seconds,
                        "walk": walk,
                    }),
                    p,
                )?;
            }
            outputs.commit()?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
