//! `walkcycle muscles` on the shared Vicon trial through the request layer: read the
//! C3D with its 16 EMG channels at 1800 Hz, process the 12 named ones into envelopes,
//! and compare every complete swing's active torques with them (delay search 0-150 ms
//! in 1 ms steps). Target: <= 100 ms on a 2-core machine.

use walkcycle::config::ModelConfig;
use walkcycle::requests::muscles::{MusclesRequest, run_muscles};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 20)]
fn muscles_of_the_vicon_trial(bencher: divan::Bencher) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/c3d/Vicon_analysis.c3d");
    let req = MusclesRequest::new(ModelConfig::default(), path.into());
    bencher.bench(|| divan::black_box(run_muscles(&req).unwrap().1.swings.len()));
}
