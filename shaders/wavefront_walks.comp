#version 450
// The wavefront candidate walk's walk pass (include/wavefront.glsl): one invocation per
// queued sample, so a lane's neighbours walk too. The sample's direct tests again (the same
// arithmetic as the sample pass's, so the same hit), its walks in candidate order
// (sample_walks, include/candidates.glsl), then its shading.
#extension GL_EXT_samplerless_texture_functions : require
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

#include "include/candidates.glsl"
#include "include/wavefront.glsl"

layout(local_size_x = WAVE_GROUP) in;

void main() {
    uint q = wave_index();
    if (q >= min(wave.walks, uint(walk_queue.queue.length()))) {
        return;
    }
    uint s = walk_queue.queue[q];
    SampleEntry x = sample_entry(s);
    load_planes(x.pixel, x.n);
    vec2 off = entry_offset(x);
    SampleSeen seen = sample_direct(x.n, off);
    load_rays(x.pixel, x.p, seen.starts | (seen.hit >= 0 ? 1u << seen.hit : 0u));
    direct_hit_point(seen, off);
    bool walked;
    uint walks = sample_walks(seen, off, walked);
    vec3 radiance = vec3(0.0);
    if (seen.hit >= 0) {
        radiance = shade_seen(seen, off, x.k, instance_record(cand[seen.hit].x));
    }
    store_result(s, seen, radiance, walked, walks);
}
