//! The retained renderer: one upload and one pipeline build for a whole camera orbit, no
//! allocation after the second frame, the orbit's last frame equal to a fresh render from the
//! orbited camera; two threads rendering at once; a caller recording the draw into its own
//! command buffer and images. All with the validation layer on.
use anisophong::ash::vk;
use anisophong::render::offscreen::read_pixels;
use anisophong::render::{FrameData, FramePlan, GpuScene, OffscreenTarget, RecordStats, Technique};
use anisophong::vk::buffer::Buffer;
use anisophong::vk::commands::Commands;
use anisophong::{prepare, Camera, Frame, FrameCount, Mode, Renderer, Scene, ShadingOptions};
use anisophong_tests::{
    camera_and_light, max_diff_covered, scene, scenes_dir, Harness, SPHERE_AND_TEAPOT,
};

fn teapot() -> Scene {
    Scene::load(&scenes_dir().join("teapot.toml")).unwrap()
}

#[test]
fn an_orbit_uploads_once_builds_once_and_ends_where_a_fresh_render_does() {
    let h = Harness::new();
    let gpu = h.renderer().gpu().clone();
    let s = teapot();
    let size = (96, 72);
    for mode in [Mode::Phong, Mode::Aniso] {
        let o = ShadingOptions::new(mode);
        let renderer = Renderer::new(gpu.clone());
        let prepared = prepare(&s, &o, Some(size)).unwrap();
        let uploaded = renderer.upload(&prepared).unwrap();
        let t = Technique::new(&o).unwrap();
        let (last, stats) = renderer
            .render_frames(&uploaded, &t, &FramePlan::orbit(100, 90.0))
            .unwrap();
        assert_eq!(stats.frames.len(), 101, "a warm-up frame and 100 timed");
        assert_eq!(stats.setup.scene_uploads, 1);
        assert_eq!(stats.setup.pipelines_built, 1);
        let allocations: Vec<usize> = stats.frames.iter().map(|f| f.allocations).collect();
        println!(
            "{mode}: allocations after frames 1, 2, 3, 101: {} {} {} {}; setup {:?}",
            allocations[0], allocations[1], allocations[2], allocations[100], stats.setup
        );
        // Never more after the second frame (both slots made). Fewer may come: the upload
        // does not wait for its set-up pass, and its staging memory is freed when that pass
        // has finished, which on a loaded machine can be a frame or two later.
        assert!(
            allocations[1..].windows(2).all(|w| w[1] <= w[0]),
            "{mode}: allocations grow after the second frame: {allocations:?}"
        );
        // A fresh render, on a fresh renderer, from the camera turned by 90 degrees.
        let mut turned = s.clone();
        turned.camera = s.camera.orbited(90.0);
        let fresh_renderer = Renderer::new(gpu.clone());
        let (fresh, _) = fresh_renderer
            .render(
                &prepare(&turned, &o, Some(size)).unwrap(),
                &o,
                FrameCount(1),
            )
            .unwrap();
        let (d, n) = max_diff_covered(&last, &fresh);
        let (moved, _) = max_diff_covered(
            &last,
            &renderer.render(&prepared, &o, FrameCount(1)).unwrap().0,
        );
        println!("{mode}: last orbit frame vs a fresh render: max {d:.2e} over {n} pixels; vs the start: {moved:.3}");
        assert!(n > 1000, "{n} pixels covered by both");
        assert!(d <= 2e-3, "{mode}: {d}");
        assert!(moved > 0.05, "{mode}: the camera did not move");
    }
}

#[test]
fn an_orbit_turns_counter_clockwise_seen_from_above() {
    // Eye on +z looking at the origin, up +y: a quarter turn right-handed about +y puts it
    // on +x.
    let c = anisophong::scene::Camera {
        eye: glam::DVec3::new(0.0, 1.0, 4.0),
        target: glam::DVec3::ZERO,
        up: glam::DVec3::Y,
        fov_y_deg: 45.0,
        near: 0.1,
        far: 10.0,
    };
    let q = c.orbited(90.0);
    assert!(
        (q.eye - glam::DVec3::new(4.0, 1.0, 0.0)).length() < 1e-12,
        "{:?}",
        q.eye
    );
    assert_eq!(q.target, c.target);
}

#[test]
fn two_threads_render_at_once() {
    let h = Harness::new();
    let s = scene(&std::fs::read_to_string(scenes_dir().join("far-sphere.toml")).unwrap());
    let o = ShadingOptions::new(Mode::Aniso);
    let p = prepare(&s, &o, Some((48, 48))).unwrap();
    let (alone, _) = h.renderer().render(&p, &o, FrameCount(1)).unwrap();
    let results: Vec<Frame> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|_| {
                scope.spawn(|| {
                    let mut last = None;
                    for _ in 0..5 {
                        last = Some(h.renderer().render(&p, &o, FrameCount(2)).unwrap().0);
                    }
                    last.unwrap()
                })
            })
            .collect();
        handles.into_iter().map(|t| t.join().unwrap()).collect()
    });
    for f in &results {
        assert_eq!(f.radiance, alone.radiance, "a concurrent render differs");
    }
    // Harness::drop asserts that the validation layer said nothing.
}

/// A caller's frame: its images, a readback buffer and a command buffer holding the
/// transitions, the renderer's recorded draw and the copy of the colour image into the
/// readback (recorded, not submitted).
struct CallerFrame {
    commands: Commands,
    readback: Buffer,
    images: OffscreenTarget,
    data: FrameData,
    stats: RecordStats,
}

fn caller_frame(
    r: &Renderer,
    uploaded: &GpuScene,
    t: &Technique,
    camera: &Camera,
    (w, hh): (u32, u32),
) -> CallerFrame {
    let gpu = r.gpu().clone();
    let images = OffscreenTarget::new(&gpu, t, (w, hh)).unwrap();
    let readback = Buffer::new(
        &gpu,
        "caller readback",
        (w * hh * 16) as u64,
        vk::BufferUsageFlags::TRANSFER_DST,
        anisophong::gpu_allocator::MemoryLocation::GpuToCpu,
    )
    .unwrap();
    let mut data = r.frame_data(uploaded).unwrap();
    let commands = Commands::new(&gpu, "caller commands").unwrap();
    let cmd = commands.cmd;
    commands.begin().unwrap();
    images.begin(cmd);
    // SAFETY: the commands and images are this device's; submitted and waited for below.
    let stats =
        unsafe { r.record(cmd, uploaded, t, camera, &images.draw_target(), &mut data) }.unwrap();
    images.copy_to(cmd, &readback);
    commands.end().unwrap();
    CallerFrame {
        commands,
        readback,
        images,
        data,
        stats,
    }
}

/// Every mode recorded into a caller's command buffer and images gives the image
/// `Renderer::render` gives, bit for bit: one sample, MSAA (resolved into the caller's
/// image), SSAA at s = 3 (the renderer's own large images, averaged and blitted in) and the
/// deferred pipeline (its visibility and radiance images, the radiance blitted in; and its
/// multisampled visibility samples, and its wavefront passes).
#[test]
fn a_caller_records_the_draw_into_its_own_command_buffer_and_images() {
    let h = Harness::new();
    let r = h.renderer();
    let s = teapot();
    let size = (80u32, 60u32);
    let mut msaa = ShadingOptions::new(Mode::Aniso);
    msaa.msaa = 4;
    let mut ssaa = ShadingOptions::new(Mode::Ssaa);
    ssaa.samples = 3;
    // The deferred pipeline: hybrid, and walking with its candidates and alpha.
    let mut deferred = ShadingOptions::new(Mode::Aniso);
    deferred.pipeline = anisophong::RenderPath::Deferred;
    let mut deferred_walk = deferred.clone();
    deferred_walk.edge = anisophong::Edge::Walk;
    // And with visibility samples (`--msaa 4`: a second, multisampled visibility pass).
    let mut deferred_samples = deferred_walk.clone();
    deferred_samples.msaa = 4;
    // And as wavefront passes (their buffers in the frame's own deferred images).
    let mut deferred_wavefront = deferred_samples.clone();
    deferred_wavefront.deferred_passes = anisophong::DeferredPasses::Wavefront;
    for o in [
        ShadingOptions::new(Mode::Phong),
        ShadingOptions::new(Mode::Aniso),
        msaa,
        ssaa,
        deferred,
        deferred_walk,
        deferred_samples,
        deferred_wavefront,
    ] {
        let prepared = prepare(&s, &o, Some(size)).unwrap();
        let uploaded = r.upload(&prepared).unwrap();
        let t = Technique::new(&o).unwrap();
        let frame = caller_frame(r, &uploaded, &t, &prepared.camera, size);
        frame.commands.submit_and_wait().unwrap();
        let mine = read_pixels(&frame.readback).unwrap();
        let (theirs, _) = r.render(&prepared, &o, FrameCount(1)).unwrap();
        assert!(mine.iter().filter(|p| p[3] > 0.0).count() > 500);
        assert_eq!(
            mine, theirs.radiance,
            "{} (msaa {}, {} {}): the caller's draw differs",
            o.mode, o.msaa, o.pipeline, o.edge
        );
    }
}

/// A caller's frame submitted to wait for a gate the host opens: it is pending for certain
/// until `open`. Dropping the gate opens it (a test that fails first must not leave the queue
/// blocked).
struct Gate {
    semaphore: vk::Semaphore,
    gpu: std::sync::Arc<anisophong::Gpu>,
    open: bool,
}

impl Gate {
    fn submit(gpu: &std::sync::Arc<anisophong::Gpu>, commands: &Commands) -> Gate {
        let mut kind =
            vk::SemaphoreTypeCreateInfo::default().semaphore_type(vk::SemaphoreType::TIMELINE);
        let info = vk::SemaphoreCreateInfo::default().push_next(&mut kind);
        // SAFETY: a plain timeline semaphore on a live device, destroyed by Drop.
        let semaphore = unsafe { gpu.device().create_semaphore(&info, None) }.unwrap();
        let (waits, values) = ([semaphore], [1u64]);
        let (stages, cmds) = ([vk::PipelineStageFlags::ALL_COMMANDS], [commands.cmd]);
        let mut wait_values =
            vk::TimelineSemaphoreSubmitInfo::default().wait_semaphore_values(&values);
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .push_next(&mut wait_values)];
        let value = gpu.submit(&submit, commands.fence).unwrap();
        commands.track(value);
        Gate {
            semaphore,
            gpu: gpu.clone(),
            open: false,
        }
    }

    fn open(&mut self) {
        if !self.open {
            let signal = vk::SemaphoreSignalInfo::default()
                .semaphore(self.semaphore)
                .value(1);
            // SAFETY: the semaphore is live and 1 is above its value.
            unsafe { self.gpu.device().signal_semaphore(&signal) }.unwrap();
            self.open = true;
        }
    }
}

impl Drop for Gate {
    fn drop(&mut self) {
        self.open();
        self.gpu.wait_idle();
        // SAFETY: opened and waited for: no submission waits on it any more.
        unsafe { self.gpu.device().destroy_semaphore(self.semaphore, None) };
    }
}

/// Dropping the GPU scene, the frame data, the caller's images and the renderer itself while
/// a frame that uses them is still pending is safe: the device destroys them once the frame
/// has finished (deferred deletion). The frame waits on a gate the host opens only after the
/// drops, so it is pending for certain; destroying any of them at once would be a validation
/// error ("in use by a command buffer"), which fails the harness.
#[test]
fn dropping_gpu_objects_while_a_frame_runs_is_safe() {
    let h = Harness::new();
    let gpu = h.renderer().gpu().clone();
    let r = Renderer::new(gpu.clone());
    let o = ShadingOptions::new(Mode::Aniso);
    let prepared = prepare(&teapot(), &o, Some((48, 36))).unwrap();
    let uploaded = r.upload(&prepared).unwrap();
    let t = Technique::new(&o).unwrap();
    let CallerFrame {
        commands,
        readback,
        images,
        data,
        ..
    } = caller_frame(&r, &uploaded, &t, &prepared.camera, (48, 36));
    let mut gate = Gate::submit(&gpu, &commands);
    let before = gpu.live_allocations();
    drop((uploaded, data, images, r));
    let (deferred, after_drops) = (gpu.deferred_destructions(), gpu.live_allocations());
    // Open the gate (before any assertion: a panic with the frame blocked would hang).
    gate.open();
    commands.wait().unwrap();
    gpu.collect_garbage();
    let (left, after_frame) = (gpu.deferred_destructions(), gpu.live_allocations());
    drop(gate);
    println!(
        "deferred {deferred} destructions; allocations {before} before the drops, \
         {after_drops} after, {after_frame} after the frame"
    );
    assert!(deferred > 10, "{deferred} destructions deferred");
    assert_eq!(
        after_drops, before,
        "memory freed while the frame was pending"
    );
    assert_eq!(left, 0, "destructions left after the frame finished");
    assert!(
        after_frame < before,
        "{after_frame} allocations, {before} before"
    );
    // The frame drew with what had been dropped.
    let covered = read_pixels(&readback)
        .unwrap()
        .iter()
        .filter(|p| p[3] > 0.0)
        .count();
    assert!(covered > 200, "{covered} covered pixels");
}

/// A one-sided material culls its back faces and an object wholly outside the view is not
/// drawn, and neither changes the image: a closed sphere seen from outside, and a second one
/// far to the side, recorded by a caller (which culls) against the renderer's own frame (which
/// draws everything), in Phong and aniso.
#[test]
fn back_faces_of_one_sided_materials_and_objects_outside_the_view_are_culled() {
    use anisophong::scene::{builtin::BuiltinParams, Material, ObjectDesc, SceneBuilder};
    let h = Harness::new();
    let r = h.renderer();
    let size = (64u32, 48u32);
    for mode in [Mode::Phong, Mode::Aniso] {
        let o = ShadingOptions::new(mode);
        let mut frames = Vec::new();
        for double_sided in [true, false] {
            let material = Material {
                double_sided,
                ..Material::grey(0.6, 0.4, 60.0)
            };
            let sphere = || ObjectDesc::builtin("sphere", BuiltinParams::default(), material);
            let s = SceneBuilder::new("culling")
                .camera([0.0, 0.5, 3.0], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
                .directional([0.3, 1.0, 0.5], [1.0; 3])
                .object(sphere())
                .object(sphere().translate([40.0, 0.0, 0.0]))
                .build()
                .unwrap();
            let prepared = prepare(&s, &o, Some(size)).unwrap();
            let uploaded = r.upload(&prepared).unwrap();
            let t = Technique::new(&o).unwrap();
            let frame = caller_frame(r, &uploaded, &t, &prepared.camera, size);
            frame.commands.submit_and_wait().unwrap();
            let want = RecordStats {
                objects: 2,
                drawn: 1,
                culled: 1,
                one_sided: (!double_sided) as usize,
                draw_calls: 1,
            };
            assert_eq!(frame.stats, want, "{mode}");
            let (whole, _) = r.render(&prepared, &o, FrameCount(1)).unwrap();
            frames.push((read_pixels(&frame.readback).unwrap(), whole.radiance));
        }
        let reference = &frames[0].1;
        let covered = reference.iter().filter(|p| p[3] > 0.0).count();
        assert!(covered > 500, "{mode}: {covered} covered pixels");
        for (i, (caller, whole)) in frames.iter().enumerate() {
            let differ = |a: &[[f32; 4]]| a.iter().zip(reference).filter(|(p, q)| p != q).count();
            let (dc, dw) = (differ(caller), differ(whole));
            println!("{mode}, one-sided {}: {dc} and {dw} pixels differ", i == 1);
            assert_eq!((dc, dw), (0, 0), "{mode}, one-sided {}", i == 1);
        }
    }
}

/// An upload does not wait for the frames in flight: with a caller's frame held at a gate (on
/// lavapipe's one queue, everything submitted after it waits too), a second scene uploads and
/// returns; once the gate opens, a frame drawing it gives the renderer's own image bit for bit
/// (its per-triangle pass, submitted without a wait, ran before the draw).
#[test]
fn an_upload_does_not_wait_for_a_frame_in_flight() {
    let h = Harness::new();
    let r = h.renderer();
    let gpu = r.gpu().clone();
    let o = ShadingOptions::new(Mode::Aniso);
    let size = (48, 36);
    let first = prepare(&teapot(), &o, Some(size)).unwrap();
    let uploaded = r.upload(&first).unwrap();
    let t = Technique::new(&o).unwrap();
    let held = caller_frame(r, &uploaded, &t, &first.camera, size);
    let mut gate = Gate::submit(&gpu, &held.commands);
    let second = prepare(&scene(SPHERE_AND_TEAPOT), &o, Some(size)).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let returned = std::thread::scope(|scope| {
        scope.spawn(|| tx.send(r.upload(&second)).unwrap());
        let got = rx.recv_timeout(std::time::Duration::from_secs(60));
        gate.open();
        got
    });
    held.commands.wait().unwrap();
    let second_up = returned
        .expect("the upload waited for the frame in flight")
        .unwrap();
    let frame = caller_frame(r, &second_up, &t, &second.camera, size);
    frame.commands.submit_and_wait().unwrap();
    let (whole, _) = r.render(&second, &o, FrameCount(1)).unwrap();
    let mine = read_pixels(&frame.readback).unwrap();
    assert!(mine.iter().filter(|p| p[3] > 0.0).count() > 100);
    assert_eq!(mine, whole.radiance, "the new scene's frame differs");
    drop(gate);
}

/// GPU scenes drawn one after another into one target (the second loading the first's colour
/// and depth) give the image of one scene holding both: an engine keeps its meshes in as many
/// GPU scenes as it wants to load and drop apart (a mesh is removed by dropping its scene).
/// A sphere in front of a cube, each its own GpuScene, against the two in one, in Phong and in
/// aniso with MSAA 4 (whose samples the second pass loads and resolves again); then the
/// sphere's scene is dropped and the cube's drawn alone equals the cube rendered alone.
#[test]
fn gpu_scenes_drawn_over_one_another_compose_and_one_can_be_dropped() {
    use anisophong::scene::{builtin::BuiltinParams, Material, ObjectDesc, SceneBuilder};
    let h = Harness::new();
    let r = h.renderer();
    let size = (64u32, 48u32);
    let sphere = ObjectDesc::builtin(
        "sphere",
        BuiltinParams::default(),
        Material::grey(0.6, 0.4, 60.0),
    )
    .translate([-0.3, 0.0, 0.8]);
    let cube = ObjectDesc::builtin(
        "cube",
        BuiltinParams::default(),
        Material::grey(0.3, 0.5, 20.0),
    )
    .rotate_deg([20.0, 30.0, 0.0]);
    let build = |objects: &[&ObjectDesc]| {
        let mut b = SceneBuilder::new("layers")
            .camera([0.0, 0.5, 3.0], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
            .directional([0.3, 1.0, 0.5], [1.0; 3]);
        for o in objects {
            b = b.object((*o).clone());
        }
        b.build().unwrap()
    };
    let mut msaa = ShadingOptions::new(Mode::Aniso);
    msaa.msaa = 4;
    for o in [ShadingOptions::new(Mode::Phong), msaa] {
        let t = Technique::new(&o).unwrap();
        let prepare = |s: &Scene| std::sync::Arc::new(prepare(s, &o, Some(size)).unwrap());
        let (both, front, back) = (
            prepare(&build(&[&sphere, &cube])),
            prepare(&build(&[&sphere])),
            prepare(&build(&[&cube])),
        );
        let (want, _) = r.render(&both, &o, FrameCount(1)).unwrap();
        let front_gpu = r.upload(&front).unwrap();
        let back_gpu = r.upload(&back).unwrap();
        let layered = |scenes: &[&GpuScene]| {
            let gpu = r.gpu().clone();
            let images = OffscreenTarget::new(&gpu, &t, size).unwrap();
            let readback = Buffer::new(
                &gpu,
                "layers readback",
                (size.0 * size.1 * 16) as u64,
                vk::BufferUsageFlags::TRANSFER_DST,
                anisophong::gpu_allocator::MemoryLocation::GpuToCpu,
            )
            .unwrap();
            let commands = Commands::new(&gpu, "layers").unwrap();
            let mut data: Vec<FrameData> =
                scenes.iter().map(|s| r.frame_data(s).unwrap()).collect();
            commands.begin().unwrap();
            images.begin(commands.cmd);
            for (k, (s, d)) in scenes.iter().zip(&mut data).enumerate() {
                let target = anisophong::render::DrawTarget {
                    clear_color: k == 0,
                    clear_depth: k == 0,
                    ..images.draw_target()
                };
                // SAFETY: as in caller_frame: this device's commands and images, waited for.
                unsafe { r.record(commands.cmd, s, &t, &both.camera, &target, d) }.unwrap();
            }
            images.copy_to(commands.cmd, &readback);
            commands.end().unwrap();
            commands.submit_and_wait().unwrap();
            read_pixels(&readback).unwrap()
        };
        let mine = layered(&[&front_gpu, &back_gpu]);
        assert!(
            mine.iter().zip(&want.radiance).all(|(a, b)| a == b),
            "{}: two GPU scenes drawn over one another differ from one scene of both",
            o.mode
        );
        assert!(mine.iter().filter(|p| p[3] > 0.0).count() > 300);
        drop(front_gpu);
        let (alone, _) = r.render(&back, &o, FrameCount(1)).unwrap();
        assert_eq!(layered(&[&back_gpu]), alone.radiance, "{}", o.mode);
    }
}

/// Two spheres of one mesh, the scene's camera looking away from them.
fn two_spheres_behind() -> String {
    let sphere = |x: f64| {
        format!(
            "[[objects]]
mesh = \"builtin:sphere\"
params = {{ segments = 12, size = 0.5 }}
translate = [{x:.1}, 0.0, 0.0]
[objects.material]
ka = [0.2, 0.2, 0.2]
kd = [0.5, 0.4, 0.3]
ks = [0.6, 0.6, 0.6]
shininess = 60.0
"
        )
    };
    let view = camera_and_light(
        ([0.0, 0.0, 3.0], [0.0, 0.0, 6.0], 40.0),
        ([0.4, 0.8, 0.6], 0.9),
    );
    format!("{view}{}{}", sphere(-0.6), sphere(0.6))
}

/// Issue 39, item 1: after `Renderer::warm`, a frame recorded into a caller's target builds no
/// pipeline, for every kind of technique (each pass: SSAA's downsample, the deferred passes,
/// TAA's resolve, MSAA), at another size than warm's scratch frame, and with the spheres'
/// instanced draw though warm's camera saw neither.
#[test]
fn after_warm_a_recorded_frame_builds_no_pipeline() {
    let h = Harness::new();
    let r = h.renderer();
    let s = scene(&two_spheres_behind());
    let mut techniques: Vec<ShadingOptions> = [Mode::Gouraud, Mode::Phong, Mode::Specaa]
        .into_iter()
        .map(ShadingOptions::new)
        .collect();
    let mut aniso = ShadingOptions::new(Mode::Aniso);
    aniso.samples = 4;
    techniques.push(aniso.clone());
    let mut msaa = aniso.clone();
    msaa.msaa = 4;
    techniques.push(msaa);
    let mut deferred = aniso.clone();
    (deferred.pipeline, deferred.edge) = (anisophong::RenderPath::Deferred, anisophong::Edge::Walk);
    techniques.push(deferred);
    let mut ssaa = ShadingOptions::new(Mode::Ssaa);
    ssaa.samples = 2;
    techniques.push(ssaa);
    let mut taa = ShadingOptions::new(Mode::Phong);
    taa.taa = Some(Default::default());
    techniques.push(taa);
    let seeing_both = Camera {
        target: glam::DVec3::ZERO,
        ..s.camera.clone()
    };
    for o in techniques {
        let label = o.summary();
        let p = prepare(&s, &o, Some((40, 30))).unwrap();
        let up = r.upload(&p).unwrap();
        let t = Technique::new(&o).unwrap();
        let formats = (
            anisophong::render::COLOR_FORMAT,
            anisophong::render::DEPTH_FORMAT,
        );
        let built = r.warm(&up, &t, formats).unwrap();
        assert!(built > 0, "{label}: warm built nothing");
        // Twice is nothing more.
        assert_eq!(r.warm(&up, &t, formats).unwrap(), 0, "{label}");
        let before = r.setup_stats().pipelines_built;
        let frame = caller_frame(r, &up, &t, &seeing_both, (40, 30));
        frame.commands.submit_and_wait().unwrap();
        assert_eq!(
            r.setup_stats().pipelines_built,
            before,
            "{label}: the frame built a pipeline after warm"
        );
        assert_eq!(frame.stats.drawn, 2, "{label}");
    }
}

/// Issue 39, item 3: one scene prepared for a set of techniques (`prepare_for`) is uploaded
/// once and drawn by each of them; the footprint pipeline's image is the one of the scene
/// prepared for it alone, bit for bit. Phong, which then draws the subdivided mesh, is not
/// Phong on the mesh as loaded: its highlights move (the test prints the RMSE and the pixels
/// beyond 1e-3; the RMSE is asserted below 1e-2).
#[test]
fn a_scene_prepared_for_a_set_of_techniques_serves_each_with_one_upload() {
    let h = Harness::new();
    let s = teapot();
    let size = (96, 72);
    let phong = ShadingOptions::new(Mode::Phong);
    let mut aniso = ShadingOptions::new(Mode::Aniso);
    aniso.samples = 16;
    let specaa = ShadingOptions::new(Mode::Specaa);
    let both = anisophong::prepare_for(&s, &[&phong, &aniso, &specaa], Some(size)).unwrap();
    assert_eq!(both.subdivision, Some(aniso.max_subdiv));
    let r = Renderer::new(h.renderer().gpu().clone());
    let uploaded = r.upload(&both).unwrap();
    let mut images = Vec::new();
    for o in [&phong, &aniso, &specaa] {
        let t = Technique::new(o).unwrap();
        let (f, stats) = r
            .render_frames(&uploaded, &t, &FramePlan::still(1))
            .unwrap();
        assert_eq!(stats.setup.scene_uploads, 1, "{}", o.mode);
        images.push(f);
    }
    let alone = |o: &ShadingOptions| {
        let prepared = prepare(&s, o, Some(size)).unwrap();
        h.renderer().render(&prepared, o, FrameCount(1)).unwrap().0
    };
    assert_eq!(images[1].radiance, alone(&aniso).radiance, "aniso");
    let loaded = alone(&phong);
    let (d, n) = max_diff_covered(&images[0], &loaded);
    let mask: Vec<bool> = loaded.radiance.iter().map(|p| p[3] == 1.0).collect();
    let rmse = anisophong_tests::rmse(&images[0].radiance, &loaded.radiance, &mask);
    let changed = images[0]
        .radiance
        .iter()
        .zip(&loaded.radiance)
        .filter(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 1e-3))
        .count();
    println!(
        "phong on the subdivided mesh against the loaded one: RMSE {rmse:.2e}, max |diff| \
         {d:.2e}, {changed} of {n} pixels beyond 1e-3"
    );
    assert!(n > 1000 && rmse < 1e-2, "RMSE {rmse}, max {d} over {n}");
    // Prepared for techniques none of which subdivides: the mesh as loaded.
    let plain = anisophong::prepare_for(&s, &[&phong, &specaa], Some(size)).unwrap();
    assert_eq!(plain.subdivision, None);
    let e = anisophong::prepare_for(&s, &[], Some(size)).unwrap_err();
    assert!(e.to_string().contains("at least one"), "{e}");
}

/// Issue 42, item 3: a moving object recorded under TAA (`Renderer::record_inputs`, a game's
/// and the viewer's path) is reprojected by its own motion as the renderer's own frames are:
/// the spinning teapot's 33 frames, each recorded with its frame's object states, end on the
/// image `render_frames` gives (the motion pass, render/motion.rs, in both); after `warm` no
/// frame builds a pipeline, the motion pass's included.
#[test]
fn moving_objects_recorded_under_taa_end_where_the_renderers_own_frames_do() {
    let h = Harness::new();
    let r = h.renderer();
    let text = std::fs::read_to_string(scenes_dir().join("teapot.toml")).unwrap();
    let text = text.replacen(
        "[[objects]]\n",
        "[[objects]]\nspin_deg_per_frame = 0.5\n",
        1,
    );
    let s = Scene::parse(&text, &scenes_dir().join("spin.toml"), &scenes_dir()).unwrap();
    let mut o = ShadingOptions::new(Mode::Phong);
    o.taa = Some(Default::default());
    let size = (80u32, 60u32);
    let prepared = prepare(&s, &o, Some(size)).unwrap();
    let up = r.upload(&prepared).unwrap();
    let t = Technique::new(&o).unwrap();
    let formats = (
        anisophong::render::COLOR_FORMAT,
        anisophong::render::DEPTH_FORMAT,
    );
    r.warm(&up, &t, formats).unwrap();
    let before = r.setup_stats().pipelines_built;
    let gpu = r.gpu().clone();
    let images = OffscreenTarget::new(&gpu, &t, size).unwrap();
    let readback = Buffer::new(
        &gpu,
        "caller readback",
        (size.0 * size.1 * 16) as u64,
        vk::BufferUsageFlags::TRANSFER_DST,
        anisophong::gpu_allocator::MemoryLocation::GpuToCpu,
    )
    .unwrap();
    let mut data = r.frame_data(&up).unwrap();
    let commands = Commands::new(&gpu, "caller commands").unwrap();
    for i in 0..=32 {
        let states = prepared.states_at(i).expect("the teapot spins");
        let inputs = anisophong::render::FrameInputs {
            objects: Some(&states),
            ..anisophong::render::FrameInputs::camera(&prepared.camera)
        };
        commands.begin().unwrap();
        images.begin(commands.cmd);
        let target = images.draw_target();
        // SAFETY: the commands and images are this device's; submitted and waited for below.
        unsafe { r.record_inputs(commands.cmd, &up, &t, &inputs, &target, &mut data) }.unwrap();
        if i == 32 {
            images.copy_to(commands.cmd, &readback);
        }
        commands.end().unwrap();
        commands.submit_and_wait().unwrap();
    }
    assert_eq!(
        r.setup_stats().pipelines_built,
        before,
        "a moving frame built a pipeline after warm"
    );
    let mine = read_pixels(&readback).unwrap();
    let (theirs, _) = r.render_frames(&up, &t, &FramePlan::still(32)).unwrap();
    let diff = mine
        .iter()
        .zip(&theirs.radiance)
        .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0f32, f32::max);
    println!("recorded against render_frames: max difference {diff:e}");
    assert!(mine.iter().filter(|p| p[3] > 0.0).count() > 500);
    assert!(diff < 1e-5, "{diff}");
}
