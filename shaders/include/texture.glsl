// Albedo textures (issue 27): the texture array, its two samplers and the per-triangle texture
// coordinates of the scene set (engine/src/render/gpu_textures.rs), compiled in with TEXTURED
// (a textured scene's pipelines). The albedo multiplies the material's kd and ka (formula (1)
// with kd(X) = kd * albedo(uv(X))). Texel values are linear: the array's format is sRGB,
// decoded before filtering. The CPU side's fetch: engine/src/scene/texture.rs.
#ifndef TEXTURE_GLSL
#define TEXTURE_GLSL
#include "frame.glsl"

// `--texture-filter`: 0 = trilinear, 1 = anisotropic (the device's, up to 16x; trilinear where
// it has none), 2 = auto: anisotropic for a pixel's one fetch, trilinear for each of a
// footprint's samples. A constant of every pipeline that fetches (FootprintConstants and
// InterpolatedConstants share its id).
layout(constant_id = 13) const int TEXTURE_FILTER = 2; // 0 = trilinear, 1 = anisotropic, 2 = auto

#ifdef TEXTURED
layout(set = 1, binding = 16) uniform samplerBuffer triangle_uvs;
layout(set = 1, binding = 17) uniform sampler2DArray albedo_trilinear;
layout(set = 1, binding = 18) uniform sampler2DArray albedo_anisotropic;

// Triangle t's texture coordinates at A, B and C (two texels: (uA, vA, uB, vB), (uC, vC)).
void triangle_uv_corners(uint t, out vec2 a, out vec2 b, out vec2 c) {
    vec4 ab = texelFetch(triangle_uvs, int(t) * 2);
    a = ab.xy;
    b = ab.zw;
    c = texelFetch(triangle_uvs, int(t) * 2 + 1).xy;
}

// The albedo of object o (its layer in ka.w; -1: untextured, albedo 1) at uv, the texture
// filtered over the parallelogram the screen-space gradients gx, gy of uv span (textureGrad:
// its level of detail from them, and with the anisotropic sampler its anisotropy); `one`: the
// pixel's only fetch (else one of a footprint's samples).
vec3 albedo(Object o, vec2 uv, vec2 gx, vec2 gy, bool one) {
    if (o.ka.w < 0.0) {
        return vec3(1.0);
    }
    vec3 p = vec3(uv, o.ka.w);
#ifdef DEFERRED
    // Auto is trilinear in the deferred shading pass: on lavapipe an anisotropic textureGrad
    // in a compute shader filters by some other derivatives than the ones given (deferred
    // Phong worse than forward Phong with it, equal to it trilinear: BENCHMARKS.md,
    // "Textures").
    bool anisotropic = TEXTURE_FILTER == 1;
#else
    bool anisotropic = TEXTURE_FILTER == 1 || (TEXTURE_FILTER == 2 && one);
#endif
    return anisotropic ? textureGrad(albedo_anisotropic, p, gx, gy).rgb
                       : textureGrad(albedo_trilinear, p, gx, gy).rgb;
}

// Object o's record with the albedo `a` applied to its kd and ka.
Object with_albedo(Object o, vec3 a) {
    o.ka.rgb *= a;
    o.kd.rgb *= a;
    return o;
}
#endif

#endif
