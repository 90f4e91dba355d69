#version 450
// The wavefront candidate walk's resolve (include/wavefront.glsl): per pixel of the band,
// over 8 x 8 tiles, its K samples' results summed in sample order (as the fused pass sums them: the
// background adds 0), the radiance their mean and alpha the fraction that hit; a pixel with
// no candidate is the background (0). With COUNT_FRAGMENTS the pixel's counts, as the fused
// pass counts them.
#extension GL_EXT_samplerless_texture_functions : require
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

#include "include/candidates.glsl"
#include "include/wavefront.glsl"

void main() {
    ivec2 p = band_pixel();
    if (any(greaterThanEqual(p, imageSize(visibility)))) {
        return;
    }
    uvec4 range = pixel_ranges.pixels[band_index(p)];
    uint k = range.y, n = range.z & 0xffu;
    bool mixed = (range.z & 256u) != 0u;
    vec4 result = vec4(0.0);
    if (n > 0u) {
#ifdef K_MAP
        // The map of K: no samples were taken (wavefront_pixels.comp).
        imageStore(radiance_out, p, vec4(float(k), 0.0, 0.0, 1.0));
        return;
#endif
        vec3 sum = vec3(0.0);
        uint hits = 0u, walked = 0u, walks = 0u;
        for (uint j = 0u; j < k; ++j) {
            vec4 r = texelFetch(result_texels, int(range.x + j));
            uint flags = uint(r.w);
            sum += r.rgb;
            hits += flags & 1u;
            walked += (flags >> 1u) & 1u;
            walks += flags >> 2u;
        }
        result = vec4(sum / float(k), float(hits) / float(k));
        count_candidate_walk(n, mixed, k, walked, k - hits, walks);
    }
    imageStore(radiance_out, p, result);
}
