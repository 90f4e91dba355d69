#version 450
// The wavefront candidate walk's sample pass (include/wavefront.glsl): one invocation per
// footprint sample of the sample list, so a lane's neighbours are samples too, whatever each
// pixel's K. Its pixel's candidates tested (sample_direct, include/candidates.glsl); a
// sample with nothing to walk from is shaded and its result written, one with candidates to
// walk from is queued for the walk pass, which tests it again and walks.
#extension GL_EXT_samplerless_texture_functions : require
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

#include "include/candidates.glsl"
#include "include/wavefront.glsl"

layout(local_size_x = WAVE_GROUP) in;

void main() {
    uint s = wave_index();
    // The list's entries taken, within its end (wave.samples counts the ranges the pixel pass
    // refused too: past the end, where a list smaller than the band needs ends it).
    if (s >= min(wave.samples, uint(sample_list.entries.length()))) {
        return;
    }
    SampleEntry x = sample_entry(s);
    load_planes(x.pixel, x.n);
    vec2 off = entry_offset(x);
    SampleSeen seen = sample_direct(x.n, off);
    if (seen.starts != 0u) {
        uint q = atomicAdd(wave.walks, 1u);
        // Guard (the queue's end): sized for every sample; past it, shaded without walking.
        if (q < uint(walk_queue.queue.length())) {
            walk_queue.queue[q] = s;
            return;
        }
    }
    vec3 radiance = vec3(0.0);
    if (seen.hit >= 0) {
        load_rays(x.pixel, x.p, 1u << seen.hit);
        direct_hit_point(seen, off);
        radiance = shade_seen(seen, off, x.k, instance_record(cand[seen.hit].x));
    }
    store_result(s, seen, radiance, false, 0u);
}
