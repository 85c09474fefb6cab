//! `walkcycle inverse-dynamics`: the joint torques a measured swing implies.

use super::args::ModelArgs;
use super::swings::TrialArgs;
use crate::data::body_mass::BodyMassSource;
use crate::data::is_trial_path;
use crate::data::opensim::leg_name;
use crate::inverse::{JointSeries, SwingTorques};
use crate::model::walker::Leg;
use crate::requests::inverse::cutoff;
use crate::requests::{InverseDynamicsRequest, InverseSwing, run_inverse_dynamics};
use clap::Args;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    walkcycle inverse-dynamics --data data/thesis/trial02.csv\n  \
    walkcycle inverse-dynamics --data swing.csv --cutoff-hz 10 --json\n  \
    walkcycle inverse-dynamics --data swing.csv --out torques.csv --report id/\n  \
    walkcycle inverse-dynamics --data data/c3d/Vicon_analysis.c3d --preset realistic-segments\n  \
    walkcycle inverse-dynamics --data data/c3d/Vicon_analysis.c3d --preset realistic-segments --param L=0.862 --param L1_frac=0.482\n  \
    walkcycle inverse-dynamics --data walk_IK.mot --grf walk_grf.mot --leg l --swing 2\n  \
    walkcycle inverse-dynamics --data walk_IK.mot --grf walk_grf.mot --opensim-id walk_ID.sto --preset realistic-segments\n\n\
    Torques in N m, positive when they flex the joint (hip flexion = sigma - theta, knee \
    flexion = sigma - phi; the stance-ankle torque turns theta counter-clockwise), as the \
    C ABI's torque callback. torque = inertia + velocity + gravity is the net joint torque \
    the motion needs; the remainder is what the model's own viscosity (and, once the knee \
    has locked, the lock) does not supply. The model's knee locks where the measured knee \
    first straightens; unless the data then hold the knee straight to the end of the swing \
    (as on data the model made), the record is not cut there and the knee's torque after \
    the lock stays in the remainder. A C3D file's Plug-in Gait moments (internal, \
    extension positive, N m/kg) are compared with the net hip and knee torques after the \
    sign change, times the body mass (--body-mass-kg, else the file's, else the model's), as stored and low-passed by the angles' own \
    filter; an OpenSim inverse-dynamics result (--opensim-id) is compared as stored (its \
    knee_angle moment negated: knee_angle is negative in flexion). A trial's swing is filtered together with up to 1 s of the trial on each side, \
    so its ends need no padding. Scale the walker to the subject (the --param L=... \
    --param L1_frac=... that `walkcycle swings` prints for a trial from joint centres) before \
    comparing segments. See docs/inverse_dynamics.md.")]
pub struct InverseArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// A single-swing joint-angle CSV (time_s and theta/sigma/phi in _deg or _rad,
    /// toe-off to heel-strike, evenly sampled), or a whole trial (.c3d, .mot, .sto,
    /// .trc) whose complete swings are taken as `fit` and `diagnose` take them.
    #[arg(long, value_name = "SWING_OR_TRIAL")]
    pub data: PathBuf,
    #[command(flatten)]
    pub trial: TrialArgs,
    /// Cutoff of the zero-lag 2nd-order Butterworth low-pass (Hz); 0 differentiates
    /// the angles unfiltered (noise-free data only).
    #[arg(long = "cutoff-hz", default_value_t = crate::inverse::DEFAULT_CUTOFF_HZ, value_name = "F")]
    pub cutoff_hz: f64,
    /// The subject's body mass (kg, 10-300) that N m/kg divide by and Plug-in Gait's
    /// per-kilogram moments multiply by; default: the file's (a C3D file's
    /// PROCESSING:Bodymass), else the model's total mass (`--param total_mass_kg=...`).
    #[arg(long = "body-mass-kg", value_name = "KG")]
    pub body_mass_kg: Option<f64>,
    /// An OpenSim inverse-dynamics result of the same trial (the generalized forces
    /// `.sto` OpenSim's InverseDynamicsTool writes, N m): each swing's net hip and knee
    /// torques are compared with its `hip_flexion_*_moment` and `knee_angle_*_moment`
    /// (correlation and range ratio; the rows matched to the trial's samples by time).
    #[arg(long = "opensim-id", value_name = "ID.sto")]
    pub opensim_id: Option<PathBuf>,
    /// Known added point masses, as for `walkcycle fit`.
    #[arg(long = "added-mass", value_name = "SPEC")]
    pub added_mass: Vec<String>,
    /// Print exactly the JSON document (schema walkcycle.inverse_dynamics/1).
    #[arg(long)]
    pub json: bool,
    /// Write every torque and its parts per sample as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Write one torque plot per swing (torque and remainder against swing time) and an
    /// index.html into DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Take swings that break the plausibility rules of a human swing (as `fit`
    /// does: angle ranges, units, sampling, duration; docs/plausibility.md); every
    /// result then carries a warning saying what looked wrong. Without it such a swing
    /// is refused (a trial's other swings still run).
    #[arg(long)]
    pub accept_implausible: bool,
}

pub fn run(a: &InverseArgs) -> Result<(), String> {
    let mut req = InverseDynamicsRequest::new(a.model.resolve()?, a.data.clone());
    req.cutoff_hz = cutoff(a.cutoff_hz).map_err(|e| format!("--cutoff-hz {e}"))?;
    req.legs = a.trial.legs()?;
    if is_trial_path(&a.data) {
        req.trial = a.trial.options()?;
        req.swing = match a.trial.swing.as_deref() {
            None | Some("all") => None,
            Some(n) => Some(
                n.parse()
                    .map_err(|_| format!("--swing '{n}': expected a swing number or all"))?,
            ),
        };
    } else {
        // A single-swing CSV: --leg only names its leg.
        TrialArgs {
            leg: "both".into(),
            ..a.trial.clone()
        }
        .refuse_for_csv()?;
    }
    req.added_mass = a.added_mass.clone();
    req.opensim_id = a.opensim_id.clone();
    req.accept_implausible = a.accept_implausible;
    req.body_mass_kg = a.body_mass_kg;
    let (doc, swings) = run_inverse_dynamics(&req).map_err(|e| e.flag_text())?;
    if let Some(path) = &a.out {
        let torques: Vec<SwingTorques> = swings.iter().map(|s| s.torques.clone()).collect();
        std::fs::write(path, torques_csv(&torques))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    if let Some(dir) = &a.report {
        super::report::write_inverse_dynamics(dir, &swings)?;
    }
    if a.json {
        super::print_json(&doc)
    } else {
        print!("{}", summary(&swings, req.cutoff_hz));
        for r in doc["refused_swings"].as_array().into_iter().flatten() {
            println!(
                "swing {} refused: {}",
                r["number"],
                r["reason"].as_str().unwrap_or("")
            );
        }
        Ok(())
    }
}

/// The parts of a swing's torques, named as the CSV columns.
fn parts(s: &SwingTorques) -> [(&'static str, &JointSeries); 7] {
    [
        ("torque", &s.torque_nm),
        ("inertia", &s.inertia_nm),
        ("velocity", &s.velocity_nm),
        ("gravity", &s.gravity_nm),
        ("viscosity", &s.viscosity_nm),
        ("effects", &s.effects_nm),
        ("remainder", &s.remainder_nm),
    ]
}

const JOINTS: [&str; 3] = ["ankle", "hip", "knee"];

/// One row per sample: `leg,time_s,torque_ankle_nm,...,knee_lock_nm,remainder_knee_nm`.
pub fn torques_csv(swings: &[SwingTorques]) -> String {
    let mut o = String::from("leg,time_s");
    if let Some(s) = swings.first() {
        for (name, _) in parts(s) {
            for j in JOINTS {
                let _ = write!(o, ",{name}_{j}_nm");
            }
        }
    }
    o.push_str(",knee_lock_nm\n");
    for s in swings {
        let leg = if s.leg == Leg::Left { "left" } else { "right" };
        for k in 0..s.time_s.len() {
            let _ = write!(o, "{leg},{}", s.time_s[k]);
            for (_, series) in parts(s) {
                for j in 0..3 {
                    let _ = write!(o, ",{}", series.joint(j)[k]);
                }
            }
            let _ = writeln!(o, ",{}", s.knee_lock_nm[k]);
        }
    }
    o
}

/// What each joint's torque is, for the table.
fn joint_label(name: &str) -> &'static str {
    match name {
        "ankle" => "stance ankle*",
        "hip" => "swing hip",
        _ => "swing knee",
    }
}

fn summary(swings: &[InverseSwing], cutoff_hz: Option<f64>) -> String {
    let mut o = String::new();
    if let Some(body) = swings.first().map(|s| &s.body_mass) {
        let source = match &body.source {
            BodyMassSource::Given => "--body-mass-kg".to_string(),
            BodyMassSource::Model => format!("{}, with --body-mass-kg", body.source),
            _ => format!("{}; --body-mass-kg overrides it", body.source),
        };
        let _ = writeln!(
            o,
            "torques in N m and N m/kg of a body mass of {} kg ({source})",
            body.kg
        );
    }
    let filter = match cutoff_hz {
        Some(f) => format!("zero-lag 2nd-order Butterworth at {f} Hz"),
        None => "unfiltered".into(),
    };
    for swing in swings {
        let s = &swing.torques;
        let number = swing.number.map_or(String::new(), |n| format!("{n} "));
        let _ = writeln!(
            o,
            "swing {number}({}): {:.3}-{:.3} s, {} samples, {filter}; the model's knee locks {}",
            leg_name(s.leg),
            s.toe_off_s,
            s.heel_strike_s,
            s.time_s.len(),
            match (s.knee_lock_s, s.knee_lock_held) {
                (None, _) => "never".to_string(),
                (Some(t), true) => format!("at {t:.3} s (the data hold it)"),
                (Some(t), false) =>
                    format!("at {t:.3} s (the data do not hold it: computed through)"),
            }
        );
        let _ = writeln!(
            o,
            "{:<14} {:>14} {:>12} {:>14} {:>16}",
            "joint", "peak torque", "peak", "RMS torque", "RMS remainder"
        );
        for (j, name) in JOINTS.iter().enumerate() {
            let peak = s
                .torque_nm
                .joint(j)
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let _ = writeln!(
                o,
                "{:<14} {peak:>10.3} N m {:>7.3} N m/kg {:>10.3} N m {:>12.3} N m",
                joint_label(name),
                peak / swing.body_mass.kg,
                crate::fit::rms(s.torque_nm.joint(j)),
                crate::fit::rms(s.remainder_nm.joint(j))
            );
        }
        for w in &swing.warnings {
            let _ = writeln!(o, "warning: {w}");
        }
        let _ = writeln!(
            o,
            "* the whole body's moment about the stance ankle, held fixed on the floor by \
             the model: what turning the body over a straight stance leg needs, not a \
             measured ankle moment (the foot, the stance knee and the ground reaction \
             are not in the model)"
        );
        let figure = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.2}"));
        if let Some(r) = &swing.reference {
            for (name, g) in [("hip", &r.hip), ("knee", &r.knee)] {
                let same_band = g.filtered.map_or(String::new(), |f| {
                    format!(
                        "; at the angles' bandwidth {}, {}",
                        figure(f.correlation),
                        figure(f.amplitude_ratio)
                    )
                });
                let _ = writeln!(
                    o,
                    "Plug-in Gait {name}: correlation {}, amplitude ratio {}{same_band} ({} samples, body mass {} kg)",
                    figure(g.correlation),
                    figure(g.amplitude_ratio),
                    g.samples,
                    r.body_mass_kg
                );
            }
        }
        for c in swing.muscles.iter().flat_map(|m| &m.comparisons) {
            let _ = writeln!(
                o,
                "EMG {} ({}) against the active {} {} torque: r {:.2} at {:.0} ms (r at 0 ms {:.2})",
                c.channel,
                c.muscle,
                c.joint,
                c.direction,
                c.result.r,
                c.result.delay_s * 1000.0,
                c.result.r_at_zero_delay
            );
        }
        if let Some(r) = &swing.opensim {
            for (name, g) in [("hip", &r.hip), ("knee", &r.knee)] {
                let _ = writeln!(
                    o,
                    "OpenSim inverse dynamics {name}: correlation {}, amplitude ratio {} ({} samples)",
                    figure(g.correlation),
                    figure(g.amplitude_ratio),
                    g.samples
                );
            }
        }
    }
    o
}
