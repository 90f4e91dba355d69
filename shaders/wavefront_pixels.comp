#version 450
// The wavefront candidate walk's first pass (include/wavefront.glsl): per pixel of the band,
// over 8 x 8 tiles, its candidates (gather_candidates) kept in its records and its sample count K
// (pixel_samples: K, or `--samples auto`'s estimate), and for its K samples a range of the
// sample list: a prefix sum of the tile's counts in workgroup memory, the tile's base taken by
// one atomic add (tiles land in the list in whatever order they run; the image does not
// depend on it, as the resolve sums each pixel's samples in their own order).
#extension GL_EXT_samplerless_texture_functions : require
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

#include "include/candidates.glsl"
#include "include/wavefront.glsl"

shared uint tile_counts[64];
shared uint tile_base;

void main() {
    ivec2 p = band_pixel();
    bool here = all(lessThan(p, imageSize(visibility)));
    uint pixel = band_index(p);
    int n = 0, k = 0;
    bool mixed = false;
    if (here) {
        n = gather_candidates(p, mixed);
        if (n > 0) {
            k = pixel_samples(n, mixed, instance_record(cand[0].x));
            store_candidates(pixel, n);
        }
    }
#ifdef K_MAP
    // The map of K needs no samples taken (the resolve writes K).
    uint taken = 0u;
#else
    uint taken = uint(k);
#endif
    uint li = gl_LocalInvocationIndex;
    tile_counts[li] = taken;
    barrier();
    if (li == 0u) {
        uint sum = 0u;
        for (uint i = 0u; i < 64u; ++i) {
            uint c = tile_counts[i];
            tile_counts[i] = sum;
            sum += c;
        }
        tile_base = sum > 0u ? atomicAdd(wave.samples, sum) : 0u;
    }
    barrier();
    if (!here) {
        return;
    }
    uint first = tile_base + tile_counts[li];
    // Guard (the list's end): the renderer sizes the list for every pixel at K samples, so
    // no range runs past it; one that would is refused whole (the pixel then background)
    // rather than written past the buffer.
    if (first + taken > uint(sample_list.entries.length())) {
        taken = 0u;
        n = 0;
    }
    pixel_ranges.pixels[pixel] = uvec4(first, uint(k), uint(n) | (mixed ? 256u : 0u), 0u);
    uint packed = (uint(k) << 8u) | (uint(n) << 16u);
    for (uint j = 0u; j < taken; ++j) {
        sample_list.entries[first + j] = uvec2(pixel, packed | j);
    }
}
