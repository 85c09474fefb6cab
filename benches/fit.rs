//! Shooting and a 6-parameter fit (the toe-off state) on thesis trial 2.
//! Target: the fit in ≤ 20 ms on a 2-core machine.

use walkcycle::cycle::{Gait, SimOptions};
use walkcycle::data::read_measurement_csv;
use walkcycle::fit::shoot::{ShootSetup, end_configuration, shoot};
use walkcycle::fit::{Anchor, Method, Problem, fit};
use walkcycle::model::Params;
use walkcycle::model::walker::Layout;

fn main() {
    divan::main();
}

fn trial2() -> Problem {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/thesis/trial02.csv");
    let data = read_measurement_csv(std::path::Path::new(path)).unwrap();
    let free = Problem::initial_state_free(Anchor::FreeInitialState);
    Problem::new(
        data,
        Params::default(),
        Layout::default(),
        SimOptions::default(),
        free,
    )
}

#[divan::bench(sample_count = 20)]
fn fit_trial2_toe_off_state_lm(bencher: divan::Bencher) {
    let p = trial2();
    bencher.bench(|| divan::black_box(fit(&p, Method::LevenbergMarquardt).unwrap().rms_deg));
}

#[divan::bench(sample_count = 20)]
fn shoot_swing_through_knee_lock(bencher: divan::Bencher) {
    let truth = Gait::periodic_walk();
    let mut s = ShootSetup {
        params: Params::default(),
        layout: Layout::default(),
        options: SimOptions::default(),
        q0_rad: truth.q0_rad,
        target_rad: [0.0; 3],
        swing_time_s: 0.45,
        guess_rad_s: Some([-0.4, 6.9, -8.6]),
        max_iterations: 50,
        tolerance_rad: 1e-11,
    };
    s.target_rad = end_configuration(&s, &truth.qdot0_rad_s).unwrap().0;
    bencher.bench(|| divan::black_box(shoot(&s).unwrap().iterations));
}

/// The whole fit request as every boundary makes it (read the CSV, fit, the JSON
/// document as text): the in-process baseline of the Python package's
/// `walkcycle.fit("data/thesis/trial02.csv")` (`python benches/python_fit.py`).
#[divan::bench(sample_count = 20)]
fn fit_trial2_request_document(bencher: divan::Bencher) {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/thesis/trial02.csv"
    ));
    bencher.bench(|| {
        let req = walkcycle::requests::FitRequest::from_json(path, None).unwrap();
        let out = walkcycle::requests::run_fit(&req).unwrap();
        let doc = walkcycle::requests::fit_document(&req, &out);
        divan::black_box(serde_json::to_string_pretty(&doc).unwrap().len())
    });
}
