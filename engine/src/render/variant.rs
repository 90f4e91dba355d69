//! Shader variants: everything that changes a shader's declarations, which specialization
//! constants cannot (an interface variable, a binding, an output), as one typed key mapped to
//! its preprocessor defines in one function, [`ShaderVariant::defines`]. No define string is
//! written anywhere else; `tests/tests/interface.rs` checks that every name the shaders test
//! is one of [`DEFINES`] (or an include guard, or a guard's `NO_GUARD_<NAME>`).
use super::RecordChunks;

/// What of a scene changes its pipelines' shaders: how its records are split, and whether it
/// has textures (the define TEXTURED, so that an untextured scene's shaders are as they were).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SceneShape {
    /// The split of its per-triangle records.
    pub chunks: RecordChunks,
    /// Whether an object has an albedo texture.
    pub textured: bool,
}

/// What a renderer's shaders compute besides the technique's image (tests and tools).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Instrumentation {
    /// The fragment stage writes each pixel's sample count K instead of its radiance
    /// (`--k-map` and the adaptive statistics).
    pub sample_count_output: bool,
    /// Each fragment-shader run adds one to a counter (needs fragmentStoresAndAtomics).
    pub count_fragments: bool,
    /// Guards compiled out, by name (`NO_GUARD_<NAME>`: the guard tests, tests/guards.rs).
    pub removed_guards: Vec<String>,
}

/// A shader stage of a pipeline, for the defines it gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StageKind {
    /// The vertex stage.
    Vertex,
    /// The geometry stage (the enlarged triangle).
    Geometry,
    /// The fragment stage.
    Fragment,
    /// A compute pass (the per-triangle set-up, SSAA's downsample, the guard probe).
    Compute,
}

/// One pipeline's shader variant.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct ShaderVariant {
    /// The footprint pipeline's vertex stage: only the position (and the storage stage's
    /// index) leaves it.
    pub footprint_pipeline: bool,
    /// No geometry stage: the vertices carry their triangle's index to the fragment stage.
    pub storage_stage: bool,
    /// The geometry and fragment stages do not declare the enlarged triangle (the fragment
    /// stage does not read it).
    pub lean_interface: bool,
    /// The fragment stage runs per sample (sample-rate shading).
    pub per_sample: bool,
    /// An instanced draw: each instance's object record is read by its instance index (a
    /// texel buffer over the frame's records) instead of the dynamic uniform record.
    pub instanced: bool,
    /// How the scene's per-triangle records are split (one chunk: no define).
    pub record_chunks: Option<RecordChunks>,
    /// The scene has albedo textures: texture coordinates and fetches are compiled in
    /// (include/texture.glsl), the interpolated pipelines' vertices carry UVs.
    pub textured: bool,
    /// TAA's resolve reads a multisampled depth target.
    pub depth_multisampled: bool,
    /// The deferred shading pass reads the candidate walk's visibility samples (`--msaa N`).
    pub visibility_samples: bool,
    /// The wavefront passes' count pass writes the walk pass's workgroups, not the sample
    /// pass's (shaders/wavefront_args.comp; render/wavefront.rs).
    pub walk_groups: bool,
    /// What the renderer adds for measurements and tests.
    pub instrumentation: Instrumentation,
}

/// Every define a shader in `shaders/` may test, besides include guards and `NO_GUARD_*`.
pub const DEFINES: &[&str] = &[
    "FOOTPRINT_PIPELINE",
    "STORAGE_STAGE",
    "LEAN_INTERFACE",
    "PER_SAMPLE",
    "INSTANCED",
    "RECORD_CHUNKS",
    "RECORD_CHUNK_SHIFT",
    "K_MAP",
    "COUNT_FRAGMENTS",
    "TEXTURED",
    // Set by triangle_setup.comp itself before it includes the record's layout.
    "TRIANGLE_DATA_OUTPUT",
    // Set by deferred_shading.comp itself before it includes the footprint shading.
    "DEFERRED",
    // TAA's resolve over a multisampled depth target (`depth_multisampled`).
    "DEPTH_MULTISAMPLED",
    // The deferred candidate walk's visibility samples (`visibility_samples`).
    "VISIBILITY_SAMPLES",
    // The wavefront passes' walk count pass (`walk_groups`).
    "ARGS_WALKS",
];

impl ShaderVariant {
    /// A variant with only the renderer's instrumentation and a scene's shape (the deferred
    /// shading pass and every drawing pipeline start from it).
    pub fn instrumented(instrumentation: &Instrumentation, shape: SceneShape) -> ShaderVariant {
        let chunks = shape.chunks;
        ShaderVariant {
            record_chunks: (chunks.count > 1).then_some(chunks),
            textured: shape.textured,
            instrumentation: instrumentation.clone(),
            ..Default::default()
        }
    }

    /// A compute pass's variant: the renderer's instrumentation only.
    pub fn compute(instrumentation: &Instrumentation) -> ShaderVariant {
        ShaderVariant {
            instrumentation: instrumentation.clone(),
            ..Default::default()
        }
    }

    /// The defines of `stage` (`NAME`, or `NAME=VALUE`), in a fixed order: the one place a
    /// variant becomes strings.
    pub fn defines(&self, stage: StageKind) -> Vec<String> {
        use StageKind::*;
        let mut d: Vec<String> = Vec::new();
        let mut on = |yes: bool, name: &str| {
            if yes {
                d.push(name.to_string());
            }
        };
        // The instrumentation reaches every stage (its names are tested where they matter).
        let i = &self.instrumentation;
        on(i.sample_count_output, "K_MAP");
        on(i.count_fragments, "COUNT_FRAGMENTS");
        d.extend(i.removed_guards.iter().map(|g| format!("NO_GUARD_{g}")));
        if stage == Vertex && self.footprint_pipeline {
            d.push("FOOTPRINT_PIPELINE".into());
        }
        if matches!(stage, Vertex | Fragment) && self.storage_stage {
            d.push("STORAGE_STAGE".into());
        }
        if matches!(stage, Geometry | Fragment) && self.lean_interface {
            d.push("LEAN_INTERFACE".into());
        }
        if stage == Fragment && self.per_sample {
            d.push("PER_SAMPLE".into());
        }
        if stage != Compute && self.instanced {
            d.push("INSTANCED".into());
        }
        // Every stage of a textured scene's pipelines (the compute passes besides the deferred
        // shading pass never get it).
        if self.textured {
            d.push("TEXTURED".into());
        }
        // The records' chunks (include/triangle_data.glsl): a binding each, found by shift.
        if let Some(c) = self.record_chunks.filter(|c| c.count > 1) {
            d.push(format!("RECORD_CHUNKS={}", c.count));
            d.push(format!("RECORD_CHUNK_SHIFT={}", c.shift));
        }
        if stage == Compute && self.depth_multisampled {
            d.push("DEPTH_MULTISAMPLED".into());
        }
        if stage == Compute && self.visibility_samples {
            // The multisampled visibility image's binding (its count is MSAA's constant).
            d.push("VISIBILITY_SAMPLES".into());
        }
        if stage == Compute && self.walk_groups {
            d.push("ARGS_WALKS".into());
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_stage_gets_its_own_defines_and_every_name_is_known() {
        let v = ShaderVariant {
            footprint_pipeline: true,
            storage_stage: true,
            lean_interface: true,
            per_sample: false,
            instanced: true,
            textured: false,
            record_chunks: Some(RecordChunks {
                count: 3,
                shift: 18,
                dispatch_shift: 18,
            }),
            depth_multisampled: true,
            visibility_samples: true,
            walk_groups: true,
            instrumentation: Instrumentation {
                sample_count_output: true,
                count_fragments: false,
                removed_guards: vec!["ZERO_AREA".into()],
            },
        };
        assert_eq!(
            v.defines(StageKind::Vertex),
            [
                "K_MAP",
                "NO_GUARD_ZERO_AREA",
                "FOOTPRINT_PIPELINE",
                "STORAGE_STAGE",
                "INSTANCED",
                "RECORD_CHUNKS=3",
                "RECORD_CHUNK_SHIFT=18"
            ]
        );
        assert_eq!(
            v.defines(StageKind::Fragment),
            [
                "K_MAP",
                "NO_GUARD_ZERO_AREA",
                "STORAGE_STAGE",
                "LEAN_INTERFACE",
                "INSTANCED",
                "RECORD_CHUNKS=3",
                "RECORD_CHUNK_SHIFT=18"
            ]
        );
        // The compute passes' own: after the scene's, only in a compute stage.
        assert_eq!(
            v.defines(StageKind::Compute),
            [
                "K_MAP",
                "NO_GUARD_ZERO_AREA",
                "RECORD_CHUNKS=3",
                "RECORD_CHUNK_SHIFT=18",
                "DEPTH_MULTISAMPLED",
                "VISIBILITY_SAMPLES",
                "ARGS_WALKS"
            ]
        );
        for stage in [
            StageKind::Vertex,
            StageKind::Geometry,
            StageKind::Fragment,
            StageKind::Compute,
        ] {
            for d in v.defines(stage) {
                let name = d.split('=').next().unwrap_or_default();
                assert!(
                    DEFINES.contains(&name) || name.starts_with("NO_GUARD_"),
                    "{name}"
                );
            }
        }
        // The default variant has no define at all.
        assert!(ShaderVariant::default()
            .defines(StageKind::Fragment)
            .is_empty());
    }
}
