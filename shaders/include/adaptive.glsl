// The adaptive sample count (`--samples auto`): from the pixel centre's data, how much the
// shading (1) can vary over the footprint, and so how many samples the footprint needs.
// Mirrors engine/src/method/adaptive.rs.
#ifndef ADAPTIVE_GLSL
#define ADAPTIVE_GLSL
#include "frame.glsl"

const float ADAPTIVE_PI = 3.14159265358979324;

// The range of max(cos t, 0)^p for t in [theta - delta, theta + delta] (clipped to [0, pi]):
// cos falls on [0, pi], so the range is its value at the lower end minus that at the upper.
// max(cos, 0)^p is taken as 0 where cos <= 0 (that part of (1) is 0 there), so p = 0 gives
// a constant 1 in front of the surface and no 0^0.
float lobe_range(float theta, float delta, float p) {
    float lo = cos(max(theta - delta, 0.0));
    float hi = cos(min(theta + delta, ADAPTIVE_PI));
    float a = lo > 0.0 ? pow(lo, p) : 0.0;
    float b = hi > 0.0 ? pow(hi, p) : 0.0;
    return a - b;
}

// How far formula (1) can vary (the largest channel, radiance units) for a view-space point P
// whose unit normal is within `delta` radians of N: the diffuse and specular lobes' ranges
// over that cone, per light, summed. The view and light vectors are taken as constant over
// the footprint (a pixel's footprint is small against the distances).
float shading_range(vec3 P, vec3 N, float delta, Object o) {
    vec3 V = normalize(-P);
    float range = 0.0;
    for (uint i = 0u; i < frame.counts.x; ++i) {
        Light l = frame.lights[i];
        vec3 L = l.position.w == 0.0 ? l.position.xyz : normalize(l.position.xyz - P);
        vec3 kd = o.kd.rgb * l.intensity.rgb, ks = o.ks_shininess.rgb * l.intensity.rgb;
        float theta_l = acos(clamp(dot(N, L), -1.0, 1.0));
        range += max(kd.r, max(kd.g, kd.b)) * lobe_range(theta_l, delta, 1.0);
        vec3 lv = L + V;
        // No highlight where the light is behind the whole cone, or opposite the eye (H
        // undefined; as HALF_VECTOR in shading.glsl).
        if (theta_l - delta < 0.5 * ADAPTIVE_PI && dot(lv, lv) > 1e-12) {
            float theta_h = acos(clamp(dot(N, normalize(lv)), -1.0, 1.0));
            range += max(ks.r, max(ks.g, ks.b)) * lobe_range(theta_h, delta, o.ks_shininess.a);
        }
    }
    return range;
}

// The sample count for a shading range: the smallest power of two k with range / k at most
// the tolerance (the K-sample average's error taken as the range over K), from 1 up to
// `max_k`. A range that is not a number (it cannot be, but rounding is no proof) takes the
// most samples.
int adaptive_samples(float range, float tolerance, int max_k) {
    if (!(range == range)) {
        return max_k;
    }
    int k = 1;
    while (k < max_k && float(k) * tolerance < range) {
        k *= 2;
    }
    return min(k, max_k);
}

#endif
