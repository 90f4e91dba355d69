//! Test harness: a renderer with the validation layer on that fails the test on any
//! validation message, scene builders, and image comparisons with silhouette masks.
pub mod guards;
pub mod sweeps;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anisophong::eval::reference::ReferenceImage;
use anisophong::vk::instance::ValidationCounts;
use anisophong::{
    prepare, Frame, FrameCount, Gpu, GpuDesc, PreparedScene, RenderStats, Renderer, Scene,
    ShadingOptions,
};

pub fn models_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/models")
}

pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/scenes")
}

/// Two objects (a builtin sphere, the teapot) under two lights: a scene of several draws.
pub const SPHERE_AND_TEAPOT: &str = include_str!("scenes/sphere-and-teapot.toml");

/// The shipped scene `name` (samples/scenes/NAME.toml).
pub fn load_shipped(name: &str) -> Scene {
    Scene::load(&scenes_dir().join(format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"))
}

/// Parse a scene from TOML text; mesh paths resolve against samples/models.
pub fn scene(text: &str) -> Scene {
    Scene::parse(text, Path::new("test-scene.toml"), &models_dir())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The vertices of two unit quads side by side in z = 0, OBJ lines 1-4 (x from -1 to 0) and
/// 5-8 (0 to 1), for the tests' OBJ files.
pub const TWO_QUADS_VERTICES: &str =
    "v -1 0 0\nv 0 0 0\nv 0 1 0\nv -1 1 0\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

/// A scene file's camera (`eye` looking at `target`, y up, `fov` degrees) and one
/// directional light (towards `direction`, white of `intensity`).
pub fn camera_and_light(
    (eye, target, fov): ([f64; 3], [f64; 3], f64),
    (direction, intensity): ([f64; 3], f64),
) -> String {
    format!(
        "[camera]\neye = {eye:?}\ntarget = {target:?}\nup = [0.0, 1.0, 0.0]\nfov_y_deg = {fov:?}\n\
         [[lights]]\ntype = \"directional\"\ndirection = {direction:?}\nintensity = {:?}\n",
        [intensity; 3]
    )
}

/// A scene file's text: `width` x `height`, the camera 3 in front of (0, 0.5, 0) looking at
/// it, one white directional light, and one object of `mesh` followed by `rest` (its
/// material, more keys).
pub fn one_mesh_scene((width, height): (u32, u32), mesh: &str, rest: &str) -> String {
    let view = camera_and_light(
        ([0.0, 0.5, 3.0], [0.0, 0.5, 0.0], 45.0),
        ([0.3, 0.5, 1.0], 1.0),
    );
    format!("width = {width}\nheight = {height}\n{view}[[objects]]\nmesh = \"{mesh}\"\n{rest}")
}

/// Largest channel difference over the pixels both images cover fully, and how many there
/// are.
pub fn max_diff_covered(a: &Frame, b: &Frame) -> (f32, usize) {
    let mut worst = 0.0f32;
    let mut n = 0;
    for (p, q) in a.radiance.iter().zip(&b.radiance) {
        if p[3] == 1.0 && q[3] == 1.0 {
            n += 1;
            for c in 0..3 {
                worst = worst.max((p[c] - q[c]).abs());
            }
        }
    }
    (worst, n)
}

/// A renderer with validation on. Dropping it destroys every Vulkan object and then asserts
/// that the validation layer said nothing, creation to teardown.
pub struct Harness {
    renderer: Option<Renderer>,
    counts: Arc<ValidationCounts>,
}

impl Default for Harness {
    fn default() -> Self {
        Self::new()
    }
}

impl Harness {
    pub fn new() -> Harness {
        let gpu = Gpu::new(&GpuDesc {
            validation: true,
            device: None,
            display: None,
        })
        .unwrap_or_else(|e| panic!("{e}"));
        let counts = gpu.validation_counts();
        Harness {
            renderer: Some(Renderer::new(gpu)),
            counts,
        }
    }

    /// A harness whose renderer is made with `desc`.
    pub fn with_desc(desc: anisophong::render::RendererDesc) -> Harness {
        let mut h = Harness::new();
        let gpu = h.renderer().gpu().clone();
        h.renderer = Some(Renderer::with_desc(gpu, desc));
        h
    }

    pub fn renderer(&self) -> &Renderer {
        self.renderer.as_ref().expect("renderer alive")
    }

    /// Another renderer on this one's device, its shaders instrumented as `instrumentation`
    /// says (the validation counts stay this harness's).
    pub fn instrumented(&self, instrumentation: anisophong::render::Instrumentation) -> Renderer {
        Renderer::with_desc(
            self.renderer().gpu().clone(),
            anisophong::render::RendererDesc {
                instrumentation,
                ..Default::default()
            },
        )
    }

    pub fn render(
        &self,
        scene: &Scene,
        opts: &ShadingOptions,
        size: (u32, u32),
    ) -> (Frame, RenderStats, Arc<PreparedScene>) {
        let prepared = prepare(scene, opts, Some(size)).unwrap_or_else(|e| panic!("{e}"));
        let (frame, stats) = self
            .renderer()
            .render(&prepared, opts, FrameCount(1))
            .unwrap_or_else(|e| panic!("{e}"));
        (frame, stats, prepared)
    }
}

impl Drop for Harness {
    fn drop(&mut self) {
        drop(self.renderer.take());
        if !std::thread::panicking() {
            if let Some(summary) = self.counts.summary() {
                panic!("{summary}");
            }
        }
    }
}

/// Pixels at least `margin` pixels from any silhouette in the reference: the pixel and every
/// neighbour within `margin` are covered.
pub fn interior_mask(r: &ReferenceImage, margin: i32) -> Vec<bool> {
    let (w, h) = (r.width as i32, r.height as i32);
    let covered = |x: i32, y: i32| {
        x >= 0 && y >= 0 && x < w && y < h && r.radiance[(y * w + x) as usize][3] > 0.0
    };
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            (-margin..=margin).all(|dy| (-margin..=margin).all(|dx| covered(x + dx, y + dy)))
        })
        .collect()
}

/// Largest absolute channel difference over masked pixels, and where.
pub fn max_diff(a: &Frame, r: &ReferenceImage, mask: &[bool]) -> (f32, usize) {
    let mut worst = (0.0f32, 0usize);
    for (i, (p, q)) in a.radiance.iter().zip(&r.radiance).enumerate() {
        if !mask[i] {
            continue;
        }
        for c in 0..3 {
            let d = (p[c] - q[c]).abs();
            let d = if d.is_nan() { f32::INFINITY } else { d };
            if d > worst.0 {
                worst = (d, i);
            }
        }
    }
    worst
}

/// Root-mean-square error over masked pixels (all three channels).
pub fn rmse(a: &[[f32; 4]], b: &[[f32; 4]], mask: &[bool]) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for i in 0..a.len() {
        if mask[i] {
            for c in 0..3 {
                let d = a[i][c] as f64 - b[i][c] as f64;
                sum += d * d;
                n += 1;
            }
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

/// The largest difference of any channel (alpha included) between two images of one size.
pub fn max_abs_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0f32, f32::max)
}

pub fn count(mask: &[bool]) -> usize {
    mask.iter().filter(|&&b| b).count()
}
