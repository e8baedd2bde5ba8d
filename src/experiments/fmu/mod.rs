//! The simulated machine as an FMI 2.0 co-simulation FMU, for Simulink, Modelica tools and
//! FMPy: [`interface`] lists its variables (the lockstep observation as outputs, the valve
//! commands as inputs, parameters), [`description`] writes `modelDescription.xml`, [`package`]
//! writes the `.fmu` file, and [`instance`] is one instance's state machine, which the FMU's
//! library (the `fmu/` crate, a cdylib with the `fmi2…` functions) drives.
//!
//! This layer imports the simulation, the scene, the model and the episode of
//! [`crate::experiments::toolkit`]; nothing of it holds global state.

pub mod description;
pub mod instance;
pub mod interface;
pub mod package;

pub use instance::{Instance, Phase};
pub use interface::Interface;
pub use package::{export, Exported, Manifest};
