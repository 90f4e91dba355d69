//! `anisophong view`: a window (winit) with a Vulkan swapchain (engine/src/vk/swapchain.rs),
//! presenting the retained renderer's frames (`Renderer::record` into the viewer's command
//! buffers), with live controls, and a scripted mode for tests (`--frames`, `--orbit`,
//! `--screenshot`, `--stats`, `--resize-at`).
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anisophong::ash::vk;
use anisophong::render::gpu_scene::GpuScene;
use anisophong::render::technique::Technique;
use anisophong::render::DrawTarget;
use anisophong::render::FrameData;
use anisophong::scene::Camera;
use anisophong::vk::commands::{image_barrier, Commands};
use anisophong::vk::device::{Gpu, GpuDesc};
use anisophong::vk::image::{Image, ImageDesc};
use anisophong::vk::query::Queries;
use anisophong::vk::swapchain::{Surface, Swapchain};
use anisophong::{prepare, Edge, EngineError, Mode, Renderer, Scene, ShadingOptions, Stage};
use glam::{DMat3, DVec3};
use serde::Serialize;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

/// The keys, as `--help` and the README list them.
pub const KEYS: &str = "drag: orbit; wheel: zoom; M: next mode (gouraud, phong, aniso, ssaa, \
sample-shading, specaa); K / J: double / halve K (aniso) or s (ssaa); E: next edge policy; \
G: geometry / storage stage; A: toggle --msaa 4; Esc: quit";

/// What the viewer was asked to do.
pub struct ViewConfig {
    /// The scene, loaded (so that a bad file fails before any window opens).
    pub scene: Scene,
    /// Whether `--stage` was given (else the stage follows the device: `fit_stage`).
    pub stage_given: bool,
    pub options: ShadingOptions,
    pub size: (u32, u32),
    pub present: vk::PresentModeKHR,
    pub frames: Option<usize>,
    pub orbit_deg: f64,
    pub screenshot: Option<PathBuf>,
    pub stats: Option<PathBuf>,
    /// (frame, width, height): ask the window for a new size after that frame.
    pub resize_at: Option<(usize, u32, u32)>,
    /// Keys pressed by script: the i-th before frame i + 1 (tests of the controls).
    pub keys: String,
    pub validation: bool,
    pub device: Option<String>,
}

/// What the run did (`--stats`).
#[derive(Serialize, Default)]
pub struct ViewStats {
    pub device: String,
    pub present_mode: String,
    pub frames: usize,
    pub swapchains: usize,
    pub final_size: (u32, u32),
    pub gpu_ms: Vec<f64>,
    pub cpu_ms: Vec<f64>,
    /// The window title after each key (the mode and options it switched to).
    pub titles: Vec<String>,
    pub validation: Validation,
}

#[derive(Serialize, Default)]
pub struct Validation {
    pub enabled: bool,
    pub warnings: u32,
    pub errors: u32,
}

/// Parse `--present`.
pub fn present_mode(name: &str) -> Result<vk::PresentModeKHR, EngineError> {
    match name {
        "fifo" => Ok(vk::PresentModeKHR::FIFO),
        "mailbox" => Ok(vk::PresentModeKHR::MAILBOX),
        "immediate" => Ok(vk::PresentModeKHR::IMMEDIATE),
        _ => Err(EngineError::Options(format!(
            "unknown --present '{name}'; expected one of: fifo, mailbox, immediate"
        ))),
    }
}

/// Parse `--resize-at FRAME:WxH`.
pub fn resize_at(text: &str) -> Result<(usize, u32, u32), EngineError> {
    let bad = || {
        EngineError::Options(format!(
            "--resize-at '{text}' must be FRAME:WIDTHxHEIGHT, e.g. 10:200x150"
        ))
    };
    let (f, size) = text.split_once(':').ok_or_else(bad)?;
    let (w, h) = size.split_once('x').ok_or_else(bad)?;
    let (f, w, h) = (
        f.parse().map_err(|_| bad())?,
        w.parse().map_err(|_| bad())?,
        h.parse().map_err(|_| bad())?,
    );
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(bad());
    }
    Ok((f, w, h))
}

/// One frame in flight: its commands, semaphores, per-frame buffers and timestamps.
struct Slot {
    commands: Commands,
    acquired: vk::Semaphore,
    data: FrameData,
    queries: Queries,
    pending: bool,
}

/// The viewer's attachments besides the swapchain image: depth, and the multisampled or
/// supersampled colour image the mode draws into.
struct Attachments {
    key: (vk::Extent2D, vk::SampleCountFlags, u32, vk::Format),
    depth: Image,
    color: Option<Image>,
}

/// The orbit camera: yaw and pitch about the target, and a zoom factor on the distance.
struct Orbit {
    base: Camera,
    yaw_deg: f64,
    pitch_deg: f64,
    zoom: f64,
}

impl Orbit {
    /// The camera dragged and zoomed, then turned by `scripted_deg` as `render --orbit` turns
    /// it (`Camera::orbited`).
    fn camera(&self, scripted_deg: f64) -> Camera {
        let c = &self.base;
        if self.yaw_deg == 0.0 && self.pitch_deg == 0.0 && self.zoom == 1.0 {
            return c.orbited(scripted_deg);
        }
        let up = c.up.normalize();
        let offset = c.eye - c.target;
        let yawed = DMat3::from_axis_angle(up, self.yaw_deg.to_radians()) * offset;
        let side = up.cross(yawed).try_normalize().unwrap_or(DVec3::X);
        let pitched = DMat3::from_axis_angle(side, self.pitch_deg.to_radians()) * yawed;
        // Never over the pole: keep the view off the up axis.
        let pitched = if pitched.normalize().dot(up).abs() > 0.995 {
            yawed
        } else {
            pitched
        };
        Camera {
            eye: c.target + pitched * self.zoom,
            ..c.clone()
        }
        .orbited(scripted_deg)
    }
}

struct Viewer {
    // Drop order: GPU objects first (fields drop in declaration order), the window last.
    slots: Vec<Slot>,
    done: Vec<vk::Semaphore>,
    attachments: Option<Attachments>,
    swapchain: Option<Swapchain>,
    surface: Surface,
    scenes: Vec<(bool, GpuScene)>,
    /// The technique drawn: the options' own, or for ssaa the same shading at one sample
    /// (drawn at `ssaa` times the size and blitted down).
    technique: Technique,
    ssaa: u32,
    options: ShadingOptions,
    renderer: Renderer,
    gpu: Arc<Gpu>,
    window: Arc<Window>,
    scene: Scene,
    orbit: Orbit,
    frame: usize,
    drag: Option<(f64, f64)>,
    cursor: (f64, f64),
    stats: ViewStats,
    last_title: Instant,
    message: String,
}

struct App {
    config: ViewConfig,
    viewer: Option<Viewer>,
    error: Option<anyhow::Error>,
}

/// winit's OS errors read "os error at SOURCE_FILE:LINE: what"; a user needs only the what.
fn without_source_location(message: &str) -> &str {
    match message.strip_prefix("os error at ") {
        Some(rest) => rest.split_once(": ").map_or(rest, |(_, what)| what),
        None => message,
    }
}

/// Run the viewer until the window closes or `--frames` are presented.
pub fn run(config: ViewConfig) -> anyhow::Result<()> {
    // The scene is read before any window opens: a bad file gets the same sentence as
    // `render`.
    let scene = config.scene.clone();
    config.options.validate()?;
    let unset = |v: &str| std::env::var_os(v).map_or(true, |x| x.is_empty());
    if unset("DISPLAY") && unset("WAYLAND_DISPLAY") && unset("WAYLAND_SOCKET") {
        anyhow::bail!(
            "cannot open a window: no display (DISPLAY is not set); run on a desktop or under \
             xvfb-run"
        );
    }
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow::anyhow!(
            "cannot open a window: {} (no display? set DISPLAY, or run under xvfb-run)",
            without_source_location(&e.to_string())
        )
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        config,
        viewer: None,
        error: None,
    };
    // Keep the scene for `resumed` (the window and device are made there).
    SCENE.with(|s| *s.borrow_mut() = Some(scene));
    event_loop.run_app(&mut app)?;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    Ok(())
}

thread_local! {
    static SCENE: std::cell::RefCell<Option<Scene>> = const { std::cell::RefCell::new(None) };
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.viewer.is_some() {
            return;
        }
        let Some(scene) = SCENE.with(|s| s.borrow_mut().take()) else {
            return;
        };
        match Viewer::new(event_loop, &self.config, scene) {
            Ok(v) => self.viewer = Some(v),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(v) = self.viewer.as_mut() else {
            return;
        };
        let result = match event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                Ok(())
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match event.logical_key {
                    Key::Named(NamedKey::Escape) => {
                        event_loop.exit();
                        Ok(())
                    }
                    Key::Character(c) => v.key(&c.to_lowercase()),
                    _ => Ok(()),
                }
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                v.drag = (state == ElementState::Pressed).then_some(v.cursor);
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => {
                v.cursor = (position.x, position.y);
                if let Some((x, y)) = v.drag {
                    v.orbit.yaw_deg -= 0.4 * (position.x - x);
                    v.orbit.pitch_deg =
                        (v.orbit.pitch_deg - 0.4 * (position.y - y)).clamp(-85.0, 85.0);
                    v.drag = Some((position.x, position.y));
                }
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                v.orbit.zoom = (v.orbit.zoom * 0.9f64.powf(lines)).clamp(0.05, 20.0);
                Ok(())
            }
            WindowEvent::RedrawRequested => v.draw(&self.config).map(|finished| {
                if finished {
                    event_loop.exit();
                }
            }),
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.error = Some(e);
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(v) = &self.viewer {
            v.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(mut v) = self.viewer.take() {
            if let Err(e) = v.finish(&self.config) {
                self.error.get_or_insert(e);
            }
        }
    }
}

/// The modes the M key cycles through.
const MODES: [Mode; 6] = [
    Mode::Gouraud,
    Mode::Phong,
    Mode::Aniso,
    Mode::Ssaa,
    Mode::SampleShading,
    Mode::Specaa,
];

impl Viewer {
    fn new(
        event_loop: &ActiveEventLoop,
        config: &ViewConfig,
        scene: Scene,
    ) -> anyhow::Result<Viewer> {
        let attributes = Window::default_attributes()
            .with_title("anisophong")
            .with_inner_size(PhysicalSize::new(config.size.0, config.size.1));
        let window = Arc::new(event_loop.create_window(attributes)?);
        let display = event_loop.display_handle()?.as_raw();
        let gpu = Gpu::new(&GpuDesc {
            validation: config.validation,
            device: config.device.clone(),
            display: Some(display),
        })?;
        // SAFETY: the window lives in the viewer, which drops the surface first.
        let surface = unsafe { Surface::new(&gpu, display, window.window_handle()?.as_raw())? };
        let modes = surface.present_modes()?;
        if !modes.contains(&config.present) {
            anyhow::bail!(
                "'{}' cannot present with {:?} to this window; it offers {:?}",
                gpu.name,
                config.present,
                modes
            );
        }
        let renderer = Renderer::new(gpu.clone());
        let mut options = config.options.clone();
        if let Some(note) = crate::fit_stage(&mut options, config.stage_given, &gpu)? {
            log::warn!("{note}");
        }
        let (technique, ssaa) = draw_technique(&options)?;
        let mut slots = Vec::new();
        let mut v = Viewer {
            slots: Vec::new(),
            done: Vec::new(),
            attachments: None,
            swapchain: None,
            surface,
            scenes: Vec::new(),
            technique,
            ssaa,
            options,
            renderer,
            gpu: gpu.clone(),
            window,
            orbit: Orbit {
                base: scene.camera.clone(),
                yaw_deg: 0.0,
                pitch_deg: 0.0,
                zoom: 1.0,
            },
            scene,
            frame: 0,
            drag: None,
            cursor: (0.0, 0.0),
            stats: ViewStats {
                device: gpu.name.clone(),
                present_mode: format!("{:?}", config.present),
                validation: Validation {
                    enabled: gpu.instance.validation,
                    ..Default::default()
                },
                ..Default::default()
            },
            last_title: Instant::now(),
            message: String::new(),
        };
        v.make_swapchain(config)?;
        v.gpu_scene()?;
        for i in 0..2 {
            let data = v.renderer.frame_data(&v.scenes[0].1)?;
            // SAFETY: plain semaphore creation.
            let acquired = unsafe {
                gpu.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .map_err(EngineError::vk("vkCreateSemaphore"))?;
            slots.push(Slot {
                commands: Commands::new(&gpu, &format!("viewer frame {i}"))?,
                acquired,
                data,
                queries: Queries::new(&gpu, 2)?,
                pending: false,
            });
        }
        v.slots = slots;
        v.update_title(0.0);
        Ok(v)
    }

    /// The GPU scene for the current options: the mesh as loaded, or subdivided where the
    /// options subdivide (uploaded once each).
    fn gpu_scene(&mut self) -> anyhow::Result<&GpuScene> {
        let key = self.options.subdivides();
        if !self.scenes.iter().any(|(k, _)| *k == key) {
            let size = self
                .swapchain
                .as_ref()
                .map_or((64, 64), |s| (s.extent.width, s.extent.height));
            let prepared = prepare(&self.scene, &self.options, Some(size))?;
            let uploaded = self.renderer.upload(&prepared)?;
            self.scenes.push((key, uploaded));
        }
        let found = self.scenes.iter().find(|(k, _)| *k == key);
        found
            .map(|(_, s)| s)
            .ok_or_else(|| anyhow::anyhow!("internal: no GPU scene"))
    }

    /// Wait until no frame of the viewer runs on the GPU.
    fn wait_idle(&mut self) -> anyhow::Result<()> {
        for slot in &mut self.slots {
            if slot.pending {
                slot.commands.wait()?;
                slot.pending = false;
            }
        }
        Ok(())
    }

    /// Make the swapchain (again) for the window's current size; `false` while minimised.
    fn make_swapchain(&mut self, config: &ViewConfig) -> anyhow::Result<bool> {
        self.wait_idle()?;
        let size = self.window.inner_size();
        let new = Swapchain::new(
            &self.gpu,
            &self.surface,
            (size.width, size.height),
            config.present,
            self.swapchain.as_ref(),
        )?;
        self.attachments = None;
        // The old swapchain is retired by the new one and destroyed here, after the wait.
        self.swapchain = new;
        for s in self.done.drain(..) {
            // SAFETY: no pending submit or present waits on it (the device is idle for us).
            unsafe { self.gpu.device.destroy_semaphore(s, None) };
        }
        if let Some(sc) = &self.swapchain {
            for _ in &sc.images {
                // SAFETY: plain semaphore creation.
                let s = unsafe {
                    self.gpu
                        .device
                        .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                }
                .map_err(EngineError::vk("vkCreateSemaphore"))?;
                self.done.push(s);
            }
            self.stats.swapchains += 1;
            self.stats.final_size = (sc.extent.width, sc.extent.height);
        }
        Ok(self.swapchain.is_some())
    }

    /// Attachments for the technique at the swapchain's size.
    fn attachments(&mut self) -> anyhow::Result<()> {
        let Some((extent, format)) = self.swapchain.as_ref().map(|sc| (sc.extent, sc.format))
        else {
            return Ok(());
        };
        let key = (extent, self.technique.samples, self.ssaa, format);
        if self.attachments.as_ref().is_some_and(|a| a.key == key) {
            return Ok(());
        }
        self.wait_idle()?;
        let sc = self
            .swapchain
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no swapchain"))?;
        let s = self.ssaa;
        let (w, h) = (sc.extent.width * s, sc.extent.height * s);
        let mut depth = ImageDesc::depth_target(w, h);
        depth.samples = self.technique.samples;
        let depth = Image::new(&self.gpu, "viewer depth", depth)?;
        let color = if s > 1 || self.technique.samples != vk::SampleCountFlags::TYPE_1 {
            let mut d = ImageDesc::color_target(w, h, sc.format);
            d.samples = self.technique.samples;
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
            Some(Image::new(&self.gpu, "viewer colour", d)?)
        } else {
            None
        };
        self.attachments = Some(Attachments { key, depth, color });
        Ok(())
    }

    /// Draw and present one frame; true when a scripted run is over.
    fn draw(&mut self, config: &ViewConfig) -> anyhow::Result<bool> {
        if self.swapchain.is_none() && !self.make_swapchain(config)? {
            return Ok(false); // minimised
        }
        if let Some(c) = config.keys.chars().nth(self.frame) {
            self.key(&c.to_lowercase().to_string())?;
        }
        let started = Instant::now();
        let k = self.frame % self.slots.len();
        if self.slots[k].pending {
            self.slots[k].commands.wait()?;
            self.slots[k].pending = false;
            if let Some(ms) = self.slots[k].queries.read_ms()? {
                self.stats.gpu_ms.push(ms[1]);
            }
        }
        let Some(index) = self
            .swapchain
            .as_ref()
            .map(|sc| sc.acquire(self.slots[k].acquired))
            .transpose()?
            .flatten()
        else {
            self.make_swapchain(config)?;
            return Ok(false);
        };
        self.attachments()?;
        let frames = config.frames;
        let last = frames.is_some_and(|n| self.frame + 1 >= n);
        // Frame i (1-based) of a scripted orbit is at orbit * i / frames, as `render --orbit`.
        let extra = match frames {
            Some(n) if n > 0 => config.orbit_deg * (self.frame + 1) as f64 / n as f64,
            _ => 0.0,
        };
        let camera = self.orbit.camera(extra);
        let readback = if last && config.screenshot.is_some() {
            let sc = self
                .swapchain
                .as_ref()
                .ok_or_else(|| anyhow::anyhow!("no swapchain"))?;
            Some(anisophong::vk::buffer::Buffer::new(
                &self.gpu,
                "screenshot",
                sc.extent.width as u64 * sc.extent.height as u64 * 4,
                vk::BufferUsageFlags::TRANSFER_DST,
                anisophong::gpu_allocator::MemoryLocation::GpuToCpu,
            )?)
        } else {
            None
        };
        self.record(k, index, &camera, readback.as_ref())?;
        let slot = &self.slots[k];
        let waits = [slot.acquired];
        let stages =
            [vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::TRANSFER];
        let cmds = [slot.commands.cmd];
        let signals = [self.done[index as usize]];
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .signal_semaphores(&signals)];
        self.gpu.submit(&submit, slot.commands.fence)?;
        self.slots[k].pending = true;
        let stale = self
            .swapchain
            .as_ref()
            .map(|sc| sc.present(index, self.done[index as usize]))
            .transpose()?
            .unwrap_or(true);
        self.stats
            .cpu_ms
            .push(started.elapsed().as_secs_f64() * 1e3);
        self.frame += 1;
        self.stats.frames = self.frame;
        if let Some(buffer) = readback {
            self.slots[k].commands.wait()?;
            self.slots[k].pending = false;
            if let Some(ms) = self.slots[k].queries.read_ms()? {
                self.stats.gpu_ms.push(ms[1]);
            }
            if let (Some(path), Some(sc)) = (&config.screenshot, &self.swapchain) {
                save_screenshot(&buffer, sc, path)?;
            }
        }
        if let Some((at, w, h)) = config.resize_at {
            if self.frame == at {
                let _ = self.window.request_inner_size(PhysicalSize::new(w, h));
            }
        }
        let size = self.window.inner_size();
        let mismatch = self
            .swapchain
            .as_ref()
            .is_some_and(|sc| sc.extent.width != size.width || sc.extent.height != size.height);
        if stale || mismatch {
            self.make_swapchain(config)?;
        }
        if self.last_title.elapsed().as_secs_f64() > 0.5 || self.frame == 1 {
            let ms = self.stats.gpu_ms.last().copied().unwrap_or(0.0);
            self.update_title(ms);
        }
        Ok(last)
    }

    /// Record frame `k` into swapchain image `index`.
    fn record(
        &mut self,
        k: usize,
        index: u32,
        camera: &Camera,
        readback: Option<&anisophong::vk::buffer::Buffer>,
    ) -> anyhow::Result<()> {
        let sc = self
            .swapchain
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no swapchain"))?;
        let att = self
            .attachments
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no attachments"))?;
        let image = sc.images[index as usize];
        let view = sc.views[index as usize];
        let extent = sc.extent;
        let format = sc.format;
        let s = self.ssaa;
        let samples = self.technique.samples;
        let key = self.options.subdivides();
        let scene = &self
            .scenes
            .iter()
            .find(|(kk, _)| *kk == key)
            .ok_or_else(|| anyhow::anyhow!("internal: no GPU scene"))?
            .1;
        let slot = &mut self.slots[k];
        let cmd = slot.commands.cmd;
        let d = &self.gpu;
        slot.commands.begin()?;
        slot.queries.reset(cmd);
        let color_write = (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        );
        let nothing = (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags2::TRANSFER,
            vk::AccessFlags2::empty(),
            vk::ImageLayout::UNDEFINED,
        );
        // The swapchain image, and the viewer's own colour image if any, start undefined
        // (cleared by the draw); the previous frame's use of them is ordered by the barriers'
        // first scope (every earlier command on the queue).
        image_barrier(
            d,
            cmd,
            image,
            vk::ImageAspectFlags::COLOR,
            nothing,
            color_write,
        );
        if let Some(c) = &att.color {
            image_barrier(
                d,
                cmd,
                c.raw,
                vk::ImageAspectFlags::COLOR,
                nothing,
                color_write,
            );
        }
        image_barrier(
            d,
            cmd,
            att.depth.raw,
            vk::ImageAspectFlags::DEPTH,
            (
                vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
                vk::ImageLayout::UNDEFINED,
            ),
            (
                vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                    | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            ),
        );
        let target = if s > 1 {
            // SSAA: draw s x s the size into the viewer's image, then blit it down.
            let big = att
                .color
                .as_ref()
                .ok_or_else(|| anyhow::anyhow!("no ssaa image"))?;
            DrawTarget {
                color: big.view,
                color_format: format,
                depth: att.depth.view,
                depth_format: att.depth.desc.format,
                extent: vk::Extent2D {
                    width: extent.width * s,
                    height: extent.height * s,
                },
                samples,
                resolve: None,
            }
        } else if let Some(c) = &att.color {
            DrawTarget {
                color: c.view,
                color_format: format,
                depth: att.depth.view,
                depth_format: att.depth.desc.format,
                extent,
                samples,
                resolve: Some(view),
            }
        } else {
            DrawTarget {
                color: view,
                color_format: format,
                depth: att.depth.view,
                depth_format: att.depth.desc.format,
                extent,
                samples,
                resolve: None,
            }
        };
        slot.queries
            .timestamp(cmd, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        self.renderer
            .record(cmd, scene, &self.technique, camera, &target, &mut slot.data)?;
        slot.queries
            .timestamp(cmd, 1, vk::PipelineStageFlags2::BOTTOM_OF_PIPE);
        let mut layout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let mut after = (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        );
        if s > 1 {
            let big = att
                .color
                .as_ref()
                .ok_or_else(|| anyhow::anyhow!("no ssaa image"))?;
            image_barrier(
                d,
                cmd,
                big.raw,
                vk::ImageAspectFlags::COLOR,
                color_write,
                (
                    vk::PipelineStageFlags2::BLIT,
                    vk::AccessFlags2::TRANSFER_READ,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ),
            );
            image_barrier(
                d,
                cmd,
                image,
                vk::ImageAspectFlags::COLOR,
                color_write,
                (
                    vk::PipelineStageFlags2::BLIT,
                    vk::AccessFlags2::TRANSFER_WRITE,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                ),
            );
            let sub = vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            };
            let corner = |w: u32, h: u32| {
                [
                    vk::Offset3D::default(),
                    vk::Offset3D {
                        x: w as i32,
                        y: h as i32,
                        z: 1,
                    },
                ]
            };
            let region = [vk::ImageBlit {
                src_subresource: sub,
                src_offsets: corner(extent.width * s, extent.height * s),
                dst_subresource: sub,
                dst_offsets: corner(extent.width, extent.height),
            }];
            // SAFETY: `cmd` is recording outside rendering; both images are in the layouts
            // named, and the format supports blits (swapchain colour formats do).
            unsafe {
                d.device.cmd_blit_image(
                    cmd,
                    big.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    image,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &region,
                    vk::Filter::LINEAR,
                )
            };
            layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
            after = (
                vk::PipelineStageFlags2::BLIT,
                vk::AccessFlags2::TRANSFER_WRITE,
            );
        }
        if let Some(buffer) = readback {
            image_barrier(
                d,
                cmd,
                image,
                vk::ImageAspectFlags::COLOR,
                (after.0, after.1, layout),
                (
                    vk::PipelineStageFlags2::COPY,
                    vk::AccessFlags2::TRANSFER_READ,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ),
            );
            let copy = [vk::BufferImageCopy {
                buffer_offset: 0,
                buffer_row_length: 0,
                buffer_image_height: 0,
                image_subresource: vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: 1,
                },
                image_offset: vk::Offset3D::default(),
                image_extent: vk::Extent3D {
                    width: extent.width,
                    height: extent.height,
                    depth: 1,
                },
            }];
            // SAFETY: recording outside rendering; the image is a copy source in the layout
            // named; the buffer holds width x height x 4 bytes.
            unsafe {
                d.device.cmd_copy_image_to_buffer(
                    cmd,
                    image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    buffer.raw,
                    &copy,
                )
            };
            layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
            after = (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            );
        }
        image_barrier(
            d,
            cmd,
            image,
            vk::ImageAspectFlags::COLOR,
            (after.0, after.1, layout),
            (
                vk::PipelineStageFlags2::BOTTOM_OF_PIPE,
                vk::AccessFlags2::empty(),
                vk::ImageLayout::PRESENT_SRC_KHR,
            ),
        );
        slot.commands.end()?;
        Ok(())
    }

    /// A key: change the mode or an option; an invalid combination keeps the old one and
    /// says why in the title.
    fn key(&mut self, key: &str) -> anyhow::Result<()> {
        let mut o = self.options.clone();
        match key {
            "m" => {
                let i = MODES.iter().position(|m| *m == o.mode).unwrap_or(0);
                let mode = MODES[(i + 1) % MODES.len()];
                let mut n = ShadingOptions::new(mode);
                (n.edge, n.stage, n.msaa) = (o.edge, o.stage, o.msaa);
                if matches!(mode, Mode::Ssaa | Mode::SampleShading) {
                    n.msaa = 1;
                }
                if mode == Mode::Ssaa {
                    n.samples = 2;
                }
                if n.stage == Stage::Storage && !n.uses_footprint_pipeline() {
                    n.stage = Stage::Geometry;
                }
                o = n;
            }
            "k" => o.samples = (o.samples * 2).min(if o.mode == Mode::Ssaa { 8 } else { 64 }),
            "j" => o.samples = (o.samples / 2).max(1),
            "e" => {
                let i = Edge::ALL.iter().position(|e| *e == o.edge).unwrap_or(0);
                o.edge = Edge::ALL[(i + 1) % Edge::ALL.len()];
            }
            "g" => {
                o.stage = if o.stage == Stage::Geometry {
                    Stage::Storage
                } else {
                    Stage::Geometry
                }
            }
            "a" => o.msaa = if o.msaa > 1 { 1 } else { 4 },
            _ => return Ok(()),
        }
        match draw_technique(&o).and_then(|(t, s)| {
            self.renderer
                .check(self.scenes[0].1.scene(), &t)
                .map(|_| (t, s))
        }) {
            Ok((t, s)) => {
                self.options = o;
                self.technique = t;
                self.ssaa = s;
                self.gpu_scene()?;
                self.message.clear();
            }
            Err(e) => self.message = format!(" [{e}]"),
        }
        self.update_title(self.stats.gpu_ms.last().copied().unwrap_or(0.0));
        let title = self.title(self.stats.gpu_ms.last().copied().unwrap_or(0.0));
        self.stats.titles.push(title);
        Ok(())
    }

    fn update_title(&mut self, gpu_ms: f64) {
        let title = self.title(gpu_ms);
        self.window.set_title(&title);
        self.last_title = Instant::now();
    }

    /// The window title: the mode, its options and the GPU ms (and why the last key was
    /// refused, if it was).
    fn title(&self, gpu_ms: f64) -> String {
        let o = &self.options;
        let mut title = format!("anisophong: {}", o.mode);
        match o.mode {
            Mode::Aniso => title += &format!(" K={} {} {}", o.samples, o.edge, o.stage),
            Mode::Ssaa => title += &format!(" {}x{}", o.samples, o.samples),
            _ => {}
        }
        if o.msaa > 1 {
            title += &format!(" msaa {}", o.msaa);
        }
        title += &format!(" | {gpu_ms:.2} GPU ms{}", self.message);
        title
    }

    /// Wait for the GPU, write the stats, and fail on any validation message.
    fn finish(&mut self, config: &ViewConfig) -> anyhow::Result<()> {
        self.wait_idle()?;
        let counts = self.gpu.validation_counts();
        self.stats.validation.warnings = counts.warnings();
        self.stats.validation.errors = counts.errors();
        if let Some(path) = &config.stats {
            anisophong::output::write_json(&self.stats, path)?;
        }
        crate::fail_on_validation_messages(&counts)
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        // Whatever ended the run, nothing of the viewer's is left running on the GPU.
        if self.wait_idle().is_err() {
            log::error!("the viewer could not wait for its last frames");
        }
        for slot in &self.slots {
            // SAFETY: the slot's last submit was waited for above.
            unsafe { self.gpu.device.destroy_semaphore(slot.acquired, None) };
        }
        for &s in &self.done {
            // SAFETY: as above; presents wait only on semaphores of finished submits.
            unsafe { self.gpu.device.destroy_semaphore(s, None) };
        }
    }
}

/// The technique the viewer draws for `o`, and the supersampling factor: ssaa is drawn as
/// Phong with the same normal field at s x s the size, then blitted down with a linear
/// filter (exactly SSAA's box for s = 2; for larger s an approximation of it).
fn draw_technique(o: &ShadingOptions) -> anisophong::Result<(Technique, u32)> {
    if o.mode == Mode::Ssaa {
        o.validate()?;
        let mut p = o.clone();
        p.mode = Mode::Phong;
        p.samples = 1;
        return Ok((Technique::new(&p)?, o.samples));
    }
    Ok((Technique::new(o)?, 1))
}

/// Write the swapchain image read back into `buffer` as an sRGB PNG.
fn save_screenshot(
    buffer: &anisophong::vk::buffer::Buffer,
    sc: &Swapchain,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    let bytes = buffer
        .mapped()
        .ok_or_else(|| anyhow::anyhow!("the screenshot buffer is not mapped"))?;
    let (w, h) = (sc.extent.width, sc.extent.height);
    let bgra = matches!(
        sc.format,
        vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
    );
    let mut rgb = Vec::with_capacity((w * h * 3) as usize);
    for px in bytes.chunks_exact(4).take((w * h) as usize) {
        if bgra {
            rgb.extend_from_slice(&[px[2], px[1], px[0]]);
        } else {
            rgb.extend_from_slice(&[px[0], px[1], px[2]]);
        }
    }
    let img = image::RgbImage::from_raw(w, h, rgb)
        .ok_or_else(|| anyhow::anyhow!("screenshot of the wrong size"))?;
    anisophong::output::write_rgb_png(&img, path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn winit_errors_lose_their_source_location() {
        let m = "os error at /root/.cargo/registry/src/winit-0.30.13/src/platform_impl/linux/mod.rs:765: neither WAYLAND_DISPLAY nor DISPLAY is set.";
        assert_eq!(
            super::without_source_location(m),
            "neither WAYLAND_DISPLAY nor DISPLAY is set."
        );
        assert_eq!(super::without_source_location("plain"), "plain");
    }
}
