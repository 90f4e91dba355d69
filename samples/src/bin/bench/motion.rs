//! The motion sequences (issue: the peer a game would pick): for every scene, a camera orbit
//! of 32 frames (a warm-up frame and 31 timed, read back one by one) at two speeds, still
//! and turning half a degree per frame, of the methods of `methods::motion_methods` (Phong,
//! specaa, SSAA 2 x 2, deferred walking K = 16, and TAA over Phong and over deferred
//! walking). Each of frames 8-31 is compared with the truth of its own view: the trade
//! table's truth (256 spp) for the still camera, a 64-spp truth per frame for the turning one
//! (cached). The figures: the mean RMSE and interior RMSE over those frames, the excess
//! flicker (the frame-to-frame change beyond the truth's, as the slide measures it), and the
//! GPU time per frame (the median of the timed frames; TAA's resolve included). A strip of
//! frames 24-31 of the turning orbit per scene, labelled.
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use anisophong::eval::metrics::{compare, Metrics};
use anisophong::eval::truth::{self, TruthOptions};
use anisophong::render::{FramePlan, Technique};
use anisophong::{prepare, Frame, Renderer, Scene};
use anisophong_samples::methods::Method;
use serde::{Deserialize, Serialize};

use crate::{excess_flicker, SceneSpec};

/// Frames of a sequence: the warm-up frame (which starts TAA's history) and 31 timed.
pub const FRAMES: usize = 32;
/// The first frame measured (TAA has had 8 frames to accumulate).
pub const FIRST_MEASURED: usize = 8;
/// The speeds: (name, degrees per frame).
pub const SPEEDS: [(&str, f64); 2] = [("still", 0.0), ("turning", 0.5)];
/// The third sequence: the camera still, every object spinning this many degrees a frame
/// about its y axis (`spin_deg_per_frame`), so TAA reprojects by the objects' motion.
pub const SPIN: (&str, f64) = ("spinning", 0.5);

/// One method at one speed on one scene.
#[derive(Serialize, Deserialize, Clone)]
pub struct MotionRow {
    pub scene: String,
    pub speed: String,
    pub deg_per_frame: f64,
    pub family: String,
    pub option: String,
    pub method: String,
    pub width: u32,
    pub height: u32,
    /// Frames compared with their truths (frames 8-31).
    pub frames_measured: usize,
    /// The truth's samples per pixel.
    pub truth_spp: u32,
    /// The median GPU time per frame, ms.
    pub gpu_ms_median: f64,
    /// Mean over the measured frames of the whole-image RMSE against each frame's truth.
    pub rmse: f64,
    /// Likewise away from silhouettes.
    pub interior_rmse: f64,
    /// The last frame's figures against its truth.
    pub last: Metrics,
    /// Mean excess frame-to-frame change over the truth's (measured frames).
    pub excess_flicker: f64,
}

/// What the motion sequences of a run are.
pub struct MotionPlan {
    pub frames: usize,
    pub first_measured: usize,
    /// The turning camera's per-frame truth.
    pub spp: u32,
}

/// The sequences of `methods` on `scene` at both speeds, and on `spinning` (the scene with
/// every object spinning, [`SPIN`]) from the still camera: their rows, and the strip of the
/// turning orbit written to `out_dir/motion-SCENE.png`. `still_truth` is the trade table's
/// truth of the scene's camera.
pub fn measure(
    renderer: &Renderer,
    (spec, scene, spinning): (&SceneSpec, &Scene, &Scene),
    methods: &[Method],
    (still_truth, topts, still_spp): (&Frame, &TruthOptions, u32),
    plan: &MotionPlan,
    cache: &Path,
    out_dir: &Path,
) -> anyhow::Result<Vec<MotionRow>> {
    let size = spec.size;
    let timed = plan.frames - 1;
    let mut rows = Vec::new();
    let mut strip: Vec<(String, Vec<Frame>)> = Vec::new();
    // Uploaded once per method; every sequence draws it with the camera of its frames.
    let mut uploads = Vec::new();
    for m in methods {
        let p = Arc::new(prepare(scene, &m.opts, Some(size))?);
        uploads.push((renderer.upload(&p)?, Technique::new(&m.opts)?));
    }
    let seq = Sequences {
        renderer,
        spec,
        methods,
        plan,
        still_spp,
    };
    for (speed, deg) in SPEEDS {
        let orbit = FramePlan::orbit(timed, deg * timed as f64);
        // The truths of the measured frames.
        let measured: Vec<Frame> = if deg == 0.0 {
            vec![still_truth.clone(); plan.frames - plan.first_measured]
        } else {
            let tt = TruthOptions {
                spp: plan.spp,
                ..topts.clone()
            };
            // One preparation of the scene (the mesh as loaded), seen from each frame's camera.
            let prepared = truth::prepare_mesh(scene, 0, size)?;
            let mut v = Vec::new();
            for i in plan.first_measured..plan.frames {
                let p = Arc::new(prepared.seen_from(&orbit.camera(&scene.camera, i)));
                v.push(truth::cached(&p, &tt, cache, false)?.0);
            }
            v
        };
        if deg != 0.0 {
            strip.push((
                format!("truth ({} spp)", plan.spp),
                measured.iter().rev().take(8).rev().cloned().collect(),
            ));
        }
        for (row, frames) in seq.rows(&uploads, &orbit, &measured, (speed, deg))? {
            if deg != 0.0 {
                strip.push((
                    format!(
                        "{}\nRMSE {:.4}, flicker {:.4}",
                        row.method, row.rmse, row.excess_flicker
                    ),
                    frames.iter().rev().take(8).rev().cloned().collect(),
                ));
            }
            rows.push(row);
        }
    }
    // The objects spinning before a still camera: each measured frame's truth is the scene
    // posed at that frame (`Scene::at_frame`), the mesh as loaded.
    let tt = TruthOptions {
        spp: plan.spp,
        ..topts.clone()
    };
    let mut measured = Vec::new();
    for i in plan.first_measured..plan.frames {
        let p = Arc::new(truth::prepare_mesh(&spinning.at_frame(i), 0, size)?);
        measured.push(truth::cached(&p, &tt, cache, false)?.0);
    }
    let mut spun = Vec::new();
    for m in methods {
        let p = Arc::new(prepare(spinning, &m.opts, Some(size))?);
        spun.push((renderer.upload(&p)?, Technique::new(&m.opts)?));
    }
    let still = FramePlan::still(timed);
    rows.extend(
        seq.rows(&spun, &still, &measured, SPIN)?
            .into_iter()
            .map(|(row, _)| row),
    );
    // The strip's frames: the last eight measured (fewer with --quick).
    let first = plan.frames - (plan.frames - plan.first_measured).min(8);
    crate::pictures::frame_strip(
        &out_dir.join(format!("motion-{}.png", spec.name)),
        &format!(
            "frames {first}-{} of the orbit turning {} degrees a frame, middle crop x{{zoom}}",
            plan.frames - 1,
            SPEEDS[1].1
        ),
        &strip,
    )?;
    Ok(rows)
}

/// What every sequence of a scene shares.
struct Sequences<'a> {
    renderer: &'a Renderer,
    spec: &'a SceneSpec,
    methods: &'a [Method],
    plan: &'a MotionPlan,
    /// The still camera's truth's samples per pixel (the trade table's).
    still_spp: u32,
}

impl Sequences<'_> {
    /// Each method's sequence of `frames` (its upload in `uploads`) against the truths of its
    /// measured frames: its row at `speed` and its measured frames.
    fn rows(
        &self,
        uploads: &[(anisophong::render::GpuScene, Technique)],
        frames: &FramePlan,
        measured: &[Frame],
        (speed, deg): (&str, f64),
    ) -> anyhow::Result<Vec<(MotionRow, Vec<Frame>)>> {
        let mut out = Vec::new();
        for (m, (up, t)) in self.methods.iter().zip(uploads) {
            let (all, stats) = self.renderer.render_sequence(up, t, frames)?;
            let frames = all[self.plan.first_measured..].to_vec();
            let compared: Vec<Metrics> = frames
                .iter()
                .zip(measured)
                .map(|(f, t)| compare(f, t))
                .collect();
            let n = compared.len().max(1) as f64;
            let (size, spp) = (self.spec.size, self.plan.spp);
            let row = MotionRow {
                scene: self.spec.name.into(),
                speed: speed.into(),
                deg_per_frame: deg,
                family: m.family.name().into(),
                option: m.option.clone(),
                method: m.label.clone(),
                width: size.0,
                height: size.1,
                frames_measured: frames.len(),
                truth_spp: if speed == SPEEDS[0].0 {
                    self.still_spp
                } else {
                    spp
                },
                gpu_ms_median: stats.gpu_ms.as_ref().map_or(f64::NAN, |t| t.median_ms),
                rmse: compared.iter().map(|c| c.rmse).sum::<f64>() / n,
                interior_rmse: compared.iter().map(|c| c.interior_rmse).sum::<f64>() / n,
                last: compared.last().copied().unwrap_or_default(),
                excess_flicker: excess_flicker(&frames, measured),
            };
            eprintln!(
                "  motion {speed:<8} {:<26} {:>8.3} ms  rmse {:.5}  interior {:.5}  flicker {:.5}",
                m.label, row.gpu_ms_median, row.rmse, row.interior_rmse, row.excess_flicker
            );
            out.push((row, frames));
        }
        Ok(out)
    }
}

/// The rows of the plots for the TAA sequences: each TAA method at each speed one point (its
/// mean RMSE and interior RMSE over the measured frames, its GPU time per frame), the family
/// `taa` with the option "METHOD SPEED".
pub fn plot_rows(rows: &[MotionRow]) -> Vec<crate::Row> {
    rows.iter()
        .filter(|r| r.family == anisophong_samples::methods::Family::Taa.name())
        .map(|r| crate::Row {
            scene: r.scene.clone(),
            family: r.family.clone(),
            option: format!("{} {}", r.option, r.speed),
            method: format!("{} {}", r.method, r.speed),
            param: 1,
            truth: String::new(),
            filter: "box".into(),
            truth_mesh: "loaded".into(),
            width: r.width,
            height: r.height,
            triangles: 0,
            gpu_ms_median: r.gpu_ms_median,
            gpu_ms_min: r.gpu_ms_median,
            gpu_ms_max: r.gpu_ms_median,
            frames: r.frames_measured,
            rounds: 1,
            fragment_invocations_per_covered_pixel: 0.0,
            shading_evaluations_per_covered_pixel: 0.0,
            metrics: Metrics {
                rmse: r.rmse,
                interior_rmse: r.interior_rmse,
                ..r.last
            },
            flip_mean: 0.0,
            disk_rmse: 0.0,
            disk_interior_rmse: 0.0,
            loaded_rmse: r.rmse,
            loaded_interior_rmse: r.interior_rmse,
            excess_flicker: Some(r.excess_flicker),
            shading_passes_ms: Vec::new(),
        })
        .collect()
}

/// The motion table of docs/benchmarks/tradeoff.md: per scene, each method's time per frame and its error
/// and flicker still and turning.
pub fn table(rows: &[MotionRow], scenes: &[SceneSpec], plan: &MotionPlan) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "\n### Motion: TAA against the method (`make bench`)\n");
    let _ = writeln!(s, "A camera orbit of {} frames (a warm-up frame, then {} timed, read back one by one), still and turning {} degrees a frame;", plan.frames, plan.frames - 1, SPEEDS[1].1);
    let _ = writeln!(s, "frames {}-{} compared with the truth of their own view (still: the table's truth; turning: {} spp per frame). RMSE: the mean over", plan.first_measured, plan.frames - 1, plan.spp);
    let _ = writeln!(s, "those frames; flicker: the frame-to-frame change beyond the truth's (as the slide's). Spinning: the camera still, every object turning {} degrees a frame", SPIN.1);
    let _ = writeln!(s, "about its y axis (`spin_deg_per_frame`), each measured frame against the truth of its pose ({} spp); TAA reprojects it by the objects' motion (the motion pass).", plan.spp);
    let _ = writeln!(
        s,
        "TAA: `--taa` (alpha 0.2, the variance clamp, Halton (2, 3)"
    );
    let _ = writeln!(
        s,
        "jitter); its GPU time includes the resolve. Strips: `motion-SCENE.png` in docs/.\n"
    );
    for spec in scenes {
        let sr: Vec<&MotionRow> = rows.iter().filter(|r| r.scene == spec.name).collect();
        if sr.is_empty() {
            continue;
        }
        let _ = writeln!(
            s,
            "**{}** ({}x{}, [strip](../motion-{}.png))\n",
            spec.name, spec.size.0, spec.size.1, spec.name
        );
        let _ = writeln!(s, "| method | GPU ms / frame | still RMSE | still interior | still flicker | turning RMSE | turning interior | turning flicker | spinning RMSE | spinning interior | spinning flicker |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
        let mut labels: Vec<&str> = Vec::new();
        for r in &sr {
            if !labels.contains(&r.method.as_str()) {
                labels.push(&r.method);
            }
        }
        for label in labels {
            let at = |speed: &str| sr.iter().find(|r| r.method == label && r.speed == speed);
            let (Some(still), Some(turning)) = (at(SPEEDS[0].0), at(SPEEDS[1].0)) else {
                continue;
            };
            let spinning = at(SPIN.0).map_or("| - | - | -".to_string(), |r| {
                format!(
                    "| {:.5} | {:.5} | {:.5}",
                    r.rmse, r.interior_rmse, r.excess_flicker
                )
            });
            let _ = writeln!(
                s,
                "| {label} | {} | {:.5} | {:.5} | {:.5} | {:.5} | {:.5} | {:.5} {spinning} |",
                anisophong_samples::labels::plain_ms(still.gpu_ms_median),
                still.rmse,
                still.interior_rmse,
                still.excess_flicker,
                turning.rmse,
                turning.interior_rmse,
                turning.excess_flicker
            );
        }
        let _ = writeln!(s);
    }
    s
}

/// The motion rows as CSV.
pub fn write_csv(path: &Path, rows: &[MotionRow]) -> anyhow::Result<()> {
    let mut s = String::from(
        "scene,speed,deg_per_frame,method,width,height,frames_measured,truth_spp,gpu_ms_median,rmse,interior_rmse,last_rmse,excess_flicker\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{:.4},{:.6},{:.6},{:.6},{:.6}",
            r.scene,
            r.speed,
            r.deg_per_frame,
            r.method,
            r.width,
            r.height,
            r.frames_measured,
            r.truth_spp,
            r.gpu_ms_median,
            r.rmse,
            r.interior_rmse,
            r.last.rmse,
            r.excess_flicker
        );
    }
    std::fs::write(path, s).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
