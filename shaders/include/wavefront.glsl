// The wavefront passes' buffers (set 2, after the images of include/candidates.glsl) and how a
// pixel's candidates are kept between them. The passes, in order (engine/src/render/wavefront.rs
// records them; Laine, Karras and Aila, "Megakernels considered harmful", 2013):
//   wavefront_pixels.comp   per pixel: its candidates and sample count K, a range of the
//                           sample list (a prefix sum over its tile, one atomic per tile)
//   wavefront_args.comp     the sample pass's workgroup count (then, with ARGS_WALKS, the
//                           walk pass's) for an indirect dispatch
//   wavefront_samples.comp  per footprint sample: the direct tests; shaded, or queued to walk
//   wavefront_walks.comp    per queued sample: the direct tests again, the walks, shading
//   wavefront_resolve.comp  per pixel: its samples summed in their order (no float atomics:
//                           the image is the same on every run, and the fused pass's)
// The image is shaded in bands of rows (push.object: the band's first row), each band through
// every pass, so that a buffer never passes the device's largest storage buffer. Every buffer
// is sized by the renderer for the most a band can ask of it (every pixel at K samples, every
// sample walking, MAX_CANDIDATES per pixel), and every write is checked against its length as
// well: a pixel whose range would pass the list's end is refused whole (the background, and
// uncounted), a sample that would pass the queue's end is shaded without walking
// (tests/tests/wavefront.rs undersizes the list to trip the first). A pixel's
// index in the buffers is its position in its band, row by row.
#ifndef WAVEFRONT_GLSL
#define WAVEFRONT_GLSL

// Invocations per workgroup of the passes over samples and walks.
#define WAVE_GROUP 64

layout(set = 2, binding = 3, std430) buffer Wave {
    uint samples;      // entries of the sample list taken
    uint walks;        // entries of the walk queue taken
    uint unused0, unused1;
    uvec4 sample_groups; // VkDispatchIndirectCommand of the sample pass (x, y, z)
    uvec4 walk_groups;   // and of the walk pass
} wave;

// A candidate as candidates.glsl holds it: its plane and coordinates (cand_N, cand_G1,
// cand_G2) and (object record, triangle) in ids.xy. Its rays and eye are its object's
// (candidate_rays, from 4 texels of the record), not kept.
struct CandidateRecord {
    vec4 N, G1, G2;
    uvec4 ids;
};

layout(set = 2, binding = 4, std430) buffer Candidates {
    CandidateRecord records[]; // MAX_CANDIDATES per pixel, row by row
} candidates;

// The same records read as texels (4 per record): a gather per vec4 on llvmpipe, where a
// storage-buffer load with a per-lane address runs lane by lane.
layout(set = 2, binding = 9) uniform samplerBuffer candidate_texels;
layout(set = 2, binding = 10) uniform usamplerBuffer candidate_ids;
// The sample list read as texels (RG32UI), and the samples' results (RGBA32F), likewise.
layout(set = 2, binding = 11) uniform usamplerBuffer sample_texels;
layout(set = 2, binding = 12) uniform samplerBuffer result_texels;

// Per pixel: (its first entry in the sample list, K, n | mixed << 8, 0).
layout(set = 2, binding = 5, std430) buffer Pixels {
    uvec4 pixels[];
} pixel_ranges;

// Per footprint sample: (its pixel's index, j | K << 8 | n << 16).
layout(set = 2, binding = 6, std430) buffer SampleList {
    uvec2 entries[];
} sample_list;

// Per footprint sample: its radiance (rgb) and what it did (a = hit + 2 walked + 4 walks).
layout(set = 2, binding = 7, std430) buffer SampleResults {
    vec4 results[];
} sample_results;

// The sample-list entries of the samples that walk.
layout(set = 2, binding = 8, std430) buffer WalkQueue {
    uint queue[];
} walk_queue;

// The linear index of this invocation in a pass over a list (an indirect dispatch of
// groups.x x groups.y workgroups: wavefront_args.comp).
uint wave_index() {
    return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * WAVE_GROUP
        + gl_LocalInvocationIndex;
}

// The workgroups that cover `count` invocations, as (x, y, 1): x at most 32768 (every device
// allows 65535 per dimension), y what remains.
uvec4 wave_groups(uint count) {
    uint groups = (count + WAVE_GROUP - 1u) / WAVE_GROUP;
    uint x = min(groups, 32768u);
    return uvec4(x, x == 0u ? 0u : (groups + x - 1u) / x, 1u, 0u);
}

// Pixel `pixel`'s n candidates (candidates.glsl's arrays) into its records.
void store_candidates(uint pixel, int n) {
    uint first = pixel * uint(MAX_CANDIDATES);
    for (int i = 0; i < n; ++i) {
        CandidateRecord r;
        r.N = cand_N[i];
        r.G1 = cand_G1[i];
        r.G2 = cand_G2[i];
        r.ids = uvec4(cand[i], 0u, 0u);
        candidates.records[first + uint(i)] = r;
    }
}

// Pixel `pixel`'s n candidates' planes back into candidates.glsl's arrays (what
// sample_direct reads).
void load_planes(uint pixel, int n) {
    int first = int(pixel) * MAX_CANDIDATES * 4;
    for (int i = 0; i < n; ++i) {
        int r = first + 4 * i;
        cand_N[i] = texelFetch(candidate_texels, r);
        cand_G1[i] = texelFetch(candidate_texels, r + 1);
        cand_G2[i] = texelFetch(candidate_texels, r + 2);
    }
}

// And the rest of the candidates the bits of `which` name, of the pixel at screen position p:
// their ids, rays and eye (what a hit's shading and a walk read).
void load_rays(uint pixel, ivec2 p, uint which) {
    int first = int(pixel) * MAX_CANDIDATES * 4;
    vec3 dv0 = screen_ray(vec2(p) + 0.5);
    while (which != 0u) {
        int i = findLSB(which);
        which &= which - 1u;
        cand[i] = texelFetch(candidate_ids, first + 4 * i + 3).xy;
        candidate_rays(i, dv0);
    }
}

// The pixel of this invocation in a pass over the band's pixels (8 x 8 tiles), and its index
// in the buffers.
ivec2 band_pixel() {
    return ivec2(gl_GlobalInvocationID.xy) + ivec2(0, int(push.object));
}

uint band_index(ivec2 p) {
    return uint((p.y - int(push.object)) * imageSize(visibility).x + p.x);
}

// A sample-list entry: its pixel (index in the band and screen position), j, K and n.
struct SampleEntry {
    uint pixel;
    ivec2 p;
    int j, k, n;
};

SampleEntry sample_entry(uint s) {
    uvec2 e = texelFetch(sample_texels, int(s)).xy;
    SampleEntry x;
    x.pixel = e.x;
    uint width = uint(imageSize(visibility).x);
    x.p = ivec2(e.x % width, e.x / width + push.object);
    x.j = int(e.y & 0xffu);
    x.k = int((e.y >> 8u) & 0xffu);
    x.n = int(e.y >> 16u);
    return x;
}

// Sample x's screen offset from its pixel centre (the fused pass's, sample for sample).
vec2 entry_offset(SampleEntry x) {
    float rotation = PATTERN == 1 ? pixel_rotation(uvec2(vec2(x.p) + 0.5)) : 0.0;
    return push.radius * disk_sample(x.j, x.k, rotation);
}

// Sample s's result: the radiance where it hit (the background, 0, where not) and its flags.
void store_result(uint s, SampleSeen seen, vec3 radiance, bool walked, uint walks) {
    float flags = float((seen.hit >= 0 ? 1u : 0u) + (walked ? 2u : 0u) + 4u * walks);
    sample_results.results[s] = vec4(seen.hit >= 0 ? radiance : vec3(0.0), flags);
}

#endif
