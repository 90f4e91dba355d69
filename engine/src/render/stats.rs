//! What a render reports: GPU times from timestamps, the renderer's set-up so far, each frame's
//! CPU cost, and the statistics of a sequence.
use serde::Serialize;

use crate::vk::query::PipelineStats;

/// GPU time of the method (the draw pass, plus SSAA's downsample) over the timed frames.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    /// Median over the timed frames.
    pub median_ms: f64,
    /// Fastest frame.
    pub min_ms: f64,
    /// Slowest frame.
    pub max_ms: f64,
    /// Timed frames.
    pub frames: usize,
    /// Every timed frame's draw-pass time, in submission order.
    pub samples_ms: Vec<f64>,
}

/// One pass's GPU time over the timed frames.
#[derive(Clone, Debug, Serialize)]
pub struct PassTiming {
    /// The pass (render/wavefront.rs, `PASS_NAMES`).
    pub pass: String,
    /// Its time.
    pub timing: Timing,
}

/// What the renderer has set up so far (cumulative over its life).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SetupStats {
    /// Scenes uploaded by this renderer.
    pub scene_uploads: usize,
    /// Pipelines built, one per distinct description (render/pipelines.rs): the draws' (the
    /// forward draw or the deferred visibility pass, instanced or not) and the passes' after
    /// them (SSAA's downsample, the deferred shading pass, TAA's resolve). The upload's
    /// per-triangle set-up pass is part of the upload and not counted.
    pub pipelines_built: usize,
    /// CPU milliseconds spent uploading scenes and building pipelines.
    pub upload_ms: f64,
    /// CPU milliseconds spent building pipelines.
    pub pipeline_ms: f64,
}

/// One frame of a sequence, seen from the CPU.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FrameRecord {
    /// Milliseconds to write its buffers, record and submit it.
    pub cpu_ms: f64,
    /// Live GPU memory allocations after its submit.
    pub allocations: usize,
}

#[derive(Clone, Debug, Serialize)]
/// What a render measured.
pub struct RenderStats {
    /// The device's name.
    pub device: String,
    /// Its driver.
    pub driver: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Triangles drawn per frame.
    pub triangles: usize,
    /// GPU time of the method; `None` where the device has no timestamps.
    pub gpu_ms: Option<Timing>,
    /// Its two parts: the draw (the visibility pass with `--pipeline deferred`), and the pass
    /// after it (SSAA's downsample, the deferred shading pass; about 0 otherwise), each the
    /// median of its own frames' times (so the two medians need not sum to `gpu_ms`).
    pub gpu_passes_ms: Option<(Timing, Timing)>,
    /// The deferred candidate walk's wavefront passes, each its own median over the frames
    /// (`--deferred-passes wavefront`; empty otherwise, or where a frame's bands were too many
    /// to time): from the timestamp before each pass (the draw's end, or the pass before) to
    /// its own, summed over the bands.
    pub shading_passes_ms: Vec<PassTiming>,
    /// Pipeline statistics of the last frame (None where the device has no statistics queries).
    pub pipeline: Option<PipelineStats>,
    /// The renderer's uploads and pipeline builds so far.
    pub setup: SetupStats,
    /// Every frame of the sequence, the warm-up frame first.
    pub frames: Vec<FrameRecord>,
    /// Fragment-shader invocations of the last frame as the shaders count them themselves
    /// (a renderer made with the `COUNT_FRAGMENTS` define; helper invocations do not count):
    /// the number to compare where a driver's pipeline statistic counts otherwise (lavapipe
    /// counts every covered sample under MSAA).
    pub counted_fragments: Option<u64>,
    /// What the deferred candidate walk did in the last frame, counted on the GPU (the same
    /// renderers; `--pipeline deferred --edge walk`, K > 1; the twin's `CandidateStats`).
    pub counted_candidates: Option<CandidateStats>,
    /// The scene's textures on the GPU (None: untextured).
    pub textures: Option<TextureStats>,
}

#[derive(Clone, Copy, Debug, Serialize)]
/// A textured scene's texture array (render/gpu_textures.rs).
pub struct TextureStats {
    /// Layers: the distinct textures.
    pub layers: u32,
    /// Every layer's level-0 size, texels.
    pub width: u32,
    /// Every layer's level-0 height, texels.
    pub height: u32,
    /// Mip levels.
    pub levels: u32,
    /// The anisotropic sampler's anisotropy (1: the device has none, it is trilinear).
    pub anisotropy: f32,
}

pub(crate) fn median_timing(times: Vec<f64>) -> Option<Timing> {
    if times.is_empty() {
        return None;
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    Some(Timing {
        median_ms: median,
        min_ms: sorted[0],
        max_ms: sorted[n - 1],
        frames: n,
        samples_ms: times,
    })
}

/// What the candidate walks of a render did: the GPU's counters summed over pixels
/// (`RenderStats::counted_candidates`), or the CPU twin's (eval/deferred.rs) for the same render.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CandidateStats {
    /// Pixels shaded (a surface among their 3 x 3 centres).
    pub pixels: u64,
    /// Candidates, summed over those pixels.
    pub candidates: u64,
    /// The most candidates of one pixel.
    pub max_candidates: u32,
    /// Pixels whose footprint is mixed (background, two objects or an occlusion contour among
    /// the 3 x 3 centres).
    pub mixed: u64,
    /// Footprint samples taken.
    pub samples: u64,
    /// Samples whose surface is a candidate they lie inside (no walk found one nearer).
    pub direct: u64,
    /// Walks run (from candidates a sample lay outside of).
    pub walks: u64,
    /// Samples whose surface a walk found (direct + walked_hits + background = samples).
    pub walked_hits: u64,
    /// Samples that saw the background.
    pub background: u64,
}

impl CandidateStats {
    /// Add another render's (or thread's) counts.
    pub fn merge(&mut self, o: &CandidateStats) {
        self.pixels += o.pixels;
        self.candidates += o.candidates;
        self.max_candidates = self.max_candidates.max(o.max_candidates);
        self.mixed += o.mixed;
        self.samples += o.samples;
        self.direct += o.direct;
        self.walks += o.walks;
        self.walked_hits += o.walked_hits;
        self.background += o.background;
    }
}
