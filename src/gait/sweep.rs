//! Sweeps over a grid of gait parameters, sharding and merging.
//!
//! The grid is the Cartesian product of four axes (V, S, F, A), flattened row-major
//! with the toe-off angle varying fastest: index = ((iV · nS + iS) · nF + iF) · nA + iA.
//! Shard I/N holds the grid indices i with i mod N = I. Outputs are sorted by index, so
//! merging the shards' JSON tables reproduces the unsharded table byte for byte.

use super::{GaitParams, Infeasible, WalkOutcome, WalkSettings, construct_walk};
use crate::data::csv_quote;
use crate::shard::{Shard, merge_rows, table_from_json, table_to_json};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One axis: `count` values from `start` to `stop` inclusive (count 1: `start`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub start: f64,
    pub stop: f64,
    pub count: usize,
}

impl Axis {
    pub fn fixed(v: f64) -> Self {
        Self {
            start: v,
            stop: v,
            count: 1,
        }
    }

    /// `X` (fixed) or `START:STOP:COUNT`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        let num = |p: &str| {
            p.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("'{s}': '{p}' is not a finite number"))
        };
        match parts.len() {
            1 => Ok(Self::fixed(num(parts[0])?)),
            3 => {
                let count: usize = parts[2].parse().ok().filter(|&c| c >= 1).ok_or_else(|| {
                    format!("'{s}': count '{}' must be an integer >= 1", parts[2])
                })?;
                Ok(Self {
                    start: num(parts[0])?,
                    stop: num(parts[1])?,
                    count,
                })
            }
            _ => Err(format!(
                "'{s}': expected a value or START:STOP:COUNT, e.g. 0.4:0.8:20"
            )),
        }
    }

    pub fn value(&self, i: usize) -> f64 {
        if self.count <= 1 {
            self.start
        } else {
            self.start + (self.stop - self.start) * i as f64 / (self.count - 1) as f64
        }
    }

    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }
}

/// The grid: speed (m/s), step length (m), swing fraction, toe-off angle (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub speed_m_s: Axis,
    pub step_length_m: Axis,
    pub swing_fraction: Axis,
    pub toe_off_angle_rad: Axis,
}

impl Grid {
    pub fn axes(&self) -> [&Axis; 4] {
        [
            &self.speed_m_s,
            &self.step_length_m,
            &self.swing_fraction,
            &self.toe_off_angle_rad,
        ]
    }

    pub fn len(&self) -> usize {
        self.axes().iter().map(|a| a.count).product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Axis indices of grid index `i` (row-major, toe-off angle fastest).
    pub fn indices(&self, mut i: usize) -> [usize; 4] {
        let mut out = [0; 4];
        for (k, a) in self.axes().iter().enumerate().rev() {
            out[k] = i % a.count;
            i /= a.count;
        }
        out
    }

    pub fn point(&self, i: usize) -> GaitParams {
        let ix = self.indices(i);
        GaitParams {
            speed_m_s: self.speed_m_s.value(ix[0]),
            step_length_m: self.step_length_m.value(ix[1]),
            swing_fraction: self.swing_fraction.value(ix[2]),
            toe_off_angle_rad: self.toe_off_angle_rad.value(ix[3]),
        }
    }
}

/// One row of a sweep table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    pub index: usize,
    #[serde(flatten)]
    pub outcome: WalkOutcome,
}

/// A sweep's table: the grid, which shard (None for a whole or merged sweep) and the
/// rows sorted by grid index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepTable {
    pub schema: String,
    pub grid: Grid,
    pub shard: Option<Shard>,
    pub rows: Vec<SweepRow>,
}

pub const SCHEMA: &str = "walkcycle.sweep/1";

/// Run the shard's grid points in parallel (rayon); `progress` is called once per walk.
pub fn run_sweep(
    grid: &Grid,
    shard: Shard,
    settings: &WalkSettings,
    progress: &(dyn Fn() + Sync),
) -> SweepTable {
    use rayon::prelude::*;
    let idx = shard.indices(grid.len());
    let rows: Vec<SweepRow> = idx
        .par_iter()
        .map(|&i| {
            let outcome = construct_walk(&grid.point(i), settings);
            progress();
            SweepRow { index: i, outcome }
        })
        .collect();
    SweepTable {
        schema: SCHEMA.into(),
        grid: *grid,
        shard: shard.recorded(),
        rows,
    }
}

/// Combine shard tables into the table of the whole grid; every grid index must occur
/// exactly once.
pub fn merge(tables: &[SweepTable]) -> Result<SweepTable, String> {
    let first = tables.first().ok_or("no tables to merge")?;
    let grid = first.grid;
    let mut rows: Vec<SweepRow> = Vec::with_capacity(grid.len());
    for t in tables {
        if t.grid != grid {
            return Err("the tables come from different grids".into());
        }
        rows.extend(t.rows.iter().cloned());
    }
    let rows = merge_rows(rows, grid.len(), |r| r.index, "grid index")?;
    Ok(SweepTable {
        schema: SCHEMA.into(),
        grid,
        shard: None,
        rows,
    })
}

pub fn to_json(t: &SweepTable) -> String {
    table_to_json(t)
}

pub fn from_json(s: &str) -> Result<SweepTable, String> {
    table_from_json(s, SCHEMA, "sweep table")
}

pub const CSV_HEADER: &str = "index,speed_m_s,step_length_m,swing_fraction,toe_off_angle_rad,\
feasible,reason,theta0_rad,sigma0_rad,phi0_rad,theta_dot0_rad_s,sigma_dot0_rad_s,phi_dot0_rad_s,\
swing_time_s,knee_lock_t_s,heel_strike_t_s,toe_off_t_s,double_support_s,simulated_speed_m_s,\
knee_lock_loss_j,heel_strike_loss_j,layout_change_j,viscous_loss_j,muscle_work_j,energy_lost_j,\
energy_lost_per_m_j,cost_of_transport,stability_index,sensitivity_s,cycle_closure_rad,\
books_residual_j,message";

/// The table as CSV (one row per grid point; empty metric fields when infeasible).
pub fn to_csv(t: &SweepTable) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in &t.rows {
        let g = &r.outcome.gait;
        let _ = write!(
            out,
            "{},{},{},{},{},",
            r.index, g.speed_m_s, g.step_length_m, g.swing_fraction, g.toe_off_angle_rad
        );
        match (&r.outcome.walk, &r.outcome.infeasible) {
            (Some(w), _) => {
                let v = [
                    w.q0_rad[0],
                    w.q0_rad[1],
                    w.q0_rad[2],
                    w.qdot0_rad_s[0],
                    w.qdot0_rad_s[1],
                    w.qdot0_rad_s[2],
                    w.swing_time_s,
                    w.knee_lock_t_s,
                    w.heel_strike_t_s,
                    w.toe_off_t_s,
                    w.double_support_s,
                    w.simulated_speed_m_s,
                    w.knee_lock_loss_j,
                    w.heel_strike_loss_j,
                    w.layout_change_j,
                    w.viscous_loss_j,
                    w.muscle_work_j,
                    w.energy_lost_j,
                    w.energy_lost_per_m_j,
                    w.cost_of_transport,
                    w.stability_index,
                    w.sensitivity_s,
                    w.cycle_closure_rad,
                    w.books_residual_j,
                ];
                out.push_str("true,feasible");
                for x in v {
                    let _ = write!(out, ",{x}");
                }
                out.push_str(",\n");
            }
            (None, reason) => {
                let (code, msg) = reason
                    .as_ref()
                    .map_or(("unknown".to_string(), String::new()), |r: &Infeasible| {
                        (r.code().to_string(), r.message())
                    });
                let _ = write!(out, "false,{code}");
                out.push_str(&",".repeat(24));
                let _ = writeln!(out, ",{}", csv_quote(&msg));
            }
        }
    }
    out
}
