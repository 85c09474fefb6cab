//! One diagnosis over all built-in candidates on a 48-sample trial-like swing with
//! a hidden knee viscosity (target ≤ 0.25 s on a 2-core machine), one stepwise
//! diagnosis of a 50-sample swing with two hidden effects, up to 3 steps (≤ 1.5 s), and
//! the fallback of an unexplained diagnosis: the hip and knee torque profiles of a
//! trial-like swing with a hidden knee spring; and the joint stepwise diagnosis of
//! all five complete swings of the Vicon trial, one story per leg, up to 3 effects
//! (≤ 10 s).

use walkcycle::diagnose::profile::fit_profiles;
use walkcycle::diagnose::{DiagnoseOptions, diagnose, diagnose_with};
use walkcycle::effects::{ActiveEffect, builtin, builtin_names};
use walkcycle::fit::synthetic::Synthesis;
use walkcycle::fit::{Method, fit};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 2)]
fn joint_stepwise_vicon_five_swings(bencher: divan::Bencher) {
    use walkcycle::requests::{FitRequest, JointDiagnosisRequest, run_joint_diagnosis};
    let c3d = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/c3d/Vicon_analysis.c3d");
    let mut template = FitRequest::new(walkcycle::config::ModelConfig::default(), c3d.clone());
    template.subject_walker = true;
    template.diagnosis.stepwise_max_effects = Some(3);
    let req = JointDiagnosisRequest::for_trials(template, &[c3d], "both").unwrap();
    assert_eq!(req.swings.len(), 5);
    bencher.bench(|| divan::black_box(run_joint_diagnosis(&req, &|| {}).unwrap().legs.len()));
}

#[divan::bench(sample_count = 10)]
fn diagnose_all_candidates(bencher: divan::Bencher) {
    let mut s = Synthesis::trial_like();
    s.seed = 3;
    s.effects = vec![ActiveEffect::with_value(builtin("knee_viscosity").unwrap(), 0.8).unwrap()];
    let p = s.baseline_problem().unwrap();
    let candidates: Vec<_> = builtin_names().into_iter().filter_map(builtin).collect();
    bencher.bench(|| divan::black_box(diagnose(&p, &candidates, &|| {}).unwrap().verdict.status));
}

#[divan::bench(sample_count = 5)]
fn stepwise_up_to_three_steps(bencher: divan::Bencher) {
    let mut s = Synthesis::trial_like();
    s.seed = 3;
    s.samples = 50;
    s.effects = [("knee_viscosity", 0.5), ("thigh_point_mass", 2.0)]
        .map(|(n, v)| ActiveEffect::with_value(builtin(n).unwrap(), v).unwrap())
        .to_vec();
    let p = s.baseline_problem().unwrap();
    let candidates: Vec<_> = builtin_names().into_iter().filter_map(builtin).collect();
    let options = DiagnoseOptions {
        stepwise_max_effects: Some(3),
        ..Default::default()
    };
    bencher.bench(|| {
        let d = diagnose_with(&p, &candidates, &options, &|| {}).unwrap();
        divan::black_box(d.stepwise.map(|s| s.path.len()))
    });
}

#[divan::bench(sample_count = 10)]
fn torque_profiles_fallback(bencher: divan::Bencher) {
    let mut s = Synthesis::trial_like();
    s.seed = 5;
    s.effects = vec![ActiveEffect::with_value(builtin("knee_stiffness").unwrap(), 5.0).unwrap()];
    let base = s.baseline_problem().unwrap();
    let base_fit = fit(&base, Method::LevenbergMarquardt).unwrap();
    bencher.bench(|| divan::black_box(fit_profiles(&base, &base_fit).fits.len()));
}
