#version 450
// The deferred pipeline's shading pass (`--pipeline deferred`): one invocation per pixel over
// 8 x 8 tiles, shading the surface the visibility pass found under the pixel centre
// (visibility.frag: its object record, triangle and depth) with the forward fragment stage's
// own footprint shading (include/footprint_shading.glsl, compiled with DEFERRED: no coverage
// mask, the enlarged triangle from the record), so with the centre's triangle as the only
// candidate it gives the forward image wherever the centre is covered. A pixel whose centre
// sees no surface is background (radiance 0, alpha 0). Every pixel runs once, whatever the
// triangles' sizes: the forward stage's lanes that small triangles leave empty are gone.
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 2, binding = 0, rgba32ui) uniform readonly uimage2D visibility;
layout(set = 2, binding = 1, rgba32f) uniform writeonly image2D radiance_out;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(visibility)))) {
        return;
    }
    uvec4 seen = imageLoad(visibility, p);
    vec4 result = vec4(0.0);
    if (seen.x != 0u) {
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
