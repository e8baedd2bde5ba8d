//! boomlab: a testbed for hydraulic manipulators with MEMS-based motion sensing.
//!
//! The machine is a URDF ([`model`]) simulated as a Rapier multibody ([`physics`]) driven by
//! valve-controlled cylinders ([`hydraulics`]) in a fixed-rate loop ([`sim`]) that a scene
//! ([`scene`]) configures; runs write telemetry ([`telemetry`]). [`identify`] reproduces the
//! HIAB paper's Table I on the simulated machine.

pub mod allan;
pub mod bench;
pub mod compare;
pub mod control;
pub mod error;
pub mod estimation;
pub mod freqresp;
pub mod hydraulics;
pub mod identify;
pub mod linear;
pub mod model;
pub mod physics;
pub mod run;
pub mod scene;
pub mod sensors;
pub mod sim;
pub mod telemetry;
pub mod tune;
pub mod viz;

pub use error::{Error, Result};
