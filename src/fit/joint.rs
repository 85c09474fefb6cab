//! A joint fit across swings: the subject's physical parameters shared by every swing
//! (of one trial, or of several trials given together), each swing with its own toe-off
//! state, and standard errors from all swings together (the residuals of every swing
//! stacked, one Jacobian).
//!
//! The swings' residuals are independent given the shared parameters, so the Jacobian
//! is block-sparse: a swing's rows depend on the shared columns and on its own toe-off
//! state only. [`JointProblem`] keeps each swing's last residuals, so a step in one
//! swing's toe-off state simulates that swing alone.

use std::collections::BTreeMap;
use std::sync::Mutex;

use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

use super::budget::{BudgetExhausted, Meter};
use super::optimize::LeastSquares;
use super::problem::{FreeParam, INITIAL_STATE_NAMES, Problem};
use super::stats::uncertainty;
use super::{
    ByChannel, Estimate, FitError, FitWarning, Method, bic, near_bound, optimise,
    optimiser_warnings, rms,
};
use crate::cycle::as_messages;

/// Why a joint fit cannot be set up.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum JointError {
    #[error("a joint fit needs at least two swings; it was given {count}")]
    TooFewSwings { count: usize },
    #[error(
        "a joint fit shares parameters between the swings, and none is free: name the \
         subject's parameters to share (e.g. M2_frac,M3_frac)"
    )]
    NothingShared,
    #[error(
        "{name} is each swing's own toe-off state and cannot be shared: share the subject's \
         parameters (e.g. M2_frac, M3_frac, b3, added_mass_scale)"
    )]
    SharedInitialState { name: String },
    #[error("{data}: {name} is not free in this swing's fit, so it cannot be shared")]
    NotFree { data: String, name: String },
    #[error(transparent)]
    Fit(#[from] FitError),
}

/// Every swing's fit problem, tied together by the shared parameters.
#[derive(Debug)]
pub struct JointProblem {
    /// One problem per swing, its `free` the shared parameters followed by its own.
    pub swings: Vec<Problem>,
    /// How many leading entries of each swing's `free` are shared.
    pub shared: usize,
    /// The shared parameters, then each swing's own in turn.
    free: Vec<FreeParam>,
    /// Where each swing's own parameters start in the joint vector.
    offsets: Vec<usize>,
    /// Each swing's last point and residuals.
    cache: Mutex<Vec<Option<(Vec<f64>, Vec<f64>)>>>,
}

impl JointProblem {
    /// Tie `swings` together: the free parameters named in `shared` (free in every
    /// swing) become one, the others (the toe-off state) stay each swing's own.
    pub fn new(swings: Vec<Problem>, shared: &[String]) -> Result<Self, JointError> {
        if swings.len() < 2 {
            return Err(JointError::TooFewSwings {
                count: swings.len(),
            });
        }
        if shared.is_empty() {
            return Err(JointError::NothingShared);
        }
        if let Some(name) = shared
            .iter()
            .find(|n| INITIAL_STATE_NAMES.contains(&n.as_str()))
        {
            return Err(JointError::SharedInitialState { name: name.clone() });
        }
        // Each swing's shared parameters first, found by name, then its own.
        let mut ordered = Vec::with_capacity(swings.len());
        for mut p in swings {
            let mut free = Vec::with_capacity(p.free.len());
            for name in shared {
                let f =
                    p.free
                        .iter()
                        .find(|f| &f.name == name)
                        .ok_or_else(|| JointError::NotFree {
                            data: p.data.path.clone(),
                            name: name.clone(),
                        })?;
                free.push(f.clone());
            }
            free.extend(p.free.iter().filter(|f| !shared.contains(&f.name)).cloned());
            p.free = free;
            ordered.push(p);
        }
        let at: Vec<usize> = (0..shared.len()).collect();
        Self::sharing(ordered, &at)
    }

    /// Tie `swings` together, every swing's free parameters in the same order: those
    /// at the positions `shared` become one (none: the swings are fitted side by side
    /// on one criterion), the others stay each swing's own.
    pub fn sharing(swings: Vec<Problem>, shared: &[usize]) -> Result<Self, JointError> {
        if swings.len() < 2 {
            return Err(JointError::TooFewSwings {
                count: swings.len(),
            });
        }
        let mut ordered = Vec::with_capacity(swings.len());
        for mut p in swings {
            let mut free: Vec<FreeParam> = shared.iter().map(|&i| p.free[i].clone()).collect();
            free.extend(
                p.free
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !shared.contains(i))
                    .map(|(_, f)| f.clone()),
            );
            p.free = free;
            ordered.push(p);
        }
        let k = shared.len();
        let mut free: Vec<FreeParam> = ordered[0].free[..k].to_vec();
        let mut offsets = Vec::with_capacity(ordered.len());
        for p in &ordered {
            offsets.push(free.len());
            free.extend(p.free[k..].iter().cloned());
        }
        let residuals: usize = ordered.iter().map(|p| 3 * p.samples()).sum();
        if residuals <= free.len() {
            return Err(FitError::TooFewResiduals {
                free: free.len(),
                residuals,
            }
            .into());
        }
        Ok(Self {
            cache: Mutex::new(vec![None; ordered.len()]),
            swings: ordered,
            shared: k,
            free,
            offsets,
        })
    }

    /// The start: the shared values of the first swing, each swing's own state.
    pub fn start(&self) -> Vec<f64> {
        let mut x = self.swings[0].start()[..self.shared].to_vec();
        for p in &self.swings {
            x.extend(&p.start()[self.shared..]);
        }
        x
    }

    /// Swing `i`'s parameters within the joint vector `x`.
    pub fn swing_x(&self, i: usize, x: &[f64]) -> Vec<f64> {
        let own = self.swings[i].free.len() - self.shared;
        let mut v = x[..self.shared].to_vec();
        v.extend(&x[self.offsets[i]..self.offsets[i] + own]);
        v
    }

    /// Swing `i`'s residuals at its parameters `xi`, from the cache when unchanged.
    fn swing_residuals(&self, i: usize, xi: &[f64]) -> Option<Vec<f64>> {
        let cached = self.cache.lock().ok()?[i]
            .as_ref()
            .filter(|(at, _)| at == xi)
            .map(|(_, r)| r.clone());
        if cached.is_some() {
            return cached;
        }
        let r = self.swings[i].residuals(xi).ok()?;
        if let Ok(mut c) = self.cache.lock() {
            c[i] = Some((xi.to_vec(), r.clone()));
        }
        Some(r)
    }

    /// Residuals of every swing at `x`, one block per swing (None: a swing failed).
    fn blocks(&self, x: &[f64]) -> Option<Vec<Vec<f64>>> {
        (0..self.swings.len())
            .into_par_iter()
            .map(|i| self.swing_residuals(i, &self.swing_x(i, x)))
            .collect()
    }

    /// Central-difference Jacobian of the stacked residuals (degrees per unit),
    /// block by block: a swing's own columns move its rows alone.
    pub fn jacobian(&self, x: &[f64]) -> Result<DMatrix<f64>, FitError> {
        let rows: Vec<usize> = self.swings.iter().map(|p| 3 * p.samples()).collect();
        let mut j = DMatrix::zeros(rows.iter().sum(), x.len());
        let mut first_row = 0;
        for (i, p) in self.swings.iter().enumerate() {
            let xi = self.swing_x(i, x);
            let columns: Vec<usize> = (0..self.shared)
                .chain(self.offsets[i]..self.offsets[i] + xi.len() - self.shared)
                .collect();
            let block = super::jacobian(p, &xi).map_err(FitError::FittedModel)?;
            for (local, &global) in columns.iter().enumerate() {
                for r in 0..rows[i] {
                    j[(first_row + r, global)] = block[(r, local)];
                }
            }
            first_row += rows[i];
        }
        Ok(j)
    }
}

impl LeastSquares for JointProblem {
    fn free(&self) -> &[FreeParam] {
        &self.free
    }
    fn residual_count(&self) -> usize {
        self.swings.iter().map(|p| 3 * p.samples()).sum()
    }
    fn try_residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        self.blocks(x).map(|b| b.concat())
    }
    fn exhausted(&self) -> Option<BudgetExhausted> {
        self.swings.iter().find_map(Problem::exhausted)
    }
}

/// One swing of a joint fit.
#[derive(Debug, Clone, Serialize)]
pub struct JointSwing {
    /// The measurement (file, or trial and swing).
    pub data: String,
    pub samples: usize,
    pub rms_deg: f64,
    pub rms_deg_by_channel: ByChannel,
    /// Its own toe-off state, with standard errors from the joint Jacobian.
    pub initial_state: BTreeMap<String, Estimate>,
    pub q0_rad: [f64; 3],
    pub qdot0_rad_s: [f64; 3],
    /// What the plausibility check of its data let through.
    #[serde(serialize_with = "as_messages")]
    pub warnings: Vec<FitWarning>,
}

/// Everything a joint fit reports.
#[derive(Debug, Clone, Serialize)]
pub struct JointReport {
    /// RMS error over every sample of every swing.
    pub rms_deg: f64,
    /// The shared parameters, standard errors from all swings together.
    pub shared: BTreeMap<String, Estimate>,
    /// The shared parameters' names in the order of `shared_correlation`.
    pub shared_names: Vec<String>,
    pub shared_correlation: Vec<Vec<f64>>,
    pub swings: Vec<JointSwing>,
    /// Samples over all swings (3 residuals each).
    pub samples: usize,
    /// Free parameters in all: the shared ones and every swing's toe-off state.
    pub free_count: usize,
    /// Bayesian information criterion of the stacked residuals (degrees).
    pub bic: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub converged: bool,
    #[serde(serialize_with = "as_messages")]
    pub warnings: Vec<FitWarning>,
    #[serde(skip_serializing_if = "crate::model::Errata::is_empty")]
    pub thesis_errata: crate::model::Errata,
    /// The optimum in the joint problem's order (each swing's part: `swing_x`).
    #[serde(skip)]
    pub fitted: Vec<f64>,
    /// Each entry's standard error (None: not identifiable), in the same order.
    #[serde(skip)]
    pub stderr: Vec<Option<f64>>,
}

/// An estimate of free parameter `f` at `value` with standard error `stderr`.
fn estimate(f: &FreeParam, value: f64, stderr: Option<f64>) -> Estimate {
    let at_bound = near_bound(f, value);
    Estimate {
        value,
        stderr: stderr.filter(|_| !at_bound),
        unit: f.unit,
        at_bound,
        plausible: None,
    }
}

impl JointProblem {
    /// The same problem with every swing counting against one deadline (the first
    /// swing's budget: the request's), each swing its own count of evaluations.
    fn metered(&self) -> Self {
        let meter = Meter::start(self.swings[0].budget.clone());
        Self {
            swings: self.swings.iter().map(|p| p.within(&meter)).collect(),
            shared: self.shared,
            free: self.free.clone(),
            offsets: self.offsets.clone(),
            cache: Mutex::new(vec![None; self.swings.len()]),
        }
    }
}

/// Fit the joint problem by `method` within its budget and report it.
pub fn fit_joint(problem: &JointProblem, method: Method) -> Result<JointReport, FitError> {
    let metered = problem.metered();
    let out = optimise(&metered, problem.start(), method);
    if let Some(e) = LeastSquares::exhausted(&metered) {
        return Err(e.into());
    }
    let x = out.x.clone();
    let blocks = problem
        .swings
        .iter()
        .enumerate()
        .map(|(i, p)| p.residuals(&problem.swing_x(i, &x)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(FitError::FittedModel)?;
    let all: Vec<f64> = blocks.concat();
    let rss: f64 = all.iter().map(|v| v * v).sum();
    let free = problem.free();
    let names: Vec<String> = free
        .iter()
        .enumerate()
        .map(
            |(c, f)| match problem.offsets.iter().rposition(|&o| o <= c) {
                Some(i) if c >= problem.shared => format!("swing {}: {}", i + 1, f.name),
                _ => f.name.clone(),
            },
        )
        .collect();
    let scales: Vec<f64> = free
        .iter()
        .zip(&x)
        .map(|(f, v)| f.scale.max(v.abs()))
        .collect();
    let unc = uncertainty(&problem.jacobian(&x)?, rss, &names, &scales);
    let mut warnings = optimiser_warnings(&out);
    warnings.extend(unc.warnings.iter().cloned());
    for (c, f) in free.iter().enumerate() {
        if near_bound(f, x[c]) {
            warnings.push(FitWarning::AtBound {
                name: names[c].clone(),
                value: x[c],
                lower: f.lower,
                upper: f.upper,
            });
        }
    }
    let shared: BTreeMap<String, Estimate> = (0..problem.shared)
        .map(|c| {
            (
                free[c].name.clone(),
                estimate(&free[c], x[c], unc.stderr[c]),
            )
        })
        .collect();
    let mut swings = Vec::with_capacity(problem.swings.len());
    for (i, (p, r)) in problem.swings.iter().zip(&blocks).enumerate() {
        let n = p.samples();
        let gait = p.apply(&problem.swing_x(i, &x))?.gait;
        let own = problem.offsets[i]..problem.offsets[i] + p.free.len() - problem.shared;
        let initial_state = own
            .map(|c| {
                (
                    free[c].name.clone(),
                    estimate(&free[c], x[c], unc.stderr[c]),
                )
            })
            .collect();
        swings.push(JointSwing {
            data: p.data.path.clone(),
            samples: n,
            rms_deg: rms(r),
            rms_deg_by_channel: ByChannel {
                theta: rms(&r[..n]),
                sigma: rms(&r[n..2 * n]),
                phi: rms(&r[2 * n..]),
            },
            initial_state,
            q0_rad: gait.q0_rad,
            qdot0_rad_s: gait.qdot0_rad_s,
            warnings: p
                .data_warnings
                .iter()
                .cloned()
                .map(FitWarning::Data)
                .collect(),
        });
    }
    let report = JointReport {
        rms_deg: rms(&all),
        shared_names: names[..problem.shared].to_vec(),
        shared_correlation: (0..problem.shared)
            .map(|a| {
                (0..problem.shared)
                    .map(|b| unc.correlation[(a, b)])
                    .collect()
            })
            .collect(),
        shared,
        swings,
        samples: all.len() / 3,
        free_count: x.len(),
        bic: bic(rss, all.len(), x.len()),
        iterations: out.iterations,
        evaluations: out.evaluations,
        converged: out.converged,
        warnings,
        thesis_errata: problem.swings[0].layout.errata.clone(),
        fitted: x.clone(),
        stderr: unc.stderr.clone(),
    };
    let finite =
        report.rms_deg.is_finite() && report.bic.is_finite() && x.iter().all(|v| v.is_finite());
    if finite {
        Ok(report)
    } else {
        Err(FitError::NotFinite {
            what: "RMS error, BIC or parameter".into(),
        })
    }
}
