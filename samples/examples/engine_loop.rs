//! A game loop on the engine: two meshes (the Suzanne OBJ and a builtin sphere) uploaded once,
//! `--instances N` instances of them in a grid, each moving every frame, a moving point light
//! and an orbiting camera, all as per-frame inputs (`FrameInputs`: no upload after the first
//! frame); frames recorded into the loop's own command buffers and images, two in flight; the
//! last frame read back and compared with a fresh `Renderer::render` of the final state.
//!
//!     cargo run --release -p anisophong-samples --example engine_loop -- --instances N \
//!         --frames F [the render command's shading options] --out FILE.png --stats FILE.json
//!
//! The JSON: `mesh_uploads`, `scene_uploads` (uploads after the first frame), `instances`,
//! `frames`, `cpu_ms` (median, min, max per frame: making and writing the inputs, recording,
//! submitting; not the wait for a free frame), `gpu_ms` (timestamps around the draw),
//! `last_frame_record` (the last frame's `RecordStats`: objects drawn and culled, draw calls,
//! one per mesh as instances of a mesh are one instanced draw), `validation` and
//! `last_frame_max_diff`.
//!
//! With `--live` the instances are live objects (`LiveScene`, `Renderer::record_live`): the
//! camera and lights stay, every `--move-every`-th instance is moved on frames 1, 5, 9, ...,
//! and the JSON has `cpu_ms_unchanged` and `cpu_ms_changed` (the frames where nothing / some
//! instances changed since the frame before), `records_written` and `last_frame_max_diff`
//! (against a fresh render of the live scene's snapshot).
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anisophong::glam::{DMat4, DVec3};
use anisophong::output::{check_distinct, check_writable, Outputs};
use anisophong::render::{
    read_pixels, FrameData, FrameInputs, LiveScene, ObjectState, OffscreenTarget, RecordStats,
    Technique,
};
use anisophong::scene::builtin::BuiltinParams;
use anisophong::scene::mesh::Mesh;
use anisophong::scene::{Falloff, Light, Material, ObjectDesc, SceneBuilder};
use anisophong::vk::{Buffer, Commands, Queries};
use anisophong::{prepare, Frame, FrameCount, Gpu, GpuDesc, PreparedScene, Renderer};
use anisophong_samples::ShadingArgs;
use clap::Parser;
use serde_json::json;

#[derive(Parser)]
struct Args {
    /// Instances, alternately Suzannes and spheres, in a square grid.
    #[arg(long, default_value_t = 100)]
    instances: usize,
    /// Frames to run (the first is a warm-up: not in cpu_ms or gpu_ms).
    #[arg(long, default_value_t = 60)]
    frames: usize,
    #[arg(long, default_value_t = 320)]
    width: u32,
    #[arg(long, default_value_t = 240)]
    height: u32,
    #[command(flatten)]
    shading: ShadingArgs,
    /// The last frame as an sRGB PNG.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The loop's statistics as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Enable the Vulkan validation layer (also ANISOPHONG_VALIDATION=1); any message fails
    /// the run.
    #[arg(long)]
    validation: bool,
    /// Live objects (`LiveScene`, `Renderer::record_live`) instead of per-frame inputs: the
    /// camera and lights still, every `--move-every`-th instance moved on frames 1, 5, 9, ...
    /// (the three after each change nothing); the JSON then has `cpu_ms_unchanged`,
    /// `cpu_ms_changed` and `records_written` (per kind of frame, the median).
    #[arg(long)]
    live: bool,
    /// --live: a changing frame moves instances 0, N, 2N, ...
    #[arg(long, default_value_t = 10)]
    move_every: usize,
}

/// One frame in flight: its commands, buffers, timestamps and images.
struct Slot {
    commands: Commands,
    data: FrameData,
    queries: Queries,
    target: OffscreenTarget,
    pending: bool,
}

impl Slot {
    /// Before frame `f` reuses the slot: wait for its frame f - 2 and take that frame's GPU
    /// time (the warm-up frame 0 is not counted).
    fn finish(&mut self, f: usize, gpu_ms: &mut Vec<f64>) -> anyhow::Result<()> {
        if self.pending {
            self.commands.wait()?;
            self.pending = false;
            if f >= 3 {
                gpu_ms.extend(self.queries.read_ms()?.map(|ms| ms[1]));
            }
        }
        Ok(())
    }
}

/// The grid: instance i's place, and the side of the square it lies in.
fn grid(n: usize) -> (Vec<DVec3>, f64) {
    let side = (n as f64).sqrt().ceil().max(1.0);
    let places = (0..n)
        .map(|i| {
            let (x, z) = ((i as f64 % side), (i as f64 / side).floor());
            DVec3::new(x - (side - 1.0) * 0.5, 0.0, z - (side - 1.0) * 0.5)
        })
        .collect();
    (places, side)
}

/// Every instance's state at frame `f`: bobbing and turning about its own axis, each with its
/// own phase.
fn states(scene: &PreparedScene, places: &[DVec3], base: &[DMat4], f: usize) -> Vec<ObjectState> {
    let t = f as f64 * 0.05;
    places
        .iter()
        .zip(base)
        .zip(&scene.objects)
        .enumerate()
        .map(|(i, ((p, b), o))| {
            let phase = i as f64 * 0.37;
            let lift = DVec3::new(0.0, 0.15 * (t * 2.0 + phase).sin(), 0.0);
            let spin = DMat4::from_rotation_y(t + phase);
            ObjectState {
                transform: DMat4::from_translation(*p + lift) * spin * *b,
                material: o.material,
            }
        })
        .collect()
}

/// The lights at frame `f`: a fixed directional light and a point light circling the grid,
/// its intensity falling off as the inverse square of the distance and ending at the grid's
/// side (so it lights the instances near it: a lamp, not a sun).
fn lights(side: f64, f: usize) -> Vec<Light> {
    let t = f as f64 * 0.05;
    let height = 0.4 * side + 1.0;
    let position = DVec3::new(0.6 * side * t.cos(), height, 0.6 * side * t.sin());
    vec![
        Light::directional(DVec3::new(0.3, 1.0, 0.5).normalize(), DVec3::splat(0.6)),
        Light::point(
            position,
            // As bright at the grid's height as the light without falloff was.
            DVec3::new(0.6, 0.5, 0.4) * height * height,
            Falloff::InverseSquare {
                range: Some(side.max(4.0) * 1.5),
            },
        ),
    ]
}

/// `--live`'s loop: what it draws with.
struct LiveRun<'a> {
    renderer: &'a Renderer,
    t: &'a Technique,
    places: &'a [DVec3],
    base: &'a [DMat4],
    readback: &'a Buffer,
}

impl LiveRun<'_> {
    /// The frames of `--live` on `uploaded`, two in flight: the CPU ms and records written
    /// of the unchanged ([0]) and changed ([1]) frames after the warm-up, the last frame's
    /// image, and the live scene.
    #[allow(clippy::type_complexity)]
    fn frames(
        &self,
        uploaded: anisophong::render::GpuScene,
        slots: &mut [Slot],
        args: &Args,
    ) -> anyhow::Result<([Vec<f64>; 2], [Vec<usize>; 2], Vec<[f32; 4]>, LiveScene)> {
        let camera = uploaded.scene().camera.clone();
        let mut live = LiveScene::new(uploaded);
        let handles = live.handles();
        // Each instance in its grid cell (the scene as built has them all at its centre).
        let place = |i: usize, lift: f64| {
            DMat4::from_translation(self.places[i] + DVec3::new(0.0, lift, 0.0)) * self.base[i]
        };
        for (i, h) in handles.iter().enumerate() {
            live.set_transform(*h, place(i, 0.0))?;
        }
        let mut frames = [live.frame(self.renderer)?, live.frame(self.renderer)?];
        let (mut cpu, mut records) = ([Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
        let mut ignored = Vec::new();
        for f in 0..args.frames {
            let slot = &mut slots[f % 2];
            slot.finish(f, &mut ignored)?;
            let start = Instant::now();
            // Frames 1, 5, 9, ... move every move_every-th instance (a bob, as the inputs
            // loop's); the three after each change nothing. With two frames in flight the
            // first of them still writes the moved records into its own buffers (the frame
            // before wrote them into the other's); the next two write none.
            let changed = f % 4 == 1;
            if changed {
                for (i, h) in handles.iter().enumerate().step_by(args.move_every.max(1)) {
                    let lift = 0.15 * (f as f64 * 0.1 + i as f64).sin();
                    live.set_transform(*h, place(i, lift))?;
                }
            }
            let cmd = slot.commands.cmd;
            slot.commands.begin()?;
            let ts = anisophong::ash::vk::PipelineStageFlags2::ALL_COMMANDS;
            slot.queries.reset(cmd);
            slot.queries.timestamp(cmd, 0, ts);
            slot.target.begin(cmd);
            let target = slot.target.draw_target();
            let frame = &mut frames[f % 2];
            // SAFETY: as the inputs loop's: this device's command buffer, begun, submitted
            // below; the slot's images outlive it; the frame's buffers are in no pending
            // frame (the slot's fence was waited for).
            unsafe {
                self.renderer
                    .record_live(cmd, &mut live, self.t, &camera, &target, frame)?
            };
            slot.queries.timestamp(cmd, 1, ts);
            if f + 1 == args.frames {
                slot.target.copy_to(cmd, self.readback);
            }
            slot.commands.end()?;
            slot.commands.submit()?;
            slot.pending = true;
            // The first frame of each frame in flight writes everything: not counted.
            if f > 1 {
                cpu[changed as usize].push(start.elapsed().as_secs_f64() * 1e3);
                records[changed as usize].push(frame.records_written());
            }
        }
        for f in [args.frames, args.frames + 1] {
            slots[f % 2].finish(f, &mut ignored)?;
        }
        Ok((cpu, records, read_pixels(self.readback)?, live))
    }
}

/// The largest difference of two images, over every channel.
fn max_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0f32, f32::max)
}

fn summary(mut v: Vec<f64>) -> serde_json::Value {
    if v.is_empty() {
        return serde_json::Value::Null;
    }
    v.sort_by(f64::total_cmp);
    json!({"median": v[v.len() / 2], "min": v[0], "max": v[v.len() - 1]})
}

fn main() -> anyhow::Result<()> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let args = Args::parse();
    if !(1..=100_000).contains(&args.instances) {
        anyhow::bail!(
            "--instances {} is out of range; it must be from 1 to 100000",
            args.instances
        );
    }
    if !(2..=100_000).contains(&args.frames) {
        anyhow::bail!(
            "--frames {} is out of range; it must be from 2 to 100000",
            args.frames
        );
    }
    let given: Vec<(&str, &std::path::Path)> = [("--out", &args.out), ("--stats", &args.stats)]
        .into_iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
        .collect();
    for (_, p) in &given {
        check_writable(p)?;
    }
    check_distinct(&given)?;
    let mut opts = args.shading.options()?;
    let gpu = Gpu::new(&GpuDesc {
        validation: args.validation,
        ..Default::default()
    })?;
    let counts = gpu.validation_counts();
    if let Some(note) =
        anisophong_samples::fit_stage(&mut opts, args.shading.stage.is_some(), &gpu)?
    {
        eprintln!("note: {note}");
    }

    // The scene: two meshes, N instances of them.
    let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let suzanne = Arc::new(Mesh::load_obj(&models.join("suzanne.obj"))?);
    // Suzanne's file places her off the origin: centred and scaled to fit a cell.
    let lo = suzanne.positions.iter().fold(DVec3::MAX, |a, &p| a.min(p));
    let hi = suzanne.positions.iter().fold(DVec3::MIN, |a, &p| a.max(p));
    let centre = (lo + hi) * 0.5;
    let radius = suzanne
        .positions
        .iter()
        .map(|p| p.distance(centre))
        .fold(0.0, f64::max);
    let fit = 0.45 / radius;
    let (places, side) = grid(args.instances);
    let mut b = SceneBuilder::new("engine loop")
        .size(args.width, args.height)
        .camera(
            [0.0, 0.9 * side + 1.0, 1.1 * side + 1.0],
            [0.0; 3],
            [0.0, 1.0, 0.0],
            45.0,
        )
        .near_far(0.05, 10.0 * side + 20.0)
        .ambient([0.08; 3]);
    for l in lights(side, 0) {
        b = b.light(l);
    }
    let sphere = BuiltinParams {
        segments: Some(16),
        ..Default::default()
    };
    for i in 0..args.instances {
        let warm = 0.3 + 0.5 * (i % 7) as f64 / 7.0;
        let material = Material {
            ka: DVec3::splat(0.1),
            kd: DVec3::new(warm, 0.5, 0.8 - 0.5 * warm),
            ks: DVec3::splat(0.5),
            shininess: 120.0,
            double_sided: true,
        };
        b = b.object(if i % 2 == 0 {
            ObjectDesc::mesh(suzanne.clone(), material)
                .scale(fit)
                .translate((-centre * fit).to_array())
        } else {
            ObjectDesc::builtin("sphere", sphere.clone(), material).scale(0.3)
        });
    }
    let scene = b.build()?;
    let prepared = prepare(&scene, &opts, None)?;
    // Each object's own placement in its cell (centred and scaled), the base of its
    // per-frame transform.
    let base: Vec<DMat4> = scene.objects.iter().map(|o| o.transform).collect();

    let renderer = Renderer::new(gpu.clone());
    let t = Technique::new(&opts)?;
    renderer.check(&prepared, &t)?;
    let uploaded = renderer.upload(&prepared)?;
    let mesh_uploads = uploaded.mesh_uploads;
    let size = (prepared.width, prepared.height);
    let readback = Buffer::new(
        &gpu,
        "last frame",
        size.0 as u64 * size.1 as u64 * 16,
        anisophong::ash::vk::BufferUsageFlags::TRANSFER_DST,
        anisophong::gpu_allocator::MemoryLocation::GpuToCpu,
    )?;
    let mut slots = Vec::new();
    for i in 0..2 {
        slots.push(Slot {
            commands: Commands::new(&gpu, &format!("engine loop frame {i}"))?,
            data: renderer.frame_data(&uploaded)?,
            queries: Queries::new(&gpu, 2)?,
            target: OffscreenTarget::new(&gpu, &t, size)?,
            pending: false,
        });
    }

    if args.live {
        let run = LiveRun {
            renderer: &renderer,
            t: &t,
            places: &places,
            base: &base,
            readback: &readback,
        };
        let (cpu, records, last, live) = run.frames(uploaded, &mut slots, &args)?;
        let camera = prepared.camera.clone();
        let (expected, _) = renderer.render(&live.snapshot(&camera), &opts, FrameCount(1))?;
        let max_diff = max_diff(&last, &expected.radiance);
        drop(slots);
        drop(live);
        drop(renderer);
        gpu.collect_garbage();
        let median = |v: &Vec<usize>| {
            let mut v = v.clone();
            v.sort_unstable();
            v.get(v.len() / 2).copied()
        };
        let stats = json!({
            "device": gpu.name,
            "mode": opts.mode,
            "width": size.0,
            "height": size.1,
            "instances": args.instances,
            "frames": args.frames,
            "live": true,
            "moved_per_changed_frame": args.instances.div_ceil(args.move_every.max(1)),
            "cpu_ms_unchanged": summary(cpu[0].clone()),
            "cpu_ms_changed": summary(cpu[1].clone()),
            "records_written": {"unchanged": median(&records[0]), "changed": median(&records[1])},
            "validation": {
                "errors": counts.errors(),
                "warnings": counts.warnings(),
            },
            "last_frame_max_diff": max_diff,
        });
        return finish(&args, &stats, &counts, (size, last));
    }
    let (mut cpu_ms, mut gpu_ms) = (Vec::new(), Vec::new());
    let mut uploads_after_first = 0;
    let mut record = RecordStats::default();
    let ts = anisophong::ash::vk::PipelineStageFlags2::ALL_COMMANDS;
    for f in 0..args.frames {
        let slot = &mut slots[f % 2];
        slot.finish(f, &mut gpu_ms)?;
        if f == 1 {
            uploads_after_first = renderer.setup_stats().scene_uploads;
        }
        let start = Instant::now();
        let camera = prepared.camera.orbited(f as f64 * 0.3);
        let objects = states(&prepared, &places, &base, f);
        let lights = lights(side, f);
        let inputs = FrameInputs {
            camera: &camera,
            objects: Some(&objects),
            lights: Some(&lights),
            ambient: None,
        };
        let cmd = slot.commands.cmd;
        slot.commands.begin()?;
        slot.queries.reset(cmd);
        slot.queries.timestamp(cmd, 0, ts);
        slot.target.begin(cmd);
        let target = slot.target.draw_target();
        // SAFETY: the slot's command buffer is of this device and begun; it is submitted on
        // the renderer's queue below, and the slot's images outlive it (its fence is waited
        // for before the slot is reused or dropped).
        record = unsafe {
            renderer.record_inputs(cmd, &uploaded, &t, &inputs, &target, &mut slot.data)?
        };
        slot.queries.timestamp(cmd, 1, ts);
        if f + 1 == args.frames {
            slot.target.copy_to(cmd, &readback);
        }
        slot.commands.end()?;
        slot.commands.submit()?;
        slot.pending = true;
        if f > 0 {
            cpu_ms.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    for f in [args.frames, args.frames + 1] {
        slots[f % 2].finish(f, &mut gpu_ms)?;
    }
    let scene_uploads = renderer.setup_stats().scene_uploads - uploads_after_first;
    let last = read_pixels(&readback)?;

    // The final state rendered afresh, as a scene of its own.
    let f = args.frames - 1;
    let mut fresh = (*prepared).clone();
    fresh.camera = prepared.camera.orbited(f as f64 * 0.3);
    fresh.view = fresh.camera.view();
    fresh.lights = lights(side, f);
    for (o, s) in fresh
        .objects
        .iter_mut()
        .zip(states(&prepared, &places, &base, f))
    {
        (o.transform, o.material) = (s.transform, s.material);
    }
    let (expected, _) = renderer.render(&fresh, &opts, FrameCount(1))?;
    let max_diff = max_diff(&last, &expected.radiance);

    drop(slots);
    drop(uploaded);
    drop(renderer);
    gpu.collect_garbage();
    let stats = json!({
        "device": gpu.name,
        "mode": opts.mode,
        "options": opts,
        "width": size.0,
        "height": size.1,
        "instances": args.instances,
        "frames": args.frames,
        "triangles_drawn": prepared.triangle_count(),
        "mesh_uploads": mesh_uploads,
        "scene_uploads": scene_uploads,
        "last_frame_record": record,
        "cpu_ms": summary(cpu_ms),
        "gpu_ms": summary(gpu_ms),
        "validation": {
            "enabled": args.validation
                || std::env::var("ANISOPHONG_VALIDATION").is_ok_and(|v| v == "1" || v == "true"),
            "errors": counts.errors(),
            "warnings": counts.warnings(),
        },
        "last_frame_max_diff": max_diff,
    });
    finish(&args, &stats, &counts, (size, last))
}

/// Print the statistics, fail on any validation message, and write `--out` (the last frame)
/// and `--stats`, all or none.
fn finish(
    args: &Args,
    stats: &serde_json::Value,
    counts: &anisophong::vk::ValidationCounts,
    (size, last): ((u32, u32), Vec<[f32; 4]>),
) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(stats)?);
    anisophong_samples::fail_on_validation_messages(counts)?;
    let mut outputs = Outputs::new();
    if let Some(p) = &args.out {
        let frame = Frame {
            width: size.0,
            height: size.1,
            radiance: last,
        };
        outputs.png(&frame, p)?;
    }
    if let Some(p) = &args.stats {
        outputs.json(stats, p)?;
    }
    outputs.commit()?;
    Ok(())
}
