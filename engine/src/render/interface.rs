//! The interface between the renderer and its shaders: CPU mirrors of the buffer layouts
//! (shaders/include/frame.glsl) in f32, the push constants, the specialization constants of
//! each shader as `#[repr(C)]` structs with explicit ids (checked against the GLSL by
//! `tests/tests/interface.rs`), and the frame descriptor set.
use std::sync::Arc;

use ash::vk;
use glam::{DMat3, DMat4, Mat4, Vec4};

use crate::error::Result;
use crate::options::{Edge, WalkFallback};
use crate::render::inputs::FrameInputs;
use crate::render::prepare::PreparedScene;
use crate::scene::{LightKind, MAX_LIGHTS};
use crate::vk::buffer::{Buffer, BufferView};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::pipeline::Specialization;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
/// `Light` (std140): one light of the frame block.
pub struct GpuLight {
    /// View-space direction towards the light (w = 0) or position (w = 1: point, 2: spot).
    pub position: Vec4,
    /// Intensity (w: the falloff's code, [`crate::scene::Falloff::code`]).
    pub intensity: Vec4,
    /// A spot light's cone: the unit view-space direction it points times the angular scale,
    /// and the angular offset ([`crate::scene::Spot`]); zero for other lights.
    pub spot: Vec4,
}

/// std140 `Frame` uniform block.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuFrame {
    /// View to clip.
    pub proj: Mat4,
    /// Ambient intensity (w unused).
    pub ambient: Vec4,
    /// The drawn target's width and height, and the ray scales sx, sy.
    pub screen: Vec4,
    /// The number of lights, the object records' stride in 16-byte texels (an instanced
    /// draw's index into them), the number of spot lights (0: `--samples auto` skips the
    /// footprint's reach and the cone term), and 1 unused.
    pub counts: [u32; 4],
    /// The lights (the first `counts[0]`).
    pub lights: [GpuLight; MAX_LIGHTS],
}

/// `Object` record (std140): one per draw through a dynamic uniform buffer, or one per
/// instance of an instanced draw through a texel buffer over the same records.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuObject {
    /// Object to view.
    pub model_view: Mat4,
    /// The inverse transpose of `model_view`'s upper 3x3 (normals to view space).
    pub normal_matrix: Mat4,
    /// The inverse of `model_view` (computed in f64): view-space rays into object space, and
    /// the eye in object space.
    pub view_to_object: Mat4,
    /// Ambient reflectance; w the object's layer in the scene's texture array, -1 where it
    /// has no texture (include/texture.glsl).
    pub ka: Vec4,
    /// Diffuse reflectance.
    pub kd: Vec4,
    /// Specular reflectance; w the Phong exponent.
    pub ks_shininess: Vec4,
}

/// The deferred candidate walk's occlusion-contour rule: a neighbour of the same object is
/// another surface where its view depth is off the first candidate's plane at its centre by
/// more than this fraction of it. include/candidates.glsl's `CONTOUR_DEPTH` and the CPU twin's
/// (eval/deferred.rs) are this one value (tests/tests/interface.rs checks the GLSL's).
pub const CONTOUR_DEPTH: f64 = 0.02;

/// taa.comp's push constants (`Push` there; `render::taa` makes them for a frame). Its layout
/// is checked against the GLSL block, field by field (tests/tests/interface.rs).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct TaaPush {
    /// This frame's NDC (x, y, depth, 1) to the previous frame's clip space (both unjittered;
    /// computed in f64), divided by the point's view depth now.
    pub reproject: Mat4,
    /// The current frame's weight in the blend (`--taa-alpha`).
    pub alpha: f32,
    /// The camera's near plane distance.
    pub near: f32,
    /// Its far plane distance.
    pub far: f32,
    /// The relative depth agreement a history sample must have (`taa::DEPTH_AGREEMENT`).
    pub depth_agreement: f32,
    /// The variance box's half-width in standard deviations (`--taa-gamma`).
    pub gamma: f32,
    /// 1 where a history from an earlier frame exists, 0 for the first frame of a sequence.
    pub history_valid: u32,
    /// The depth target's scale s per axis (SSAA's).
    pub depth_scale: u32,
    /// 1: clamp the history into the variance box (`--taa-clip`); 0: not.
    pub clip: u32,
    /// 1 where some object moved since the frame before: the motion pass (render/motion.rs)
    /// ran and the resolve reprojects by its image; 0: by the camera alone.
    pub motion: u32,
    /// Zeros, to the struct's size (a multiple of the Mat4's 16-byte alignment), so that
    /// every byte pushed is a field's.
    pub pad: [u32; 3],
}

impl TaaPush {
    /// The bytes to push.
    pub fn bytes(&self) -> &[u8] {
        // SAFETY: a `#[repr(C)]` struct of a Mat4 and twelve 4-byte scalars (the last three
        // explicit padding): 112 bytes, no implicit padding.
        unsafe {
            std::slice::from_raw_parts(
                self as *const TaaPush as *const u8,
                std::mem::size_of::<TaaPush>(),
            )
        }
    }
}

/// One object's record in TAA's motion pass (`MotionObject` in shaders/motion.vert, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuMotion {
    /// Object to clip space this frame (the unjittered camera; computed in f64).
    pub now: Mat4,
    /// Object to clip space the frame before (its transform and camera then).
    pub then: Mat4,
    /// x: 1 where the object's transform changed since the frame before, else 0.
    pub flags: Vec4,
}

/// One triangle's corners, the input of triangle_setup.comp (object space).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GpuCorners {
    /// Positions (w unused).
    pub p: [Vec4; 3],
    /// Vertex normals (w unused).
    pub n: [Vec4; 3],
    /// The neighbours across the edges opposite A, B and C (`method::walk::adjacency`, the
    /// scene's triangle indices; `walk::NONE` where there is none), and 0.
    pub adjacency: [u32; 4],
}

/// The per-triangle record of the footprint pipeline (`Triangle` in
/// shaders/include/triangle_data.glsl), written on the GPU by triangle_setup.comp and read
/// as `TRIANGLE_TEXELS` texels of a uniform texel buffer.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuTriangle {
    /// A; w the face normal's x.
    pub a: Vec4,
    /// The barycentric gradients of c1 and c2; w the face normal's y and z.
    pub g: [Vec4; 2],
    /// Unit vertex normals; `n[0].w` = 1 where the triangle has a plane in f32.
    pub n: [Vec4; 3],
    /// Midpoint normals of the quadratic field (2).
    pub m: [Vec4; 3],
    /// The enlarged triangle's vertices (4).
    pub pe: [Vec4; 3],
    /// Its adjusted vertex normals (5).
    pub ne: [Vec4; 3],
    /// Its midpoint normals.
    pub me: [Vec4; 3],
    /// B and C.
    pub bc: [Vec4; 2],
    /// The neighbours; w = 1 where a walk cannot use the triangle's coordinates.
    pub adjacency: [u32; 4],
}

/// 16-byte texels per triangle record (the `TRIANGLE_TEXELS` of triangle_data.glsl).
pub const TRIANGLE_TEXELS: usize = std::mem::size_of::<GpuTriangle>() / 16;

/// Components per vertex that the geometry stage emits (shaders/enlarged_triangle.geom)
/// where the fragment stage reads the enlarged triangle: the triangle's index (1), A'B'C' (9)
/// and its normals (9). No position: the fragment stage takes it from gl_FragCoord.
pub const GEOMETRY_STAGE_COMPONENTS: u32 = 19;

/// What it emits where the fragment stage does not read the enlarged triangle (K = 1 with
/// the hybrid or clip policy, walking that drops or extrapolates): the index.
pub const GEOMETRY_STAGE_COMPONENTS_LEAN: u32 = 1;

/// Interleaved vertex: position, normal (object space).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuVertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal.
    pub normal: [f32; 3],
}

/// The storage stage's vertex (render::provoking): position, normal and the index of the
/// triangle whose provoking (first) vertex it is, which mesh.vert passes flat to the fragment
/// stage (its record's index without gl_PrimitiveID).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuStorageVertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal.
    pub normal: [f32; 3],
    /// The triangle whose provoking vertex this is (`provoking::NONE` otherwise).
    pub triangle: u32,
}

/// The frame block for a render target of `width` x `height` (the scene's size times the
/// supersampling factor), seen from `camera`, with object records `object_stride` bytes apart.
pub fn frame(
    scene: &PreparedScene,
    inputs: &FrameInputs,
    (width, height): (u32, u32),
    object_stride: u32,
) -> GpuFrame {
    let camera = inputs.camera;
    let view = camera.view();
    let (sx, sy) = camera.ray_scale(width, height);
    let mut lights = [GpuLight::default(); MAX_LIGHTS];
    // At most MAX_LIGHTS (the checks refuse more): the count the shaders loop to is the
    // number written.
    let given = inputs.lights_of(scene);
    let count = given.len().min(MAX_LIGHTS);
    let spots = given[..count]
        .iter()
        .filter(|l| matches!(l.kind, LightKind::Spot(_)))
        .count() as u32;
    for (dst, l) in lights.iter_mut().zip(given) {
        let (p, w) = match l.kind {
            LightKind::Directional(d) => (view.transform_vector3(d).normalize(), 0.0),
            LightKind::Point(p) => (view.transform_point3(p), 1.0),
            LightKind::Spot(s) => {
                let d = view.transform_vector3(s.direction).normalize() * s.angle_scale();
                dst.spot = d.as_vec3().extend(s.angle_offset() as f32);
                (view.transform_point3(s.position), 2.0)
            }
        };
        dst.position = Vec4::new(p.x as f32, p.y as f32, p.z as f32, w);
        // w: the falloff's code (0: none, the range, -1: inverse-square without one).
        dst.intensity = l.intensity.as_vec3().extend(l.falloff.code());
    }
    GpuFrame {
        proj: camera.projection(width, height).as_mat4(),
        ambient: inputs.ambient_of(scene).as_vec3().extend(0.0),
        // The drawn target's size (gl_FragCoord's pixels), not the scene's: supersampling
        // draws into a larger target.
        screen: Vec4::new(width as f32, height as f32, sx as f32, sy as f32),
        counts: [count as u32, object_stride / 16, spots, 0],
        lights,
    }
}

/// The per-object records of a frame with `inputs`, of the objects `order` names, in its
/// order (the frame's draw order: an instanced draw reads consecutive records).
pub fn objects(scene: &PreparedScene, inputs: &FrameInputs, order: &[usize]) -> Vec<GpuObject> {
    let view = inputs.camera.view();
    order
        .iter()
        .map(|&i| {
            let (transform, m) = inputs.object(scene, i);
            let mv: DMat4 = view * transform;
            let nm = DMat4::from_mat3(DMat3::from_mat4(mv).inverse().transpose());
            GpuObject {
                model_view: mv.as_mat4(),
                normal_matrix: nm.as_mat4(),
                view_to_object: mv.inverse().as_mat4(),
                ka: m
                    .ka
                    .as_vec3()
                    .extend(scene.texture_layers[i].map_or(-1.0, |l| l as f32)),
                kd: m.kd.as_vec3().extend(0.0),
                ks_shininess: m.ks.as_vec3().extend(m.shininess as f32),
            }
        })
        .collect()
}

/// Push constants shared by every graphics stage (`Push` in shaders/include/frame.glsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PushConstants {
    /// An object the push was made for (read by no draw's shader: the record is bound per
    /// draw; kept for the block's layout). The wavefront passes read it as their band's first
    /// row (render/wavefront.rs).
    pub object: u32,
    /// Footprint disk radius in pixels.
    pub radius: f32,
    /// Epsilon of the barycentric inside test (3).
    pub bary_eps: f32,
    /// Geometric specular AA: variance scale and clamp.
    pub specaa_sigma2: f32,
    /// Geometric specular AA: the clamp kappa.
    pub specaa_kappa: f32,
    /// Footprint: the longest allowed ratio of the ellipse's axes.
    pub max_anisotropy: f32,
    /// The draw's first triangle in the scene's per-triangle records.
    pub first_triangle: u32,
    /// `--samples auto`: the estimated error allowed (radiance units).
    pub tolerance: f32,
}

impl PushConstants {
    /// The bytes to push.
    pub fn bytes(&self) -> &[u8] {
        // SAFETY: a `#[repr(C)]` struct of 4-byte plain fields with no padding between them.
        unsafe {
            std::slice::from_raw_parts(
                self as *const PushConstants as *const u8,
                std::mem::size_of::<PushConstants>(),
            )
        }
    }
}

/// A `#[repr(C)]` struct of u32 fields that is one shader's specialization constants: `IDS`
/// names each field's `constant_id` and GLSL name, in field order.
pub trait SpecConstants: Copy {
    /// The shader whose `layout(constant_id = N) const` declarations these are.
    const SHADER: &'static str;
    /// (constant_id, GLSL name), in the order of the struct's fields.
    const IDS: &'static [(u32, &'static str)];

    /// The map entries and bytes of the struct.
    fn specialization(&self) -> Specialization {
        let size = std::mem::size_of::<Self>();
        debug_assert_eq!(size, 4 * Self::IDS.len());
        // SAFETY: implementors are `#[repr(C)]` structs of u32 fields only.
        let data =
            unsafe { std::slice::from_raw_parts(self as *const Self as *const u8, size) }.to_vec();
        Specialization {
            entries: Self::IDS
                .iter()
                .enumerate()
                .map(|(i, &(id, _))| (id, 4 * i as u32))
                .collect(),
            data,
        }
    }
}

/// The values of an option as the shaders spell them: `EDGE == 1` is enlarged. One table per
/// option, checked against the comments of the GLSL declarations by the interface test.
pub mod codes {
    use crate::options::{
        Adaptive, Bary, Edge, Footprint, Normals, Pattern, WalkFallback, WalkSilhouette,
    };

    /// `--samples auto`'s ADAPTIVE (0 is a fixed K).
    pub fn adaptive(a: Adaptive) -> u32 {
        match a {
            Adaptive::Estimate => 1,
            Adaptive::TwoStage => 2,
        }
    }

    /// The code of a normal field in the shaders.
    pub fn normals(n: Normals) -> u32 {
        match n {
            Normals::Linear => 0,
            Normals::Quadratic => 1,
        }
    }
    /// The code of an edge policy in the shaders.
    pub fn edge(e: Edge) -> u32 {
        match e {
            Edge::Clip => 0,
            Edge::Enlarged => 1,
            Edge::Hybrid => 2,
            Edge::Walk => 3,
        }
    }
    /// The code of a walk's fallback in the shaders.
    pub fn walk_fallback(f: WalkFallback) -> u32 {
        match f {
            WalkFallback::Enlarged => 0,
            WalkFallback::Extrapolate => 1,
            WalkFallback::Drop => 2,
        }
    }
    /// The code of a walk's silhouette rule in the shaders.
    pub fn walk_silhouette(s: WalkSilhouette) -> u32 {
        match s {
            WalkSilhouette::Crest => 0,
            WalkSilhouette::Fallback => 1,
        }
    }
    /// The code of a footprint construction in the shaders.
    pub fn footprint(f: Footprint) -> u32 {
        match f {
            Footprint::Jacobian => 0,
            Footprint::Exact => 1,
        }
    }
    /// The code of a sample pattern in the shaders.
    pub fn pattern(p: Pattern) -> u32 {
        match p {
            Pattern::Spiral => 0,
            Pattern::Rotated => 1,
        }
    }
    /// The code of a barycentric test in the shaders.
    pub fn bary(b: Bary) -> u32 {
        match b {
            Bary::Robust => 0,
            Bary::Paper => 1,
        }
    }
    /// The code of a texture filter in the shaders (include/texture.glsl).
    pub fn texture_filter(f: crate::options::TextureFilter) -> u32 {
        match f {
            crate::options::TextureFilter::Trilinear => 0,
            crate::options::TextureFilter::Anisotropic => 1,
            crate::options::TextureFilter::Auto => 2,
        }
    }
}

/// Specialization constants of shaders/anisotropic.frag.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FootprintConstants {
    /// K, 1..=64.
    pub samples: u32,
    /// `codes::normals`.
    pub normals: u32,
    /// `codes::edge`.
    pub edge: u32,
    /// `codes::footprint`.
    pub footprint: u32,
    /// `codes::pattern`.
    pub pattern: u32,
    /// `codes::bary`.
    pub bary: u32,
    /// 1: geometric specular AA on the centre (K = 1 only).
    pub specaa: u32,
    /// `--edge walk`: the step cap (0 for the other policies).
    pub max_walk: u32,
    /// `codes::walk_fallback`.
    pub walk_fallback: u32,
    /// `--msaa N`: the rasterisation samples (1 without).
    pub msaa: u32,
    /// 1: footprint samples limited to the fragment's coverage (with `--msaa`).
    pub coverage: u32,
    /// `--samples auto`: 0 a fixed K, else `codes::adaptive` (K chosen per pixel up to
    /// `samples`).
    pub adaptive: u32,
    /// `codes::walk_silhouette`.
    pub walk_silhouette: u32,
    /// `--texture-filter`: 0 trilinear, 1 anisotropic (include/texture.glsl).
    pub texture_filter: u32,
}

impl SpecConstants for FootprintConstants {
    const SHADER: &'static str = "anisotropic.frag";
    const IDS: &'static [(u32, &'static str)] = &[
        (0, "SAMPLES"),
        (1, "NORMALS"),
        (2, "EDGE"),
        (3, "FOOTPRINT"),
        (4, "PATTERN"),
        (5, "BARY"),
        (6, "SPECAA"),
        (7, "MAX_WALK"),
        (8, "WALK_FALLBACK"),
        (9, "MSAA"),
        (10, "COVERAGE"),
        (11, "ADAPTIVE"),
        (12, "WALK_SILHOUETTE"),
        (13, "TEXTURE_FILTER"),
    ];
}

impl FootprintConstants {
    /// Whether anisotropic.frag reads the enlarged triangle A'B'C' and its normals (its
    /// ENLARGED_FIELD): the enlarged policy, and hybrid, and walking's enlarged fallback,
    /// where samples can leave ABC (K > 1).
    pub fn reads_enlarged_field(&self) -> bool {
        let edge = |e| self.edge == codes::edge(e);
        let fallback_enlarged = self.walk_fallback == codes::walk_fallback(WalkFallback::Enlarged);
        edge(Edge::Enlarged)
            || (self.samples > 1 && (edge(Edge::Hybrid) || (edge(Edge::Walk) && fallback_enlarged)))
    }
}

/// Specialization constants of shaders/enlarged_triangle.geom.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct GeometryConstants {
    /// 1: emit the enlarged triangle and its normals (the fragment stage reads them).
    pub enlarged: u32,
}

impl SpecConstants for GeometryConstants {
    const SHADER: &'static str = "enlarged_triangle.geom";
    const IDS: &'static [(u32, &'static str)] = &[(0, "ENLARGED")];
}

/// What shaders/interpolated.frag shades.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum InterpolatedMode {
    /// Shading at the vertices, colours interpolated.
    Gouraud = 0,
    /// Shading per pixel with the interpolated normal.
    Phong = 1,
    /// Phong with geometric specular AA.
    Specaa = 2,
}

/// Specialization constants of shaders/interpolated.frag.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct InterpolatedConstants {
    /// `InterpolatedMode` as u32.
    pub mode: u32,
    /// `--texture-filter`: 0 trilinear, 1 anisotropic (include/texture.glsl).
    pub texture_filter: u32,
}

impl SpecConstants for InterpolatedConstants {
    const SHADER: &'static str = "interpolated.frag";
    const IDS: &'static [(u32, &'static str)] = &[(0, "MODE"), (13, "TEXTURE_FILTER")];
}

/// Specialization constants of shaders/mesh.vert.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VertexConstants {
    /// 1: shade the colour per vertex (Gouraud).
    pub gouraud: u32,
}

impl SpecConstants for VertexConstants {
    const SHADER: &'static str = "mesh.vert";
    const IDS: &'static [(u32, &'static str)] = &[(0, "GOURAUD")];
}

/// The scene set (set 1): the per-triangle records, uniform texel buffers of RGBA32_UINT
/// texels (`TRIANGLE_TEXELS` per triangle), binding k the k-th chunk of records
/// (`gpu_scene::RecordChunks`), as shaders/include/triangle_data.glsl reads them; then the
/// textures (render/gpu_textures.rs; include/texture.glsl): the per-triangle texture
/// coordinates and the texture array with each of its two samplers.
pub fn scene_set(
    gpu: &Arc<Gpu>,
    records: &[BufferView],
    textures: &super::gpu_textures::GpuTextures,
) -> Result<DescriptorSet> {
    use super::gpu_textures::{ANISOTROPIC_BINDING, TRILINEAR_BINDING, UV_BINDING};
    // The compute stage: the deferred shading pass.
    let mut stages = vk::ShaderStageFlags::FRAGMENT | vk::ShaderStageFlags::COMPUTE;
    if gpu.features.geometry_shader {
        stages |= vk::ShaderStageFlags::GEOMETRY;
    }
    let texels: Vec<(u32, &BufferView)> = records
        .iter()
        .enumerate()
        .map(|(i, v)| (i as u32, v))
        .chain([(UV_BINDING, &textures.uv_view)])
        .collect();
    let view = textures.image.view;
    let samplers = [
        (TRILINEAR_BINDING, view, textures.trilinear.raw),
        (ANISOTROPIC_BINDING, view, textures.anisotropic.raw),
    ];
    DescriptorSet::texels_and_samplers(gpu, &texels, &samplers, stages)
}

/// The frame set every graphics stage binds: binding 0 `Frame` (uniform), binding 1 the
/// drawn object's `Object` (a dynamic uniform buffer: one record, its offset given per draw),
/// binding 2 the fragment counter (storage), binding 3 the same records as RGBA32F texels
/// (`objects_view`: an instanced draw's), as shaders/include/frame.glsl and
/// include/counters.glsl declare them.
pub fn frame_set(
    gpu: &Arc<Gpu>,
    frame: &Buffer,
    (objects, objects_view): (&Buffer, &BufferView),
    counters: &Buffer,
) -> Result<DescriptorSet> {
    // The compute stage: the deferred shading pass.
    let mut stages = vk::ShaderStageFlags::VERTEX
        | vk::ShaderStageFlags::FRAGMENT
        | vk::ShaderStageFlags::COMPUTE;
    if gpu.features.geometry_shader {
        stages |= vk::ShaderStageFlags::GEOMETRY;
    }
    let whole = vk::WHOLE_SIZE;
    let object = std::mem::size_of::<GpuObject>() as vk::DeviceSize;
    let buffers = [
        (vk::DescriptorType::UNIFORM_BUFFER, frame, whole),
        (vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC, objects, object),
        (vk::DescriptorType::STORAGE_BUFFER, counters, whole),
    ];
    DescriptorSet::buffers_and_texels(gpu, 0, &buffers, &[objects_view], stages)
}

/// The byte stride of the per-object records in the objects buffer: a record's size rounded
/// up to the device's `minUniformBufferOffsetAlignment`, so that every record's offset can be
/// a dynamic offset.
pub fn object_stride(gpu: &Gpu) -> usize {
    let align = (gpu.properties.limits.min_uniform_buffer_offset_alignment as usize).max(1);
    std::mem::size_of::<GpuObject>().div_ceil(align) * align
}
