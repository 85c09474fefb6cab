//! A run saved as bytes and restored: the FMU's state and the C ABI's copies.

use super::engine::{RunState, Simulation, walkers_of};
use super::error::SimError;
use super::gait::Gait;
use super::options::SimOptions;
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// What a saved simulation holds.
#[derive(Serialize, Deserialize)]
struct Saved {
    #[serde(flatten)]
    model: Model,
    gait: Gait,
    options: SimOptions,
    run: RunState,
}

impl Simulation {
    /// The whole run (model, options, state) as bytes; restored by [`from_bytes`](Self::from_bytes).
    pub fn to_bytes(&self) -> Vec<u8> {
        let saved = Saved {
            model: self.model.clone(),
            gait: self.gait,
            options: self.options,
            run: self.run.clone(),
        };
        serde_json::to_vec(&saved).expect("the run state serialises")
    }

    /// A run restored from [`to_bytes`](Self::to_bytes), checked as the constructor
    /// checks a new one.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, SimError> {
        let saved: Saved = serde_json::from_slice(bytes).map_err(|e| {
            SimError::Input(format!("serialized state is corrupt or truncated: {e}"))
        })?;
        Simulation::validate_inputs(&saved.model, &saved.gait, &saved.options)?;
        // A restored state passes the checks of a constructed one.
        saved.run.validate(&saved.options)?;
        Ok(Simulation {
            walkers: walkers_of(&saved.model),
            model: saved.model,
            gait: saved.gait,
            options: saved.options,
            run: saved.run,
            deadline: Default::default(),
        })
    }
}

/// Restored angles beyond this (rad) are no state the model can reach.
const MAX_RESTORED_ANGLE_RAD: f64 = 4.0 * std::f64::consts::PI;
/// Restored angular rates beyond this (rad/s) are no state the model can reach.
const MAX_RESTORED_RATE_RAD_S: f64 = 1e3;

impl RunState {
    /// A restored run must be one a simulation could have reached: finite times and
    /// states in range, the integrator on the run's options (the stance leg is
    /// checked as it is read).
    fn validate(&self, o: &SimOptions) -> Result<(), SimError> {
        let r = self;
        let bad = |what: String| Err(SimError::Input(format!("serialized state: {what}")));
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(r.t.is_finite() && r.t >= 0.0 && r.swing_start_t.is_finite() && r.swing_start_t <= r.t)
        {
            return bad(format!(
                "time {} s (swing start {} s) is not a time of a run",
                r.t, r.swing_start_t
            ));
        }
        for (i, v) in r.y.iter().enumerate() {
            let limit = match i {
                0..3 => MAX_RESTORED_ANGLE_RAD,
                3..6 => MAX_RESTORED_RATE_RAD_S,
                _ => f64::MAX,
            };
            if !(v.is_finite() && v.abs() <= limit) {
                return bad(format!(
                    "y[{i}] = {v} is outside the range of the model's states"
                ));
            }
        }
        if r.stepper.opts != o.stepper {
            return bad("the integrator's options differ from the run's".into());
        }
        let st = &r.stepper;
        if !(finite(st.y.as_slice())
            && st.t.is_finite()
            && st.t_start.is_finite()
            && st.t_start <= st.t
            && st.next_h().is_finite()
            && st.next_h() > 0.0)
        {
            return bad("the integrator's state is not finite".into());
        }
        if let Some(p) = &r.pending
            && !p.is_finite()
        {
            return bad("the pending step is not finite".into());
        }
        let books = [
            r.origin_x,
            r.toe.x,
            r.toe.y,
            r.torques[0],
            r.torques[1],
            r.knee_lock_loss_j,
            r.heel_strike_loss_j,
            r.layout_change_j,
            r.muscle_work_j,
            r.step_viscous_ref_j,
            r.step_input_ref_j,
        ];
        if !finite(&books) {
            return bad("a position, torque or energy book is not finite".into());
        }
        Ok(())
    }
}
