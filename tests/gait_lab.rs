//! What a gait lab meets first: trials whose files do not line up, suggested
//! commands that must run as printed, normalised cycles, the model's limits said
//! aloud.

mod common;

use common::cli;
use serde_json::Value;
use std::path::PathBuf;

fn repo(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn json(args: &[&str]) -> Value {
    let (code, out, err) = cli(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}\n{out}"))
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("walkcycle-gait-lab-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// OpenSim's example IK cut to `from..=to` s (the force plates keep 0-2.5 s).
fn trimmed_ik(dir: &std::path::Path, from: f64, to: f64) -> String {
    let text =
        std::fs::read_to_string(repo("data/opensim/subject01/subject01_walk_IK.mot")).unwrap();
    let (head, body) = text.split_once("endheader\n").unwrap();
    let mut lines = body.lines();
    let labels = lines.next().unwrap();
    let rows: Vec<&str> = lines
        .filter(|l| {
            let t: f64 = l.split_whitespace().next().unwrap().parse().unwrap();
            (from..=to).contains(&t)
        })
        .collect();
    let head: String = head
        .lines()
        .map(|l| {
            if l.starts_with("nRows") {
                format!("nRows={}\n", rows.len())
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let path = dir.join("trimmed_IK.mot");
    std::fs::write(
        &path,
        format!("{head}endheader\n{labels}\n{}\n", rows.join("\n")),
    )
    .unwrap();
    path.display().to_string()
}

#[test]
fn force_plates_recorded_longer_than_the_kinematics_make_no_phantom_swing() {
    let dir = scratch("phantom");
    let ik = trimmed_ik(&dir, 0.6, 2.0);
    let grf = repo("data/opensim/subject01/subject01_walk_grf.mot");
    let doc = json(&["swings", "--data", &ik, "--grf", &grf, "--json"]);
    let swings = doc["swings"].as_array().unwrap();
    // The left foot off at 2.017 s lies after the last IK sample (2.0 s): no swing.
    for s in swings {
        assert!(
            s["samples"].as_u64().unwrap() > 0,
            "a swing without samples: {s}"
        );
        for key in ["toe_off_s", "heel_strike_s"] {
            if let Some(t) = s[key].as_f64() {
                assert!(
                    (0.6..=2.0).contains(&t),
                    "{key} outside the kinematics: {s}"
                );
            }
        }
    }
    let complete = swings.iter().filter(|s| s["complete"] == true).count();
    assert_eq!(complete, 2, "{swings:?}");
    let (_, text, _) = cli(&["swings", "--data", &ik, "--grf", &grf]);
    assert!(!text.contains("unknown foot"), "{text}");
    assert!(
        text.contains("left foot off at 2.0171 s (outside the kinematics, not used)"),
        "{text}"
    );
}

#[test]
fn the_suggested_reproduce_command_runs_as_printed_and_gives_the_final_fit() {
    let t5 = repo("data/thesis/trial05.csv");
    let (code, text, err) = cli(&[
        "diagnose",
        "--data",
        &t5,
        "--stepwise",
        "--max-effects",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    let line = text
        .lines()
        .find(|l| l.starts_with("final model:"))
        .unwrap();
    let cmd = line
        .split("(reproduce: walkcycle ")
        .nth(1)
        .unwrap()
        .trim_end_matches(')');
    assert!(cmd.starts_with(&format!("fit --data {t5}")), "{line}");
    let final_rms: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("final: RMS "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    let mut args: Vec<&str> = cmd.split_whitespace().collect();
    args.push("--json");
    let fit = json(&args);
    let rms = fit["rms_deg"].as_f64().unwrap();
    // The text prints three decimals.
    assert!(
        (rms - final_rms).abs() <= 6e-4,
        "{rms} vs {final_rms}: {line}"
    );
}
