// Walking the mesh (`--edge walk`): a footprint sample outside its pixel's triangle crosses
// the edge it leaves through (its most negative signed coordinate) into the neighbour, where
// its ray meets the neighbour's plane, until it lies inside a triangle or the walk ends early.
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

// How far outside its entry edge a sample may lie and still count as on it (walk.rs, TIE).
const float WALK_TIE = 1e-4;

// Walk the sample with ray direction d from triangle `tri`, where its coordinates are c and
// its plane point X; `facing` is the sign of the start triangle's face normal against the
// pixel centre's ray. On return tri, c and X are those of the triangle the sample lies in
// (WALK_INSIDE) or of the last one it reached (any other end, for the extrapolate fallback).
// The edge a sample came in by is never crossed back: a sample on a shared edge or vertex
// stays in the first triangle that holds it (ties: none lost, none counted twice).
int walk_mesh(inout uint tri, inout vec3 c, inout vec3 X, vec3 d, float facing, vec3 eye,
              float eps, int max_walk) {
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
        vec3 nface = tri_face(next);
        if (!(dot(nface, d) * facing > 0.0)) {
            return WALK_FACING;
        }
        vec3 A = tri_a(next) - eye;
        vec3 Xn;
        if (!backproject_ray(d, A, nface, Xn)) {
            return WALK_MISS;
        }
#ifndef NO_GUARD_WALK_DEGENERATE
        // Guard (WALK_DEGENERATE): a neighbour whose corners are collinear to f32's precision
        // (|n| below 1e-5 |B - A| |C - A|, the sine of its angle at A; the cross product's
        // rounding alone is about 1e-7 of that; tested once per triangle by
        // triangle_setup.comp, the record's adj.w) has no usable coordinates: they are 0/0
        // or rounding noise far outside, and the walk would wander off. It ends on the last
        // triangle with a plane, whose coordinates the extrapolate fallback still uses.
        if (tri_adj4(next).w != 0u) {
            return WALK_DEGENERATE;
        }
#endif
        c = plane_barycentric(Xn, A, tri_g(next, 0), tri_g(next, 1));
        X = Xn;
        from = tri;
        tri = next;
    }
}

#endif
