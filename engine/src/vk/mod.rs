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
