#version 450
// Anisotropic Phong shading (METHOD.md, "The per-pixel algorithm"): K samples in the pixel's
// footprint ellipse on the triangle's plane, those failing the inside test (3) dropped, each
// survivor shaded with (1) using the normal field (2), averaged. With EDGE = 3 (walk) a sample
// outside the triangle walks the mesh to the triangle its ray meets (include/walk.glsl) and is
// shaded there. With K = 1 and the centre
// pattern this is Phong shading with the chosen normal field, and with SPECAA = 1 (K = 1 only)
// geometric specular antialiasing on that field (shade_specaa in include/specaa.glsl).
//
// The triangle comes from its per-triangle record (include/triangle_data.glsl, object space,
// computed once per GPU scene): fetched by index, the enlarged triangle and its normals from
// the geometry stage (`--stage geometry`) or from the record too (`--stage storage`, compiled
// with STORAGE_STAGE: no geometry stage, the index from the triangle's provoking vertex,
// engine/src/render/provoking.rs). Both stages compute
// the same numbers from the same record, so they give the same image.
//
// The geometry is placed in eye-relative object space, X_rel = X_object - eye_object. The
// model-view transform is a similarity (rotation, uniform scale, translation), so this space
// is view space rotated and scaled: rays still start at the origin, planes, barycentric
// coordinates and the footprint's ellipse are the same; view-space points are L X_rel (L the
// 3x3 of model_view) and view-space normals are the normal matrix times the object's.
//
// Variants (engine/src/render/variant.rs, ShaderVariant::defines; everything else is a
// specialization constant below):
//   STORAGE_STAGE        no geometry stage: the record's index comes flat from the provoking
//                        vertex (--stage storage)
//   LEAN_INTERFACE       the enlarged triangle is neither declared nor read (the geometry
//                        stage's ENLARGED = 0)
//   INSTANCED            an instanced draw: the object's record is the instance's
//                        (include/frame.glsl), its index flat from the vertices
//   RECORD_CHUNKS=N      the scene's records in N bindings of 2^RECORD_CHUNK_SHIFT triangles
//   K_MAP                write each pixel's sample count K instead of its radiance
//   COUNT_FRAGMENTS      count the fragment-shader runs (include/counters.glsl)
//   NO_GUARD_<NAME>      a guard compiled out (tests/guards.rs only)
//   DEFERRED             (include/footprint_shading.glsl) compiled into the deferred shading
//                        pass, not here
//
// The shading itself is include/footprint_shading.glsl's (footprint_radiance), shared with
// the deferred pipeline's shading pass; this stage supplies the fragment, the triangle's
// index and the object's record (the interface below, which load_enlarged reads).
#include "include/frame.glsl"

// No interpolated position: where the centre's ray cannot place the centre (CENTRE_RAY) the
// rasteriser's point comes from gl_FragCoord's depth (rasterised_position), one division
// per fragment instead of a varying in every vertex and triangle set-up (BENCHMARKS.md,
// "The interface trimmed").
#ifdef STORAGE_STAGE
layout(location = 3) flat in uint v_triangle; // the record's index, from the provoking vertex
#else
layout(location = 1) flat in uint g_triangle;
#ifndef LEAN_INTERFACE // not declared where not read (enlarged_triangle.geom)
layout(location = 2) flat in vec3 g_Pe[3];
layout(location = 5) flat in vec3 g_Ne[3];
#endif
#endif

#ifdef INSTANCED
layout(location = INSTANCE_LOCATION) flat in uint g_instance;
#endif

layout(location = 0) out vec4 out_radiance;

#include "include/footprint_shading.glsl"

void main() {
    count_fragment();
#ifdef INSTANCED
    Object o = instance_record(g_instance);
#else
    Object o = draw_object;
#endif
#ifdef STORAGE_STAGE
    uint index = v_triangle;
#else
    uint index = g_triangle;
#endif
    int k;
    out_radiance = vec4(footprint_radiance(gl_FragCoord, index, o, k), 1.0);
#ifdef K_MAP
    // The k-map render (`--k-map`, the adaptive stats): the pixel's sample count instead.
    out_radiance = vec4(float(k), 0.0, 0.0, 1.0);
#endif
}
