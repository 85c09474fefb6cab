//! A batch summed up across its rows (the swings of a trial, or the files of a cohort):
//! which effect was found in how many rows, and each fitted value's mean and spread.

use super::BatchTable;
use crate::fit::to_text_unit;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One fitted value across the rows that have it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    /// Rows with the value.
    pub rows: usize,
    pub mean: f64,
    /// Sample standard deviation across rows (None with one row).
    pub sd: Option<f64>,
    pub min: f64,
    pub max: f64,
    pub unit: String,
}

/// What a batch's rows have in common.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Across {
    pub rows: usize,
    pub failed: usize,
    /// Verdict (`diagnose`: the status; `fit`: converged or not) → rows.
    pub verdicts: BTreeMap<String, usize>,
    /// The effect a row names (`none` where it names none) → rows.
    pub effects: BTreeMap<String, usize>,
    /// `diagnose`: the candidate of lowest BIC, whatever the verdict → rows.
    pub closest: BTreeMap<String, usize>,
    pub fitted: BTreeMap<String, Spread>,
}

/// Sum a batch up across its rows.
pub fn across(t: &BatchTable) -> Across {
    let mut verdicts = BTreeMap::new();
    let mut effects = BTreeMap::new();
    let mut closest = BTreeMap::new();
    let mut values: BTreeMap<String, (Vec<f64>, String)> = BTreeMap::new();
    for s in t.rows.iter().filter_map(|r| r.summary.as_ref()) {
        *verdicts.entry(s.verdict.name().to_string()).or_insert(0) += 1;
        let effect = s.effect.clone().unwrap_or_else(|| "none".into());
        *effects.entry(effect).or_insert(0) += 1;
        if let Some(b) = &s.best_candidate {
            *closest.entry(b.clone()).or_insert(0) += 1;
        }
        for (k, v) in &s.fitted {
            let e = values
                .entry(k.clone())
                .or_insert_with(|| (Vec::new(), v.unit.clone()));
            e.0.push(v.value);
        }
    }
    let fitted = values
        .into_iter()
        .map(|(k, (v, unit))| {
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let sd = (v.len() > 1)
                .then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
            let (min, max) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                });
            (
                k,
                Spread {
                    rows: v.len(),
                    mean,
                    sd,
                    min,
                    max,
                    unit,
                },
            )
        })
        .collect();
    Across {
        rows: t.rows.len(),
        failed: t.failures(),
        verdicts,
        effects,
        closest,
        fitted,
    }
}

/// The summary as text: verdict and effect counts, one line per fitted value (angles
/// in degrees and deg/s, as all text output; the JSON keeps SI).
pub fn across_text(a: &Across, what: &str) -> String {
    let count = |m: &BTreeMap<String, usize>| {
        m.iter()
            .map(|(k, n)| format!("{k} in {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut o = format!(
        "\nacross {} {what} ({} failed): verdicts {}; effects {}\n",
        a.rows,
        a.failed,
        count(&a.verdicts),
        count(&a.effects)
    );
    if !a.closest.is_empty() {
        let _ = writeln!(o, "closest candidate: {}", count(&a.closest));
    }
    let _ = writeln!(
        o,
        "{:<16} {:>5} {:>13} {:>12} {:>13} {:>13}  unit",
        "fitted", "rows", "mean", "sd", "min", "max"
    );
    for (k, s) in &a.fitted {
        // Every value scales alike: the unit's factor, read off one.
        let (scale, unit) = to_text_unit(1.0, &s.unit);
        let sd =
            s.sd.map_or("-".to_string(), |v| format!("{:.4e}", v * scale));
        let _ = writeln!(
            o,
            "{k:<16} {:>5} {:>13.6} {sd:>12} {:>13.6} {:>13.6}  {unit}",
            s.rows,
            s.mean * scale,
            s.min * scale,
            s.max * scale,
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_gives_angles_in_degrees_and_the_json_keeps_radians() {
        let spread = |mean: f64, unit: &str| Spread {
            rows: 2,
            mean,
            sd: Some(0.5 * mean),
            min: 0.5 * mean,
            max: 1.5 * mean,
            unit: unit.into(),
        };
        let a = Across {
            rows: 2,
            failed: 0,
            verdicts: BTreeMap::new(),
            effects: BTreeMap::new(),
            closest: BTreeMap::new(),
            fitted: BTreeMap::from([
                ("offset_phi".to_string(), spread(0.1, "rad")),
                ("thetadot0".to_string(), spread(-2.0, "rad/s")),
                ("knee_viscosity".to_string(), spread(0.8, "N m s/rad")),
            ]),
        };
        let text = across_text(&a, "swings");
        let line = |name: &str| text.lines().find(|l| l.starts_with(name)).unwrap();
        let offset = line("offset_phi");
        assert!(offset.ends_with(" deg"), "{offset}");
        // 0.1 rad = 5.729578 deg; its sd 2.8648 deg.
        assert!(
            offset.contains("5.729578") && offset.contains("2.8648e0"),
            "{offset}"
        );
        let rate = line("thetadot0");
        assert!(
            rate.ends_with(" deg/s") && rate.contains("-114.591559"),
            "{rate}"
        );
        // Units that are not angles stay as they are.
        assert!(line("knee_viscosity").ends_with("N m s/rad"));
        // The JSON stays SI.
        let json = serde_json::to_value(&a).unwrap();
        assert_eq!(json["fitted"]["offset_phi"]["unit"], "rad");
        assert_eq!(json["fitted"]["offset_phi"]["mean"], 0.1);
    }
}
