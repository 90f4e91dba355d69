#version 450
// The wavefront passes' indirect dispatches (include/wavefront.glsl): the sample pass's
// workgroups from the sample list's length, or with ARGS_WALKS the walk pass's from the walk
// queue's. One invocation.
#extension GL_EXT_samplerless_texture_functions : require
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

layout(local_size_x = 1) in;

#include "include/candidates.glsl"
#include "include/wavefront.glsl"

void main() {
#ifdef ARGS_WALKS
    wave.walk_groups = wave_groups(wave.walks);
#else
    wave.sample_groups = wave_groups(wave.samples);
#endif
}
