//! FMI 3.0 Co-Simulation boundary (`fmi3*`): a second thin export of the FMU core in
//! [`crate::fmi2`] (its instance, variable table, FMU states and event-driven
//! stepping); only the FMI 3.0 calls, states, statuses and names are mapped here.
//!
//! - [`types`]: the FMI 3.0 C types, by hand.
//! - [`instance`]: the FMI 3.0 state machine and the early-return / Event Mode flags.
//! - [`exports`]: the exported `fmi3*` functions (pointer checks, panics caught).
//! - [`model_description`]: the FMI 3.0 modelDescription.xml.
//! - [`package`]: the FMI 3.0 .fmu archive.
//!
//! With `earlyReturnAllowed`, `fmi3DoStep` returns at the first knee-lock, heel-strike
//! or toe-off inside the step ([`crate::cycle::Simulation::advance_until_event`]); with
//! `eventModeUsed` as well, just before the impact, which `fmi3UpdateDiscreteStates`
//! applies in Event Mode.

pub mod exports;
pub mod instance;
pub mod model_description;
pub mod package;
pub mod types;
