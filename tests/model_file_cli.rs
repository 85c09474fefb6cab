//! The model file and the flags set the same model: generate, simulate and fit give
//! the same answer whichever way a setting arrives, and say what they did.

mod common;
use common::cli;
use std::path::PathBuf;

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("walkcycle-model-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn generate_keeps_the_trial_like_toe_off_state_with_a_model_file() {
    let model = tmp("b3.toml", "[params]\nb3 = 0.02\n");
    let (c1, with_file, err1) = cli(&["generate", "--model", model.to_str().unwrap()]);
    let (c2, with_flag, err2) = cli(&["generate", "--param", "b3=0.02"]);
    let (c3, plain, _) = cli(&["generate"]);
    assert_eq!((c1, c2, c3), (0, 0, 0), "{err1}{err2}");
    assert_eq!(
        with_file, plain,
        "a model file holding only b3 changed the swing"
    );
    assert_eq!(with_flag, plain);
    // The toe-off state is printed (stderr: stdout is the CSV), in degrees.
    assert!(err1.contains("toe-off state"), "{err1}");
    assert!(err1.contains("8.06") && err1.contains("-22.25"), "{err1}");
    assert_eq!(err1, err2);
    // A [gait] section is a toe-off state given: it is used, and printed.
    let gait = tmp(
        "gait.toml",
        "[gait]\nq0_deg = [11.3, -5.44, -37.0]\nqdot0_deg_s = [-71.15, 521.3, -909.85]\n",
    );
    let (c, thesis, err) = cli(&["generate", "--model", gait.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    assert_ne!(thesis, plain);
    assert!(err.contains("11.30") && err.contains("521.30"), "{err}");
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

fn first_event_t(v: &serde_json::Value, kind: &str) -> f64 {
    v["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == kind)
        .unwrap_or_else(|| panic!("no {kind}: {v}"))["t_s"]
        .as_f64()
        .unwrap()
}

#[test]
fn simulate_runs_the_model_file_effects_at_the_size_given_and_says_when_they_are_off() {
    let base = ["simulate", "--gait", "walk", "--json"];
    let run = |extra: &[&str]| {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let (code, out, err) = cli(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        json(&out)
    };
    let plain = run(&[]);
    // Added but not sized: the effect is at its off value, and the output says so.
    let added = tmp("added.toml", "[effects]\nadd = [\"hip_torque\"]\n");
    let off = run(&["--model", added.to_str().unwrap()]);
    let warnings = off["warnings"].to_string();
    assert!(
        warnings.contains("hip_torque is in the model at its off value")
            && warnings.contains("--param hip_torque.tau_nm=VALUE"),
        "{warnings}"
    );
    assert_eq!(off["events"], plain["events"]);
    // Sized by a flag or by the model file: the same walk, different from the plain one.
    let by_flag = run(&["--param", "hip_torque.tau_nm=5"]);
    let sized = tmp("sized.toml", "[params]\nhip_torque.tau_nm = 5\n");
    let by_file = run(&["--model", sized.to_str().unwrap()]);
    assert_eq!(by_flag["events"], by_file["events"]);
    assert_eq!(
        by_flag["effects"][0]["params"]["hip_torque.tau_nm"]["value"],
        5.0
    );
    assert_eq!(
        by_flag["effects"][0]["params"]["hip_torque.tau_nm"]["unit"],
        "N m"
    );
    assert!(!by_flag["warnings"].to_string().contains("off value"));
    // 5 N m flexing the swing hip: the same as the constant hip torque of --tau-hip-nm.
    let constant = run(&["--tau-hip-nm", "5"]);
    let (a, b) = (
        first_event_t(&by_flag, "knee_lock"),
        first_event_t(&constant, "knee_lock"),
    );
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    assert!((a - first_event_t(&plain, "knee_lock")).abs() > 1e-3);
    // Wrong names and values say what is allowed.
    let (code, _, err) = cli(&["simulate", "--param", "hip_torque.tau=5"]);
    assert_eq!(code, 2);
    assert!(err.contains("hip_torque.tau_nm"), "{err}");
    let (code, _, err) = cli(&["simulate", "--param", "hip_torque.tau_nm=500"]);
    assert_eq!(code, 2);
    assert!(err.contains("allowed [-100, 100] N m"), "{err}");
    let (code, _, err) = cli(&["simulate", "--param", "hip_torq.tau_nm=5"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown effect 'hip_torq'"), "{err}");
}

#[test]
fn a_joint_spun_beyond_its_anatomical_range_is_flagged() {
    let (code, out, err) = cli(&[
        "simulate",
        "--gait",
        "walk",
        "--tau-knee-nm",
        "10",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let w = json(&out)["warnings"].to_string();
    assert!(
        w.contains("knee flexion (σ − φ) reached") && w.contains("anatomical range [-10, 160] deg"),
        "{w}"
    );
    let (_, out, _) = cli(&["simulate", "--gait", "walk", "--json"]);
    assert!(!json(&out)["warnings"].to_string().contains("anatomical"));
}

#[test]
fn dash_is_standard_output_for_every_out() {
    let dir = std::env::temp_dir().join(format!("walkcycle-dash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_walkcycle"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        (
            String::from_utf8(out.stdout).unwrap(),
            String::from_utf8(out.stderr).unwrap(),
        )
    };
    let (csv, report) = run(&["simulate", "--out", "-"]);
    assert!(csv.starts_with("t_s,phase,"), "{csv}");
    assert!(
        report.contains("heel_strike"),
        "the summary goes to stderr: {report}"
    );
    let (csv, _) = run(&["generate", "--out", "-"]);
    assert!(csv.starts_with("time_s,theta_deg"));
    let data = dir.join("g.csv");
    std::fs::write(&data, &csv).unwrap();
    let (csv, report) = run(&["fit", "--data", data.to_str().unwrap(), "--out", "-"]);
    assert!(csv.starts_with("t_s,theta_residual_deg"), "{csv}");
    assert!(report.contains("RMS error"), "{report}");
    let (csv, _) = run(&[
        "sweep",
        "--speed",
        "1.0",
        "--step-length",
        "0.5",
        "--swing-fraction",
        "0.5",
        "--toe-off-angle-deg",
        "20",
        "--out-csv",
        "-",
    ]);
    assert!(csv.lines().count() >= 2, "{csv}");
    assert!(!dir.join("-").exists(), "no file named '-'");
}

#[test]
fn params_lines_up_every_column_and_lists_the_effect_parameters() {
    let (code, out, _) = cli(&["params"]);
    assert_eq!(code, 0);
    let (model, effects) = out.split_once("\neffect parameters").unwrap();
    let effects = effects.split_once("\n\n").unwrap().1;
    // Every left-aligned column starts where its header does, on every row.
    for (table, left) in [
        (model, &["unit", "allowed", "meaning"][..]),
        (
            effects,
            &["unit", "bounds", "plausible", "class", "effect"][..],
        ),
    ] {
        let lines: Vec<&str> = table.lines().filter(|l| !l.is_empty()).collect();
        for word in left {
            let s = lines[0].find(&format!(" {word}")).unwrap() + 1;
            for l in &lines[1..] {
                let b = l.as_bytes();
                assert!(
                    b.len() > s && b[s - 1] == b' ' && b[s] != b' ',
                    "column {word} misaligned:\n{}\n{l}",
                    lines[0]
                );
            }
        }
    }
    let row = out
        .lines()
        .find(|l| l.starts_with("thigh_gyration_frac"))
        .unwrap();
    let unit_col = out.lines().next().unwrap().find("unit").unwrap();
    assert_eq!(&row[unit_col..unit_col + 1], "1", "{row}");
    assert!(out.contains("shank_point_mass.mass_kg"), "{out}");
    assert!(out.contains("--param EFFECT.PARAM=VALUE"));
    // Each effect's class, in its column.
    let class_col = effects.lines().next().unwrap().find(" class").unwrap() + 1;
    for (param, class) in [
        ("knee_viscosity.b3_extra", "passive"),
        ("realistic_segments.fraction", "passive"),
        ("offset_phi.offset_rad", "measurement"),
        ("time_shift.shift_s", "measurement"),
        ("hip_torque.tau_nm", "active"),
        ("hip_pulse.width_s", "active"),
        ("knee_torque_profile.c1", "active"),
    ] {
        let row = effects
            .lines()
            .find(|l| l.starts_with(param))
            .unwrap_or_else(|| panic!("{param} missing:\n{effects}"));
        assert!(row[class_col..].starts_with(class), "{row}");
    }
}
