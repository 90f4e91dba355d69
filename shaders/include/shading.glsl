// Formula (1) of METHOD.md: Blinn-Phong, linear radiance.
//   I = Ia*ka + sum_l Il * (kd * max(N.L, 0) + ks * max(N.H, 0)^n),  H = (L + V) / |L + V|
// with the specular term 0 where N.L <= 0, and Il a point light's intensity times its falloff
// where it has one (light_falloff). Mirrors engine/src/method/shading.rs.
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

// The nearest distance at which a point light's falloff is evaluated (scene units;
// engine/src/scene/mod.rs, MIN_LIGHT_DISTANCE).
const float MIN_LIGHT_DISTANCE = 1e-2;

// A point light's falloff at squared distance d2, for the code w of its record
// (Light.intensity.w, never 0 here): inverse-square 1 / d^2, and with a range r = w > 0 the
// window (1 - (d / r)^4)^2 clamped to [0, 1], which ends the light smoothly at r (w < 0: no
// range). Mirrors Falloff::factor (engine/src/scene/mod.rs).
float light_falloff(float d2, float w) {
#ifndef NO_GUARD_LIGHT_DISTANCE
    // Guard (LIGHT_DISTANCE): a surface point at the light, d -> 0, where 1 / d^2 overflows
    // f32 (inf, and inf * 0 = NaN where a reflectance is 0); points nearer than
    // MIN_LIGHT_DISTANCE are lit as at that distance, at most 10^4 times the intensity.
    d2 = max(d2, MIN_LIGHT_DISTANCE * MIN_LIGHT_DISTANCE);
#endif
    float window = 1.0;
    if (w > 0.0) {
        // q = d / r, not d^4 / r^4: neither power overflows for far points or long ranges
        // (q^4 may: inf, and the window is then 0, as it should be).
        float q = sqrt(d2) / w;
        float x = clamp(1.0 - q * q * q * q, 0.0, 1.0);
        window = x * x;
    }
    return window / d2;
}

// The nearest distance, squared, at which a point light has a direction (f32 cannot resolve a
// direction nearer, and the engine's f64 twin takes the same bound: LIGHT_AT_POINT).
const float MIN_LIGHT_DIRECTION2 = 1e-24;

// Light `l` seen from view-space point P: the unit direction L towards it and the intensity
// Il that reaches P (a point light's falloff applied, and a spot light's cone); false where P
// is at a point or spot light, which then lights nothing. Mirrors ViewLight::at
// (engine/src/method/shading.rs).
bool light_at(Light l, vec3 P, out vec3 L, out vec3 Il) {
    Il = l.intensity.rgb;
    if (l.position.w == 0.0) {
        L = l.position.xyz;
        return true;
    }
    vec3 d = l.position.xyz - P;
    float d2 = dot(d, d);
#ifndef NO_GUARD_LIGHT_AT_POINT
    // Guard (LIGHT_AT_POINT): a surface point at a point light, d = 0 (or below f32's
    // resolution), has no direction towards it: normalize(0) is 0/0, NaN in N.L, and a NaN
    // N.L passes the N.L <= 0 test, so the pixel would be NaN. Such a light lights nothing.
    if (!(d2 > MIN_LIGHT_DIRECTION2)) {
        L = vec3(0.0);
        return false;
    }
#endif
    L = normalize(d);
    if (l.intensity.w != 0.0) {
        Il *= light_falloff(d2, l.intensity.w);
    }
    if (l.position.w == 2.0) {
        // A spot light's cone (KHR_lights_punctual): clamp(dot(direction, -L) scale + offset,
        // 0, 1)^2, the scale folded into the direction. The scale is at most 1000 (the
        // specification's max(1e-3, cos inner - cos outer), SPOT_CONE in
        // engine/src/scene/light.rs), so the sum is finite. Mirrors spot_attenuation there.
        float a = clamp(dot(l.spot.xyz, -L) + l.spot.w, 0.0, 1.0);
        Il *= a * a;
    }
    return true;
}

// P: view-space surface point, N: unit normal, n: shininess, ks_scale: a factor on ks (the
// energy of a widened lobe, specaa_energy; 1 for formula (1) as it stands).
vec3 shade_with_lobe(vec3 P, vec3 N, Object o, float n, float ks_scale) {
    vec3 V = normalize(-P);
    vec3 color = frame.ambient.rgb * o.ka.rgb;
    for (uint i = 0u; i < frame.counts.x; ++i) {
        vec3 L, Il;
        if (!light_at(frame.lights[i], P, L, Il)) {
            continue;
        }
        float ndl = dot(N, L);
        if (ndl <= 0.0) {
            continue;
        }
        float spec = blinn_phong_specular(N, L, V, n);
        color += Il * (o.kd.rgb * ndl + (ks_scale * o.ks_shininess.rgb) * spec);
    }
    return color;
}

vec3 shade(vec3 P, vec3 N, Object o) {
    return shade_with_lobe(P, N, o, o.ks_shininess.a, 1.0);
}

#endif
