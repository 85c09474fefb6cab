//! walkcycle's inverse dynamics against OpenSim's on the same trial: the
//! Gait10dof18musc example's four swings (data/opensim/subject01), walkcycle's net
//! swing hip and knee torques held against `subject01_walk_ID.sto`, the result OpenSim's
//! InverseDynamicsTool computed from the same IK on the scaled 3-D model (README there).

mod common;

use std::path::PathBuf;
use walkcycle::config::ModelConfig;
use walkcycle::model::walker::Leg;
use walkcycle::requests::inverse::{InverseDynamicsRequest, InverseSwing, run_inverse_dynamics};

fn subject(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/opensim/subject01")
        .join(file)
}

fn request(model: ModelConfig, opensim_id: PathBuf) -> InverseDynamicsRequest {
    let mut r = InverseDynamicsRequest::new(model, subject("subject01_walk_IK.mot"));
    r.trial.grf = Some(subject("subject01_walk_grf.mot"));
    r.opensim_id = Some(opensim_id);
    r
}

fn swings(model: ModelConfig) -> Vec<InverseSwing> {
    let (_, swings) =
        run_inverse_dynamics(&request(model, subject("subject01_walk_ID.sto"))).unwrap();
    swings
}

fn realistic() -> ModelConfig {
    ModelConfig::default()
        .with_preset("realistic-segments")
        .unwrap()
}

#[test]
fn the_swing_knee_and_hip_torques_follow_opensim_s_inverse_dynamics() {
    let segments = swings(realistic());
    assert_eq!(segments.len(), 4, "the trial's four complete swings");
    let legs: Vec<Leg> = segments.iter().map(|s| s.torques.leg).collect();
    assert_eq!(legs, [Leg::Right, Leg::Left, Leg::Right, Leg::Left]);
    let point_masses = swings(ModelConfig::default());
    for (s, p) in segments.iter().zip(&point_masses) {
        let n = s.number.unwrap();
        let o = s.opensim.as_ref().expect("compared with OpenSim's result");
        // Every sample of the swing has its OpenSim row and is trusted (the swing is
        // filtered with the trial's samples around it).
        assert_eq!(o.knee.samples, s.torques.time_s.len(), "swing {n}");
        let (knee, hip) = (o.knee.correlation.unwrap(), o.hip.correlation.unwrap());
        let knee_size = o.knee.amplitude_ratio.unwrap();
        eprintln!(
            "swing {n} ({:?}): knee r {knee:.3}, hip r {hip:.3}, knee range ratio {knee_size:.2}",
            s.torques.leg
        );
        // The acceptance: knee ≥ 0.95, hip ≥ 0.7, on each swing. A sign slip (OpenSim's
        // knee_angle is negative in flexion) or the wrong leg's columns would fail it.
        assert!(knee >= 0.95, "swing {n}: knee r {knee}");
        assert!(hip >= 0.7, "swing {n}: hip r {hip}");
        // The shank's and foot's inertia give the knee torque OpenSim's size; the
        // thesis's point masses give a fifth of it.
        assert!((0.8..1.6).contains(&knee_size), "swing {n}: {knee_size}");
        let po = p.opensim.as_ref().unwrap();
        let p_size = po.knee.amplitude_ratio.unwrap();
        assert!(p_size < 0.4, "swing {n}: point masses' knee size {p_size}");
        assert!(
            po.hip.correlation.unwrap() < hip,
            "swing {n}: the segments' hip follows OpenSim's more closely"
        );
    }
}

#[test]
fn the_cli_compares_with_an_opensim_result_and_names_what_is_wrong_with_one() {
    let ik = subject("subject01_walk_IK.mot");
    let grf = subject("subject01_walk_grf.mot");
    let id = subject("subject01_walk_ID.sto");
    let (ik, grf, id) = (
        ik.to_str().unwrap(),
        grf.to_str().unwrap(),
        id.to_str().unwrap(),
    );
    let args = [
        "inverse-dynamics",
        "--data",
        ik,
        "--grf",
        grf,
        "--opensim-id",
        id,
        "--preset",
        "realistic-segments",
        "--swing",
        "2",
    ];
    let (code, stdout, stderr) = common::cli(&[&args[..], &["--json"]].concat());
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let o = &v["swings"][0]["opensim_id"];
    assert!(o["convention"].as_str().unwrap().contains("knee_angle"));
    assert!(o["knee"]["correlation"].as_f64().unwrap() >= 0.95, "{o}");
    let (code, stdout, stderr) = common::cli(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("OpenSim inverse dynamics knee: correlation 0.9"),
        "{stdout}"
    );

    // A file without the moments names the column it lacks and lists those it has.
    let dir = std::env::temp_dir().join(format!("wc-opensim-id-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(subject("subject01_walk_ID.sto")).unwrap();
    let renamed = dir.join("renamed.sto");
    std::fs::write(
        &renamed,
        text.replace("knee_angle_l_moment", "knee_l_moment"),
    )
    .unwrap();
    let err = run_inverse_dynamics(&request(realistic(), renamed))
        .err()
        .unwrap();
    assert!(
        err.message.contains("no column 'knee_angle_l_moment'")
            && err.message.contains("knee_l_moment"),
        "{}",
        err.message
    );
    assert_eq!(err.option, Some("opensim_id"));
    // Another trial's result (its clock 10 s later) meets none of the samples.
    let later = dir.join("later.sto");
    let shifted: String = text
        .lines()
        .map(
            |l| match l.split_whitespace().next().map(str::parse::<f64>) {
                Some(Ok(t)) => {
                    let rest = l.trim_start().split_once(char::is_whitespace).unwrap().1;
                    format!("{}\t{rest}\n", t + 10.0)
                }
                _ => format!("{l}\n"),
            },
        )
        .collect();
    std::fs::write(&later, shifted).unwrap();
    let err = run_inverse_dynamics(&request(realistic(), later))
        .err()
        .unwrap();
    assert!(
        err.message.contains("meet none of the trial's samples"),
        "{}",
        err.message
    );
    // A single swing has no trial clock to match.
    let csv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/thesis/trial02.csv");
    let mut r = InverseDynamicsRequest::new(ModelConfig::default(), csv);
    r.opensim_id = Some(subject("subject01_walk_ID.sto"));
    let err = run_inverse_dynamics(&r).err().unwrap();
    assert!(err.message.contains("is one swing"), "{}", err.message);
    std::fs::remove_dir_all(&dir).ok();
}
