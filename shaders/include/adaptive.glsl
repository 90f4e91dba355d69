// The adaptive sample count (`--samples auto`): from the pixel centre's data, how much the
// shading (1) can vary over the footprint, and so how many samples the footprint needs.
// Mirrors engine/src/method/adaptive.rs.
#ifndef ADAPTIVE_GLSL
#define ADAPTIVE_GLSL
#include "frame.glsl"

// The cosines of the ends of [theta - delta, theta + delta] clipped to [0, pi], from
// x = cos theta and cos delta, sin delta (cos(theta -+ delta) = x cos delta +- sin theta
// sin delta): 1 where theta <= delta, -1 where theta + delta >= pi. No acos or cos.
vec2 cone_ends(float x, float cd, float sd) {
    float st = sqrt(max(1.0 - x * x, 0.0));
    return vec2(x >= cd ? 1.0 : x * cd + st * sd, x <= -cd ? -1.0 : x * cd - st * sd);
}

// The range of max(cos t, 0)^p for t between the cone's ends (their cosines `ends`, from
// cone_ends): cos falls on [0, pi], so the range is its value at the lower end minus that at
// the upper. max(cos, 0)^p is taken as 0 where cos <= 0 (that part of (1) is 0 there), so
// p = 0 gives a constant 1 in front of the surface and no 0^0.
float lobe_range(vec2 ends, float p) {
    float a = ends.x > 0.0 ? pow(ends.x, p) : 0.0;
    float b = ends.y > 0.0 ? pow(ends.y, p) : 0.0;
    return a - b;
}

// How far formula (1) can vary (the largest channel, radiance units) for a view-space point P
// whose unit normal is within the angle delta of N (given as cos delta, the smallest cosine
// between N and the normals at the ends of the footprint's axes): the diffuse and specular
// lobes' ranges over that cone, per light, summed. The view and light vectors are taken as
// constant over the footprint (a pixel's footprint is small against the distances).
float shading_range(vec3 P, vec3 N, float cos_delta, Object o) {
    vec3 V = normalize(-P);
    float cd = clamp(cos_delta, -1.0, 1.0);
    float sd = sqrt(1.0 - cd * cd);
    float range = 0.0;
    for (uint i = 0u; i < frame.counts.x; ++i) {
        vec3 L, Il;
        if (!light_at(frame.lights[i], P, L, Il)) {
            continue;
        }
        vec3 kd = o.kd.rgb * Il, ks = o.ks_shininess.rgb * Il;
        vec2 ends_l = cone_ends(clamp(dot(N, L), -1.0, 1.0), cd, sd);
        range += max(kd.r, max(kd.g, kd.b)) * lobe_range(ends_l, 1.0);
        vec3 lv = L + V;
        // No highlight where the light is behind the whole cone (its nearer end's cosine is
        // not positive), or opposite the eye (H undefined; as HALF_VECTOR in shading.glsl).
        if (ends_l.x > 0.0 && dot(lv, lv) > 1e-12) {
            vec2 ends_h = cone_ends(clamp(dot(N, normalize(lv)), -1.0, 1.0), cd, sd);
            range += max(ks.r, max(ks.g, ks.b)) * lobe_range(ends_h, o.ks_shininess.a);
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
