#version 450
// The deferred pipeline's shading pass (`--pipeline deferred`): one invocation per pixel over
// 8 x 8 tiles, shading the surface the visibility pass found under the pixel centre
// (visibility.frag: its object record, triangle and depth) with the forward fragment stage's
// own footprint shading (include/footprint_shading.glsl, compiled with DEFERRED: no coverage
// mask, the enlarged triangle from the record), so with the centre's triangle as the only
// candidate it gives the forward image wherever the centre is covered. A pixel whose centre
// sees no surface is background (radiance 0, alpha 0). Every pixel runs once, whatever the
// triangles' sizes: the forward stage's lanes that small triangles leave empty are gone.
// With `--edge walk` and K > 1 each sample finds the surface its own ray sees among the
// candidates around the pixel (candidate_walk below), silhouettes and occlusion included.
#extension GL_EXT_samplerless_texture_functions : require
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

#include "include/candidates.glsl"

// What the pixel's samples did, for the counters (include/counters.glsl, COUNT_FRAGMENTS):
// walks run, samples whose surface a walk found, samples that saw the background.
uint counted_walks, counted_walked, counted_background;

// Pixel p's radiance and coverage from `n` candidates (`mixed`: see candidate_samples) with
// K footprint samples (written to `k_taken`).
vec4 candidate_walk(ivec2 p, int n, bool mixed, out int k_taken) {
    vec2 s0 = vec2(p) + 0.5;
    float rotation = PATTERN == 1 ? pixel_rotation(uvec2(s0)) : 0.0;
    // The first candidate's object, which most samples see (15 texel fetches saved a sample).
    Object o0 = instance_record(cand[0].x);
    int k = pixel_samples(n, mixed, o0);
    k_taken = k;
    vec3 sum = vec3(0.0);
    int hits = 0;
    counted_walks = counted_walked = counted_background = 0u;
    for (int j = 0; j < k; ++j) {
        vec2 off = push.radius * disk_sample(j, k, rotation);
        // The nearest candidate the ray meets inside, then the walks (include/candidates.glsl).
        SampleSeen s = sample_direct(n, off);
        direct_hit_point(s, off);
        bool walked;
        counted_walks += sample_walks(s, off, walked);
        counted_walked += walked ? 1u : 0u;
        if (s.hit < 0) {
            counted_background += 1u;
            continue; // the background
        }
        Object o = cand[s.hit].x == cand[0].x ? o0 : instance_record(cand[s.hit].x);
        sum += shade_seen(s, off, k, o);
        hits += 1;
    }
    return vec4(sum / float(k), float(hits) / float(k));
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(visibility)))) {
        return;
    }
    uvec4 seen = imageLoad(visibility, p);
    vec4 result = vec4(0.0);
    if (EDGE == 3 && SAMPLES > 1) {
        bool mixed;
        int n = gather_candidates(p, mixed);
        if (n > 0) {
            int k;
            result = candidate_walk(p, n, mixed, k);
            count_candidate_walk(uint(n), mixed, uint(k), counted_walked, counted_background,
                                 counted_walks);
#ifdef K_MAP
            result = vec4(float(k), 0.0, 0.0, 1.0);
#endif
        }
    } else if (seen.x != 0u) {
        Object o = instance_record(seen.x - 1u);
        // The fragment as the rasteriser gave it to the forward stage: the pixel centre and
        // the depth interpolated there.
        vec4 frag = vec4(vec2(p) + 0.5, uintBitsToFloat(seen.z), 1.0);
        int k;
        result = vec4(footprint_radiance(frag, seen.y, o, k), 1.0);
#ifdef K_MAP
        result = vec4(float(k), 0.0, 0.0, 1.0);
#endif
    }
    imageStore(radiance_out, p, result);
}
