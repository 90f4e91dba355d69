//! # anisophong
//!
//! A headless Vulkan renderer on raw `ash` for *anisotropic Phong shading*: each pixel's colour
//! is the average of the shading over the pixel's footprint ellipse on the triangle's plane,
//! with a quadratic normal field (see `../shared/paper/METHOD.md` in the project, and
//! `docs/` for where each formula lives).
//!
//! Where things are:
//! - [`vk`]: thin owners of Vulkan objects, one module per family; [`vk::device::Gpu`] is the
//!   one shared device owner.
//! - [`scene`], [`mesh`], [`builtin`]: scene files, OBJ meshes, procedural meshes.
//! - [`method`]: the paper's formulas in f64 (normal field, enlarged triangle, footprint,
//!   barycentric test), twins of the shaders in `shaders/`.
//! - [`subdivide`]: the subdivision rule as a pre-pass.
//! - [`renderer`]: the GPU renderer; [`reference`]: the CPU f64 oracle.
//! - [`output`]: PNG, EXR and JSON written atomically.
#[macro_use]
mod macros;

pub mod builtin;
pub mod error;
pub mod gpu_data;
pub mod guard_probe;
pub mod mesh;
pub mod method;
pub mod metrics;
pub mod options;
pub mod output;
pub mod prepare;
pub mod reference;
pub mod renderer;
pub mod scene;
pub mod shading;
pub mod subdivide;
pub mod truth;
pub mod vk;

pub use error::{EngineError, Result};
pub use options::{Bary, Edge, Footprint, Mode, Normals, Pattern, ShadingOptions};
pub use prepare::{prepare, PreparedScene};
pub use renderer::{Frame, FrameCount, RenderStats, Renderer};
pub use scene::Scene;
pub use vk::device::{Gpu, GpuDesc};
