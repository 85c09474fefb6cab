//! The optimum walk at a given speed: Nelder–Mead over step length, swing
//! fraction and toe-off angle on the cost of transport, infeasible points penalised,
//! started from the best point of a coarse grid; and how flat the optimum is.

use super::sweep::{Axis, Grid, run_sweep};
use super::{GaitParams, WalkOutcome, WalkSettings, construct_walk};
use crate::shard::Shard;
use serde::Serialize;

/// Cost of an infeasible or out-of-bounds point (the cost of transport of any walk of
/// this model is far below it).
pub const PENALTY: f64 = 1e3;

/// Box of the search: (step length m, swing fraction, toe-off angle rad).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Bounds {
    pub lower: [f64; 3],
    pub upper: [f64; 3],
}

/// The default box holds the swing fractions where the model's walks repeat: its
/// double support lasts only a few hundredths of a second (docs/gait.md).
impl Default for Bounds {
    fn default() -> Self {
        Self {
            lower: [0.2, 0.8, 5f64.to_radians()],
            upper: [1.2, 0.95, 60f64.to_radians()],
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct OptimizeReport {
    pub speed_m_s: f64,
    pub optimum: WalkOutcome,
    pub cost_of_transport: f64,
    /// Best point of the start grid and its cost.
    pub start: GaitParams,
    pub start_cost: f64,
    /// Every start-grid point's cost (+∞ when infeasible).
    pub grid_costs: Vec<(GaitParams, f64)>,
    pub evaluations: usize,
    /// Step lengths (m) within 5 % of the minimum cost, with F and A at the optimum
    /// (a scan of `flat_scan` points); None when only the optimum itself qualifies.
    pub flat_step_length_m: Option<[f64; 2]>,
    pub flat_scan: Vec<(f64, f64)>,
}

fn gait_of(v: f64, x: &[f64; 3]) -> GaitParams {
    GaitParams {
        speed_m_s: v,
        step_length_m: x[0],
        swing_fraction: x[1],
        toe_off_angle_rad: x[2],
    }
}

fn penalised(v: f64, x: &[f64; 3], b: &Bounds, s: &WalkSettings) -> f64 {
    if (0..3).any(|k| x[k] < b.lower[k] || x[k] > b.upper[k]) {
        return PENALTY;
    }
    let c = construct_walk(&gait_of(v, x), s).cost();
    if c.is_finite() { c } else { PENALTY }
}

/// Minimise the cost of transport at speed `v`, starting from the best of a
/// `n_grid`³ grid over `bounds`.
pub fn optimize(
    v: f64,
    bounds: &Bounds,
    n_grid: usize,
    max_evals: usize,
    s: &WalkSettings,
) -> Result<OptimizeReport, String> {
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("speed {v} m/s: allowed > 0"));
    }
    let n = n_grid.max(2);
    let axis = |k: usize| Axis {
        start: bounds.lower[k] + 0.1 * (bounds.upper[k] - bounds.lower[k]),
        stop: bounds.upper[k] - 0.1 * (bounds.upper[k] - bounds.lower[k]),
        count: n,
    };
    let grid = Grid {
        speed_m_s: Axis::fixed(v),
        step_length_m: axis(0),
        swing_fraction: axis(1),
        toe_off_angle_rad: axis(2),
    };
    let table = run_sweep(&grid, Shard::ALL, s, &|| {});
    let grid_costs: Vec<(GaitParams, f64)> = table
        .rows
        .iter()
        .map(|r| (r.outcome.gait, r.outcome.cost()))
        .collect();
    let (start, start_cost) = grid_costs
        .iter()
        .copied()
        .filter(|(_, c)| c.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| format!("no feasible walk on the {n}x{n}x{n} start grid at V = {v} m/s"))?;
    let x0 = [
        start.step_length_m,
        start.swing_fraction,
        start.toe_off_angle_rad,
    ];
    // Nelder–Mead on the penalised cost.
    let scale = [0.05, 0.05, 3f64.to_radians()];
    let mut simplex: Vec<[f64; 3]> = vec![x0];
    for k in 0..3 {
        let mut p = x0;
        p[k] += scale[k];
        simplex.push(p);
    }
    let mut f: Vec<f64> = simplex.iter().map(|x| penalised(v, x, bounds, s)).collect();
    let mut evals = 4;
    while evals < max_evals {
        let mut idx: Vec<usize> = (0..4).collect();
        idx.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
        simplex = idx.iter().map(|&i| simplex[i]).collect();
        f = idx.iter().map(|&i| f[i]).collect();
        let size = (1..4)
            .map(|i| {
                (0..3)
                    .map(|k| ((simplex[i][k] - simplex[0][k]) / scale[k]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if f[3] - f[0] < 1e-9 * f[0].abs().max(1e-12) || size < 1e-4 {
            break;
        }
        let c: [f64; 3] = std::array::from_fn(|k| (0..3).map(|i| simplex[i][k]).sum::<f64>() / 3.0);
        let along =
            |t: f64| -> [f64; 3] { std::array::from_fn(|k| c[k] + t * (simplex[3][k] - c[k])) };
        let xr = along(-1.0);
        let fr = penalised(v, &xr, bounds, s);
        evals += 1;
        if fr < f[0] {
            let xe = along(-2.0);
            let fe = penalised(v, &xe, bounds, s);
            evals += 1;
            (simplex[3], f[3]) = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < f[2] {
            (simplex[3], f[3]) = (xr, fr);
        } else {
            let xc = if fr < f[3] { along(-0.5) } else { along(0.5) };
            let fc = penalised(v, &xc, bounds, s);
            evals += 1;
            if fc < f[3].min(fr) {
                (simplex[3], f[3]) = (xc, fc);
            } else {
                for i in 1..4 {
                    simplex[i] = std::array::from_fn(|k| {
                        simplex[0][k] + 0.5 * (simplex[i][k] - simplex[0][k])
                    });
                    f[i] = penalised(v, &simplex[i], bounds, s);
                }
                evals += 3;
            }
        }
    }
    let best = (0..4).min_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap_or(0);
    let xb = simplex[best];
    let optimum = construct_walk(&gait_of(v, &xb), s);
    let cost = optimum.cost();
    // Flatness: scan the step length with F and A at the optimum.
    let m = 41;
    let flat_scan: Vec<(f64, f64)> = (0..m)
        .map(|i| {
            let sl =
                bounds.lower[0] + (bounds.upper[0] - bounds.lower[0]) * i as f64 / (m - 1) as f64;
            (
                sl,
                construct_walk(&gait_of(v, &[sl, xb[1], xb[2]]), s).cost(),
            )
        })
        .collect();
    let within: Vec<f64> = flat_scan
        .iter()
        .filter(|(_, c)| c.is_finite() && *c <= 1.05 * cost)
        .map(|(sl, _)| *sl)
        .collect();
    let flat = (!within.is_empty()).then(|| {
        let lo = within
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .min(xb[0]);
        let hi = within
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            .max(xb[0]);
        [lo, hi]
    });
    Ok(OptimizeReport {
        speed_m_s: v,
        optimum,
        cost_of_transport: cost,
        start,
        start_cost,
        grid_costs,
        evaluations: evals,
        flat_step_length_m: flat,
        flat_scan,
    })
}
