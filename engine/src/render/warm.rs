//! `Renderer::warm`: every pipeline a caller's frames will use, made before the first of them
//! (issue 39, item 1). A game's first frame otherwise builds them inside `record_inputs`, a
//! stall of a shader compile per pipeline without a pipeline cache file (measured:
//! docs/benchmarks/game-loop.md, "Pipelines: the cache file").
use ash::vk;

use super::inputs::FrameInputs;
use super::offscreen::OffscreenTarget;
use super::{GpuScene, Renderer, Technique};
use crate::error::Result;
use crate::vk::commands::Commands;

impl Renderer {
    /// Create every pipeline that recording frames of `t` drawing `scene` into a caller's
    /// targets of the colour and depth `formats` (with `t`'s samples) uses, so that no
    /// [`Renderer::record_inputs`] of it builds one: one frame is recorded into a scratch
    /// 8 x 8 target of those formats from the scene's camera, with every pass the technique
    /// has (the draw, SSAA's downsample, the deferred visibility and shading passes, TAA's
    /// resolve), submitted and waited for; its draws' instanced pipelines are built whatever
    /// that camera culls. Returns the number of pipelines built (0 when all were there).
    pub fn warm(
        &self,
        scene: &GpuScene,
        t: &Technique,
        formats: (vk::Format, vk::Format),
    ) -> Result<usize> {
        let before = self.setup_stats().pipelines_built;
        let target = OffscreenTarget::with_formats(&self.gpu, t, (8, 8), formats)?;
        let mut data = self.frame_data(scene)?;
        let commands = Commands::new(&self.gpu, "warm-up frame")?;
        commands.begin()?;
        target.begin(commands.cmd);
        let camera = scene.scene().camera.clone();
        self.lock().every_variant = true;
        // SAFETY: the scratch commands and target are this device's; the commands are
        // submitted and waited for below, before the target is dropped.
        let recorded = unsafe {
            self.record_inputs(
                commands.cmd,
                scene,
                t,
                &FrameInputs::camera(&camera),
                &target.draw_target(),
                &mut data,
            )
        };
        self.lock().every_variant = false;
        recorded?;
        commands.end()?;
        // Waited for: the scratch target and frame data are dropped (destroyed) after it.
        commands.submit_and_wait()?;
        if t.options().taa.is_some() {
            // A frame where an object moved draws TAA's motion pass (render/motion.rs),
            // which the scratch frame, whose objects stand still, does not: its pipeline too.
            let records = super::motion::MotionBuffer::new(&self.gpu, 1)?;
            self.motion_pipeline(&mut self.lock(), records.set.layout)?;
        }
        // A TAA history restarts at the caller's first frame, not at this one.
        self.restart_history();
        Ok(self.setup_stats().pipelines_built - before)
    }
}

/// Load the pipeline cache file `path` (written by [`pipeline_cache_contents`] in an earlier
/// run) into `gpu`'s `VkPipelineCache` and the process's SPIR-V cache, before the renderer
/// builds its pipelines. A file from other shader sources, another format or damaged is
/// [`PipelineCacheLoad::Unused`] (a note: the caller writes it anew); only one that exists
/// and cannot be read is an error.
pub fn load_pipeline_cache(
    gpu: &crate::vk::Gpu,
    path: &std::path::Path,
) -> Result<PipelineCacheLoad> {
    crate::vk::pipeline_cache::load(gpu, path, super::shaders::LIBRARY)
}

/// The bytes of a pipeline cache file for [`load_pipeline_cache`]: the SPIR-V this process
/// compiled or loaded and `gpu`'s pipeline cache data. The caller writes them, atomically
/// (`output::write_atomic`).
pub fn pipeline_cache_contents(gpu: &crate::vk::Gpu) -> Result<Vec<u8>> {
    crate::vk::pipeline_cache::contents(gpu, super::shaders::LIBRARY)
}

/// How many shaders this process has compiled: 0 after a pipeline cache file gave every one a
/// run needs.
pub fn shaders_compiled() -> usize {
    crate::vk::shader::compiled()
}

/// What [`load_pipeline_cache`] did.
pub use crate::vk::pipeline_cache::Loaded as PipelineCacheLoad;
