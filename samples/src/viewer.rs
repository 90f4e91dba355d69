//! `anisophong view`: a window (winit) presenting the retained renderer's frames through the
//! engine's `Presenter` (engine/src/render/present.rs: the swapchain, its frames in flight,
//! the draw by `Renderer::record`), with live controls (the app, input and the orbit camera
//! live here), and a scripted mode for tests (`--frames`, `--orbit`, `--screenshot`,
//! `--stats`, `--resize-at`).
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anisophong::ash::vk;
use anisophong::render::GpuScene;
use anisophong::render::Presenter;
use anisophong::render::Technique;
use anisophong::scene::Camera;
use anisophong::vk::Surface;
use anisophong::{prepare, Edge, EngineError, Mode, Renderer, Scene, ShadingOptions, Stage};
use anisophong::{Gpu, GpuDesc};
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
G: geometry / storage stage; A: toggle --msaa 4; T: toggle --taa; Esc: quit";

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
    /// The pipeline cache file (`--pipeline-cache`; None: none), loaded when the device is
    /// made and saved when the run ends.
    pub pipeline_cache: Option<PathBuf>,
    /// The presented frames' exposure and tone curve (`--exposure`, `--tonemap`).
    pub output: anisophong::tonemap::OutputTransform,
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
        _ => Err(EngineError::options(format!(
            "unknown --present '{name}'; expected one of: fifo, mailbox, immediate"
        ))),
    }
}

/// Parse `--resize-at FRAME:WxH`.
pub fn resize_at(text: &str) -> Result<(usize, u32, u32), EngineError> {
    let bad = || {
        EngineError::options(format!(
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
    /// The swapchain and the frames presented to it (the engine's).
    presenter: Presenter,
    scenes: Vec<(bool, GpuScene)>,
    /// The technique drawn (the options').
    technique: Technique,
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
    /// The last presented frame read back (`--screenshot`), written by `finish`.
    screenshot: Option<image::RgbImage>,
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
        for note in crate::load_pipeline_cache(&gpu, config.pipeline_cache.as_deref())? {
            log::warn!("{note}");
        }
        // SAFETY: the window lives in the viewer, which drops the presenter (and with it the
        // surface) first.
        let surface = unsafe { Surface::new(&gpu, display, window.window_handle()?.as_raw())? };
        let renderer = Renderer::new(gpu.clone());
        let mut options = config.options.clone();
        if let Some(note) = crate::fit_stage(&mut options, config.stage_given, &gpu)? {
            log::warn!("{note}");
        }
        let technique = Technique::new(&options)?;
        let size = window.inner_size();
        let size = (size.width.max(1), size.height.max(1));
        let first = upload(&renderer, &scene, &options, size)?;
        let mut presenter = Presenter::new(&renderer, &first, surface, config.present, size, 2)?;
        presenter.set_output(config.output);
        let mut v = Viewer {
            presenter,
            scenes: vec![(options.subdivides(), first)],
            technique,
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
                    enabled: gpu.validation(),
                    ..Default::default()
                },
                ..Default::default()
            },
            last_title: Instant::now(),
            message: String::new(),
            screenshot: None,
        };
        v.update_title(0.0);
        Ok(v)
    }

    /// The GPU scene for options `o`: the mesh as loaded, or subdivided where they subdivide
    /// (uploaded once each).
    fn gpu_scene(&mut self, o: &ShadingOptions) -> anyhow::Result<&GpuScene> {
        let key = o.subdivides();
        if !self.scenes.iter().any(|(k, _)| *k == key) {
            let size = self
                .presenter
                .extent()
                .map_or((64, 64), |e| (e.width, e.height));
            let uploaded = upload(&self.renderer, &self.scene, o, size)?;
            self.scenes.push((key, uploaded));
        }
        let found = self.scenes.iter().find(|(k, _)| *k == key);
        found
            .map(|(_, s)| s)
            .ok_or_else(|| anyhow::anyhow!("internal: no GPU scene"))
    }

    /// Draw and present one frame; true when a scripted run is over.
    fn draw(&mut self, config: &ViewConfig) -> anyhow::Result<bool> {
        let size = self.window.inner_size();
        if self.presenter.extent().is_none() && !self.presenter.resize((size.width, size.height))? {
            return Ok(false); // minimised
        }
        if let Some(c) = config.keys.chars().nth(self.frame) {
            self.key(&c.to_lowercase().to_string())?;
        }
        let started = Instant::now();
        let last = config.frames.is_some_and(|n| self.frame + 1 >= n);
        // Frame i (1-based) of a scripted orbit is at orbit * i / frames, as `render --orbit`.
        let extra = match config.frames {
            Some(n) if n > 0 => config.orbit_deg * (self.frame + 1) as f64 / n as f64,
            _ => 0.0,
        };
        let camera = self.orbit.camera(extra);
        let key = self.options.subdivides();
        let scene = &self
            .scenes
            .iter()
            .find(|(k, _)| *k == key)
            .ok_or_else(|| anyhow::anyhow!("internal: no GPU scene"))?
            .1;
        let shot = last && config.screenshot.is_some();
        // Spinning objects (`spin_deg_per_frame`) at frame i (1-based), as `render --frames`
        // draws them: the frame's inputs carry their transforms.
        let states = scene.scene().states_at(self.frame + 1);
        let inputs = anisophong::render::FrameInputs {
            objects: states.as_deref(),
            ..anisophong::render::FrameInputs::camera(&camera)
        };
        let Some(presented) =
            self.presenter
                .present_inputs(&self.renderer, scene, &self.technique, &inputs, shot)?
        else {
            return Ok(false);
        };
        self.stats
            .cpu_ms
            .push(started.elapsed().as_secs_f64() * 1e3);
        self.stats.gpu_ms.extend(&presented.gpu_ms);
        self.frame += 1;
        self.stats.frames = self.frame;
        if presented.screenshot.is_some() {
            // Written with the stats when the run has succeeded (`finish`).
            self.screenshot = presented.screenshot;
        }
        if let Some((at, w, h)) = config.resize_at {
            if self.frame == at {
                let _ = self.window.request_inner_size(PhysicalSize::new(w, h));
            }
        }
        let size = self.window.inner_size();
        let mismatch = self
            .presenter
            .extent()
            .is_some_and(|e| e.width != size.width || e.height != size.height);
        if presented.stale || mismatch {
            self.presenter.resize((size.width, size.height))?;
        }
        if self.last_title.elapsed().as_secs_f64() > 0.5 || self.frame == 1 {
            let ms = self.stats.gpu_ms.last().copied().unwrap_or(0.0);
            self.update_title(ms);
        }
        Ok(last)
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
                (n.edge, n.stage, n.msaa, n.taa) = (o.edge, o.stage, o.msaa, o.taa);
                if matches!(mode, Mode::Ssaa | Mode::SampleShading) {
                    n.msaa = 1;
                }
                if mode == Mode::Ssaa {
                    n.samples = 2;
                }
                // What does not apply to the new mode (the edge policy and stage on Phong's
                // interpolated pipeline) goes back to its default.
                o = n.without_inapplicable();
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
            "t" => {
                o.taa = match o.taa {
                    Some(_) => None,
                    None => Some(anisophong::options::Taa::default()),
                }
            }
            _ => return Ok(()),
        }
        // Checked against the scene prepared for the new options (uploaded on first use).
        let checked = Technique::new(&o)
            .map_err(anyhow::Error::from)
            .and_then(|t| {
                let scene = self.gpu_scene(&o)?.scene().clone();
                self.renderer.check(&scene, &t)?;
                Ok(t)
            });
        match checked {
            Ok(t) => {
                self.options = o;
                self.technique = t;
                self.message.clear();
            }
            Err(e) => self.message = format!(" [{}]", crate::cli_words(&e)),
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
        if o.taa.is_some() {
            title += " taa";
        }
        title += &format!(" | {gpu_ms:.2} GPU ms{}", self.message);
        title
    }

    /// Wait for the GPU, write the stats, and fail on any validation message.
    fn finish(&mut self, config: &ViewConfig) -> anyhow::Result<()> {
        self.presenter.wait_idle()?;
        self.stats.swapchains = self.presenter.swapchains;
        if let Some(e) = self.presenter.extent() {
            self.stats.final_size = (e.width, e.height);
        }
        let counts = self.gpu.validation_counts();
        self.stats.validation.warnings = counts.warnings();
        self.stats.validation.errors = counts.errors();
        // The outputs are staged and renamed into place only when the run has succeeded,
        // validation included, as `render`'s are: a failed run leaves them as they were.
        let mut outputs = anisophong::output::Outputs::new();
        if let (Some(img), Some(path)) = (&self.screenshot, &config.screenshot) {
            outputs.rgb_png(img, path)?;
        }
        if let Some(path) = &config.stats {
            outputs.json(&self.stats, path)?;
        }
        crate::fail_on_validation_messages(&counts)?;
        outputs.commit()?;
        if let Some(note) = crate::save_pipeline_cache(&self.gpu, config.pipeline_cache.as_deref())
        {
            log::warn!("{note}");
        }
        Ok(())
    }
}

/// Prepare and upload `scene` for `o` at `size` (the subdivision pre-pass where `o` reads the
/// enlarged field).
fn upload(
    renderer: &Renderer,
    scene: &Scene,
    o: &ShadingOptions,
    size: (u32, u32),
) -> anyhow::Result<GpuScene> {
    let prepared = prepare(scene, o, Some(size))?;
    Ok(renderer.upload(&prepared)?)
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
