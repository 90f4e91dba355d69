//! Sample: the wavy plane at a grazing angle with a tight highlight, rendered as Phong and as
//! anisotropic Phong with K = 4, 16 and 64 samples, in one 2 x 2 picture (Phong top left,
//! then K = 4 top right, K = 16 bottom left, K = 64 bottom right), each panel labelled with
//! its method and GPU time.
//!
//!     cargo run --release -p anisophong-samples --bin grazing -- --out docs/grazing.png --frames 20
use std::path::PathBuf;

use anisophong::output::{check_writable, to_rgb8, write_rgb_png};
use anisophong::{prepare, FrameCount, Gpu, GpuDesc, Mode, Normals, Renderer, ShadingOptions};
use anisophong_samples::labels::{draw_labels, label};
use clap::Parser;

#[derive(Parser)]
struct Args {
    /// Output PNG (2 x 2 panels).
    #[arg(long, default_value = "out/grazing.png")]
    out: PathBuf,
    /// Timed frames per method (after one warm-up frame).
    #[arg(long, default_value_t = 20)]
    frames: usize,
    /// Pick the device whose name contains this.
    #[arg(long)]
    device: Option<String>,
}

fn main() -> anyhow::Result<()> {
    // Before any thread: an interrupted run leaves no staged `.tmp` output behind.
    anisophong::output::remove_staged_outputs_on_signals()?;
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let args: Args = anisophong_samples::parse_command_line();
    check_writable(&args.out)?;
    let scene = anisophong_samples::load_scene("wavy-grazing")?;
    let renderer = Renderer::new(Gpu::new(&GpuDesc {
        validation: false,
        device: args.device,
        display: None,
    })?);
    let mut phong = ShadingOptions::new(Mode::Phong);
    phong.normals = Normals::Quadratic;
    let mut runs = vec![("phong (quadratic normals)".to_string(), phong)];
    for k in [4, 16, 64] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.samples = k;
        runs.push((format!("aniso K = {k}"), o));
    }
    let (w, h) = (scene.width, scene.height);
    let head = 22u32;
    let mut sheet = image::RgbImage::from_pixel(2 * w, 2 * (h + head), image::Rgb([255, 255, 255]));
    let mut labels = Vec::new();
    println!(
        "| method | GPU ms (median of {}) | min | max |",
        args.frames
    );
    println!("|---|---|---|---|");
    for (i, (name, o)) in runs.iter().enumerate() {
        let prepared = prepare(&scene, o, None)?;
        let (frame, stats) = renderer.render(&prepared, o, FrameCount(args.frames))?;
        let panel = to_rgb8(&frame);
        let (x, y) = (i as u32 % 2 * w, i as u32 / 2 * (h + head));
        image::imageops::replace(&mut sheet, &panel, x as i64, (y + head) as i64);
        let ms = stats
            .gpu_ms
            .as_ref()
            .map_or("no timestamps".to_string(), |t| {
                format!("{:.2} GPU ms", t.median_ms)
            });
        labels.push(label(
            format!("{name}: {ms} on {}", stats.device),
            (x + 4, y + 4),
            13.0,
        ));
        match stats.gpu_ms {
            Some(t) => println!(
                "| {name} | {:.2} | {:.2} | {:.2} |",
                t.median_ms, t.min_ms, t.max_ms
            ),
            None => println!("| {name} | no timestamps | | |"),
        }
        if i == 0 {
            eprintln!(
                "device: {} ({}), {}x{}, {} triangles",
                stats.device, stats.driver, w, h, stats.triangles
            );
        }
    }
    anisophong_samples::labels::register_font()?;
    draw_labels(&mut sheet, &labels)?;
    write_rgb_png(&sheet, &args.out)?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
