//! FMI 2.0 Co-Simulation boundary (`fmi2*`): translates and validates, nothing more.
//!
//! - [`types`]: the FMI 2.0 C types, by hand.
//! - [`variables`]: the variable table (parameters generated from `PARAM_TABLE`).
//! - [`instance`]: one instance: the standard's state machine, checks, logging.
//! - [`state`]: FMU states and their checked serialized form.
//! - [`exports`]: the exported `fmi2*` functions (pointer checks, panics caught).
//! - [`model_description`]: modelDescription.xml and the GUID.
//! - [`package`]: the .fmu archive.
//! - [`knee_package`]: the knee controller's .fmu archive (its FMU is crate
//!   knee-controller-fmu).
//!
//! Impacts are events inside `fmi2DoStep`: [`crate::cycle::Simulation::advance_to`]
//! locates and applies every knee-lock, heel-strike and toe-off in the step.

pub mod exports;
pub mod instance;
pub mod knee_package;
pub mod model_description;
pub mod package;
pub mod state;
pub mod types;
pub mod variables;
