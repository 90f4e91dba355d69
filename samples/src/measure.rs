//! Measurement shared by the benchmark and `anisophong profile`: warm GPU scenes (one upload
//! per mesh a method draws: as loaded, or subdivided for the footprint pipeline) and one
//! method's frames on them, timed with GPU timestamps and pipeline statistics.
use anisophong::eval::truth::{Filter, TruthNormals, TruthOptions};
use anisophong::render::{FramePlan, GpuScene, Technique};
use anisophong::{prepare, EngineError, Frame, Mode, RenderStats, Renderer, Scene};

use crate::methods::Method;

/// One scene at one size, uploaded once per mesh its methods draw.
pub struct WarmScene {
    scene: Scene,
    size: (u32, u32),
    /// (subdivision depth, index into `uploads`).
    keys: Vec<(u32, usize)>,
    uploads: Vec<GpuScene>,
}

/// The benchmark's truth of a scene: `spp` jittered samples per pixel over the pixel square,
/// with the analytic surface normal where every mesh of the scene has one and the quadratic
/// field (2) otherwise.
pub fn box_truth_options(scene: &Scene, spp: u32) -> TruthOptions {
    let analytic = scene.objects.iter().all(|o| o.mesh.has_surface());
    TruthOptions {
        spp,
        filter: Filter::Box,
        normals: if analytic {
            TruthNormals::Analytic
        } else {
            TruthNormals::Quadratic
        },
        ..Default::default()
    }
}

/// The subdivision depth a method's mesh is prepared with (0: as loaded).
pub fn mesh_depth(m: &Method) -> u32 {
    if m.opts.subdivides() {
        m.opts.max_subdiv
    } else {
        0
    }
}

impl WarmScene {
    pub fn new(scene: Scene, size: (u32, u32)) -> WarmScene {
        WarmScene {
            scene,
            size,
            keys: Vec::new(),
            uploads: Vec::new(),
        }
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The upload for `m`'s mesh, made on first use: one per subdivision depth (a pre-pass
    /// that splits nothing draws the same triangles as the mesh as loaded, but the renderer
    /// draws a technique that reads the enlarged field only on a scene prepared for it).
    pub fn for_method(&mut self, renderer: &Renderer, m: &Method) -> anisophong::Result<&GpuScene> {
        let depth = mesh_depth(m);
        if let Some(&(_, i)) = self.keys.iter().find(|(d, _)| *d == depth) {
            return Ok(&self.uploads[i]);
        }
        let prepared = prepare(&self.scene, &m.opts, Some(self.size))?;
        self.uploads.push(renderer.upload(&prepared)?);
        self.keys.push((depth, self.uploads.len() - 1));
        Ok(&self.uploads[self.uploads.len() - 1])
    }
}

/// One method measured.
pub struct Measurement {
    pub frame: Frame,
    pub stats: RenderStats,
    /// Pixels the image covers (alpha > 0).
    pub covered_pixels: usize,
    /// With `--samples auto`: the K each pixel took (a render with the shaders writing K).
    pub k_map: Option<Frame>,
}

impl Measurement {
    pub fn gpu_ms(&self) -> (f64, f64, f64) {
        gpu_ms(&self.stats)
    }

    pub fn fragment_invocations(&self) -> u64 {
        self.stats
            .pipeline
            .map_or(0, |p| p.fragment_shader_invocations)
    }

    /// K per pixel: fixed, or with `--samples auto` the k-map's mean over covered pixels.
    pub fn mean_samples(&self, m: &Method) -> f64 {
        match &self.k_map {
            Some(k) => crate::kmap::stats(k, m.opts.samples, m.opts.tolerance).mean_samples,
            None => m.opts.samples as f64,
        }
    }

    /// Shading evaluations per covered pixel: per fragment invocation (for aniso an upper
    /// bound, K per fragment: rejected samples are not shaded), or per vertex for Gouraud; the
    /// deferred pass shades each pixel once, with K samples (the mean K with `--samples auto`;
    /// an upper bound: samples that see the background are not shaded).
    pub fn evaluations_per_pixel(&self, m: &Method, covered: usize) -> f64 {
        let covered = covered.max(1) as f64;
        let invocations = self.fragment_invocations() as f64;
        if m.opts.deferred() {
            return if m.opts.mode == Mode::Aniso {
                self.mean_samples(m)
            } else {
                1.0
            };
        }
        match m.opts.mode {
            Mode::Gouraud => 3.0 * self.stats.triangles as f64 / covered,
            Mode::Aniso => invocations * self.mean_samples(m) / covered,
            _ => invocations / covered,
        }
    }
}

/// Render `frames` timed frames (after one warm-up) of `m` on its warm upload.
pub fn measure(
    renderer: &Renderer,
    warm: &mut WarmScene,
    m: &Method,
    frames: usize,
) -> anisophong::Result<Measurement> {
    let technique = Technique::new(&m.opts)?;
    let uploaded = warm.for_method(renderer, m)?;
    let (frame, stats) = renderer.render_frames(uploaded, &technique, &FramePlan::still(frames))?;
    let covered_pixels = frame.radiance.iter().filter(|p| p[3] > 0.0).count();
    let k_map = if m.opts.adaptive {
        let writing_k = crate::kmap::renderer(renderer.gpu());
        let up = writing_k.upload(uploaded.scene())?;
        Some(
            writing_k
                .render_frames(&up, &technique, &FramePlan::still(1))?
                .0,
        )
    } else {
        None
    };
    Ok(Measurement {
        frame,
        stats,
        covered_pixels,
        k_map,
    })
}

/// Time `frames` frames (after one warm-up) of `m` on its warm upload, and nothing else (no
/// k-map): (median, min, max) GPU ms, for the benchmark's further timing rounds.
pub fn measure_time(
    renderer: &Renderer,
    warm: &mut WarmScene,
    m: &Method,
    frames: usize,
) -> anisophong::Result<(f64, f64, f64)> {
    let technique = Technique::new(&m.opts)?;
    let uploaded = warm.for_method(renderer, m)?;
    let (_, stats) = renderer.render_frames(uploaded, &technique, &FramePlan::still(frames))?;
    Ok(gpu_ms(&stats))
}

/// (median, min, max) GPU ms of a render's timed frames (NaN where it has no timestamps).
fn gpu_ms(stats: &RenderStats) -> (f64, f64, f64) {
    stats
        .gpu_ms
        .as_ref()
        .map_or((f64::NAN, f64::NAN, f64::NAN), |t| {
            (t.median_ms, t.min_ms, t.max_ms)
        })
}

/// A scene loaded from a path or a shipped scene's name.
pub fn load_scene(name: &str) -> Result<Scene, EngineError> {
    crate::load_scene(name)
}
