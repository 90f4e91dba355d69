//! GLSL shaders compiled at run time by shaderc, from a library of embedded sources that the
//! caller passes (the renderer's is `render::shaders::LIBRARY`).
//!
//! Run-time compilation (rather than build-time) keeps one source of truth that is also what
//! the library ships: the sources are embedded in the binary, `#include` resolves against the
//! same embedded table, and compile errors name the file and line. A compile costs ~0.1 s per
//! shader on lavapipe, paid once per process (SPIR-V cache), or once for as long as a pipeline
//! cache file keeps it (vk/pipeline_cache.rs), and once per renderer (its pipelines).
use std::sync::Arc;

use ash::vk;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// A set of embedded GLSL sources by name (file names relative to the shader folder, such as
/// `include/frame.glsl`); `#include` resolves against the same set.
pub type ShaderLibrary = &'static [(&'static str, &'static str)];

fn source(library: ShaderLibrary, name: &str) -> Option<&'static str> {
    library.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// One compiled shader: (its name, its defines) and its SPIR-V words.
pub type SpirvEntry = ((String, Vec<String>), Vec<u32>);

type SpirvCache = std::sync::Mutex<std::collections::HashMap<(String, Vec<String>), Vec<u32>>>;

/// How many shaders shaderc compiled in this process (the SPIR-V cache's misses).
static COMPILED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// How many shaders shaderc has compiled in this process: 0 after a pipeline cache file
/// (vk::pipeline_cache) gave every one a run needs.
pub fn compiled() -> usize {
    COMPILED.load(std::sync::atomic::Ordering::Relaxed)
}

/// Every entry of the process's SPIR-V cache, sorted (the pipeline cache file's contents).
pub fn export_spirv() -> Vec<SpirvEntry> {
    let cache = spirv_cache().lock().unwrap_or_else(|p| p.into_inner());
    let mut v: Vec<SpirvEntry> = cache.iter().map(|(k, w)| (k.clone(), w.clone())).collect();
    v.sort();
    v
}

/// Add `entries` (a pipeline cache file's) to the process's SPIR-V cache; what is compiled
/// already stays.
pub fn import_spirv(entries: Vec<SpirvEntry>) {
    let mut cache = spirv_cache().lock().unwrap_or_else(|p| p.into_inner());
    for (k, w) in entries {
        cache.entry(k).or_insert(w);
    }
}

/// SPIR-V of every (shader, defines) compiled in this process: the sources are embedded, so a
/// result never goes stale, and repeated renders (benchmarks, sequences) skip shaderc.
fn spirv_cache() -> &'static SpirvCache {
    static CACHE: std::sync::OnceLock<SpirvCache> = std::sync::OnceLock::new();
    CACHE.get_or_init(Default::default)
}

/// Compile one embedded shader to SPIR-V words, with `defines` as `#define NAME 1` (or
/// `NAME=VALUE`: `#define NAME VALUE`), cached.
pub fn compile(library: ShaderLibrary, name: &str, defines: &[&str]) -> Result<Vec<u32>> {
    let key = (
        name.to_string(),
        defines.iter().map(|d| d.to_string()).collect::<Vec<_>>(),
    );
    if let Some(words) = spirv_cache()
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .get(&key)
    {
        return Ok(words.clone());
    }
    let words = compile_uncached(library, name, defines)?;
    COMPILED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    spirv_cache()
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .insert(key, words.clone());
    Ok(words)
}

fn compile_uncached(library: ShaderLibrary, name: &str, defines: &[&str]) -> Result<Vec<u32>> {
    let text = source(library, name)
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
        // `NAME` is `#define NAME 1`; `NAME=VALUE` gives the value.
        match d.split_once('=') {
            Some((name, value)) => options.add_macro_definition(name, Some(value)),
            None => options.add_macro_definition(d, Some("1")),
        }
    }
    options.set_include_callback(|requested, _ty, _from, _depth| {
        let path = format!("include/{}", requested.trim_start_matches("include/"));
        source(library, &path)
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
    /// The Vulkan handle.
    pub raw: vk::ShaderModule,
    gpu: Arc<Gpu>,
}

impl ShaderModule {
    /// Compile `shader` from `library` with `defines` (cached) and create the module.
    pub fn new(
        gpu: &Arc<Gpu>,
        library: ShaderLibrary,
        name: &str,
        defines: &[&str],
    ) -> Result<ShaderModule> {
        let words = compile(library, name, defines)?;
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
