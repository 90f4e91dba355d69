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
    // (Within the queue's end: the sample pass shaded the samples past it without walking.)
    wave.walk_groups = wave_groups(min(wave.walks, uint(walk_queue.queue.length())));
#else
    // (Within the list's end: the pixel pass refused the ranges past it.)
    wave.sample_groups = wave_groups(min(wave.samples, uint(sample_list.entries.length())));
#endif
}
