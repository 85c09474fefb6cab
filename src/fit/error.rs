//! What can go wrong in a fit: a model that cannot be built or simulated at a point
//! of parameter space, a fit that cannot start, a synthesis with bad settings; and
//! what a fit warns about. Every message names the value and the allowed range.

use super::budget::BudgetExhausted;
use crate::cycle::SimError;
use crate::data::PlausibilityWarning;
use crate::model::ParamError;

/// The model at a point of parameter space cannot be built or simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A free parameter's name is neither in the parameter table nor a toe-off state.
    #[error("{param}; initial-state names: {}", crate::fit::INITIAL_STATE_NAMES.join(", "))]
    UnknownFree { param: ParamError },
    /// An effect could not be applied to the model.
    #[error(transparent)]
    Effect(#[from] crate::effects::EffectError),
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The evaluation or wall-clock budget ran out while the model was simulated.
    #[error(transparent)]
    Budget(#[from] BudgetExhausted),
    #[error(
        "the swing ankle is {height_m:.3} m above the floor at toe-off: no foot of length {foot_m:.3} m can have its toe on the floor"
    )]
    ToeOffFootOffFloor { height_m: f64, foot_m: f64 },
    #[error("no stance angle puts the toe on the floor for σ0 = {sigma0_rad}, φ0 = {phi0_rad} rad")]
    NoToeOnFloorStance { sigma0_rad: f64, phi0_rad: f64 },
    /// Synthetic data: settings outside their range.
    #[error("{0}")]
    Synthesis(String),
}

/// Why a fit gave no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("nothing to fit: no free parameters")]
    NothingFree,
    #[error("{free} free parameters but only {residuals} residuals")]
    TooFewResiduals { free: usize, residuals: usize },
    /// The evaluation or wall-clock budget ran out.
    #[error(transparent)]
    Budget(#[from] BudgetExhausted),
    /// The optimum has a non-finite RMS error or parameter.
    #[error(
        "the fit ended with a non-finite {what}: no result (the data or the model are outside \
         the range where the equations hold)"
    )]
    NotFinite { what: String },
    #[error("the fitted model cannot be simulated: {0}")]
    FittedModel(ProblemError),
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A failure at the optimum, with the fitted effects' values that caused it.
    #[error("{error} (fitted effects: {values})")]
    AtFittedEffects {
        error: Box<FitError>,
        values: String,
    },
}

impl FitError {
    /// The failure itself, without the fitted effects' values around it.
    pub fn cause(&self) -> &FitError {
        match self {
            FitError::AtFittedEffects { error, .. } => error.cause(),
            e => e,
        }
    }
}

/// Something a fit's reader should know about its result. `Display` gives the message.
#[derive(Debug, Clone, PartialEq)]
pub enum FitWarning {
    /// The information matrix is numerically singular: these cannot be told from the data.
    NotIdentifiable {
        condition: f64,
        limit: f64,
        names: Vec<String>,
    },
    /// Two parameters trade against each other.
    Correlated { a: String, b: String, r: f64 },
    /// The optimiser stopped without converging.
    NotConverged { why: String },
    /// LM ended on a bound, simplex restarts followed (LM's iterations).
    Restarted { lm_iterations: usize },
    /// A parameter ended on its bound.
    AtBound {
        name: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    /// Samples after the fitted model's heel strike: there the model swing goes on
    /// through the floor.
    AfterHeelStrike {
        samples: usize,
        of: usize,
        heel_strike_t_s: f64,
    },
    /// An effect's fitted value outside the range a human body makes plausible.
    Implausible {
        name: String,
        value: f64,
        unit: &'static str,
        plausible: [f64; 2],
    },
    /// What the data's plausibility check let through (`--accept-implausible`).
    Data(PlausibilityWarning),
}

impl std::fmt::Display for FitWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FitWarning::NotIdentifiable {
                condition,
                limit,
                names,
            } => write!(
                f,
                "information matrix is near-singular (condition number {condition:.2e} > {limit:.0e}): \
                 not identifiable from these data: {}",
                names.join(", ")
            ),
            FitWarning::Correlated { a, b, r } => write!(
                f,
                "{a} and {b} are correlated at {r:.4}: the data cannot tell them apart"
            ),
            FitWarning::NotConverged { why } => {
                write!(f, "the optimiser did not converge: {why}")
            }
            FitWarning::Restarted { lm_iterations } => write!(
                f,
                "Levenberg-Marquardt ended on a bound after {lm_iterations} iterations; restarts from the start \
                 and from there, with the parameters on their bounds moved into the interior, were tried and the best kept \
                 (iterations below are the best run's)"
            ),
            FitWarning::AtBound {
                name,
                value,
                lower,
                upper,
            } => write!(f, "{name} = {value} is at its bound [{lower}, {upper}]"),
            FitWarning::AfterHeelStrike {
                samples,
                of,
                heel_strike_t_s,
            } => write!(
                f,
                "{samples} of {of} samples lie after the fitted model's heel strike at \
                 t = {heel_strike_t_s:.3} s: there the model swing carries on through the floor \
                 (cut the record at heel strike)"
            ),
            FitWarning::Implausible {
                name,
                value,
                unit,
                plausible: [lo, hi],
            } => write!(
                f,
                "{name} = {value:.4} {unit} is outside its plausible range [{lo}, {hi}] {unit}"
            ),
            FitWarning::Data(w) => w.fmt(f),
        }
    }
}
