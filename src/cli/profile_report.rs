//! The fallback part of `walkcycle diagnose --report DIR` when no built-in effect
//! explains the data: each fitted torque profile against swing time, with the joint's
//! inverse-dynamics remainder on the same axes (`hip-torque-profile.svg`,
//! `knee-torque-profile.svg`).

use super::report::{BASE, WITH, escape, plot_panels, series};
use crate::diagnose::profile::TorqueProfiles;
use crate::effects::profile::PENALISED_COEFFICIENTS;
use std::fmt::Write as _;
use std::path::Path;

pub(super) fn write(dir: &Path, p: &TorqueProfiles) -> Result<String, String> {
    let mut body = format!(
        "<h2>The torque the data ask for</h2><p>No built-in effect explains the data: a smooth \
         torque profile over swing time (a B-spline of {PENALISED_COEFFICIENTS} coefficients, its \
         knots at equal steps of the joint's measured travel, with a roughness and size \
         penalty, the weight with the lowest BIC) fitted by forward simulation on top of the baseline, per joint; dots: the joint's inverse-dynamics remainder (6 Hz, positive flexes) where the \
         filter's end effects and the knee-lock leave it alone.</p>\
         <table><tr><th>profile</th><th>penalty weight</th><th>effective parameters</th>\
         <th>RMS</th><th>ΔBIC</th></tr>",
    );
    for f in &p.fits {
        let _ = write!(
            body,
            "<tr><td>{}</td><td>{} deg/(N m)</td><td>{:.1}</td><td>{:.3}°</td><td>{:.1}</td></tr>",
            f.effect, f.penalty_weight, f.effective_params, f.rms_deg, f.delta_bic
        );
    }
    for f in &p.failed {
        let _ = write!(
            body,
            "<tr><td>{}</td><td colspan=\"4\">not fitted: {}</td></tr>",
            escape(&f.effect),
            escape(&f.error)
        );
    }
    body += "</table>";
    for f in &p.fits {
        let trusted: Vec<(f64, f64)> = f
            .time_s
            .iter()
            .zip(&f.remainder_nm)
            .zip(&f.trusted)
            .filter(|(_, ok)| **ok)
            .map(|((t, r), _)| (*t, *r))
            .collect();
        let (tt, tr): (Vec<f64>, Vec<f64>) = trusted.into_iter().unzip();
        let all = [
            series(
                format!("{} (penalty weight {})", f.effect, f.penalty_weight),
                WITH,
                &f.time_s,
                [&f.torque_nm; 3],
                false,
                false,
            ),
            series(
                "inverse-dynamics remainder".into(),
                BASE,
                &tt,
                [&tr; 3],
                false,
                true,
            ),
        ];
        let name = format!("{}.svg", f.effect.replace('_', "-"));
        plot_panels(
            &dir.join(&name),
            "torque profile and inverse-dynamics remainder (positive flexes)",
            "torque [N m]",
            &[f.effect],
            &all,
            &[],
            &[],
        )?;
        let _ = write!(body, "<img src=\"{name}\" alt=\"{}\">", escape(f.effect));
    }
    Ok(body)
}
