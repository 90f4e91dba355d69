//! # anisophong
//!
//! A headless Vulkan renderer on raw `ash` for *anisotropic Phong shading*: each pixel's colour
//! is the average of the shading over the pixel's footprint ellipse on the triangle's plane,
//! with a quadratic normal field (see `../shared/paper/METHOD.md` in the project, and
//! `docs/` for where each formula lives).
//!
//! Where things are (the folders are the layers, from the input to the evaluation):
//! - [`scene`]: scene files, OBJ meshes ([`scene::mesh`]), procedural meshes
//!   ([`scene::builtin`]) and their exact surfaces ([`scene::surface`]), lights
//!   ([`scene::light`]: directional, point, KHR_lights_punctual's spot);
//!   [`scene::SceneBuilder`]: scenes built in code, checked as scene files are.
//! - `method/`: the paper's formulas in f64 (normal field, enlarged triangle, footprint,
//!   barycentric test, per-pixel algorithm, shading (1)), twins of the shaders in `shaders/`.
//! - [`render`]: the GPU renderer: [`prepare()`] (image size, the subdivision pre-pass),
//!   [`render::GpuScene`] (a scene uploaded once), [`render::Technique`] (a validated shading
//!   technique), [`render::FrameInputs`] (what a frame may change without an upload),
//!   [`render::OffscreenTarget`] (images for [`Renderer::record`]) and [`Renderer`] itself.
//! - [`vk`]: thin owners of Vulkan objects, one module per family; [`Gpu`] is the one shared
//!   device owner. It knows nothing of the method.
//! - `eval` (feature `eval`): the CPU f64 oracle (`eval::reference`), the ground truth
//!   (`eval::truth`) and the error metrics (`eval::metrics`).
//! - [`output`]: PNG, EXR and JSON written atomically; [`options`]: the shading options;
//!   [`tonemap`]: the output transform (exposure, tone curves) for PNGs and presented frames.
//!
//! The modules `method/` and most of `render/` and `vk/` are the engine's own: public only
//! with the feature `internals`, for the project's tests and tools (README, "Using the
//! library").
//!
//! Using it (this is the README's example; it runs as a doctest):
//!
//! ```
//! use anisophong::render::{FramePlan, Technique};
//! use anisophong::{prepare, Gpu, GpuDesc, Mode, Renderer, Scene, ShadingOptions};
//!
//! # fn main() -> anisophong::Result<()> {
//! # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../samples/scenes/teapot.toml");
//! let scene = Scene::load(path.as_ref())?;
//! let mut opts = ShadingOptions::new(Mode::Aniso);
//! opts.samples = 16;
//! let technique = Technique::new(&opts)?; // validated once
//! let prepared = prepare(&scene, &opts, Some((160, 120)))?; // subdivision pre-pass, size
//! let renderer = Renderer::new(Gpu::new(&GpuDesc { validation: true, ..Default::default() })?);
//! let uploaded = renderer.upload(&prepared)?; // the scene on the GPU, once
//! // A warm-up frame and 30 timed frames, the camera turning 45 degrees, two in flight.
//! let plan = FramePlan::orbit(30, 45.0);
//! let (frame, stats) = renderer.render_frames(&uploaded, &technique, &plan)?;
//! assert_eq!((stats.setup.scene_uploads, stats.setup.pipelines_built), (1, 1));
//! println!("{:?} GPU ms", stats.gpu_ms.map(|t| t.median_ms));
//! # assert!(frame.radiance.iter().any(|p| p[3] > 0.0));
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]
#[macro_use]
mod macros;

pub mod error;
#[cfg(feature = "eval")]
pub mod eval;
internal!(method);
pub mod options;
pub mod output;
pub mod render;
pub mod scene;
pub mod tonemap;
pub mod vk;

/// The Vulkan bindings and allocator the API speaks (so that a caller uses the same versions).
pub use ash;
pub use error::{EngineError, OptionError, Result};
/// The maths types of the API (scenes are f64 `DVec3`/`DMat4`).
pub use glam;
pub use gpu_allocator;
pub use options::{
    Adaptive, Bary, DeferredPasses, Edge, Footprint, Mode, Normals, Pattern, RenderPath,
    ShadingOptions, Stage, TextureFilter, WalkFallback, WalkSilhouette,
};
pub use render::prepare::{prepare, prepare_for, PreparedScene};
pub use render::{Frame, FrameCount, RenderStats, Renderer};
pub use scene::{Camera, Scene, SceneBuilder};
pub use vk::device::{Gpu, GpuDesc};
