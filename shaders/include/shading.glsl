// Formula (1) of METHOD.md: Blinn-Phong, linear radiance.
//   I = Ia*ka + sum_l Il * (kd * max(N.L, 0) + ks * max(N.H, 0)^n),  H = (L + V) / |L + V|
// with the specular term 0 where N.L <= 0. Mirrors engine/src/shading.rs.
#ifndef SHADING_GLSL
#define SHADING_GLSL
#include "frame.glsl"

// P: view-space surface point, N: unit normal, n: shininess.
vec3 shade_with_shininess(vec3 P, vec3 N, Object o, float n) {
    vec3 V = normalize(-P);
    vec3 color = frame.ambient.rgb * o.ka.rgb;
    for (uint i = 0u; i < frame.counts.x; ++i) {
        Light l = frame.lights[i];
        vec3 L = l.position.w == 0.0 ? l.position.xyz : normalize(l.position.xyz - P);
        float ndl = dot(N, L);
        if (ndl <= 0.0) {
            continue;
        }
        float spec = 0.0;
        vec3 lv = L + V;
        float lv2 = dot(lv, lv);
        // Guard: the eye exactly opposite the light (L + V = 0) leaves H undefined; no
        // highlight there (it can only happen where N.V < 0, a surface seen from behind).
        if (lv2 > 1e-12) {
            float ndh = max(dot(N, lv * inversesqrt(lv2)), 0.0);
            // Guard: pow(0, 0) is undefined in GLSL; 0^0 is taken as 1 (shininess 0 means a
            // constant specular term), 0^n = 0 otherwise.
            spec = ndh > 0.0 ? pow(ndh, n) : (n == 0.0 ? 1.0 : 0.0);
        }
        color += l.intensity.rgb * (o.kd.rgb * ndl + o.ks_shininess.rgb * spec);
    }
    return color;
}

vec3 shade(vec3 P, vec3 N, Object o) {
    return shade_with_shininess(P, N, o, o.ks_shininess.a);
}

#endif
