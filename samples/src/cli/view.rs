//! Open a window and present the scene live (winit, a Vulkan swapchain). Keys: drag to
//! orbit, wheel to zoom, M next mode, K / J double / halve K (or s), E next edge policy,
//! G geometry / storage stage, A toggle --msaa 4, T toggle --taa, Esc quit. The title
//! shows the mode, its options and the GPU ms from timestamps.
use super::*;

/// The flags of `anisophong view`.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file, or the name of a shipped scene (samples/scenes/NAME.toml).
    scene: String,
    /// Window width (the scene's by default).
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    width: Option<u32>,
    /// Window height (the scene's by default).
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    height: Option<u32>,
    #[command(flatten)]
    shading: ShadingArgs,
    #[command(flatten)]
    tone: ToneArgs,
    /// Presentation: fifo (default, vsync), mailbox or immediate, where the device offers
    /// it.
    #[arg(long, default_value = "fifo")]
    present: String,
    /// Present N frames and exit (no person needed).
    #[arg(long, value_parser = anisophong_samples::whole::<usize, 1, 1_000_000>)]
    frames: Option<usize>,
    /// With --frames N: turn the camera by DEG over the frames as `render --orbit` does
    /// (frame i of N at DEG * i / N).
    #[arg(long, default_value_t = 0.0, value_parser = finite_degrees)]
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
    #[command(flatten)]
    gpu: DeviceArgs,
}

pub fn run(
    Args {
        scene,
        width,
        height,
        shading,
        tone,
        present,
        frames,
        orbit,
        screenshot,
        stats,
        resize_at,
        keys,
        gpu: device,
    }: Args,
    limits: &InputLimits,
) -> anyhow::Result<()> {
    if let Some(n) = frames {
        if !(1..=1_000_000).contains(&n) {
            return Err(anisophong_samples::usage_error(format!(
                "--frames {n} is out of range; it must be from 1 to 1000000"
            )));
        }
    }
    let options = shading.options().map_err(anisophong_samples::usage)?;
    let output = tone.transform()?;
    let source = resolve_scene(&scene)?;
    check_outputs(&[("--screenshot", &screenshot), ("--stats", &stats)])?;
    // The scene is read here first, so that a bad file gets the sentence `render`
    // gives, before any window opens.
    let loaded = source.load(limits)?;
    let size = (
        width.unwrap_or(loaded.width),
        height.unwrap_or(loaded.height),
    );
    if size.0 == 0 || size.1 == 0 || size.0 > 16384 || size.1 > 16384 {
        return Err(anisophong_samples::usage_error(format!(
            "window size {}x{} is out of range; each side must be from 1 to 16384",
            size.0, size.1
        )));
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
        validation: device.validation,
        pipeline_cache: device.pipeline_cache()?,
        device: device.device,
        output,
    })?;
    Ok(())
}
