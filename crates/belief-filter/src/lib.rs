//! Beliefs and the exact Bayes filter of section 6 (eq. 34-36).
//!
//! The filter works through the small [`FilterModel`] trait, which a tabular
//! POMDP implements directly and a structured model (a known robot pose beside
//! a hidden person) implements without tables.
