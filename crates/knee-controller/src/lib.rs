//! A finite-state impedance controller for a knee, written as prosthesis walking
//! controllers are (the Open Source Leg's, for instance): in each state the knee
//! torque is a spring and a damper about an equilibrium angle,
//!
//! τ = −k (θ − θ_eq) − b θ̇, saturated at ±`max_torque_nm`,
//!
//! and switching rules pick the state from the walker's phase, its events and the
//! knee angle. Everything here is plain data and pure functions: the walker library
//! runs it in process (at every right-hand-side evaluation), the controller FMU
//! (crate knee-controller-fmu) at each communication point.
//!
//! - [`law`]: states, parameters, the switching rules and the torque.
//! - [`variables`]: the FMU's variable table, from the parameter table.
//! - [`model_description`]: the controller FMU's modelDescription.xml and GUID.

pub mod law;
pub mod model_description;
pub mod variables;

pub use law::{
    ControllerError, Impedance, KneeControllerParams, KneeState, PARAM_TABLE, WalkerPhase,
};
