//! The subcommands of `anisophong`, a module each (its flags and its run), and what they
//! share: the image flags, the output checks.
pub mod cpu;
pub mod devices;
pub mod profile;
pub mod reference;
pub mod render;
pub mod view;

use std::path::PathBuf;

use anisophong::output::{check_distinct, check_writable, Outputs};
use anisophong::render::{FramePlan, Technique};
use anisophong::scene::input::InputLimits;
use anisophong::{prepare, Frame, Gpu, GpuDesc, Renderer, Scene, ShadingOptions};
use anisophong_samples::{resolve_scene, SceneSource, ShadingArgs, ToneArgs};

#[derive(clap::Args)]
pub struct ImageArgs {
    /// Scene file, or the name of a shipped scene (samples/scenes/NAME.toml).
    scene: String,
    /// Image width (overrides the scene's).
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    width: Option<u32>,
    /// Image height (overrides the scene's).
    #[arg(long, value_parser = anisophong_samples::whole::<u32, 1, 16384>)]
    height: Option<u32>,
    /// Write an sRGB PNG (clamped to [0, 1], after --exposure and --tonemap).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    tone: ToneArgs,
    /// Write the linear radiance as OpenEXR float.
    #[arg(long)]
    exr: Option<PathBuf>,
    /// Write statistics as JSON: the options and what the run measured (render: device,
    /// GPU timings, counters, validation; cpu: the time and, with --edge walk, what the
    /// walks did).
    #[arg(long)]
    stats: Option<PathBuf>,
    #[command(flatten)]
    shading: ShadingArgs,
}

/// The flags of the commands that use the GPU: which device, and the validation layer.
#[derive(clap::Args)]
pub struct DeviceArgs {
    /// Pick the device whose name contains this.
    #[arg(long)]
    device: Option<String>,
    /// Enable the Vulkan validation layer (also ANISOPHONG_VALIDATION=1); an error it
    /// reports makes the command fail (in `view`, any message).
    #[arg(long)]
    validation: bool,
    /// The pipeline cache file (compiled shaders and the driver's pipeline cache, kept between
    /// runs), or `none`; default `$XDG_CACHE_HOME/anisophong/pipelines.bin` (or under
    /// `~/.cache`).
    #[arg(long)]
    pipeline_cache: Option<String>,
}

impl DeviceArgs {
    /// The headless GPU these flags ask for.
    fn gpu(&self) -> anisophong::Result<std::sync::Arc<Gpu>> {
        Gpu::new(&GpuDesc {
            validation: self.validation,
            device: self.device.clone(),
            display: None,
        })
    }

    /// The pipeline cache file these flags name (None: none), checked writable where one was
    /// given (the default's folder is made when it is saved).
    fn pipeline_cache(&self) -> anyhow::Result<Option<PathBuf>> {
        let path = anisophong_samples::pipeline_cache_path(self.pipeline_cache.as_deref());
        if let (Some(p), Some(_)) = (&path, &self.pipeline_cache) {
            check_writable(p)?;
        }
        Ok(path)
    }

    /// Whether the validation layer is on (the flag or the environment).
    fn validation_on(&self) -> bool {
        self.validation
            || std::env::var("ANISOPHONG_VALIDATION").is_ok_and(|v| v == "1" || v == "true")
    }
}

impl ImageArgs {
    /// The shading options and where the scene is, after every output (the image's, the
    /// stats and `more`) has been checked: nothing is loaded or drawn for a run that could not write.
    fn begin(
        &self,
        more: &[(&str, &Option<PathBuf>)],
    ) -> anyhow::Result<(ShadingOptions, SceneSource)> {
        let opts = self.shading.options().map_err(anisophong_samples::usage)?;
        self.tone.transform()?;
        let source = resolve_scene(&self.scene)?;
        let mut outputs = vec![
            ("--out", &self.out),
            ("--exr", &self.exr),
            ("--stats", &self.stats),
        ];
        outputs.extend_from_slice(more);
        check_outputs(&outputs)?;
        Ok((opts, source))
    }

    /// The image size: the flags', else the scene's.
    fn size(&self, scene: &Scene) -> (u32, u32) {
        (
            self.width.unwrap_or(scene.width),
            self.height.unwrap_or(scene.height),
        )
    }

    /// Stage `frame` as the PNG and the EXR asked for.
    fn stage_images(&self, frame: &Frame, outputs: &mut Outputs) -> anyhow::Result<()> {
        if let Some(p) = &self.out {
            outputs.png_with(frame, &self.tone.transform()?, p)?;
        }
        if let Some(p) = &self.exr {
            outputs.exr(frame, p)?;
        }
        Ok(())
    }
}

/// Every output of a command, named by its flag, checked before any work: each writable, and
/// no file named twice.
/// A number of degrees for `--orbit`: finite.
fn finite_degrees(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(d) if d.is_finite() => Ok(d),
        _ => Err(format!("{s} is not a finite number of degrees")),
    }
}

fn check_outputs(outputs: &[(&str, &Option<PathBuf>)]) -> anyhow::Result<()> {
    let given: Vec<(&str, &std::path::Path)> = outputs
        .iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p)))
        .collect();
    for (_, p) in &given {
        check_writable(p)?;
    }
    check_distinct(&given).map_err(anisophong_samples::usage)?;
    Ok(())
}
