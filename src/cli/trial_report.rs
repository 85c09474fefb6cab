//! `walkcycle diagnose --report DIR` on a whole trial: one page per swing, and a page
//! across the swings (`--swing N`: that swing's page only).

use super::report::{self, escape};
use crate::batch::{BatchFile, file_request};
use crate::requests::{FitRequest, run_diagnosis};
use std::fmt::Write as _;
use std::path::Path;

/// What the across-swing page lists of one swing.
struct SwingRow {
    number: usize,
    /// The diagnosis, or why the swing could not be diagnosed.
    outcome: Result<SwingOutcome, String>,
}

struct SwingOutcome {
    label: String,
    verdict: String,
    effect: Option<String>,
    baseline_rms_deg: f64,
    best: Option<(String, f64)>,
    warnings: Vec<String>,
}

/// Diagnose every swing of `files` (swings of one trial), write each one's page into
/// `DIR/swing-N/` and the across-swing page into `DIR/index.html`; with one swing its
/// page is `DIR/index.html`. A swing that fails is listed with its error, the others
/// still run. The text printed: one line per swing.
pub fn write(dir: &Path, template: &FitRequest, files: &[BatchFile]) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let single = files.len() == 1;
    let bar = super::progress::bar(files.len(), "swings");
    let mut rows = Vec::new();
    for f in files {
        let number = f.swing.unwrap_or(0);
        let req = file_request(template, f);
        let sub = if single {
            dir.to_path_buf()
        } else {
            dir.join(format!("swing-{number}"))
        };
        let outcome = run_diagnosis(&req, &|| {})
            .map_err(|e| e.flag_text())
            .and_then(|(base, d)| {
                let links: &[(&str, &str)] = if single {
                    &[]
                } else {
                    &[("../index.html", "all swings of the trial")]
                };
                report::write_diagnosis(&sub, &base, &d, links)?;
                Ok(SwingOutcome {
                    label: d.data.path.clone(),
                    verdict: d.verdict.status.to_string(),
                    effect: d.verdict.effect.clone(),
                    baseline_rms_deg: d.baseline.rms_deg,
                    best: d.candidates.first().map(|c| (c.effect.clone(), c.rms_deg)),
                    warnings: d.data.warnings.iter().map(ToString::to_string).collect(),
                })
            });
        bar.inc(1);
        rows.push(SwingRow { number, outcome });
    }
    bar.finish_and_clear();
    if !single {
        write_across(dir, template, &rows)?;
    }
    let mut text = String::new();
    for r in &rows {
        match &r.outcome {
            Ok(o) => {
                let _ = writeln!(
                    text,
                    "swing {}: {}, baseline RMS {:.3} deg{}",
                    r.number,
                    o.verdict,
                    o.baseline_rms_deg,
                    o.best.as_ref().map_or(String::new(), |(e, rms)| format!(
                        ", best candidate {e} {rms:.3} deg"
                    ))
                );
                for w in &o.warnings {
                    let _ = writeln!(text, "  warning: {w}");
                }
            }
            Err(e) => {
                let _ = writeln!(text, "swing {}: error: {e}", r.number);
            }
        }
    }
    let _ = writeln!(text, "report: {}", dir.join("index.html").display());
    Ok(text)
}

/// The page across the swings: one row per swing, linked to its page.
fn write_across(dir: &Path, template: &FitRequest, rows: &[SwingRow]) -> Result<(), String> {
    let trial = Path::new(&template.data)
        .file_name()
        .map_or(String::new(), |n| escape(&n.to_string_lossy()));
    let mut body = format!(
        "<p>trial: {trial}; one diagnosis per swing, each on its own page (swings numbered \
         from 1 as <code>walkcycle swings</code> numbers them)</p>\
         <table><tr><th>swing</th><th>verdict</th><th>effect</th><th>baseline RMS</th>\
         <th>best candidate</th><th>its RMS</th><th>warnings</th></tr>"
    );
    let mut baseline = Vec::new();
    for r in rows {
        match &r.outcome {
            Ok(o) => {
                baseline.push(o.baseline_rms_deg);
                let (best, best_rms) = o
                    .best
                    .as_ref()
                    .map_or(("-".to_string(), "-".to_string()), |(e, v)| {
                        (e.clone(), format!("{v:.3}°"))
                    });
                let _ = write!(
                    body,
                    "<tr><td><a href=\"swing-{n}/index.html\">{n}</a> <small>{}</small></td>\
                     <td>{}</td><td>{}</td><td>{:.3}°</td><td>{}</td><td>{best_rms}</td>\
                     <td style=\"text-align:left\">{}</td></tr>",
                    escape(o.label.rsplit_once(" swing ").map_or("", |(_, l)| l)),
                    o.verdict,
                    o.effect.as_deref().unwrap_or("-"),
                    o.baseline_rms_deg,
                    escape(&best),
                    escape(&o.warnings.join("; ")),
                    n = r.number,
                );
            }
            Err(e) => {
                let _ = write!(
                    body,
                    "<tr><td>{}</td><td colspan=\"6\" style=\"text-align:left\">not diagnosed: {}</td></tr>",
                    r.number,
                    escape(e)
                );
            }
        }
    }
    body += "</table>";
    if !baseline.is_empty() {
        let n = baseline.len() as f64;
        let mean = baseline.iter().sum::<f64>() / n;
        let sd =
            (baseline.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        let _ = write!(
            body,
            "<p>baseline RMS across {} swings: mean {mean:.3}°, sd {sd:.3}°, range {:.3}–{:.3}°</p>",
            baseline.len(),
            baseline.iter().fold(f64::INFINITY, |m, &v| m.min(v)),
            baseline.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v)),
        );
    }
    report::write_page(dir, "walkcycle: the swings of a trial", &body, &[])
}
