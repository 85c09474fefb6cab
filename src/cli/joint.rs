//! `walkcycle fit --joint`: one fit of many swings, the subject's parameters shared.

use std::fmt::Write as _;

use super::fit::FitArgs;
use super::swings::trial_files;
use crate::batch::{BatchFile, expand_inputs, trial_list};
use crate::fit::joint::JointReport;
use crate::fit::to_text_unit;
use crate::requests::FitRequest;
use crate::requests::joint::run_joint_fit;

pub fn run(a: &FitArgs, mut template: FitRequest) -> Result<i32, String> {
    for (flag, given) in [
        ("--out", a.out.is_some()),
        ("--report", a.report.is_some()),
        ("--out-dir", a.input.batch.out_dir.is_some()),
        ("--shard", a.input.batch.shard.is_some()),
    ] {
        if given {
            return Err(format!(
                "--joint fits all swings at once and does not take {flag}"
            ));
        }
    }
    let mut files: Vec<BatchFile> = Vec::new();
    let paths = if a.input.data.is_empty() {
        Vec::new()
    } else {
        expand_inputs(&a.input.data)?
    };
    for path in paths {
        match trial_files(&[path.display().to_string()], &a.input.trial)? {
            Some((swings, options)) => {
                template.trial = options;
                files.extend(swings);
            }
            None => files.push(BatchFile::plain(&path)),
        }
    }
    if let Some(list) = &a.input.batch.trials {
        files.extend(trial_list(list).map_err(|e| format!("--trials: {e}"))?);
    }
    let (report, doc) = run_joint_fit(&template, &files).map_err(|e| e.flag_text())?;
    if a.json {
        super::print_json(&doc)?;
    } else {
        print!("{}", text(&report, &files));
    }
    Ok(0)
}

/// The report as text, angles in degrees.
fn text(report: &JointReport, files: &[BatchFile]) -> String {
    let mut o = String::new();
    if let Some(l) = report.thesis_errata.label() {
        let _ = writeln!(o, "physics: {l}");
    }
    let _ = writeln!(
        o,
        "joint fit of {} swings ({} samples, {} free parameters), shared: {}",
        report.swings.len(),
        report.samples,
        report.free_count,
        report.shared_names.join(", ")
    );
    let _ = writeln!(
        o,
        "RMS error: {:.3} deg over all swings; BIC {:.1}",
        report.rms_deg, report.bic
    );
    let width = report
        .shared_names
        .iter()
        .map(String::len)
        .max()
        .unwrap_or(0)
        .max(16);
    let _ = writeln!(
        o,
        "{:<width$} {:>14} {:>16}  unit",
        "shared parameter", "value", "std. error"
    );
    for name in &report.shared_names {
        let e = &report.shared[name];
        let (v, unit) = to_text_unit(e.value, e.unit);
        let _ = writeln!(
            o,
            "{name:<width$} {v:>14.6} {:>16}  {unit}",
            e.stderr_text(6)
        );
    }
    if report.shared_names.len() > 1 {
        let _ = writeln!(o, "correlations of the shared parameters:");
        for (a, row) in report.shared_names.iter().zip(&report.shared_correlation) {
            let cells: Vec<String> = row.iter().map(|c| format!("{c:+.3}")).collect();
            let _ = writeln!(o, "  {a:<width$} {}", cells.join(" "));
        }
    }
    let names: Vec<String> = files.iter().map(BatchFile::name).collect();
    let data = names.iter().map(String::len).max().unwrap_or(0).max(4);
    let _ = writeln!(
        o,
        "swing  {:<data$} {:>7} {:>8} {:>10} {:>10} {:>10}",
        "data", "samples", "RMS deg", "theta0 deg", "sigma0 deg", "phi0 deg"
    );
    for (i, (s, name)) in report.swings.iter().zip(&names).enumerate() {
        let q = s.q0_rad.map(f64::to_degrees);
        let _ = writeln!(
            o,
            "{:>5}  {name:<data$} {:>7} {:>8.3} {:>10.2} {:>10.2} {:>10.2}",
            i + 1,
            s.samples,
            s.rms_deg,
            q[0],
            q[1],
            q[2]
        );
    }
    let _ = writeln!(
        o,
        "iterations: {}, model evaluations: {}, converged: {}",
        report.iterations, report.evaluations, report.converged
    );
    for w in &report.warnings {
        let _ = writeln!(o, "warning: {w}");
    }
    for (s, name) in report.swings.iter().zip(&names) {
        for w in &s.warnings {
            let _ = writeln!(o, "warning: {name}: {w}");
        }
    }
    o
}
