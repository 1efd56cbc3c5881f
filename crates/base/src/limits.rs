//! Bounds that several layers check: a config, `modevo sim` and an MJCF's `<option>`.

/// Smallest physics timestep modevo accepts (s), in configs, `modevo sim --timestep` and
/// an MJCF's `<option timestep>`: 10 µs, 200× finer than the paper's 2 ms and 25× finer
/// than the finest step modevo's studies used (0.25 ms). Below it a simulated second costs
/// more than 100 000 steps, and `1e-300` would never end.
pub const MIN_TIMESTEP: f64 = 1e-5;

/// Largest physics timestep modevo accepts (s), in configs and `modevo sim --timestep`:
/// 50 ms, 25× the paper's 2 ms (with the default 100 Hz controller a config cannot even
/// go above 10 ms: `control.rate` must fit in a step). `sim --timestep 1e308` stepped once
/// and reported 10³⁰⁸ s simulated.
pub const MAX_TIMESTEP: f64 = 0.05;
