//! Which fitted candidates may be a diagnosis's answer. A candidate whose fitted
//! value lies at a bound of the search (the data push it further than the search
//! allows) or outside the range a human body makes plausible says that the effect
//! would have to be impossible: it stays in the candidate table, marked with what it
//! would need, but it is never chosen, neither by the single-step verdict nor as a
//! step of the stepwise path.

use crate::fit::{FitReport, Problem, Target, near_bound, to_text_unit};

/// Why a fitted candidate cannot be chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum Ineligible {
    /// A parameter sits on a bound of the search other than its off value.
    AtBound {
        effect: String,
        /// The parameter's name when the effect has several free ones.
        param: Option<String>,
        value: f64,
        unit: &'static str,
        plausible: [f64; 2],
    },
    /// A parameter lies outside its plausible range (inside the bounds).
    Implausible {
        effect: String,
        param: Option<String>,
        value: f64,
        unit: &'static str,
        plausible: [f64; 2],
    },
}

/// A number as the messages print it: up to four significant digits, no trailing
/// zeros.
fn short(v: f64) -> String {
    let s = if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.3e}")
    } else {
        let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if s == "-0" { "0".into() } else { s }
}

impl Ineligible {
    /// The effect the reason is about.
    pub fn effect(&self) -> &str {
        match self {
            Self::AtBound { effect, .. } | Self::Implausible { effect, .. } => effect,
        }
    }
}

impl std::fmt::Display for Ineligible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (Self::AtBound {
            effect,
            param,
            value,
            unit,
            plausible,
        }
        | Self::Implausible {
            effect,
            param,
            value,
            unit,
            plausible,
        }) = self;
        let (v, u) = to_text_unit(*value, unit);
        let (lo, hi) = (
            to_text_unit(plausible[0], unit).0,
            to_text_unit(plausible[1], unit).0,
        );
        let u = if u == "1" { "" } else { u };
        let sep = if u.is_empty() { "" } else { " " };
        let what = param.as_ref().map_or(String::new(), |p| format!("{p} = "));
        let why = match self {
            Self::AtBound { .. } => ", at its bound",
            Self::Implausible { .. } => "",
        };
        write!(
            f,
            "{effect} would need {what}{}{sep}{u}{why}; plausible {}–{}{sep}{u}",
            short(v),
            short(lo),
            short(hi)
        )
    }
}

/// A reason in a JSON document: its message, or null.
pub fn as_message<S: serde::Serializer>(r: &Option<Ineligible>, s: S) -> Result<S::Ok, S::Error> {
    match r {
        Some(r) => s.serialize_str(&r.to_string()),
        None => s.serialize_none(),
    }
}

/// The first reason why the model `p` fitted as `r` cannot be chosen, looking at the
/// effects from index `first_effect` on (those the diagnosis added: the model file's
/// own effects are the user's choice), or None when every value is possible.
pub fn check(p: &Problem, r: &FitReport, first_effect: usize) -> Option<Ineligible> {
    check_at(p, &r.fitted, first_effect)
}

/// As [`check`], for the model `p` at the point `x` of its free parameters (a swing
/// of a joint fit: its part of the joint optimum).
pub fn check_at(p: &Problem, x: &[f64], first_effect: usize) -> Option<Ineligible> {
    let mut implausible = None;
    for (f, &value) in p.free.iter().zip(x) {
        let Target::Effect(e, k) = f.target else {
            continue;
        };
        if e < first_effect {
            continue;
        }
        let effect = &p.effects[e].effect;
        let spec = &effect.params()[k];
        let several = effect.params().iter().filter(|q| q.free).count() > 1;
        let param = several.then(|| spec.name.clone());
        let at_off = (value - spec.off).abs() <= 1e-6 * spec.scale.abs().max(1e-12);
        let reason = |at_bound: bool| {
            let (effect, unit, plausible) = (effect.name().to_string(), spec.unit, spec.plausible);
            if at_bound {
                Ineligible::AtBound {
                    effect,
                    param: param.clone(),
                    value,
                    unit,
                    plausible,
                }
            } else {
                Ineligible::Implausible {
                    effect,
                    param: param.clone(),
                    value,
                    unit,
                    plausible,
                }
            }
        };
        if near_bound(f, value) && !at_off {
            return Some(reason(true));
        }
        let [lo, hi] = spec.plausible;
        if implausible.is_none() && !(lo..=hi).contains(&value) {
            implausible = Some(reason(false));
        }
    }
    implausible
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_messages_say_what_the_effect_would_need() {
        let bound = Ineligible::AtBound {
            effect: "thigh_point_mass".into(),
            param: None,
            value: 10.0,
            unit: "kg",
            plausible: [0.0, 3.0],
        };
        assert_eq!(
            bound.to_string(),
            "thigh_point_mass would need 10 kg, at its bound; plausible 0–3 kg"
        );
        let offset = Ineligible::Implausible {
            effect: "offset_phi".into(),
            param: None,
            value: 14.5f64.to_radians(),
            unit: "rad",
            plausible: [-10f64.to_radians(), 10f64.to_radians()],
        };
        assert_eq!(
            offset.to_string(),
            "offset_phi would need 14.5 deg; plausible -10–10 deg"
        );
        let pulse = Ineligible::AtBound {
            effect: "hip_pulse".into(),
            param: Some("width_s".into()),
            value: 0.01,
            unit: "s",
            plausible: [0.01, 0.3],
        };
        assert_eq!(
            pulse.to_string(),
            "hip_pulse would need width_s = 0.01 s, at its bound; plausible 0.01–0.3 s"
        );
        let fraction = Ineligible::Implausible {
            effect: "realistic_segments".into(),
            param: None,
            value: 1.37,
            unit: "1",
            plausible: [0.0, 1.2],
        };
        assert_eq!(
            fraction.to_string(),
            "realistic_segments would need 1.37; plausible 0–1.2"
        );
    }
}
