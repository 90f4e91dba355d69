//! The deferred candidate walk as wavefront passes over compacted work (`--pipeline deferred
//! --edge walk`, K > 1): instead of one invocation looping over a pixel's samples and walks
//! (shaders/deferred_shading.comp), a pass per pixel lists its samples, a pass per sample
//! tests its candidates, a pass per walking sample walks, and a resolve sums each pixel's
//! samples in their order (shaders/include/wavefront.glsl names the passes; Laine, Karras and
//! Aila, "Megakernels considered harmful", 2013). The decisions are the fused pass's, made by
//! the same GLSL functions (shaders/include/candidates.glsl). Here: the buffers between the
//! passes ([`WavefrontBuffers`]), the passes' pipelines ([`WavefrontPasses`]) and the frame's
//! commands ([`record_wavefront`]).
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::Technique;
use crate::error::{EngineError, Result};
use crate::vk::buffer::{Buffer, BufferView};
use crate::vk::commands::memory_barrier;
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;
use crate::vk::query::Queries;

use super::frames::{FRAME_TIMESTAMPS, TIMED_BANDS};

/// What a frame's wavefront buffers are sized for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WavefrontSize {
    /// The most footprint samples of a pixel (K, or `--samples auto`'s cap).
    pub samples: u32,
    /// The most candidates of a pixel (9, plus `--msaa N`'s N).
    pub candidates: u32,
    /// At most this many rows per band (None: as many as the device's limits allow; tests
    /// split small images with it: `RendererDesc::max_wavefront_rows`).
    pub max_rows: Option<u32>,
    /// At most this many entries in the sample list, the results and the walk queue (None:
    /// every pixel of a band at `samples`; the tests undersize them with it to trip the
    /// shaders' guards: `RendererDesc::max_wavefront_samples`).
    pub max_samples: Option<u64>,
}

/// The first binding of the buffers in the shading set (after the images: the visibility
/// image, the radiance, the visibility samples).
pub const FIRST_BINDING: u32 = 3;

/// Bytes of one candidate's record (include/wavefront.glsl, `CandidateRecord`: 4 vec4).
const CANDIDATE_BYTES: u64 = 64;
/// Bytes of one entry of the sample list (its pixel, j | K | n), of the samples' results (a
/// vec4) and of the walk queue (a sample's index).
const ENTRY_BYTES: [u64; 3] = [8, 16, 4];
/// Bytes of the counters and the two indirect dispatches (include/wavefront.glsl, `Wave`).
const WAVE_BYTES: u64 = 48;
/// Where in it the sample pass's and the walk pass's `VkDispatchIndirectCommand` lie.
const SAMPLE_GROUPS: vk::DeviceSize = 16;
const WALK_GROUPS: vk::DeviceSize = 32;

/// The buffers between the wavefront passes (include/wavefront.glsl, bindings 3 to 12), each
/// sized for the most a band of `rows` rows can ask of it: every pixel at `samples` footprint
/// samples, every sample walking, `candidates` candidates per pixel.
pub struct WavefrontBuffers {
    pub size: WavefrontSize,
    /// The rows of a band (the last band may have fewer).
    pub rows: u32,
    wave: Buffer,
    candidates: Buffer,
    pixels: Buffer,
    list: Buffer,
    results: Buffer,
    queue: Buffer,
    /// The candidates read as texels (a gather per vec4 on llvmpipe, where a storage-buffer
    /// load runs lane by lane): as RGBA32F, and as RGBA32UI for the ids.
    candidate_texels: [BufferView; 2],
    /// The sample list read as texels (RG32UI), and the samples' results (RGBA32F).
    list_texels: BufferView,
    result_texels: BufferView,
}

/// The most bytes of one wavefront buffer, whatever the device allows: a band of rows is
/// sized to it (bounding the passes' memory at about six times it).
const BAND_BYTES: u64 = 256 << 20;

impl WavefrontSize {
    /// The bytes per pixel of each buffer but the counters: the candidates, the pixels'
    /// ranges, the sample list, the samples' results, the walk queue.
    pub(super) fn bytes_per_pixel(&self) -> [u64; 5] {
        let k = self.samples as u64;
        let [list, result, queue] = ENTRY_BYTES;
        [
            self.candidates as u64 * CANDIDATE_BYTES,
            16,
            k * list,
            k * result,
            k * queue,
        ]
    }

    /// The rows of a band at width `w`: as many as keep every buffer within the device's
    /// largest storage buffer (`limits`' maxStorageBufferRange, and its texel buffers' most
    /// elements for the views) and BAND_BYTES, a multiple of 8 (the passes' tiles), at most
    /// `h` and `max_rows` rounded up to 8. An error in one sentence where not even 8 rows fit.
    pub fn band_rows(&self, (w, h): (u32, u32), limits: &vk::PhysicalDeviceLimits) -> Result<u32> {
        let per_pixel = self.bytes_per_pixel();
        let widest = per_pixel.iter().max().copied().unwrap_or(1) * w as u64;
        let range = (limits.max_storage_buffer_range as u64).min(BAND_BYTES);
        // The views: 4 texels per candidate, 1 per sample-list entry.
        let texels = limits.max_texel_buffer_elements as u64;
        let texel_rows =
            texels / (w as u64 * (4 * self.candidates as u64).max(self.samples as u64));
        let mut rows = (range / widest).min(texel_rows) / 8 * 8;
        if let Some(most) = self.max_rows {
            rows = rows.min((most as u64).div_ceil(8) * 8);
        }
        if rows == 0 {
            return Err(EngineError::options(format!(
                "the deferred candidate walk's wavefront passes at width {w} with up to {} \
                 samples per pixel need {} MiB for a band of 8 rows, more than this device's \
                 largest storage buffer holds ({} MiB): render fewer pixels per row or samples, \
                 or use --deferred-passes fused",
                self.samples,
                (widest * 8) >> 20,
                range >> 20
            )));
        }
        Ok(rows.min(h.div_ceil(8) as u64 * 8) as u32)
    }
}

impl WavefrontBuffers {
    /// The buffers for `w` x `h` pixels, in bands of [`WavefrontSize::band_rows`].
    pub fn new(
        gpu: &Arc<Gpu>,
        (w, h): (u32, u32),
        size: WavefrontSize,
    ) -> Result<WavefrontBuffers> {
        let rows = size.band_rows((w, h), &gpu.properties.limits)?;
        let band = rows as u64 * w as u64;
        let [candidate_bytes, pixel_bytes, ..] = size.bytes_per_pixel().map(|b| b * band);
        // Every pixel of a band at K, or fewer (the tests': the shaders' guards refuse what
        // does not fit).
        let entries = (band * size.samples as u64).min(size.max_samples.unwrap_or(u64::MAX));
        let [list_bytes, result_bytes, queue_bytes] = ENTRY_BYTES.map(|b| b * entries);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let make = |name: &str, bytes: u64, usage: vk::BufferUsageFlags| {
            Buffer::new(gpu, name, bytes, storage | usage, MemoryLocation::GpuOnly)
        };
        let none = vk::BufferUsageFlags::empty();
        let counters = vk::BufferUsageFlags::INDIRECT_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let texels = vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let candidates = make("wavefront candidates", candidate_bytes, texels)?;
        let candidate_texels = [
            BufferView::new(gpu, &candidates, vk::Format::R32G32B32A32_SFLOAT)?,
            BufferView::new(gpu, &candidates, vk::Format::R32G32B32A32_UINT)?,
        ];
        let list = make("wavefront sample list", list_bytes, texels)?;
        let list_texels = BufferView::new(gpu, &list, vk::Format::R32G32_UINT)?;
        let results = make("wavefront sample results", result_bytes, texels)?;
        let result_texels = BufferView::new(gpu, &results, vk::Format::R32G32B32A32_SFLOAT)?;
        Ok(WavefrontBuffers {
            size,
            rows,
            wave: make("wavefront counters", WAVE_BYTES, counters)?,
            candidates,
            candidate_texels,
            pixels: make("wavefront pixels", pixel_bytes, none)?,
            list,
            list_texels,
            results,
            result_texels,
            queue: make("wavefront walk queue", queue_bytes, none)?,
        })
    }

    /// The buffers at bindings FIRST_BINDING, FIRST_BINDING + 1, ..., in the shaders' order,
    /// and the texel views at the bindings after them.
    pub fn bindings(&self) -> ([&Buffer; 6], [&BufferView; 4]) {
        let buffers = [
            &self.wave,
            &self.candidates,
            &self.pixels,
            &self.list,
            &self.results,
            &self.queue,
        ];
        let texels = [
            &self.candidate_texels[0],
            &self.candidate_texels[1],
            &self.list_texels,
            &self.result_texels,
        ];
        (buffers, texels)
    }
}

/// The wavefront passes' pipelines (each the shader of its name under shaders/, with the
/// shading pass's layout: the frame set, the scene set, the shading set with the buffers).
pub struct WavefrontPasses {
    pub pixels: Arc<Pipeline>,
    pub sample_groups: Arc<Pipeline>,
    pub samples: Arc<Pipeline>,
    pub walk_groups: Arc<Pipeline>,
    pub walks: Arc<Pipeline>,
    pub resolve: Arc<Pipeline>,
}

/// The wavefront passes of a band.
pub const PASSES: usize = 6;

/// Their names, in order (`RenderStats::shading_passes_ms`).
pub const PASS_NAMES: [&str; PASSES] = [
    "pixels",
    "sample groups",
    "samples",
    "walk groups",
    "walks",
    "resolve",
];

/// The shaders of the wavefront passes in [`WavefrontPasses`]' order, each with whether it is
/// the walk pass's count (`ShaderVariant::walk_groups`) rather than the sample pass's.
pub const SHADERS: [(&str, bool); PASSES] = [
    ("wavefront_pixels.comp", false),
    ("wavefront_args.comp", false),
    ("wavefront_samples.comp", false),
    ("wavefront_args.comp", true),
    ("wavefront_walks.comp", false),
    ("wavefront_resolve.comp", false),
];

/// Storage written by one pass made visible to the next's reads and writes and to an indirect
/// dispatch's read of its workgroup counts.
fn between_passes(gpu: &Gpu, cmd: vk::CommandBuffer) {
    let storage = vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::SHADER_STORAGE_WRITE;
    memory_barrier(
        gpu,
        cmd,
        (
            vk::PipelineStageFlags2::COMPUTE_SHADER,
            vk::AccessFlags2::SHADER_STORAGE_WRITE,
        ),
        (
            vk::PipelineStageFlags2::COMPUTE_SHADER | vk::PipelineStageFlags2::DRAW_INDIRECT,
            storage | vk::AccessFlags2::INDIRECT_COMMAND_READ,
        ),
    );
}

/// The wavefront candidate walk over `w` x `h` pixels, band by band: the counters zeroed,
/// then the passes in order with a barrier between each (the sample and walk passes
/// dispatched indirectly). Where `queries` are given, a timestamp after each pass of each of
/// the first TIMED_BANDS bands, from FRAME_TIMESTAMPS on; returns how many were written.
/// `sets`: the frame set (its object record offset 0), the scene's records, the shading set
/// with `buffers` bound. The caller has made the visibility image readable and the radiance
/// writable by compute (deferred.rs, `shading_uses`).
pub(super) fn record_wavefront(
    (gpu, cmd, queries): (&Gpu, vk::CommandBuffer, Option<&Queries>),
    passes: &WavefrontPasses,
    [frame, scene, images]: [&DescriptorSet; 3],
    t: &Technique,
    ((w, h), buffers): ((u32, u32), &WavefrontBuffers),
) -> u32 {
    let sets = ([frame.set, scene.set, images.set], [0u32]);
    let sets = (&sets.0[..], &sets.1[..]);
    let wave = buffers.wave.raw;
    let storage = vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::SHADER_STORAGE_WRITE;
    // (At least 1: band_rows gives a multiple of 8 or refuses.)
    let band_rows = buffers.rows.max(1);
    let timed = queries.filter(|_| h.div_ceil(band_rows) <= TIMED_BANDS);
    let mut written = 0;
    for first in (0..h).step_by(band_rows as usize) {
        let rows = band_rows.min(h - first);
        // The band's first row, in the push block's `object` (read by no other shader).
        let mut band = t.push;
        band.object = first;
        let push = band.bytes();
        let tiles = [w.div_ceil(8), rows.div_ceil(8), 1];
        // The passes before over these buffers (the band before, or the previous frame's: a
        // frame's targets are its own once that frame has finished; this orders the
        // accesses for the queue too).
        let earlier = (
            vk::PipelineStageFlags2::COMPUTE_SHADER | vk::PipelineStageFlags2::DRAW_INDIRECT,
            vk::AccessFlags2::SHADER_STORAGE_WRITE,
        );
        let clear = (
            vk::PipelineStageFlags2::CLEAR,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        memory_barrier(gpu, cmd, earlier, clear);
        // SAFETY: `cmd` is recording outside rendering; `wave` was made with TRANSFER_DST and
        // is WAVE_BYTES long (a multiple of 4).
        unsafe { gpu.device.cmd_fill_buffer(cmd, wave, 0, vk::WHOLE_SIZE, 0) };
        memory_barrier(
            gpu,
            cmd,
            clear,
            (vk::PipelineStageFlags2::COMPUTE_SHADER, storage),
        );
        // Each pass with its workgroups: the tiles of the band, one, or (None) the count an
        // earlier pass wrote at that offset of `wave`. A barrier between each.
        let order: [_; PASSES] = [
            (&passes.pixels, Some(tiles), 0),
            (&passes.sample_groups, Some([1, 1, 1]), 0),
            (&passes.samples, None, SAMPLE_GROUPS),
            (&passes.walk_groups, Some([1, 1, 1]), 0),
            (&passes.walks, None, WALK_GROUPS),
            (&passes.resolve, Some(tiles), 0),
        ];
        for (i, (pass, groups, offset)) in order.into_iter().enumerate() {
            if i > 0 {
                between_passes(gpu, cmd);
            }
            match groups {
                Some(groups) => pass.dispatch(cmd, sets, push, groups),
                None => pass.dispatch_indirect(cmd, sets, push, (wave, offset)),
            }
            if let Some(q) = timed {
                let stage = vk::PipelineStageFlags2::COMPUTE_SHADER;
                q.timestamp(cmd, FRAME_TIMESTAMPS + written, stage);
                written += 1;
            }
        }
    }
    written
}

/// Each wavefront pass's time in a frame from its timestamps `ms` (milliseconds from
/// timestamp 0, FRAME_TIMESTAMPS of the frame's own and then those `record_wavefront` wrote):
/// a pass's time is from the timestamp before it (the draw's end, or the pass before) to its
/// own, summed over the bands.
pub(super) fn pass_times(ms: &[f64]) -> Option<[f64; PASSES]> {
    let after = ms.get(FRAME_TIMESTAMPS as usize..)?;
    if after.is_empty() || after.len() % PASSES != 0 {
        return None;
    }
    let mut times = [0.0; PASSES];
    let mut before = *ms.get(1)?;
    for (i, &t) in after.iter().enumerate() {
        times[i % PASSES] += t - before;
        before = t;
    }
    Some(times)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_pass_is_timed_from_the_timestamp_before_it_and_summed_over_bands() {
        // The frame's four (0, the draw's end at 2, the shading's end, the frame's end), then
        // two bands of six passes.
        let mut ms = vec![0.0, 2.0, 30.0, 31.0];
        ms.extend([3.0, 3.5, 8.0, 8.5, 20.0, 21.0]);
        ms.extend([22.0, 22.5, 24.0, 24.5, 28.0, 29.0]);
        let t = pass_times(&ms).unwrap();
        assert_eq!(
            t,
            [
                1.0 + 1.0,
                0.5 + 0.5,
                4.5 + 1.5,
                0.5 + 0.5,
                11.5 + 3.5,
                1.0 + 1.0
            ]
        );
        // None written, or a band cut short: nothing to report.
        assert!(pass_times(&ms[..4]).is_none());
        assert!(pass_times(&ms[..9]).is_none());
    }

    fn limits(range: u32, texels: u32) -> vk::PhysicalDeviceLimits {
        vk::PhysicalDeviceLimits {
            max_storage_buffer_range: range,
            max_texel_buffer_elements: texels,
            ..Default::default()
        }
    }

    #[test]
    fn a_band_is_what_the_largest_buffer_holds_in_rows_of_eight() {
        let size = WavefrontSize {
            samples: 16,
            candidates: 9,
            max_rows: None,
            max_samples: None,
        };
        // Per pixel the candidates take 9 x 64 = 576 bytes, the most of any buffer (the
        // results 16 x 16 = 256).
        assert_eq!(size.bytes_per_pixel(), [576, 16, 128, 256, 64]);
        let big = limits(u32::MAX, u32::MAX);
        // The whole image where it fits (rows rounded up to the tiles' 8).
        assert_eq!(size.band_rows((320, 240), &big).unwrap(), 240);
        assert_eq!(size.band_rows((320, 241), &big).unwrap(), 248);
        // BAND_BYTES bounds it on any device: 256 MiB / (1920 x 576) = 242.7 -> 240.
        assert_eq!(size.band_rows((1920, 1080), &big).unwrap(), 240);
        // The device's range: 128 MiB / (320 x 576) = 728.2 -> 728 rows.
        let lavapipe = limits(128 << 20, 1 << 27);
        assert_eq!(size.band_rows((320, 2000), &lavapipe).unwrap(), 728);
        // The texel views: 2^20 texels / (320 x 36 per pixel) = 91.0 -> 88 rows.
        assert_eq!(
            size.band_rows((320, 2000), &limits(u32::MAX, 1 << 20))
                .unwrap(),
            88
        );
        // A cap (the tests'), rounded up to 8.
        let capped = WavefrontSize {
            max_rows: Some(5),
            ..size
        };
        assert_eq!(capped.band_rows((320, 240), &big).unwrap(), 8);
        // Not even 8 rows: one sentence naming the width, the need and the device's most.
        let most = WavefrontSize {
            samples: 64,
            candidates: 17,
            max_rows: None,
            max_samples: None,
        };
        // 8 rows of 16384 pixels of 17 x 64 = 1088 bytes: 136 MiB.
        let e = most
            .band_rows((16384, 64), &lavapipe)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at width 16384") && e.contains("136 MiB"), "{e}");
        assert!(
            e.contains("(128 MiB)") && e.contains("--deferred-passes fused"),
            "{e}"
        );
    }
}
