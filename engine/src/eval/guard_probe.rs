//! The guard probe: one compute dispatch of `shaders/guard_probe.comp`, which evaluates the
//! shaders' guarded functions (the same include files the pipelines use) on arguments chosen
//! by the caller, at the extremes each guard handles. The guard tests (tests/guards.rs) and
//! `make stability` use it to show that every guard holds, and that its check fails when the
//! guard is compiled out (a renderer whose `Instrumentation::removed_guards` names it:
//! `NO_GUARD_<NAME>`). Test-only: built with feature `fault-injection`.
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::{EngineError, Result};
use crate::render::shaders::LIBRARY;
use crate::render::variant::{ShaderVariant, StageKind};
use crate::render::Renderer;
use crate::vk::buffer::Buffer;
use crate::vk::commands::{host_read_barrier, Commands};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

/// The probe's functions (their ids in guard_probe.comp).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    /// midpoint_normal(a1, a2, a3) -> r0.xyz
    Midpoint = 0,
    /// unit_normal(a1, a2) -> r0.xyz
    Unit = 1,
    /// face_normal(A = a1, B = a2, C = a3, nsum = a4, fallback = a5) -> r0.xyz
    Face = 2,
    /// blinn_phong_specular(N = a1, L = a2, V = a3, n = a4.x) -> r0.x
    Specular = 3,
    /// specaa_shininess(n = a1.x, variance = a1.y, sigma2 = a1.z, kappa = a1.w) -> r0.x
    Specaa = 4,
    /// paper_coordinate(P = a1, Pj = a2, Pk = a3, tau = a4.x) -> r0.x
    Paper = 5,
    /// backproject_ray(d = a1, A = a2, nh = a3) -> r0 = (P, hit); r1.xyz = signed barycentric
    /// coordinates of P in the triangle (a2, a4, a5)
    Backproject = 6,
    /// dP = plane_jacobian_ray(d = a1, ddx = a2, ddy = a3, t = a4.x, nh = a5) -> r0, r1 = dP;
    /// r2 = its Gram entries (a, b, c); r3 = anisotropy_clamp(dP, max = a4.y)
    Jacobian = 7,
    /// anisotropy_clamp(mat2x3(a1, a2), max = a3.x) -> r0.xyz = (s, v)
    Clamp = 8,
    /// centre_point(d = a1, A = a2, B = a3, C = a4, nh = a5, the interpolated position = a6)
    /// -> r0.xyz =
    /// the centre's barycentric coordinates, r1.xyz = its plane point
    Centre = 9,
    /// light_at(Light { position: (a1, 1), intensity: (1, 1, 1, a2.x) }, a3) -> r0.xyz = L,
    /// r0.w = 1 where it lights P, r1.xyz = the intensity reaching P
    LightAt = 10,
}

/// One call: the function and up to 7 vec4 arguments (a1..a7).
#[derive(Clone, Copy, Debug)]
pub struct Call {
    /// The guarded function called.
    pub function: Function,
    /// Its arguments a1..a7.
    pub args: [[f32; 4]; 7],
}

impl Call {
    /// A call with 3-vector arguments (w = 0) and trailing scalars packed into one vec4.
    pub fn new(function: Function, vectors: &[[f32; 3]], scalars: &[f32]) -> Call {
        let mut args = [[0.0f32; 4]; 7];
        for (slot, v) in args.iter_mut().zip(vectors) {
            *slot = [v[0], v[1], v[2], 0.0];
        }
        if let Some(slot) = args.get_mut(vectors.len()) {
            for (k, s) in scalars.iter().take(4).enumerate() {
                slot[k] = *s;
            }
        }
        Call { function, args }
    }
}

/// The raw results of one call: 4 vec4.
pub type Output = [[f32; 4]; 4];

/// Evaluate `calls` in one dispatch, with the shaders as `renderer` compiles them, and return
/// their results, in order.
pub fn evaluate(renderer: &Renderer, calls: &[Call]) -> Result<Vec<Output>> {
    let gpu: &Arc<Gpu> = renderer.gpu();
    if calls.is_empty() {
        return Ok(Vec::new());
    }
    let words: Vec<[f32; 4]> = calls
        .iter()
        .flat_map(|c| std::iter::once([c.function as u32 as f32, 0.0, 0.0, 0.0]).chain(c.args))
        .collect();
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let input = Buffer::with_data(gpu, "guard probe calls", &words, storage)?;
    let out_bytes = (calls.len() * std::mem::size_of::<Output>()) as u64;
    let output = Buffer::new(
        gpu,
        "guard probe results",
        out_bytes,
        storage,
        MemoryLocation::GpuToCpu,
    )?;
    let set = DescriptorSet::storage_buffers(gpu, 2, &[&input, &output])?;
    let variant = ShaderVariant::compute(&renderer.desc().instrumentation);
    let defines = variant.defines(StageKind::Compute);
    let defines: Vec<&str> = defines.iter().map(String::as_str).collect();
    let pipeline = Pipeline::compute(gpu, (LIBRARY, "guard_probe.comp", &defines), set.layout, 0)?;
    let commands = Commands::new(gpu, "guard probe")?;
    commands.begin()?;
    let cmd = commands.cmd;
    pipeline.dispatch(
        cmd,
        (&[set.set], &[]),
        &[],
        [(calls.len() as u32).div_ceil(64), 1, 1],
    );
    host_read_barrier(
        gpu,
        cmd,
        vk::PipelineStageFlags2::COMPUTE_SHADER,
        vk::AccessFlags2::SHADER_STORAGE_WRITE,
    );
    commands.end()?;
    commands.submit_and_wait()?;
    let bytes = output
        .mapped()
        .ok_or_else(|| EngineError::options("guard probe results are not mapped"))?;
    let floats: Vec<f32> = bytes[..out_bytes as usize]
        .chunks_exact(4)
        .map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    Ok(floats
        .chunks_exact(16)
        .map(|c| std::array::from_fn(|k| std::array::from_fn(|j| c[4 * k + j])))
        .collect())
}
