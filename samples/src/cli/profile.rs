//! Time every mode and sample count on one warm GPU scene (GPU timestamps and pipeline
//! statistics): DIR/profile.csv, DIR/profile.json and DIR/profile.png.
use super::*;

/// The flags of `anisophong profile`.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file, or the name of a shipped scene.
    scene: String,
    /// Output folder.
    #[arg(long, default_value = "out/profile")]
    out: PathBuf,
    /// Timed frames per configuration, after one warm-up frame.
    #[arg(long, default_value_t = 10, value_parser = anisophong_samples::whole::<usize, 1, 1000>)]
    frames: usize,
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    width: Option<u32>,
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    height: Option<u32>,
    #[command(flatten)]
    gpu: DeviceArgs,
}

pub fn run(
    Args {
        scene,
        out,
        frames,
        width,
        height,
        gpu: device,
    }: Args,
    limits: &InputLimits,
) -> anyhow::Result<()> {
    if !(1..=1000).contains(&frames) {
        return Err(anisophong_samples::usage_error(format!(
            "--frames {frames} is out of range; it must be from 1 to 1000"
        )));
    }
    let source = resolve_scene(&scene)?;
    std::fs::create_dir_all(&out)
        .map_err(|e| anyhow::anyhow!("{}: cannot create the output folder: {e}", out.display()))?;
    check_writable(&out.join("profile.csv"))?;
    let s = source.load(limits)?;
    let size = (width.unwrap_or(s.width), height.unwrap_or(s.height));
    let cache = device.pipeline_cache()?;
    let gpu = device.gpu()?;
    for note in anisophong_samples::load_pipeline_cache(&gpu, cache.as_deref())? {
        eprintln!("note: {note}");
    }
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
    let rows = anisophong_samples::profile::run(&renderer, &mut warm, &scene, frames, &out)?;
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
    // Taken while the device lives, written after its teardown's messages are counted.
    let taken = anisophong_samples::take_pipeline_cache(renderer.gpu(), cache.as_deref());
    drop(renderer);
    if counts.errors() > 0 {
        anyhow::bail!("the validation layer reported {} error(s)", counts.errors());
    }
    if let Some(note) = taken.and_then(|t| t.write()) {
        eprintln!("note: {note}");
    }
    Ok(())
}
