//! # anisophong
//!
//! A headless Vulkan renderer on raw `ash` for *anisotropic Phong shading*: each pixel's colour
//! is the average of the shading over the pixel's footprint ellipse on the triangle's plane,
//! with a quadratic normal field (see `../shared/paper/METHOD.md` in the project, and
//! `docs/` for where each formula lives).
//!
//! Where things are (the folders are the layers, from the input to the evaluation):
//! - [`scene`]: scene files, OBJ meshes ([`scene::mesh`]), procedural meshes
//!   ([`scene::builtin`]) and their exact surfaces ([`scene::surface`]).
//! - [`method`]: the paper's formulas in f64 (normal field, enlarged triangle, footprint,
//!   barycentric test, per-pixel algorithm, shading (1)), twins of the shaders in `shaders/`.
//! - [`render`]: the GPU renderer: [`render::prepare`] (image size, the subdivision pre-pass of
//!   [`render::subdivide`]), [`render::gpu_scene`] (a scene uploaded once),
//!   [`render::technique`] (a validated shading technique and its pipeline key),
//!   [`render::interface`] (the shaders' buffer layouts, push and specialization constants),
//!   [`render::targets`], [`render::frames`] (frames in flight, deferred deletion) and
//!   [`Renderer`] itself.
//! - [`vk`]: thin owners of Vulkan objects, one module per family; [`vk::device::Gpu`] is the
//!   one shared device owner. It knows nothing of the method.
//! - [`eval`]: the CPU f64 oracle ([`eval::reference`]), the ground truth ([`eval::truth`])
//!   and the error metrics ([`eval::metrics`]).
//! - [`output`]: PNG, EXR and JSON written atomically; [`options`]: the command line's
//!   shading options.
#[macro_use]
mod macros;

pub mod error;
pub mod eval;
pub mod method;
pub mod options;
pub mod output;
pub mod render;
pub mod scene;
pub mod vk;

pub use error::{EngineError, Result};
pub use options::{Bary, Edge, Footprint, Mode, Normals, Pattern, ShadingOptions};
pub use render::prepare::{prepare, PreparedScene};
pub use render::{Frame, FrameCount, RenderStats, Renderer};
pub use scene::Scene;
pub use vk::device::{Gpu, GpuDesc};
