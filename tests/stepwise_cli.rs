//! `walkcycle diagnose --stepwise`, `--noise-deg`, `--preset` and `fit --add a,b` on
//! the command line: the documented JSON, the floor changing the verdict, the report.

mod common;

use common::cli;
use serde_json::Value;

fn trial(name: &str) -> String {
    format!("{}/data/thesis/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn json(args: &[&str]) -> Value {
    let (code, out, err) = cli(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}\n{out}"))
}

#[test]
fn the_stated_noise_decides_between_explained_and_a_structured_residual() {
    let t2 = trial("trial02.csv");
    // Smoothed thesis table: the marker-angle default, and a structured residual.
    let d = json(&["diagnose", "--data", &t2, "--json"]);
    assert_eq!(d["schema"], "walkcycle.diagnosis/2");
    assert_eq!(d["floor_source"], "smoothed_data");
    assert_eq!(d["floor_deg"], 1.0);
    assert_eq!(d["verdict"]["status"], "unexplained");
    assert!(d.get("path").is_none(), "no path without --stepwise");
    // A generous stated floor: the best candidate is within the uncertainty.
    let generous = json(&["diagnose", "--data", &t2, "--json", "--noise-deg", "2"]);
    assert_eq!(generous["floor_source"], "stated");
    assert_eq!(
        generous["verdict"]["status"], "missing_effect",
        "{}",
        generous["verdict"]
    );
    let best = generous["candidates"][0]["rms_deg"].as_f64().unwrap();
    assert!(best <= 1.5 * 2.0);
    // A strict one: it is not.
    let strict = json(&["diagnose", "--data", &t2, "--json", "--noise-deg", "0.5"]);
    assert_eq!(strict["verdict"]["status"], "unexplained");
    let msg = strict["verdict"]["message"].as_str().unwrap();
    assert!(msg.contains("the stated uncertainty"), "{msg}");
    // Bad floors are refused with the flag's name.
    let (code, _, err) = cli(&["diagnose", "--data", &t2, "--noise-deg=-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--noise-deg"), "{err}");
    let (code, _, err) = cli(&["diagnose", "--data", &t2, "--max-effects", "2"]);
    assert_eq!(code, 2, "--max-effects needs --stepwise: {err}");
}

#[test]
fn stepwise_json_has_the_documented_path_and_every_step_is_reproduced_by_fit_add() {
    let t5 = trial("trial05.csv");
    let d = json(&[
        "diagnose",
        "--data",
        &t5,
        "--json",
        "--stepwise",
        "--max-effects",
        "2",
    ]);
    let path = d["path"].as_array().unwrap();
    assert!(!path.is_empty(), "{}", d["conclusion"]);
    let finals = common::strings(&d["final_effects"]);
    assert!(!finals.is_empty() && finals.len() <= 2, "{finals:?}");
    let reasons = ["floor", "not_significant", "max_effects", "no_eligible"];
    assert!(reasons.contains(&d["stopped_because"].as_str().unwrap()));
    assert!(d["floor_deg"].as_f64().unwrap() > 0.0);
    assert!(d["final_rms_deg"].as_f64().unwrap() <= d["baseline"]["rms_deg"].as_f64().unwrap());
    for step in path {
        for key in [
            "effect",
            "rms_deg_before",
            "rms_deg_after",
            "delta_bic",
            "params",
            "moved",
        ] {
            assert!(step.get(key).is_some(), "step lacks {key}: {step}");
        }
        assert!(step["delta_bic"].as_f64().unwrap() < -10.0);
        let effect = step["effect"].as_str().unwrap();
        assert!(step["params"][effect].is_object(), "{step}");
    }
    assert_eq!(d["backward"].as_array().unwrap().len(), finals.len());
    // `fit --add` with a step's effects reproduces it, and with the final model's
    // effects the final fit.
    let fit_add = |effects: Vec<&str>| {
        let f = json(&["fit", "--data", &t5, "--json", "--add", &effects.join(",")]);
        f["rms_deg"].as_f64().unwrap()
    };
    for step in path {
        let effects = common::strings(&step["effects"]);
        let (in_turn, on_path) = (fit_add(effects), step["rms_deg_after"].as_f64().unwrap());
        assert!(
            (in_turn - on_path).abs() <= 1e-6 * on_path,
            "{in_turn} vs {on_path}: {step}"
        );
    }
    let fin = d["final_rms_deg"].as_f64().unwrap();
    assert!((fit_add(finals) - fin).abs() <= 1e-6 * fin);
}

#[test]
fn the_realistic_segments_preset_is_the_model_file_and_the_report_draws_the_path() {
    let dir = std::env::temp_dir().join(format!("wc-stepwise-{}", std::process::id()));
    let hidden = dir.join("hidden.csv");
    std::fs::create_dir_all(&dir).unwrap();
    let h = hidden.to_str().unwrap();
    let (code, _, err) = cli(&[
        "generate",
        "--preset",
        "realistic-segments",
        // thesis trial 2's toe-off state fitted under the preset (`fit --preset ...`)
        "--q0-deg",
        "5.614,-20.654,-58.507",
        "--qdot0-deg-s",
        "-73.44,227.51,-0.40",
        "--effect",
        "knee_viscosity=0.6",
        "--seed",
        "4",
        "--out",
        h,
    ]);
    assert_eq!(code, 0, "{err}");
    let model = format!(
        "{}/data/models/realistic-segments.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let report = dir.join("report");
    let with_preset = json(&[
        "diagnose",
        "--data",
        h,
        "--json",
        "--stepwise",
        "--preset",
        "realistic-segments",
        "--report",
        report.to_str().unwrap(),
    ]);
    let with_file = json(&["diagnose", "--data", h, "--json", "--model", &model]);
    assert_eq!(
        with_preset["baseline"]["rms_deg"],
        with_file["baseline"]["rms_deg"]
    );
    assert_eq!(
        with_preset["path"][0]["effect"], "knee_viscosity",
        "{}",
        with_preset["conclusion"]
    );
    assert_eq!(with_preset["path"].as_array().unwrap().len(), 1);
    // The thesis baseline misses by more: the segments themselves are missing.
    let thesis = json(&["diagnose", "--data", h, "--json"]);
    assert!(thesis["baseline"]["rms_deg"].as_f64() > with_preset["baseline"]["rms_deg"].as_f64());
    for f in [
        "index.html",
        "error_falls.svg",
        "residuals_steps.svg",
        "stick_figures.svg",
    ] {
        let text = std::fs::read_to_string(report.join(f)).unwrap();
        assert!(text.len() > 500, "{f}");
    }
    let page = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(page.contains("Stepwise path") && page.contains("knee_viscosity"));
    let (code, _, err) = cli(&["simulate", "--preset", "no-such"]);
    assert_eq!(code, 2);
    assert!(err.contains("realistic-segments"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
