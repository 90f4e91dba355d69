//! Thin owners of Vulkan objects, one module per object family. A library caller reaches the
//! device and what it records into its own command buffers with (re-exported here); the rest
//! is the renderer's (feature `internals` opens it).
internal! {
    access, buffer, commands, deferred, descriptors, device, image, instance, pipeline,
    pipeline_cache, query, sampler, shader, swapchain,
}
pub use buffer::Buffer;
pub use commands::Commands;
pub use device::{Features, Gpu, GpuDesc};
pub use instance::{ValidationCounts, ValidationMessage, KEPT_VALIDATION_MESSAGES};
pub use query::{PipelineStats, Queries};
pub use swapchain::Surface;

/// Fault injection for tests (feature `fault-injection`): make the next GPU allocations whose
/// name matches fail on this thread, as an out-of-memory would.
#[cfg(feature = "fault-injection")]
pub mod fault {
    use std::cell::RefCell;

    thread_local! {
        static FAIL: RefCell<Option<String>> = const { RefCell::new(None) };
    }

    /// Fail every allocation named `name` made on this thread (None: stop).
    pub fn inject_allocation_failure(name: Option<&str>) {
        FAIL.with(|f| *f.borrow_mut() = name.map(str::to_string));
    }

    pub(crate) fn should_fail(name: &str) -> bool {
        FAIL.with(|f| f.borrow().as_deref() == Some(name))
    }
}

#[cfg(not(feature = "fault-injection"))]
pub(crate) mod fault {
    pub(crate) fn should_fail(_name: &str) -> bool {
        false
    }
}

/// The error an injected allocation failure returns.
pub(crate) fn injected_failure(name: &str) -> crate::error::Result<()> {
    if fault::should_fail(name) {
        return Err(crate::error::EngineError::Allocation {
            name: name.into(),
            source: gpu_allocator::AllocationError::OutOfMemory,
        });
    }
    Ok(())
}
