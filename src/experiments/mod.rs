//! The papers' procedures on the simulated machine. Each module is one command's library side
//! (the CLI parses, calls it and prints); they share code only through [`toolkit`], never by
//! importing each other.
//!
//! Layer 12: owns the commands' procedures and their results (what the CLI prints and writes);
//! it may import every layer below it (error through viz), and an experiment module imports
//! another experiment only through [`toolkit`] (held by `tests/layering.rs`).

pub mod allan;
pub mod bench;
pub mod calibrate;
pub mod check;
pub mod compare;
pub mod fmu;
pub mod freqresp;
pub mod identify;
pub mod run;
pub mod sysid;
pub mod toolkit;
pub mod tune;
pub mod tune_zn;
