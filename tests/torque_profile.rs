//! The torque the data ask for: on data the model made with a hidden joint torque (a
//! hip torque burst, a knee spring) and 0.4° noise, the torque profile fitted by
//! forward simulation follows the hidden torque over the whole swing.

use nalgebra::Vector3;
use std::sync::Arc;
use walkcycle::diagnose::profile::{ProfileError, fit_profiles};
use walkcycle::effects::profile::PENALISED_COEFFICIENTS;
use walkcycle::effects::{ActiveEffect, Effect, builtin};
use walkcycle::fit::synthetic::Synthesis;
use walkcycle::fit::{Method, fit};
use walkcycle::inverse::KNEE_LOCK_DEG;
use walkcycle::inverse::reference::correlation;

/// The correlation of the fitted `profile`'s torque with the hidden effect's torque
/// (hip or knee: `joint` 0 or 1) over the whole swing: the hip's at every sample, the
/// knee's at every sample before it locks (a locked knee's angles say nothing about a
/// knee torque: the lock supplies whatever it takes).
fn profile_correlation(hidden: ActiveEffect, seed: u64, profile: &str, joint: usize) -> f64 {
    let mut s = Synthesis::trial_like();
    s.effects = vec![hidden.clone()];
    s.seed = seed;
    let base = s.baseline_problem().unwrap();
    let base_fit = fit(&base, Method::LevenbergMarquardt).unwrap();
    let profiles = fit_profiles(&base, &base_fit);
    assert!(profiles.failed.is_empty(), "{:?}", profiles.failed);
    let f = profiles.fits.iter().find(|f| f.effect == profile).unwrap();
    assert!(f.delta_bic < -10.0, "{profile}: ΔBIC {}", f.delta_bic);
    // The hidden torque along the noise-free motion.
    s.noise_deg = 0.0;
    let m = s.generate().unwrap();
    let (mut ours, mut truth) = (Vec::new(), Vec::new());
    for k in 0..m.len() {
        let q = Vector3::new(m.theta_rad[k], m.sigma_rad[k], m.phi_rad[k]);
        let locked = (m.sigma_rad[k] - m.phi_rad[k]).to_degrees() <= KNEE_LOCK_DEG;
        if joint == 1 && locked {
            break;
        }
        let tau = hidden
            .effect
            .torques(&hidden.values, m.time_s[k], &q, &Vector3::zeros());
        truth.push(tau[joint]);
        ours.push(f.torque_nm[k]);
    }
    correlation(&ours, &truth).unwrap()
}

const SEEDS: [u64; 8] = [1, 2, 3, 4, 5, 6, 7, 8];

/// The correlations of eight seeds: every one at least 0.9, the median at least 0.95.
fn assert_follows(what: &str, correlations: &[f64]) {
    let mut sorted = correlations.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = 0.5 * (sorted[3] + sorted[4]);
    assert!(
        sorted[0] >= 0.9 && median >= 0.95,
        "{what}: correlations {correlations:?}"
    );
}

fn hip_burst() -> ActiveEffect {
    let mut a = ActiveEffect::new(builtin("hip_pulse").unwrap());
    a.values = vec![5.0, 0.15, 0.06];
    a
}

#[test]
fn a_hidden_hip_torque_burst_is_the_fitted_hip_profile() {
    let c = SEEDS.map(|seed| profile_correlation(hip_burst(), seed, "hip_torque_profile", 0));
    eprintln!("hip burst, seeds {SEEDS:?}: correlations {c:.3?}");
    assert_follows("hip burst", &c);
}

#[test]
fn a_hidden_knee_spring_is_the_fitted_knee_profile() {
    let spring: Arc<dyn Effect> = builtin("knee_stiffness").unwrap();
    let c = SEEDS.map(|seed| {
        let hidden = ActiveEffect::with_value(spring.clone(), 5.0).unwrap();
        profile_correlation(hidden, seed, "knee_torque_profile", 1)
    });
    eprintln!("knee spring, seeds {SEEDS:?}: correlations {c:.3?}");
    assert_follows("knee spring", &c);
}

#[test]
fn a_profile_by_name_is_the_baseline_at_its_off_values() {
    let p = builtin("knee_torque_profile").unwrap();
    let a = ActiveEffect::new(p.clone());
    assert!(a.is_off());
    let q = Vector3::new(0.1, -0.3, -0.8);
    assert_eq!(p.torques(&a.values, 0.2, &q, &q), [0.0, 0.0]);
    let mut on = a.clone();
    on.values[2] = 4.0;
    let [hip, knee] = p.torques(&on.values, 0.2, &q, &q);
    assert_eq!(hip, 0.0);
    assert!(knee > 0.0 && knee <= 4.0, "{knee}");
}

#[test]
fn a_swing_too_short_for_a_profile_gets_none_and_says_why() {
    // 12 samples at 120 Hz: the filter's end effects leave 2 trusted torques.
    let mut s = Synthesis::trial_like();
    s.samples = 12;
    let base = s.baseline_problem().unwrap();
    let base_fit = fit(&base, Method::LevenbergMarquardt).unwrap();
    let profiles = fit_profiles(&base, &base_fit);
    assert!(profiles.fits.is_empty());
    let failed: Vec<&str> = profiles.failed.iter().map(|f| f.effect.as_str()).collect();
    assert_eq!(failed, ["hip_torque_profile", "knee_torque_profile"]);
    let too_few = |trusted| {
        let coefficients = PENALISED_COEFFICIENTS;
        ProfileError::TooFewSamples {
            trusted,
            coefficients,
        }
        .to_string()
    };
    for f in &profiles.failed {
        assert!(
            (0..PENALISED_COEFFICIENTS).any(|n| f.error == too_few(n)),
            "{}",
            f.error
        );
    }
}

/// What a torque the diagnosis took resembles, held against the passive templates
/// along the fitted motion: a knee spring's own torque is read as a knee spring (not
/// as the two-regressor mass template, which a smooth swing also nearly fits); a hip
/// pulse fitted to a hidden hip flexor burst has no passive signature and is read as
/// muscle action, a hip flexor, around the burst's time.
#[test]
fn a_spring_torque_looks_like_a_spring_and_a_pulse_over_a_burst_like_muscle_action() {
    use walkcycle::diagnose::resemblance::{Joint, Signature, resemblance};
    use walkcycle::fit::with_effect;
    let fitted = |hidden: ActiveEffect, taken: &str| {
        let mut s = Synthesis::trial_like();
        s.effects = vec![hidden];
        s.seed = 3;
        let base = s.baseline_problem().unwrap();
        let base_fit = fit(&base, Method::LevenbergMarquardt).unwrap();
        let p = with_effect(&base, &base_fit.fitted, builtin(taken).unwrap());
        let r = fit(&p, Method::LevenbergMarquardt).unwrap();
        resemblance(&p, &r, p.effects.len() - 1).unwrap()
    };
    let spring = ActiveEffect::with_value(builtin("knee_stiffness").unwrap(), 5.0).unwrap();
    let r = fitted(spring, "knee_stiffness");
    assert_eq!(r.joint, Joint::Knee, "{r:?}");
    assert!(
        matches!(r.signature, Signature::Spring { r } if r >= 0.9),
        "{}",
        r.message
    );
    assert!(
        r.message.starts_with("looks like a knee spring (r "),
        "{}",
        r.message
    );
    let r = fitted(hip_burst(), "hip_pulse");
    assert_eq!(r.joint, Joint::Hip);
    let Signature::MuscleAction {
        flexor,
        from_pct,
        to_pct,
    } = r.signature
    else {
        panic!("{}", r.message)
    };
    // The burst: 5 N m centred at 0.15 s, 0.06 s wide, in a 0.39 s record.
    assert!(flexor, "{}", r.message);
    let centre_pct = 100.0 * 0.15 / 0.392;
    assert!(
        from_pct < centre_pct && centre_pct < to_pct && to_pct - from_pct < 60.0,
        "{}",
        r.message
    );
    assert!(
        r.message.contains("muscle action, hip flexor"),
        "{}",
        r.message
    );
}
