//! `walkcycle fit` and `walkcycle shoot` from the command line.

mod common;
use common::cli;

#[test]
fn fit_json_has_the_documented_shape_and_the_weight_changes_the_fit() {
    let trial = concat!(env!("CARGO_MANIFEST_DIR"), "/data/thesis/trial05.csv");
    let (code, out, err) = cli(&["fit", "--data", trial, "--free", "b3", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["schema"], "walkcycle.fit/1");
    assert!(v["rms_deg"].as_f64().unwrap() > 0.0);
    for ch in ["theta", "sigma", "phi"] {
        assert!(v["rms_deg_by_channel"][ch].as_f64().unwrap() >= 0.0);
    }
    assert_eq!(v["params"]["b3"]["unit"], "N m s");
    assert!(v["params"]["b3"]["stderr"].as_f64().unwrap() > 0.0);
    assert_eq!(v["q0_rad"].as_array().unwrap().len(), 3);
    assert_eq!(v["qdot0_rad_s"].as_array().unwrap().len(), 3);
    assert!(v["iterations"].as_u64().unwrap() > 0);
    assert_eq!(v["converged"], true);
    assert!(v["warnings"].is_array());
    let (_, with_weight, _) = cli(&[
        "fit",
        "--data",
        trial,
        "--free",
        "b3",
        "--added-mass",
        "shank:1lb@ankle",
        "--json",
    ]);
    let w: serde_json::Value = serde_json::from_str(&with_weight).unwrap();
    let (b0, b1) = (
        v["params"]["b3"]["value"].as_f64().unwrap(),
        w["params"]["b3"]["value"].as_f64().unwrap(),
    );
    assert!(
        (b0 - b1).abs() > 1e-3,
        "the ankle weight must change the fitted knee viscosity: {b0} vs {b1}"
    );
}

#[test]
fn fit_writes_residuals_and_refuses_bad_options() {
    let trial = concat!(env!("CARGO_MANIFEST_DIR"), "/data/thesis/trial02.csv");
    let out = std::env::temp_dir().join(format!("walkcycle-resid-{}.csv", std::process::id()));
    let (code, text, err) = cli(&["fit", "--data", trial, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("RMS error:") && text.contains("theta0"));
    let csv = std::fs::read_to_string(&out).unwrap();
    assert!(csv.starts_with("t_s,theta_residual_deg,sigma_residual_deg,phi_residual_deg\n"));
    assert_eq!(csv.lines().count(), 49, "a header and one row per sample");
    let cases: &[(&[&str], &str)] = &[
        (
            &["fit", "--data", trial, "--method", "bfgs"],
            "--method: unknown fit method 'bfgs': allowed 'lm' or 'simplex'",
        ),
        (
            &["fit", "--data", trial, "--free", "M9"],
            "--free: unknown parameter 'M9'",
        ),
        (
            &["fit", "--data", trial, "--added-mass", "arm:1kg@0.5"],
            "segment 'arm' must be shank or thigh",
        ),
        (
            &["fit", "--data", trial, "--added-mass", "shank:1kg@1.5"],
            "position 1.5 is out of range: allowed [0, 1] of the segment",
        ),
        (
            &["fit", "--data", trial, "--added-mass", "shank:-1kg@ankle"],
            "mass -1 kg is out of range: allowed (0, 1000] kg",
        ),
        (
            &["fit", "--data", "/nonexistent.csv"],
            "/nonexistent.csv: cannot read the file",
        ),
        (
            &["shoot", "--data", trial],
            "the target is hyperextended at the knee",
        ),
        (
            &["shoot", "--target-deg", "1,2,3"],
            "give --swing-time-s with --target-deg",
        ),
        (
            &["shoot", "--target-deg", "1,2", "--swing-time-s", "0.4"],
            "--target-deg '1,2': expected three comma-separated numbers",
        ),
    ];
    for (args, msg) in cases {
        let (code, _, err) = cli(args);
        assert_eq!(code, 2, "{args:?}");
        assert!(err.contains(msg), "{args:?}: {err}");
    }
}

#[test]
fn shoot_reaches_a_target_produced_by_the_model() {
    // The built-in walk's configuration 0.2 s after toe-off (from `simulate --out`).
    let dir = std::env::temp_dir().join(format!("walkcycle-shoot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("walk.csv");
    let (code, _, err) = cli(&["simulate", "--gait", "walk", "--out", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let row: Vec<f64> = text
        .lines()
        .find(|l| l.starts_with("0.2,"))
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    let target = format!(
        "{},{},{}",
        row[3].to_degrees(),
        row[4].to_degrees(),
        row[5].to_degrees()
    );
    let (code, out, err) = cli(&[
        "shoot",
        "--gait",
        "walk",
        "--target-deg",
        &target,
        "--swing-time-s",
        "0.2",
        "--guess-deg-s",
        "-30,400,-500",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["residual_rad"].as_f64().unwrap() <= 1e-10);
    let truth = walkcycle::cycle::Gait::periodic_walk().qdot0_rad_s;
    for i in 0..3 {
        assert!((v["qdot0_rad_s"][i].as_f64().unwrap() - truth[i]).abs() < 1e-6);
    }
}
