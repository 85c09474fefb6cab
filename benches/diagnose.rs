//! One diagnosis over all built-in candidates on a 48-sample trial-like swing with
//! a hidden knee viscosity. Target: ≤ 1 s on a 2-core machine.

use walkcycle::diagnose::diagnose;
use walkcycle::effects::{ActiveEffect, builtin, builtin_names};
use walkcycle::fit::synthetic::Synthesis;

fn main() {
    divan::main();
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
