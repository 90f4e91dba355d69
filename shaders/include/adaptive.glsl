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

// The range of a spot light's cone factor clamp(x, 0, 1)^2 over a footprint whose points are
// within `reach` (view space) of P, for the light `l` at distance `dist` in direction L from
// P: seen from the light the footprint spans an angle of at most reach / dist, and cos of the
// angle to the cone's axis moves by no more than that angle, so x (the cosine times the
// scale, plus the offset) moves by at most scale * reach / dist either way; the factor is
// monotone in x. Mirrors spot_range (engine/src/method/adaptive.rs).
float spot_range(Light l, vec3 L, float dist, float reach) {
    float scale = length(l.spot.xyz);
    float x = dot(l.spot.xyz, -L) + l.spot.w;
    // No guard is needed on dist: light_at lit P, so dist^2 > MIN_LIGHT_DIRECTION2
    // (LIGHT_AT_POINT) and dx is finite (scale <= 1000); the clamps bound the range by 1.
    float dx = scale * reach / dist;
    float lo = clamp(x - dx, 0.0, 1.0), hi = clamp(x + dx, 0.0, 1.0);
    return hi * hi - lo * lo;
}

// How far formula (1) can vary (the largest channel, radiance units) for a view-space point P
// whose unit normal is within the angle delta of N (given as cos delta, the smallest cosine
// between N and the normals at the ends of the footprint's axes), over a footprint whose
// points are within `reach` of P (view space): the diffuse and specular lobes' ranges over
// that cone, per light, and for a spot light the range of its cone factor over the footprint
// times the most its lobes give (kd + ks, the falloff at P), summed. The view and light
// vectors are otherwise taken as constant over the footprint (a pixel's footprint is small
// against the distances; a spot's cone edge is not: its factor can go from 1 to 0 inside one
// footprint on a surface whose normal does not turn).
float shading_range(vec3 P, vec3 N, float cos_delta, float reach, Object o) {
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
        // Only where the frame has a spot light (a uniform branch: the other scenes' estimate
        // costs what it did).
        if (frame.counts.z > 0u && frame.lights[i].position.w == 2.0) {
            Light l = frame.lights[i];
            vec3 d = l.position.xyz - P;
            float d2 = dot(d, d);
            vec3 If = l.intensity.rgb * (l.intensity.w != 0.0 ? light_falloff(d2, l.intensity.w) : 1.0);
            vec3 k = (o.kd.rgb + o.ks_shininess.rgb) * If;
            range += max(k.r, max(k.g, k.b)) * spot_range(l, L, sqrt(d2), reach);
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
