//! The CPU f64 twin of a GPU mode (pixel centres, the same shading decisions): the oracle
//! of the tests.
use super::*;

/// The flags of `anisophong cpu`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    image: ImageArgs,
}

pub fn run(Args { image }: Args, limits: &InputLimits) -> anyhow::Result<()> {
    let (opts, source) = image.begin(&[])?;
    let scene = source.load(limits)?;
    let prepared = prepare(&scene, &opts, Some(image.size(&scene)))?;
    let start = std::time::Instant::now();
    let img = anisophong::eval::reference::render(&prepared, &opts)?;
    let frame = anisophong::Frame {
        width: img.width,
        height: img.height,
        radiance: img.radiance,
    };
    let mut outputs = Outputs::new();
    image.stage_images(&frame, &mut outputs)?;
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
    let cands = &img.candidates;
    if cands.pixels > 0 {
        println!(
            "deferred candidate walk: {:.2} candidates per shaded pixel ({} pixels, {} mixed); \
             of {} samples {} inside a candidate, {} found by a walk, {} the background; {:.2} \
             walks per sample",
            cands.candidates as f64 / cands.pixels as f64,
            cands.pixels,
            cands.mixed,
            cands.samples,
            cands.direct,
            cands.walked_hits,
            cands.background,
            cands.walks as f64 / cands.samples.max(1) as f64
        );
    }
    if let Some(p) = &image.stats {
        let walk = (opts.edge == anisophong::Edge::Walk).then_some(w);
        let candidates = (cands.pixels > 0).then_some(cands);
        outputs.json(
            &serde_json::json!({
                "scene": source.display(),
                "options": opts,
                "width": img.width,
                "height": img.height,
                "seconds": seconds,
                "walk": walk,
                "candidates": candidates,
            }),
            p,
        )?;
    }
    outputs.commit()?;
    Ok(())
}
