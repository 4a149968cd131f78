//! Plant models (placeholder while being written).
