//! Shared set-up of the command line and the samples: finding shipped scenes and the shading
//! options every command takes.
pub mod kmap;
pub mod labels;
pub mod measure;
pub mod methods;
pub mod profile;
pub mod viewer;

use std::path::{Path, PathBuf};

use anisophong::{Bary, Edge, EngineError, Footprint, Mode, Normals, Pattern, ShadingOptions};
use clap::Args;

/// Folder of the shipped scenes.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// SCENE is a path to a .toml file, or the name of a shipped scene (`samples/scenes/NAME.toml`).
pub fn resolve_scene(scene: &str) -> Result<PathBuf, EngineError> {
    let p = PathBuf::from(scene);
    if p.exists() {
        return Ok(p);
    }
    let shipped = scenes_dir().join(format!("{scene}.toml"));
    if !scene.contains('/') && !scene.ends_with(".toml") && shipped.exists() {
        return Ok(shipped);
    }
    let names: Vec<String> = std::fs::read_dir(scenes_dir())
        .map(|d| {
            let mut v: Vec<String> = d
                .filter_map(|e| e.ok())
                .filter_map(|e| {
                    e.path()
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                })
                .collect();
            v.sort();
            v
        })
        .unwrap_or_default();
    Err(EngineError::Scene(format!(
        "{scene}: no such scene file, nor a shipped scene (shipped: {})",
        names.join(", ")
    )))
}

/// Fail where the validation layer said anything (a warning or an error): the bench's and
/// the viewer's end-of-run check.
pub fn fail_on_validation_messages(
    counts: &anisophong::vk::instance::ValidationCounts,
) -> anyhow::Result<()> {
    if counts.warnings() + counts.errors() > 0 {
        anyhow::bail!(
            "the validation layer reported {} warning(s) and {} error(s) (see the log)",
            counts.warnings(),
            counts.errors()
        );
    }
    Ok(())
}

/// Shading options shared by `render` and `reference`.
#[derive(Args, Clone, Debug)]
pub struct ShadingArgs {
    /// Shading method.
    #[arg(long, default_value = "phong")]
    pub mode: String,
    /// Normal field for per-pixel modes: linear or quadratic (formula 2). Default: quadratic
    /// for aniso, linear for phong.
    #[arg(long)]
    pub normals: Option<String>,
    /// aniso: footprint samples per pixel K, 1..=64 (default 16), or `auto` (each pixel takes
    /// the K its footprint needs, up to --max-samples); ssaa: the factor s per axis, 1..=8
    /// (default 4).
    #[arg(long)]
    pub samples: Option<String>,
    /// --samples auto: the most samples a pixel may take, 1..=64 (K is a power of two).
    #[arg(long, default_value_t = 64)]
    pub max_samples: u32,
    /// --samples auto: the estimated error allowed per pixel, in radiance units (the
    /// shading's range over the footprint divided by K; default 0.04).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// --samples auto: how K is chosen: estimate (from the centre's data, before any sample;
    /// the default) or two-stage (4 samples, then more where their spread exceeds the
    /// tolerance: 4 + K2 in all, K2 up to --max-samples).
    #[arg(long)]
    pub adaptive: Option<String>,
    /// Edge policy: clip, enlarged, hybrid or walk (a sample outside its triangle walks the
    /// mesh to the triangle its ray meets and is shaded there).
    #[arg(long, default_value = "hybrid")]
    pub edge: String,
    /// --edge walk: the most edge crossings of one sample, 1..=64 (on wavy-grazing at K = 16
    /// no walk needs more than 9, `cpu --edge walk`).
    #[arg(long, default_value_t = 16)]
    pub max_walk: u32,
    /// --edge walk: where a walk ends early (a boundary, the cap, a silhouette no track
    /// passes): enlarged (the start triangle's enlarged field; the default, the one fallback
    /// never worse than hybrid on the shipped real meshes at K = 16 and 64 in `make bench`),
    /// extrapolate (the last triangle's field beyond its edges) or drop (the sample is
    /// rejected).
    #[arg(long, default_value = "enlarged")]
    pub walk_fallback: String,
    /// --edge walk: where a sample's ray passes over a silhouette: crest (the default; the
    /// last triangle facing the eye, at its point nearest the sample: the ray grazes the
    /// surface there) or fallback (--walk-fallback, as before).
    #[arg(long, default_value = "crest")]
    pub walk_silhouette: String,
    /// Coverage antialiasing: colour and depth kept at N samples (1, 2, 4 or 8, as the device
    /// supports), the fragment stage run once per pixel per covering triangle, the samples
    /// averaged (the EXR's alpha is the coverage). For gouraud, phong, aniso and specaa.
    #[arg(long, default_value_t = 1)]
    pub msaa: u32,
    /// With --msaa: limit the footprint's samples to the part of the pixel the fragment
    /// covers (the nearest rasterisation sample in gl_SampleMaskIn): true (default, measured
    /// better in `make bench`) or false (the whole footprint).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub footprint_coverage: bool,
    /// Footprint: jacobian (first-order ellipse) or exact (per-sample back-projection).
    #[arg(long, default_value = "jacobian")]
    pub footprint: String,
    /// Sample pattern: spiral, or rotated (the spiral rotated per pixel).
    #[arg(long, default_value = "spiral")]
    pub pattern: String,
    /// Footprint disk radius in pixels (default 1/sqrt(pi), the disk of the pixel's area).
    #[arg(long)]
    pub radius: Option<f64>,
    /// The footprint pipeline's stage: geometry (a geometry stage emits the enlarged triangle
    /// per vertex) or storage (no geometry stage; the fragment stage reads the per-triangle
    /// record by the index its provoking vertex carries).
    #[arg(long, default_value = "geometry")]
    pub stage: String,
    /// Barycentric form of the inside test: robust (signed) or paper (side lengths).
    #[arg(long, default_value = "robust")]
    pub bary: String,
    /// Epsilon of the inside test.
    #[arg(long)]
    pub bary_eps: Option<f64>,
    /// The longest ratio of the footprint ellipse's axes (default 64); beyond it, at grazing
    /// views, the major axis is shortened. `inf` turns the clamp off.
    #[arg(long)]
    pub max_anisotropy: Option<f64>,
    /// Subdivision depth limit for the pre-pass (0 turns it off).
    #[arg(long, default_value_t = 4)]
    pub max_subdiv: u32,
    /// specaa parameters as a named preset: tk21 (default), filament or godot.
    #[arg(long)]
    pub specaa_preset: Option<String>,
    /// specaa variance scale sigma^2 (overrides the preset).
    #[arg(long)]
    pub specaa_sigma2: Option<f64>,
    /// specaa clamp kappa (overrides the preset).
    #[arg(long)]
    pub specaa_kappa: Option<f64>,
}

impl ShadingArgs {
    pub fn options(&self) -> Result<ShadingOptions, EngineError> {
        let mode: Mode = self.mode.parse()?;
        let mut o = ShadingOptions::new(mode);
        if let Some(n) = &self.normals {
            o.normals = n.parse::<Normals>()?;
        }
        match self.samples.as_deref() {
            Some("auto") => {
                o.adaptive = true;
                o.samples = self.max_samples;
            }
            Some(k) => {
                o.samples = k.parse().map_err(|_| {
                    EngineError::Options(format!("--samples '{k}' is neither a count nor 'auto'"))
                })?;
            }
            None => {}
        }
        if let Some(t) = self.tolerance {
            o.tolerance = t;
        }
        if let Some(a) = &self.adaptive {
            if !o.adaptive {
                return Err(EngineError::Options(format!(
                    "--adaptive {a} chooses how --samples auto picks K; give --samples auto"
                )));
            }
            o.adaptive_mode = a.parse::<anisophong::Adaptive>()?;
        }
        if let Some(m) = self.max_anisotropy {
            o.max_anisotropy = m;
        }
        if let Some(p) = &self.specaa_preset {
            (o.specaa_sigma2, o.specaa_kappa) = anisophong::options::specaa_preset(p)?;
        }
        if let Some(v) = self.specaa_sigma2 {
            o.specaa_sigma2 = v;
        }
        if let Some(v) = self.specaa_kappa {
            o.specaa_kappa = v;
        }
        o.edge = self.edge.parse::<Edge>()?;
        o.max_walk = self.max_walk;
        o.msaa = self.msaa;
        o.footprint_coverage = self.footprint_coverage;
        o.walk_fallback = self.walk_fallback.parse::<anisophong::WalkFallback>()?;
        o.walk_silhouette = self.walk_silhouette.parse::<anisophong::WalkSilhouette>()?;
        o.footprint = self.footprint.parse::<Footprint>()?;
        o.pattern = self.pattern.parse::<Pattern>()?;
        o.bary = self.bary.parse::<Bary>()?;
        o.stage = self.stage.parse::<anisophong::Stage>()?;
        if let Some(r) = self.radius {
            o.radius = r;
        }
        if let Some(e) = self.bary_eps {
            o.bary_eps = e;
        }
        o.max_subdiv = self.max_subdiv;
        o.validate()?;
        Ok(o)
    }
}
