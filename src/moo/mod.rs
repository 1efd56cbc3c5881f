//! Generic multi-objective optimisation (NSGA-II). Knows nothing of robots.
