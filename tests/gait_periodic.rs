//! Issue 28: designed walks that repeat. A feasible walk returns to its toe-off state
//! after its double support, in the designed step time S / V with the designed swing
//! time F S / V, and its books balance; a design that cannot repeat says why.

use rayon::prelude::*;
use walkcycle::cycle::{EventKind, SimOptions, Simulation};
use walkcycle::gait::*;
use walkcycle::model::Params;

fn gait(v: f64, s: f64, f: f64) -> GaitParams {
    GaitParams {
        speed_m_s: v,
        step_length_m: s,
        swing_fraction: f,
        toe_off_angle_rad: 20f64.to_radians(),
    }
}

/// The acceptance tolerances of one feasible walk.
fn assert_repeats(g: &GaitParams, w: &WalkReport) {
    let step_time = g.step_length_m / g.speed_m_s;
    let label = format!("{g:?}");
    assert!(
        w.cycle_closure_rad <= 1e-6,
        "{label}: {}",
        w.cycle_closure_rad
    );
    assert!(
        w.cycle_closure_rad_s <= 1e-6,
        "{label}: {}",
        w.cycle_closure_rad_s
    );
    assert!(
        (w.step_time_s - step_time).abs() <= 1e-6 * step_time,
        "{label}: step {} s",
        w.step_time_s
    );
    assert!(
        (w.simulated_speed_m_s - g.speed_m_s).abs() <= 1e-6 * g.speed_m_s,
        "{label}: {} m/s",
        w.simulated_speed_m_s
    );
    assert!(
        (w.swing_time_s - g.swing_time_s()).abs() <= 1e-6 * step_time,
        "{label}: swing {} s",
        w.swing_time_s
    );
    // Books: muscle work = losses + the lumped layout's relabelling, to 1e-9 relative.
    assert!(
        w.books_residual_j.abs() <= 1e-9 * w.muscle_work_j.abs().max(w.energy_lost_j),
        "{label}: books {} J of {} J",
        w.books_residual_j,
        w.energy_lost_j
    );
    assert!(
        (w.muscle_work_j - w.energy_lost_j - w.layout_change_j).abs() <= 1e-6 * w.energy_lost_j,
        "{label}: muscle {} J, lost {} J",
        w.muscle_work_j,
        w.energy_lost_j
    );
}

const REASONS: [&str; 9] = [
    "invalid_input",
    "toe_off_unreachable",
    "no_shooting_solution",
    "knee_never_locks",
    "heel_strike_knee_flexed",
    "toe_scuff",
    "no_toe_off",
    "no_double_support",
    "simulation_failed",
];

#[test]
fn the_acceptance_grid_repeats_or_says_why() {
    // 5 speeds × 3 step lengths × 7 swing fractions = 105 designs.
    let mut designs = Vec::new();
    for iv in 0..5 {
        for is in 0..3 {
            for i_f in 0..7 {
                designs.push(gait(
                    0.8 + 0.2 * iv as f64,
                    0.5 + 0.1 * is as f64,
                    0.35 + 0.05 * i_f as f64,
                ));
            }
        }
    }
    assert_eq!(designs.len(), 105);
    let settings = WalkSettings::default();
    let outcomes: Vec<WalkOutcome> = designs
        .par_iter()
        .map(|g| construct_walk(g, &settings))
        .collect();
    let mut long_double_support = 0;
    for o in &outcomes {
        match (&o.walk, &o.infeasible) {
            (Some(w), None) => assert_repeats(&o.gait, w),
            (None, Some(r)) => {
                assert!(REASONS.contains(&r.code()), "{}", r.code());
                assert!(!r.message().is_empty() && !r.message().contains("NaN"));
                if let Infeasible::NoDoubleSupport { detail } = r {
                    assert!(detail.contains("the design needs D"), "{detail}");
                    long_double_support += 1;
                }
            }
            _ => panic!("an outcome is a walk or a reason: {o:?}"),
        }
    }
    // The model's double support lasts a few hundredths of a second under any
    // plausible hip torque: designs whose double support is longer cannot repeat.
    assert!(long_double_support > 30, "{long_double_support}");
}

/// Designs with a short double support, as in human walking (swing ≈ 80 % of a step).
fn human_like() -> Vec<GaitParams> {
    vec![
        gait(1.6, 0.5, 0.85),
        gait(1.2, 0.6, 0.9),
        gait(1.4, 0.6, 0.88),
        gait(1.0, 0.5, 0.9),
    ]
}

#[test]
fn short_double_supports_repeat_at_the_designed_speed() {
    let settings = WalkSettings::default();
    let outcomes: Vec<WalkOutcome> = human_like()
        .par_iter()
        .map(|g| construct_walk(g, &settings))
        .collect();
    for o in &outcomes {
        let w = o.walk.as_ref().unwrap_or_else(|| panic!("{o:?}"));
        assert_repeats(&o.gait, w);
        // The double-support torque did work, and the toe-off changed the velocities:
        // both are the muscles'.
        assert!(
            w.double_support_work_j.abs() > 0.01,
            "{}",
            w.double_support_work_j
        );
        assert!(w.toe_off_velocity_change_rad_s > 0.1);
        assert!(w.double_support_torques.hip_nm.abs() <= 1.5 * Params::default().total_mass_kg);
    }
}

/// The walk is periodic but open-loop: the integrator's 1e-12 errors grow from step
/// to step (the toe-off time drifts by about 1e-6 s after 17 steps), so ten steps are
/// asserted to 1e-6 rad and 1e-6 s, and twenty to 1e-4.
#[test]
fn twenty_steps_of_a_designed_walk_repeat_the_first() {
    let g = gait(1.2, 0.6, 0.9);
    let w = construct_walk(&g, &WalkSettings::default())
        .walk
        .expect("feasible");
    let mut params = Params::default();
    params.toe_off_angle_rad = g.toe_off_angle_rad;
    let options = SimOptions {
        stop_after_heel_strikes: Some(21),
        ..Default::default()
    };
    let mut sim = Simulation::new(params, w.gait(), options).unwrap();
    sim.run_until(30.0).unwrap();
    let toe_offs: Vec<_> = sim
        .events()
        .iter()
        .filter(|e| e.kind == EventKind::ToeOff)
        .collect();
    assert!(
        toe_offs.len() >= 20,
        "{} toe-offs: {:?}",
        toe_offs.len(),
        sim.end_reason()
    );
    let step_time = g.step_length_m / g.speed_m_s;
    for (k, e) in toe_offs.iter().enumerate() {
        let tol = if k < 10 { 1e-6 } else { 1e-4 };
        for i in 0..3 {
            assert!(
                (e.q_rad[i] - w.q0_rad[i]).abs() <= tol,
                "toe-off {k}: q[{i}] off by {:e}",
                e.q_rad[i] - w.q0_rad[i]
            );
        }
        let t_expected = (k + 1) as f64 * step_time;
        assert!(
            (e.t_s - t_expected).abs() < tol,
            "toe-off {k} at {} s",
            e.t_s
        );
    }
    for s in sim.steps() {
        assert!(s.books_residual_j().abs() <= 1e-9 * s.energy_lost_j);
    }
}

#[test]
fn a_walk_without_double_support_torques_is_unchanged() {
    // The default gait carries no double-support law: the built-in periodic walk's
    // double support is passive, 0.154 s long (docs/model.md).
    let mut sim =
        Simulation::new(Params::default(), Default::default(), SimOptions::default()).unwrap();
    sim.run_until(1.0).unwrap();
    let ev = |k| sim.events().iter().find(|e| e.kind == k).unwrap().t_s;
    let ds = ev(EventKind::ToeOff) - ev(EventKind::HeelStrike);
    assert!((ds - 0.154).abs() < 1e-3, "{ds}");
    assert_eq!(sim.steps()[0].input_work_j, 0.0);
}
