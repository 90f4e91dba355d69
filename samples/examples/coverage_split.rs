//! Where walking gains or loses against hybrid, split by the truth's coverage: the f64 twin's
//! renders of `--edge hybrid` and `--edge walk` at K samples against the bench's cached box
//! truth (256 spp, `measure::box_truth_options`, on the subdivided mesh the two draw), summed
//! squared error per category: pixels the truth covers only in part (the silhouette, where it mixes
//! the background in), fully covered pixels within 2 px of a silhouette, and the interior.
//!
//! `cargo run --release -p anisophong-samples --example coverage_split -- SCENE WIDTH HEIGHT K`
//! (the truth is read from, or rendered into, out/cache, as `make bench` does).
use std::path::Path;

use anisophong::eval::metrics::silhouette_band;
use anisophong::eval::reference;
use anisophong::eval::truth;
use anisophong::{prepare, Edge, Mode, ShadingOptions};
use anisophong_samples::measure::box_truth_options;

fn main() -> anyhow::Result<()> {
    let (name, size, k) =
        anisophong_samples::scene_size_k_args("coverage_split SCENE WIDTH HEIGHT K")?;
    let scene = anisophong_samples::load_scene(&name)?;
    let mut opts = ShadingOptions::new(Mode::Aniso);
    opts.samples = k;
    let topts = box_truth_options(&scene, 256);
    let tp = truth::prepare_mesh(&scene, opts.max_subdiv, size)?;
    let (t, _) = truth::cached(&tp, &topts, Path::new("out/cache"), true)?;
    let band = silhouette_band(&t, 2);
    let mut renders = Vec::new();
    for edge in [Edge::Hybrid, Edge::Walk] {
        let mut o = opts.clone();
        o.edge = edge;
        renders.push(reference::render(&prepare(&scene, &o, Some(size))?, &o)?.radiance);
    }
    const NAMES: [&str; 3] = [
        "partial coverage",
        "covered, within 2 px of a silhouette",
        "interior",
    ];
    // Per category: pixels, summed squared error (hybrid, walk), pixels where walk is worse,
    // summed signed error (hybrid, walk).
    let mut n = [0usize; 3];
    let mut sq = [[0f64; 2]; 3];
    let mut worse = [0usize; 3];
    let mut signed = [[0f64; 2]; 3];
    for i in 0..t.radiance.len() {
        if renders[0][i][3] == 0.0 {
            continue;
        }
        let cat = if t.radiance[i][3] < 1.0 {
            0
        } else if band[i] {
            1
        } else {
            2
        };
        n[cat] += 1;
        let mut e = [0f64; 2];
        for (m, r) in renders.iter().enumerate() {
            for (v, tv) in r[i].iter().zip(&t.radiance[i]).take(3) {
                let d = *v as f64 - *tv as f64;
                e[m] += d * d;
                signed[cat][m] += d / 3.0;
            }
            sq[cat][m] += e[m];
        }
        worse[cat] += usize::from(e[1] > e[0]);
    }
    println!("{name} {}x{} K = {k}: hybrid / walk", size.0, size.1);
    for c in 0..3 {
        let m = n[c].max(1) as f64;
        println!(
            "  {}: {} px, summed squared error {:.4} / {:.4}, walk worse in {} px, mean signed \
             error {:+.5} / {:+.5}",
            NAMES[c],
            n[c],
            sq[c][0],
            sq[c][1],
            worse[c],
            signed[c][0] / m,
            signed[c][1] / m
        );
    }
    Ok(())
}
