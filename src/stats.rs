//! Statistics for comparing conditions of a study (being written).
