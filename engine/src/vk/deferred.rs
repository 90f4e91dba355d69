//! Deferred deletion, in the device (as Granite's and rafx's): a GPU object dropped while
//! submissions that may use it are still running is destroyed once they have finished, so
//! that dropping any owner (a buffer, an image, a pipeline, a GPU scene, a frame's data) is
//! safe whatever is in flight.
//!
//! Every queue submission made through `Gpu` signals a timeline
//! semaphore with the next number, in a batch of the same `vkQueueSubmit` (so a fence wait on
//! the submission also covers the signal). A dropped object's destruction is tagged with the
//! last number signalled and runs as soon as the semaphore has reached it: at once when
//! nothing is pending (the usual case: the renderer waits for its frames), else at the next
//! submission, [`Gpu::collect_garbage`](super::device::Gpu::collect_garbage) or the device's
//! own drop.
use std::sync::Mutex;

use ash::vk;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// What destroys one dropped object's Vulkan handles (and frees its memory).
pub(crate) type Destroy = Box<dyn FnOnce(&Gpu) + Send>;

/// The timeline and the destructions waiting for it.
pub(crate) struct Deferred {
    pub timeline: vk::Semaphore,
    state: Mutex<State>,
}

#[derive(Default)]
struct State {
    /// The number the latest submission signals when it completes.
    signalled: u64,
    /// Destructions and the number each waits for, oldest first.
    waiting: Vec<(u64, Destroy)>,
}

impl Deferred {
    pub fn new(device: &ash::Device) -> Result<Deferred> {
        let mut kind = vk::SemaphoreTypeCreateInfo::default()
            .semaphore_type(vk::SemaphoreType::TIMELINE)
            .initial_value(0);
        let info = vk::SemaphoreCreateInfo::default().push_next(&mut kind);
        // SAFETY: a live device with timelineSemaphore enabled (a Vulkan 1.2 core feature
        // every 1.3 device has).
        let timeline = unsafe { device.create_semaphore(&info, None) }
            .map_err(EngineError::vk("vkCreateSemaphore (timeline)"))?;
        Ok(Deferred {
            timeline,
            state: Mutex::new(State::default()),
        })
    }

    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        // A poisoned lock (a panic in another thread) leaves a consistent list: recover it.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The number the next submission signals (the caller holds the queue lock and submits
    /// it, then calls [`Deferred::signalled`]).
    pub fn next(&self) -> u64 {
        self.state().signalled + 1
    }

    /// A submission signalling `value` was made.
    pub fn signalled(&self, value: u64) {
        let mut s = self.state();
        s.signalled = s.signalled.max(value);
    }

    /// Wait until the semaphore has reached `value` (a submission already made: it has
    /// finished or is about to).
    pub fn wait_for(&self, device: &ash::Device, value: u64) -> Result<()> {
        let (semaphores, values) = ([self.timeline], [value]);
        let info = vk::SemaphoreWaitInfo::default()
            .semaphores(&semaphores)
            .values(&values);
        // SAFETY: a live timeline semaphore of `device`; `value` was submitted to be signalled.
        unsafe { device.wait_semaphores(&info, u64::MAX) }
            .map_err(EngineError::vk("vkWaitSemaphores"))
    }

    /// The number the semaphore has reached: every submission up to it has finished.
    fn completed(&self, device: &ash::Device) -> u64 {
        // SAFETY: the semaphore is a live timeline semaphore of `device`. On an error (device
        // lost) nothing counts as finished, and the device's drop destroys what waits.
        unsafe { device.get_semaphore_counter_value(self.timeline) }.unwrap_or(0)
    }

    /// Destroy with `destroy` once every submission made so far has finished.
    pub fn later(&self, gpu: &Gpu, destroy: Destroy) {
        {
            let mut s = self.state();
            let tag = s.signalled;
            s.waiting.push((tag, destroy));
        }
        // At once where nothing it may be used by is pending.
        self.collect(gpu);
    }

    /// Run the destructions whose submissions have finished. They run outside the lock (a
    /// destruction frees memory through the allocator's own lock).
    pub fn collect(&self, gpu: &Gpu) {
        let done = self.completed(&gpu.device);
        let ready: Vec<Destroy> = {
            let mut s = self.state();
            if !s.waiting.first().is_some_and(|(tag, _)| *tag <= done) {
                return;
            }
            let (ready, waiting) = std::mem::take(&mut s.waiting)
                .into_iter()
                .partition(|(tag, _)| *tag <= done);
            s.waiting = waiting;
            ready.into_iter().map(|(_, d)| d).collect::<Vec<_>>()
        };
        for destroy in ready {
            destroy(gpu);
        }
    }

    /// Destructions still waiting (tests).
    pub fn waiting(&self) -> usize {
        self.state().waiting.len()
    }

    /// Run every destruction (the device is idle: its drop waited) and destroy the semaphore.
    pub fn destroy_all(&self, gpu: &Gpu) {
        let all = std::mem::take(&mut self.state().waiting);
        for (_, destroy) in all {
            destroy(gpu);
        }
        // SAFETY: the device is idle, so no submission signals the semaphore any more.
        unsafe { gpu.device.destroy_semaphore(self.timeline, None) };
    }
}
