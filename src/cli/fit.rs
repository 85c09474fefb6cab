//! `walkcycle fit` and `walkcycle shoot`.

use super::args::{CheckArgs, ErratumArgs, ModelArgs, triple};
use super::batch::{self, BatchArgs};
use crate::batch::BatchKind;
use crate::data::read_measurement_csv;
use crate::fit::shoot::{ShootSetup, shoot};
use crate::fit::{Estimate, FitReport, Method, Problem, Target, to_text_unit};
use crate::requests::{FitRequest, fit_document, run_fit as run_fit_request};
use clap::Args;
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    walkcycle fit --data data/thesis/trial02.csv                      # toe-off state only\n  \
    walkcycle fit --data data/thesis/trial02.csv --free b1,b2,b3 --json\n  \
    walkcycle fit --data data/thesis/trial05.csv --added-mass shank:1lb@ankle --free M3_frac\n  \
    walkcycle fit --data 'cohort/*.csv' --free b3 --out-dir fits/              # batch, in parallel\n  \
    walkcycle fit --data 'cohort/*.csv' --out-dir fits/ --shard 0/4            # one of 4 machines\n  \
    walkcycle fit --joint --trials data/thesis/trials.toml --free M2_frac,M3_frac,added_mass_scale\n  \
    walkcycle fit --joint --data data/c3d/Vicon_analysis.c3d --leg both --free M2_frac,M3_frac")]
pub struct FitArgs {
    #[command(flatten)]
    pub input: FitInput,
    /// Model parameters to fit besides the toe-off state, comma-separated (e.g. b3,M3_frac).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub free: Vec<String>,
    /// Hold the toe-off state at the first sample and its slope instead of fitting it.
    #[arg(long)]
    pub fix_initial_state: bool,
    /// Optimiser: `lm` (bounded Levenberg–Marquardt, default) or `simplex` (Nelder–Mead).
    #[arg(long, default_value = "lm", value_name = "METHOD")]
    pub method: String,
    /// Add physical effects and show the error before → after (comma-separated or
    /// repeated, e.g. --add segment_inertia,hip_pulse to reproduce a step of
    /// `walkcycle diagnose --stepwise`; built-in names as in `walkcycle diagnose`, or a
    /// user effect of the model file).
    #[arg(long = "add", value_name = "EFFECTS", value_delimiter = ',')]
    pub add: Vec<String>,
    /// One fit of all the swings given (every complete swing of a trial, the files of
    /// --data and --trials, or several trials together): the --free parameters (the
    /// subject's: M2_frac, M3_frac, b3, added_mass_scale, ...) shared by all swings,
    /// each swing with its own toe-off state, standard errors from all swings together
    /// (JSON schema walkcycle.fit_joint/1).
    #[arg(long)]
    pub joint: bool,
    /// Print the result as JSON (schema walkcycle.fit/1; with --joint
    /// walkcycle.fit_joint/1).
    #[arg(long)]
    pub json: bool,
    /// Write the residual time series (model − data, degrees) as CSV (`-`: standard
    /// output; the fit's own output then goes to standard error).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write SVG plots and an index.html into DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// What `fit` and `diagnose` read: the model, the measured swings, their checks.
#[derive(Args, Debug)]
pub struct FitInput {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub errata: ErratumArgs,
    /// Joint-angle CSV (time_s and theta/sigma/phi in _deg or _rad) or a whole trial
    /// (OpenSim .mot/.sto/.trc, C3D) whose swings run as a batch (see --leg, --swing,
    /// --grf). Several files or quoted glob patterns run as a batch (see --out-dir).
    #[arg(long, value_name = "FILE", num_args = 1.., required_unless_present = "trials")]
    pub data: Vec<String>,
    #[command(flatten)]
    pub batch: BatchArgs,
    #[command(flatten)]
    pub trial: super::swings::TrialArgs,
    #[command(flatten)]
    pub check: CheckArgs,
    /// A known added point mass: SEGMENT:MASS@POSITION[:LEG], e.g. shank:0.4536kg@ankle,
    /// shank:1lb@0.1, thigh:1lb@0.9. MASS in kg or lb; POSITION a fraction of the segment
    /// from its proximal joint, or ankle / knee / hip; LEG right (the swing leg, default) or left.
    #[arg(long = "added-mass", value_name = "SPEC")]
    pub added_mass: Vec<String>,
}

impl FitInput {
    /// Several files (or a glob) run as a batch.
    pub fn is_batch(&self) -> bool {
        self.batch.wanted(&self.data)
    }

    /// The request over these inputs: the one file's path, or none for a batch.
    pub fn request(&self) -> Result<FitRequest, String> {
        let data = if self.is_batch() {
            PathBuf::new()
        } else {
            PathBuf::from(&self.data[0])
        };
        let mut r = FitRequest::new(self.model.resolve_with_errata(&self.errata)?, data);
        r.added_mass = self.added_mass.clone();
        self.check.apply(&mut r)?;
        Ok(r)
    }

    /// The flags that say what data were read (`--data FILE`, the trial's flags, the
    /// model file, preset, parameters and added masses): what a suggested command
    /// must repeat to act on the same data with the same model.
    pub fn data_args(&self) -> String {
        let mut out: Vec<String> = Vec::new();
        let mut flag = |name: &str, value: &str| {
            out.push(name.to_string());
            out.push(shell_word(value));
        };
        for d in &self.data {
            flag("--data", d);
        }
        let t = &self.trial;
        let path = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
        for (name, value) in [
            ("--grf", path(&t.grf)),
            ("--events", t.events.clone()),
            ("--columns", t.columns.clone()),
            ("--markers", t.markers.clone()),
            ("--angles", t.angles.clone()),
            ("--swing", t.swing.clone()),
            ("--leg", (t.leg != "both").then(|| t.leg.clone())),
            ("--cycle-s", t.cycle_s.map(|v| v.to_string())),
            ("--cadence", t.cadence.map(|v| v.to_string())),
            ("--events-at", t.events_at.clone()),
            ("--events-file", path(&t.events_file)),
            ("--model", path(&self.model.model)),
            ("--preset", self.model.preset.clone()),
        ] {
            if let Some(v) = value {
                flag(name, &v);
            }
        }
        for (name, values) in [
            ("--param", &self.model.params),
            ("--added-mass", &self.added_mass),
        ] {
            for v in values {
                flag(name, v);
            }
        }
        out.join(" ")
    }

    /// A trial's swings as batch files, when the one input is a trial.
    pub fn trial_swings(
        &self,
    ) -> Result<Option<(Vec<crate::batch::BatchFile>, crate::data::TrialOptions)>, String> {
        super::swings::trial_files(&self.data, &self.trial)
    }
}

pub fn run_fit(a: &FitArgs) -> Result<i32, String> {
    let input = &a.input;
    let mut req = input.request()?;
    req.free = a.free.clone();
    req.fix_initial_state = a.fix_initial_state;
    req.method = Method::parse(&a.method).map_err(|e| format!("--method: {e}"))?;
    req.add = a.add.clone();
    if a.joint {
        return super::joint::run(a, req);
    }
    if let Some((files, options)) = input.trial_swings()? {
        batch::single_file_only("--out", a.out.is_some())?;
        batch::single_file_only("--report", a.report.is_some())?;
        req.trial = options;
        return batch::run_files(BatchKind::Fit, &req, &files, &input.batch, a.json, "swings");
    }
    if input.is_batch() {
        batch::single_file_only("--out", a.out.is_some())?;
        batch::single_file_only("--report", a.report.is_some())?;
        return batch::run(BatchKind::Fit, &req, &input.data, &input.batch, a.json);
    }
    let out = run_fit_request(&req).map_err(|e| e.flag_text())?;
    if let Some(dir) = &a.report {
        let (bp, br) = out
            .baseline
            .as_ref()
            .map_or((&out.problem, &out.report), |(p, r)| (p, r));
        super::report::write_fit(dir, (bp, br), (&out.problem, &out.report), &req.add, &[])?;
    }
    if let Some(path) = &a.out {
        super::write_out(path, &residual_csv(&out.report))?;
    }
    let mut text = String::new();
    if a.json {
        text = super::json_text(&fit_document(&req, &out))?;
    } else {
        if let Some((_, before)) = &out.baseline {
            let (b, x) = (&before.rms_deg_by_channel, &out.report.rms_deg_by_channel);
            let _ = writeln!(text, "adding {}:", req.add.join(", "));
            let _ = writeln!(
                text,
                "  RMS  {:.3} -> {:.3} deg",
                before.rms_deg, out.report.rms_deg
            );
            let _ = writeln!(
                text,
                "  theta {:.3} -> {:.3}, sigma {:.3} -> {:.3}, phi {:.3} -> {:.3} deg",
                b.theta, x.theta, b.sigma, x.sigma, b.phi, x.phi
            );
            let _ = writeln!(text, "  ΔBIC {:.1}\n", out.report.bic - before.bic);
        }
        text += &fit_text(&out.problem, &out.report);
    }
    super::print_report(a.out.as_deref(), &text);
    Ok(0)
}

pub fn residual_csv(rep: &FitReport) -> String {
    let mut s = String::from("t_s,theta_residual_deg,sigma_residual_deg,phi_residual_deg\n");
    for r in &rep.residuals {
        let _ = writeln!(s, "{},{},{},{}", r[0], r[1], r[2], r[3]);
    }
    s
}

pub fn fit_text(problem: &Problem, rep: &FitReport) -> String {
    let mut o = String::new();
    if let Some(l) = rep.thesis_errata.label() {
        let _ = writeln!(o, "physics: {l}");
    }
    let _ = writeln!(o, "data: {} ({} samples)", problem.data.path, rep.samples);
    let _ = writeln!(
        o,
        "RMS error: {:.3} deg (theta {:.3}, sigma {:.3}, phi {:.3})",
        rep.rms_deg,
        rep.rms_deg_by_channel.theta,
        rep.rms_deg_by_channel.sigma,
        rep.rms_deg_by_channel.phi
    );
    // Angles in degrees here; the JSON keeps SI and names the unit.
    let rows: Vec<(String, &Estimate)> = problem
        .free
        .iter()
        .enumerate()
        .map(|(i, f)| match f.target {
            Target::InitialAngle(_) | Target::InitialRate(_) => {
                (f.name.clone(), &rep.initial_state[&f.name])
            }
            _ => {
                let name = crate::fit::report_name(problem, i);
                let e = &rep.params[&name];
                (name, e)
            }
        })
        .collect();
    let width = rows.iter().map(|r| r.0.len()).max().unwrap_or(0).max(9);
    let _ = writeln!(
        o,
        "{:<width$} {:>14} {:>16}  unit",
        "parameter", "value", "std. error"
    );
    for (name, e) in rows {
        let (v, unit) = to_text_unit(e.value, e.unit);
        let flag = if e.implausible() { "  implausible" } else { "" };
        let _ = writeln!(
            o,
            "{name:<width$} {v:>14.6} {:>16}  {unit}{flag}",
            e.stderr_text(6)
        );
    }
    if let Some(t) = rep.knee_lock_t_s {
        let _ = writeln!(o, "fitted model: knee-lock at {t:.3} s");
    }
    if let Some(t) = rep.heel_strike_t_s {
        let _ = writeln!(o, "fitted model: heel strike at {t:.3} s");
    }
    let _ = writeln!(
        o,
        "iterations: {}, model evaluations: {}, converged: {}",
        rep.iterations, rep.evaluations, rep.converged
    );
    for w in &rep.warnings {
        let _ = writeln!(o, "warning: {w}");
    }
    o
}

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    walkcycle shoot --q0-deg 8.37,-16.99,-46.04 --target-deg -14.3,12.1,10.4 --swing-time-s 0.4\n  \
    walkcycle shoot --data data/thesis/trial02.csv")]
pub struct ShootArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub errata: ErratumArgs,
    /// Target configuration at T (θ,σ,φ in degrees).
    #[arg(
        long = "target-deg",
        value_name = "TH,SI,PH",
        allow_hyphen_values = true
    )]
    pub target_deg: Option<String>,
    /// Swing time T (s).
    #[arg(long = "swing-time-s", value_name = "T")]
    pub swing_time_s: Option<f64>,
    /// Take q0, the target and T from a data file's first and last rows.
    #[arg(long, value_name = "FILE")]
    pub data: Option<PathBuf>,
    /// Start guess for the toe-off velocities (degrees per second); picks the branch.
    #[arg(
        long = "guess-deg-s",
        value_name = "TH,SI,PH",
        allow_hyphen_values = true
    )]
    pub guess_deg_s: Option<String>,
    #[arg(long)]
    pub json: bool,
}

pub fn run_shoot(a: &ShootArgs) -> Result<(), String> {
    let cfg = a.model.resolve_with_errata(&a.errata)?;
    let (q0, target, t) = if let Some(path) = &a.data {
        if a.target_deg.is_some() || a.swing_time_s.is_some() {
            return Err(
                "--data sets the target and the swing time: drop --target-deg and --swing-time-s"
                    .into(),
            );
        }
        let m = read_measurement_csv(path).map_err(|e| e.to_string())?;
        let n = m.len() - 1;
        (
            [m.theta_rad[0], m.sigma_rad[0], m.phi_rad[0]],
            [m.theta_rad[n], m.sigma_rad[n], m.phi_rad[n]],
            m.time_s[n] - m.time_s[0],
        )
    } else {
        let target = a
            .target_deg
            .as_deref()
            .ok_or("give --target-deg and --swing-time-s, or --data")?;
        let t = a
            .swing_time_s
            .ok_or("give --swing-time-s with --target-deg")?;
        (
            cfg.gait.q0_rad,
            triple("--target-deg", target)?.map(f64::to_radians),
            t,
        )
    };
    let guess = a
        .guess_deg_s
        .as_deref()
        .map(|g| triple("--guess-deg-s", g))
        .transpose()?
        .map(|g| g.map(f64::to_radians));
    if cfg.bodies != Default::default() {
        return Err(
            "shoot takes the model file's [layout] stance leg but not bodies as data \
             (bodies, hip_mass_kg, kneeless): drop them for shooting"
                .into(),
        );
    }
    let setup = ShootSetup {
        params: cfg.params,
        layout: cfg.layout.clone(),
        options: cfg.options,
        q0_rad: q0,
        target_rad: target,
        swing_time_s: t,
        guess_rad_s: guess,
        max_iterations: 50,
        tolerance_rad: 1e-11,
    };
    let rep = shoot(&setup).map_err(|e| e.to_string())?;
    if a.json {
        let mut v = serde_json::to_value(&rep).map_err(|e| e.to_string())?;
        v["schema"] = json!("walkcycle.shoot/1");
        v["q0_rad"] = json!(q0);
        v["target_rad"] = json!(target);
        v["swing_time_s"] = json!(t);
        if !cfg.layout.errata.is_empty() {
            v["thesis_errata"] = json!(cfg.layout.errata);
        }
        super::print_json(&v)?;
    } else {
        if let Some(l) = cfg.layout.errata.label() {
            println!("physics: {l}");
        }
        let d = |v: [f64; 3]| v.map(|x| format!("{:.6}", x.to_degrees())).join(", ");
        println!("toe-off velocities q̇0 = ({}) deg/s", d(rep.qdot0_rad_s));
        println!(
            "q(T) = ({}) deg, target ({}) deg, T = {t} s",
            d(rep.q_end_rad),
            d(target)
        );
        println!(
            "residual {:.3e} rad after {} Newton iterations; branch: {}",
            rep.residual_rad, rep.iterations, rep.branch
        );
    }
    Ok(())
}

/// A word as a POSIX shell reads it: quoted when it holds anything but plain
/// characters of paths and numbers.
pub fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:@+%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
