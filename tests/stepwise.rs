//! Stepwise diagnosis on synthetic data: two hidden effects are both named and
//! bring the error to the noise, one hidden effect stops the path after one step,
//! clean data take no step; every step taken lowers BIC by more than the threshold;
//! a step is reproduced by adding its effects in turn.

use std::sync::Arc;
use walkcycle::config::ModelConfig;
use walkcycle::diagnose::stepwise::{Stepwise, StopReason, add_in_turn};
use walkcycle::diagnose::{BIC_THRESHOLD, DiagnoseOptions, Diagnosis, diagnose_with};
use walkcycle::effects::{ActiveEffect, Effect, builtin, builtin_names};
use walkcycle::fit::synthetic::Synthesis;
use walkcycle::fit::{Anchor, Method, Problem, fit};

const NOISE_DEG: f64 = 0.4;

fn all_candidates() -> Vec<Arc<dyn Effect>> {
    builtin_names().into_iter().filter_map(builtin).collect()
}

fn data(seed: u64, hidden: &[(&str, f64)], params: Option<walkcycle::model::Params>) -> Synthesis {
    let mut s = Synthesis::trial_like();
    if let Some(p) = params {
        let angle = s.params.toe_off_angle_rad;
        s.params = p;
        s.params.toe_off_angle_rad = angle;
        s.gait = trial2_toe_off(&s.params);
    }
    s.seed = seed;
    s.effects = hidden
        .iter()
        .map(|(n, v)| ActiveEffect::with_value(builtin(n).unwrap(), *v).unwrap())
        .collect();
    s
}

/// Thesis trial 2's toe-off state fitted under `params`: the trial-like state belongs
/// to the thesis's segments, and under others it makes a swing no leg makes.
fn trial2_toe_off(params: &walkcycle::model::Params) -> walkcycle::cycle::Gait {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/thesis/trial02.csv");
    let data = walkcycle::data::read_measurement_csv(std::path::Path::new(path)).unwrap();
    let p = Problem::new(
        data,
        *params,
        Default::default(),
        Default::default(),
        Problem::initial_state_free(Anchor::FreeInitialState),
    );
    fit(&p, Method::LevenbergMarquardt).unwrap().fitted_gait
}

fn stepwise(s: &Synthesis, baseline: &walkcycle::model::Params) -> Diagnosis {
    let mut p = s.baseline_problem().unwrap();
    p.params = *baseline;
    p.params.toe_off_angle_rad = s.params.toe_off_angle_rad;
    let options = DiagnoseOptions {
        stepwise_max_effects: Some(3),
        ..Default::default()
    };
    diagnose_with(&p, &all_candidates(), &options, &|| {}).unwrap()
}

fn path_of(d: &Diagnosis) -> &Stepwise {
    d.stepwise
        .as_ref()
        .expect("a stepwise diagnosis has a path")
}

/// The final model's effects.
fn names(s: &Stepwise) -> Vec<&str> {
    s.final_effects.iter().map(String::as_str).collect()
}

/// Every step lowers BIC by more than the threshold, and each starts where the one
/// before ended.
fn check_steps(s: &Stepwise, what: &str) {
    for (i, st) in s.path.iter().enumerate() {
        assert!(
            st.delta_bic < -BIC_THRESHOLD,
            "{what}: step {i} ΔBIC {}",
            st.delta_bic
        );
        assert!(st.rms_deg_after < st.rms_deg_before, "{what}: step {i}");
        if i > 0 {
            assert_eq!(st.rms_deg_before, s.path[i - 1].rms_deg_after, "{what}");
        }
    }
}

#[test]
fn two_hidden_effects_are_both_named_and_explain_the_data() {
    let thesis = walkcycle::model::Params::default();
    for seed in [11, 12, 13] {
        let s = data(
            seed,
            &[("knee_viscosity", 0.5), ("thigh_point_mass", 2.0)],
            None,
        );
        let d = stepwise(&s, &thesis);
        let sw = path_of(&d);
        let what = format!("seed {seed}: path {:?} ({})", names(sw), sw.conclusion);
        check_steps(sw, &what);
        for truth in ["knee_viscosity", "thigh_point_mass"] {
            assert!(names(sw).contains(&truth), "{what}");
        }
        assert!(
            sw.final_rms_deg <= 1.25 * NOISE_DEG,
            "{what}: final {}",
            sw.final_rms_deg
        );
        assert!(sw.explained, "{what}");
        assert_eq!(
            d.floor_source,
            walkcycle::diagnose::FloorSource::FourthDifference
        );
    }
}

#[test]
fn a_hidden_effect_on_real_segments_is_found_against_them_and_both_against_the_thesis() {
    let realistic = ModelConfig::default()
        .with_preset("realistic-segments")
        .unwrap()
        .params;
    let thesis = walkcycle::model::Params::default();
    let mut hidden_named = 0;
    for (seed, effect, value) in [
        (21, "hip_stiffness", 15.0),
        (22, "knee_viscosity", 0.6),
        (23, "hip_stiffness", 15.0),
        (24, "knee_viscosity", 0.6),
    ] {
        let s = data(seed, &[(effect, value)], Some(realistic));
        // Against the realistic segments themselves: the hidden effect, in one step.
        let d = stepwise(&s, &realistic);
        let sw = path_of(&d);
        let what = format!(
            "seed {seed}, realistic baseline: path {:?} ({})",
            names(sw),
            sw.conclusion
        );
        eprintln!("{what}");
        check_steps(sw, &what);
        assert_eq!(names(sw), [effect], "{what}");
        assert!(
            sw.final_rms_deg <= 1.25 * NOISE_DEG,
            "{what}: final {}",
            sw.final_rms_deg
        );
        // Against the thesis's point masses: the segments (the blend toward the
        // published ones) and the hidden effect, to the noise.
        let d = stepwise(&s, &thesis);
        let sw = path_of(&d);
        let what = format!(
            "seed {seed}, thesis baseline: path {:?} ({}), RMS {:?} -> {:.3}",
            names(sw),
            sw.conclusion,
            sw.path.iter().map(|p| p.rms_deg_before).collect::<Vec<_>>(),
            sw.final_rms_deg
        );
        eprintln!("{what}");
        check_steps(sw, &what);
        assert!(names(sw).contains(&"realistic_segments"), "{what}");
        // With the hidden effect named, the blend of the final model (after the
        // backward check dropped what it no longer needs) reaches the published
        // segments.
        let fraction = &sw.final_fit.params["realistic_segments.fraction"];
        eprintln!(
            "seed {seed}: fraction {:.3} (standard error {:?})",
            fraction.value, fraction.stderr
        );
        if names(sw).contains(&effect) {
            hidden_named += 1;
            assert!(
                (fraction.value - 1.0).abs() < 0.15,
                "{what}: fraction {}",
                fraction.value
            );
        }
        assert!(
            sw.final_rms_deg <= 1.25 * NOISE_DEG,
            "{what}: final {}",
            sw.final_rms_deg
        );
    }
    // Against the thesis the segments and a small knee viscosity trade; a flexible
    // pulse is offered only once the physical effects are exhausted
    // (docs/diagnose.md).
    assert!(
        hidden_named >= 3,
        "the hidden effect named on {hidden_named} of 4 seeds"
    );
}

#[test]
fn one_hidden_effect_takes_one_step_and_clean_data_none() {
    let thesis = walkcycle::model::Params::default();
    for (seed, effect, value) in [
        (31, "knee_viscosity", 0.6),
        (32, "thigh_point_mass", 2.5),
        (33, "hip_torque", 3.0),
    ] {
        let d = stepwise(&data(seed, &[(effect, value)], None), &thesis);
        let sw = path_of(&d);
        let what = format!("seed {seed}: path {:?} ({})", names(sw), sw.conclusion);
        assert_eq!(names(sw), [effect], "{what}");
        assert_eq!(sw.path.len(), 1, "{what}");
        assert_ne!(sw.stopped_because, StopReason::MaxEffects, "{what}");
        assert!(sw.final_rms_deg <= 1.25 * NOISE_DEG, "{what}");
        assert!(sw.backward.iter().all(|b| b.needed), "{what}");
    }
    for seed in [41, 42, 43] {
        let d = stepwise(&data(seed, &[], None), &thesis);
        let sw = path_of(&d);
        assert!(
            sw.path.is_empty(),
            "seed {seed}: path {:?} ({})",
            names(sw),
            sw.conclusion
        );
        assert!(sw.explained);
    }
}

#[test]
fn adding_a_steps_effects_in_turn_reproduces_it_and_the_final_model() {
    let s = data(
        11,
        &[("knee_viscosity", 0.5), ("thigh_point_mass", 2.0)],
        None,
    );
    let d = stepwise(&s, &walkcycle::model::Params::default());
    let sw = path_of(&d);
    assert!(!sw.path.is_empty());
    // What `walkcycle fit --add a,b` does: the baseline's optimum, then each effect
    // in turn from the optimum before.
    let base = s.baseline_problem().unwrap();
    let before = fit(&base, Method::LevenbergMarquardt).unwrap();
    let add = |names: &[String]| {
        let effects: Vec<_> = names.iter().map(|e| builtin(e).unwrap()).collect();
        let fits = add_in_turn(&base, &before, &effects, Method::LevenbergMarquardt).unwrap();
        fits.last().unwrap().1.clone()
    };
    for (i, st) in sw.path.iter().enumerate() {
        assert_eq!(st.effects.last(), Some(&st.effect), "step {i}");
        let after = add(&st.effects);
        assert!(
            (after.rms_deg - st.rms_deg_after).abs() < 1e-6 * st.rms_deg_after,
            "step {i} {:?}: in turn {} against the path's {}",
            st.effects,
            after.rms_deg,
            st.rms_deg_after
        );
    }
    let after = add(&sw.final_effects);
    assert!((after.rms_deg - sw.final_rms_deg).abs() < 1e-6 * sw.final_rms_deg);
    // Without drops or swaps the steps' ΔBIC add up to the final model's.
    if sw.path.iter().all(|st| st.replaces.is_none()) && sw.backward.iter().all(|b| !b.dropped) {
        let total: f64 = sw.path.iter().map(|st| st.delta_bic).sum();
        assert!(
            (after.bic - before.bic - total).abs() < 1e-6,
            "{} vs {total}",
            after.bic - before.bic
        );
    }
}
