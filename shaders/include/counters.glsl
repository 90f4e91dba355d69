// The fragment counter: with COUNT_FRAGMENTS defined (a renderer made with that define, as
// the MSAA test's), every fragment-shader invocation that is not a helper adds one, so the
// count is the shading work whatever a driver's pipeline statistic counts (lavapipe's counts
// every covered sample under MSAA). Zeroed by the renderer before each frame.
#ifndef COUNTERS_GLSL
#define COUNTERS_GLSL

#ifdef COUNT_FRAGMENTS
layout(set = 0, binding = 2, std430) buffer Counters {
    uint fragments;
} counters;

void count_fragment() {
    atomicAdd(counters.fragments, 1u);
}
#else
void count_fragment() {
}
#endif

#endif
