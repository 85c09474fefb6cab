//! Why a simulation cannot start or go on, and a name that is not one of the allowed.

use crate::integrate::IntegrationError;
use crate::model::{ModelError, ParamError};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("{0}")]
    Input(String),
    #[error("integration failed: {0}")]
    Integration(#[from] IntegrationError),
    #[error("impact could not be solved at t = {t_s} s: {what}")]
    Impact { t_s: f64, what: &'static str },
    #[error(transparent)]
    Choice(#[from] UnknownChoice),
    /// The wall-clock deadline of the fit this run serves passed before it ended.
    #[error("the wall-clock budget ran out at t = {t_s} s of the simulation")]
    DeadlinePassed { t_s: f64 },
}

/// A model's parameter errors stay parameter errors; the rest are bad input.
impl From<ModelError> for SimError {
    fn from(e: ModelError) -> Self {
        match e {
            ModelError::Param(p) => SimError::Param(p),
            other => SimError::Input(other.to_string()),
        }
    }
}

/// A name that is not one of the allowed choices (an impact law, a toe-off rule, a
/// fit method...): says what was asked for and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{given}': allowed {allowed}")]
pub struct UnknownChoice {
    pub what: &'static str,
    pub given: String,
    pub allowed: &'static str,
}

impl UnknownChoice {
    pub fn new(what: &'static str, given: &str, allowed: &'static str) -> Self {
        Self {
            what,
            given: given.to_string(),
            allowed,
        }
    }
}
