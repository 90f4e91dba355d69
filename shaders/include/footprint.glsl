// The pixel's footprint on the triangle's plane. Mirrors engine/src/method/footprint.rs.
//
// A point s on the screen (pixels) sees the plane point P(s) = t(s) d(s), d(s) = screen_ray(s),
// t = (nh.A) / (nh.d). Two ways to place a footprint sample:
//   jacobian: first order about the pixel centre, P = P0 + (dP/ds) (s - s0) and
//             c = c0 + (dc/ds) (s - s0): the disk maps to an ellipse on the plane;
//   exact:    each sample's ray intersected with the plane.
#ifndef FOOTPRINT_GLSL
#define FOOTPRINT_GLSL
#include "frame.glsl"

// Exact back-projection of screen point s onto the plane through A with unit normal nh.
bool backproject(vec2 s, vec3 A, vec3 nh, out vec3 P) {
    vec3 d = screen_ray(s);
    float nd = dot(nh, d);
    // Guard: at grazing view a sample's ray can run (nearly) parallel to the plane and never
    // meet it; such a sample is dropped rather than placed at infinity.
    if (abs(nd) < 1e-7 * length(d)) {
        P = vec3(0.0);
        return false;
    }
    float t = dot(nh, A) / nd;
    // Guard: past the plane's horizon the ray meets the plane behind the eye (t <= 0), or
    // beyond any representable distance; the sample is dropped.
    if (!(t > 0.0) || t > 1e30) {
        P = vec3(0.0);
        return false;
    }
    P = t * d;
    return true;
}

// dP/ds at the pixel centre s0 whose plane point is P0 (columns: d/dx, d/dy), from
// P = t d: dP/ds = t (dd/ds - d (nh . dd/ds) / (nh . d)).
mat2x3 plane_jacobian(vec2 s0, vec3 P0, vec3 nh) {
    vec3 d = screen_ray(s0);
    float t = -P0.z; // d.z = -1
    vec3 ddx = vec3(2.0 * frame.screen.z / frame.screen.x, 0.0, 0.0);
    vec3 ddy = vec3(0.0, -2.0 * frame.screen.w / frame.screen.y, 0.0);
    float nd = dot(nh, d);
    // Guard: the centre ray of a rasterised fragment meets the plane, but at grazing view nd
    // can underflow; it is kept away from 0 (the Jacobian's axes then become huge and the
    // samples fall outside the triangle, leaving the centre sample).
    nd = abs(nd) < 1e-20 ? (nd < 0.0 ? -1e-20 : 1e-20) : nd;
    return mat2x3(t * (ddx - d * (dot(nh, ddx) / nd)), t * (ddy - d * (dot(nh, ddy) / nd)));
}

// The screen-space Jacobian of the barycentric coordinates (rows c1, c2, c3; columns x, y):
// c_i is linear in P with gradient g_i = n x (Pk - Pj) / |n|^2, so dc/ds = G dP/ds. Only
// two rows are independent (the three sum to 1): the 2x2 Jacobian of the design card.
mat2x3 barycentric_jacobian(mat2x3 dP, vec3 A, vec3 B, vec3 C, vec3 n) {
    float inv = 1.0 / dot(n, n);
    vec3 g0 = cross(n, C - B) * inv;
    vec3 g1 = cross(n, A - C) * inv;
    vec3 g2 = cross(n, B - A) * inv;
    return mat2x3(vec3(dot(g0, dP[0]), dot(g1, dP[0]), dot(g2, dP[0])),
                  vec3(dot(g0, dP[1]), dot(g1, dP[1]), dot(g2, dP[1])));
}

// Guard: at grazing view the footprint's major axis grows without bound (its ratio to the
// minor axis passes 1e4 near 89.99 degrees) and its samples land far outside the triangle. The
// screen-space direction v that maps to the major axis of dP/ds is found from the 2x2 Gram
// matrix; where the axes' ratio exceeds max_anisotropy, offsets are shrunk along v so that the
// ratio is max_anisotropy (the minor axis is kept). Returns the shrink factor s in (0, 1] and v.
vec3 anisotropy_clamp(mat2x3 dP, float max_aniso) {
    float a = dot(dP[0], dP[0]), b = dot(dP[0], dP[1]), c = dot(dP[1], dP[1]);
    float mean = 0.5 * (a + c);
    float dev = sqrt(0.25 * (a - c) * (a - c) + b * b);
    float l1 = mean + dev, l2 = max(mean - dev, 0.0);
    if (!(l1 > max_aniso * max_aniso * l2)) {
        return vec3(1.0, 1.0, 0.0);
    }
    vec2 v = abs(b) > 1e-30 * l1 ? normalize(vec2(l1 - c, b)) : (a >= c ? vec2(1.0, 0.0) : vec2(0.0, 1.0));
    return vec3(max_aniso * sqrt(l2 / l1), v);
}

// An offset with the clamp applied: shrunk by s along v.
vec2 clamp_offset(vec2 off, vec3 clamp_sv) {
    vec2 v = clamp_sv.yz;
    return off - (1.0 - clamp_sv.x) * v * dot(v, off);
}

#endif
