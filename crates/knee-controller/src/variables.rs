//! The controller FMU's variable table: one row per ScalarVariable, used by its
//! get/set functions, modelDescription.xml, the GUID and the documentation.
//! Parameters come from [`PARAM_TABLE`].

use crate::law::{KneeControllerParams, KneeState, PARAM_TABLE};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// An input: 0 knee_angle, 1 knee_rate (Real), 2 phase (Integer).
    Input(usize),
    /// Output: the knee torque (Real).
    Torque,
    /// Output: the controller state (Enumeration KneeState).
    State,
    /// Row of [`PARAM_TABLE`].
    Param(usize),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    /// "Real", "Integer" or "Enumeration".
    pub element: &'static str,
    pub declared_type: Option<&'static str>,
    pub causality: &'static str,
    pub variability: &'static str,
    pub initial: Option<&'static str>,
    pub unit: Option<&'static str>,
    pub description: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub start: Option<f64>,
}

impl Variable {
    /// Read and written by fmi2GetReal/SetReal (else Integer).
    pub fn is_real(&self) -> bool {
        self.element == "Real"
    }
}

pub const VR_INPUTS: u32 = 1;
pub const VR_OUTPUTS: u32 = 100;
pub const VR_PARAMS: u32 = 200;

/// Units: name, exponents of kg, m, s, rad.
pub const UNITS: &[(&str, [i32; 4])] = &[
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m.s/rad", [1, 2, -1, -1]),
];

/// The KneeState enumeration's items (name, value, description).
pub fn state_items() -> Vec<(&'static str, i32, &'static str)> {
    KneeState::ALL
        .iter()
        .map(|s| {
            let d = match s {
                KneeState::PreSwing => "double support: the trailing knee before toe-off",
                KneeState::EarlySwing => "swing, the knee flexing",
                KneeState::LateSwing => "swing, the knee extending or past the switching angle",
                KneeState::Locked => "swing with the knee locked straight",
            };
            (s.name(), *s as i32, d)
        })
        .collect()
}

fn input(i: usize, name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    Variable {
        name,
        vr: VR_INPUTS + i as u32,
        kind: Kind::Input(i),
        element: "Real",
        declared_type: None,
        causality: "input",
        variability: "continuous",
        initial: None,
        unit: Some(unit),
        description,
        min: None,
        max: None,
        start: Some(0.0),
    }
}

fn build() -> Vec<Variable> {
    let mut v = vec![
        input(
            0,
            "knee_angle",
            "rad",
            "knee flexion (the walker's knee_angle: sigma - phi, flexion positive)",
        ),
        input(
            1,
            "knee_rate",
            "rad/s",
            "knee flexion rate (the walker's knee_rate)",
        ),
        Variable {
            name: "phase",
            vr: VR_INPUTS + 2,
            kind: Kind::Input(2),
            element: "Integer",
            declared_type: None,
            causality: "input",
            variability: "discrete",
            initial: None,
            unit: None,
            description: "the walker's phase: 0 swing, 1 locked-knee swing, 2 double support",
            min: Some(0.0),
            max: Some(2.0),
            start: Some(0.0),
        },
        Variable {
            name: "tau_knee",
            vr: VR_OUTPUTS,
            kind: Kind::Torque,
            element: "Real",
            declared_type: None,
            causality: "output",
            variability: "continuous",
            initial: Some("calculated"),
            unit: Some("N.m"),
            description: "knee torque, positive flexes (the walker's tau_knee input): \
                          -k (knee_angle - equilibrium) - b knee_rate of the current state, \
                          saturated at max_torque; from the inputs at the same instant",
            min: None,
            max: None,
            start: None,
        },
        Variable {
            name: "state",
            vr: VR_OUTPUTS + 1,
            kind: Kind::State,
            element: "Enumeration",
            declared_type: Some("KneeState"),
            causality: "output",
            variability: "discrete",
            initial: Some("calculated"),
            unit: None,
            description: "controller state: 0 pre_swing, 1 early_swing, 2 late_swing, 3 locked",
            min: None,
            max: None,
            start: None,
        },
    ];
    let defaults = KneeControllerParams::default();
    for (i, spec) in PARAM_TABLE.iter().enumerate() {
        let (min, max) = spec.range.bounds();
        v.push(Variable {
            name: spec.name,
            vr: VR_PARAMS + i as u32,
            kind: Kind::Param(i),
            element: "Real",
            declared_type: None,
            causality: "parameter",
            variability: "fixed",
            initial: Some("exact"),
            unit: Some(spec.unit),
            description: spec.description,
            min: Some(min),
            max: Some(max),
            start: Some((spec.get)(&defaults)),
        });
    }
    v
}

/// The table, in value-reference order (built once).
pub fn variables() -> &'static [Variable] {
    static TABLE: std::sync::OnceLock<Vec<Variable>> = std::sync::OnceLock::new();
    TABLE.get_or_init(build)
}

pub fn by_vr(vr: u32) -> Option<&'static Variable> {
    variables().iter().find(|v| v.vr == vr)
}

pub fn by_name(name: &str) -> Option<&'static Variable> {
    variables().iter().find(|v| v.name == name)
}

/// Shortest text that parses back exactly.
pub fn fmt_real(x: f64) -> String {
    let s = format!("{x:?}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// The variables as a Markdown table (kept in docs/fmu.md; a test checks it).
pub fn markdown_table() -> String {
    let mut s = String::from(
        "| name | vr | type | causality | variability | unit | start | description |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for v in variables() {
        let ty = v
            .declared_type
            .map_or(v.element.to_string(), |t| format!("{} ({t})", v.element));
        let start = v.start.map_or(String::new(), |x| {
            if v.is_real() {
                fmt_real(x)
            } else {
                (x as i64).to_string()
            }
        });
        s += &format!(
            "| `{}` | {} | {ty} | {} | {} | {} | {start} | {} |\n",
            v.name,
            v.vr,
            v.causality,
            v.variability,
            v.unit.unwrap_or(""),
            v.description
        );
    }
    s
}
