//! Bad input never hangs and never passes as a result: implausible measurements are
//! refused (or accepted with a warning in every output), non-finite fits are errors,
//! fits and diagnoses end within their budget, and a candidate whose fit fails stays
//! in the diagnosis with its error.

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::Value;
use walkcycle::capi::*;
use walkcycle::config::ModelConfig;
use walkcycle::data::plausibility::{Implausibility, check, findings};
use walkcycle::data::*;
use walkcycle::diagnose::diagnose;
use walkcycle::effects::{Effect, EffectParam, ModelInputs, builtin};
use walkcycle::fit::{Budget, FitError, Method, Problem, fit};
use walkcycle::model::{ParamError, Params};
use walkcycle::requests::{FitRequest, RequestErrorKind, fit_document, run_diagnosis, run_fit};

fn trial2_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/thesis/trial02.csv")
}

fn trial2() -> Measurement {
    read_measurement_csv(&trial2_path()).unwrap()
}

/// A scratch file holding `m` as CSV.
fn write(name: &str, m: &Measurement) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("walkcycle-reliability-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, write_measurement_csv(m)).unwrap();
    path
}

fn map_angles(m: &Measurement, f: impl Fn(f64) -> f64) -> Measurement {
    let mut m = m.clone();
    for s in [&mut m.theta_rad, &mut m.sigma_rad, &mut m.phi_rad] {
        s.iter_mut().for_each(|v| *v = f(*v));
    }
    m
}

fn radians_as_degrees() -> Measurement {
    // The numbers of the radian values written into degree columns.
    map_angles(&trial2(), f64::to_radians)
}

fn request(path: &Path) -> FitRequest {
    FitRequest::new(ModelConfig::default(), path.to_path_buf())
}

fn refusal(path: &Path) -> String {
    match request(path).problem() {
        Ok(_) => panic!("{}: accepted", path.display()),
        Err(e) => {
            assert_eq!(e.kind, RequestErrorKind::Implausible, "{e}");
            e.message
        }
    }
}

fn has(m: &Measurement, pred: impl Fn(&Implausibility) -> bool) -> bool {
    findings(m).iter().any(pred)
}

#[test]
fn the_thesis_trials_are_plausible() {
    for n in ["02", "05", "09", "12", "17"] {
        let path = trial2_path().with_file_name(format!("trial{n}.csv"));
        let m = read_measurement_csv(&path).unwrap();
        assert_eq!(findings(&m), vec![], "trial {n}");
    }
}

#[test]
fn radians_in_degree_columns_are_refused_and_named() {
    let m = radians_as_degrees();
    assert!(has(&m, |f| matches!(
        f,
        Implausibility::TooLittleMotion {
            radians_likely: true,
            ..
        }
    )));
    let msg = refusal(&write("radians.csv", &m));
    assert!(
        msg.contains("radians") && msg.contains("--accept-implausible"),
        "{msg}"
    );
}

#[test]
fn an_accepted_implausible_file_puts_a_warning_in_the_text_and_json_results() {
    let path = write("radians-accepted.csv", &radians_as_degrees());
    let mut req = request(&path);
    req.accept_implausible = true;
    let out = run_fit(&req).unwrap();
    assert!(
        out.report
            .warnings
            .iter()
            .any(|w| w.to_string().contains("implausible data accepted")),
        "{:?}",
        out.report.warnings
    );
    let doc = fit_document(&req, &out);
    let warnings: Vec<&str> = doc["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(
        warnings.iter().any(|w| w.contains("radians")),
        "{warnings:?}"
    );
    // The C ABI's document carries it too.
    let (rc, json) = c_fit(&path, r#"{"accept_implausible": true}"#);
    assert_eq!(rc, WC_OK);
    assert!(json.contains("implausible data accepted"), "{json}");
    let (rc, _) = c_fit(&path, "{}");
    assert_eq!(rc, WC_ERR_IMPLAUSIBLE_DATA);
}

#[test]
fn a_batch_row_of_accepted_implausible_data_carries_its_warning() {
    use walkcycle::batch::{BatchFile, BatchKind, run_batch, to_csv};
    let accepted = write("radians-batch.csv", &radians_as_degrees());
    let files = [
        BatchFile::plain(&trial2_path()),
        BatchFile::plain(&accepted),
    ];
    let run = |accept: bool| {
        let mut template = request(&trial2_path());
        template.accept_implausible = accept;
        let save = |_: &str, _: &Value| Ok(());
        run_batch(
            BatchKind::Fit,
            &template,
            &files,
            walkcycle::shard::Shard::ALL,
            &save,
            &|| {},
        )
        .unwrap()
    };
    // Refused: the row says why, the good file still runs.
    let refused = run(false);
    assert!(refused.rows[0].summary.is_some());
    assert!(
        refused.rows[1]
            .error
            .as_deref()
            .unwrap()
            .contains("radians")
    );
    // Accepted: the row runs and carries the finding, in the table's CSV too.
    let table = run(true);
    let rows: Vec<_> = table
        .rows
        .iter()
        .map(|r| r.summary.as_ref().unwrap())
        .collect();
    assert!(
        rows[0].data_warnings.is_empty(),
        "{:?}",
        rows[0].data_warnings
    );
    assert!(
        rows[1].data_warnings.iter().any(|w| w.contains("radians")),
        "{:?}",
        rows[1].data_warnings
    );
    let csv = to_csv(&table);
    assert!(csv.lines().next().unwrap().contains("data_warnings"));
    assert!(csv.lines().nth(2).unwrap().contains("radians"), "{csv}");
}

fn c_fit(path: &Path, options: &str) -> (i32, String) {
    common::c_json_document(wc_fit_json, path, options)
}

#[test]
fn one_absurd_cell_is_refused_and_accepted_it_is_an_error_not_a_converged_fit() {
    let mut m = trial2();
    m.sigma_rad[20] = 1e200_f64.to_radians();
    assert!(has(&m, |f| matches!(
        f,
        Implausibility::AngleOutOfRange { sample: 20, .. }
    )));
    let path = write("absurd-cell.csv", &m);
    refusal(&path);
    let mut req = request(&path);
    req.accept_implausible = true;
    let e = run_fit(&req).err().expect("no result");
    assert_eq!(e.kind, RequestErrorKind::NotFinite, "{e}");
    let (rc, msg) = c_fit(&path, r#"{"accept_implausible": true}"#);
    assert_eq!(rc, WC_ERR_NOT_FINITE, "{msg}");
    let (code, out, err) = common::cli(&[
        "fit",
        "--data",
        path.to_str().unwrap(),
        "--accept-implausible",
        "--json",
    ]);
    assert_eq!(code, 2, "{out}");
    assert!(err.contains("non-finite"), "{err}");
}

#[test]
fn a_fit_whose_optimum_is_not_finite_is_an_error() {
    // Straight to the fit layer, past the plausibility check.
    let mut m = trial2();
    m.phi_rad[10] = 1e200;
    let mut p = Problem::new(
        m,
        Params::default(),
        Default::default(),
        Default::default(),
        Problem::initial_state_free(Default::default()),
    );
    p.budget = Budget::with_seconds(20.0).unwrap();
    match fit(&p, Method::LevenbergMarquardt) {
        Err(FitError::NotFinite { what }) => assert!(what.contains("RMS"), "{what}"),
        Err(e) => panic!("expected a non-finite error, got {e}"),
        Ok(r) => panic!("a result with RMS {}", r.rms_deg),
    }
}

#[test]
fn milliseconds_labelled_seconds_are_caught_and_bounded_when_accepted() {
    let mut m = trial2();
    m.time_s.iter_mut().for_each(|t| *t *= 1e3);
    assert!(has(&m, |f| matches!(
        f,
        Implausibility::TimeInMilliseconds { .. }
    )));
    let path = write("milliseconds.csv", &m);
    let msg = refusal(&path);
    assert!(msg.contains("milliseconds"), "{msg}");
    // Taken anyway, the diagnosis ends within its budget instead of running for minutes.
    let mut req = request(&path);
    req.accept_implausible = true;
    req.budget = Budget::with_seconds(2.0).unwrap();
    let started = Instant::now();
    let r = run_diagnosis(&req, &|| {});
    let took = started.elapsed();
    assert!(took < Duration::from_secs(10), "took {took:?}");
    if let Err(e) = r {
        assert!(
            matches!(
                e.kind,
                RequestErrorKind::Budget | RequestErrorKind::NotFinite | RequestErrorKind::Fit
            ),
            "{e}"
        );
    }
}

#[test]
fn a_negative_or_absurd_first_time_stamp_is_refused_and_an_offset_is_explicit() {
    let mut m = trial2();
    m.time_s[0] = -10.0;
    assert!(has(&m, |f| matches!(
        f,
        Implausibility::NegativeStart { .. }
    )));
    assert!(has(&m, |f| matches!(
        f,
        Implausibility::SwingDuration { .. }
    )));
    refusal(&write("minus-ten.csv", &m));
    m.time_s[0] = -1e308;
    refusal(&write("minus-huge.csv", &m));
    // A whole clock that starts at −0.2 s is fine once shifted explicitly.
    let mut early = trial2();
    early.time_s.iter_mut().for_each(|t| *t -= 0.2);
    let path = write("early-clock.csv", &early);
    let msg = refusal(&path);
    assert!(msg.contains("--time-offset-s"), "{msg}");
    let mut req = request(&path);
    req.time_offset_s = 0.2;
    let p = req.problem().unwrap();
    assert!(p.data_warnings.is_empty());
    assert!(p.data.time_s[0].abs() < 1e-12);
}

#[test]
fn random_angles_are_refused() {
    // A seeded ±80° scramble of trial 2.
    let mut m = trial2();
    let mut state = 7_u64;
    for s in [&mut m.theta_rad, &mut m.sigma_rad, &mut m.phi_rad] {
        for v in s.iter_mut() {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *v = ((state >> 11) as f64 / (1u64 << 53) as f64 * 160.0 - 80.0).to_radians();
        }
    }
    assert!(has(&m, |f| matches!(
        f,
        Implausibility::AngularRateTooHigh { .. }
    )));
    refusal(&write("random.csv", &m));
}

#[test]
fn an_unbounded_file_is_not_read_without_limit() {
    let started = Instant::now();
    let e = read_measurement_csv(Path::new("/dev/zero")).unwrap_err();
    assert!(matches!(e, DataError::TooLarge { .. }), "{e}");
    assert!(started.elapsed() < Duration::from_secs(5));
    let many = format!(
        "time_s,theta_deg,sigma_deg,phi_deg\n{}",
        "0,0,0,0\n".repeat(MAX_DATA_ROWS + 1)
    );
    let e = parse_measurement_csv(&many, "many.csv").unwrap_err();
    assert!(matches!(e, DataError::TooManyRows { .. }), "{e}");
}

#[test]
fn accepted_findings_come_back_as_warnings() {
    let m = radians_as_degrees();
    let rules = Rules {
        accept_implausible: true,
    };
    let w = check(&m, &rules).unwrap();
    assert_eq!(w.len(), findings(&m).len());
    assert!(check(&m, &Rules::default()).is_err());
}

/// An effect whose model cannot be built at any value (it sets the shank's mass
/// fraction out of range): its fit must fail.
#[derive(Debug)]
struct Broken(Vec<EffectParam>);

impl Effect for Broken {
    fn name(&self) -> &str {
        "broken"
    }
    fn description(&self) -> &str {
        "cannot be simulated"
    }
    fn params(&self) -> &[EffectParam] {
        &self.0
    }
    fn apply(&self, _: &[f64], m: &mut ModelInputs) -> Result<(), ParamError> {
        m.params.set("M3_frac", 5.0)
    }
}

#[test]
fn a_candidate_whose_fit_fails_stays_in_the_diagnosis_with_its_error() {
    let broken: Arc<dyn Effect> = Arc::new(Broken(vec![EffectParam {
        name: "k".into(),
        unit: "1",
        lower: 0.0,
        upper: 1.0,
        off: 0.0,
        start: 0.5,
        scale: 0.1,
        free: true,
        plausible: [0.0, 1.0],
    }]));
    let base = request(&trial2_path()).problem().unwrap();
    let candidates = vec![broken, builtin("knee_viscosity").unwrap()];
    let d = diagnose(&base, &candidates, &|| {}).unwrap();
    assert_eq!(d.candidates.len(), 1);
    assert_eq!(d.failed_candidates.len(), 1);
    assert_eq!(d.failed_candidates[0].effect, "broken");
    let error = &d.failed_candidates[0].error;
    assert!(
        error.contains("effect broken: parameter M3_frac = 5 is out of range"),
        "{error}"
    );
    assert_eq!(d.verdict.not_evaluated, vec!["broken".to_string()]);
    assert!(
        d.verdict.message.contains("broken"),
        "{}",
        d.verdict.message
    );
    let json = serde_json::to_value(&d).unwrap();
    assert_eq!(json["failed_candidates"][0]["effect"], "broken");
}

#[test]
fn a_torque_that_is_nan_at_its_off_values_is_refused() {
    let toml = "[effects.bad]\nknee = \"0/(sigma-sigma)\"\n[effects.bad.params]\n\
                k = { start = 1.0, lower = 0.0, upper = 5.0, off = 0.0, unit = \"N m\" }\n";
    let e = ModelConfig::default()
        .apply_toml(toml, "bad.toml")
        .unwrap_err();
    assert!(e.to_string().contains("vanish"), "{e}");
}

#[test]
fn a_fit_and_a_diagnosis_end_with_budget_exhausted() {
    let mut req = request(&trial2_path());
    req.budget = Budget {
        max_seconds: 60.0,
        max_evaluations: 5,
        ..Budget::default()
    };
    let e = run_fit(&req).err().expect("5 evaluations are not enough");
    assert_eq!(e.kind, RequestErrorKind::Budget, "{e}");
    assert!(e.message.contains("budget exhausted"), "{e}");
    req.budget = Budget::with_seconds(0.005).unwrap();
    let started = Instant::now();
    let e = run_diagnosis(&req, &|| {})
        .err()
        .expect("5 ms are not enough");
    assert_eq!(e.kind, RequestErrorKind::Budget, "{e}");
    assert!(started.elapsed() < Duration::from_secs(5));
    let (code, _, err) = common::cli(&[
        "diagnose",
        "--data",
        trial2_path().to_str().unwrap(),
        "--max-seconds",
        "0.005",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("budget exhausted") && err.contains("--max-seconds"),
        "{err}"
    );
}

#[test]
fn absurd_parameters_are_refused_with_their_range_in_short_numbers() {
    for (name, value) in [("M_T", 1e300), ("L", 1e6), ("g", 1e12)] {
        let e = Params::default().set(name, value).unwrap_err().to_string();
        assert!(
            e.contains("out of range") && e.contains("allowed in (0, "),
            "{e}"
        );
        assert!(e.len() < 120, "{e}");
    }
    let (code, _, err) = common::cli(&["simulate", "--param", "M_T=1e300"]);
    assert_eq!(code, 2);
    assert!(err.contains("1e300") && !err.contains("00000000"), "{err}");
}

#[test]
fn a_heel_guard_that_lets_the_walker_fall_through_the_floor_is_refused() {
    let dir = std::env::temp_dir().join(format!("walkcycle-guard-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("guard.toml");
    std::fs::write(&model, "[options]\nheel_guard_m = 0.5\n").unwrap();
    let (code, out, err) = common::cli(&[
        "simulate",
        "--model",
        model.to_str().unwrap(),
        "--gait",
        "walk",
        "--steps",
        "3",
    ]);
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains("heel_guard_m = 0.5") && err.contains("[0, 0.1] m"),
        "{err}"
    );
}

#[test]
fn negative_flag_values_need_no_equals_sign() {
    // The value reaches the option's own check instead of being taken for a flag.
    let (code, _, err) = common::cli(&["simulate", "--step-s", "-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("h_max_s = -1 is out of range"), "{err}");
}

#[test]
fn an_effect_added_twice_is_fitted_once() {
    let mut req = request(&trial2_path());
    req.add = vec!["knee_viscosity".into(), "knee_viscosity".into()];
    let out = run_fit(&req).unwrap();
    let effect_params = builtin("knee_viscosity").unwrap().params().len();
    let baseline = out.baseline.as_ref().unwrap().1.free.len();
    assert_eq!(
        out.report.free.len(),
        baseline + effect_params,
        "{:?}",
        out.report.free
    );
    let doc = fit_document(&req, &out);
    assert_eq!(doc["effects"], serde_json::json!(["knee_viscosity"]));
}

#[test]
fn torque_expressions_take_exponents_and_have_a_length_limit() {
    let toml = "[effects.stiff]\nknee = \"-k*1e-3*(sigma-phi) + 0*1e300\"\n[effects.stiff.params]\n\
                k = { start = 1.0, lower = 0.0, upper = 5.0, off = 0.0, unit = \"N m/rad\" }\n";
    ModelConfig::default()
        .apply_toml(toml, "stiff.toml")
        .unwrap();
    let long = vec!["k*sigma"; 3000].join(" + ");
    let toml = format!(
        "[effects.long]\nknee = \"{long}\"\n[effects.long.params]\n\
         k = {{ start = 1.0, lower = 0.0, upper = 5.0, off = 0.0, unit = \"N m\" }}\n"
    );
    let e = ModelConfig::default()
        .apply_toml(&toml, "long.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("characters"), "{e}");
}
