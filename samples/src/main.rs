//! `anisophong`: render a scene on the GPU, or with the CPU f64 reference.
use std::path::PathBuf;
use std::process::ExitCode;

use anisophong::output::{check_writable, write_exr, write_json, write_png};
use anisophong::render::{FramePlan, Technique};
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

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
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
            let path = resolve_scene(&scene)?;
            for p in [&screenshot, &stats].into_iter().flatten() {
                check_writable(p)?;
            }
            // The scene is read here first, so that a bad file gets the sentence `render`
            // gives, before any window opens.
            let loaded = Scene::load(&path)?;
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
                scene: path,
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
            let opts = image.shading.options()?;
            let path = resolve_scene(&image.scene)?;
            for p in [&image.out, &image.exr, &stats, &k_map]
                .into_iter()
                .flatten()
            {
                check_writable(p)?;
            }
            if k_map.is_some() && !opts.adaptive {
                anyhow::bail!("--k-map needs --samples auto (a fixed K is the same everywhere)");
            }
            if !(1..=10_000).contains(&frames) {
                anyhow::bail!("--frames {frames} is out of range; it must be from 1 to 10000");
            }
            let scene = Scene::load(&path)?;
            let prepared = prepare(&scene, &opts, Some(size(&image, &scene)))?;
            let gpu = Gpu::new(&GpuDesc {
                validation,
                device,
                display: None,
            })?;
            let counts = gpu.validation_counts();
            let renderer = Renderer::new(gpu);
            let technique = Technique::new(&opts)?;
            renderer.check(&prepared, &technique)?;
            let uploaded = renderer.upload(&prepared)?;
            let (frame, render_stats) =
                renderer.render_frames(&uploaded, &technique, &FramePlan::orbit(frames, orbit))?;
            if let Some(p) = &image.out {
                write_png(&frame, p)?;
            }
            if let Some(p) = &image.exr {
                write_exr(&frame, p)?;
            }
            let t = render_stats.gpu_ms.as_ref();
            println!(
                "{}: {} {}x{} on '{}': {} triangles, GPU ms median {} (min {}, max {}, {} frames), {} fragment invocations",
                path.display(),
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
                    anisophong_samples::kmap::write(&kframe, opts.samples, &s, p)?;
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
                let json = serde_json::json!({
                    "adaptive": adaptive,
                    "scene": path.display().to_string(),
                    "device": render_stats.device,
                    "driver": render_stats.driver,
                    "mode": opts.mode,
                    "options": opts,
                    "width": render_stats.width,
                    "height": render_stats.height,
                    "triangles": render_stats.triangles,
                    "subdivision": prepared.subdiv,
                    "gpu_ms": render_stats.gpu_ms,
                    "orbit_deg": orbit,
                    "stage": opts.stage,
                    "geometry_stage_components": technique.geometry_stage_components(),
                    "triangle_setup_ms": uploaded.triangle_setup_ms,
                    "setup": render_stats.setup,
                    "frames": render_stats.frames,
                    "pipeline_statistics": render_stats.pipeline,
                    "fragment_shader_invocations": render_stats.pipeline.map(|p| p.fragment_shader_invocations),
                    "primitives": render_stats.pipeline.map(|p| p.input_assembly_primitives),
                    "validation": { "enabled": validation || std::env::var("ANISOPHONG_VALIDATION").is_ok_and(|v| v == "1" || v == "true"),
                                    "warnings": counts.warnings(), "errors": counts.errors() },
                });
                write_json(&json, p)?;
            }
            drop(renderer);
            if counts.errors() > 0 {
                anyhow::bail!("the validation layer reported {} error(s)", counts.errors());
            }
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
            let path = resolve_scene(&scene)?;
            for p in [&out, &exr, &stats].into_iter().flatten() {
                check_writable(p)?;
            }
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
            let s = Scene::load(&path)?;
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
            if let Some(p) = &out {
                write_png(&frame, p)?;
            }
            if let Some(p) = &exr {
                write_exr(&frame, p)?;
            }
            println!(
                "{}: truth ({} normals, {} filter, {} spp, {} triangles) {}x{} in {:.2} s",
                path.display(),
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
                    "scene": path.display().to_string(),
                    "truth": o,
                    "samples_per_pixel": o.spp,
                    "width": frame.width,
                    "height": frame.height,
                    "triangles": prepared.triangle_count(),
                    "subdivision": prepared.subdiv,
                    "cpu_seconds": start.elapsed().as_secs_f64(),
                });
                write_json(&json, p)?;
            }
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
            let path = resolve_scene(&scene)?;
            std::fs::create_dir_all(&out).map_err(|e| {
                anyhow::anyhow!("{}: cannot create the output folder: {e}", out.display())
            })?;
            check_writable(&out.join("profile.csv"))?;
            let s = Scene::load(&path)?;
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
                path.display(),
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
                path.display(),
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
            let path = resolve_scene(&image.scene)?;
            for p in [&image.out, &image.exr, &stats].into_iter().flatten() {
                check_writable(p)?;
            }
            let scene = Scene::load(&path)?;
            let prepared = prepare(&scene, &opts, Some(size(&image, &scene)))?;
            let start = std::time::Instant::now();
            let img = anisophong::eval::reference::render(&prepared, &opts)?;
            let frame = anisophong::Frame {
                width: img.width,
                height: img.height,
                radiance: img.radiance,
            };
            if let Some(p) = &image.out {
                write_png(&frame, p)?;
            }
            if let Some(p) = &image.exr {
                write_exr(&frame, p)?;
            }
            let seconds = start.elapsed().as_secs_f64();
            println!(
                "{}: CPU reference {} {}x{} in {seconds:.2} s",
                path.display(),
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
                write_json(
                    &serde_json::json!({
                        "scene": path.display().to_string(),
                        "options": opts,
                        "width": img.width,
                        "height": img.height,
                        "seconds": seconds,
                        "walk": walk,
                    }),
                    p,
                )?;
            }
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
