//! Diagnosis on data with hidden effects of random size: it must name the effect
//! (or tie it), adding it must bring the error to the noise, and the fitted value
//! must match the truth; data without a hidden effect, or with one outside the
//! library, must not be given a wrong name.

use nalgebra::Vector3;
use std::sync::Arc;
use walkcycle::diagnose::{Diagnosis, diagnose};
use walkcycle::effects::{ActiveEffect, Effect, EffectParam, builtin, builtin_names};
use walkcycle::fit::synthetic::{Noise, Synthesis};
use walkcycle::fit::{Anchor, Problem};

const NOISE_DEG: f64 = 0.4;

fn calibrate(base: &Synthesis, effect: &Arc<dyn Effect>, target_deg: f64) -> (f64, f64) {
    let (value, target) = base
        .calibrate(effect, target_deg)
        .expect("the effect simulates");
    assert!(
        target >= 2.0,
        "{}: only {target:.2}° visible within its bounds",
        effect.name()
    );
    (value, target)
}

fn all_candidates() -> Vec<Arc<dyn Effect>> {
    builtin_names().into_iter().filter_map(builtin).collect()
}

fn run(p: &Problem) -> Diagnosis {
    diagnose(p, &all_candidates(), &|| {}).unwrap()
}

/// Whether `value` of `effect`'s first parameter lies in its plausible range.
fn plausible(effect: &Arc<dyn Effect>, value: f64) -> bool {
    let [lo, hi] = effect.params()[0].plausible;
    (lo..=hi).contains(&value)
}

/// A hidden effect of a size no body has (the calibration asked for more than its
/// plausible range allows): it cannot be the answer, but the diagnosis names it as
/// the best ineligible candidate with the value it would need.
fn check_named_ineligible(d: &Diagnosis, truth: &str) {
    let v = &d.verdict;
    assert_eq!(
        v.best_ineligible.as_deref(),
        Some(truth),
        "{truth}: {}",
        v.message
    );
    assert_ne!(v.effect.as_deref(), Some(truth), "{}", v.message);
    assert!(
        v.message.contains(&format!("{truth} would need ")),
        "{}",
        v.message
    );
    let c = d.candidates.iter().find(|c| c.effect == truth).unwrap();
    assert!(
        !c.eligible && c.rms_deg <= 1.25 * NOISE_DEG,
        "{truth}: {c:?}"
    );
}

fn check_names(d: &Diagnosis, truth: &str, value: f64) {
    let v = &d.verdict;
    assert_eq!(v.status, "missing_effect", "{truth}: {}", v.message);
    let named = v.effect.as_deref() == Some(truth) || v.ambiguous_with.iter().any(|e| e == truth);
    let top: Vec<String> = d
        .candidates
        .iter()
        .take(4)
        .map(|c| {
            format!(
                "{} (ΔBIC {:.1}, RMS {:.3}, {:?})",
                c.effect,
                c.delta_bic,
                c.rms_deg,
                c.params.values().map(|e| e.value).collect::<Vec<_>>()
            )
        })
        .collect();
    assert!(
        named,
        "{truth} = {value}: diagnosis named {:?}, ambiguous with {:?}; ranking {top:?}",
        v.effect, v.ambiguous_with
    );
    let c = d.candidates.iter().find(|c| c.effect == truth).unwrap();
    assert!(
        c.rms_deg <= 1.25 * NOISE_DEG,
        "{truth}: RMS with the effect {} > 1.25 × noise",
        c.rms_deg
    );
    let (name, est) = c.params.iter().next().unwrap();
    let se = est
        .stderr
        .unwrap_or_else(|| panic!("{truth}: {name} not identifiable"));
    assert!(
        ((est.value - value) / se).abs() <= 3.0,
        "{truth}: {name} = {} ± {se}, truth {value}",
        est.value
    );
}

#[test]
fn every_built_in_effect_is_named_recovered_and_explains_the_data() {
    let mut rng = Noise::new(2024);
    let mut summary = Vec::new();
    // How often the inverse-dynamics screening agrees with the refits: the same winner,
    // and the refits' winner among the screening's first three.
    let (mut same_first, mut in_top3) = (0, 0);
    let mut implausible_truths = Vec::new();
    for name in builtin_names().into_iter().filter(|n| *n != "time_shift") {
        let effect = builtin(name).unwrap();
        let mut s = Synthesis::trial_like();
        let (value, target) = calibrate(&s, &effect, 2.0 + 6.0 * rng.uniform());
        s.effects = vec![ActiveEffect::with_value(effect.clone(), value).unwrap()];
        s.seed = 100 + summary.len() as u64;
        let d = run(&s.baseline_problem().unwrap());
        summary.push(format!(
            "{name}: {target:.1}° -> {:?} {:?}",
            d.verdict.effect, d.verdict.ambiguous_with
        ));
        eprintln!(
            "{name} = {value}: visible size {target:.2}°, baseline RMS {:.3}, verdict {}",
            d.baseline.rms_deg, d.verdict.status
        );
        let screened: Vec<&str> = d.screening.iter().map(|s| s.effect.as_str()).collect();
        let refit = d.candidates[0].effect.as_str();
        same_first += usize::from(screened.first() == Some(&refit));
        in_top3 += usize::from(screened.iter().take(3).any(|s| *s == refit));
        eprintln!("  screening: {:?}; refits: {refit}", &screened[..3]);
        if plausible(&effect, value) {
            check_names(&d, name, value);
        } else {
            eprintln!("  {name} = {value} is outside its plausible range");
            implausible_truths.push(name);
            check_named_ineligible(&d, name);
        }
    }
    // The calibration asks for 2–8° of visible error whatever the body allows: four
    // truths fall outside their plausible ranges (an ankle viscosity of 114 N m s,
    // segment masses at 0.25 and 0.32 of Dempster's, an 11° θ offset). Each is named
    // as the best ineligible candidate, with the value it would need.
    assert!(implausible_truths.len() <= 4, "{implausible_truths:?}");
    eprintln!("{}", summary.join("\n"));
    let cases = summary.len();
    eprintln!(
        "screening agrees with the refits: first {same_first}/{cases}, refits' first in its top 3 {in_top3}/{cases}"
    );
    // Measured: 2/17 and 3/17 (docs/inverse_dynamics.md); at 6 Hz the filter's own
    // error on the fast knee extension outweighs most hidden effects' torques.
    assert!(same_first >= 2 && in_top3 >= 3, "{same_first}, {in_top3}");
}

#[test]
fn a_clock_offset_is_found_when_the_toe_off_geometry_fixes_the_time_origin() {
    let effect = builtin("time_shift").unwrap();
    let mut s = Synthesis::trial_like();
    s.anchor = Anchor::ToeOnFloor;
    let (value, _) = calibrate(&s, &effect, 4.0);
    s.effects = vec![ActiveEffect::with_value(effect, value).unwrap()];
    let d = run(&s.baseline_problem().unwrap());
    check_names(&d, "time_shift", value);
}

#[test]
fn data_without_a_hidden_effect_gives_no_missing_effect() {
    for seed in [7, 8, 9] {
        let s = Synthesis {
            seed,
            ..Synthesis::trial_like()
        };
        let d = run(&s.baseline_problem().unwrap());
        assert_eq!(
            d.verdict.status, "no_missing_effect",
            "seed {seed}: {}",
            d.verdict.message
        );
        assert!(d.verdict.effect.is_none());
        assert!(
            (d.baseline.noise_deg - NOISE_DEG).abs() < 0.15,
            "noise estimate {}",
            d.baseline.noise_deg
        );
    }
}

/// A marker vibrating on the shank (skin motion at 9 Hz): a measurement effect that
/// no built-in candidate describes.
#[derive(Debug)]
struct MarkerVibration(Vec<EffectParam>);

impl Effect for MarkerVibration {
    fn name(&self) -> &str {
        "marker_vibration"
    }
    fn description(&self) -> &str {
        "9 Hz shank marker vibration"
    }
    fn params(&self) -> &[EffectParam] {
        &self.0
    }
}

/// A hip torque doublet: a flexor burst at 0.1 s and an extensor burst at 0.3 s —
/// not constant, not a spring, not friction, and not one pulse.
#[derive(Debug)]
struct HipBurst(Vec<EffectParam>);

impl Effect for HipBurst {
    fn name(&self) -> &str {
        "hip_doublet"
    }
    fn description(&self) -> &str {
        "60 ms hip flexion and extension torque bursts at 0.1 s and 0.3 s"
    }
    fn params(&self) -> &[EffectParam] {
        &self.0
    }
    fn has_torques(&self) -> bool {
        true
    }
    fn torques(&self, v: &[f64], t: f64, _: &Vector3<f64>, _: &Vector3<f64>) -> [f64; 2] {
        let burst = |c: f64| (-((t - c) / 0.03).powi(2)).exp();
        [v[0] * (burst(0.1) - burst(0.3)), 0.0]
    }
}

fn param() -> Vec<EffectParam> {
    vec![EffectParam {
        name: "amplitude".into(),
        unit: "1",
        lower: 0.0,
        upper: 1e3,
        off: 0.0,
        start: 1.0,
        scale: 1.0,
        free: true,
        plausible: [0.0, 1e3],
    }]
}

#[test]
fn effects_outside_the_library_are_unexplained_not_misnamed() {
    // Vibration: add it to the measurement directly.
    let s = Synthesis {
        seed: 31,
        ..Synthesis::trial_like()
    };
    let mut p = s.baseline_problem().unwrap();
    for (i, t) in p.data.time_s.clone().iter().enumerate() {
        p.data.phi_rad[i] += (3.0f64 * (2.0 * std::f64::consts::PI * 9.0 * t).sin()).to_radians();
    }
    let _ = MarkerVibration(param());
    let d = run(&p);
    assert_eq!(
        d.verdict.status, "unexplained",
        "vibration: {}",
        d.verdict.message
    );
    // Torque burst: a hidden effect implemented in Rust.
    let burst: Arc<dyn Effect> = Arc::new(HipBurst(param()));
    let mut s = Synthesis {
        seed: 32,
        ..Synthesis::trial_like()
    };
    s.effects = vec![ActiveEffect::with_value(burst, 30.0).unwrap()];
    let d = run(&s.baseline_problem().unwrap());
    assert_eq!(
        d.verdict.status,
        "unexplained",
        "burst: {} ({:?})",
        d.verdict.message,
        d.candidates.first().map(|c| (&c.effect, c.rms_deg))
    );
}

/// Physical effects are named as what they are, not as a flexible torque or a blend
/// that imitates them: a hidden hip spring as a spring, a large ankle mass as a
/// mass; and every candidate that would need an impossible value stays in the table
/// marked ineligible with what it would need.
#[test]
fn a_hip_spring_is_named_a_spring_and_a_large_ankle_mass_a_mass() {
    for (seed, hidden, value, named) in [
        (51, "hip_stiffness", 15.0, &["hip_stiffness"][..]),
        (52, "hip_stiffness", 30.0, &["hip_stiffness"][..]),
        (
            53,
            "shank_point_mass",
            1.0,
            &["shank_point_mass", "shank_mass"][..],
        ),
    ] {
        let mut s = Synthesis::trial_like();
        s.seed = seed;
        s.effects = vec![ActiveEffect::with_value(builtin(hidden).unwrap(), value).unwrap()];
        let d = run(&s.baseline_problem().unwrap());
        let v = &d.verdict;
        let ranking: Vec<String> = d
            .candidates
            .iter()
            .take(5)
            .map(|c| {
                format!(
                    "{} ΔBIC {:.1} eligible {}",
                    c.effect, c.delta_bic, c.eligible
                )
            })
            .collect();
        assert_eq!(v.status, "missing_effect", "{hidden}: {}", v.message);
        assert!(
            v.effect.as_deref().is_some_and(|e| named.contains(&e)),
            "{hidden} = {value}: named {:?} ({}); ranking {ranking:?}",
            v.effect,
            v.message
        );
        for c in &d.candidates {
            let impossible = c.params.iter().any(|(_, e)| e.implausible());
            assert!(
                !impossible || !c.eligible,
                "{}: implausible yet eligible",
                c.effect
            );
            assert_eq!(c.eligible, c.reason.is_none(), "{}", c.effect);
            if let Some(r) = &c.reason {
                let text = r.to_string();
                assert!(
                    text.starts_with(&format!("{} would need ", c.effect))
                        && text.contains("plausible"),
                    "{text}"
                );
            }
        }
    }
}
