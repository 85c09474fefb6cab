//! One model definition: a model file's `[layout]` (bodies as data) changes what
//! `simulate`, `fit` and `diagnose` do, and the command line, the FMU and the C ABI
//! start from the same default gait.

mod common;

use common::cli;
use std::path::{Path, PathBuf};
use walkcycle::capi::{WC_OK, WcState, wc_model_free, wc_model_get_state, wc_model_new};
use walkcycle::config::ModelConfig;
use walkcycle::cycle::{Gait, SimOptions, Simulation};
use walkcycle::fmi2::variables::variables;
use walkcycle::model::Params;
use walkcycle::model::walker::StanceLeg;
use walkcycle::requests::{FitRequest, run_diagnosis, run_fit};

/// The stance leg's bodies keep their places instead of being lumped into one mass.
const SEGMENTS: &str = "[layout]\nstance = \"segments\"\n";

fn trial2() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/thesis/trial02.csv")
}

fn model_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("walkcycle-layout-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Event times of `walkcycle simulate --json` with this model file.
fn event_times(model: &Path) -> Vec<f64> {
    let (code, out, err) = cli(&[
        "simulate",
        "--model",
        model.to_str().unwrap(),
        "--steps",
        "2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    v["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["t_s"].as_f64().unwrap())
        .collect()
}

#[test]
fn a_layout_section_changes_what_simulate_walks() {
    let plain = event_times(&model_file("plain.toml", "[params]\nb3 = 0.0\n"));
    let segmented = event_times(&model_file(
        "segments.toml",
        &format!("[params]\nb3 = 0.0\n{SEGMENTS}"),
    ));
    assert!(!plain.is_empty() && plain.len() == segmented.len());
    // The stance leg's inertia acts through the whole walk: by the second heel strike
    // the two walkers are more than a millisecond apart.
    let apart = plain
        .iter()
        .zip(&segmented)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(apart > 1e-3, "events {plain:?} and {segmented:?}");
    // The same as the library gives for that model.
    let cfg = ModelConfig::default()
        .apply_toml(&format!("[params]\nb3 = 0.0\n{SEGMENTS}"), "test")
        .unwrap();
    assert_eq!(cfg.layout.stance, StanceLeg::Segments);
    let o = SimOptions {
        stop_after_heel_strikes: Some(2),
        ..SimOptions::default()
    };
    let mut sim = Simulation::from_model(cfg.model(), Gait::default(), o).unwrap();
    sim.run_until(60.0).unwrap();
    // (the CLI steps to its sample times, so the integrator's steps differ slightly)
    assert!(
        (sim.events()[0].t_s - segmented[0]).abs() < 1e-9,
        "{} and {}",
        sim.events()[0].t_s,
        segmented[0]
    );
}

fn fit_request(model_toml: &str) -> FitRequest {
    let opts = serde_json::json!({ "model_toml": model_toml, "free": ["b3"] }).to_string();
    FitRequest::from_json(&trial2(), Some(&opts)).unwrap()
}

#[test]
fn a_layout_section_changes_what_a_fit_finds() {
    let plain = run_fit(&fit_request("")).unwrap().report;
    let segmented = run_fit(&fit_request(SEGMENTS)).unwrap().report;
    let b3 = |r: &walkcycle::fit::FitReport| r.params["b3"].value;
    assert!(
        (plain.rms_deg - segmented.rms_deg).abs() > 1e-4,
        "RMS {} and {} deg",
        plain.rms_deg,
        segmented.rms_deg
    );
    assert!(
        (b3(&plain) - b3(&segmented)).abs() > 1e-6,
        "b3 {} and {}",
        b3(&plain),
        b3(&segmented)
    );
    // The CLI reads the same section from a model file.
    let m = model_file("fit-segments.toml", SEGMENTS);
    let (code, out, err) = cli(&[
        "fit",
        "--data",
        trial2().to_str().unwrap(),
        "--free",
        "b3",
        "--model",
        m.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["rms_deg"].as_f64().unwrap() - segmented.rms_deg).abs() < 1e-9);
}

#[test]
fn a_layout_section_changes_what_a_diagnosis_sees() {
    let opts = |t: &str| serde_json::json!({ "model_toml": t }).to_string();
    let plain = FitRequest::diagnosis_from_json(&trial2(), Some(&opts(""))).unwrap();
    let seg = FitRequest::diagnosis_from_json(&trial2(), Some(&opts(SEGMENTS))).unwrap();
    let (_, a) = run_diagnosis(&plain, &|| {}).unwrap();
    let (_, b) = run_diagnosis(&seg, &|| {}).unwrap();
    assert!(
        (a.baseline.rms_deg - b.baseline.rms_deg).abs() > 1e-4,
        "baseline RMS {} and {} deg",
        a.baseline.rms_deg,
        b.baseline.rms_deg
    );
}

#[test]
fn the_command_line_the_fmu_and_the_c_abi_start_from_one_default_gait() {
    let gait = Gait::default();
    assert_eq!(gait, Gait::periodic_walk());
    // Command line: the model configuration every command starts from.
    assert_eq!(ModelConfig::default().gait, gait);
    let (code, out, err) = cli(&["simulate", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mut sim = Simulation::new(Params::default(), gait, SimOptions::default()).unwrap();
    sim.advance_to(1.0).unwrap();
    assert_eq!(
        v["events"][0]["t_s"].as_f64().unwrap(),
        sim.events()[0].t_s,
        "the CLI walks the default gait"
    );
    // FMU: the start values of the toe-off state.
    let start = |name: &str| {
        variables()
            .iter()
            .find(|v| v.name == name)
            .and_then(|v| v.start)
            .unwrap()
    };
    let names = Gait::STATE_NAMES;
    for i in 0..3 {
        assert_eq!(start(names[i]), gait.q0_rad[i], "{}", names[i]);
        assert_eq!(start(names[3 + i]), gait.qdot0_rad_s[i], "{}", names[3 + i]);
    }
    // C ABI: a new model's state.
    let m = wc_model_new();
    let mut s = WcState::default();
    assert_eq!(unsafe { wc_model_get_state(m, &mut s) }, WC_OK);
    assert_eq!(s.q, gait.q0_rad);
    assert_eq!(s.qdot, gait.qdot0_rad_s);
    unsafe { wc_model_free(m) };
}

/// Leg bodies with rotational inertia in place of the Dempster point masses.
const INERTIAL_LEG: &str = "[layout]\nbodies = [\n  \
    { segment = \"thigh\", position_frac = 0.433, mass_kg = 7.0, inertia_kgm2 = 0.12 },\n  \
    { segment = \"shank\", position_frac = 0.437, mass_kg = 4.3, inertia_kgm2 = 0.06 },\n]\n";

#[test]
fn a_fits_model_events_come_from_the_model_files_bodies() {
    let plain = fit_request("").problem().unwrap();
    let bodies = fit_request(INERTIAL_LEG).problem().unwrap();
    let x = plain.start();
    let lock_plain = plain.model_events(&x).unwrap().knee_lock_t_s.unwrap();
    let lock = bodies.model_events(&x).unwrap().knee_lock_t_s.unwrap();
    assert!(
        (lock - lock_plain).abs() > 1e-3,
        "knee-lock {lock} s with the bodies, {lock_plain} s without"
    );
    // The reported knee-lock is where the fit's own curves (the residuals' model)
    // lock the knee: the first sample with σ = φ comes at or after it, the one
    // before it earlier.
    let curves = bodies.curves(&x).unwrap();
    let t: Vec<f64> = bodies
        .data
        .time_s
        .iter()
        .map(|t| t - bodies.data.time_s[0])
        .collect();
    let locked = (0..t.len())
        .find(|&k| (curves[1][k] - curves[2][k]).abs() < 1e-9)
        .expect("the curves lock the knee");
    assert!(
        locked > 0 && t[locked - 1] < lock && lock <= t[locked] + 1e-9,
        "knee-lock {lock} s; curves locked from sample {locked} ({} s)",
        t[locked]
    );
}
