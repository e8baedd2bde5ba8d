//! boomlab: a testbed for hydraulic manipulators with MEMS-based motion sensing.
//!
//! The library is layered; a module imports only the layers above it in this list (held by
//! `tests/layering.rs`):
//!
//! 1. [`error`], [`numerics`]: errors; signals and pure numerics (filters, modes, phasors,
//!    ARX, Allan deviation), no simulation;
//! 2. [`model`]: the machine from its URDF; 3. [`hydraulics`]: valves, cylinders, friction
//!    (no Rapier); 4. [`physics`]: the Rapier multibody, the only Rapier user;
//! 5. [`sensors`]: MEMS chips, encoders, position sensors; 6. [`estimation`];
//! 7. [`control`]: joint controllers, paths, presets, the drive and wire loops, one PID;
//! 8. [`scene`]: the scene schema and its checks; 9. [`telemetry`]: sinks and summaries;
//! 10. [`sim`]: the fixed-rate loop; 11. [`viz`]: Rerun recordings;
//! 12. [`experiments`]: the papers' procedures (`run`, `identify`, `freqresp`, `tune`,
//!     `compare`, `calibrate`, `sysid`, `tune_zn`, `allan`, `bench`) over a shared toolkit;
//! 13. [`study`]: sweeps of an experiment over parameters and seeds, resumable and in shards.
//!
//! The command line (`src/main.rs`, `src/cli/`) sits on top.

pub mod error;
pub mod numerics;

pub mod model;

pub mod hydraulics;

pub mod physics;

pub mod sensors;

pub mod estimation;

pub mod control;

pub mod scene;

pub mod telemetry;

pub mod sim;

pub mod viz;

pub mod experiments;

pub mod study;

pub use error::{Error, Result};
