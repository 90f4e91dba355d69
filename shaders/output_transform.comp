#version 450
// The output transform of a presented frame: each pixel's radiance times 2^EV through a tone
// curve, clamped to [0, 1] (display-linear; the blit into an sRGB swapchain image encodes it).
// The f64 twin, and where each curve and constant comes from: engine/src/tonemap.rs
// (OutputTransform::apply); the matrices are written as rows there and here.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba32f) uniform readonly image2D radiance;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D display;
// scale: 2^EV; tonemap: 0 none, 1 aces, 2 agx, 3 pbr-neutral (Tonemap's order).
layout(push_constant) uniform Push { float scale; uint tonemap; } push;

// The largest radiance the curves take (MAX_TONE_INPUT in tonemap.rs is 1e30, beyond f32's
// squares; here 1e18, whose square is inside f32): every curve is at its white long before.
const float MAX_TONE_INPUT = 1e18;

vec3 rows(vec3 r0, vec3 r1, vec3 r2, vec3 v) {
    return vec3(dot(r0, v), dot(r1, v), dot(r2, v));
}

// Hill's ACES fit (RRT + sRGB ODT).
vec3 aces_fitted(vec3 x) {
    vec3 v = rows(vec3(0.59719, 0.35458, 0.04823), vec3(0.07600, 0.90834, 0.01566),
                  vec3(0.02840, 0.13383, 0.83777), x);
    // v >= 0, so the denominator is at least 0.238081.
    v = (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081);
    return rows(vec3(1.60475, -0.53108, -0.07367), vec3(-0.10208, 1.10813, -0.00605),
                vec3(-0.00327, -0.07276, 1.07602), v);
}

// Sobotka's AgX base, minimal fit.
vec3 agx(vec3 x) {
    const float MIN_EV = -12.47393, MAX_EV = 4.026069;
    vec3 v = rows(vec3(0.842479062253094, 0.0784335999999992, 0.0792237451477643),
                  vec3(0.0423282422610123, 0.878468636469772, 0.0791661274605434),
                  vec3(0.0423756549057051, 0.0784336, 0.879142973793104), x);
    // log2 is undefined at 0 in GLSL: the floor keeps it defined, and changes no value (the
    // clamp takes anything under 2^MIN_EV to MIN_EV; AGX_FLOOR in tonemap.rs).
    vec3 t = (clamp(log2(max(v, vec3(1e-10))), MIN_EV, MAX_EV) - MIN_EV) / (MAX_EV - MIN_EV);
    vec3 t2 = t * t, t4 = t2 * t2;
    v = 15.5 * t4 * t2 - 40.14 * t4 * t + 31.96 * t4 - 6.868 * t2 * t + 0.4298 * t2
        + 0.1191 * t - 0.00232;
    v = rows(vec3(1.19687900512017, -0.0980208811401368, -0.0990297440797205),
             vec3(-0.0528968517574562, 1.15190312990417, -0.0989611768448433),
             vec3(-0.0529716355144438, -0.0980434501171241, 1.15107367264116), v);
    return pow(max(v, vec3(0.0)), vec3(2.2));
}

// Khronos PBR Neutral.
vec3 pbr_neutral(vec3 c) {
    const float START_COMPRESSION = 0.8 - 0.04;
    const float DESATURATION = 0.15;
    float low = min(c.r, min(c.g, c.b));
    float offset = low < 0.08 ? low - 6.25 * low * low : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < START_COMPRESSION) {
        return c;
    }
    const float d = 1.0 - START_COMPRESSION;
    // peak >= START_COMPRESSION: the denominators are at least 0.24 and 0.76.
    float new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    c *= new_peak / peak;
    float g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    return mix(c, vec3(new_peak), g);
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(display)))) {
        return;
    }
    vec4 r = imageLoad(radiance, p);
    vec3 x = r.rgb * push.scale;
    // As OutputTransform::apply (TONE_INPUT in tonemap.rs): NaN and negative values are 0 (a
    // NaN fails x > 0), infinite ones MAX_TONE_INPUT.
    x = vec3(x.r > 0.0 ? min(x.r, MAX_TONE_INPUT) : 0.0, x.g > 0.0 ? min(x.g, MAX_TONE_INPUT) : 0.0,
             x.b > 0.0 ? min(x.b, MAX_TONE_INPUT) : 0.0);
    vec3 y = push.tonemap == 1u ? aces_fitted(x)
           : push.tonemap == 2u ? agx(x)
           : push.tonemap == 3u ? pbr_neutral(x)
           : x;
    imageStore(display, p, vec4(clamp(y, 0.0, 1.0), r.a));
}
