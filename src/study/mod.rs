//! Studies of many runs: [`sweep`] runs one experiment over parameter points and seeds. The
//! layer above the experiments it runs.

pub mod sweep;
