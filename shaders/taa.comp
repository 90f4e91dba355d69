#version 450
// Temporal antialiasing's resolve (`--taa`; engine/src/render/taa.rs): this frame's image,
// rendered from a camera jittered by a sub-pixel Halton (2, 3) offset, blended into the
// history of the frames before it, reprojected by depth and the camera's motion (and a moved
// object's pixels by the object's own: step 1).
//
// Per pixel p:
// 1. The surface point p's centre sees (the unjittered camera's ray through p + 0.5, at the
//    depth the jittered draw wrote at p) is mapped by `reproject` (the previous frame's
//    unjittered view-projection times the inverse of this frame's) to where the previous
//    frame saw it. Where the 3 x 3 neighbourhood reaches more than 10% nearer (a silhouette,
//    an occlusion contour), the nearest depth is taken instead ("closest depth" dilation,
//    Karis 2014): an edge pixel's own jittered sample flips between the two sides from
//    frame to frame, and the edge moves with the nearer side. Not everywhere: inside a
//    surface a neighbour's depth on p's ray is a point off the surface, misplaced by its
//    parallax (both measured: docs/benchmarks/taa.md, "Temporal antialiasing").
//    Where an object moved (push.motion, the motion pass of engine/src/render/motion.rs:
//    shaders/motion.frag), the place and the previous depth are its own instead: the motion
//    image holds, per pixel, where the surface its unjittered centre sees was the frame
//    before, and whether its object moved; dilated the same way, by the motion image's own
//    depths (a moving silhouette takes the motion of the nearer side).
// 2. The history is fetched there bilinearly, each of the four taps kept only where p's own
//    point's depth in the previous frame lies within the range of depths that frame stored
//    around the tap (its 3 x 3, widened by `params2.z` relative): at a silhouette the
//    jittered samples of both sides are in the range; where the previous frame saw only a
//    surface in front of the point (a disocclusion) or only one behind it, the tap is
//    another surface and is rejected. Off screen, or no tap kept: this frame alone.
//    Where all four taps are kept, the history is fetched by Catmull-Rom over the 4 x 4
//    texels instead (Karis 2014): a bilinear fetch blurs it a little every frame the camera
//    moves, and the blur compounds over the frames it remembers.
// 3. The history is clamped into the box mean +- gamma sigma of this frame's 3 x 3
//    neighbourhood in YCoCg (variance clipping's box, Salvi 2016, applied as a clamp, which
//    divides by nothing: Karis's clip towards the box's centre divides by the box's extent,
//    which a neighbourhood of one colour makes 0), widened to hold the pixel's own colour
//    (a pixel unlike its neighbours lies outside mean +- sigma, and a box without it would
//    pull a still image away from itself frame after frame); alpha (coverage) is clamped to
//    the neighbourhood's range.
// 4. result = mix(history, current, a), a = max(alpha, 1 / (n + 1)) where the history holds
//    n frames (kept beside its depth, counted up to 1 / alpha): the first frames after the
//    history starts (or is rejected) are averaged with equal weights, later ones blended
//    exponentially (alpha = 1 / the frames it remembers). Without the count the first frame,
//    one jittered sample, would keep (1 - alpha)^n of the weight (a quarter after 13 frames
//    at 0.1).
// Radiance stays linear (no tonemapped weighting): the result is compared with linear truth.
#extension GL_EXT_samplerless_texture_functions : require
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0, rgba32f) uniform readonly image2D current;
#ifdef DEPTH_MULTISAMPLED
layout(set = 0, binding = 1) uniform texture2DMS depth_image;
#else
layout(set = 0, binding = 1) uniform texture2D depth_image;
#endif
layout(set = 0, binding = 2, rgba32f) uniform readonly image2D history;
// The previous frame's range of view depths over each pixel's 3 x 3 (min, max) and the frames
// its history holds.
layout(set = 0, binding = 3, rgba32f) uniform readonly image2D history_depth;
layout(set = 0, binding = 4, rgba32f) uniform writeonly image2D result;
layout(set = 0, binding = 5, rgba32f) uniform writeonly image2D result_depth;
// The motion pass's image (shaders/motion.frag): (previous NDC x, y, previous view depth,
// view depth now), the last positive where the object moved, negative where it did not, 0
// where no object is; read only where push.motion is 1.
layout(set = 0, binding = 6, rgba32f) uniform readonly image2D motion;

// A pixel reprojects the nearest depth of its 3 x 3 neighbourhood, not its own, where its own
// is more than this many times the nearest (10% farther: a silhouette or occlusion contour).
// engine/src/render/taa.rs, DILATE_DEPTH (checked by tests/tests/interface.rs).
const float DILATE_DEPTH = 1.1;

// engine/src/render/interface.rs, TaaPush (its layout checked against this block).
layout(push_constant) uniform Push {
    mat4 reproject;        // this frame's NDC (x, y, depth, 1) -> the previous frame's clip
                           // space, divided by the point's view depth now
    float alpha;           // the current frame's weight
    float near;
    float far;
    float depth_agreement; // the depth agreement allowed (relative)
    float gamma;           // the variance box's half-width, standard deviations
    uint history_valid;    // 1: a history exists; 0: the first frame
    uint depth_scale;      // the depth target's scale s per axis
    uint clip;             // 1: clamp the history into the variance box
    uint motion;           // 1: some object moved; the motion image holds this frame's motion
    uint pad0;             // zeros, to the Rust struct's size (a multiple of 16 bytes)
    uint pad1;
    uint pad2;
} push;

vec3 to_ycocg(vec3 c) {
    return vec3(0.25 * c.r + 0.5 * c.g + 0.25 * c.b, 0.5 * c.r - 0.5 * c.b,
                -0.25 * c.r + 0.5 * c.g - 0.25 * c.b);
}

vec3 from_ycocg(vec3 c) {
    return vec3(c.x + c.y - c.z, c.x + c.z, c.x - c.y - c.z);
}

// The depth the draw wrote for pixel p (NDC, 0..1): SSAA's large target at the centre of
// p's s x s block; with MSAA, sample 0.
float ndc_depth(ivec2 p) {
#ifdef DEPTH_MULTISAMPLED
    return texelFetch(depth_image, p, 0).r;
#else
    int s = int(push.depth_scale);
    return texelFetch(depth_image, p * s + s / 2, 0).r;
#endif
}

// View-space depth (distance along -z) of NDC depth z: inverts Camera::projection's
// z = f (D - n) / ((f - n) D). The denominator is f - z (f - n) >= n > 0 for z in [0, 1]:
// no guard needed (the background, z = 1, is at the far plane, D = f).
float view_depth(float z) {
    float n = push.near, f = push.far;
    return n * f / (f - z * (f - n));
}

// Catmull-Rom weights of the texels at -1, 0, 1, 2 from the one below a point `f` (0..1)
// past it.
vec4 catmull_rom_weights(float f) {
    return vec4(f * (-0.5 + f * (1.0 - 0.5 * f)), 1.0 + f * f * (-2.5 + 1.5 * f),
                f * (0.5 + f * (2.0 - 1.5 * f)), f * f * (-0.5 + 0.5 * f));
}

// The history at texel q0 + f by Catmull-Rom over its 4 x 4 texels (the image's edge
// repeated); its negative lobes can overshoot, so the radiance is kept >= 0 and the
// coverage in [0, 1] (the clamp of step 3 bounds it further).
vec4 catmull_rom(ivec2 q0, vec2 f, ivec2 size) {
    vec4 wx = catmull_rom_weights(f.x), wy = catmull_rom_weights(f.y);
    vec4 sum = vec4(0.0);
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            ivec2 t = clamp(q0 + ivec2(i - 1, j - 1), ivec2(0), size - 1);
            sum += wx[i] * wy[j] * imageLoad(history, t);
        }
    }
    return vec4(max(sum.rgb, vec3(0.0)), clamp(sum.a, 0.0, 1.0));
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(result);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    vec4 c = imageLoad(current, p);
    // This frame's depths around p (NDC): p's own, the nearest (for the reprojection) and the
    // farthest; their view depths (monotonic in z) are the range stored for the next frame.
    float z_own = ndc_depth(p), z_near = z_own, z_far = z_own;
    for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
            float zn = ndc_depth(clamp(p + ivec2(i, j), ivec2(0), size - 1));
            z_near = min(z_near, zn);
            z_far = max(z_far, zn);
        }
    }
    float lo = view_depth(z_near), hi = view_depth(z_far), own = view_depth(z_own);
    float alpha = push.alpha;
    if (push.history_valid == 0u) {
        imageStore(result, p, c);
        imageStore(result_depth, p, vec4(lo, hi, 1.0, 0.0));
        return;
    }

    // 1. Where the previous frame saw the nearest surface point around p. The inverse
    // view-projection maps NDC to the world point divided by its view depth now (this
    // frame's clip w): times that depth, the previous frame's clip coordinates, whose w is
    // the point's view depth then.
    vec2 ndc = (vec2(p) + 0.5) / vec2(size) * 2.0 - 1.0;
    // The pixel's own depth, or where the neighbourhood reaches nearer than its own depth over
    // DILATE_DEPTH (a silhouette, an occlusion contour) the nearest (step 1).
    bool dilate = own > DILATE_DEPTH * lo;
    vec4 prev = push.reproject * vec4(ndc, dilate ? z_near : z_own, 1.0) * (dilate ? lo : own);
    vec2 q = (prev.xy / prev.w * 0.5 + 0.5) * vec2(size) - 0.5;
    // p's own surface point's view depth in the previous frame.
    float then = (push.reproject * vec4(ndc, z_own, 1.0)).w * own;
    if (push.motion != 0u) {
        // Step 1 by the objects' own motion: p's surface (the motion pass's, seen by the
        // unjittered centre), or where it is more than DILATE_DEPTH farther than the nearest
        // surface of the 3 x 3 (or there is none at p) that nearest one. A texel of an object
        // that moved (w > 0) gives the motion, its surface's offset since the frame before
        // (the previous place less the texel's own), applied at p; one of an object that did
        // not keeps the camera's reprojection above.
        vec4 m = imageLoad(motion, p);
        vec4 source = m;
        ivec2 at = p;
        float nearest = m.w != 0.0 ? abs(m.w) : 3.0e38; // no surface at p: any is nearer
        for (int j = -1; j <= 1; ++j) {
            for (int i = -1; i <= 1; ++i) {
                ivec2 t = clamp(p + ivec2(i, j), ivec2(0), size - 1);
                vec4 mn = imageLoad(motion, t);
                if (mn.w != 0.0 && abs(mn.w) < nearest) {
                    nearest = abs(mn.w);
                    source = mn;
                    at = t;
                }
            }
        }
        if (m.w != 0.0 && abs(m.w) <= DILATE_DEPTH * nearest) {
            source = m;
            at = p;
        }
        if (source.w > 0.0) {
            q = (source.xy * 0.5 + 0.5) * vec2(size) - 0.5 - vec2(at - p);
        }
        if (m.w > 0.0) {
            then = m.z;
        }
    }
    // A point at or behind the previous eye (w <= 0) needs no guard of its own: `then` <= 0
    // lies below every stored range (depths >= near > 0), so each tap is rejected, and the
    // guard after the loop gives this frame alone.

    // 2. The history there, bilinear over the taps whose stored depth range (the previous
    // frame's 3 x 3 around the tap, widened by the agreement allowed) holds p's own point:
    // at a silhouette the jittered samples of either side are in the range; where the
    // previous frame saw only a surface in front of the point (a disocclusion), or only
    // one behind it, the tap is another surface.
    ivec2 q0 = ivec2(floor(q));
    vec2 f = q - vec2(q0);
    vec4 sum = vec4(0.0);
    float weight = 0.0, frames = 0.0;
    float agree = push.depth_agreement;
    for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
            ivec2 t = q0 + ivec2(i, j);
            if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, size))) {
                continue;
            }
            float w = (i == 0 ? 1.0 - f.x : f.x) * (j == 0 ? 1.0 - f.y : f.y);
            vec3 stored = imageLoad(history_depth, t).rgb;
            if (then < stored.x * (1.0 - agree) || then > stored.y * (1.0 + agree)) {
                continue;
            }
            sum += w * imageLoad(history, t);
            frames += w * stored.z;
            weight += w;
        }
    }
#ifndef NO_GUARD_TAA_NO_TAP
    // Off screen, or every tap on another surface (a vanishing weight, 0 / 0 below): this
    // frame alone.
    if (weight < 1e-3) {
        imageStore(result, p, c);
        imageStore(result_depth, p, vec4(lo, hi, 1.0, 0.0));
        return;
    }
#endif
    vec4 h = sum / weight;
    float n = frames / weight;
    if (weight > 0.999) {
        // Every tap is this surface: the history by Catmull-Rom instead (step 2).
        h = catmull_rom(q0, f, size);
    }

    // 3. Variance clipping in YCoCg against this frame's 3 x 3 neighbourhood.
    if (push.clip != 0u) {
        vec3 m1 = vec3(0.0), m2 = vec3(0.0);
        float amin = c.a, amax = c.a;
        for (int j = -1; j <= 1; ++j) {
            for (int i = -1; i <= 1; ++i) {
                vec4 nb = imageLoad(current, clamp(p + ivec2(i, j), ivec2(0), size - 1));
                vec3 y = to_ycocg(nb.rgb);
                m1 += y;
                m2 += y * y;
                amin = min(amin, nb.a);
                amax = max(amax, nb.a);
            }
        }
        m1 /= 9.0;
        // max(0, ...): rounding can make the variance of equal colours slightly negative.
        vec3 sigma = sqrt(max(m2 / 9.0 - m1 * m1, vec3(0.0)));
        float gamma = push.gamma;
        vec3 y = to_ycocg(c.rgb);
        vec3 box_lo = min(m1 - gamma * sigma, y), box_hi = max(m1 + gamma * sigma, y);
        h.rgb = from_ycocg(clamp(to_ycocg(h.rgb), box_lo, box_hi));
        h.a = clamp(h.a, amin, amax);
    }

    // 4. The blend: equal weights for the first frames, then exponential.
    float a = max(alpha, 1.0 / (n + 1.0));
    imageStore(result, p, mix(h, c, a));
    imageStore(result_depth, p, vec4(lo, hi, min(n + 1.0, 1.0 / alpha), 0.0));
}
