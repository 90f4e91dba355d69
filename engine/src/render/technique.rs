//! A shading technique: the options validated once and turned into what the GPU needs, typed:
//! which pipeline (and its specialization constants), the push constants, the render-target
//! scale and sample count. Its pipeline description is the key of the renderer's cache.
use ash::vk;

use super::interface::{
    codes, FootprintConstants, GeometryConstants, InterpolatedConstants, InterpolatedMode,
    PushConstants, SpecConstants, VertexConstants,
};
use super::shaders::LIBRARY;
use super::variant::SceneShape;
use super::variant::{Instrumentation, ShaderVariant, StageKind};
use super::wavefront::WavefrontSize;
use crate::error::Result;
use crate::options::{Edge, Mode, Normals, ShadingOptions, Stage};
use crate::vk::pipeline::{PipelineDesc, StageDesc};

/// The pipeline a technique draws with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pipeline {
    /// mesh.vert + interpolated.frag: Gouraud, Phong with linear normals, specaa (linear),
    /// sample-shading (per sample).
    Interpolated {
        /// What interpolated.frag shades.
        mode: InterpolatedMode,
        /// Sample-rate shading (sample-shading mode).
        per_sample: bool,
    },
    /// mesh.vert + enlarged_triangle.geom + anisotropic.frag (`Stage::Geometry`), or
    /// mesh.vert + anisotropic.frag reading the per-triangle record by the index its
    /// provoking vertex carries (`Stage::Storage`, render::provoking): the method, and Phong, SSAA and specaa with the quadratic field
    /// (one sample at the centre).
    Footprint(FootprintConstants, Stage),
}

/// A validated shading technique.
#[derive(Clone, Debug)]
pub struct Technique {
    options: ShadingOptions,
    /// The pipeline it draws with.
    pub(crate) pipeline: Pipeline,
    /// The push constants of every draw (the object index is set per draw).
    pub(crate) push: PushConstants,
    /// Render-target scale per axis (SSAA's factor, else 1).
    pub(crate) scale: u32,
    /// Rasterisation samples of its own targets (`--msaa N`; 4 for sample-shading; 1 for the
    /// deferred pipeline, whose visibility pass sees the pixel centres).
    pub(crate) samples: vk::SampleCountFlags,
    /// The deferred pipeline (`--pipeline deferred`): `pipeline` is the footprint shading's
    /// (its constants; the storage stage's stream), drawn by the visibility pass and shaded
    /// by the shading pass ([`Technique::shading_pass`]).
    pub(crate) deferred: bool,
    /// The deferred candidate walk's visibility samples (`--msaa N`: a second, multisampled
    /// visibility pass whose samples' triangles join the candidates; 1: none).
    pub(crate) visibility_samples: vk::SampleCountFlags,
}

/// The visibility pass's colour attachment: per pixel the object record + 1 (0: none), the
/// triangle, the depth's bits and 0 (shaders/visibility.frag).
pub const VISIBILITY_FORMAT: vk::Format = vk::Format::R32G32B32A32_UINT;

impl Technique {
    /// Validate `o` (the one place it is validated for rendering) and derive the technique.
    pub fn new(o: &ShadingOptions) -> Result<Technique> {
        o.validate()?;
        let pipeline = if o.uses_footprint_pipeline() {
            Pipeline::Footprint(
                FootprintConstants {
                    samples: o.effective_samples(),
                    normals: codes::normals(o.normals),
                    edge: codes::edge(o.edge),
                    footprint: codes::footprint(o.footprint),
                    pattern: codes::pattern(o.pattern),
                    bary: codes::bary(o.bary),
                    specaa: (o.mode == Mode::Specaa) as u32,
                    max_walk: if o.edge == Edge::Walk { o.max_walk } else { 0 },
                    walk_fallback: if o.edge == Edge::Walk {
                        codes::walk_fallback(o.walk_fallback)
                    } else {
                        0
                    },
                    walk_silhouette: if o.edge == Edge::Walk {
                        codes::walk_silhouette(o.walk_silhouette)
                    } else {
                        0
                    },
                    msaa: o.msaa,
                    coverage: (o.footprint_coverage && o.msaa > 1) as u32,
                    adaptive: if o.adaptive && o.mode == Mode::Aniso {
                        codes::adaptive(o.adaptive_mode)
                    } else {
                        0
                    },
                    texture_filter: codes::texture_filter(o.texture_filter),
                },
                // The deferred visibility pass draws the storage stage's stream: its
                // vertices carry their triangle's index.
                if o.deferred() {
                    Stage::Storage
                } else {
                    o.stage
                },
            )
        } else {
            Pipeline::Interpolated {
                mode: match o.mode {
                    Mode::Gouraud => InterpolatedMode::Gouraud,
                    Mode::Specaa => InterpolatedMode::Specaa,
                    _ => InterpolatedMode::Phong,
                },
                per_sample: o.mode == Mode::SampleShading,
            }
        };
        Ok(Technique {
            options: o.clone(),
            pipeline,
            push: PushConstants {
                object: 0,
                radius: o.radius as f32,
                bary_eps: o.bary_eps as f32,
                specaa_sigma2: o.specaa_sigma2 as f32,
                specaa_kappa: o.specaa_kappa as f32,
                max_anisotropy: o.max_anisotropy as f32,
                first_triangle: 0,
                tolerance: o.tolerance as f32,
            },
            scale: o.scale(),
            samples: if o.mode == Mode::SampleShading {
                vk::SampleCountFlags::TYPE_4
            } else if o.deferred() {
                vk::SampleCountFlags::TYPE_1
            } else {
                vk::SampleCountFlags::from_raw(o.msaa)
            },
            deferred: o.deferred(),
            visibility_samples: if o.deferred() {
                vk::SampleCountFlags::from_raw(o.msaa)
            } else {
                vk::SampleCountFlags::TYPE_1
            },
        })
    }

    /// The sizes of the deferred candidate walk's wavefront passes (render/wavefront.rs), where
    /// this technique shades with them (`ShadingOptions::deferred_passes`). None: the fused
    /// shading pass (deferred_shading.comp) or a forward technique.
    pub(crate) fn wavefront(&self) -> Option<WavefrontSize> {
        let Pipeline::Footprint(c, _) = self.pipeline else {
            return None;
        };
        self.options.wavefront_passes().then(|| WavefrontSize {
            samples: c.samples,
            // candidates.glsl's MAX_CANDIDATES: the 3 x 3 centres and the pixel's visibility
            // samples.
            candidates: 9 + if c.msaa > 1 { c.msaa } else { 0 },
            max_rows: None,
            max_samples: None,
        })
    }

    /// Whether it shades the deferred candidate walk in the wavefront passes
    /// (`ShadingOptions::deferred_passes`; render/wavefront.rs).
    pub fn shades_in_wavefront_passes(&self) -> bool {
        self.wavefront().is_some()
    }

    /// The wavefront passes' descriptions (render/wavefront.rs, `SHADERS`; None where the
    /// technique has none): the shading pass's constants and defines, each with its own.
    pub(crate) fn wavefront_passes(
        &self,
        instrumentation: &Instrumentation,
        shape: SceneShape,
    ) -> Option<Vec<StageDesc>> {
        self.wavefront()?;
        let constants = self.footprint_constants()?.specialization();
        let stages = super::wavefront::SHADERS.iter().map(|&(shader, walk_groups)| {
            let variant = ShaderVariant {
                walk_groups,
                ..self.shading_variant(instrumentation, shape)
            };
            StageDesc {
                shader,
                constants: constants.clone(),
                defines: variant.defines(StageKind::Compute),
            }
        });
        Some(stages.collect())
    }

    /// The deferred passes' variant: the renderer's instrumentation, the scene's split of its
    /// records, the visibility samples where there are any.
    fn shading_variant(&self, instrumentation: &Instrumentation, shape: SceneShape) -> ShaderVariant {
        ShaderVariant {
            visibility_samples: self.visibility_samples != vk::SampleCountFlags::TYPE_1,
            ..ShaderVariant::instrumented(instrumentation, shape)
        }
    }

    /// The footprint pipeline's constants (None: the interpolated pipeline).
    fn footprint_constants(&self) -> Option<FootprintConstants> {
        match self.pipeline {
            Pipeline::Footprint(c, _) => Some(c),
            Pipeline::Interpolated { .. } => None,
        }
    }

    /// The deferred shading pass's description (None for a forward technique), with the
    /// renderer's instrumentation and the scene's split of its records.
    pub(crate) fn shading_pass(
        &self,
        instrumentation: &Instrumentation,
        shape: SceneShape,
    ) -> Option<StageDesc> {
        let c = self.footprint_constants()?;
        self.deferred.then(|| StageDesc {
            shader: "deferred_shading.comp",
            constants: c.specialization(),
            defines: self.shading_variant(instrumentation, shape).defines(StageKind::Compute),
        })
    }

    /// The samples of the target a caller gives [`Renderer::record`](super::Renderer::record):
    /// the technique's, or 1 with TAA, which draws into images of its own (at the technique's
    /// samples) and blits its history into the caller's image.
    pub fn target_samples(&self) -> vk::SampleCountFlags {
        match self.options.taa {
            Some(_) => vk::SampleCountFlags::TYPE_1,
            None => self.samples,
        }
    }

    /// The options it was made from.
    pub fn options(&self) -> &ShadingOptions {
        &self.options
    }

    /// Its mode.
    pub fn mode(&self) -> Mode {
        self.options.mode
    }

    /// Whether it runs the geometry stage.
    pub fn uses_geometry_stage(&self) -> bool {
        matches!(self.pipeline, Pipeline::Footprint(_, Stage::Geometry))
    }

    /// Whether it runs the footprint pipeline (either stage).
    pub fn uses_footprint_pipeline(&self) -> bool {
        matches!(self.pipeline, Pipeline::Footprint(..))
    }

    /// Components per vertex between the geometry and fragment stages (None: no geometry
    /// stage): the enlarged triangle only where the fragment stage reads it.
    pub fn geometry_stage_components(&self) -> Option<u32> {
        match self.pipeline {
            Pipeline::Footprint(c, Stage::Geometry) => Some(if c.reads_enlarged_field() {
                super::interface::GEOMETRY_STAGE_COMPONENTS
            } else {
                super::interface::GEOMETRY_STAGE_COMPONENTS_LEAN
            }),
            _ => None,
        }
    }

    /// Whether it shades every sample (the sample-shading peer).
    pub(crate) fn sample_shading(&self) -> bool {
        matches!(
            self.pipeline,
            Pipeline::Interpolated {
                per_sample: true,
                ..
            }
        )
    }

    /// Its shader variant (what changes the shaders' declarations), given the renderer's
    /// instrumentation, the scene's split of its records and whether the draw is instanced.
    pub(crate) fn variant(
        &self,
        instrumentation: &Instrumentation,
        shape: SceneShape,
        instanced: bool,
    ) -> ShaderVariant {
        let mut v = ShaderVariant::instrumented(instrumentation, shape);
        v.instanced = instanced;
        match self.pipeline {
            Pipeline::Footprint(c, stage) => {
                v.footprint_pipeline = true;
                v.storage_stage = stage == Stage::Storage;
                // Not only unwritten but undeclared: a specialization constant cannot remove
                // an interface variable, and llvmpipe sizes the geometry stage's vertices and
                // the rasteriser's set-up by the declared interface (measured in
                // docs/benchmarks/stages.md, "The interface trimmed").
                v.lean_interface = stage == Stage::Geometry && !c.reads_enlarged_field();
            }
            Pipeline::Interpolated { per_sample, .. } => v.per_sample = per_sample,
        }
        v
    }

    /// The pipeline description for colour and depth formats and a sample count, with the
    /// renderer's instrumentation, the scene's split of its records and whether its draws
    /// are instanced.
    pub(crate) fn pipeline_desc(
        &self,
        formats: (vk::Format, vk::Format),
        samples: vk::SampleCountFlags,
        instrumentation: &Instrumentation,
        (shape, instanced): (SceneShape, bool),
    ) -> PipelineDesc {
        let variant = self.variant(instrumentation, shape, instanced);
        let stage = |shader: &'static str, constants, kind| {
            let mut s = StageDesc::new(shader, constants);
            s.defines = variant.defines(kind);
            s
        };
        let (name, vertex, geometry, fragment) = match self.pipeline {
            Pipeline::Footprint(c, pipeline_stage) => {
                let fragment = stage(
                    FootprintConstants::SHADER,
                    c.specialization(),
                    StageKind::Fragment,
                );
                let vertex = stage(
                    VertexConstants::SHADER,
                    VertexConstants { gouraud: 0 }.specialization(),
                    StageKind::Vertex,
                );
                let geometry = (pipeline_stage == Stage::Geometry).then(|| {
                    stage(
                        GeometryConstants::SHADER,
                        GeometryConstants {
                            enlarged: c.reads_enlarged_field() as u32,
                        }
                        .specialization(),
                        StageKind::Geometry,
                    )
                });
                (
                    format!(
                        "{} footprint pipeline ({pipeline_stage} stage)",
                        self.options.mode
                    ),
                    vertex,
                    geometry,
                    fragment,
                )
            }
            Pipeline::Interpolated { mode, .. } => {
                let fragment = stage(
                    InterpolatedConstants::SHADER,
                    InterpolatedConstants {
                        mode: mode as u32,
                        texture_filter: codes::texture_filter(self.options.texture_filter),
                    }
                    .specialization(),
                    StageKind::Fragment,
                );
                (
                    format!("{} pipeline", self.options.mode),
                    stage(
                        VertexConstants::SHADER,
                        VertexConstants {
                            gouraud: (mode == InterpolatedMode::Gouraud) as u32,
                        }
                        .specialization(),
                        StageKind::Vertex,
                    ),
                    None,
                    fragment,
                )
            }
        };
        let name = if instanced {
            format!("{name}, instanced")
        } else {
            name
        };
        // The deferred visibility pass: the footprint pipeline's vertices (the storage
        // stage's, instanced) and a fragment stage that writes what the pixel sees.
        let (name, fragment, color_format) = if self.deferred {
            (
                format!("{} visibility pass", self.options.mode),
                stage("visibility.frag", Default::default(), StageKind::Fragment),
                VISIBILITY_FORMAT,
            )
        } else {
            (name, fragment, formats.0)
        };
        PipelineDesc {
            name,
            library: LIBRARY,
            vertex,
            geometry,
            fragment,
            color_format,
            depth_format: formats.1,
            samples,
            sample_shading: self.sample_shading(),
            push_size: std::mem::size_of::<PushConstants>() as u32,
            triangle_attribute: self.pulls_triangle_index(),
            normal_attribute: !self.uses_footprint_pipeline(),
            uv_attribute: self.reads_vertex_uvs(shape.textured),
        }
    }

    /// Whether its vertex stage reads per-vertex texture coordinates (vertex buffer binding 1)
    /// on a scene that is `textured` or not: the interpolated pipelines'; the footprint
    /// pipeline and the deferred shading pass read them per triangle at each sample.
    pub(crate) fn reads_vertex_uvs(&self, textured: bool) -> bool {
        textured && !self.uses_footprint_pipeline()
    }

    /// Whether it draws the storage stage's stream (render::provoking), whose vertices carry
    /// the index of the triangle they start: the storage stage, which has no geometry stage
    /// to pass the index on.
    pub(crate) fn pulls_triangle_index(&self) -> bool {
        matches!(self.pipeline, Pipeline::Footprint(_, Stage::Storage))
    }

    /// The normals it shades with.
    pub fn normals(&self) -> Normals {
        self.options.normals
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::WalkFallback;

    fn components(f: impl Fn(&mut ShadingOptions)) -> Option<u32> {
        let mut o = ShadingOptions::new(Mode::Aniso);
        f(&mut o);
        Technique::new(&o).unwrap().geometry_stage_components()
    }

    #[test]
    fn the_geometry_stage_emits_the_enlarged_triangle_only_where_it_is_read() {
        use super::super::interface::{GEOMETRY_STAGE_COMPONENTS, GEOMETRY_STAGE_COMPONENTS_LEAN};
        let (full, lean) = (
            Some(GEOMETRY_STAGE_COMPONENTS),
            Some(GEOMETRY_STAGE_COMPONENTS_LEAN),
        );
        // Hybrid reads it only where samples can leave ABC.
        assert_eq!(components(|o| o.samples = 1), lean);
        assert_eq!(components(|o| o.samples = 16), full);
        // The enlarged policy reads it even at the centre.
        assert_eq!(
            components(|o| (o.samples, o.edge) = (1, Edge::Enlarged)),
            full
        );
        assert_eq!(components(|o| (o.samples, o.edge) = (16, Edge::Clip)), lean);
        // Walking reads it only for its enlarged fallback.
        for (fallback, want) in [
            (WalkFallback::Drop, lean),
            (WalkFallback::Extrapolate, lean),
            (WalkFallback::Enlarged, full),
        ] {
            assert_eq!(
                components(|o| (o.edge, o.walk_fallback) = (Edge::Walk, fallback)),
                want,
                "{fallback}"
            );
        }
        // No geometry stage at all.
        assert_eq!(components(|o| o.stage = Stage::Storage), None);
    }
}
