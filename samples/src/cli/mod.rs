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
use anisophong::{prepare, Gpu, GpuDesc, Renderer, Scene};
use anisophong_samples::{resolve_scene, ShadingArgs};

#[derive(clap::Args)]
pub struct ImageArgs {
    /// Scene file, or the name of a shipped scene (samples/scenes/NAME.toml).
    scene: String,
    /// Image width (overrides the scene's).
    #[arg(long)]
    width: Option<u32>,
    /// Image height (overrides the scene's).
    #[arg(long)]
    height: Option<u32>,
    /// Write an sRGB PNG (clamped to [0, 1]).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the linear radiance as OpenEXR float.
    #[arg(long)]
    exr: Option<PathBuf>,
    #[command(flatten)]
    shading: ShadingArgs,
}

fn size(image: &ImageArgs, scene: &Scene) -> (u32, u32) {
    (
        image.width.unwrap_or(scene.width),
        image.height.unwrap_or(scene.height),
    )
}

/// Every output of a command, named by its flag, checked before any work: each writable, and
/// no file named twice.
fn check_outputs(outputs: &[(&str, &Option<PathBuf>)]) -> anyhow::Result<()> {
    let given: Vec<(&str, &std::path::Path)> = outputs
        .iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p)))
        .collect();
    for (_, p) in &given {
        check_writable(p)?;
    }
    check_distinct(&given)?;
    Ok(())
}

fn validation_on(flag: bool) -> bool {
    flag || std::env::var("ANISOPHONG_VALIDATION").is_ok_and(|v| v == "1" || v == "true")
}
