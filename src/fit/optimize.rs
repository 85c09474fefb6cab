//! The optimisers: bounded Levenberg–Marquardt (MPFIT, via rmpfit) and the thesis's
//! proposed downhill simplex (Nelder–Mead), both on the residual of a [`LeastSquares`]
//! problem: one swing's [`Problem`], or a joint fit across swings.

use super::budget::BudgetExhausted;
use super::problem::{FreeParam, Problem};
use rmpfit::{MPConfig, MPError, MPFitter, MPPar, MPResult, MPSide, MPSuccess};

/// Residual used when the model cannot be simulated at a trial point (e.g. a
/// parameter outside its physical range): large and constant, so the optimiser
/// backs off. It is never reported as a result.
const FAILED_RESIDUAL_DEG: f64 = 1e3;

/// What the optimisers need of a problem: its free parameters, and its residuals at a
/// point of parameter space.
pub trait LeastSquares: Sync {
    fn free(&self) -> &[FreeParam];
    /// How many residuals [`try_residuals`](Self::try_residuals) gives.
    fn residual_count(&self) -> usize;
    /// The residuals at `x` (degrees); None where the model cannot be simulated.
    fn try_residuals(&self, x: &[f64]) -> Option<Vec<f64>>;
    /// What the running fit spent, once that is more than its budget.
    fn exhausted(&self) -> Option<BudgetExhausted>;
    /// The residuals at `x` as a finite-difference Jacobian's columns take them: by
    /// default [`try_residuals`](Self::try_residuals).
    fn try_jacobian_residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        self.try_residuals(x)
    }
    /// Whether [`try_jacobian_residuals`](Self::try_jacobian_residuals) simulates
    /// otherwise than [`try_residuals`](Self::try_residuals) (the columns then
    /// difference against residuals of their own kind at the point itself).
    fn jacobian_residuals_differ(&self) -> bool {
        false
    }
    /// Whether a Jacobian's columns may be simulated in parallel: true where each
    /// residual evaluation stands alone (not for a problem that caches per part).
    fn parallel_columns(&self) -> bool {
        false
    }
}

impl LeastSquares for Problem {
    fn free(&self) -> &[FreeParam] {
        &self.free
    }
    fn residual_count(&self) -> usize {
        3 * self.samples()
    }
    fn try_residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        self.residuals(x).ok()
    }
    fn exhausted(&self) -> Option<BudgetExhausted> {
        Problem::exhausted(self)
    }
    fn try_jacobian_residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        self.jacobian_residuals(x).ok()
    }
    fn jacobian_residuals_differ(&self) -> bool {
        self.jacobian_options() != self.options
    }
    fn parallel_columns(&self) -> bool {
        true
    }
}

/// The finite-difference step of each free parameter at `x`.
pub(crate) fn difference_steps(free: &[FreeParam], x: &[f64]) -> Vec<f64> {
    free.iter()
        .zip(x)
        .map(|(f, &v)| 1e-6 * f.scale.max(v.abs()))
        .collect()
}

/// Forward-difference Jacobian columns at `x` with `steps` (residual units per unit
/// of each parameter; backward where a step would cross the upper bound) for the columns
/// `wanted` asks for, from the residuals `simulate` gives; `at_x`: those at `x`
/// if they are known. With `parallel` the columns are simulated on rayon's threads
/// (each column is the same number either way): a stepwise round fits fewer
/// candidates than there are cores.
pub(crate) fn forward_columns<E: Send>(
    free: &[FreeParam],
    simulate: impl Fn(&[f64]) -> Result<Vec<f64>, E> + Sync,
    x: &[f64],
    steps: &[f64],
    at_x: Option<&[f64]>,
    wanted: &[bool],
    parallel: bool,
) -> Result<Vec<Option<Vec<f64>>>, E> {
    use rayon::prelude::*;
    let base = match at_x {
        Some(r) => r.to_vec(),
        None => simulate(x)?,
    };
    let column = |i: usize| -> Result<Option<Vec<f64>>, E> {
        if !wanted[i] {
            return Ok(None);
        }
        let mut h = steps[i];
        if x[i] > free[i].upper - h {
            h = -h;
        }
        let mut xh = x.to_vec();
        xh[i] += h;
        let r = simulate(&xh)?;
        Ok(Some(
            r.iter().zip(&base).map(|(a, b)| (a - b) / h).collect(),
        ))
    };
    if parallel {
        (0..free.len()).into_par_iter().map(column).collect()
    } else {
        (0..free.len()).map(column).collect()
    }
}

pub struct Outcome {
    pub x: Vec<f64>,
    pub iterations: usize,
    pub evaluations: usize,
    pub converged: bool,
    pub message: String,
    /// Set when LM ended on a bound and simplex restarts followed: LM's iterations.
    pub restarted: Option<usize>,
}

struct Lm<'a, P: ?Sized> {
    problem: &'a P,
    pars: Vec<MPPar>,
    config: MPConfig,
    evaluations: usize,
    /// The last few points evaluated and their residuals: LM asks for a Jacobian
    /// where it has already evaluated the residuals.
    recent: Vec<(Vec<f64>, Vec<f64>)>,
    /// Each parameter's difference step, from the start (as MPFIT's fixed steps).
    steps: Vec<f64>,
}

/// How many of the last evaluations [`Lm`] keeps (a Jacobian is taken at the last
/// accepted point, at most a few rejected trial points back).
const RECENT_EVALUATIONS: usize = 4;

impl<P: LeastSquares + ?Sized> MPFitter for Lm<'_, P> {
    fn eval(&mut self, params: &[f64], deviates: &mut [f64]) -> MPResult<()> {
        self.evaluations += 1;
        if self.problem.exhausted().is_some() {
            return Err(MPError::Eval);
        }
        match self.problem.try_residuals(params) {
            Some(r) => deviates.copy_from_slice(&r),
            None => deviates.fill(FAILED_RESIDUAL_DEG),
        }
        if self.recent.len() == RECENT_EVALUATIONS {
            self.recent.remove(0);
        }
        self.recent.push((params.to_vec(), deviates.to_vec()));
        if deviates.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(MPError::Eval)
        }
    }
    /// The Jacobian by forward differences, as MPFIT's own would be, but with the
    /// problem's Jacobian residuals (looser simulations).
    fn jacobian(
        &mut self,
        params: &[f64],
        deviates: &mut [f64],
        derivs: &mut [Option<Vec<f64>>],
    ) -> MPResult<()> {
        match self.recent.iter().rev().find(|(x, _)| x == params) {
            Some((_, r)) => deviates.copy_from_slice(r),
            None => self.eval(params, deviates)?,
        }
        let problem = self.problem;
        let differ = problem.jacobian_residuals_differ();
        let wanted: Vec<bool> = derivs.iter().map(Option::is_some).collect();
        let at_x = (!differ).then_some(&*deviates);
        let m = problem.residual_count();
        let simulate = |x: &[f64]| match problem.exhausted() {
            Some(_) => Err(MPError::Eval),
            None => Ok(problem
                .try_jacobian_residuals(x)
                .unwrap_or_else(|| vec![FAILED_RESIDUAL_DEG; m])),
        };
        let columns = forward_columns(
            problem.free(),
            simulate,
            params,
            &self.steps,
            at_x,
            &wanted,
            problem.parallel_columns(),
        )?;
        self.evaluations += usize::from(differ) + wanted.iter().filter(|w| **w).count();
        for (d, c) in derivs.iter_mut().zip(columns) {
            if let (Some(d), Some(c)) = (d, c) {
                d.copy_from_slice(&c);
            }
        }
        if derivs.iter().flatten().flatten().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(MPError::Eval)
        }
    }
    fn number_of_points(&self) -> usize {
        self.problem.residual_count()
    }
    fn config(&self) -> &MPConfig {
        &self.config
    }
    fn parameters(&self) -> &[MPPar] {
        &self.pars
    }
}

/// Bounded Levenberg–Marquardt with one-sided (forward, or backward at an upper
/// bound) difference Jacobians.
pub fn levenberg_marquardt<P: LeastSquares + ?Sized>(
    problem: &P,
    x0: &[f64],
    max_iter: usize,
) -> Outcome {
    let pars = problem
        .free()
        .iter()
        .map(|f| {
            let mut p = MPPar::default();
            p.limited_low = f.lower.is_finite();
            p.limit_low = f.lower;
            p.limited_up = f.upper.is_finite();
            p.limit_up = f.upper;
            // Forward differences (`Lm::jacobian`): half the evaluations of central
            // ones per Jacobian.
            p.side = MPSide::User;
            p
        })
        .collect();
    let mut config = MPConfig::new();
    // LM stops when the predicted relative fall of the sum of squares is below
    // ftol: near the optimum that fall is (δ/stderr)²/dof for a parameter δ away,
    // so 1e-10 leaves every parameter within sqrt(1e-10 dof) standard errors of the
    // optimum: 1.2e-4 for one swing's ~150 residuals, 1e-3 for 10 000 (1e-12 spent
    // a sixth of a diagnosis's evaluations on digits below that).
    config.ftol = 1e-10;
    config.xtol = 1e-10;
    config.max_iter = max_iter;
    let mut lm = Lm {
        problem,
        pars,
        config,
        evaluations: 0,
        recent: Vec::new(),
        steps: difference_steps(problem.free(), x0),
    };
    let mut x: Vec<f64> = x0
        .iter()
        .zip(problem.free())
        .map(|(&v, f)| v.clamp(f.lower, f.upper))
        .collect();
    match lm.mpfit(&mut x) {
        Ok(status) => Outcome {
            x,
            iterations: status.n_iter,
            evaluations: lm.evaluations,
            converged: !matches!(status.success, MPSuccess::MaxIter | MPSuccess::NotDone),
            message: format!("{:?}", status.success),
            restarted: None,
        },
        Err(e) => Outcome {
            x,
            iterations: 0,
            evaluations: lm.evaluations,
            converged: false,
            message: format!("Levenberg-Marquardt stopped: {e:?}"),
            restarted: None,
        },
    }
}

/// The sum of squares at `x`, infinite where the model cannot be simulated.
pub fn cost<P: LeastSquares + ?Sized>(problem: &P, x: &[f64]) -> f64 {
    problem
        .try_residuals(x)
        .map_or(f64::INFINITY, |r| r.iter().map(|v| v * v).sum())
}

/// Nelder–Mead downhill simplex on the sum of squares, in coordinates scaled by each
/// parameter's typical size and clamped to its bounds.
pub fn nelder_mead<P: LeastSquares + ?Sized>(problem: &P, x0: &[f64], max_evals: usize) -> Outcome {
    let n = x0.len();
    let free = problem.free();
    let clamp = |x: &mut Vec<f64>| {
        for (v, f) in x.iter_mut().zip(free) {
            *v = v.clamp(f.lower, f.upper);
        }
    };
    let mut simplex: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut v = x0.to_vec();
        v[i] += 10.0 * free[i].scale.max(0.05 * v[i].abs());
        clamp(&mut v);
        simplex.push(v);
    }
    let mut f: Vec<f64> = simplex.iter().map(|v| cost(problem, v)).collect();
    let mut evals = n + 1;
    let mut iterations = 0;
    let converged = loop {
        let mut idx: Vec<usize> = (0..=n).collect();
        idx.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
        simplex = idx.iter().map(|&i| simplex[i].clone()).collect();
        f = idx.iter().map(|&i| f[i]).collect();
        let spread = (f[n] - f[0]).abs() / (f[0].abs() + 1e-30);
        if spread < 1e-12 || f[n] - f[0] < 1e-14 {
            break true;
        }
        if evals >= max_evals || problem.exhausted().is_some() {
            break false;
        }
        iterations += 1;
        let centroid: Vec<f64> = (0..n)
            .map(|k| simplex[..n].iter().map(|v| v[k]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| {
            let mut v: Vec<f64> = (0..n)
                .map(|k| centroid[k] + t * (simplex[n][k] - centroid[k]))
                .collect();
            clamp(&mut v);
            v
        };
        let xr = along(-1.0);
        let fr = cost(problem, &xr);
        evals += 1;
        if fr < f[0] {
            let xe = along(-2.0);
            let fe = cost(problem, &xe);
            evals += 1;
            (simplex[n], f[n]) = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < f[n - 1] {
            (simplex[n], f[n]) = (xr, fr);
        } else {
            let xc = if fr < f[n] { along(-0.5) } else { along(0.5) };
            let fc = cost(problem, &xc);
            evals += 1;
            if fc < f[n].min(fr) {
                (simplex[n], f[n]) = (xc, fc);
            } else {
                for i in 1..=n {
                    let mut v: Vec<f64> = (0..n)
                        .map(|k| simplex[0][k] + 0.5 * (simplex[i][k] - simplex[0][k]))
                        .collect();
                    clamp(&mut v);
                    f[i] = cost(problem, &v);
                    simplex[i] = v;
                }
                evals += n;
            }
        }
    };
    Outcome {
        x: simplex[0].clone(),
        iterations,
        evaluations: evals,
        converged,
        restarted: None,
        message: if converged {
            "simplex converged".into()
        } else {
            format!("stopped after {evals} evaluations")
        },
    }
}
