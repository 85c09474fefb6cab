//! Books per leg and left/right symmetry of a walk whose legs may differ: each step
//! (toe-off to toe-off) belongs to the leg that swings in it.

use super::records::StepRecord;
use crate::model::walker::Leg;
use serde::{Deserialize, Serialize};

/// The energy books and the mean step of one leg's swings (J, s, m).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LegBooks {
    /// Complete steps in which this leg swung.
    pub steps: usize,
    pub mean_step_time_s: f64,
    pub mean_step_length_m: f64,
    /// Lost at this leg's knee stop (the knee-lock impact).
    pub knee_lock_loss_j: f64,
    /// Lost when this leg's heel struck.
    pub heel_strike_loss_j: f64,
    /// Dissipated by joint viscosity and knee devices in these steps.
    pub viscous_loss_j: f64,
    /// Work of joint-torque inputs and knee springs in these steps.
    pub input_work_j: f64,
    /// Muscle work at the toe-offs that start these swings.
    pub muscle_work_j: f64,
    pub layout_change_j: f64,
    /// Sum of the steps' books residuals (should be round-off).
    pub books_residual_j: f64,
}

/// Both legs' books and the walk's asymmetry.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Symmetry {
    pub left: LegBooks,
    pub right: LegBooks,
    /// (right − left) / mean of the legs' mean step times (fraction; 0 when a leg has
    /// no complete step).
    pub step_time_asymmetry: f64,
    /// (right − left) / mean of the legs' mean step lengths (fraction).
    pub step_length_asymmetry: f64,
}

impl Symmetry {
    /// The books of the complete steps, each step given to the leg that swings in it.
    pub fn of(steps: &[StepRecord]) -> Self {
        let mut legs = [LegBooks::default(); 2];
        for s in steps.iter().filter(|s| s.complete) {
            let b = &mut legs[s.stance_leg.other().index()];
            b.steps += 1;
            b.mean_step_time_s += s.duration_s;
            b.mean_step_length_m += s.step_length_m;
            b.knee_lock_loss_j += s.knee_lock_loss_j;
            b.heel_strike_loss_j += s.heel_strike_loss_j;
            b.viscous_loss_j += s.viscous_loss_j;
            b.input_work_j += s.input_work_j;
            b.muscle_work_j += s.muscle_work_j;
            b.layout_change_j += s.layout_change_j;
            b.books_residual_j += s.books_residual_j();
        }
        for b in &mut legs {
            if b.steps > 0 {
                b.mean_step_time_s /= b.steps as f64;
                b.mean_step_length_m /= b.steps as f64;
            }
        }
        let [left, right] = legs;
        let asym = |l: f64, r: f64| {
            if left.steps > 0 && right.steps > 0 && l + r != 0.0 {
                (r - l) / (0.5 * (l + r))
            } else {
                0.0
            }
        };
        Self {
            left,
            right,
            step_time_asymmetry: asym(left.mean_step_time_s, right.mean_step_time_s),
            step_length_asymmetry: asym(left.mean_step_length_m, right.mean_step_length_m),
        }
    }

    pub fn leg(&self, leg: Leg) -> &LegBooks {
        match leg {
            Leg::Left => &self.left,
            Leg::Right => &self.right,
        }
    }
}
