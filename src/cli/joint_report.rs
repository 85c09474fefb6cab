//! The subject-level page of `walkcycle diagnose --stepwise --joint --report DIR`:
//! per leg, the error of every swing after each step against the floor (active
//! torques marked apart from physical effects), the path with per-swing RMS, and on
//! how many swings each effect of the final model lowers the error.

use super::report::{escape, write_page};
use crate::diagnose::joint::LegPath;
use crate::effects::EffectClass;
use crate::requests::JointDiagnosis;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Colours of the swings' lines.
const SWING_COLORS: [RGBColor; 5] = [
    RGBColor(200, 60, 40),
    RGBColor(30, 100, 200),
    RGBColor(40, 150, 60),
    RGBColor(150, 60, 170),
    RGBColor(230, 140, 20),
];

/// A swing's label without the directories (a page must not carry them).
fn short(label: &str) -> String {
    Path::new(label)
        .file_name()
        .map_or(label.into(), |n| n.to_string_lossy().into_owned())
}

/// A step's label: active torques marked apart from physical effects.
fn step_label(effect: &str, class: EffectClass) -> String {
    match class {
        EffectClass::Active => format!("+ {effect} (active)"),
        _ => format!("+ {effect}"),
    }
}

/// The leg's "error falls" chart: each swing's RMS and the pooled one after every step.
fn chart(path: &Path, leg: &LegPath) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| format!("plot {}: {x}", path.display());
    let mut labels = vec!["baseline".to_string()];
    let mut pooled = vec![leg.baseline_rms_deg];
    let mut swings = vec![leg.baseline_swing_rms_deg.clone()];
    for st in &leg.path {
        labels.push(step_label(&st.effect, st.class));
        pooled.push(st.rms_deg_after);
        swings.push(st.swing_rms_deg_after.clone());
    }
    let top = swings
        .iter()
        .flatten()
        .chain(&pooled)
        .fold(leg.floor_deg, |a, &b| a.max(b))
        * 1.1;
    let n = labels.len();
    let root = SVGBackend::new(path, (900, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut c = ChartBuilder::on(&root)
        .caption(
            format!("{} leg: RMS of each swing after each step", leg.leg),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.3..(n as f64 - 0.7), 0.0..top)
        .map_err(|x| e(&x))?;
    c.configure_mesh()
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
    let mut lines: Vec<(String, RGBColor, u32, Vec<f64>)> = (0..leg.swings.len())
        .map(|s| {
            (
                format!("swing {}", s + 1),
                SWING_COLORS[s % SWING_COLORS.len()],
                2,
                swings.iter().map(|v| v[s]).collect(),
            )
        })
        .collect();
    lines.push(("all swings".into(), BLACK, 3, pooled));
    for (label, color, width, values) in lines {
        let pts: Vec<(f64, f64)> = values
            .iter()
            .enumerate()
            .map(|(i, v)| (i as f64, *v))
            .collect();
        c.draw_series(LineSeries::new(pts.clone(), color.stroke_width(width)))
            .map_err(|x| e(&x))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
            });
        c.draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled())))
            .map_err(|x| e(&x))?;
    }
    let grey = RGBColor(120, 120, 120);
    c.draw_series(LineSeries::new(
        [(-0.3, leg.floor_deg), (n as f64 - 0.7, leg.floor_deg)],
        grey.stroke_width(1),
    ))
    .map_err(|x| e(&x))?
    .label(format!("floor {:.2}°", leg.floor_deg))
    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], grey));
    c.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

/// One leg's section of the page.
fn leg_html(dir: &Path, leg: &LegPath) -> Result<String, String> {
    let svg = format!("joint_{}.svg", leg.leg);
    chart(&dir.join(&svg), leg)?;
    let mut b = format!(
        "<h2>{} leg: {} swings</h2><p>{}</p><ol>",
        escape(&leg.leg),
        leg.swings.len(),
        escape(&leg.conclusion)
    );
    for s in &leg.swings {
        let _ = write!(
            b,
            "<li>{} ({} samples, floor {:.2}°)</li>",
            escape(&short(&s.data)),
            s.samples,
            s.floor_deg
        );
    }
    b += "</ol><table><tr><th>step</th><th>effect</th><th>all swings</th>";
    for i in 1..=leg.swings.len() {
        let _ = write!(b, "<th>swing {i}</th>");
    }
    b += "<th>ΔBIC</th><th>helps</th></tr>";
    let cells = |v: &[f64]| -> String { v.iter().map(|x| format!("<td>{x:.3}°</td>")).collect() };
    let _ = write!(
        b,
        "<tr><td></td><td>baseline</td><td>{:.3}°</td>{}<td></td><td></td></tr>",
        leg.baseline_rms_deg,
        cells(&leg.baseline_swing_rms_deg)
    );
    for (i, st) in leg.path.iter().enumerate() {
        let mut name = format!("{} <em>{}</em>", escape(&st.effect), st.class);
        for p in &st.passed_over {
            name += &format!("<br>passed over: {}", escape(&p.to_string()));
        }
        let _ = write!(
            b,
            "<tr><td>{}</td><td>{name}</td><td>{:.3}°</td>{}<td>{:.1}</td><td>{}/{}</td></tr>",
            i + 1,
            st.rms_deg_after,
            cells(&st.swing_rms_deg_after),
            st.delta_bic,
            st.swings_helped,
            leg.swings.len()
        );
    }
    b += "</table><h3>Fitted</h3><ul>";
    for (effect, ps) in &leg.final_params {
        let list: Vec<String> = ps.iter().map(|(k, e)| e.text(k, 4)).collect();
        let _ = write!(
            b,
            "<li>{}: {}</li>",
            escape(effect),
            escape(&list.join(", "))
        );
    }
    b += "</ul><h3>Consistency</h3><table><tr><th>without</th><th>RMS</th><th>ΔBIC</th><th>helps</th><th>needed</th></tr>";
    for c in &leg.consistency {
        let _ = write!(
            b,
            "<tr><td>{}</td><td>{:.3}°</td><td>{:+.1}</td><td>{}/{}</td><td>{}</td></tr>",
            escape(&c.effect),
            c.rms_deg_without,
            c.delta_bic_without,
            c.swings_helped,
            c.swings,
            match (c.needed, c.dropped) {
                (true, _) => "yes",
                (false, true) => "no: dropped",
                (false, false) => "no",
            }
        );
    }
    let _ = write!(
        b,
        "</table><img src=\"{svg}\" alt=\"{} leg: RMS of each swing after each step\">",
        escape(&leg.leg)
    );
    Ok(b)
}

/// The subject-level page and its charts into `dir`.
pub fn write(dir: &Path, d: &JointDiagnosis) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut body = String::from(
        "<p>One story per leg: the swings of a leg share the passive and measurement \
         effects and an active torque's timing; each keeps its toe-off state and the \
         torque's size. A step is taken when it lowers the joint BIC by more than 10; \
         \"helps\" counts the swings whose error it lowers.</p>",
    );
    for s in &d.skipped_swings {
        let _ = write!(
            body,
            "<p><b>skipped</b> {}: {}</p>",
            escape(&short(&s.data)),
            escape(&s.error)
        );
    }
    for leg in &d.legs {
        body += &leg_html(dir, leg)?;
    }
    write_page(dir, "walkcycle joint diagnosis", &body, &[])
}
