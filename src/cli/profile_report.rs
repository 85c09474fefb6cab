//! The fallback part of `walkcycle diagnose --report DIR` when no built-in effect
//! explains the data: each fitted torque profile against swing time, with the joint's
//! inverse-dynamics remainder on the same axes (`hip-torque-profile.svg`,
//! `knee-torque-profile.svg`).

use super::report::{BASE, WITH, escape, plot_panels, series};
use crate::diagnose::profile::{ProfileFit, TorqueProfiles};
use crate::effects::profile::PENALISED_COEFFICIENTS;
use crate::inverse::reference::correlation;
use std::fmt::Write as _;
use std::path::Path;

/// Why the profile (the line) and the remainder (the dots) need not agree.
const LINE_AGAINST_DOTS: &str = "<p class=\"caption\"><b>Line and dots answer different \
     questions.</b> The line is the torque that, added to the baseline model and simulated \
     forward, reproduces the measured <em>angles</em> best; the penalty keeps it smooth and \
     small, the baseline's initial velocities are re-fitted with it (they absorb part of any \
     torque near toe-off), and the angles barely respond to short torque features, so the \
     line follows the slow part of the dots. The dots are computed the other way round: the \
     measured angles, low-passed at 6 Hz and differentiated twice, put into the baseline's \
     equations; accelerations amplify the measurement noise and the marker offsets, so the \
     dots scatter and can carry torques no motion of this model needs. Where they disagree, \
     trust the line for what explains the angles and the dots for where the model's \
     equations fail; the correlation and RMS difference above say how far they agree.</p>";

/// The profile (the line) against the remainder at its trusted samples (the dots):
/// correlation and RMS difference over the dots.
fn agreement_text(f: &ProfileFit) -> String {
    let (line, dots): (Vec<f64>, Vec<f64>) = f
        .torque_nm
        .iter()
        .zip(&f.remainder_nm)
        .zip(&f.trusted)
        .filter(|(_, ok)| **ok)
        .map(|((a, b), _)| (*a, *b))
        .unzip();
    if line.is_empty() {
        return "no trusted inverse-dynamics samples to compare with".into();
    }
    let difference: Vec<f64> = line.iter().zip(&dots).map(|(a, b)| a - b).collect();
    let r = correlation(&line, &dots).map_or("-".into(), |r| format!("{r:.2}"));
    format!(
        "line against dots over {} trusted samples: correlation {r}, RMS difference {:.2} N m \
         (dots' RMS {:.2} N m)",
        line.len(),
        crate::fit::rms(&difference),
        crate::fit::rms(&dots)
    )
}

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
        let _ = write!(
            body,
            "<img src=\"{name}\" alt=\"{}\"><p class=\"caption\">{}: {}</p>",
            escape(f.effect),
            f.effect,
            agreement_text(f)
        );
    }
    body += LINE_AGAINST_DOTS;
    Ok(body)
}
