//! `walkcycle simulate`.

use super::args::{ErratumArgs, ModelArgs};
use crate::cycle::Snapshot;
use crate::requests::simulate::{SimulateRequest, SimulationSummary, run_simulation};
use clap::Args;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    walkcycle simulate                         # the built-in periodic walk, one step\n  \
    walkcycle simulate --steps 10              # ten heel strikes of it\n  \
    walkcycle simulate --gait thesis           # thesis chapter 5 example (heel strikes knee flexed)\n  \
    walkcycle simulate --model walker.toml     # the walker a model file builds ([layout] too)\n  \
    walkcycle simulate --impact-law thesis --out swing.csv --json\n  \
    walkcycle simulate --steps 6 --report walk/   # each leg over the walk")]
pub struct SimulateArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub errata: ErratumArgs,
    /// Number of heel strikes to simulate (1 = one swing, toe-off to heel-strike).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub steps: usize,
    /// Stop at this simulated time even if the steps are not done (s).
    #[arg(long = "t-end-s", default_value_t = 60.0, value_name = "T")]
    pub t_end_s: f64,
    /// Constant hip torque on the swing leg (N m, positive flexes the hip).
    #[arg(long = "tau-hip-nm", default_value_t = 0.0, allow_hyphen_values = true)]
    pub tau_hip_nm: f64,
    /// Constant knee torque on the swing leg (N m, positive flexes the knee).
    #[arg(
        long = "tau-knee-nm",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub tau_knee_nm: f64,
    /// Spacing of the trajectory samples written by --out (s).
    #[arg(long = "sample-dt-s", default_value_t = 1e-3, value_name = "DT")]
    pub sample_dt_s: f64,
    /// Write the trajectory as CSV to FILE (`-`: standard output; the summary then
    /// goes to standard error). Besides θ, σ, φ (which swap legs at each heel
    /// strike) it has left_/right_thigh_rad and _shank_rad, each physical leg's
    /// segments from the downward vertical.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON (schema walkcycle.simulation/1) instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write an HTML page to DIR (index.html, legs.svg): each physical leg's thigh,
    /// shank and knee flexion over the whole walk, knee-locks and heel strikes marked.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

pub fn run(a: &SimulateArgs) -> Result<(), String> {
    let mut req = SimulateRequest::new(a.model.resolve_with_errata(&a.errata)?);
    req.steps = a.steps;
    req.t_end_s = a.t_end_s;
    req.tau_hip_nm = a.tau_hip_nm;
    req.tau_knee_nm = a.tau_knee_nm;
    req.sample_dt_s = a.sample_dt_s;
    let out = run_simulation(&req).map_err(|e| e.flag_text())?;
    let mut csv = String::from(CSV_HEADER);
    let mut walk = Walk::default();
    for s in &out.samples {
        push_row(&mut csv, s);
        walk.push(s);
    }
    if let Some(dir) = &a.report {
        super::report::write_walk(dir, &walk.t_s, &walk.legs, &out.summary.events)?;
    }
    if let Some(path) = &a.out {
        super::write_out(path, &csv)?;
    }
    let text = if a.json {
        super::json_text(&out.summary)?
    } else {
        tables(&out.summary)
    };
    super::print_report(a.out.as_deref(), &text);
    Ok(())
}

const CSV_HEADER: &str = "t_s,phase,stance_leg,theta_rad,sigma_rad,phi_rad,theta_dot_rad_s,\
sigma_dot_rad_s,phi_dot_rad_s,energy_j,kinetic_j,potential_j,alpha_rad,hip_x_m,hip_y_m,\
heel_x_m,heel_y_m,toe_x_m,toe_y_m,left_thigh_rad,left_shank_rad,right_thigh_rad,right_shank_rad\n";

fn push_row(csv: &mut String, s: &Snapshot) {
    let _ = write!(
        csv,
        "{},{},{}",
        s.t_s,
        s.phase as u8,
        u8::from(s.stance_leg)
    );
    for v in s.q_rad.iter().chain(&s.qdot_rad_s) {
        let _ = write!(csv, ",{v}");
    }
    for v in [s.energy_j, s.kinetic_j, s.potential_j, s.alpha_rad] {
        let _ = write!(csv, ",{v}");
    }
    for v in s.hip_m.iter().chain(&s.heel_m).chain(&s.toe_m) {
        let _ = write!(csv, ",{v}");
    }
    for v in s.leg_segments_rad().iter().flatten() {
        let _ = write!(csv, ",{v}");
    }
    csv.push('\n');
}

/// The samples of the walk plot: time and each physical leg's thigh and shank.
#[derive(Default)]
struct Walk {
    t_s: Vec<f64>,
    legs: [[Vec<f64>; 2]; 2],
}

impl Walk {
    fn push(&mut self, s: &Snapshot) {
        self.t_s.push(s.t_s);
        for (leg, angles) in self.legs.iter_mut().zip(s.leg_segments_rad()) {
            for (series, v) in leg.iter_mut().zip(angles) {
                series.push(v);
            }
        }
    }
}

fn tables(s: &SimulationSummary) -> String {
    let mut o = String::new();
    if let Some(l) = s.thesis_errata.label() {
        let _ = writeln!(o, "physics: {l}");
    }
    let _ = writeln!(o, "impact law: {:?}", s.impact_law);
    for e in &s.effects {
        let values: Vec<String> = e
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {} {}", v.value, v.unit))
            .collect();
        let _ = writeln!(o, "effect {}: {}", e.effect, values.join(", "));
    }
    let _ = writeln!(
        o,
        "{:<12} {:>10} {:>14} {:>14} {:>11}",
        "event", "t [s]", "E before [J]", "E after [J]", "loss [J]"
    );
    for e in &s.events {
        let _ = writeln!(
            o,
            "{:<12} {:>10.6} {:>14.6} {:>14.6} {:>11.6}  {}",
            e.kind.name(),
            e.t_s,
            e.energy_before_j,
            e.energy_after_j,
            e.energy_before_j - e.energy_after_j,
            e.detail
        );
    }
    let _ = writeln!(
        o,
        "\n{:>4} {:>8} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10} {:>7}",
        "step",
        "T [s]",
        "SL [m]",
        "v [m/s]",
        "knee [J]",
        "heel [J]",
        "relab [J]",
        "visc [J]",
        "lost [J]",
        "muscle [J]",
        "CoT"
    );
    for st in &s.steps {
        let _ = writeln!(
            o,
            "{:>4} {:>8.4} {:>7.4} {:>7.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>10.4} {:>7.4}{}",
            st.index,
            st.duration_s,
            st.step_length_m,
            st.speed_m_s,
            st.knee_lock_loss_j,
            st.heel_strike_loss_j,
            st.layout_change_j,
            st.viscous_loss_j,
            st.energy_lost_j,
            st.muscle_work_j,
            st.cost_of_transport,
            if st.complete { "" } else { "  (partial)" }
        );
    }
    let _ = writeln!(o, "\nend: {}", s.end);
    for w in &s.warnings {
        let _ = writeln!(o, "warning: {w}");
    }
    o
}
