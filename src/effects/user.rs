//! A user's own effect, written in the model file as joint torques that are
//! expressions of t, the angles, the velocities and named free parameters:
//!
//! ```toml
//! [effects.knee_spring_damper]
//! knee = "-k*(sigma-phi) - c*(sigma_dot-phi_dot)"
//! [effects.knee_spring_damper.params]
//! k = { start = 1.0, lower = 0.0, upper = 500.0, off = 0.0, unit = "N m/rad" }
//! c = { start = 0.1, lower = 0.0, upper = 20.0, off = 0.0, unit = "N m s" }
//! ```
//!
//! A unary minus before a power, `-x^2`, is refused: the parser reads it as
//! `(-x)^2`; write `-(x^2)` or `(-x)^2`.

use super::{Effect, EffectParam};
use exmex::prelude::*;
use exmex::{FloatOpsFactory, MatchLiteral};
use nalgebra::Vector3;

/// State variables an expression may use, in this order in the evaluation slots.
const STATE_VARS: [&str; 7] = [
    "t",
    "theta",
    "sigma",
    "phi",
    "theta_dot",
    "sigma_dot",
    "phi_dot",
];

/// The longest torque expression a model file may give (characters): a torque law is a
/// few terms; thousands would make every fit evaluation slow.
pub const MAX_EXPRESSION_CHARS: usize = 2000;

/// Numbers as TOML and Rust write them, with an exponent (`1e300`, `2.5E-3`); exmex's
/// own matcher stops at the `e` and then fails with an internal message.
#[derive(Debug, Clone)]
struct Number;

impl MatchLiteral for Number {
    fn is_literal(text: &str) -> Option<&str> {
        let b = text.as_bytes();
        let digits = |mut i: usize| {
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            i
        };
        let mut end = digits(0);
        let whole = end;
        if end < b.len() && b[end] == b'.' {
            end = digits(end + 1);
        }
        if whole == 0 && end <= 1 {
            return None;
        }
        if end < b.len() && (b[end] == b'e' || b[end] == b'E') {
            let sign = usize::from(b.get(end + 1).is_some_and(|c| *c == b'+' || *c == b'-'));
            let exponent_end = digits(end + 1 + sign);
            if exponent_end > end + 1 + sign {
                end = exponent_end;
            }
        }
        Some(&text[..end])
    }
}

type Expression = FlatEx<f64, FloatOpsFactory<f64>, Number>;

#[derive(Debug, Clone)]
struct Torque {
    text: String,
    expr: Expression,
    /// For each of the expression's variables (alphabetical), its slot: state
    /// variables first, then the effect's parameters.
    slots: Vec<usize>,
}

/// Joint torques given as expressions (hip and/or knee, N m, positive flexes).
#[derive(Debug, Clone)]
pub struct ExpressionEffect {
    name: String,
    description: String,
    params: Vec<EffectParam>,
    hip: Option<Torque>,
    knee: Option<Torque>,
    /// What the torque stands for: an active torque unless the model file says it
    /// is passive mechanics (`class = "passive"`).
    class: super::EffectClass,
}

/// The first `-x^n` in `text`: a unary minus before a power. The expression parser
/// binds the minus first, `(-x)^2`, where mathematics reads `-(x^2)`, so the form
/// is refused rather than silently given the other sign.
fn negated_power(text: &str) -> Option<String> {
    let c: Vec<char> = text.chars().collect();
    let skip_spaces = |mut j: usize| {
        while j < c.len() && c[j].is_whitespace() {
            j += 1;
        }
        j
    };
    // The end of a parenthesised group starting at `j` (one past its ')').
    let group_end = |mut j: usize| {
        let mut depth = 0;
        while j < c.len() {
            match c[j] {
                '(' => depth += 1,
                ')' => {
                    depth -= 1;
                    if depth == 0 {
                        return j + 1;
                    }
                }
                _ => {}
            }
            j += 1;
        }
        j
    };
    let mut prev: Option<char> = None;
    for i in 0..c.len() {
        if c[i] == '-' && prev.is_none_or(|p| "(,+-*/^".contains(p)) {
            let mut j = skip_spaces(i + 1);
            if j < c.len() && c[j] == '(' {
                j = group_end(j);
            } else {
                while j < c.len() && (c[j].is_alphanumeric() || c[j] == '_' || c[j] == '.') {
                    j += 1;
                }
                if j < c.len() && c[j] == '(' {
                    j = group_end(j);
                }
            }
            let k = skip_spaces(j);
            if k < c.len() && c[k] == '^' {
                return Some(c[i..=k].iter().collect::<String>() + "...");
            }
        }
        if !c[i].is_whitespace() {
            prev = Some(c[i]);
        }
    }
    None
}

fn compile(joint: &str, text: &str, params: &[EffectParam]) -> Result<Torque, String> {
    if text.chars().count() > MAX_EXPRESSION_CHARS {
        return Err(format!(
            "{joint}: the expression is {} characters long, more than the {MAX_EXPRESSION_CHARS} a torque \
             law may have (write a longer law as a Rust Effect)",
            text.chars().count()
        ));
    }
    if let Some(at) = negated_power(text) {
        return Err(format!(
            "{joint} = \"{text}\": '{at}' is ambiguous: the expression parser reads -x^2 as \
             (-x)^2 = x^2, not -(x^2); write -(x^2) or (-x)^2"
        ));
    }
    let expr = Expression::parse(text).map_err(|e| format!("{joint} = \"{text}\": {e}"))?;
    let mut slots = Vec::new();
    for v in expr.var_names() {
        let slot = STATE_VARS
            .iter()
            .position(|s| s == v)
            .or_else(|| {
                params
                    .iter()
                    .position(|p| &p.name == v)
                    .map(|i| STATE_VARS.len() + i)
            })
            .ok_or_else(|| {
                format!(
                    "{joint} = \"{text}\": unknown variable '{v}' (state: {}; parameters: {})",
                    STATE_VARS.join(", "),
                    params
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
        slots.push(slot);
    }
    Ok(Torque {
        text: text.into(),
        expr,
        slots,
    })
}

impl ExpressionEffect {
    pub fn new(
        name: &str,
        hip: Option<&str>,
        knee: Option<&str>,
        params: Vec<EffectParam>,
    ) -> Result<Self, String> {
        if hip.is_none() && knee.is_none() {
            return Err(format!(
                "effect {name}: give a `hip` or a `knee` torque expression"
            ));
        }
        for p in &params {
            if !(p.lower <= p.off && p.off <= p.upper && p.lower <= p.start && p.start <= p.upper) {
                return Err(format!(
                    "effect {name}: parameter {} needs lower <= off, start <= upper (got lower {}, off {}, start {}, upper {})",
                    p.name, p.lower, p.off, p.start, p.upper
                ));
            }
        }
        let compile_opt = |j: &str, t: Option<&str>| t.map(|t| compile(j, t, &params)).transpose();
        let e = Self {
            name: name.into(),
            description: format!(
                "user torque: {}",
                [
                    hip.map(|h| format!("hip = {h}")),
                    knee.map(|k| format!("knee = {k}"))
                ]
                .into_iter()
                .flatten()
                .collect::<Vec<_>>()
                .join("; ")
            ),
            hip: compile_opt("hip", hip).map_err(|m| format!("effect {name}: {m}"))?,
            knee: compile_opt("knee", knee).map_err(|m| format!("effect {name}: {m}"))?,
            params,
            class: super::EffectClass::Active,
        };
        // Off must mean off: no torque at the off values, at a few states.
        let off: Vec<f64> = e.params.iter().map(|p| p.off).collect();
        for q in [Vector3::new(0.1, -0.3, -0.7), Vector3::new(-0.2, 0.4, 0.1)] {
            let tau = e.torques(&off, 0.2, &q, &Vector3::new(-1.0, 3.0, -5.0));
            // `!(|v| <= tol)` so that NaN (e.g. 0/0 at the off values) is refused too.
            if tau.iter().any(|v| !(v.abs() <= 1e-12)) {
                return Err(format!(
                    "effect {name}: the torque must vanish at the parameters' off values (got {tau:?} N m)"
                ));
            }
        }
        Ok(e)
    }

    fn eval(t: &Torque, slots: &[f64]) -> f64 {
        let vals: Vec<f64> = t.slots.iter().map(|&s| slots[s]).collect();
        t.expr.eval(&vals).unwrap_or(f64::NAN)
    }

    /// The same effect declared as `class` (a model file's `class = "passive"`).
    pub fn with_class(mut self, class: super::EffectClass) -> Self {
        self.class = class;
        self
    }

    pub fn texts(&self) -> (Option<&str>, Option<&str>) {
        (
            self.hip.as_ref().map(|t| t.text.as_str()),
            self.knee.as_ref().map(|t| t.text.as_str()),
        )
    }
}

impl Effect for ExpressionEffect {
    fn name(&self) -> &str {
        &self.name
    }
    fn description(&self) -> &str {
        &self.description
    }
    fn params(&self) -> &[EffectParam] {
        &self.params
    }
    fn class(&self) -> super::EffectClass {
        self.class
    }
    fn has_torques(&self) -> bool {
        true
    }
    fn torques(&self, v: &[f64], t: f64, q: &Vector3<f64>, qd: &Vector3<f64>) -> [f64; 2] {
        let mut slots = vec![t, q[0], q[1], q[2], qd[0], qd[1], qd[2]];
        slots.extend_from_slice(v);
        [
            self.hip.as_ref().map_or(0.0, |e| Self::eval(e, &slots)),
            self.knee.as_ref().map_or(0.0, |e| Self::eval(e, &slots)),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::negated_power;

    #[test]
    fn a_unary_minus_before_a_power_is_found_and_nothing_else() {
        for bad in [
            "-x^2",
            "k * -sigma^2",
            "(-(sigma-phi)^3)",
            "2 + -sin(t)^2",
            "- phi ^2",
        ] {
            assert!(negated_power(bad).is_some(), "{bad}");
        }
        for ok in [
            "-(x^2)",
            "(-x)^2",
            "a - x^2",
            "-k*(sigma-phi)",
            "x^-2",
            "k*1e-3^2",
            "sigma_dot-phi^2",
        ] {
            assert_eq!(negated_power(ok), None, "{ok}");
        }
    }
}
