// Formula (1) of METHOD.md: Blinn-Phong, linear radiance.
//   I = Ia*ka + sum_l Il * (kd * max(N.L, 0) + ks * max(N.H, 0)^n),  H = (L + V) / |L + V|
// with the specular term 0 where N.L <= 0. Mirrors engine/src/shading.rs.
#ifndef SHADING_GLSL
#define SHADING_GLSL
#include "frame.glsl"

// The specular factor max(N.H, 0)^n of (1), H = (L + V) / |L + V|, for unit N, L and V.
float blinn_phong_specular(vec3 N, vec3 L, vec3 V, float n) {
    vec3 lv = L + V;
    float lv2 = dot(lv, lv);
#ifndef NO_GUARD_HALF_VECTOR
    // Guard (HALF_VECTOR): the eye (nearly) opposite the light, |L + V| below 1e-6, leaves H
    // undefined (0/0) or made of rounding noise; no highlight there (it can only happen where
    // N.V < 0, a surface seen from behind).
    if (!(lv2 > 1e-12)) {
        return 0.0;
    }
#endif
    float ndh = max(dot(N, lv * inversesqrt(lv2)), 0.0);
#ifndef NO_GUARD_ZERO_POW_ZERO
    // Guard (ZERO_POW_ZERO): pow(0, 0) is undefined in GLSL; 0^0 is taken as 1 (shininess 0
    // means a constant specular term), 0^n = 0 otherwise.
    if (!(ndh > 0.0)) {
        return n == 0.0 ? 1.0 : 0.0;
    }
#endif
    return pow(ndh, n);
}

// Geometric specular antialiasing (Kaplanyan et al. 2016, Tokuyoshi & Kaplanyan 2019/2021):
// the Blinn-Phong lobe widened by the normal's screen-space variance
// `variance` = |dN/dx|^2 + |dN/dy|^2: alpha'^2 = alpha^2 + min(sigma2 variance, kappa), with
// alpha^2 = 2 / (n + 2); returns the widened shininess n' = 2 / alpha'^2 - 2.
float specaa_shininess(float n, float variance, float sigma2, float kappa) {
    float widen = sigma2 * variance;
#ifndef NO_GUARD_SPECAA_KAPPA
    // Clamp (SPECAA_KAPPA), the method's own: the widening is at most kappa, so a huge
    // normal variance (a silhouette, a crease) does not wipe the highlight out.
    widen = min(widen, kappa);
#endif
    float alpha2 = 2.0 / (n + 2.0) + widen;
#ifndef NO_GUARD_SPECAA_ROUGHEST
    // Guard (SPECAA_ROUGHEST): alpha'^2 <= 1, so n' >= 0. A low shininess (n = 0 is
    // alpha^2 = 1 already) plus any widening would give a negative exponent: pow(N.H, n') > 1,
    // infinite at N.H = 0.
    alpha2 = min(alpha2, 1.0);
#endif
    return 2.0 / alpha2 - 2.0;
}

// The energy the widened lobe keeps. The lobe (N.H)^n of (1) is not normalised: over the
// hemisphere of half-vectors, with the projected measure the highlight's energy is
//   int_0^{2 pi} int_0^{pi/2} cos^n(theta) cos(theta) sin(theta) dtheta dphi = 2 pi / (n + 2),
// so widening n to n' alone would brighten every highlight by (n + 2) / (n' + 2). The
// normalised distributions the presets come from (GGX in Filament, Godot, Tokuyoshi and
// Kaplanyan) keep their energy, so the specular term is scaled by the ratio of the
// normalisations, (n' + 2) / (n + 2) = alpha^2 / alpha'^2, which is 1 where the normal does
// not vary (n' = n: a flat plane renders exactly as Phong). n >= 0 (the scene loader rejects a
// negative shininess) keeps n + 2 >= 2, so the ratio has no vanishing denominator.
float specaa_energy(float n, float n_widened) {
    return (n_widened + 2.0) / (n + 2.0);
}

// P: view-space surface point, N: unit normal, n: shininess, ks_scale: a factor on ks (the
// energy of a widened lobe, specaa_energy; 1 for formula (1) as it stands).
vec3 shade_with_lobe(vec3 P, vec3 N, Object o, float n, float ks_scale) {
    vec3 V = normalize(-P);
    vec3 color = frame.ambient.rgb * o.ka.rgb;
    for (uint i = 0u; i < frame.counts.x; ++i) {
        Light l = frame.lights[i];
        vec3 L = l.position.w == 0.0 ? l.position.xyz : normalize(l.position.xyz - P);
        float ndl = dot(N, L);
        if (ndl <= 0.0) {
            continue;
        }
        float spec = blinn_phong_specular(N, L, V, n);
        color += l.intensity.rgb * (o.kd.rgb * ndl + (ks_scale * o.ks_shininess.rgb) * spec);
    }
    return color;
}

vec3 shade(vec3 P, vec3 N, Object o) {
    return shade_with_lobe(P, N, o, o.ks_shininess.a, 1.0);
}

#endif
