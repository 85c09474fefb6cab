//! The stepwise part of `walkcycle diagnose --stepwise --report DIR`: the "error
//! falls" chart (RMS after each step, overall and per channel, against the floor),
//! the residuals after each step, and stick figures of the walker against the
//! measured segments at a few instants of the swing.

use super::report::{BASE, Series, escape, plot, residual_series};
use crate::diagnose::Diagnosis;
use crate::diagnose::stepwise::Stepwise;
use crate::fit::{ByChannel, Problem};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Colours of the steps after the baseline's.
const STEP_COLORS: [RGBColor; 4] = [
    RGBColor(30, 100, 200),
    RGBColor(40, 150, 60),
    RGBColor(150, 60, 170),
    RGBColor(230, 140, 20),
];

fn error_falls(path: &Path, d: &Diagnosis, s: &Stepwise) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| format!("plot {}: {x}", path.display());
    let mut rows: Vec<(String, f64, ByChannel)> = vec![(
        "baseline".into(),
        d.baseline_fit.rms_deg,
        d.baseline_fit.rms_deg_by_channel,
    )];
    for st in &s.path {
        // Active torques marked apart from physical effects.
        let mark = if st.class == crate::effects::EffectClass::Active {
            " (active)"
        } else {
            ""
        };
        rows.push((
            format!("+ {}{mark}", st.effect),
            st.rms_deg_after,
            st.rms_deg_by_channel_after,
        ));
    }
    let top = rows
        .iter()
        .flat_map(|r| [r.1, r.2.theta, r.2.sigma, r.2.phi])
        .fold(d.floor_deg, f64::max)
        * 1.1;
    let root = SVGBackend::new(path, (900, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = rows.len();
    let mut chart = ChartBuilder::on(&root)
        .caption("error falls: RMS after each step", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.3..(n as f64 - 0.7), 0.0..top)
        .map_err(|x| e(&x))?;
    let labels: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("RMS [deg]")
        .draw()
        .map_err(|x| e(&x))?;
    let lines: [(&str, RGBColor, fn(&(String, f64, ByChannel)) -> f64); 4] = [
        ("all channels", BLACK, |r| r.1),
        ("theta", RGBColor(200, 60, 40), |r| r.2.theta),
        ("sigma", RGBColor(30, 100, 200), |r| r.2.sigma),
        ("phi", RGBColor(40, 150, 60), |r| r.2.phi),
    ];
    for (label, color, get) in lines {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| (i as f64, get(r)))
            .collect();
        let width = if label == "all channels" { 3 } else { 2 };
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(width)))
            .map_err(|x| e(&x))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled())))
            .map_err(|x| e(&x))?;
    }
    let floor = d.floor_deg;
    chart
        .draw_series(LineSeries::new(
            [(-0.3, floor), (n as f64 - 0.7, floor)],
            RGBColor(120, 120, 120).stroke_width(1),
        ))
        .map_err(|x| e(&x))?
        .label(format!("floor {floor:.2}°"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RGBColor(120, 120, 120)));
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

/// The stepwise figures into `dir` and their part of the page.
pub fn write(dir: &Path, base: &Problem, d: &Diagnosis, s: &Stepwise) -> Result<String, String> {
    error_falls(&dir.join("error_falls.svg"), d, s)?;
    let mut resid: Vec<Series> = vec![residual_series(
        &d.baseline_fit,
        format!("baseline (RMS {:.2}°)", d.baseline.rms_deg),
        BASE,
    )];
    for (i, st) in s.path.iter().enumerate() {
        resid.push(residual_series(
            &st.fit,
            format!("+ {} (RMS {:.2}°)", st.effect, st.rms_deg_after),
            STEP_COLORS[i % STEP_COLORS.len()],
        ));
    }
    plot(
        &dir.join("residuals_steps.svg"),
        "residuals (model − data) after each step",
        "residual [deg]",
        &resid,
        &[],
        &[],
    )?;
    let (fp, fr, label) = if s.final_effects.is_empty() {
        (base, &d.baseline_fit, "baseline".to_string())
    } else {
        (
            &s.final_problem,
            &s.final_fit,
            format!("with {}", s.final_effects.join(" + ")),
        )
    };
    super::stick_report::write(&dir.join("stick_figures.svg"), fp, fr, &label)?;
    let mut body = format!(
        "<h2>Stepwise path</h2><p>{}</p><table><tr><th>step</th><th>effect</th><th>RMS before → after</th>\
         <th>θ</th><th>σ</th><th>φ</th><th>ΔBIC</th><th>fitted</th></tr>",
        escape(&s.conclusion)
    );
    for (i, st) in s.path.iter().enumerate() {
        let (b, a) = (&st.rms_deg_by_channel_before, &st.rms_deg_by_channel_after);
        let fitted: Vec<String> = st
            .params
            .iter()
            .flat_map(|(effect, ps)| {
                ps.iter().map(move |(k, e)| {
                    format!(
                        "{effect}.{k} = {:.4}{} {}",
                        e.value,
                        e.stderr.map_or(" (n.i.)".into(), |s| format!(" ± {s:.4}")),
                        e.unit
                    )
                })
            })
            .chain(st.moved.iter().filter(|m| m.collapsed).map(|m| {
                format!(
                    "{}.{} collapsed {:.4} → {:.4}: a stand-in",
                    m.effect, m.param, m.before, m.after
                )
            }))
            .collect();
        let _ = write!(
            body,
            "<tr><td>{}</td><td>{}</td><td>{:.3}° → {:.3}°</td><td>{:.3} → {:.3}</td><td>{:.3} → {:.3}</td>\
             <td>{:.3} → {:.3}</td><td>{:.1}</td><td>{}</td></tr>",
            i + 1,
            {
                let name = match &st.replaces {
                    Some(old) => format!("{} (for {old})", st.effect),
                    None => st.effect.clone(),
                };
                let mut cell = format!("{} <em>{}</em>", escape(&name), st.class);
                if let Some(r) = &st.resembles {
                    cell += &format!("<br>{}", escape(&r.message));
                }
                for p in &st.passed_over {
                    cell += &format!("<br>passed over: {}", escape(&p.to_string()));
                }
                cell
            },
            st.rms_deg_before,
            st.rms_deg_after,
            b.theta,
            a.theta,
            b.sigma,
            a.sigma,
            b.phi,
            a.phi,
            st.delta_bic,
            escape(&fitted.join("; "))
        );
    }
    body += "</table><h3>Backward check</h3><table><tr><th>without</th><th>RMS</th><th>ΔBIC</th><th>needed</th></tr>";
    for b in &s.backward {
        let _ = write!(
            body,
            "<tr><td>{}</td><td>{:.3}°</td><td>{:+.1}</td><td>{}</td></tr>",
            b.effect,
            b.rms_deg_without,
            b.delta_bic_without,
            match (b.needed, b.dropped) {
                (true, _) => "yes",
                (false, true) => "no: dropped",
                (false, false) => "no",
            }
        );
    }
    body += "</table><img src=\"error_falls.svg\"><img src=\"residuals_steps.svg\"><img src=\"stick_figures.svg\">";
    body += &format!(
        "<p class=\"caption\">{}</p>",
        super::stick_report::STICK_CAPTION
    );
    Ok(body)
}
