//! The textured scenes (issue 27): the checker plane at a grazing angle with a highlight and
//! the BoxTextured cube, each method of `methods::texture_methods` (Phong with its one fetch
//! trilinear and anisotropic, specaa, SSAA, the footprint method with each sample's fetch over
//! its share of the footprint) against the truth (256 jittered samples over the pixel square,
//! each on the surface its ray hits, the texture bilinear at full resolution: the
//! supersampling filters it). The figures: RMSE and interior RMSE as the trade table's, and
//! the GPU time (the median over rounds of the median of timed frames). A labelled contact
//! sheet per scene (`textures-SCENE.png`: each image above its error map), `textures.csv`,
//! and the table of docs/benchmarks/textures.md's texture block.
use std::fmt::Write as _;
use std::path::Path;

use anisophong::eval::metrics::{compare, Metrics};
use anisophong::eval::truth::{self, TruthOptions};
use anisophong::{Frame, Renderer};
use anisophong_samples::measure::{measure, measure_time, WarmScene};
use anisophong_samples::methods::texture_methods;
use serde::{Deserialize, Serialize};

/// The textured scenes and their sizes (the shipped scenes' own).
pub const SCENES: [(&str, (u32, u32)); 2] =
    [("textured-plane", (320, 240)), ("box-textured", (320, 240))];

/// docs/benchmarks/textures.md's markers of the texture block (`bench --textures` rewrites it alone).
pub const BEGIN: &str =
    "<!-- bench:textures:begin (written by `make bench` or `bench --textures`; edit outside) -->";
pub const END: &str = "<!-- bench:textures:end -->";

/// One method on one textured scene.
#[derive(Serialize, Deserialize, Clone)]
pub struct TextureRow {
    pub scene: String,
    pub method: String,
    pub width: u32,
    pub height: u32,
    pub truth_spp: u32,
    /// The median over rounds of each round's median GPU ms per frame.
    pub gpu_ms_median: f64,
    pub metrics: Metrics,
}

/// What a texture run is: timing rounds, timed frames per round, the truth's samples.
pub struct TexturePlan {
    pub rounds: usize,
    pub frames: usize,
    pub spp: u32,
}

/// Measure every texture method on every textured scene: the rows, and the strips written to
/// `out_dir`.
pub fn measure_all(
    renderer: &Renderer,
    plan: &TexturePlan,
    cache: &Path,
    out_dir: &Path,
) -> anyhow::Result<Vec<TextureRow>> {
    let methods = texture_methods();
    let mut rows = Vec::new();
    for (name, size) in SCENES {
        let scene = anisophong_samples::load_scene(name)?;
        let topts = TruthOptions {
            spp: plan.spp,
            ..anisophong_samples::measure::box_truth_options(&scene, plan.spp)
        };
        // The mesh as loaded: the plane and the cube are flat, and the subdivision pre-pass
        // splits none of their triangles.
        let prepared = truth::prepare_mesh(&scene, 0, size)?;
        let (t, _) = truth::cached(&prepared, &topts, cache, true)?;
        let mut warm = WarmScene::new(scene.clone(), size);
        let mut images: Vec<Frame> = Vec::new();
        let first = rows.len();
        let mut times: Vec<Vec<f64>> = Vec::new();
        for m in &methods {
            let got = measure(renderer, &mut warm, m, plan.frames)?;
            let metrics = compare(&got.frame, &t);
            times.push(vec![got.gpu_ms().0]);
            rows.push(TextureRow {
                scene: name.into(),
                method: m.label.clone(),
                width: size.0,
                height: size.1,
                truth_spp: plan.spp,
                gpu_ms_median: f64::NAN,
                metrics,
            });
            images.push(got.frame);
        }
        // The further rounds, every method once per round.
        for _ in 1..plan.rounds {
            for (m, ts) in methods.iter().zip(&mut times) {
                ts.push(measure_time(renderer, &mut warm, m, plan.frames)?.0);
            }
        }
        for (r, ts) in rows[first..].iter_mut().zip(&mut times) {
            ts.sort_by(f64::total_cmp);
            r.gpu_ms_median = ts[ts.len() / 2];
            eprintln!(
                "  textures {name:<15} {:<36} {:>8.3} ms  rmse {:.5}  interior {:.5}",
                r.method, r.gpu_ms_median, r.metrics.rmse, r.metrics.interior_rmse
            );
        }
        let panels: Vec<(crate::pictures::Panel<'_>, &Frame)> = rows[first..]
            .iter()
            .zip(&images)
            .map(|(r, f)| {
                let detail = format!(
                    "{} ms, RMSE {:.4}",
                    anisophong_samples::labels::plain_ms(r.gpu_ms_median),
                    r.metrics.rmse
                );
                let title = r.method.clone();
                (
                    crate::pictures::Panel {
                        title,
                        detail,
                        frame: f,
                    },
                    &t,
                )
            })
            .collect();
        crate::pictures::contact_sheet(
            &out_dir.join(format!("textures-{name}.png")),
            &format!("{name}: truth, {} spp", plan.spp),
            &t,
            &panels,
        )?;
    }
    Ok(rows)
}

/// The texture block of docs/benchmarks/textures.md: per scene, each method's time, its error and how it
/// compares with Phong's anisotropic fetch.
pub fn table(rows: &[TextureRow], device: &str, plan: &TexturePlan, command: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "\n### Textures (`{command}`)\n");
    let _ = writeln!(s, "Device: {device}. Truth: {} jittered samples per pixel over the pixel square, the texture bilinear at full resolution;", plan.spp);
    let _ = writeln!(s, "RMSE over covered pixels, interior away from silhouettes. GPU ms: the median over {} rounds of the median of {} timed frames.", plan.rounds, plan.frames);
    let _ = writeln!(
        s,
        "Contact sheets: `textures-SCENE.png` in docs/ (each image above its error map).\n"
    );
    for (name, size) in SCENES {
        let sr: Vec<&TextureRow> = rows.iter().filter(|r| r.scene == name).collect();
        if sr.is_empty() {
            continue;
        }
        let phong = sr
            .iter()
            .find(|r| r.method == "phong anisotropic")
            .map_or(f64::NAN, |r| r.metrics.rmse);
        let _ = writeln!(
            s,
            "**{name}** ({}x{}, [contact sheet](../textures-{name}.png))\n",
            size.0, size.1
        );
        let _ = writeln!(
            s,
            "| method | GPU ms | RMSE | interior RMSE | RMSE / Phong anisotropic's |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for r in sr {
            let _ = writeln!(
                s,
                "| {} | {} | {:.5} | {:.5} | {:.2} |",
                r.method,
                anisophong_samples::labels::plain_ms(r.gpu_ms_median),
                r.metrics.rmse,
                r.metrics.interior_rmse,
                r.metrics.rmse / phong
            );
        }
        let _ = writeln!(s);
    }
    s
}

/// The texture rows as CSV.
pub fn write_csv(path: &Path, rows: &[TextureRow]) -> anyhow::Result<()> {
    let mut s = String::from(
        "scene,method,width,height,truth_spp,gpu_ms_median,rmse,interior_rmse,silhouette_rmse\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.4},{:.6},{:.6},{:.6}",
            r.scene,
            r.method,
            r.width,
            r.height,
            r.truth_spp,
            r.gpu_ms_median,
            r.metrics.rmse,
            r.metrics.interior_rmse,
            r.metrics.silhouette_rmse
        );
    }
    std::fs::write(path, s).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
