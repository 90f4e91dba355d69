//! The renderer's shaders: every GLSL source under `shaders/`, embedded in the library (a user
//! needs no shader files at run time), by its path there.
use crate::vk::shader::ShaderLibrary;

/// Every shader source, keyed by its path under `shaders/`.
pub const LIBRARY: ShaderLibrary = SOURCES;

const SOURCES: &[(&str, &str)] = &[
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
        "visibility.frag",
        include_str!("../../../shaders/visibility.frag"),
    ),
    (
        "deferred_shading.comp",
        include_str!("../../../shaders/deferred_shading.comp"),
    ),
    (
        "triangle_setup.comp",
        include_str!("../../../shaders/triangle_setup.comp"),
    ),
    (
        "include/footprint_shading.glsl",
        include_str!("../../../shaders/include/footprint_shading.glsl"),
    ),
    (
        "include/adaptive.glsl",
        include_str!("../../../shaders/include/adaptive.glsl"),
    ),
    (
        "include/counters.glsl",
        include_str!("../../../shaders/include/counters.glsl"),
    ),
    (
        "include/walk.glsl",
        include_str!("../../../shaders/include/walk.glsl"),
    ),
    (
        "include/triangle_data.glsl",
        include_str!("../../../shaders/include/triangle_data.glsl"),
    ),
    (
        "downsample.comp",
        include_str!("../../../shaders/downsample.comp"),
    ),
    ("taa.comp", include_str!("../../../shaders/taa.comp")),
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
        "include/texture.glsl",
        include_str!("../../../shaders/include/texture.glsl"),
    ),
    (
        "include/sample_pattern.glsl",
        include_str!("../../../shaders/include/sample_pattern.glsl"),
    ),
];
