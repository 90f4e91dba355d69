#version 450
// The deferred pipeline's visibility pass (`--pipeline deferred`): every object drawn
// instanced from the storage stage's vertex stream (mesh.vert with FOOTPRINT_PIPELINE,
// STORAGE_STAGE and INSTANCED), no shading, each covered pixel keeping what its centre sees:
// the instance's object record + 1 (0: no surface), the triangle's record index and the
// fragment's depth (gl_FragCoord.z's bits), which the shading pass (deferred_shading.comp)
// turns back into the fragment the forward fragment stage would have had.
#include "include/frame.glsl"

layout(location = 3) flat in uint v_triangle; // the record's index, from the provoking vertex
layout(location = INSTANCE_LOCATION) flat in uint v_instance;

layout(location = 0) out uvec4 out_ids;

void main() {
    out_ids = uvec4(v_instance + 1u, v_triangle, floatBitsToUint(gl_FragCoord.z), 0u);
}
