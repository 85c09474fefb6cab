//! The diagnosis confusion matrix of docs/diagnose.md: for every built-in effect,
//! several data sets with the effect hidden at a random visible size (2–8° left
//! after the baseline refits the toe-off state), 0.4° noise; plus data without an
//! effect. Run: cargo run --release --example confusion
use std::sync::Arc;
use walkcycle::diagnose::diagnose;
use walkcycle::effects::{ActiveEffect, Effect, builtin, builtin_names};
use walkcycle::fit::Anchor;
use walkcycle::fit::synthetic::{Noise, Synthesis};

fn main() {
    let seeds = 4;
    let candidates: Vec<Arc<dyn Effect>> =
        builtin_names().into_iter().filter_map(builtin).collect();
    let mut rng = Noise::new(99);
    println!("| hidden effect | named (top) | named or tied | other verdicts |");
    println!("|---|---|---|---|");
    let mut rows: Vec<(String, Option<Arc<dyn Effect>>)> = builtin_names()
        .into_iter()
        .map(|n| (n.to_string(), builtin(n)))
        .collect();
    rows.push(("none".into(), None));
    for (name, effect) in rows {
        let (mut top, mut tied, mut other) = (0, 0, Vec::new());
        for k in 0..seeds {
            let mut s = Synthesis::trial_like();
            s.seed = 1000 + k;
            if name == "time_shift" {
                s.anchor = Anchor::ToeOnFloor;
            }
            if let Some(e) = &effect {
                let Some((v, _)) = s.calibrate(e, 2.0 + 6.0 * rng.uniform()) else {
                    continue;
                };
                s.effects = vec![ActiveEffect::with_value(e.clone(), v).unwrap()];
            }
            let Ok(p) = s.baseline_problem() else {
                continue;
            };
            let d = diagnose(&p, &candidates, &|| {}).unwrap();
            let v = &d.verdict;
            let is = |n: &str| {
                if name == "none" {
                    v.status == "no_missing_effect"
                } else {
                    v.effect.as_deref() == Some(n)
                }
            };
            if is(&name) {
                top += 1;
                tied += 1;
            } else if v.ambiguous_with.iter().any(|a| *a == name) {
                tied += 1;
                other.push(format!("{} (tied)", v.effect.clone().unwrap_or_default()));
            } else {
                other.push(v.effect.clone().unwrap_or(v.status.to_string()));
            }
        }
        println!(
            "| {name} | {top}/{seeds} | {tied}/{seeds} | {} |",
            other.join(", ")
        );
    }
}
