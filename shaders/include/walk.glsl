// Walking the mesh (`--edge walk`): a footprint sample outside its pixel's triangle crosses
// the edge it leaves through (its most negative signed coordinate) into the neighbour, where
// its ray meets the neighbour's plane, until it lies inside a triangle or the walk ends early;
// past a silhouette it follows the ray's track to the surface behind (walk_pass_over).
// Mirrors engine/src/method/walk.rs, decision for decision. Positions are eye-relative object
// space (anisotropic.frag): rays start at the origin.
#ifndef WALK_GLSL
#define WALK_GLSL
#include "barycentric.glsl"
#include "footprint.glsl"
#include "triangle_data.glsl"

// How a walk ended (walk.rs, WalkEnd).
const int WALK_INSIDE = 0;
const int WALK_BOUNDARY = 1;
const int WALK_CAP = 2;
const int WALK_FACING = 3;
const int WALK_MISS = 4;
const int WALK_DEGENERATE = 5;
const int WALK_FOLD = 6;
// The walk reached the triangle it was told to stop at (walk_mesh_until).
const int WALK_STOP = 7;

// How far outside its entry edge a sample may lie and still count as on it (walk.rs, TIE).
const float WALK_TIE = 1e-4;

// Whether a triangle's corners are collinear to f32's precision (triangle_setup.comp's test,
// the record's adj.w): the guard WALK_DEGENERATE below.
bool walk_degenerate(uint t) {
#ifndef NO_GUARD_WALK_DEGENERATE
    return tri_adj4(t).w != 0u;
#else
    return false;
#endif
}

// Past a silhouette (walk.rs, pass_over): the neighbour `tri` faces away, the ray passes over
// a crest and meets, if anything, the surface behind it. The ray is followed along its track
// on the mesh: in each triangle the coordinates of the ray's points t d projected on the
// plane are affine in t, c(t) = c(0) + t (c(d) - c(0)), and the track leaves through the
// edge (not the one it came in by) whose coordinate falls to 0 first. The first triangle on
// the track that faces the eye as the start did and that the ray meets inside is where the
// sample lies: true, with tri, c and X there. False (the walk ends at the silhouette) at a
// boundary, a degenerate triangle, the step cap, or a track that does not leave a triangle.
bool walk_pass_over(uint from, inout uint tri, inout int steps, out vec3 c, out vec3 X, vec3 d,
                    float facing, vec3 eye, float eps, int max_walk) {
    for (;;) {
        if (walk_degenerate(tri)) {
            return false;
        }
        vec3 face = tri_face(tri);
        vec3 A = tri_a(tri) - eye;
        vec3 g1 = tri_g(tri, 0), g2 = tri_g(tri, 1);
        if (dot(face, d) * facing > 0.0 && backproject_ray(d, A, face, X)) {
            c = plane_barycentric(X, A, g1, g2);
            if (inside_robust(c, eps)) {
                return true;
            }
        }
        if (steps >= max_walk) {
            return false;
        }
        vec3 c0 = plane_barycentric(vec3(0.0), A, g1, g2);
        vec3 cd = plane_barycentric(d, A, g1, g2) - c0;
        uvec3 adj = tri_adj(tri);
        int exit = -1;
        float te = 0.0;
        for (int i = 0; i < 3; ++i) {
            float ti = -c0[i] / cd[i];
            if (adj[i] != from && cd[i] < 0.0 && (exit < 0 || ti < te)) {
                exit = i;
                te = ti;
            }
        }
        if (exit < 0 || adj[exit] == NO_NEIGHBOUR) {
            return false;
        }
        from = tri;
        tri = adj[exit];
        steps += 1;
    }
}

// Walk the sample with ray direction d from triangle `tri`, where its coordinates are c and
// its plane point X; `facing` is the sign of the start triangle's face normal against the
// pixel centre's ray. On return tri, c and X are those of the triangle the sample lies in
// (WALK_INSIDE) or of the last one it reached (any other end, for the extrapolate fallback).
// The edge a sample came in by is never crossed back: a sample on a shared edge or vertex
// stays in the first triangle that holds it (ties: none lost, none counted twice).
//
// walk_mesh_until: the same walk, which ends (WALK_STOP) where it would step into triangle
// `stop`, facing as the start does (NO_NEIGHBOUR: never). The deferred pass stops its walks
// at the triangle a sample already hit, which it would end in no nearer.
int walk_mesh_until(inout uint tri, inout vec3 c, inout vec3 X, vec3 d, float facing,
                    vec3 eye, float eps, int max_walk, uint stop) {
    uint from = NO_NEIGHBOUR;
    for (int steps = 0;; ++steps) {
        uvec3 adj = tri_adj(tri);
        int exit = -1;
        int entry = -1;
        for (int i = 0; i < 3; ++i) {
            // Written so that a NaN coordinate counts as outside.
            bool outside = !(c[i] >= -eps);
            if (from != NO_NEIGHBOUR && adj[i] == from) {
                entry = i;
            } else if (outside && (exit < 0 || c[i] < c[exit])) {
                exit = i;
            }
        }
        if (exit < 0) {
            // Outside through the entry edge only: a tie on the shared edge, or a fold.
            if (entry >= 0 && !(c[entry] >= -eps) && !(c[entry] >= -WALK_TIE)) {
                return WALK_FOLD;
            }
            return WALK_INSIDE;
        }
        if (steps >= max_walk) {
            return WALK_CAP;
        }
        uint next = adj[exit];
        if (next == NO_NEIGHBOUR) {
            return WALK_BOUNDARY;
        }
        // Guard (WALK_DEGENERATE): a neighbour whose corners are collinear to f32's precision
        // (|n| below 1e-5 |B - A| |C - A|, the sine of its angle at A; the cross product's
        // rounding alone is about 1e-7 of that; tested once per triangle by
        // triangle_setup.comp, the record's adj.w) has no usable coordinates: they are 0/0
        // or rounding noise far outside, and the walk would wander off. Its face normal is
        // noise too, so this comes before the facing test (a NaN face reads as a silhouette).
        // The walk ends on the last triangle with a plane, whose coordinates the extrapolate
        // fallback still uses.
        if (walk_degenerate(next)) {
            return WALK_DEGENERATE;
        }
        vec3 nface = tri_face(next);
        if (!(dot(nface, d) * facing > 0.0)) {
            // The ray passes over a silhouette: follow it to the surface behind, or end here.
            uint over = next;
            int over_steps = steps + 1;
            vec3 co, Xo;
            if (walk_pass_over(tri, over, over_steps, co, Xo, d, facing, eye, eps, max_walk)) {
                tri = over;
                c = co;
                X = Xo;
                return WALK_INSIDE;
            }
            return WALK_FACING;
        }
        if (next == stop) {
            return WALK_STOP;
        }
        vec3 A = tri_a(next) - eye;
        vec3 Xn;
        if (!backproject_ray(d, A, nface, Xn)) {
            return WALK_MISS;
        }
        c = plane_barycentric(Xn, A, tri_g(next, 0), tri_g(next, 1));
        X = Xn;
        from = tri;
        tri = next;
    }
}

// The walk to its end (walk_mesh_until with no triangle to stop at).
int walk_mesh(inout uint tri, inout vec3 c, inout vec3 X, vec3 d, float facing, vec3 eye,
              float eps, int max_walk) {
    return walk_mesh_until(tri, c, X, d, facing, eye, eps, max_walk, NO_NEIGHBOUR);
}

#endif
