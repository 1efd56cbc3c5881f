//! Morphological measures of a developed body (being written).
