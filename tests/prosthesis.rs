//! Prosthesis design: the optimum reproduces the sound swing, heavier shanks cost the
//! hip more, and bad designs are refused with messages that say what is wrong.

use walkcycle::config::ModelConfig;
use walkcycle::model::Model;
use walkcycle::model::walker::Leg;
use walkcycle::prosthesis::design::swing_metrics;
use walkcycle::prosthesis::presets::preset_leg;
use walkcycle::requests::prosthesis::{ProsthesisRequest, run_prosthesis};

fn request(preset: &str, free: &[&str], grid: usize) -> ProsthesisRequest {
    let mut req = ProsthesisRequest::new(ModelConfig::default(), preset);
    req.free = free.iter().map(|s| s.to_string()).collect();
    req.grid_per_param = grid;
    req
}

#[test]
fn the_optimum_reproduces_the_sound_swing_time_and_peak_knee_flexion() {
    let req = request(
        "hale-1990-transfemoral",
        &["knee.flexion_damping_nms=0:2", "shank.mass_kg=0.5:5"],
        8,
    );
    let doc = run_prosthesis(&req, &|| {}).unwrap();
    assert!(doc.reached, "{}", doc.verdict);
    assert!(doc.best.swing_time_error.abs() <= 0.02);
    assert!(doc.best.peak_knee_flexion_error_deg.abs() <= 3.0);
    // The preset as it comes swings too fast and too little: the design matters.
    let preset = doc.preset.errors.unwrap();
    assert!(preset.swing_time_error < -0.05 && preset.peak_knee_flexion_error_deg < -3.0);
    assert!(doc.best.errors.cost < preset.cost);
    assert_eq!(doc.map.len(), 64);
    assert_eq!(doc.sensitivities.len(), 2);
    // More flexion damping holds the knee back: less peak flexion.
    let s = &doc.sensitivities[0];
    assert_eq!(s.param, "knee.flexion_damping_nms");
    assert!(s.peak_knee_flexion_deg_per_unit < 0.0);
    let json = serde_json::to_value(&doc).unwrap();
    assert_eq!(json["schema"], "walkcycle.prosthesis/1");
    assert!(json["best"]["swing_time_error"].is_f64());
    assert!(json["best"]["peak_knee_flexion_error_deg"].is_f64());
    assert!(json["walk"]["symmetry"]["step_time_asymmetry"].is_f64());
    println!(
        "best {:?}: swing time {:+.3} %, peak knee {:+.3} deg, hip work x{:.3}",
        doc.best.values,
        100.0 * doc.best.swing_time_error,
        doc.best.peak_knee_flexion_error_deg,
        doc.best.hip_work_ratio
    );
}

#[test]
fn a_heavier_prosthetic_shank_asks_more_hip_work_as_hale_found() {
    let cfg = ModelConfig::default();
    let hip_work = |mass_kg: f64| {
        let mut model: Model = cfg.model();
        let mut leg = preset_leg("hale-1990-transfemoral").unwrap();
        leg.shank.as_mut().unwrap().mass_kg = mass_kg;
        *model.bodies.per_leg.get_mut(Leg::Right) = leg;
        swing_metrics(&model, &cfg.gait, &cfg.options)
            .unwrap()
            .hip_work_j
    };
    // Hale (1990): 1.33 kg unloaded, 75 % and 100 % of the sound shank (up to 3.37 kg).
    let masses = [1.33, 2.35, 2.86, 3.37];
    let work: Vec<f64> = masses.iter().map(|&m| hip_work(m)).collect();
    for w in work.windows(2) {
        assert!(w[1] > w[0], "hip work must grow with shank mass: {work:?}");
    }
    let rise = work[3] / work[0] - 1.0;
    println!(
        "hip work {work:?} J: +{:.1} % from 1.33 to 3.37 kg (Hale: +71.3 %)",
        100.0 * rise
    );
    // The same direction as Hale's, smaller: the walker's hip only launches the leg.
    assert!(rise > 0.15 && rise < 0.713, "rise {rise}");
}

#[test]
fn bad_designs_get_clear_messages() {
    let err = |free: &[&str]| {
        run_prosthesis(&request("hale-1990-transfemoral", free, 3), &|| {})
            .unwrap_err()
            .flag_text()
    };
    let e = err(&["shank.mass_kg=1:80"]);
    assert!(
        e.contains("heavier than the whole body") && e.contains("M_T = 70"),
        "{e}"
    );
    let e = err(&["knee.flexion_damping_nms=-1:5"]);
    assert!(
        e.starts_with("--free:") && e.contains("lower bound -1 is out of range: allowed [0, 1000]"),
        "{e}"
    );
    let e = err(&["knee.stiffness"]);
    assert!(
        e.contains("unknown design parameter 'knee.stiffness'") && e.contains("shank.mass_kg"),
        "{e}"
    );
    let e = run_prosthesis(&request("peg-leg", &["shank.mass_kg"], 3), &|| {})
        .unwrap_err()
        .flag_text();
    assert!(e.contains("unknown prosthesis 'peg-leg'"), "{e}");
    // Damping alone cannot make the light shank swing like the sound one.
    let doc = run_prosthesis(
        &request(
            "hale-1990-transfemoral",
            &["knee.extension_damping_nms=0:10"],
            6,
        ),
        &|| {},
    )
    .unwrap();
    assert!(!doc.reached);
    assert!(
        doc.verdict.contains("cannot reach") && doc.verdict.contains("swing time error"),
        "{}",
        doc.verdict
    );
    assert!(
        doc.best.swing_time_error.abs() > 0.02 || doc.best.peak_knee_flexion_error_deg.abs() > 3.0
    );
}
