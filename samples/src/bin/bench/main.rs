//! The speed/accuracy benchmark (`make bench`, `make bench-quick`): for each scene, every
//! method and sample count, the error against the ground truth (the analytic normal where the
//! scene has one, the quadratic field otherwise; 16 x 16 jittered samples over the pixel
//! square), the GPU time (median of timed frames after warm-up, timestamps), fragment
//! invocations and shading evaluations per covered pixel, and temporal stability. Writes
//! CSV, JSON, a plot, contact sheets and the tables of BENCHMARKS.md.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anisophong::metrics::{compare, error_map, Metrics};
use anisophong::output::{to_rgb8, write_json, write_rgb_png};
use anisophong::truth::{self, Filter, TruthNormals, TruthOptions};
use anisophong::{
    prepare, Edge, Frame, FrameCount, Gpu, GpuDesc, Mode, Normals, Renderer, Scene, ShadingOptions,
};
use clap::Parser;
use plotters::prelude::*;
use serde::Serialize;

#[derive(Parser)]
struct Args {
    /// A CI smoke run: one small scene, few frames, a cheap truth; writes under out/bench-quick.
    #[arg(long)]
    quick: bool,
    /// Where the CSV, JSON, plot and sheets go.
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// BENCHMARKS.md to regenerate (between its bench markers); not touched with --quick.
    #[arg(long, default_value = "BENCHMARKS.md")]
    benchmarks: PathBuf,
    /// Truth cache folder.
    #[arg(long, default_value = "out/cache")]
    cache: PathBuf,
    /// Pick the device whose name contains this.
    #[arg(long)]
    device: Option<String>,
}

struct SceneSpec {
    name: &'static str,
    size: (u32, u32),
    /// Temporal stability is measured on these (it renders 32 frames of every method).
    temporal: bool,
}

#[derive(Clone)]
struct Method {
    /// One curve per family in the plot.
    family: String,
    label: String,
    /// Samples or factor along the family's curve.
    param: u32,
    opts: ShadingOptions,
}

fn methods() -> Vec<Method> {
    let m = |family: &str, label: String, param: u32, opts: ShadingOptions| Method {
        family: family.into(),
        label,
        param,
        opts,
    };
    let mut v = vec![m(
        "gouraud",
        "gouraud".into(),
        1,
        ShadingOptions::new(Mode::Gouraud),
    )];
    v.push(m(
        "phong-linear",
        "phong linear".into(),
        1,
        ShadingOptions::new(Mode::Phong),
    ));
    let mut pq = ShadingOptions::new(Mode::Phong);
    pq.normals = Normals::Quadratic;
    v.push(m("phong-quadratic", "phong quadratic".into(), 1, pq));
    for s in [2, 3, 4, 6, 8] {
        let mut o = ShadingOptions::new(Mode::Ssaa);
        o.samples = s;
        o.normals = Normals::Quadratic;
        v.push(m("ssaa", format!("ssaa {s}x{s} (quadratic)"), s * s, o));
    }
    v.push(m(
        "msaa4",
        "msaa4 sample shading".into(),
        4,
        ShadingOptions::new(Mode::Msaa4),
    ));
    for preset in ["tk21", "filament"] {
        let mut o = ShadingOptions::new(Mode::Specaa);
        (o.specaa_sigma2, o.specaa_kappa) =
            anisophong::options::specaa_preset(preset).unwrap_or((0.0, 0.0));
        v.push(m(
            &format!("specaa-{preset}"),
            format!("specaa {preset}"),
            1,
            o,
        ));
    }
    for edge in [Edge::Hybrid, Edge::Clip, Edge::Enlarged] {
        for k in [1, 2, 4, 8, 16, 32, 64] {
            let mut o = ShadingOptions::new(Mode::Aniso);
            o.samples = k;
            o.edge = edge;
            v.push(m(
                &format!("aniso-{edge}"),
                format!("aniso {edge} K={k}"),
                k,
                o,
            ));
        }
    }
    v
}

#[derive(Serialize, Clone)]
struct Row {
    scene: String,
    family: String,
    method: String,
    param: u32,
    truth: String,
    filter: String,
    width: u32,
    height: u32,
    triangles: usize,
    gpu_ms_median: f64,
    gpu_ms_min: f64,
    gpu_ms_max: f64,
    frames: usize,
    fragment_invocations_per_covered_pixel: f64,
    shading_evaluations_per_covered_pixel: f64,
    #[serde(flatten)]
    metrics: Metrics,
    flip_mean: f64,
    /// RMSE against the same truth with the disk pixel filter (aniso's footprint), whole
    /// image and away from silhouettes: how much of the error is the choice of filter.
    disk_rmse: f64,
    disk_interior_rmse: f64,
    /// Mean excess frame-to-frame change over the truth's, for temporal scenes.
    excess_flicker: Option<f64>,
}

fn flip_mean(image: &Frame, truth: &Frame) -> f64 {
    let a = to_rgb8(truth);
    let b = to_rgb8(image);
    let (w, h) = (a.width(), a.height());
    let fa = nv_flip::FlipImageRgb8::with_data(w, h, a.as_raw());
    let fb = nv_flip::FlipImageRgb8::with_data(w, h, b.as_raw());
    let map = nv_flip::flip(fa, fb, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&map).mean() as f64
}

/// Shading evaluations per fragment invocation (upper bound for aniso: rejected samples are
/// not shaded), or per vertex for Gouraud.
fn evaluations(m: &Method, invocations: u64, triangles: usize, covered: usize) -> f64 {
    let covered = covered.max(1) as f64;
    match m.opts.mode {
        Mode::Gouraud => 3.0 * triangles as f64 / covered,
        Mode::Aniso => invocations as f64 * m.opts.samples as f64 / covered,
        _ => invocations as f64 / covered,
    }
}

/// The scene with the camera slid upwards (across the wavy plane's crests) by `t` steps of a
/// quarter pixel (of an image `height` pixels high) at the target distance.
fn slid(scene: &Scene, t: u32, height: u32) -> Scene {
    let mut s = scene.clone();
    let c = &scene.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let dist = (c.target - c.eye).length();
    let pixel = 2.0 * dist * (c.fov_y_deg.to_radians() * 0.5).tan() / height as f64;
    let offset = up * (0.25 * pixel * t as f64);
    s.camera.eye += offset;
    s.camera.target += offset;
    s
}

fn mean_abs_change(a: &Frame, b: &Frame) -> Vec<f64> {
    a.radiance
        .iter()
        .zip(&b.radiance)
        .map(|(p, q)| {
            (0..3)
                .map(|c| (p[c] as f64 - q[c] as f64).abs())
                .sum::<f64>()
                / 3.0
        })
        .collect()
}

fn main() -> anyhow::Result<()> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let args = Args::parse();
    let out_dir = args.out_dir.clone().unwrap_or_else(|| {
        PathBuf::from(if args.quick {
            "out/bench-quick"
        } else {
            "docs"
        })
    });
    std::fs::create_dir_all(&out_dir)?;
    let scenes: Vec<SceneSpec> = if args.quick {
        vec![SceneSpec {
            name: "far-sphere",
            size: (64, 64),
            temporal: true,
        }]
    } else {
        vec![
            SceneSpec {
                name: "wavy-grazing",
                size: (320, 160),
                temporal: true,
            },
            SceneSpec {
                name: "far-sphere",
                size: (128, 128),
                temporal: true,
            },
            SceneSpec {
                name: "teapot",
                size: (320, 240),
                temporal: false,
            },
            SceneSpec {
                name: "bunny",
                size: (256, 256),
                temporal: false,
            },
        ]
    };
    let frames = if args.quick { 2 } else { 20 };
    let spp = if args.quick { 4 } else { 16 };
    let temporal_frames = if args.quick { 2 } else { 32 };
    let temporal_spp = if args.quick { 2 } else { 8 };
    let renderer = Renderer::new(Gpu::new(&GpuDesc {
        validation: false,
        device: args.device.clone(),
    })?);
    let device = renderer.gpu().name.clone();
    let driver = renderer.gpu().driver.clone();
    let all = methods();
    let mut rows: Vec<Row> = Vec::new();
    let started = std::time::Instant::now();

    for spec in &scenes {
        let scene = Scene::load(&anisophong_samples::resolve_scene(spec.name)?)?;
        let analytic = scene.objects.iter().all(|o| o.mesh.has_surface());
        let topts = TruthOptions {
            spp_side: spp,
            filter: Filter::Box,
            normals: if analytic {
                TruthNormals::Analytic
            } else {
                TruthNormals::Quadratic
            },
            ..Default::default()
        };
        let mut plain = ShadingOptions::new(Mode::Phong);
        plain.max_subdiv = 0;
        let truth_scene = prepare(&scene, &plain, Some(spec.size))?;
        let (truth, from_cache) = truth::cached(&truth_scene, &topts, &args.cache, true)?;
        let dopts = TruthOptions {
            filter: Filter::Disk,
            ..topts.clone()
        };
        let (disk_truth, _) = truth::cached(&truth_scene, &dopts, &args.cache, true)?;
        eprintln!(
            "{}: truth {} ({}x{} spp, box){}",
            spec.name,
            topts.normals,
            spp,
            spp,
            if from_cache { " from cache" } else { "" }
        );

        let mut images: Vec<(String, Frame)> = Vec::new();
        for m in &all {
            let prepared = prepare(&scene, &m.opts, Some(spec.size))?;
            let (frame, stats) = renderer.render(&prepared, &m.opts, FrameCount(frames))?;
            let metrics = compare(&frame, &truth);
            let disk = compare(&frame, &disk_truth);
            let t = stats.gpu_ms.clone();
            let invocations = stats.pipeline.map_or(0, |p| p.fragment_shader_invocations);
            rows.push(Row {
                scene: spec.name.into(),
                family: m.family.clone(),
                method: m.label.clone(),
                param: m.param,
                truth: topts.normals.to_string(),
                filter: topts.filter.to_string(),
                width: spec.size.0,
                height: spec.size.1,
                triangles: stats.triangles,
                gpu_ms_median: t.as_ref().map_or(f64::NAN, |t| t.median_ms),
                gpu_ms_min: t.as_ref().map_or(f64::NAN, |t| t.min_ms),
                gpu_ms_max: t.as_ref().map_or(f64::NAN, |t| t.max_ms),
                frames: t.as_ref().map_or(0, |t| t.frames),
                fragment_invocations_per_covered_pixel: invocations as f64
                    / metrics.covered_pixels.max(1) as f64,
                shading_evaluations_per_covered_pixel: evaluations(
                    m,
                    invocations,
                    stats.triangles,
                    metrics.covered_pixels,
                ),
                metrics,
                flip_mean: flip_mean(&frame, &truth),
                disk_rmse: disk.rmse,
                disk_interior_rmse: disk.interior_rmse,
                excess_flicker: None,
            });
            images.push((m.label.clone(), frame));
            eprintln!(
                "  {:<28} {:>9.3} ms  rmse {:.5}",
                m.label,
                rows.last().map_or(0.0, |r| r.gpu_ms_median),
                metrics.rmse
            );
        }
        contact_sheet(
            &out_dir.join(format!("contact-{}.png", spec.name)),
            &truth,
            &images,
        )?;

        if spec.temporal {
            // At half the size, for a representative subset of the methods (32 frames each).
            let tsize = ((spec.size.0 / 2).max(16), (spec.size.1 / 2).max(16));
            let ts: Vec<Scene> = (0..temporal_frames)
                .map(|t| slid(&scene, t, tsize.1))
                .collect();
            let tt = TruthOptions {
                spp_side: temporal_spp,
                ..topts.clone()
            };
            let mut truth_frames = Vec::new();
            for s in &ts {
                let p = prepare(s, &plain, Some(tsize))?;
                truth_frames.push(truth::cached(&p, &tt, &args.cache, false)?.0);
            }
            let mut strip_rows: Vec<(String, Vec<Frame>)> =
                vec![("truth".into(), truth_frames.clone())];
            let start_row = rows.len() - all.len();
            for (mi, m) in all.iter().enumerate() {
                if !TEMPORAL.contains(&m.label.as_str()) {
                    continue;
                }
                let mut fr = Vec::new();
                for s in &ts {
                    let p = prepare(s, &m.opts, Some(tsize))?;
                    fr.push(renderer.render(&p, &m.opts, FrameCount(1))?.0);
                }
                let mut excess = 0.0;
                let mut count = 0usize;
                for t in 1..fr.len() {
                    let dm = mean_abs_change(&fr[t], &fr[t - 1]);
                    let dt = mean_abs_change(&truth_frames[t], &truth_frames[t - 1]);
                    for (i, (a, b)) in dm.iter().zip(&dt).enumerate() {
                        if truth_frames[t].radiance[i][3] > 0.0 || fr[t].radiance[i][3] > 0.0 {
                            excess += (a - b).max(0.0);
                            count += 1;
                        }
                    }
                }
                rows[start_row + mi].excess_flicker = Some(excess / count.max(1) as f64);
                if [
                    "phong quadratic",
                    "ssaa 4x4 (quadratic)",
                    "specaa tk21",
                    "aniso hybrid K=16",
                    "aniso hybrid K=64",
                ]
                .contains(&m.label.as_str())
                {
                    strip_rows.push((m.label.clone(), fr));
                }
            }
            flicker_strip(
                &out_dir.join(format!("flicker-{}.png", spec.name)),
                &strip_rows,
            )?;
        }
    }

    write_csv(&out_dir.join("tradeoff.csv"), &rows)?;
    write_json(
        &serde_json::json!({ "device": device, "driver": driver, "frames": frames, "truth_spp": spp, "rows": rows }),
        &out_dir.join("tradeoff.json"),
    )?;
    register_font()?;
    plot(
        &out_dir.join("tradeoff.png"),
        &rows,
        &scenes,
        &device,
        ("RMSE", |r| r.metrics.rmse),
    )?;
    plot(
        &out_dir.join("tradeoff-interior.png"),
        &rows,
        &scenes,
        &device,
        ("interior RMSE", |r| r.metrics.interior_rmse),
    )?;
    if !args.quick {
        let command = "make bench";
        update_benchmarks(
            &args.benchmarks,
            &tables(&rows, &scenes, &device, &driver, frames, spp, command),
        )?;
    }
    eprintln!(
        "bench: {} rows in {:.1} s; wrote {}",
        rows.len(),
        started.elapsed().as_secs_f64(),
        out_dir.display()
    );
    let counts = renderer.gpu().validation_counts();
    drop(renderer);
    if counts.warnings() + counts.errors() > 0 {
        anyhow::bail!(
            "the validation layer reported {} warning(s) and {} error(s) (see the log)",
            counts.warnings(),
            counts.errors()
        );
    }
    Ok(())
}

fn write_csv(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    let mut s = String::from(
        "scene,family,method,param,truth,filter,width,height,triangles,gpu_ms_median,gpu_ms_min,gpu_ms_max,frames,\
         fragment_invocations_per_covered_pixel,shading_evaluations_per_covered_pixel,covered_pixels,rmse,psnr_db,\
         mean_abs,max_abs,p999,silhouette_rmse,interior_rmse,flip_mean,disk_rmse,disk_interior_rmse,excess_flicker\n",
    );
    for r in rows {
        let m = &r.metrics;
        writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{},{:.3},{:.3},{},{:.6},{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.5},{:.6},{:.6},{}",
            r.scene, r.family, r.method, r.param, r.truth, r.filter, r.width, r.height, r.triangles, r.gpu_ms_median,
            r.gpu_ms_min, r.gpu_ms_max, r.frames, r.fragment_invocations_per_covered_pixel,
            r.shading_evaluations_per_covered_pixel, m.covered_pixels, m.rmse, m.psnr_db, m.mean_abs, m.max_abs,
            m.p999, m.silhouette_rmse, m.interior_rmse, r.flip_mean, r.disk_rmse, r.disk_interior_rmse, r.excess_flicker.map_or(String::new(), |f| format!("{f:.6}"))
        )?;
    }
    anisophong::output::write_atomic(path, |tmp| {
        std::fs::write(tmp, &s).map_err(|e| anisophong::EngineError::io(path, e))
    })?;
    Ok(())
}

/// Truth, then per method its image above its error map, in a grid.
fn contact_sheet(path: &Path, truth: &Frame, images: &[(String, Frame)]) -> anyhow::Result<()> {
    let (w, h) = (truth.width, truth.height);
    let cols = 8u32;
    let n = images.len() as u32 + 1;
    let rows = n.div_ceil(cols);
    let mut sheet = image::RgbImage::new(cols * w, rows * 2 * h);
    let scale = images
        .iter()
        .map(|(_, f)| compare(f, truth).p999)
        .fold(1e-4, f64::max);
    image::imageops::replace(&mut sheet, &to_rgb8(truth), 0, 0);
    for (i, (_, f)) in images.iter().enumerate() {
        let k = i as u32 + 1;
        let (x, y) = ((k % cols) * w, (k / cols) * 2 * h);
        image::imageops::replace(&mut sheet, &to_rgb8(f), x as i64, y as i64);
        image::imageops::replace(
            &mut sheet,
            &error_map(f, truth, scale),
            x as i64,
            (y + h) as i64,
        );
    }
    write_rgb_png(&sheet, path)?;
    Ok(())
}

/// One row per method, eight consecutive frames of the camera slide, cropped to the middle.
fn flicker_strip(path: &Path, rows: &[(String, Vec<Frame>)]) -> anyhow::Result<()> {
    let Some((_, first)) = rows.first() else {
        return Ok(());
    };
    let (w, h) = (first[0].width, first[0].height);
    let (cw, ch) = ((w / 2).max(1), (h / 2).max(1));
    let (cx, cy) = ((w - cw) / 2, (h - ch) / 2);
    let n = first.len().min(8) as u32;
    let mut sheet = image::RgbImage::new(n * cw, rows.len() as u32 * ch);
    for (r, (_, frames)) in rows.iter().enumerate() {
        for (t, f) in frames.iter().take(n as usize).enumerate() {
            let crop = image::imageops::crop_imm(&to_rgb8(f), cx, cy, cw, ch).to_image();
            image::imageops::replace(
                &mut sheet,
                &crop,
                (t as u32 * cw) as i64,
                (r as u32 * ch) as i64,
            );
        }
    }
    write_rgb_png(&sheet, path)?;
    Ok(())
}

/// Points not dominated in (GPU ms, error) within one scene.
fn pareto(rows: &[&Row], value: fn(&Row) -> f64) -> Vec<usize> {
    (0..rows.len())
        .filter(|&i| {
            let (t, e) = (rows[i].gpu_ms_median, value(rows[i]));
            !rows.iter().any(|o| {
                (o.gpu_ms_median <= t && value(o) < e) || (o.gpu_ms_median < t && value(o) <= e)
            })
        })
        .collect()
}

/// The methods whose temporal stability is measured.
const TEMPORAL: &[&str] = &[
    "gouraud",
    "phong linear",
    "phong quadratic",
    "ssaa 2x2 (quadratic)",
    "ssaa 4x4 (quadratic)",
    "msaa4 sample shading",
    "specaa tk21",
    "aniso hybrid K=4",
    "aniso hybrid K=16",
    "aniso hybrid K=64",
    "aniso clip K=16",
];

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

fn register_font() -> anyhow::Result<()> {
    let bytes = std::fs::read(FONT).map_err(|e| {
        anyhow::anyhow!(
            "{FONT}: cannot read the plot font ({e}); install fonts-dejavu-core (make deps)"
        )
    })?;
    plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        Box::leak(bytes.into_boxed_slice()),
    )
    .map_err(|_| anyhow::anyhow!("{FONT}: not a usable font"))
}

/// Error (by `metric`) against GPU ms, log-log, one curve per family, Pareto front marked.
fn plot(
    path: &Path,
    rows: &[Row],
    scenes: &[SceneSpec],
    device: &str,
    metric: Metric,
) -> anyhow::Result<()> {
    let (metric_name, value) = metric;
    let cols = if scenes.len() > 1 { 2 } else { 1 };
    let grid_rows = scenes.len().div_ceil(cols);
    let (pw, ph) = (700 * cols as u32, 520 * grid_rows as u32);
    let mut buffer = vec![0u8; (pw * ph * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (pw, ph)).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((grid_rows, cols));
        // Families in order of first appearance.
        let mut families: Vec<&str> = Vec::new();
        for r in rows {
            if !families.contains(&r.family.as_str()) {
                families.push(&r.family);
            }
        }
        for (spec, area) in scenes.iter().zip(areas.iter()) {
            let sr: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scene == spec.name && r.gpu_ms_median > 0.0 && value(r) > 0.0)
                .collect();
            if sr.is_empty() {
                continue;
            }
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, 0.0f64, f64::MAX, 0.0f64);
            for r in &sr {
                x0 = x0.min(r.gpu_ms_median);
                x1 = x1.max(r.gpu_ms_median);
                y0 = y0.min(value(r));
                y1 = y1.max(value(r));
            }
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{} ({}x{}) on {}",
                        spec.name, spec.size.0, spec.size.1, device
                    ),
                    ("sans-serif", 16),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(60)
                .build_cartesian_2d(
                    (x0 * 0.8..x1 * 1.25).log_scale(),
                    (y0 * 0.8..y1 * 1.25).log_scale(),
                )?;
            chart
                .configure_mesh()
                .x_desc("GPU ms (median)")
                .y_desc(format!("{metric_name} vs {} truth", sr[0].truth))
                .label_style(("sans-serif", 12))
                .x_label_formatter(&|v| format!("{v:.3}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()?;
            for (fi, fam) in families.iter().enumerate() {
                let pts: Vec<(f64, f64)> = sr
                    .iter()
                    .filter(|r| &r.family == fam)
                    .map(|r| (r.gpu_ms_median, value(r)))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let color = Palette99::pick(fi).to_rgba();
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                    .label(fam.to_string())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                    });
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
            }
            let front = pareto(&sr, value);
            let mut fp: Vec<(f64, f64)> = front
                .iter()
                .map(|&i| (sr[i].gpu_ms_median, value(sr[i])))
                .collect();
            fp.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(fp.clone(), BLACK.stroke_width(1)))?
                .label("Pareto front")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
            chart.draw_series(fp.iter().map(|&p| Circle::new(p, 6, BLACK.stroke_width(1))))?;
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 11))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
        }
        root.present()?;
    }
    let img = image::RgbImage::from_raw(pw, ph, buffer)
        .ok_or_else(|| anyhow::anyhow!("plot buffer size"))?;
    write_rgb_png(&img, path)?;
    Ok(())
}

/// A named error measure of a row.
type Metric = (&'static str, fn(&Row) -> f64);

fn tables(
    rows: &[Row],
    scenes: &[SceneSpec],
    device: &str,
    driver: &str,
    frames: usize,
    spp: u32,
    command: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Generated by `{command}` on {device} ({driver}). GPU ms: median of {frames} timed frames after one warm-up");
    let _ = writeln!(s, "frame (timestamps around the draw and, for ssaa, the downsample). Error: against a CPU f64 truth with");
    let _ = writeln!(s, "{spp} x {spp} jittered samples per pixel over the pixel square (box filter); the analytic surface normal where");
    let _ = writeln!(s, "every mesh of the scene has one, the quadratic field (2) otherwise. Evaluations: shading evaluations per");
    let _ = writeln!(s, "covered pixel (for aniso an upper bound, K per fragment). Flicker: mean excess frame-to-frame change over");
    let _ = writeln!(s, "the truth's along a 32-frame camera slide upwards in quarter-pixel steps, at half the size, for a subset. Full data: `docs/tradeoff.csv`; plot: `docs/tradeoff.png`.\n");
    for spec in scenes {
        let sr: Vec<&Row> = rows.iter().filter(|r| r.scene == spec.name).collect();
        let Some(first) = sr.first() else { continue };
        let _ = writeln!(
            s,
            "### {} ({}x{}, {} triangles rendered by phong, truth: {})\n",
            spec.name,
            spec.size.0,
            spec.size.1,
            sr.iter()
                .find(|r| r.family == "phong-linear")
                .map_or(first.triangles, |r| r.triangles),
            first.truth
        );
        // Which method reaches a given error fastest, for the whole image and for the interior.
        let metrics: [Metric; 3] = [
            ("RMSE", |r| r.metrics.rmse),
            ("interior RMSE", |r| r.metrics.interior_rmse),
            ("interior RMSE against the disk-filter truth", |r| {
                r.disk_interior_rmse
            }),
        ];
        for (name, value) in metrics {
            let phong = sr
                .iter()
                .find(|r| r.family == "phong-quadratic")
                .map_or(value(first), |r| value(r));
            let _ = writeln!(s, "Fastest method to reach a given {name} (relative to Phong with the quadratic field, {phong:.5}):\n");
            let _ = writeln!(
                s,
                "| target | fastest method | GPU ms | its error | fastest aniso | GPU ms |"
            );
            let _ = writeln!(s, "|---|---|---|---|---|---|");
            for frac in [1.0, 0.75, 0.5, 0.25] {
                let target = phong * frac;
                let fastest = |aniso: bool| {
                    sr.iter()
                        .filter(|r| value(r) <= target && (!aniso || r.family.starts_with("aniso")))
                        .min_by(|a, b| a.gpu_ms_median.total_cmp(&b.gpu_ms_median))
                };
                let (best, best_aniso) = (fastest(false), fastest(true));
                let cell = |r: Option<&&Row>| {
                    r.map_or("none reaches it | -".to_string(), |r| {
                        format!("{} | {:.2}", r.method, r.gpu_ms_median)
                    })
                };
                let _ = writeln!(
                    s,
                    "| {:.0}% ({target:.5}) | {} | {} | {} |",
                    frac * 100.0,
                    cell(best),
                    best.map_or("-".into(), |r| format!("{:.5}", value(r))),
                    cell(best_aniso)
                );
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s, "| method | GPU ms | RMSE | PSNR dB | p99.9 | silhouette RMSE | interior RMSE | FLIP | interior RMSE, disk truth | evaluations/px | flicker |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
        for r in &sr {
            let m = &r.metrics;
            let _ = writeln!(
                s,
                "| {} | {:.2} | {:.5} | {:.1} | {:.4} | {:.4} | {:.5} | {:.4} | {:.5} | {:.1} | {} |",
                r.method, r.gpu_ms_median, m.rmse, m.psnr_db, m.p999, m.silhouette_rmse, m.interior_rmse, r.flip_mean, r.disk_interior_rmse,
                r.shading_evaluations_per_covered_pixel, r.excess_flicker.map_or("-".into(), |f| format!("{f:.5}"))
            );
        }
        let _ = writeln!(s);
    }
    s
}

const BEGIN: &str =
    "<!-- bench:begin (generated by `make bench`; edits between the markers are overwritten) -->";
const END: &str = "<!-- bench:end -->";

fn update_benchmarks(path: &Path, body: &str) -> anyhow::Result<()> {
    let old = std::fs::read_to_string(path).unwrap_or_default();
    let block = format!("{BEGIN}\n{body}{END}");
    let new = match (old.find("<!-- bench:begin"), old.find(END)) {
        (Some(a), Some(b)) if b > a => format!("{}{}{}", &old[..a], block, &old[b + END.len()..]),
        _ => format!("{}\n## Speed against accuracy\n\n{block}\n", old.trim_end()),
    };
    anisophong::output::write_atomic(path, |tmp| {
        std::fs::write(tmp, new).map_err(|e| anisophong::EngineError::io(path, e))
    })?;
    Ok(())
}
