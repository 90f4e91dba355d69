//! GLSL shaders from `shaders/`, compiled at run time by shaderc.
//!
//! Run-time compilation (rather than build-time) keeps one source of truth that is also what
//! the library ships: the sources are embedded in the binary, `#include` resolves against the
//! same embedded table, and compile errors name the file and line. A compile costs ~0.1 s per
//! pipeline on lavapipe, paid once per `Renderer` thanks to its module cache.
use std::sync::Arc;

use ash::vk;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// Every shader source, keyed by its path under `shaders/`.
pub const SOURCES: &[(&str, &str)] = &[
    ("mesh.vert", include_str!("../../../shaders/mesh.vert")),
    (
        "interpolated.frag",
        include_str!("../../../shaders/interpolated.frag"),
    ),
    (
        "enlarged_triangle.geom",
        include_str!("../../../shaders/enlarged_triangle.geom"),
    ),
    (
        "anisotropic.frag",
        include_str!("../../../shaders/anisotropic.frag"),
    ),
    (
        "downsample.comp",
        include_str!("../../../shaders/downsample.comp"),
    ),
    (
        "guard_probe.comp",
        include_str!("../../../shaders/guard_probe.comp"),
    ),
    (
        "include/frame.glsl",
        include_str!("../../../shaders/include/frame.glsl"),
    ),
    (
        "include/shading.glsl",
        include_str!("../../../shaders/include/shading.glsl"),
    ),
    (
        "include/specaa.glsl",
        include_str!("../../../shaders/include/specaa.glsl"),
    ),
    (
        "include/normal_field.glsl",
        include_str!("../../../shaders/include/normal_field.glsl"),
    ),
    (
        "include/barycentric.glsl",
        include_str!("../../../shaders/include/barycentric.glsl"),
    ),
    (
        "include/footprint.glsl",
        include_str!("../../../shaders/include/footprint.glsl"),
    ),
    (
        "include/sample_pattern.glsl",
        include_str!("../../../shaders/include/sample_pattern.glsl"),
    ),
];

fn source(name: &str) -> Option<&'static str> {
    SOURCES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

type SpirvCache = std::sync::Mutex<std::collections::HashMap<(String, Vec<String>), Vec<u32>>>;

/// SPIR-V of every (shader, defines) compiled in this process: the sources are embedded, so a
/// result never goes stale, and repeated renders (benchmarks, sequences) skip shaderc.
fn spirv_cache() -> &'static SpirvCache {
    static CACHE: std::sync::OnceLock<SpirvCache> = std::sync::OnceLock::new();
    CACHE.get_or_init(Default::default)
}

/// Compile one embedded shader to SPIR-V words, with `defines` as `#define NAME 1` (cached),
/// plus the guards a test removed (`vk::fault::remove_guards`, feature `fault-injection`).
pub fn compile(name: &str, defines: &[&str]) -> Result<Vec<u32>> {
    let mut all: Vec<String> = defines.iter().map(|d| d.to_string()).collect();
    all.extend(super::fault::removed_guards());
    let defines: Vec<&str> = all.iter().map(String::as_str).collect();
    let defines = defines.as_slice();
    let key = (name.to_string(), all.clone());
    if let Some(words) = spirv_cache()
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .get(&key)
    {
        return Ok(words.clone());
    }
    let words = compile_uncached(name, defines)?;
    spirv_cache()
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .insert(key, words.clone());
    Ok(words)
}

fn compile_uncached(name: &str, defines: &[&str]) -> Result<Vec<u32>> {
    let text = source(name)
        .ok_or_else(|| EngineError::Shader(format!("{name}: no such shader source")))?;
    let kind = match name.rsplit('.').next() {
        Some("vert") => shaderc::ShaderKind::Vertex,
        Some("geom") => shaderc::ShaderKind::Geometry,
        Some("frag") => shaderc::ShaderKind::Fragment,
        Some("comp") => shaderc::ShaderKind::Compute,
        _ => return Err(EngineError::Shader(format!("{name}: unknown shader stage"))),
    };
    let compiler = shaderc::Compiler::new()
        .map_err(|e| EngineError::Shader(format!("shaderc could not be initialised: {e}")))?;
    let mut options = shaderc::CompileOptions::new()
        .map_err(|e| EngineError::Shader(format!("shaderc options could not be created: {e}")))?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    options.set_generate_debug_info();
    for d in defines {
        options.add_macro_definition(d, Some("1"));
    }
    options.set_include_callback(|requested, _ty, _from, _depth| {
        let path = format!("include/{}", requested.trim_start_matches("include/"));
        source(&path)
            .map(|content| shaderc::ResolvedInclude {
                resolved_name: path.clone(),
                content: content.to_string(),
            })
            .ok_or_else(|| format!("cannot find include '{requested}'"))
    });
    let artifact = compiler
        .compile_into_spirv(text, kind, name, "main", Some(&options))
        .map_err(|e| EngineError::Shader(format!("shaders/{e}")))?;
    Ok(artifact.as_binary().to_vec())
}

/// A shader module that destroys itself.
pub struct ShaderModule {
    pub raw: vk::ShaderModule,
    gpu: Arc<Gpu>,
}

impl ShaderModule {
    pub fn new(gpu: &Arc<Gpu>, name: &str, defines: &[&str]) -> Result<ShaderModule> {
        let words = compile(name, defines)?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by shaderc for Vulkan 1.3.
        let raw = unsafe { gpu.device.create_shader_module(&info, None) }
            .map_err(EngineError::vk("vkCreateShaderModule"))?;
        gpu.set_name(raw, name);
        Ok(ShaderModule {
            raw,
            gpu: gpu.clone(),
        })
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        // SAFETY: pipelines built from the module keep no reference to it.
        unsafe { self.gpu.device.destroy_shader_module(self.raw, None) };
    }
}
