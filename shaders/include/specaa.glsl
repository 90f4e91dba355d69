// Geometric specular antialiasing at the pixel, for fragment shaders (it takes screen-space
// derivatives). The lobe and its energy: specaa_shininess and specaa_energy in shading.glsl.
#ifndef SPECAA_GLSL
#define SPECAA_GLSL
#include "shading.glsl"

// The lobe of (1) widened by a normal variance `variance` = |dN/dx|^2 + |dN/dy|^2, its energy
// kept.
vec3 shade_specaa_variance(vec3 P, vec3 N, Object o, float variance) {
    float n = o.ks_shininess.a;
    float widened = specaa_shininess(n, variance, push.specaa_sigma2, push.specaa_kappa);
    return shade_with_lobe(P, N, o, widened, specaa_energy(n, widened));
}

#ifndef DEFERRED // a compute shader has no screen-space derivatives (the footprint shading
                 // takes the variance from its own centre normals: shade_specaa_variance)
// Geometric specular antialiasing at the pixel: the lobe of (1) widened by the screen-space
// variance of the unit normal N (fine derivatives, the 2x2 quad's differences along the
// pixel's own row and column), its energy kept. Call in uniform control flow.
vec3 shade_specaa(vec3 P, vec3 N, Object o) {
    vec3 dx = dFdxFine(N), dy = dFdyFine(N);
    return shade_specaa_variance(P, N, o, dot(dx, dx) + dot(dy, dy));
}
#endif

#endif
