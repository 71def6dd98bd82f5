//! Fuzzy inference (SPEC A4).
