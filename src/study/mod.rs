//! Studies of many runs: [`sweep`] runs one experiment over parameter points and seeds;
//! [`claims`] measures the HIAB paper's claims on one machine (a sweep's `claims` experiment);
//! [`analysis`]: shares with Wilson intervals and Spearman sensitivities over a study's cases.
//! The layer above the experiments it runs.

pub mod analysis;
pub mod claims;
pub mod claims_study;
pub mod sweep;
