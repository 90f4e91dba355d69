//! Evaluation on the CPU, in f64: the oracle of the tests ([`reference`](mod@reference), the GPU modes' twin
//! at pixel centres), the supersampled ground truth ([`truth`]), the error metrics
//! ([`metrics`]), and (tests only) the guard probe that runs the shaders' guarded functions.
internal!(deferred, triangles);
#[cfg(feature = "fault-injection")]
pub mod guard_probe;
pub mod metrics;
pub mod reference;
pub mod truth;
