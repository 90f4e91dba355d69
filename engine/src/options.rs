//! Render modes and the method's options. Each option maps to a specialization constant (see
//! shaders/anisotropic.frag) or a push constant; none needs its own shader copy.
use serde::Serialize;

use crate::error::{EngineError, OptionError, Result};

choice!(
    /// The shading method.
    Mode {
        /// Shading at the vertices, colours interpolated.
        Gouraud = "gouraud",
        /// One shading per pixel at its centre, with the interpolated (or quadratic) normal.
        Phong = "phong",
        /// The paper's anisotropic Phong: K samples over the pixel's footprint ellipse.
        Aniso = "aniso",
        /// Render at s x s the size (s = --samples) and box-downsample on the GPU.
        Ssaa = "ssaa",
        /// 4 rasterisation samples, each one shaded (sample-rate shading; Phong, linear
        /// normals): the expensive peer. Coverage antialiasing with one shading per pixel is
        /// `--msaa N` with any pixel-rate mode.
        SampleShading = "sample-shading",
        /// Geometric specular antialiasing: one sample, the lobe widened by the normal's
        /// screen-space variance with its energy kept (Phong, linear or quadratic normals).
        Specaa = "specaa"
    }
);
choice!(
    /// The normal field: linear interpolation, or the quadratic field of formula (2).
    Normals {
        /// Phong's linear interpolation of the vertex normals.
        Linear = "linear",
        /// The quadratic field (2) with midpoint normals.
        Quadratic = "quadratic"
    }
);
choice!(
    /// Where the normal field is defined and where samples are rejected (METHOD.md).
    Edge {
        /// Field (2) on ABC; samples outside ABC rejected.
        Clip = "clip",
        /// The paper literally: field, coordinates and test on the enlarged triangle.
        Enlarged = "enlarged",
        /// Field (2) inside ABC, the enlarged field outside it, rejected outside A'B'C'.
        Hybrid = "hybrid",
        /// A sample outside ABC walks the mesh: across the edge it leaves through, its ray
        /// meets the neighbour's plane, until it lies inside a triangle, shaded with that
        /// triangle's field (2). Where a walk ends early, `--walk-fallback` decides.
        Walk = "walk"
    }
);
choice!(
    /// What a walking sample gets where its walk ends early (a boundary, the step cap, a
    /// neighbour facing away, a ray parallel to a plane, a degenerate neighbour).
    WalkFallback {
        /// The start triangle's enlarged field (the hybrid policy), rejected outside A'B'C'.
        Enlarged = "enlarged",
        /// Field (2) of the last triangle reached, evaluated beyond its edges.
        Extrapolate = "extrapolate",
        /// The sample is rejected.
        Drop = "drop"
    }
);
choice!(
    /// What a walking sample gets where its ray passes over a silhouette (the neighbour faces
    /// away and no track behind the crest reaches a surface that faces the eye).
    WalkSilhouette {
        /// The crest: field (2) of the last triangle that faces the eye, at the point of it
        /// nearest the sample (its coordinates clamped to the triangle), seen along the
        /// sample's own ray. The ray grazes the surface there.
        Crest = "crest",
        /// `--walk-fallback`, as for the other early ends.
        Fallback = "fallback"
    }
);
choice!(
    /// How `--samples auto` chooses a pixel's sample count.
    Adaptive {
        /// From the centre's data before any sample: the normal field's turn over the
        /// footprint and the lobes' range over that cone (method/adaptive.rs).
        Estimate = "estimate",
        /// Four samples first; their spread (the largest channel's max - min) decides how
        /// many more, K2 = the smallest power of two with spread / K2 within the tolerance
        /// (none where K2 <= 4); all the samples are averaged.
        TwoStage = "two-stage"
    }
);
choice!(
    /// How a footprint sample finds its plane point.
    Footprint {
        /// The first-order ellipse: the plane point from the screen-space derivatives (the
        /// Jacobian) at the centre.
        Jacobian = "jacobian",
        /// Each sample back-projected onto the plane along its own ray.
        Exact = "exact"
    }
);
choice!(
    /// Sample placement in the disk.
    Pattern {
        /// A golden-angle (Vogel) spiral.
        Spiral = "spiral",
        /// The spiral rotated per pixel (decorrelates neighbours).
        Rotated = "rotated"
    }
);
choice!(
    /// How a textured scene's albedo is filtered at each fetch (include/texture.glsl).
    TextureFilter {
        /// Anisotropic for a pixel's one fetch (Phong, SSAA, specaa, MSAA, a footprint's
        /// centre alone), trilinear for each of a footprint's K samples, which cover the
        /// footprint's long axis themselves (each fetch filters its own share of it).
        Auto = "auto",
        /// Trilinear: bilinear in the two mip levels around the level of detail, blended.
        Trilinear = "trilinear",
        /// Anisotropic (the device's, up to 16x; trilinear where it has none): several
        /// trilinear taps along the footprint's long axis in texture space.
        Anisotropic = "anisotropic"
    }
);
choice!(
    /// Barycentric form of the inside test (3).
    Bary {
        /// Signed coordinates (a point outside gets a negative one).
        Robust = "robust",
        /// The paper's formula (3) as written, from side lengths.
        Paper = "paper"
    }
);
choice!(
    /// How the footprint pipeline's fragment stage gets its triangle.
    Stage {
        /// A geometry stage emits the enlarged triangle and its normals per vertex (the design
        /// card's path).
        Geometry = "geometry",
        /// No geometry stage: the fragment stage reads the per-triangle record by the index
        /// that the triangle's provoking vertex carries (programmable pulling).
        Storage = "storage"
    }
);

choice!(
    /// Where the shading runs.
    RenderPath {
        /// In the fragment stage of the draw (the design card's pipelines).
        Forward = "forward",
        /// Two passes: a visibility pass that draws every object writing what each pixel
        /// centre sees (object, triangle, depth), then a compute pass over screen tiles that
        /// shades every pixel once with the footprint shading (phong, specaa, aniso).
        Deferred = "deferred"
    }
);
choice!(
    /// How the deferred candidate walk's shading is organised (`--pipeline deferred --edge
    /// walk`, K > 1); the same decisions and the same image either way.
    DeferredPasses {
        /// The wavefront passes with `--samples auto`, the fused pass with a fixed K: on
        /// llvmpipe the faster of the two for each (docs/benchmarks/deferred.md, "Wavefront
        /// passes").
        Auto = "auto",
        /// One invocation per pixel loops over its samples and their walks
        /// (shaders/deferred_shading.comp).
        Fused = "fused",
        /// Wavefront passes over compacted work: per pixel its samples listed, per sample its
        /// candidates tested, per walking sample its walks, then a resolve per pixel
        /// (engine/src/render/wavefront.rs).
        Wavefront = "wavefront"
    }
);

/// The `--msaa` sample counts a device may offer.
pub const MSAA_COUNTS: [u32; 4] = [1, 2, 4, 8];

/// The default `--tolerance` of `--samples auto` (chosen by measurement, BENCHMARKS.md).
pub const DEFAULT_TOLERANCE: f64 = 0.04;

/// Largest walk step cap (`--max-walk`).
pub const MAX_WALK: u32 = 64;

/// Largest supported sample count K.
pub const MAX_SAMPLES: u32 = 64;
/// Largest supersampling factor per axis.
pub const MAX_SSAA: u32 = 8;

/// Temporal antialiasing (`--taa`; render/taa.rs): each frame's camera jittered by a
/// sub-pixel Halton (2, 3) offset, the result blended into a history reprojected by depth and
/// the camera's motion, and where an object moved by its own (render/motion.rs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Taa {
    /// The weight of the current frame in the exponential blend, in (0, 1] (`--taa-alpha`;
    /// default 0.2: over four scenes still, turning and spinning it has the lowest mean error
    /// of the values measured, and beats Phong in every case, where Karis 2014's 0.1 loses
    /// to Phong on two spinning models: docs/benchmarks/taa.md, "TAA's defaults").
    pub alpha: f64,
    /// Clamp the history into the variance box (mean +- gamma sigma in YCoCg) of the current
    /// frame's 3 x 3 neighbourhood (`--taa-clip`; default on). Off: no defence against
    /// ghosting (tests and measurements).
    pub clip: bool,
    /// The box's half-width in standard deviations (Salvi 2016's gamma; default 1).
    pub gamma: f64,
    /// Jitter the camera (`--taa-jitter`; default on). Off: the frames accumulate without
    /// sub-pixel offsets (a static camera then reproduces its history).
    pub jitter: bool,
}

impl Default for Taa {
    fn default() -> Self {
        Taa {
            alpha: 0.2,
            clip: true,
            gamma: 1.0,
            jitter: true,
        }
    }
}

/// Named (sigma2, kappa) presets of geometric specular antialiasing (METHOD.md).
pub fn specaa_preset(name: &str) -> Result<(f64, f64)> {
    match name {
        "tk21" => Ok((1.0 / (2.0 * std::f64::consts::PI), 0.18)),
        "filament" => Ok((2.0 * 0.15, 0.2)),
        "godot" => Ok((0.25, 0.18)),
        _ => Err(EngineError::options(format!(
            "unknown --specaa-preset '{name}'; expected one of: tk21, filament, godot"
        ))),
    }
}

/// Everything that selects how a frame is shaded. Compared as the key of `record`'s TAA
/// history (a change of any option starts it again).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShadingOptions {
    /// The shading method.
    pub mode: Mode,
    /// The normal field: linear (Phong's) or quadratic (2).
    pub normals: Normals,
    /// K (aniso; with `adaptive`, the most samples a pixel may take), or s (ssaa).
    pub samples: u32,
    /// `--samples auto`: each pixel takes the K its footprint needs, a power of two up to
    /// `samples`, chosen from the centre's data (method/adaptive.rs).
    pub adaptive: bool,
    /// `--adaptive`: how `--samples auto` chooses (the estimate, or two stages of samples).
    pub adaptive_mode: Adaptive,
    /// `--tolerance T` of `--samples auto`: the estimated error allowed, in radiance units
    /// (the shading's range over the footprint divided by K).
    pub tolerance: f64,
    /// What a footprint sample outside its pixel's triangle does.
    pub edge: Edge,
    /// How the footprint ellipse is found.
    pub footprint: Footprint,
    /// Where the footprint's samples lie.
    pub pattern: Pattern,
    /// Footprint disk radius in pixels (default 1/sqrt(pi): the disk with the pixel's area).
    pub radius: f64,
    /// The barycentric inside test.
    pub bary: Bary,
    /// The footprint pipeline's stage.
    pub stage: Stage,
    /// `--pipeline`: forward (the draw shades) or deferred (a visibility pass, then a
    /// shading pass over the screen).
    pub pipeline: RenderPath,
    /// Epsilon of the inside test.
    pub bary_eps: f64,
    /// Subdivision depth limit (0 turns the pre-pass off).
    pub max_subdiv: u32,
    /// The longest ratio of the footprint ellipse's axes; beyond it the major axis is
    /// shortened (grazing views). `f64::INFINITY` turns the clamp off. The deferred
    /// candidate walk takes none (its footprint is the screen disk, each sample a ray).
    pub max_anisotropy: f64,
    /// `--msaa N`: colour and depth kept at N samples (1, 2, 4, 8), the fragment stage run
    /// once per pixel per covering triangle, the samples averaged (coverage antialiasing).
    /// With `--pipeline deferred` (the candidate walk only): the visibility pass also draws N
    /// samples per pixel at the standard sample locations, and the triangles they see join the
    /// pixel's candidates (a sub-pixel part that no pixel centre sees).
    pub msaa: u32,
    /// With `--msaa`, whether the footprint's samples are limited to the part of the pixel
    /// the fragment covers (`gl_SampleMaskIn`). On by default: the more accurate of the two
    /// where measured (BENCHMARKS.md).
    pub footprint_coverage: bool,
    /// `--edge walk`: the most edge crossings of one sample, 1..=MAX_WALK.
    pub max_walk: u32,
    /// `--edge walk`: where a walk ends early.
    pub walk_fallback: WalkFallback,
    /// `--edge walk`: where a ray passes over a silhouette.
    pub walk_silhouette: WalkSilhouette,
    /// Geometric specular AA: variance scale sigma^2.
    pub specaa_sigma2: f64,
    /// Geometric specular AA: the clamp kappa of the added roughness.
    pub specaa_kappa: f64,
    /// `--taa`: temporal antialiasing over the frames of a sequence (None: off).
    pub taa: Option<Taa>,
    /// `--texture-filter`: how a textured scene's fetches filter (every mode).
    pub texture_filter: TextureFilter,
    /// `--deferred-passes`: the deferred candidate walk's passes, fused or wavefront.
    pub deferred_passes: DeferredPasses,
}

/// One rule of which options apply: its fields, whether they apply to given options, what
/// they are for and what of the options makes them not apply where the mode alone does not
/// say it (templates of [`OptionError`]).
pub(crate) struct Applicability {
    /// The fields (and `max_samples`, the command line's `--max-samples`).
    pub fields: &'static [&'static str],
    /// Whether they apply.
    pub applies: fn(&ShadingOptions) -> bool,
    /// What they are for.
    pub what: fn(&ShadingOptions) -> String,
    /// What of the options, besides the mode, they do not apply with (or nothing).
    pub with: fn(&ShadingOptions) -> String,
}

/// The modes of the footprint pipeline, as a sentence says them.
const FOOTPRINT_MODES: &str = "aniso, or phong, ssaa and specaa with {normals} quadratic";

/// Which option applies to which mode: the one place of the rules, read by
/// [`ShadingOptions::validate`] (a field that does not apply and is not the mode's default is
/// refused) and by the command line (a flag given for a mode it does not apply to is refused).
pub(crate) const APPLICABILITY: &[Applicability] = &[
    Applicability {
        fields: &["samples"],
        applies: |o| matches!(o.mode, Mode::Aniso | Mode::Ssaa),
        what: |_| "{mode} aniso (K) and ssaa (s)".into(),
        with: |_| String::new(),
    },
    Applicability {
        fields: &["max_samples", "tolerance", "adaptive_mode"],
        applies: |o| o.mode == Mode::Aniso && o.adaptive,
        what: |_| "{mode} aniso with {adaptive|--samples auto}".into(),
        with: |o| match o.mode {
            Mode::Aniso => " and a fixed K".into(),
            _ => String::new(),
        },
    },
    Applicability {
        fields: &[
            "edge",
            "footprint",
            "pattern",
            "radius",
            "bary",
            "bary_eps",
            "max_anisotropy",
            "max_subdiv",
            "stage",
        ],
        applies: |o| o.uses_footprint_pipeline(),
        what: |_| FOOTPRINT_MODES.into(),
        with: |_| String::new(),
    },
    Applicability {
        fields: &["max_walk", "walk_fallback", "walk_silhouette"],
        applies: |o| o.uses_footprint_pipeline() && o.edge == Edge::Walk,
        what: |o| match o.uses_footprint_pipeline() {
            true => "{edge} walk".into(),
            false => format!("{{edge}} walk, in {FOOTPRINT_MODES}"),
        },
        with: |o| match o.uses_footprint_pipeline() {
            true => format!(" and {{edge}} {}", o.edge),
            false => String::new(),
        },
    },
    Applicability {
        fields: &["deferred_passes"],
        applies: |o| o.candidate_walk(),
        what: |_| "{pipeline} deferred with {edge} walk and K above 1".into(),
        with: |o| match o.mode {
            Mode::Aniso => " without the deferred candidate walk".into(),
            _ => String::new(),
        },
    },
    Applicability {
        fields: &["footprint_coverage"],
        applies: |o| o.mode == Mode::Aniso && o.msaa > 1,
        what: |_| "{mode} aniso with {msaa} 2, 4 or 8".into(),
        with: |o| match o.mode {
            Mode::Aniso => " and {msaa} 1".into(),
            _ => String::new(),
        },
    },
    Applicability {
        fields: &["specaa_preset", "specaa_sigma2", "specaa_kappa"],
        applies: |o| o.mode == Mode::Specaa,
        what: |_| "{mode} specaa".into(),
        with: |_| String::new(),
    },
];

impl ShadingOptions {
    /// The defaults of `mode`: every default of every option is here.
    pub fn new(mode: Mode) -> ShadingOptions {
        ShadingOptions {
            mode,
            normals: if mode == Mode::Aniso {
                Normals::Quadratic
            } else {
                Normals::Linear
            },
            samples: match mode {
                Mode::Aniso => 16,
                Mode::Ssaa => 4,
                _ => 1,
            },
            adaptive: false,
            adaptive_mode: Adaptive::Estimate,
            tolerance: DEFAULT_TOLERANCE,
            // Hybrid: the exact field (2) inside the triangle, the enlarged field where the
            // footprint pokes out; it converges where clip does not (BENCHMARKS.md).
            edge: Edge::Hybrid,
            footprint: Footprint::Jacobian,
            pattern: Pattern::Spiral,
            radius: 1.0 / std::f64::consts::PI.sqrt(),
            bary: Bary::Robust,
            stage: Stage::Geometry,
            pipeline: RenderPath::Forward,
            bary_eps: 1e-5,
            max_subdiv: 4,
            max_anisotropy: 64.0,
            msaa: 1,
            footprint_coverage: true,
            max_walk: 16,
            walk_fallback: WalkFallback::Enlarged,
            // The crest: better than the fallback in the pixels the truth covers in part, on
            // every shipped real mesh at K = 2 (the twin, coverage_split; BENCHMARKS.md).
            walk_silhouette: WalkSilhouette::Crest,
            specaa_sigma2: 1.0 / (2.0 * std::f64::consts::PI),
            specaa_kappa: 0.18,
            taa: None,
            // Anisotropic where a pixel fetches once (what a game's renderer sets), trilinear
            // per footprint sample: measured (docs/benchmarks/textures.md, "Textures").
            texture_filter: TextureFilter::Auto,
            deferred_passes: DeferredPasses::Auto,
        }
    }

    /// The mode and the options that pick its shader, as the command line writes them
    /// (`--mode aniso --pipeline deferred --edge walk --samples 16`): how an error names the
    /// render it is about.
    pub fn summary(&self) -> String {
        let mut s = format!("--mode {}", self.mode);
        if self.deferred() {
            s += " --pipeline deferred";
        }
        if self.uses_footprint_pipeline() {
            s += &format!(" --normals {} --edge {}", self.normals, self.edge);
            if self.stage == Stage::Storage {
                s += " --stage storage";
            }
        } else if self.normals != Normals::Linear {
            s += &format!(" --normals {}", self.normals);
        }
        if self.mode == Mode::Aniso || self.mode == Mode::Ssaa {
            if self.adaptive {
                s += &format!(" --samples auto --max-samples {}", self.samples);
            } else {
                s += &format!(" --samples {}", self.samples);
            }
        }
        if self.msaa > 1 {
            s += &format!(" --msaa {}", self.msaa);
        }
        if self.taa.is_some() {
            s += " --taa";
        }
        s
    }

    /// Render-target scale per axis (the supersampling factor for ssaa, else 1).
    pub fn scale(&self) -> u32 {
        if self.mode == Mode::Ssaa {
            self.samples
        } else {
            1
        }
    }

    /// Whether this mode runs the footprint pipeline (geometry stage + anisotropic.frag).
    /// Phong with the quadratic field is that pipeline with one sample at the pixel centre.
    pub fn uses_footprint_pipeline(&self) -> bool {
        self.mode == Mode::Aniso
            || (matches!(self.mode, Mode::Phong | Mode::Ssaa | Mode::Specaa)
                && (self.normals == Normals::Quadratic || self.deferred()))
    }

    /// Whether it shades in the deferred pipeline's shading pass (which runs the footprint
    /// shading for every mode it supports).
    pub fn deferred(&self) -> bool {
        self.pipeline == RenderPath::Deferred
    }

    /// Whether the deferred shading pass runs the candidate walk (`--edge walk`, K > 1: each
    /// footprint sample finds the surface its ray sees); the shader's `EDGE == 3 && SAMPLES > 1`.
    pub(crate) fn candidate_walk(&self) -> bool {
        self.deferred() && self.edge == Edge::Walk && self.effective_samples() > 1
    }

    /// Whether the candidate walk shades in the wavefront passes (`deferred_passes`; auto:
    /// with `--samples auto`).
    pub(crate) fn wavefront_passes(&self) -> bool {
        self.candidate_walk()
            && match self.deferred_passes {
                DeferredPasses::Auto => self.adaptive,
                DeferredPasses::Fused => false,
                DeferredPasses::Wavefront => true,
            }
    }

    /// The sample count the shader runs (1 for Phong).
    pub fn effective_samples(&self) -> u32 {
        if self.mode == Mode::Aniso {
            self.samples
        } else {
            1
        }
    }

    /// Whether the shader evaluates the enlarged triangle's field: the enlarged policy always,
    /// hybrid and walk with the enlarged fallback where samples can leave the triangle (K > 1);
    /// clip, walk with the other fallbacks or deferred, and one sample at the centre, never.
    pub(crate) fn uses_enlarged_field(&self) -> bool {
        self.uses_footprint_pipeline()
            && (self.edge == Edge::Enlarged
                || (self.effective_samples() > 1
                    && (self.edge == Edge::Hybrid
                        || (self.edge == Edge::Walk
                            && self.walk_fallback == WalkFallback::Enlarged
                            // The deferred walk's samples find their surfaces among the
                            // candidates; where a walk ends early it extrapolates.
                            && !self.deferred()))))
    }

    /// Whether the subdivision rule applies. The rule exists for the enlarged field (it splits
    /// triangles whose enlarged normals (5) are more than 90 degrees apart), so it runs only
    /// where that field is evaluated: Phong, SSAA and specaa with the quadratic field, aniso
    /// at K = 1 with hybrid, and clip draw the mesh as loaded.
    pub fn subdivides(&self) -> bool {
        self.uses_enlarged_field() && self.max_subdiv > 0
    }

    /// `Err` where option `field` (a field's name, or `max_samples`, the cap `--max-samples`
    /// sets in `samples` with `--samples auto`) does not apply to these options: the one
    /// place of the rules of which option applies to which mode (`options::APPLICABILITY`).
    /// The sentence is the command line's, each option its flag (`--field-with-dashes`):
    /// `--samples does not apply to --mode phong; it is for --mode aniso (K) and ssaa (s)`
    /// (`with_flags`), or the library's with the fields' names.
    pub fn applies(&self, field: &str) -> std::result::Result<(), OptionError> {
        let Some(rule) = APPLICABILITY.iter().find(|r| r.fields.contains(&field)) else {
            return Ok(());
        };
        if (rule.applies)(self) {
            return Ok(());
        }
        Err(OptionError::new(format!(
            "{{{field}}} does not apply to {{mode}} {}{}; it is for {}",
            self.mode,
            (rule.with)(self),
            (rule.what)(self)
        )))
    }

    /// A field whose value is not the mode's default and does not apply to these options (a
    /// library caller's `samples = 16` on Phong), refused as the command line refuses the flag.
    fn check_applicable(&self) -> Result<()> {
        let d = ShadingOptions::new(self.mode);
        let differs = |field: &str| match field {
            "samples" => self.samples != d.samples,
            "tolerance" => self.tolerance != d.tolerance,
            "adaptive_mode" => self.adaptive_mode != d.adaptive_mode,
            "edge" => self.edge != d.edge,
            "footprint" => self.footprint != d.footprint,
            "pattern" => self.pattern != d.pattern,
            "radius" => self.radius != d.radius,
            "bary" => self.bary != d.bary,
            "bary_eps" => self.bary_eps != d.bary_eps,
            "max_anisotropy" => self.max_anisotropy != d.max_anisotropy,
            "max_subdiv" => self.max_subdiv != d.max_subdiv,
            "stage" => self.stage != d.stage,
            "max_walk" => self.max_walk != d.max_walk,
            "walk_fallback" => self.walk_fallback != d.walk_fallback,
            "walk_silhouette" => self.walk_silhouette != d.walk_silhouette,
            "footprint_coverage" => self.footprint_coverage != d.footprint_coverage,
            "deferred_passes" => self.deferred_passes != d.deferred_passes,
            "specaa_sigma2" => self.specaa_sigma2 != d.specaa_sigma2,
            "specaa_kappa" => self.specaa_kappa != d.specaa_kappa,
            _ => false,
        };
        for rule in APPLICABILITY {
            for field in rule.fields.iter().filter(|f| differs(f)) {
                self.applies(field).map_err(EngineError::Option)?;
            }
        }
        Ok(())
    }

    /// These options with every field that does not apply to them set back to the mode's
    /// default: a viewer switching mode keeps what carries over and drops the rest.
    pub fn without_inapplicable(&self) -> ShadingOptions {
        let d = ShadingOptions::new(self.mode);
        let mut o = self.clone();
        let off = |field: &str| self.applies(field).is_err();
        if off("samples") {
            o.samples = d.samples;
        }
        if off("tolerance") {
            o.tolerance = d.tolerance;
        }
        if off("adaptive_mode") {
            o.adaptive_mode = d.adaptive_mode;
        }
        if off("edge") {
            (o.edge, o.footprint, o.pattern, o.radius) = (d.edge, d.footprint, d.pattern, d.radius);
            (o.bary, o.bary_eps, o.max_anisotropy) = (d.bary, d.bary_eps, d.max_anisotropy);
            (o.max_subdiv, o.stage) = (d.max_subdiv, d.stage);
        }
        if o.applies("max_walk").is_err() {
            (o.max_walk, o.walk_fallback, o.walk_silhouette) =
                (d.max_walk, d.walk_fallback, d.walk_silhouette);
        }
        if off("footprint_coverage") {
            o.footprint_coverage = d.footprint_coverage;
        }
        if off("deferred_passes") {
            o.deferred_passes = d.deferred_passes;
        }
        if off("specaa_sigma2") {
            (o.specaa_sigma2, o.specaa_kappa) = (d.specaa_sigma2, d.specaa_kappa);
        }
        o
    }

    /// Check ranges and combinations (those that need no device).
    pub fn validate(&self) -> Result<()> {
        self.check_combinations()?;
        self.check_values()?;
        self.check_applicable()
    }

    /// The options that do not go together with the mode or with each other.
    fn check_combinations(&self) -> Result<()> {
        if self.mode == Mode::Gouraud && self.normals == Normals::Quadratic {
            return Err(EngineError::option(
                "{normals} quadratic needs a per-pixel mode (phong or aniso); gouraud shades at \
                 the vertices",
            ));
        }
        if self.stage == Stage::Storage && !self.uses_footprint_pipeline() {
            return Err(EngineError::option(format!(
                "{{stage}} storage applies to the footprint pipeline (aniso, or phong, ssaa and \
                 specaa with {{normals}} quadratic), not to {{mode}} {} with {} normals",
                self.mode, self.normals
            )));
        }
        if self.deferred() && !matches!(self.mode, Mode::Phong | Mode::Specaa | Mode::Aniso) {
            return Err(EngineError::option(format!(
                "{{pipeline}} deferred shades phong, specaa and aniso, not {{mode}} {}",
                self.mode
            )));
        }
        if self.deferred() && self.msaa > 1 && !self.candidate_walk() {
            return Err(EngineError::option(format!(
                "{{pipeline}} deferred takes {{msaa}} {} visibility samples for the candidate walk \
                 only ({{edge}} walk, {{samples}} above 1): elsewhere it shades the pixel \
                 centre's triangle",
                self.msaa
            )));
        }
        if !MSAA_COUNTS.contains(&self.msaa) {
            return Err(EngineError::option(format!(
                "{{msaa}} {} is not a sample count; it must be 1, 2, 4 or 8",
                self.msaa
            )));
        }
        if self.msaa > 1 && matches!(self.mode, Mode::Ssaa | Mode::SampleShading) {
            return Err(EngineError::option(format!(
                "{{msaa}} applies to the pixel-rate modes (gouraud, phong, aniso, specaa), not to \
                 {{mode}} {}, which has its own samples",
                self.mode
            )));
        }
        if self.mode == Mode::SampleShading && self.normals == Normals::Quadratic {
            return Err(EngineError::option(format!(
                "{{mode}} {} supports linear normals only",
                self.mode
            )));
        }
        Ok(())
    }

    /// Each value within its range (and the two combinations that read the values).
    fn check_values(&self) -> Result<()> {
        if self.mode == Mode::Ssaa && !(1..=MAX_SSAA).contains(&self.samples) {
            return Err(EngineError::option(format!(
                "{{samples}} {} is out of range for ssaa; the factor s must be from 1 to \
                 {MAX_SSAA}",
                self.samples
            )));
        }
        for (name, v) in [
            ("specaa_sigma2", self.specaa_sigma2),
            ("specaa_kappa", self.specaa_kappa),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EngineError::option(format!(
                    "{{{name}}} {v} must be a finite number >= 0"
                )));
            }
        }
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            // With --samples auto the count is the cap --max-samples gave.
            return Err(EngineError::option(if self.adaptive {
                format!(
                    "{{samples|--max-samples}} {} is out of range; with {{adaptive|--samples \
                     auto}} it must be from 1 to {MAX_SAMPLES}",
                    self.samples
                )
            } else {
                format!(
                    "{{samples}} {} is out of range; K must be from 1 to {MAX_SAMPLES}",
                    self.samples
                )
            }));
        }
        if !(self.radius.is_finite() && self.radius > 0.0 && self.radius <= 64.0) {
            return Err(EngineError::option(format!(
                "{{radius}} {} is out of range; it must be in (0, 64] pixels",
                self.radius
            )));
        }
        if !(self.bary_eps.is_finite() && (0.0..0.5).contains(&self.bary_eps)) {
            return Err(EngineError::option(format!(
                "{{bary_eps}} {} is out of range; it must be in [0, 0.5)",
                self.bary_eps
            )));
        }
        if self.max_anisotropy.is_nan() || self.max_anisotropy < 1.0 {
            return Err(EngineError::option(format!(
                "{{max_anisotropy}} {} is out of range; it must be at least 1",
                self.max_anisotropy
            )));
        }
        if self.edge == Edge::Walk && self.bary == Bary::Paper {
            return Err(EngineError::option(
                "{edge} walk needs {bary} robust: a walk crosses the edge of the most negative \
                 signed coordinate, and the paper's side-length coordinates are unsigned",
            ));
        }
        if self.adaptive && self.mode != Mode::Aniso {
            return Err(EngineError::option(format!(
                "{{adaptive|--samples auto}} applies to {{mode}} aniso, not to {{mode}} {}",
                self.mode
            )));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(EngineError::option(format!(
                "{{tolerance}} {} must be a finite number > 0 (radiance units)",
                self.tolerance
            )));
        }
        if !(1..=MAX_WALK).contains(&self.max_walk) {
            return Err(EngineError::option(format!(
                "{{max_walk}} {} is out of range; a walk takes 1 to {MAX_WALK} edge crossings",
                self.max_walk
            )));
        }
        if let Some(taa) = self.taa {
            if !(taa.alpha.is_finite() && taa.alpha > 0.0 && taa.alpha <= 1.0) {
                return Err(EngineError::option(format!(
                    "{{taa.alpha|--taa-alpha}} {} is out of range; the current frame's weight \
                     must be in (0, 1]",
                    taa.alpha
                )));
            }
            if !(taa.gamma.is_finite() && taa.gamma >= 0.0) {
                return Err(EngineError::option(format!(
                    "{{taa.gamma|--taa-gamma}} {} must be a finite number >= 0 (standard \
                     deviations)",
                    taa.gamma
                )));
            }
        }
        if self.max_subdiv > 8 {
            return Err(EngineError::option(format!(
                "{{max_subdiv}} {} is out of range; at most 8 (each level can multiply the \
                 triangle count by 4)",
                self.max_subdiv
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(o: &ShadingOptions) -> OptionError {
        match o.validate() {
            Err(EngineError::Option(e)) => e,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_library_callers_inapplicable_option_is_refused_in_the_command_lines_sentence() {
        // Phong with samples = 16: what `--mode phong --samples 16` is refused with.
        let mut phong = ShadingOptions::new(Mode::Phong);
        phong.samples = 16;
        let e = refusal(&phong);
        assert_eq!(
            e.with_flags(),
            "--samples does not apply to --mode phong; it is for --mode aniso (K) and ssaa (s)"
        );
        assert!(e
            .library()
            .starts_with("ShadingOptions::samples does not apply"));
        // Walking on Phong's interpolated pipeline, a walk's cap without walking, specaa's
        // terms elsewhere.
        let mut walk = ShadingOptions::new(Mode::Phong);
        walk.edge = Edge::Walk;
        assert!(refusal(&walk)
            .with_flags()
            .starts_with("--edge does not apply to --mode phong"));
        let mut cap = ShadingOptions::new(Mode::Aniso);
        cap.max_walk = 8;
        assert_eq!(
            refusal(&cap).with_flags(),
            "--max-walk does not apply to --mode aniso and --edge hybrid; it is for --edge walk"
        );
        let mut kappa = ShadingOptions::new(Mode::Phong);
        kappa.specaa_kappa = 0.5;
        assert!(refusal(&kappa)
            .with_flags()
            .contains("it is for --mode specaa"));
        // The mode's defaults, and options that apply, are accepted; a mode switch drops what
        // does not carry over.
        for mode in Mode::ALL {
            ShadingOptions::new(*mode).validate().unwrap();
        }
        let mut aniso = ShadingOptions::new(Mode::Aniso);
        (aniso.edge, aniso.max_walk, aniso.samples) = (Edge::Walk, 8, 4);
        aniso.validate().unwrap();
        let mut switched = aniso.clone();
        (switched.mode, switched.normals) = (Mode::Phong, Normals::Linear);
        let switched = switched.without_inapplicable();
        switched.validate().unwrap();
        assert_eq!(
            (switched.edge, switched.max_walk, switched.samples),
            (Edge::Hybrid, 16, 1)
        );
    }
}
