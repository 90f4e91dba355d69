//! Ground truth: a supersampled f64 CPU render (N samples per pixel over a box or disk
//! pixel filter, each a ray that finds its own triangle).
use super::*;

/// The flags of `anisophong reference`.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file, or the name of a shipped scene.
    scene: String,
    /// N: samples per pixel, 1..=65536. The box filter cuts the pixel into N equal-area
    /// strata in floor(sqrt N) rows (the N = S x S grid when N is a square) and jitters one
    /// sample in each; the disk filter places N on the antithetic spiral.
    #[arg(long, default_value_t = 256, value_parser = anisophong_samples::whole::<u32, 1, 65536>)]
    spp: u32,
    /// Render the truth on the mesh after the subdivision pre-pass of this depth (what the
    /// footprint pipeline draws with --max-subdiv D); 0 (default): the mesh as loaded.
    #[arg(long, default_value_t = 0, value_parser = anisophong_samples::whole::<u32, 0, 8>)]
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
    #[arg(long, default_value_t = 1, value_parser = anisophong_samples::whole::<u64, 0, { i64::MAX }>)]
    seed: u64,
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    width: Option<u32>,
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    height: Option<u32>,
    /// Write the linear radiance as OpenEXR float (alpha = coverage).
    #[arg(long)]
    exr: Option<PathBuf>,
    /// Write an sRGB PNG (after --exposure and --tonemap).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    tone: anisophong_samples::ToneArgs,
    /// Write statistics (samples per pixel, filter, triangles, CPU seconds) as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
}

pub fn run(
    Args {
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
        tone,
        stats,
    }: Args,
    limits: &InputLimits,
) -> anyhow::Result<()> {
    let source = resolve_scene(&scene)?;
    check_outputs(&[("--out", &out), ("--exr", &exr), ("--stats", &stats)])?;
    let transform = tone.transform()?;
    let mut o = anisophong::eval::truth::TruthOptions {
        spp,
        filter: filter.parse().map_err(anisophong_samples::usage)?,
        normals: truth.parse().map_err(anisophong_samples::usage)?,
        jitter: !no_jitter,
        seed,
        ..Default::default()
    };
    if let Some(r) = radius {
        o.radius = r;
    }
    let s = source.load(limits)?;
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
        outputs.png_with(&frame, &transform, p)?;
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
    Ok(())
}
