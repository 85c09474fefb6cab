//! A 20×20 sweep of step length × swing fraction at 1 m/s (issue 8): 400 walks, each
//! shooting, a stability Jacobian and a full cycle; parallel over rayon's threads.
//! Target ≤ 2 s; walks/s/core = 400 / time / threads.

use walkcycle::gait::WalkSettings;
use walkcycle::gait::sweep::{Axis, Grid, run_sweep};
use walkcycle::shard::Shard;

fn main() {
    divan::main();
}

fn grid() -> Grid {
    Grid {
        speed_m_s: Axis::fixed(1.0),
        step_length_m: Axis {
            start: 0.3,
            stop: 0.8,
            count: 20,
        },
        swing_fraction: Axis {
            start: 0.3,
            stop: 0.8,
            count: 20,
        },
        toe_off_angle_rad: Axis::fixed(20f64.to_radians()),
    }
}

#[divan::bench(sample_count = 3)]
fn sweep_20x20() -> usize {
    let t = run_sweep(&grid(), Shard::ALL, &WalkSettings::default(), &|| {});
    let walks = t.rows.len();
    divan::black_box(t);
    walks
}
