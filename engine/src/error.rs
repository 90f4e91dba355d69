//! The engine's error type: every failure a user can cause or meet is an `EngineError` with a
//! sentence that says what went wrong and, where there is one, the file and line or key.
use std::path::PathBuf;

use ash::vk;

/// Result alias used throughout the engine.
pub type Result<T, E = EngineError> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
/// Every error the engine returns: each a sentence a user can act on.
pub enum EngineError {
    /// The Vulkan loader (libvulkan.so.1) could not be loaded.
    #[error(
        "no Vulkan loader found ({0}); install the Debian packages libvulkan1 and \
         mesa-vulkan-drivers (run `make deps`)"
    )]
    NoLoader(String),
    /// No physical device satisfies the engine's needs.
    #[error("{0}")]
    NoDevice(String),
    /// A feature that the requested mode needs is missing on the chosen device.
    #[error("device '{device}' lacks {feature}, which {needed_by} needs")]
    MissingFeature {
        /// The device's name.
        device: String,
        /// The missing feature, in words.
        feature: &'static str,
        /// What needs it (a mode, an option).
        needed_by: String,
    },
    /// A Vulkan call failed.
    #[error("Vulkan call {call} failed: {result}")]
    Vulkan {
        /// The Vulkan function.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },
    /// The memory allocator failed.
    #[error("GPU memory allocation for '{name}' failed: {source}")]
    Allocation {
        /// The allocation's name (the buffer or image it is for).
        name: String,
        #[source]
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },
    /// A shader did not compile; the message names the file and line.
    #[error("shader compilation failed: {0}")]
    Shader(String),
    /// The scene file (or a mesh it names) is malformed.
    #[error("{0}")]
    Scene(String),
    /// A render option or size is out of range.
    #[error("{0}")]
    Options(String),
    /// An invariant of the engine's own did not hold (a bug, not the caller's input).
    #[error("internal error: {0}")]
    Internal(String),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong, in words.
        message: String,
    },
}

impl EngineError {
    /// Wrap a `vk::Result` with the name of the call that returned it.
    pub fn vk(call: &'static str) -> impl FnOnce(vk::Result) -> EngineError {
        move |result| EngineError::Vulkan { call, result }
    }

    /// An I/O error on `path`, worded from `err`.
    pub fn io(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> EngineError {
        EngineError::Io {
            path: path.into(),
            message: err.to_string(),
        }
    }
}
