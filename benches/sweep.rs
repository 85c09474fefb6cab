//! Designed walks (issue 28): one periodic walk, and a 20×20 sweep of step length ×
//! swing fraction at 1.2 m/s, 400 walks in parallel over rayon's threads, on the
//! swing fractions where the model's walks repeat (F ≈ 0.84–0.93, docs/gait.md).
//! Targets: one walk ≤ 10 ms, the sweep ≤ 2 s on 2 cores.

use walkcycle::gait::sweep::{Axis, Grid, run_sweep};
use walkcycle::gait::{GaitParams, WalkSettings, construct_walk};
use walkcycle::shard::Shard;

fn main() {
    divan::main();
}

fn grid() -> Grid {
    Grid {
        speed_m_s: Axis::fixed(1.2),
        step_length_m: Axis {
            start: 0.4,
            stop: 0.7,
            count: 20,
        },
        swing_fraction: Axis {
            start: 0.84,
            stop: 0.93,
            count: 20,
        },
        toe_off_angle_rad: Axis::fixed(20f64.to_radians()),
    }
}

/// The sample walk of docs/gait.md: V 1.2 m/s, S 0.6 m, F 0.9, A 20°.
#[divan::bench(sample_count = 10)]
fn one_walk() -> bool {
    let g = GaitParams {
        speed_m_s: 1.2,
        step_length_m: 0.6,
        swing_fraction: 0.9,
        toe_off_angle_rad: 20f64.to_radians(),
    };
    construct_walk(divan::black_box(&g), &WalkSettings::default()).feasible()
}

#[divan::bench(sample_count = 3)]
fn sweep_20x20() -> usize {
    let t = run_sweep(&grid(), Shard::ALL, &WalkSettings::default(), &|| {});
    let feasible = t.rows.iter().filter(|r| r.outcome.feasible()).count();
    divan::black_box(t);
    feasible
}
