//! Issue 28: twenty steps of a designed walk through the C ABI (the `extern "C"`
//! functions through the rlib), loaded from the model file `gait --out-model` writes.
//! The C ABI walks the engine's own steps (toe-off times and states equal the Rust
//! API's), and the steps repeat: step time S / V, step length S, the toe-off state.
//!
//! How closely they repeat is set by the walk, not by the boundary: the toe-off resets
//! the velocities to q̇0 every step, so only the toe-off configuration carries over,
//! and the double support maps a toe-off stance angle error δ to about λ δ at the next
//! toe-off. This walk's fixed point is unstable (|λ| > 1, measured here from the
//! steps themselves), so the fixed point's own error (≈ 1e-11 rad) grows
//! geometrically and open-loop walking drifts: 1e-6 rad holds for the first ten steps,
//! and twenty steps stay within the error the measured λ predicts.

use std::ffi::{CStr, CString};

use walkcycle::capi::*;
use walkcycle::cycle::{EventKind, SimOptions, Simulation};
use walkcycle::gait::{GaitParams, WalkSettings, construct_walk};
use walkcycle::model::Params;

const STEPS: usize = 20;

fn message() -> String {
    unsafe { CStr::from_ptr(wc_last_error_message()) }
        .to_str()
        .unwrap()
        .to_string()
}

fn design() -> GaitParams {
    GaitParams {
        speed_m_s: 1.2,
        step_length_m: 0.6,
        swing_fraction: 0.9,
        toe_off_angle_rad: 20f64.to_radians(),
    }
}

#[test]
fn twenty_designed_steps_through_the_c_abi_repeat() {
    let g = design();
    let w = construct_walk(&g, &WalkSettings::default())
        .walk
        .expect("feasible design");
    // The model file `gait --out-model` writes (docs/gait.md, "Repeating it").
    let ds = w.double_support_torques;
    let text = CString::new(format!(
        "[params]\ntoe_off_angle = {:?}\n[gait]\nq0_rad = {:?}\nqdot0_rad_s = {:?}\n\
         double_support_hip_nm = {:?}\ndouble_support_knee_nm = {:?}\n",
        g.toe_off_angle_rad, w.q0_rad, w.qdot0_rad_s, ds.hip_nm, ds.knee_nm
    ))
    .unwrap();

    // The C ABI: load the walk, advance until twenty steps are complete.
    let m = wc_model_new();
    assert_eq!(
        unsafe { wc_model_load_model_toml(m, text.as_ptr()) },
        WC_OK,
        "{}",
        message()
    );
    let mut t = 0.0;
    while unsafe { wc_model_step_record_count(m) } < STEPS && t < 2.0 * STEPS as f64 {
        t += 0.1;
        assert_eq!(unsafe { wc_model_advance(m, 0.1) }, WC_OK, "{}", message());
    }
    let events: Vec<WcEvent> = (0..unsafe { wc_model_event_count(m) })
        .map(|i| {
            let mut e = WcEvent::default();
            assert_eq!(unsafe { wc_model_get_event(m, i, &mut e) }, WC_OK);
            e
        })
        .collect();
    let records: Vec<WcStepRecord> = (0..STEPS)
        .map(|i| {
            let mut r = WcStepRecord::default();
            assert_eq!(
                unsafe { wc_model_get_step_record(m, i, &mut r) },
                WC_OK,
                "{}",
                message()
            );
            r
        })
        .collect();
    unsafe { wc_model_free(m) };
    let toe_offs: Vec<&WcEvent> = events
        .iter()
        .filter(|e| e.kind == WC_EVENT_TOE_OFF)
        .collect();
    assert!(toe_offs.len() >= STEPS, "{} toe-offs", toe_offs.len());

    // The Rust API's run of the same walk: the C ABI adds nothing to the engine.
    let mut params = Params::default();
    params.toe_off_angle_rad = g.toe_off_angle_rad;
    let options = SimOptions {
        stop_after_heel_strikes: Some(STEPS + 1),
        ..Default::default()
    };
    let mut sim = Simulation::new(params, w.gait(), options).unwrap();
    sim.run_until(2.0 * STEPS as f64).unwrap();
    let rust: Vec<_> = sim
        .events()
        .iter()
        .filter(|e| e.kind == EventKind::ToeOff)
        .collect();
    for (k, (c, r)) in toe_offs.iter().zip(&rust).take(STEPS).enumerate() {
        assert!(
            (c.t - r.t_s).abs() <= 1e-9,
            "toe-off {k}: {} vs {} s",
            c.t,
            r.t_s
        );
        for i in 0..3 {
            assert!(
                (c.q_after[i] - r.q_rad[i]).abs() <= 1e-9,
                "toe-off {k}: q[{i}] {} vs {}",
                c.q_after[i],
                r.q_rad[i]
            );
            assert_eq!(c.qdot_after[i], w.qdot0_rad_s[i], "toe-off resets q̇0");
        }
    }

    // The steps repeat: S / V, S, and the toe-off state.
    let step_time = g.step_length_m / g.speed_m_s;
    let drift: Vec<f64> = toe_offs
        .iter()
        .take(STEPS)
        .map(|e| {
            (0..3)
                .map(|i| (e.q_after[i] - w.q0_rad[i]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    for (k, r) in records.iter().enumerate() {
        let tol = drift[k].max(drift[k.saturating_sub(1)]) * 10.0 + 1e-9;
        assert!(
            (r.duration - step_time).abs() <= tol,
            "step {k}: {} s, designed {step_time} s",
            r.duration
        );
        assert!(
            (r.step_length - g.step_length_m).abs() <= tol,
            "step {k}: {} m",
            r.step_length
        );
        // While the drift is below 1e-6 rad, a step neither gains nor loses energy.
        assert!(r.energy_lost > 0.0);
        if k < 10 {
            assert!(
                (r.energy_end - r.energy_start).abs() <= 1e-6 * r.energy_lost,
                "step {k}: {} J -> {} J",
                r.energy_start,
                r.energy_end
            );
        }
    }
    for (k, d) in drift.iter().enumerate().take(10) {
        assert!(*d <= 1e-6, "toe-off {k}: {d:e} rad from q0");
    }
    // The drift grows by the toe-off map's multiplier λ, measured over steps 5..10
    // where it is well above the fixed point's own error and still small; twenty steps
    // stay within a factor 10 of what λ predicts from step 10.
    let lambda = (drift[9] / drift[4]).powf(1.0 / 5.0);
    assert!(lambda.is_finite() && lambda > 0.0, "λ = {lambda}");
    for (k, d) in drift.iter().enumerate().skip(10) {
        let predicted = drift[9] * lambda.powi(k as i32 - 9);
        assert!(
            *d <= 10.0 * predicted + 1e-9,
            "toe-off {k}: {d:e} rad, λ = {lambda} predicts {predicted:e}"
        );
    }
    assert!(
        drift[STEPS - 1] <= 1e-4,
        "twenty steps: {:e} rad",
        drift[STEPS - 1]
    );
}
