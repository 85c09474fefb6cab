//! Two hidden physical effects at once, generated as `walkcycle generate` makes data
//! (the trial-like swing, 0.4° noise): pairs of passive and measurement effects, on
//! swings that end after the knee lock and on swings cut before it, several noise
//! seeds. Each pair is checked so that one effect alone leaves the error clearly
//! above the noise; the stepwise path must then name both (or an accepted twin) and
//! reach the noise in at least 7 of the 8 cases, and a flexible torque (a pulse)
//! never stands in for the two.

use rayon::prelude::*;
use std::sync::Arc;
use walkcycle::diagnose::{DiagnoseOptions, Diagnosis, NOISE_LEVEL_FACTOR, diagnose_with};
use walkcycle::effects::{ActiveEffect, Effect, builtin, builtin_names, is_flexible};
use walkcycle::fit::synthetic::Synthesis;

const NOISE_DEG: f64 = 0.4;
/// The trial-like swing: toe-off to heel strike, the knee locking at 0.25–0.3 s.
const WITH_LOCK_SAMPLES: usize = 48;
/// Swings cut before the knee lock: 26 and 30 samples at 120 Hz end at 0.21 and
/// 0.24 s. Before the lock a constant channel offset is mostly absorbed by the free
/// toe-off state, so these pairs are mostly two passive effects.
const BEFORE_LOCK_SAMPLES: usize = 26;
const SHORT_BEFORE_LOCK_SAMPLES: usize = 30;

/// Effects the data cannot tell apart over one swing: naming either counts.
const TWINS: [[&str; 2]; 4] = [
    ["knee_viscosity", "knee_friction"],
    ["shank_point_mass", "shank_mass"],
    ["thigh_point_mass", "thigh_mass"],
    ["ankle_viscosity", "offset_theta"],
];

fn named(effects: &[String], truth: &str) -> bool {
    effects.iter().any(|e| {
        e == truth
            || TWINS
                .iter()
                .any(|t| t.contains(&truth) && t.contains(&e.as_str()))
    })
}

struct Case {
    hidden: [(&'static str, f64); 2],
    samples: usize,
    seed: u64,
}

fn diagnose(c: &Case) -> (Synthesis, Diagnosis) {
    let mut s = Synthesis::trial_like();
    s.samples = c.samples;
    s.seed = c.seed;
    s.noise_deg = NOISE_DEG;
    s.effects = c
        .hidden
        .iter()
        .map(|(n, v)| ActiveEffect::with_value(builtin(n).unwrap(), *v).unwrap())
        .collect();
    let candidates: Vec<Arc<dyn Effect>> =
        builtin_names().into_iter().filter_map(builtin).collect();
    let options = DiagnoseOptions {
        stepwise_max_effects: Some(3),
        ..Default::default()
    };
    let d = diagnose_with(
        &s.baseline_problem().unwrap(),
        &candidates,
        &options,
        &|| {},
    )
    .unwrap();
    (s, d)
}

#[test]
fn two_hidden_physical_effects_are_both_named_not_absorbed_by_a_pulse() {
    let cases = [
        Case {
            hidden: [("knee_viscosity", 0.5), ("thigh_point_mass", 2.0)],
            samples: WITH_LOCK_SAMPLES,
            seed: 11,
        },
        Case {
            hidden: [("hip_stiffness", 15.0), ("offset_phi", 3f64.to_radians())],
            samples: WITH_LOCK_SAMPLES,
            seed: 12,
        },
        Case {
            hidden: [("knee_friction", 3.0), ("shank_point_mass", 0.4)],
            samples: WITH_LOCK_SAMPLES,
            seed: 13,
        },
        Case {
            hidden: [("segment_inertia", 0.2), ("offset_phi", 3f64.to_radians())],
            samples: WITH_LOCK_SAMPLES,
            seed: 14,
        },
        Case {
            hidden: [("knee_viscosity", 0.5), ("thigh_point_mass", 2.0)],
            samples: BEFORE_LOCK_SAMPLES,
            seed: 15,
        },
        Case {
            hidden: [("knee_stiffness", 8.0), ("thigh_point_mass", 2.0)],
            samples: BEFORE_LOCK_SAMPLES,
            seed: 18,
        },
        Case {
            hidden: [("hip_stiffness", 30.0), ("shank_point_mass", 0.4)],
            samples: SHORT_BEFORE_LOCK_SAMPLES,
            seed: 16,
        },
        Case {
            hidden: [("knee_stiffness", 6.0), ("offset_sigma", 5f64.to_radians())],
            samples: BEFORE_LOCK_SAMPLES,
            seed: 17,
        },
    ];
    let results: Vec<(String, bool, Vec<String>)> = cases
        .par_iter()
        .map(|c| {
            let (_, d) = diagnose(c);
            let sw = d
                .stepwise
                .as_ref()
                .expect("a stepwise diagnosis has a path");
            let lock = d.baseline_fit.knee_lock_t_s;
            let what = format!(
                "{:?}, {} samples (knee lock {lock:?}), seed {}: path {:?}, final RMS {:.3} ({})",
                c.hidden, c.samples, c.seed, sw.final_effects, sw.final_rms_deg, sw.conclusion
            );
            let mut wrong = Vec::new();
            // Both effects matter: each alone leaves the error above the band the path
            // counts as the noise.
            for (name, _) in c.hidden {
                let alone = d.candidates.iter().find(|k| k.effect == name).unwrap();
                if alone.rms_deg <= NOISE_LEVEL_FACTOR * NOISE_DEG {
                    wrong.push(format!(
                        "{name} alone reaches {:.3} deg: the pair does not need both",
                        alone.rms_deg
                    ));
                }
            }
            // The swings end where they should: with and without the knee lock.
            if lock.is_some() != (c.samples == WITH_LOCK_SAMPLES) {
                wrong.push(format!("knee lock {lock:?} in {} samples", c.samples));
            }
            // A flexible torque is never part of a path whose physical effects are
            // still to be named.
            for st in &sw.path {
                let e = builtin(&st.effect).unwrap();
                assert_eq!(st.flexible, is_flexible(e.as_ref()), "{what}");
                if st.flexible && !c.hidden.iter().all(|(n, _)| named(&st.effects, n)) {
                    wrong.push(format!(
                        "{} taken before both hidden effects were named",
                        st.effect
                    ));
                }
            }
            let both = c.hidden.iter().all(|(n, _)| named(&sw.final_effects, n));
            let ok = both && sw.final_rms_deg <= NOISE_LEVEL_FACTOR * NOISE_DEG;
            eprintln!("{} {what} {wrong:?}", if ok { "named" } else { "MISSED" });
            (what, ok, wrong)
        })
        .collect();
    let wrong: Vec<String> = results
        .iter()
        .flat_map(|r| r.2.iter().map(move |w| format!("{}: {w}", r.0)))
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    let passed = results.iter().filter(|r| r.1).count();
    assert!(
        passed >= 7,
        "both effects named and the noise reached in {passed} of 8:\n{}",
        results
            .iter()
            .map(|r| r.0.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
}
