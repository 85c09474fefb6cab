//! The model file's `[effects]` section:
//!
//! ```toml
//! [effects]
//! add = ["knee_viscosity"]          # effects included in the model (the baseline)
//! [effects.knee_spring_damper]      # a user effect: available to --add and diagnose
//! knee = "-k*(sigma-phi) - c*(sigma_dot-phi_dot)"
//! class = "passive"                 # passive, measurement or active (the default)
//! [effects.knee_spring_damper.params]
//! k = { start = 1.0, lower = 0.0, upper = 500.0, off = 0.0, unit = "N m/rad", plausible = [0.0, 100.0] }
//! c = { start = 0.1, lower = 0.0, upper = 20.0, off = 0.0, unit = "N m s" }
//! ```
//!
//! `plausible` (optional, default the bounds) is the range a human body makes
//! plausible: a fit outside it is flagged and cannot be a diagnosis's answer.
//! `class` (optional) says what the torque stands for: an expression torque is an
//! active torque (muscle action) unless the file declares it passive mechanics.

use super::{Effect, EffectClass, ExpressionEffect, builtin, builtin_names};
use std::sync::Arc;

/// Effects named or defined by a model file.
#[derive(Debug, Clone, Default)]
pub struct EffectsConfig {
    /// Names of the effects the model includes.
    pub add: Vec<String>,
    /// The user's own effects.
    pub user: Vec<Arc<dyn Effect>>,
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Units a user parameter may declare (the strings outlive the file).
fn unit_of(s: &str) -> &'static str {
    const UNITS: [&str; 10] = [
        "1",
        "rad",
        "rad/s",
        "s",
        "m",
        "kg",
        "N m",
        "N m s",
        "N m/rad",
        "N m s/rad",
    ];
    UNITS.iter().find(|u| **u == s).copied().unwrap_or("user")
}

pub fn parse(table: &toml::Table) -> Result<EffectsConfig, String> {
    let mut cfg = EffectsConfig::default();
    for (key, v) in table {
        if key == "add" {
            let list = v
                .as_array()
                .ok_or_else(|| format!("add must be an array of effect names, found {v}"))?;
            for n in list {
                cfg.add.push(
                    n.as_str()
                        .ok_or_else(|| format!("add: '{n}' is not a name"))?
                        .to_string(),
                );
            }
            continue;
        }
        if builtin(key).is_some() {
            return Err(format!(
                "[effects.{key}]: '{key}' is a built-in effect name; choose another"
            ));
        }
        let t = v
            .as_table()
            .ok_or_else(|| format!("{key} must be a table [effects.{key}]"))?;
        let text = |j: &str| -> Result<Option<&str>, String> {
            t.get(j)
                .map(|x| {
                    x.as_str()
                        .ok_or_else(|| format!("[effects.{key}] {j} must be a string expression"))
                })
                .transpose()
        };
        let mut params = Vec::new();
        if let Some(ps) = t.get("params") {
            let ps = ps
                .as_table()
                .ok_or_else(|| format!("[effects.{key}] params must be a table"))?;
            for (name, spec) in ps {
                let s = spec.as_table().ok_or_else(|| {
                    format!(
                        "[effects.{key}.params] {name} must be {{ start, lower, upper, off, unit }}"
                    )
                })?;
                let get = |f: &str, default: Option<f64>| -> Result<f64, String> {
                    match s.get(f) {
                        Some(x) => number(x).ok_or_else(|| {
                            format!("[effects.{key}.params] {name}.{f} must be a number")
                        }),
                        None => default
                            .ok_or_else(|| format!("[effects.{key}.params] {name} needs {f}")),
                    }
                };
                let (lower, upper) = (get("lower", None)?, get("upper", None)?);
                let off = get("off", Some(0.0))?;
                let start = get("start", Some(off))?;
                let scale = get(
                    "scale",
                    Some(((upper - lower).abs() * 1e-2).clamp(1e-6, 1.0)),
                )?;
                let unit = unit_of(s.get("unit").and_then(|u| u.as_str()).unwrap_or("1"));
                let plausible = match s.get("plausible") {
                    None => [lower, upper],
                    Some(v) => v
                        .as_array()
                        .and_then(|a| Some([number(a.first()?)?, number(a.get(1)?)?]))
                        .filter(|[lo, hi]| lo <= hi)
                        .ok_or_else(|| {
                            format!("[effects.{key}.params] {name}.plausible must be [low, high]")
                        })?,
                };
                let [lo, hi] = plausible;
                params.push(
                    super::builtin::param(name, unit, lower, upper, off, start, scale)
                        .plausible(lo, hi),
                );
            }
        }
        for k in t.keys() {
            if !["hip", "knee", "params", "class"].contains(&k.as_str()) {
                return Err(format!(
                    "[effects.{key}] unknown key '{k}' (known: hip, knee, params, class)"
                ));
            }
        }
        let class = match text("class")? {
            None => EffectClass::Active,
            Some(c) => EffectClass::parse(c).map_err(|e| format!("[effects.{key}] {e}"))?,
        };
        cfg.user.push(Arc::new(
            ExpressionEffect::new(key, text("hip")?, text("knee")?, params)?.with_class(class),
        ));
    }
    for n in &cfg.add {
        cfg.resolve(n)?;
    }
    Ok(cfg)
}

impl EffectsConfig {
    /// A user effect or a built-in one, by name.
    pub fn resolve(&self, name: &str) -> Result<Arc<dyn Effect>, String> {
        if let Some(e) = self.user.iter().find(|e| e.name() == name) {
            return Ok(e.clone());
        }
        builtin(name).ok_or_else(|| {
            let user: Vec<&str> = self.user.iter().map(|e| e.name()).collect();
            format!(
                "unknown effect '{name}' (built-in: {}{})",
                builtin_names().join(", "),
                if user.is_empty() {
                    String::new()
                } else {
                    format!("; from the model file: {}", user.join(", "))
                }
            )
        })
    }

    /// Every effect a diagnosis tries: the built-ins and the user's, less those
    /// the model already includes.
    pub fn candidates(&self) -> Vec<Arc<dyn Effect>> {
        builtin_names()
            .into_iter()
            .filter_map(builtin)
            .chain(self.user.iter().cloned())
            .filter(|e| !self.add.iter().any(|a| a == e.name()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parsed(text: &str) -> Result<EffectsConfig, String> {
        parse(&text.parse::<toml::Table>().unwrap())
    }

    #[test]
    fn a_model_file_declares_an_effects_class_and_an_expression_torque_is_active_by_default() {
        let spring = "[knee_spring]\nknee = \"-k*(sigma-phi)\"\nclass = \"passive\"\n\
                      [knee_spring.params]\nk = { lower = 0.0, upper = 100.0 }\n";
        let cfg = parsed(spring).unwrap();
        assert_eq!(cfg.user[0].class(), EffectClass::Passive);
        let burst = spring.replace("class = \"passive\"\n", "");
        let cfg = parsed(&burst).unwrap();
        assert_eq!(cfg.user[0].class(), EffectClass::Active);
        let wrong = spring.replace("passive", "muscular");
        let e = parsed(&wrong).unwrap_err();
        assert_eq!(
            e,
            "[effects.knee_spring] class 'muscular' is not an effect class (allowed: passive, measurement, active)"
        );
    }
}
