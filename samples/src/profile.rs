//! `anisophong profile SCENE`: every method of the benchmark (each mode, sample count and
//! option) on one warm GPU scene, timed with GPU timestamps and pipeline statistics; a CSV,
//! a JSON and a plot, with the device and driver named. The measurement is the benchmark's
//! (`measure`); the profile leaves out the ground truth, so it is quick on any device.
use std::fmt::Write as _;
use std::path::Path;

use anisophong::output::{write_atomic, write_json, write_rgb_png};
use anisophong::{EngineError, Renderer};
use plotters::coord::combinators::BindKeyPoints;
use plotters::prelude::*;
use serde::Serialize;

use crate::measure::{measure, WarmScene};
use crate::methods::{self, Family};

/// One configuration's numbers.
#[derive(Clone, Debug, Serialize)]
pub struct ProfileRow {
    pub family: String,
    pub option: String,
    pub method: String,
    pub mode: String,
    pub options: anisophong::ShadingOptions,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    pub gpu_ms_median: f64,
    pub gpu_ms_min: f64,
    pub gpu_ms_max: f64,
    pub frames: usize,
    pub fragment_invocations: u64,
    pub primitives: u64,
    pub covered_pixels: usize,
    pub shading_evaluations_per_pixel: f64,
    /// The deferred pipeline's two passes timed apart (median ms): the visibility pass and
    /// the shading pass; SSAA's draw and downsample. NaN for one-pass methods.
    pub first_pass_ms: f64,
    pub second_pass_ms: f64,
    /// The deferred candidate walk's wavefront passes, each its median ms (empty for the
    /// others); in the CSV as `pass=ms` joined by semicolons.
    pub wavefront_passes_ms: Vec<(String, f64)>,
}

/// Profile every method on `warm` with `frames` timed frames each, reporting progress on
/// stderr, and write DIR/profile.{csv,json,png}.
pub fn run(
    renderer: &Renderer,
    warm: &mut WarmScene,
    scene_name: &str,
    frames: usize,
    dir: &Path,
) -> anyhow::Result<Vec<ProfileRow>> {
    let all = methods::all();
    let started = std::time::Instant::now();
    let mut rows = Vec::new();
    let mut noted = false;
    for (i, m) in all.iter().enumerate() {
        // Without geometry shaders, the footprint pipeline's rows run on the storage stage
        // (the same image), said once.
        let mut m = m.clone();
        if let Some(note) = crate::fit_stage(&mut m.opts, false, renderer.gpu())? {
            if !noted {
                eprintln!("note: {note}");
                noted = true;
            }
        }
        let m = &m;
        let r = measure(renderer, warm, m, frames)?;
        let (median, min, max) = r.gpu_ms();
        let stats = &r.stats;
        rows.push(ProfileRow {
            family: m.family.name().into(),
            option: m.option.clone(),
            method: m.label.clone(),
            mode: m.opts.mode.to_string(),
            options: m.opts.clone(),
            width: stats.width,
            height: stats.height,
            triangles: stats.triangles,
            gpu_ms_median: median,
            gpu_ms_min: min,
            gpu_ms_max: max,
            frames: stats.gpu_ms.as_ref().map_or(0, |t| t.frames),
            fragment_invocations: r.fragment_invocations(),
            primitives: stats.pipeline.map_or(0, |p| p.input_assembly_primitives),
            covered_pixels: r.covered_pixels,
            shading_evaluations_per_pixel: r.evaluations_per_pixel(m, r.covered_pixels),
            first_pass_ms: stats
                .gpu_passes_ms
                .as_ref()
                .map_or(f64::NAN, |p| p.0.median_ms),
            second_pass_ms: stats
                .gpu_passes_ms
                .as_ref()
                .map_or(f64::NAN, |p| p.1.median_ms),
            wavefront_passes_ms: (stats.shading_passes_ms.iter())
                .map(|p| (p.pass.clone(), p.timing.median_ms))
                .collect(),
        });
        eprintln!(
            "[{:>2}/{}] {:<28} {:>9.3} ms (min {:.3}, max {:.3}), {} fragment invocations",
            i + 1,
            all.len(),
            m.label,
            median,
            min,
            max,
            r.fragment_invocations()
        );
    }
    let device = &renderer.gpu().name;
    let driver = &renderer.gpu().driver;
    std::fs::create_dir_all(dir).map_err(|e| EngineError::io(dir, e))?;
    let mut csv = String::from(
        "method,family,option,mode,width,height,triangles,gpu_ms_median,gpu_ms_min,gpu_ms_max,frames,\
         fragment_invocations,primitives,covered_pixels,shading_evaluations_per_pixel,\
         first_pass_ms,second_pass_ms,wavefront_passes_ms\n",
    );
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{},{},{},{},{:.3},{:.4},{:.4},{}",
            r.method,
            r.family,
            r.option,
            r.mode,
            r.width,
            r.height,
            r.triangles,
            r.gpu_ms_median,
            r.gpu_ms_min,
            r.gpu_ms_max,
            r.frames,
            r.fragment_invocations,
            r.primitives,
            r.covered_pixels,
            r.shading_evaluations_per_pixel,
            r.first_pass_ms,
            r.second_pass_ms,
            (r.wavefront_passes_ms.iter())
                .map(|(pass, ms)| format!("{pass}={ms:.4}"))
                .collect::<Vec<_>>()
                .join(";")
        );
    }
    let csv_path = dir.join("profile.csv");
    write_atomic(&csv_path, |tmp| {
        std::fs::write(tmp, &csv).map_err(|e| EngineError::io(&csv_path, e))
    })?;
    write_json(
        &serde_json::json!({
            "scene": scene_name,
            "device": device,
            "driver": driver,
            "frames": frames,
            "setup": renderer.setup_stats(),
            "seconds": started.elapsed().as_secs_f64(),
            "rows": rows,
        }),
        &dir.join("profile.json"),
    )?;
    plot(&dir.join("profile.png"), &rows, scene_name, device)?;
    Ok(rows)
}

/// GPU ms per configuration (log scale): the median as a dot, min to max as a bar, one
/// colour per family.
fn plot(path: &Path, rows: &[ProfileRow], scene: &str, device: &str) -> anyhow::Result<()> {
    let n = rows.len();
    let (w, h) = (900u32, 90 + 18 * n as u32);
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let good: Vec<&ProfileRow> = rows.iter().filter(|r| r.gpu_ms_min > 0.0).collect();
        let lo = good.iter().map(|r| r.gpu_ms_min).fold(f64::MAX, f64::min) * 0.8;
        let hi = good.iter().map(|r| r.gpu_ms_max).fold(0.0, f64::max) * 1.25;
        let (lo, hi) = if good.is_empty() {
            (0.1, 10.0)
        } else {
            (lo, hi)
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{scene}: GPU ms per configuration on {device}"),
                ("sans-serif", 16),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(200)
            .build_cartesian_2d(
                (lo..hi)
                    .log_scale()
                    .with_key_points(crate::labels::log_ticks(lo, hi)),
                -0.5..n as f64 - 0.5,
            )?;
        chart
            .configure_mesh()
            .x_desc("GPU ms (median dot, min to max bar; log scale)")
            .label_style(("sans-serif", 12))
            .bold_line_style(BLACK.mix(0.1))
            .x_label_formatter(&|v| crate::labels::plain(*v))
            .disable_y_mesh()
            .y_labels(0)
            .draw()?;
        // The configurations' names, one per row, left of the plot.
        let font = ("sans-serif", 12).into_font();
        for (i, r) in rows.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(lo, (n - 1 - i) as f64));
            root.draw(&Text::new(
                r.method.clone(),
                (px - 192, py - 7),
                font.clone(),
            ))?;
        }
        for (i, r) in rows.iter().enumerate() {
            // No timestamps (NaN) or a zero time: nothing to draw on a log axis.
            if r.gpu_ms_min.is_nan() || r.gpu_ms_min <= 0.0 {
                continue;
            }
            let y = (n - 1 - i) as f64;
            let family = Family::ALL
                .into_iter()
                .find(|f| f.name() == r.family)
                .unwrap_or(Family::Phong);
            let (cr, cg, cb) = family.rgb();
            let color = RGBColor(cr, cg, cb);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(r.gpu_ms_min, y), (r.gpu_ms_max, y)],
                color.stroke_width(3),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                (r.gpu_ms_median, y),
                4,
                color.filled(),
            )))?;
        }
        root.present()?;
    }
    let img = image::RgbImage::from_raw(w, h, buffer)
        .ok_or_else(|| anyhow::anyhow!("plot buffer size"))?;
    write_rgb_png(&img, path)?;
    Ok(())
}
