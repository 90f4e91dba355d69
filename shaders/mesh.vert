#version 450
// Object -> view space. For Gouraud (constant_id 0 = 1) the colour is shaded here, per vertex.
// The footprint pipeline's vertices (FOOTPRINT_PIPELINE) carry only gl_Position (and the
// storage stage's triangle index): its normals come from the per-triangle record, its
// fragments' positions from gl_FragCoord (anisotropic.frag), and llvmpipe stores every
// declared output per vertex, read or not (docs/benchmarks/stages.md, "The interface trimmed").
// With STORAGE_STAGE the vertex also carries the index of the triangle it starts (its
// provoking vertex, engine/src/render/provoking.rs), passed flat to the fragment stage: the
// storage stage's record index without gl_PrimitiveID. With INSTANCED (an instanced draw)
// the object's record is the instance's (include/frame.glsl), its index passed on flat.
#include "include/shading.glsl"

layout(constant_id = 0) const uint GOURAUD = 0;

layout(location = 0) in vec3 in_position;
#ifndef FOOTPRINT_PIPELINE
layout(location = 1) in vec3 in_normal;
#endif
#ifdef STORAGE_STAGE
layout(location = 2) in uint in_triangle;
layout(location = 3) flat out uint v_triangle;
#endif

#ifdef INSTANCED
layout(location = INSTANCE_LOCATION) flat out uint v_instance;
#endif

#if defined(TEXTURED) && !defined(FOOTPRINT_PIPELINE)
// A textured scene's interpolated pipelines: the texture coordinates (vertex buffer binding
// 1), interpolated to the fragment stage.
layout(location = 3) in vec2 in_uv;
layout(location = 4) out vec2 v_uv;
#endif

#ifndef FOOTPRINT_PIPELINE
layout(location = 0) out vec3 v_position; // view space
layout(location = 1) out vec3 v_normal;   // view space, unit
layout(location = 2) out vec3 v_color;    // Gouraud only
#endif

void main() {
#ifdef INSTANCED
    Object o = instance_record(gl_InstanceIndex);
    v_instance = gl_InstanceIndex;
#else
    Object o = draw_object;
#endif
    vec4 p = o.model_view * vec4(in_position, 1.0);
#ifndef FOOTPRINT_PIPELINE
    v_position = p.xyz;
    v_normal = normalize(mat3(o.normal_matrix) * in_normal);
    v_color = GOURAUD == 1u ? shade(p.xyz, v_normal, o) : vec3(0.0);
#endif
    gl_Position = frame.proj * p;
#if defined(TEXTURED) && !defined(FOOTPRINT_PIPELINE)
    v_uv = in_uv;
#endif
#ifdef STORAGE_STAGE
    v_triangle = in_triangle;
#endif
}
