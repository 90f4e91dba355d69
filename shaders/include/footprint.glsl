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
#include "barycentric.glsl"

// Where a ray from the eye meets a plane, from nd = nh.d (the unit normal against the ray),
// the ray's length and nA = nh.A (A on the plane): the parameter t of the point t d; false
// where it does not usably meet it. backproject_ray and the deferred pass's candidate_point
// (which has nd and nA as affine functions of the screen offset) share these guards.
bool ray_meets_plane(float nd, float len_d, float nA, out float t) {
    t = 0.0;
#ifndef NO_GUARD_PARALLEL_RAY
    // Guard (PARALLEL_RAY): at grazing view a sample's ray can run within 1e-7 rad of the
    // plane, below what f32 resolves of the angle between two unit vectors (rounding, 2^-24
    // per component): the distance t = (nh.A) / (nh.d) is noise and unbounded, and the point
    // so far away that the barycentric products overflow. The sample is dropped.
    if (abs(nd) < 1e-7 * len_d) {
        return false;
    }
#endif
    t = nA / nd;
#ifndef NO_GUARD_RAY_RANGE
    // Guard (RAY_RANGE): past the plane's horizon the ray meets the plane behind the eye
    // (t <= 0), or nowhere (t NaN: a plane through the eye), or beyond any representable
    // distance (t > 1e30); the sample is dropped.
    if (!(t > 0.0) || t > 1e30) {
        return false;
    }
#endif
    return true;
}

// Exact back-projection of the view-space ray d onto the plane through A with unit normal
// nh: false (the sample is dropped) where the ray does not usably meet the plane.
bool backproject_ray(vec3 d, vec3 A, vec3 nh, out vec3 P) {
    float t;
    bool meets = ray_meets_plane(dot(nh, d), length(d), dot(nh, A), t);
    P = meets ? t * d : vec3(0.0);
    return meets;
}

// The pixel centre's plane point P0 and its barycentric coordinates (returned) over ABC (A,
// the gradients g1, g2 of plane_barycentric, `planar` whether the triangle has a plane in
// f32, nh the unit face normal), from the centre's ray d: exact in view space, where the
// rasteriser's f32 interpolation of the position `interpolated` (same space as A) loses up
// to a third of a coordinate on a long sliver clipped by the frustum (measured: the `sliver`
// sweep at aspect 1e7, 0.09 off the f64 twin). The coordinates are computed once, of
// whichever point is used: on llvmpipe both sides of a branch run.
vec3 centre_point(vec3 d, vec3 A, vec3 g1, vec3 g2, bool planar, vec3 nh, vec3 interpolated,
                  out vec3 P0) {
    bool hit = backproject_ray(d, A, nh, P0);
#ifndef NO_GUARD_CENTRE_RAY
    // Guard (CENTRE_RAY): the centre's ray can miss the plane usably (the plane seen within
    // 1e-7 rad of edge-on, where PARALLEL_RAY drops it, and P0 would be the eye), or the
    // triangle has no plane in f32 (|n|^2 below 1e-36, as in ZERO_AREA: the coordinates
    // would be 0/0); then the rasteriser's interpolated position places the centre: its
    // coordinates, and its projection on the plane (the point with those coordinates), or
    // for a triangle without a plane the centroid's coordinates (1/3, 1/3, 1/3) at that
    // position.
    bool usable = hit && planar;
    vec3 c = plane_barycentric(usable ? P0 : interpolated, A, g1, g2);
    if (!planar) {
        c = vec3(1.0 / 3.0);
    }
    if (!usable) {
        P0 = planar ? interpolated - dot(interpolated - A, nh) * nh : interpolated;
    }
    return c;
#else
    return plane_barycentric(P0, A, g1, g2);
#endif
}

// Exact back-projection of screen point s (pixels).
bool backproject(vec2 s, vec3 A, vec3 nh, out vec3 P) {
    return backproject_ray(screen_ray(s), A, nh, P);
}

// dP/ds for the ray d whose plane point is t d (columns: d/dx, d/dy), ddx and ddy the ray's
// derivatives along the screen axes: dP/ds = t (dd/ds - d (nh . dd/ds) / (nh . d)).
mat2x3 plane_jacobian_ray(vec3 d, vec3 ddx, vec3 ddy, float t, vec3 nh) {
    float nd = dot(nh, d);
#ifndef NO_GUARD_EDGE_ON_PLANE
    // Guard (EDGE_ON_PLANE): the centre ray of a rasterised fragment meets the plane, but
    // seen within 1e-7 rad of edge-on (the threshold of PARALLEL_RAY) nh.d is rounding noise
    // or exactly 0, and the Jacobian infinite. The footprint is then longer than f32 can
    // place: a zero Jacobian puts every sample on the centre (the pixel is shaded at its
    // centre, as Phong would).
    if (abs(nd) < 1e-7 * length(d)) {
        return mat2x3(0.0);
    }
#endif
    return mat2x3(t * (ddx - d * (dot(nh, ddx) / nd)), t * (ddy - d * (dot(nh, ddy) / nd)));
}

// dP/ds at the pixel centre, whose ray (screen_ray) is d0 and plane point P0.
mat2x3 plane_jacobian(vec3 d0, vec3 P0, vec3 nh) {
    vec3 ddx = vec3(2.0 * frame.screen.z / frame.screen.x, 0.0, 0.0);
    vec3 ddy = vec3(0.0, -2.0 * frame.screen.w / frame.screen.y, 0.0);
    return plane_jacobian_ray(d0, ddx, ddy, -P0.z, nh); // d0.z = -1: t = -P0.z
}

// The screen-space Jacobian of the barycentric coordinates (rows c0, c1, c2; columns x, y):
// c_i is linear in P with gradient g_i (the record's g1, g2; g0 = -g1 - g2, as the three sum
// to 1), so dc/ds = G dP/ds. Only two rows are independent: the 2x2 Jacobian of the design
// card. A triangle without a plane has NaN gradients, and the samples they place are rejected.
mat2x3 barycentric_jacobian(mat2x3 dP, vec3 g1, vec3 g2) {
    vec2 d1 = vec2(dot(g1, dP[0]), dot(g1, dP[1]));
    vec2 d2 = vec2(dot(g2, dP[0]), dot(g2, dP[1]));
    return mat2x3(vec3(-d1.x - d2.x, d1.x, d2.x), vec3(-d1.y - d2.y, d1.y, d2.y));
}

// Clamp (ANISOTROPY): at grazing view the footprint's major axis grows without bound (its
// ratio to the minor axis passes 1e4 near 89.99 degrees) and its samples land far outside the
// triangle. The screen-space direction v that maps to the major axis of dP/ds is found from
// the 2x2 Gram matrix; where the axes' ratio exceeds max_anisotropy, offsets are shrunk along
// v so that the ratio is max_anisotropy (the minor axis is kept). Returns the shrink factor
// s in [0, 1] and v; (1, v) leaves offsets as they are.
vec3 anisotropy_clamp(mat2x3 dP, float max_aniso) {
#ifdef NO_GUARD_ANISOTROPY
    return vec3(1.0, 1.0, 0.0);
#else
    float a = dot(dP[0], dP[0]), b = dot(dP[0], dP[1]), c = dot(dP[1], dP[1]);
    // The footprint's semi-axes are the singular values s1 >= s2 of dP: s1^2 = l1, the larger
    // eigenvalue of the Gram matrix [[a, b], [b, c]] (a sum of positive terms: accurate), and
    // s1 s2 = |dP0 x dP1|, the area of the pixel's parallelogram. s2 comes from that area, not
    // from the smaller eigenvalue mean - dev, which cancels in f32 (measured: the clamped
    // ratio 1.5% off at an anisotropy of 1e3; and it can round below 0, a NaN root, for a
    // segment-shaped footprint).
    float l1 = 0.5 * (a + c) + sqrt(0.25 * (a - c) * (a - c) + b * b);
    float area = length(cross(dP[0], dP[1]));
    // s1 / s2 = l1 / area. Written so that a NaN Jacobian leaves the offsets alone.
    if (!(l1 > max_aniso * area)) {
        return vec3(1.0, 1.0, 0.0);
    }
    // The major eigenvector of [[a, b], [b, c]]: (l1 - c, b), or equally (b, l1 - a).
    vec2 v = vec2(l1 - c, b);
#ifndef NO_GUARD_MAJOR_AXIS
    // Guard (MAJOR_AXIS): the first form cancels when the major axis is near y (l1 ~ c), and
    // is exactly (0, 0) with axes along x and y (b = 0, a < c): NaN after normalising. The
    // other form is exact there; the longer of the two is taken (they cannot both vanish:
    // this footprint is anisotropic, s1 > s2).
    vec2 w = vec2(b, l1 - a);
    v = dot(w, w) > dot(v, v) ? w : v;
#endif
    return vec3(max_aniso * area / l1, normalize(v));
#endif
}

// An offset with the clamp applied: shrunk by s along v.
vec2 clamp_offset(vec2 off, vec3 clamp_sv) {
    vec2 v = clamp_sv.yz;
    return off - (1.0 - clamp_sv.x) * v * dot(v, off);
}

#endif
