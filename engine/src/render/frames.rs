//! Frames in flight: each slot has its command buffer and fence, its per-frame buffers (the
//! frame block and the per-object records, rewritten every frame) and its queries. A resource
//! replaced or dropped while frames that used it may still run is destroyed by the device
//! once they have finished (`vk::deferred`).
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::inputs::FrameInputs;
use super::motion::MotionBuffer;
use super::interface::{self, GpuFrame, GpuObject};
use super::prepare::PreparedScene;
use super::deferred::DeferredTargets;
use super::ssaa::SsaaTargets;
use crate::error::{EngineError, Result};
use crate::vk::buffer::{Buffer, BufferView};
use crate::vk::commands::Commands;
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::query::Queries;

/// The per-frame buffers of one frame and the descriptor set that binds them.
pub struct FrameData {
    frame: Buffer,
    /// The per-object records in the frame's draw order, `object_stride` bytes apart (a
    /// draw binds its own by a dynamic offset; an instanced draw reads its instances' through
    /// `objects_view`).
    objects: Buffer,
    #[allow(dead_code)] // held for the frame set's binding 3
    objects_view: BufferView,
    pub(crate) object_stride: u32,
    /// The fragment counter (shaders/include/counters.glsl), zeroed per frame.
    counters: Buffer,
    capacity: usize,
    pub(crate) set: DescriptorSet,
    /// SSAA's own images when [`Renderer::record`](super::Renderer::record) draws SSAA into a
    /// caller's target (made on first use, again when the size or the factor changes).
    pub(crate) ssaa: Option<SsaaTargets>,
    /// The deferred pipeline's own images when `record` draws deferred (made on first use,
    /// again when the size changes).
    pub(crate) deferred: Option<DeferredTargets>,
    /// TAA's motion records where an object moves (render/motion.rs; made on first use).
    pub(crate) motion: Option<MotionBuffer>,
}

impl FrameData {
    /// Buffers for a scene of up to `objects` objects.
    pub(crate) fn new(gpu: &Arc<Gpu>, objects: usize) -> Result<FrameData> {
        let capacity = objects.max(1);
        let stride = interface::object_stride(gpu);
        let frame = Buffer::new(
            gpu,
            "frame",
            std::mem::size_of::<GpuFrame>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let bytes = (capacity - 1) * stride + std::mem::size_of::<GpuObject>();
        // An instanced draw reads the records as texels: a device may hold as few as 65,536
        // in one texel buffer (4,369 objects of 15 texels).
        let max_texels = gpu.properties.limits.max_texel_buffer_elements as usize;
        if bytes / 16 > max_texels {
            return Err(EngineError::options(format!(
                "{objects} objects need {} texels of object records, more than this device's \
                 maxTexelBufferElements ({max_texels}); draw at most {} objects per scene",
                bytes / 16,
                max_texels * 16 / stride
            )));
        }
        let objects = Buffer::new(
            gpu,
            "objects",
            bytes as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let objects_view = BufferView::new(gpu, &objects, vk::Format::R32G32B32A32_SFLOAT)?;
        let counters = Buffer::new(
            gpu,
            "counters",
            4 * COUNTERS as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuToCpu,
        )?;
        let set = interface::frame_set(gpu, &frame, (&objects, &objects_view), &counters)?;
        Ok(FrameData {
            frame,
            objects,
            objects_view,
            object_stride: stride as u32,
            counters,
            capacity,
            set,
            ssaa: None,
            deferred: None,
            motion: None,
        })
    }

    /// The last frame's counters (shaders/include/counters.glsl: the fragments, then the
    /// deferred candidate walk's; shaders compiled with `COUNT_FRAGMENTS`, 0 otherwise). The
    /// caller makes sure the frame is done.
    pub(crate) fn counted(&self) -> [u64; COUNTERS] {
        let mut out = [0u64; COUNTERS];
        if let Some(b) = self.counters.mapped() {
            for (i, o) in out.iter_mut().enumerate() {
                if let Some(w) = b.get(4 * i..4 * i + 4) {
                    *o = u32::from_ne_bytes([w[0], w[1], w[2], w[3]]) as u64;
                }
            }
        }
        out
    }

    /// What the last frame's deferred candidate walk did (see [`FrameData::counted`]).
    pub(crate) fn counted_candidates(&self) -> super::stats::CandidateStats {
        let [_, pixels, candidates, max_candidates, mixed, samples, walked, background, walks] =
            self.counted();
        super::stats::CandidateStats {
            pixels,
            candidates,
            max_candidates: max_candidates as u32,
            mixed,
            samples,
            direct: samples.saturating_sub(walked + background),
            walks,
            walked_hits: walked,
            background,
        }
    }

    /// The fragments the last frame counted (see [`FrameData::counted`]).
    pub(crate) fn counted_fragments(&self) -> u64 {
        self.counted()[0]
    }

    pub(crate) fn fits(&self, objects: usize) -> bool {
        objects <= self.capacity
    }

    /// Write the frame block (and zero the counters) for `inputs` and a drawn target of
    /// `size` pixels, not the object records. The caller makes sure no pending frame reads
    /// them.
    pub(crate) fn write_frame(
        &mut self,
        scene: &PreparedScene,
        inputs: &FrameInputs,
        size: (u32, u32),
    ) -> Result<()> {
        let frame = interface::frame(scene, inputs, size, self.object_stride);
        self.frame.write(&[frame])?;
        self.counters.write(&[0u32; COUNTERS])
    }

    /// Write the records of the objects `at` names at the draw positions it gives, for
    /// `inputs` (the others left as they are).
    pub(crate) fn write_records_at(
        &mut self,
        scene: &PreparedScene,
        inputs: &FrameInputs,
        at: &[(usize, usize)],
    ) -> Result<()> {
        let objects: Vec<usize> = at.iter().map(|&(_, object)| object).collect();
        let records = interface::objects(scene, inputs, &objects);
        for (&(position, _), record) in at.iter().zip(&records) {
            let offset = position * self.object_stride as usize;
            self.objects.write_at(offset, std::slice::from_ref(record))?;
        }
        Ok(())
    }

    /// Write the frame block and the records of the objects `order` names, in its order (the
    /// frame's draws), for `inputs` and a drawn target of `width` x `height` pixels. The
    /// caller makes sure no pending frame reads them.
    pub(crate) fn write(
        &mut self,
        scene: &PreparedScene,
        inputs: &FrameInputs,
        size: (u32, u32),
        order: &[usize],
    ) -> Result<()> {
        let frame = interface::frame(scene, inputs, size, self.object_stride);
        self.frame.write(&[frame])?;
        self.counters.write(&[0u32; COUNTERS])?;
        self.objects.write_strided(
            &interface::objects(scene, inputs, order),
            self.object_stride as usize,
        )
    }
}

/// The counters' u32s (shaders/include/counters.glsl, `Counters`).
pub(crate) const COUNTERS: usize = 9;

/// A frame that was submitted and may still run.
#[derive(Clone, Copy, Debug)]
pub(crate) struct InFlight {
    /// Its index within the sequence that submitted it (0 is the warm-up frame).
    pub index: usize,
}

/// The timestamps of a frame of the renderer's own: 0 before the draw, 1 after it, 2 after
/// the pass after it (and TAA's resolve), 3 at the end.
pub(crate) const FRAME_TIMESTAMPS: u32 = 4;
/// And after them, the wavefront passes' (render/wavefront.rs): one after each pass of each
/// band, for up to this many bands (a frame of more bands times none of its passes).
pub(crate) const TIMED_BANDS: u32 = 16;

/// One frame in flight's resources.
pub(crate) struct Slot {
    pub commands: Commands,
    pub data: FrameData,
    pub queries: Queries,
    /// The wavefront passes' timestamps its frame wrote after the frame's own (0: none).
    pub pass_timestamps: std::cell::Cell<u32>,
    pub pending: Option<InFlight>,
}

impl Slot {
    pub fn new(gpu: &Arc<Gpu>, objects: usize) -> Result<Slot> {
        Ok(Slot {
            commands: Commands::new(gpu, "frame commands")?,
            data: FrameData::new(gpu, objects)?,
            queries: Queries::new(
                gpu,
                FRAME_TIMESTAMPS + TIMED_BANDS * super::wavefront::PASSES as u32,
            )?,
            pass_timestamps: std::cell::Cell::new(0),
            pending: None,
        })
    }

    /// Wait for the frame this slot holds, if any, and return it.
    pub fn wait(&mut self) -> Result<Option<InFlight>> {
        match self.pending.take() {
            Some(f) => {
                self.commands.wait()?;
                Ok(Some(f))
            }
            None => Ok(None),
        }
    }
}
