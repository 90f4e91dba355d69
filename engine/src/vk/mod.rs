//! Thin owners of Vulkan objects, one module per object family.
pub mod buffer;
pub mod commands;
pub mod descriptors;
pub mod device;
pub mod image;
pub mod instance;
pub mod pipeline;
pub mod query;
pub mod shader;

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

    thread_local! {
        static REMOVED: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
    }

    /// Compile the shaders made on this thread without the guards named here (each shader
    /// guard is wrapped in `#ifndef NO_GUARD_<NAME>`; an empty list restores them all), so
    /// that a test can show that it fails without a guard.
    pub fn remove_guards(names: &[&str]) {
        REMOVED.with(|r| *r.borrow_mut() = names.iter().map(|n| format!("NO_GUARD_{n}")).collect());
    }

    pub(crate) fn removed_guards() -> Vec<String> {
        REMOVED.with(|r| r.borrow().clone())
    }
}

#[cfg(not(feature = "fault-injection"))]
pub(crate) mod fault {
    pub(crate) fn should_fail(_name: &str) -> bool {
        false
    }

    pub(crate) fn removed_guards() -> Vec<String> {
        Vec::new()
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
