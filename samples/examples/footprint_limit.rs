//! How far a render is from the footprint method's limit: the bench's cached box truth (256
//! spp) against the ray-cast reference over the footprint disk (each sample on the surface its
//! ray really hits) at 16 samples, jittered and not, and at 256 (the disk filter's own limit),
//! and against any EXR renders given (e.g. `render SCENE --exr F`). Prints whole-image and
//! interior RMSE of each, and writes an error map per image into `OUT_DIR`
//! (`err-NAME.png`, black 0 to yellow `0.05`).
//!
//! `cargo run --release -p anisophong-samples --example footprint_limit -- SCENE WIDTH HEIGHT
//! OUT_DIR [RENDER.exr ...]`
use std::path::Path;

use anisophong::eval::metrics::{compare, error_map};
use anisophong::eval::truth::{self, Filter, TruthOptions};
use anisophong::render::Frame;
use anisophong_samples::measure::box_truth_options;
use anyhow::{bail, Context};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [name, w, h, out, renders @ ..] = args.as_slice() else {
        bail!("usage: footprint_limit SCENE WIDTH HEIGHT OUT_DIR [RENDER.exr ...]");
    };
    let size: (u32, u32) = (
        w.parse().context("WIDTH must be a whole number")?,
        h.parse().context("HEIGHT must be a whole number")?,
    );
    let out = Path::new(out);
    std::fs::create_dir_all(out)?;
    let scene = anisophong_samples::load_scene(name)?;
    let topts = box_truth_options(&scene, 256);
    let tp = truth::prepare_mesh(&scene, 0, size)?;
    let (t, _) = truth::cached(&tp, &topts, Path::new("out/cache"), true)?;
    let mut images: Vec<(String, Frame)> = Vec::new();
    for (label, spp, jitter) in [
        ("disk-16", 16, true),
        ("disk-16-fixed", 16, false),
        ("disk-256", 256, true),
    ] {
        let o = TruthOptions {
            spp,
            filter: Filter::Disk,
            jitter,
            ..topts.clone()
        };
        let (f, _) = truth::cached(&tp, &o, Path::new("out/cache"), false)?;
        images.push((label.into(), f));
    }
    for r in renders {
        let f = anisophong::output::read_exr(Path::new(r))?;
        if (f.width, f.height) != size {
            bail!("{r}: {}x{}, not {}x{}", f.width, f.height, size.0, size.1);
        }
        let stem = Path::new(r)
            .file_stem()
            .map_or("render".into(), |s| s.to_string_lossy().into_owned());
        images.push((stem, f));
    }
    println!(
        "{name} {}x{} against the box truth (256 spp)",
        size.0, size.1
    );
    for (label, f) in &images {
        let m = compare(f, &t);
        println!(
            "  {label:<28} RMSE {:.5}  interior {:.5}  silhouette band {:.5}",
            m.rmse, m.interior_rmse, m.silhouette_rmse
        );
        let errors = anisophong::eval::metrics::pixel_errors(f, &t);
        let mut worst: Vec<usize> = (0..errors.len()).collect();
        worst.sort_by(|a, b| errors[*b].total_cmp(&errors[*a]));
        let total: f64 = errors.iter().map(|e| e * e).sum();
        let top: f64 = worst
            .iter()
            .take(errors.len() / 100)
            .map(|i| errors[*i].powi(2))
            .sum();
        println!(
            "    worst 1% of pixels hold {:.0}% of the squared error; worst:",
            100.0 * top / total
        );
        for i in worst.iter().take(6) {
            let (x, y) = (*i as u32 % size.0, *i as u32 / size.0);
            println!(
                "      ({x}, {y}) error {:.4}: {:?} truth {:?}",
                errors[*i], f.radiance[*i], t.radiance[*i]
            );
        }
        error_map(f, &t, 0.05).save(out.join(format!("err-{label}.png")))?;
    }
    Ok(())
}
