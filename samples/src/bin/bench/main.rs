//! The speed/accuracy benchmark (`make bench`, `make bench-quick`): for each scene, every
//! method and sample count, the error against the ground truth (the analytic normal where the
//! scene has one, the quadratic field otherwise; 256 jittered samples per pixel over the pixel
//! square, rendered on the mesh the method draws: as loaded, or after the subdivision
//! pre-pass for the footprint pipeline), the GPU time (the median over interleaved rounds of
//! the median of timed frames after warm-up,
//! timestamps), fragment invocations and shading evaluations per covered pixel, and temporal
//! stability. Writes CSV, JSON, plots, labelled contact sheets and flicker strips, and the
//! tables of docs/benchmarks/tradeoff.md and textures.md and BENCHMARKS.md's trade table.
mod motion;
mod pictures;
mod runs;
mod tables;
mod textures;
mod verdict;

use std::path::{Path, PathBuf};

use anisophong::eval::metrics::{compare, Metrics};
use anisophong::eval::truth::{self, Filter, TruthOptions};
use anisophong::output::{to_rgb8, write_json};
use anisophong::{Frame, FrameCount, Gpu, GpuDesc, Renderer, Scene};
use anisophong_samples::measure::{measure, measure_time, WarmScene};
use anisophong_samples::methods::{self, Method};
use clap::Parser;
use pictures::Panel;
use runs::{read_run, replot, verdict_of, write_plots, write_verdict};
use serde::Serialize;

#[derive(Parser)]
struct Args {
    /// A CI smoke run: one small scene, few frames, a cheap truth; writes under out/bench-quick.
    #[arg(long)]
    quick: bool,
    /// Where the CSV, JSON, plot and sheets go.
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// The full tables to regenerate (between their bench markers); not touched with --quick.
    #[arg(long, default_value = "docs/benchmarks/tradeoff.md")]
    benchmarks: PathBuf,
    /// The first page whose trade table (between its bench:summary markers) to rewrite: a
    /// full run rewrites BENCHMARKS.md's unless told another; --replot only the one named.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// The textures page, whose block a full run and --textures rewrite.
    #[arg(long, default_value = "docs/benchmarks/textures.md")]
    textures_doc: PathBuf,
    /// Truth cache folder.
    #[arg(long, default_value = "out/cache")]
    cache: PathBuf,
    /// Pick the device whose name contains this.
    #[arg(long)]
    device: Option<String>,
    /// Only the methods whose label contains one of these (comma-separated), for a quick
    /// comparison, the extras outside the full run included (`aniso hybrid auto two-stage`);
    /// writes under out/bench-only and leaves BENCHMARKS.md alone.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Only these scenes (comma-separated names of the full run's scenes, or suzanne, spot and
    /// spot-16-lights, which the full run leaves out).
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Redraw the plots (tradeoff.png, tradeoff-interior.png) from the out dir's
    /// tradeoff.json, measuring nothing.
    #[arg(long)]
    replot: bool,
    /// Write the deferred pipeline's criteria (issue 26's "done when": deferred walking
    /// against SSAA 3 x 3 and forward walking, auto against SSAA 2 x 2 and 3 x 3, deferred
    /// Phong and hybrid against forward) from the out dir's tradeoff.json to its
    /// deferred-verdict.md, measuring nothing. A run that has their rows (`make
    /// deferred-check`) writes it too.
    #[arg(long)]
    verdict: bool,
    /// Measure what those criteria read (`--only` the deferred rows and their peers,
    /// `--scenes` teapot, bunny, spot and suzanne, by default into out/deferred-check), then
    /// write the verdict: `make deferred-check`, the one command to run on a new device.
    #[arg(long, conflicts_with_all = ["only", "scenes", "quick", "verdict", "replot", "textures"])]
    deferred_check: bool,
    /// Timing rounds per scene (default 3; 1 with --quick): every method of a scene is timed
    /// once per round, the rounds one after another, and its GPU time is the median of its
    /// rounds' medians, so that a slow spell of this shared machine lands on one round of
    /// every method, not on all of one method's frames.
    #[arg(long)]
    rounds: Option<usize>,
    /// Also with --only / --scenes: the motion sequences (a camera orbit of 32 frames, still
    /// and turning, of Phong, specaa, SSAA 2 x 2, deferred walking K = 16 and TAA over Phong
    /// and over that; the full run and --quick always run them).
    #[arg(long)]
    motion: bool,
    /// Only the textured scenes' section (the checker plane and BoxTextured, every texture
    /// method against the truth): docs/textures.csv, docs/textures-SCENE.png and the texture
    /// block of docs/benchmarks/textures.md (the full run does it too).
    #[arg(long)]
    textures: bool,
}

/// The k-map's file name of an adaptive method: `kmap-SCENE-T.png` for the forward estimate
/// (the name the README and BENCHMARKS.md link), `kmap-SCENE-deferred-T[-maxN].png` for the
/// deferred walk.
fn kmap_name(scene: &str, m: &Method) -> String {
    let o = &m.opts;
    if o.deferred() {
        let most = if o.samples == anisophong::options::MAX_SAMPLES {
            String::new()
        } else {
            format!("-max{}", o.samples)
        };
        format!("kmap-{scene}-deferred-{}{most}.png", o.tolerance)
    } else {
        format!("kmap-{scene}-{}.png", o.tolerance)
    }
}

#[derive(Clone)]
pub struct SceneSpec {
    pub name: &'static str,
    pub size: (u32, u32),
    /// Temporal stability is measured on these (it renders 32 frames of every method).
    temporal: bool,
}

impl SceneSpec {
    fn new(name: &'static str, size: (u32, u32), temporal: bool) -> SceneSpec {
        SceneSpec {
            name,
            size,
            temporal,
        }
    }
}

#[derive(Serialize, serde::Deserialize, Clone)]
pub struct Row {
    pub scene: String,
    pub family: String,
    /// The option within the family (one marker in the plots).
    pub option: String,
    pub method: String,
    pub param: u32,
    pub truth: String,
    pub filter: String,
    /// The mesh the truth was rendered on: the method's own, "loaded" (as loaded) or
    /// "subdivided" (after the subdivision pre-pass, for the footprint pipeline).
    pub truth_mesh: String,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    pub gpu_ms_median: f64,
    pub gpu_ms_min: f64,
    pub gpu_ms_max: f64,
    /// Timed frames per round.
    pub frames: usize,
    /// Timing rounds (the median is over the rounds' medians; min and max over all frames).
    #[serde(default = "one")]
    pub rounds: usize,
    pub fragment_invocations_per_covered_pixel: f64,
    pub shading_evaluations_per_covered_pixel: f64,
    #[serde(flatten)]
    pub metrics: Metrics,
    pub flip_mean: f64,
    /// RMSE against the same truth with the disk pixel filter (aniso's footprint), whole
    /// image and away from silhouettes: how much of the error is the choice of filter.
    pub disk_rmse: f64,
    pub disk_interior_rmse: f64,
    /// RMSE and interior RMSE against the truth on the mesh as loaded, for the methods that
    /// draw the subdivided mesh (equal to the above for the others): how much of the error is
    /// the change of surface by subdivision.
    pub loaded_rmse: f64,
    pub loaded_interior_rmse: f64,
    /// Mean excess frame-to-frame change over the truth's, for temporal scenes.
    pub excess_flicker: Option<f64>,
    /// The deferred candidate walk's wavefront passes, each its median GPU ms over the first
    /// round's frames (`RenderStats::shading_passes_ms`; empty for the other methods).
    #[serde(default)]
    pub shading_passes_ms: Vec<(String, f64)>,
}

fn one() -> usize {
    1
}

impl Row {
    /// Whether this row is of `family` with `option`.
    pub fn is(&self, family: methods::Family, option: &str) -> bool {
        self.family == family.name() && self.option == option
    }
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

/// The excess flicker of `frames` against their `truths` (one per frame): the mean over
/// consecutive pairs and the pixels either covers of how much more each pixel changed than the
/// truth's did (0 where it changed less).
pub(crate) fn excess_flicker(frames: &[Frame], truths: &[Frame]) -> f64 {
    let (mut excess, mut count) = (0.0, 0usize);
    for t in 1..frames.len().min(truths.len()) {
        let dm = mean_abs_change(&frames[t], &frames[t - 1]);
        let dt = mean_abs_change(&truths[t], &truths[t - 1]);
        for (i, (a, b)) in dm.iter().zip(&dt).enumerate() {
            if truths[t].radiance[i][3] > 0.0 || frames[t].radiance[i][3] > 0.0 {
                excess += (a - b).max(0.0);
                count += 1;
            }
        }
    }
    excess / count.max(1) as f64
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

/// The truths of one scene: on the mesh as loaded, and on the subdivided mesh where the
/// pre-pass changes it (`None`: it does not, and the loaded truth serves every method).
struct Truths {
    loaded: Frame,
    loaded_disk: Frame,
    subdivided: Option<(Frame, Frame)>,
}

impl Truths {
    /// The truth (box, disk) on the mesh the method draws, and that mesh's name.
    fn of(&self, m: &Method) -> (&Frame, &Frame, &'static str) {
        match (&self.subdivided, m.opts.subdivides()) {
            (Some((b, d)), true) => (b, d, "subdivided"),
            _ => (&self.loaded, &self.loaded_disk, "loaded"),
        }
    }
}

/// The subdivision depth the footprint pipeline runs with (ShadingOptions' default).
fn pipeline_subdiv(all: &[Method]) -> u32 {
    all.iter()
        .find(|m| m.opts.subdivides())
        .map_or(0, |m| m.opts.max_subdiv)
}

/// What one run measures: the scenes, the methods, and the frames, rounds and truth samples.
struct Plan {
    out_dir: PathBuf,
    scenes: Vec<SceneSpec>,
    all: Vec<Method>,
    rounds: usize,
    frames: usize,
    spp: u32,
    temporal_frames: u32,
    temporal_spp: u32,
    /// The motion sequences (None: not run).
    motion: Option<motion::MotionPlan>,
}

/// The plan of `args`: the full run, --quick, or the --only / --scenes selection.
fn plan(args: &Args) -> anyhow::Result<Plan> {
    let out_dir = args.out_dir.clone().unwrap_or_else(|| {
        PathBuf::from(if args.quick {
            "out/bench-quick"
        } else if !args.only.is_empty() || !args.scenes.is_empty() {
            "out/bench-only"
        } else {
            "docs"
        })
    });
    let scenes: Vec<SceneSpec> = if args.quick {
        vec![SceneSpec::new("far-sphere", (64, 64), true)]
    } else {
        vec![
            SceneSpec::new("wavy-grazing", (320, 160), true),
            SceneSpec::new("far-sphere", (128, 128), true),
            SceneSpec::new("teapot", (320, 240), false),
            SceneSpec::new("bunny", (256, 256), false),
        ]
    };
    let rounds = args.rounds.unwrap_or(if args.quick { 1 } else { 3 }).max(1);
    // 24 timed frames per method in all (three rounds of 8), as many as one run of 20 did,
    // give or take.
    let frames = if args.quick {
        2
    } else {
        24usize.div_ceil(rounds).max(2)
    };
    let spp = if args.quick { 16 } else { 256 };
    let temporal_frames = if args.quick { 2 } else { 32 };
    let temporal_spp = if args.quick { 4 } else { 64 };
    // The extras (methods::extras) only where --only names them.
    let candidates = if args.only.is_empty() {
        methods::all()
    } else {
        methods::all()
            .into_iter()
            .chain(methods::extras())
            .collect()
    };
    let all: Vec<Method> = candidates
        .into_iter()
        .filter(|m| args.only.is_empty() || args.only.iter().any(|o| m.label.contains(o.as_str())))
        .collect();
    // Real meshes outside the full run, measured when named (--scenes suzanne,spot), and
    // spot under 16 lights (--scenes spot-16-lights: the shading a game's scene costs).
    let extras = [
        SceneSpec::new("suzanne", (256, 256), false),
        SceneSpec::new("spot", (256, 256), false),
        SceneSpec::new("spot-16-lights", (256, 256), false),
    ];
    let scenes: Vec<SceneSpec> = scenes
        .into_iter()
        .chain(extras)
        .filter(|s| {
            let extra = matches!(s.name, "suzanne" | "spot" | "spot-16-lights");
            if args.scenes.is_empty() {
                !extra
            } else {
                args.scenes.iter().any(|n| n == s.name)
            }
        })
        .collect();
    if all.is_empty() || scenes.is_empty() {
        anyhow::bail!(
            "--only {:?} --scenes {:?} select nothing",
            args.only,
            args.scenes
        );
    }
    Ok(Plan {
        out_dir,
        scenes,
        all,
        rounds,
        frames,
        spp,
        temporal_frames,
        temporal_spp,
        motion: (args.quick || args.motion || (args.only.is_empty() && args.scenes.is_empty()))
            .then_some(motion::MotionPlan {
                frames: if args.quick { 4 } else { motion::FRAMES },
                first_measured: if args.quick {
                    1
                } else {
                    motion::FIRST_MEASURED
                },
                spp: if args.quick { 4 } else { 64 },
            }),
    })
}

/// What every scene's measurement shares.
struct Bench<'a> {
    args: &'a Args,
    plan: &'a Plan,
    renderer: &'a Renderer,
    /// The subdivision depth of the footprint pipeline's truth.
    subdiv: u32,
}

fn main() -> anyhow::Result<()> {
    // Before any thread: an interrupted run leaves no staged `.tmp` output behind.
    anisophong::output::remove_staged_outputs_on_signals()?;
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let mut args: Args = anisophong_samples::parse_command_line();
    if args.deferred_check {
        args.only = verdict::SELECTION.split(',').map(String::from).collect();
        args.scenes = verdict::SCENES.iter().map(|s| s.to_string()).collect();
        args.out_dir
            .get_or_insert_with(|| PathBuf::from("out/deferred-check"));
    }
    let plan = plan(&args)?;
    if args.verdict {
        let run = read_run(&plan.out_dir)?;
        let text = verdict_of(&plan.out_dir, &run.rows, &run.device)?;
        return write_verdict(&plan.out_dir, &text);
    }
    std::fs::create_dir_all(&plan.out_dir)?;
    anisophong_samples::labels::register_font()?;
    if args.replot {
        return replot(&plan.out_dir, &plan.scenes, args.summary.as_deref());
    }
    let renderer = Renderer::new(Gpu::new(&GpuDesc {
        validation: false,
        device: args.device.clone(),
        display: None,
    })?);
    let device = renderer.gpu().name.clone();
    let driver = renderer.gpu().driver.clone();
    let full = !args.quick && args.only.is_empty() && args.scenes.is_empty();
    if args.textures {
        run_textures(&renderer, &args, &plan, &device)?;
        let counts = renderer.gpu().validation_counts();
        drop(renderer);
        return anisophong_samples::fail_on_validation_messages(&counts);
    }
    let bench = Bench {
        args: &args,
        plan: &plan,
        renderer: &renderer,
        subdiv: pipeline_subdiv(&methods::all()),
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut motion_rows: Vec<motion::MotionRow> = Vec::new();
    let started = std::time::Instant::now();
    for spec in &plan.scenes {
        bench.scene(spec, &mut rows, &mut motion_rows)?;
    }
    let Plan {
        out_dir,
        scenes,
        rounds,
        frames,
        spp,
        ..
    } = &plan;
    let (rounds, frames, spp) = (*rounds, *frames, *spp);
    tables::write_csv(&out_dir.join("tradeoff.csv"), &rows)?;
    write_json(
        &serde_json::json!({ "device": device, "driver": driver, "frames": frames, "rounds": rounds, "truth_spp": spp, "rows": rows, "motion": motion_rows }),
        &out_dir.join("tradeoff.json"),
    )?;
    if !motion_rows.is_empty() {
        motion::write_csv(&out_dir.join("motion.csv"), &motion_rows)?;
    }
    // The plots: the trade table's rows and TAA's points (still and turning).
    let plotted: Vec<Row> = rows
        .iter()
        .cloned()
        .chain(motion::plot_rows(&motion_rows))
        .collect();
    write_plots(out_dir, &plotted, scenes, &device)?;
    if full {
        run_textures(&renderer, &args, &plan, &device)?;
    }
    if full {
        let command = "make bench";
        let mut text = tables::tables(
            &rows,
            scenes,
            &device,
            &driver,
            (rounds, frames),
            spp,
            command,
        );
        if let Some(mp) = &plan.motion {
            text.push_str(&motion::table(&motion_rows, scenes, mp));
        }
        tables::update_benchmarks(&args.benchmarks, &text)?;
        let source = out_dir.join("tradeoff.json");
        let table = tables::summary(&rows, scenes, &device, &source.display().to_string());
        let first_page = args
            .summary
            .as_deref()
            .unwrap_or(Path::new("BENCHMARKS.md"));
        tables::update_summary(first_page, &table)?;
    }
    // The deferred criteria, where the run measured what they read (`make deferred-check`).
    if let Ok(text) = verdict_of(out_dir, &rows, &device) {
        write_verdict(out_dir, &text)?;
    }
    eprintln!(
        "bench: {} rows in {:.1} s; wrote {}",
        rows.len(),
        started.elapsed().as_secs_f64(),
        out_dir.display()
    );
    let counts = renderer.gpu().validation_counts();
    drop(renderer);
    anisophong_samples::fail_on_validation_messages(&counts)
}

/// The textured scenes' section: its rows, CSV and strips in the out dir, and its block of
/// docs/benchmarks/textures.md.
fn run_textures(renderer: &Renderer, args: &Args, plan: &Plan, device: &str) -> anyhow::Result<()> {
    let out_dir = if args.out_dir.is_none() && args.textures {
        PathBuf::from("docs")
    } else {
        plan.out_dir.clone()
    };
    std::fs::create_dir_all(&out_dir)?;
    let tp = textures::TexturePlan {
        rounds: plan.rounds,
        frames: plan.frames,
        spp: plan.spp,
    };
    let rows = textures::measure_all(renderer, &tp, &args.cache, &out_dir)?;
    textures::write_csv(&out_dir.join("textures.csv"), &rows)?;
    let command = if args.textures {
        "bench --textures"
    } else {
        "make bench"
    };
    let text = textures::table(&rows, device, &tp, command);
    tables::update_block(
        &args.textures_doc,
        (textures::BEGIN, textures::END),
        &text,
        "Textures",
    )
}

impl Bench<'_> {
    /// Measure every method on one scene: its truths, each method's error and time (the first
    /// round), the other timing rounds, the contact sheet, and the temporal slide.
    fn scene(
        &self,
        spec: &SceneSpec,
        rows: &mut Vec<Row>,
        motion_rows: &mut Vec<motion::MotionRow>,
    ) -> anyhow::Result<()> {
        let scene = anisophong_samples::load_scene(spec.name)?;
        let (truths, topts) = self.truths(&scene, spec)?;
        // One upload per mesh (as loaded, subdivided) for every method of the scene.
        let mut warm = WarmScene::new(scene.clone(), spec.size);
        let first = rows.len();
        let images = self.measure_methods(spec, &truths, &topts, &mut warm, rows)?;
        self.more_rounds(&mut warm, &mut rows[first..])?;
        self.contact_sheet(spec, &truths, &topts, &images, &rows[first..])?;
        if spec.temporal {
            self.temporal(spec, &scene, &topts, &mut rows[first..])?;
        }
        if let Some(mp) = &self.plan.motion {
            let spinning = anisophong_samples::load_scene_spinning(spec.name, motion::SPIN.1)?;
            motion_rows.extend(motion::measure(
                self.renderer,
                (spec, &scene, &spinning),
                &methods::motion_methods(),
                (&truths.loaded, &topts, self.plan.spp),
                mp,
                &self.args.cache,
                &self.plan.out_dir,
            )?);
        }
        Ok(())
    }

    /// The scene's truths (box and disk filter, on the mesh as loaded and subdivided where
    /// that changes it), cached.
    fn truths(&self, scene: &Scene, spec: &SceneSpec) -> anyhow::Result<(Truths, TruthOptions)> {
        let (args, spp, subdiv) = (self.args, self.plan.spp, self.subdiv);
        let topts = anisophong_samples::measure::box_truth_options(scene, spp);
        let dopts = TruthOptions {
            filter: Filter::Disk,
            ..topts.clone()
        };
        let render_truths = |depth: u32| -> anyhow::Result<(Frame, Frame, usize, bool)> {
            let p = truth::prepare_mesh(scene, depth, spec.size)?;
            let (b, cached) = truth::cached(&p, &topts, &args.cache, true)?;
            let (d, _) = truth::cached(&p, &dopts, &args.cache, true)?;
            Ok((b, d, p.triangle_count(), cached))
        };
        let (loaded, loaded_disk, loaded_tris, from_cache) = render_truths(0)?;
        let subdivided_tris = truth::prepare_mesh(scene, subdiv, spec.size)?.triangle_count();
        let subdivided = if subdivided_tris != loaded_tris {
            let (b, d, _, _) = render_truths(subdiv)?;
            Some((b, d))
        } else {
            None
        };
        eprintln!(
            "{}: truth {} ({spp} spp, box) on {loaded_tris} triangles{}{}",
            spec.name,
            topts.normals,
            if subdivided.is_some() {
                format!(" and on the {subdivided_tris} of the subdivided mesh")
            } else {
                " (subdivision changes nothing)".to_string()
            },
            if from_cache { ", from cache" } else { "" }
        );
        let truths = Truths {
            loaded,
            loaded_disk,
            subdivided,
        };
        Ok((truths, topts))
    }

    /// Every method once: its image, error and first round of timing.
    fn measure_methods(
        &self,
        spec: &SceneSpec,
        truths: &Truths,
        topts: &TruthOptions,
        warm: &mut WarmScene,
        rows: &mut Vec<Row>,
    ) -> anyhow::Result<Vec<Frame>> {
        let (renderer, out_dir, frames) = (self.renderer, &self.plan.out_dir, self.plan.frames);
        let mut images: Vec<Frame> = Vec::new();
        for m in &self.plan.all {
            let measured = measure(renderer, warm, m, frames)?;
            if let Some(k) = &measured.k_map {
                let s = anisophong_samples::kmap::stats(k, m.opts.samples, m.opts.tolerance);
                anisophong_samples::kmap::write(
                    k,
                    m.opts.samples,
                    &s,
                    &out_dir.join(kmap_name(spec.name, m)),
                )?;
            }
            let (truth, disk_truth, truth_mesh) = truths.of(m);
            let frame = measured.frame.clone();
            let metrics = compare(&frame, truth);
            let disk = compare(&frame, disk_truth);
            let vs_loaded = compare(&frame, &truths.loaded);
            let (median, min, max) = measured.gpu_ms();
            rows.push(Row {
                scene: spec.name.into(),
                family: m.family.name().into(),
                option: m.option.clone(),
                method: m.label.clone(),
                param: m.param,
                truth: topts.normals.to_string(),
                filter: topts.filter.to_string(),
                truth_mesh: truth_mesh.into(),
                width: spec.size.0,
                height: spec.size.1,
                triangles: measured.stats.triangles,
                gpu_ms_median: median,
                gpu_ms_min: min,
                gpu_ms_max: max,
                frames: measured.stats.gpu_ms.as_ref().map_or(0, |t| t.frames),
                rounds: 1,
                fragment_invocations_per_covered_pixel: measured.fragment_invocations() as f64
                    / metrics.covered_pixels.max(1) as f64,
                shading_evaluations_per_covered_pixel: measured
                    .evaluations_per_pixel(m, metrics.covered_pixels),
                metrics,
                flip_mean: flip_mean(&frame, truth),
                disk_rmse: disk.rmse,
                disk_interior_rmse: disk.interior_rmse,
                loaded_rmse: vs_loaded.rmse,
                loaded_interior_rmse: vs_loaded.interior_rmse,
                excess_flicker: None,
                shading_passes_ms: (measured.stats.shading_passes_ms.iter())
                    .map(|p| (p.pass.clone(), p.timing.median_ms))
                    .collect(),
            });
            images.push(frame);
            eprintln!(
                "  {:<28} {:>9.3} ms  rmse {:.5} ({} mesh truth)",
                m.label,
                rows.last().map_or(0.0, |r| r.gpu_ms_median),
                metrics.rmse,
                truth_mesh
            );
        }
        Ok(images)
    }

    /// The other timing rounds, interleaved over the scene's methods; each row's time becomes
    /// the median of its rounds' medians.
    fn more_rounds(&self, warm: &mut WarmScene, scene_rows: &mut [Row]) -> anyhow::Result<()> {
        let (renderer, all, frames, rounds) = (
            self.renderer,
            &self.plan.all,
            self.plan.frames,
            self.plan.rounds,
        );
        // The other timing rounds, interleaved over the scene's methods.
        let mut medians: Vec<Vec<f64>> = scene_rows.iter().map(|r| vec![r.gpu_ms_median]).collect();
        for _ in 1..rounds {
            for (i, m) in all.iter().enumerate() {
                let (median, min, max) = measure_time(renderer, warm, m, frames)?;
                medians[i].push(median);
                let r = &mut scene_rows[i];
                (r.gpu_ms_min, r.gpu_ms_max) = (r.gpu_ms_min.min(min), r.gpu_ms_max.max(max));
            }
        }
        if rounds > 1 {
            for (r, mut t) in scene_rows.iter_mut().zip(medians) {
                t.sort_by(f64::total_cmp);
                (r.gpu_ms_median, r.rounds) = (t[t.len() / 2], t.len());
                eprintln!(
                    "  {:<28} {:>9.3} ms  (median of {} rounds: {})",
                    r.method,
                    r.gpu_ms_median,
                    t.len(),
                    t.iter()
                        .map(|x| format!("{x:.2}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                );
            }
        }
        Ok(())
    }

    /// The labelled contact sheet of the scene's images against its truth.
    fn contact_sheet(
        &self,
        spec: &SceneSpec,
        truths: &Truths,
        topts: &TruthOptions,
        images: &[Frame],
        scene_rows: &[Row],
    ) -> anyhow::Result<()> {
        let (all, out_dir, spp) = (&self.plan.all, &self.plan.out_dir, self.plan.spp);
        let panels: Vec<(Panel<'_>, &Frame)> = all
            .iter()
            .zip(images)
            .zip(scene_rows)
            .map(|((m, f), r)| {
                (
                    Panel {
                        title: m.label.clone(),
                        detail: format!(
                            "{} ms, RMSE {:.4}{}",
                            anisophong_samples::labels::plain_ms(r.gpu_ms_median),
                            r.metrics.rmse,
                            if r.truth_mesh == "subdivided" {
                                " (subdiv. truth)"
                            } else {
                                ""
                            }
                        ),
                        frame: f,
                    },
                    truths.of(m).0,
                )
            })
            .collect();
        pictures::contact_sheet(
            &out_dir.join(format!("contact-{}.png", spec.name)),
            &format!("truth: {}, {spp} spp", topts.normals),
            &truths.loaded,
            &panels,
        )?;
        Ok(())
    }

    /// The temporal slide: a representative subset of the methods over frames of a slow
    /// camera slide, their excess flicker against the truth's, and the strip.
    fn temporal(
        &self,
        spec: &SceneSpec,
        scene: &Scene,
        topts: &TruthOptions,
        scene_rows: &mut [Row],
    ) -> anyhow::Result<()> {
        let (args, renderer, all, out_dir) =
            (self.args, self.renderer, &self.plan.all, &self.plan.out_dir);
        let (temporal_frames, temporal_spp) = (self.plan.temporal_frames, self.plan.temporal_spp);
        // At half the size, for a representative subset of the methods (32 frames each).
        let tsize = ((spec.size.0 / 2).max(16), (spec.size.1 / 2).max(16));
        let ts: Vec<Scene> = (0..temporal_frames)
            .map(|t| slid(scene, t, tsize.1))
            .collect();
        let tt = TruthOptions {
            spp: temporal_spp,
            ..topts.clone()
        };
        // The slide's truth on the loaded mesh (on the shipped temporal scenes the
        // subdivision pre-pass changes nothing: the log line above says so).
        let mut truth_frames = Vec::new();
        for s in &ts {
            let p = truth::prepare_mesh(s, 0, tsize)?;
            truth_frames.push(truth::cached(&p, &tt, &args.cache, false)?.0);
        }
        let mut strip_rows: Vec<(String, Vec<Frame>)> =
            vec![(format!("truth ({temporal_spp} spp)"), truth_frames.clone())];
        for (mi, m) in all.iter().enumerate() {
            if !m.temporal {
                continue;
            }
            let mut fr = Vec::new();
            for s in &ts {
                let p = anisophong::prepare(s, &m.opts, Some(tsize))?;
                fr.push(renderer.render(&p, &m.opts, FrameCount(1))?.0);
            }
            let flicker = excess_flicker(&fr, &truth_frames);
            let row = &mut scene_rows[mi];
            row.excess_flicker = Some(flicker);
            if m.strip {
                strip_rows.push((
                    format!(
                        "{}\n{} ms, flicker {:.4}",
                        m.label,
                        anisophong_samples::labels::plain_ms(row.gpu_ms_median),
                        flicker
                    ),
                    fr,
                ));
            }
        }
        pictures::frame_strip(
            &out_dir.join(format!("flicker-{}.png", spec.name)),
            "frames 1-{n} of the slide (quarter-pixel steps), middle crop x{zoom}; ms: GPU time \
             at the bench's size",
            &strip_rows,
        )?;
        Ok(())
    }
}
