//! Thin owners of Vulkan objects, one module per object family.
pub mod access;
pub mod buffer;
pub mod commands;
pub mod deferred;
pub mod descriptors;
pub mod device;
pub mod image;
pub mod instance;
pub mod pipeline;
pub mod pipeline_cache;
pub mod query;
pub mod sampler;
pub mod shader;
pub mod swapchain;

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
