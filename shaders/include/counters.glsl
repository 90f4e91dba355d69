// The counters: with COUNT_FRAGMENTS defined (a renderer made with that define, as
// the MSAA test's), every fragment-shader invocation that is not a helper adds one, so the
// count is the shading work whatever a driver's pipeline statistic counts (lavapipe's counts
// every covered sample under MSAA). Zeroed by the renderer before each frame.
#ifndef COUNTERS_GLSL
#define COUNTERS_GLSL

#ifdef COUNT_FRAGMENTS
layout(set = 0, binding = 2, std430) buffer Counters {
    uint fragments;
    // The deferred candidate walk's (deferred_shading.comp), the twin's CandidateStats: shaded
    // pixels, their candidates and the most of one pixel, mixed pixels, footprint samples,
    // samples a walk found the surface of, samples that saw the background, walks.
    uint pixels, candidates, max_candidates, mixed, samples, walked, background, walks;
} counters;

void count_fragment() {
    atomicAdd(counters.fragments, 1u);
}

// One shaded pixel of the candidate walk (one atomic per counter per pixel).
void count_candidate_walk(uint candidates, bool mixed, uint samples, uint walked,
                          uint background, uint walks) {
    atomicAdd(counters.pixels, 1u);
    atomicAdd(counters.candidates, candidates);
    atomicMax(counters.max_candidates, candidates);
    atomicAdd(counters.mixed, mixed ? 1u : 0u);
    atomicAdd(counters.samples, samples);
    atomicAdd(counters.walked, walked);
    atomicAdd(counters.background, background);
    atomicAdd(counters.walks, walks);
}
#else
void count_fragment() {
}
void count_candidate_walk(uint candidates, bool mixed, uint samples, uint walked,
                          uint background, uint walks) {
}
#endif

#endif
