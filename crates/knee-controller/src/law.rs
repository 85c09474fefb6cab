//! The control law: states, switching rules and the impedance torque.
//!
//! Sign conventions are the walker's: the knee angle is flexion (σ − φ, positive
//! flexed, 0 straight), a positive torque flexes the knee.

use serde::{Deserialize, Serialize};

/// The walker's phase, numbered as its `phase` output and the C ABI's WC_PHASE_*.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WalkerPhase {
    /// Swing with the knee free.
    Swing = 0,
    /// Swing with the knee locked straight.
    LockedSwing = 1,
    /// Both feet on the floor; the controlled knee is the trailing leg's.
    DoubleSupport = 2,
}

impl WalkerPhase {
    pub fn from_code(code: i32) -> Result<Self, ControllerError> {
        match code {
            0 => Ok(WalkerPhase::Swing),
            1 => Ok(WalkerPhase::LockedSwing),
            2 => Ok(WalkerPhase::DoubleSupport),
            _ => Err(ControllerError::Phase(code)),
        }
    }
}

/// The controller's states, in the order of a stride of the controlled knee.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KneeState {
    /// Double support, the knee about to leave the floor: flex it for toe-off.
    PreSwing = 0,
    /// Swing while the knee still flexes.
    EarlySwing = 1,
    /// Swing once the knee extends (or has reached the switching angle): damp the
    /// extension towards straight.
    LateSwing = 2,
    /// Swing with the knee locked straight: the lock carries the torque.
    Locked = 3,
}

impl KneeState {
    pub const ALL: [KneeState; 4] = [
        KneeState::PreSwing,
        KneeState::EarlySwing,
        KneeState::LateSwing,
        KneeState::Locked,
    ];
    pub fn name(self) -> &'static str {
        match self {
            KneeState::PreSwing => "pre_swing",
            KneeState::EarlySwing => "early_swing",
            KneeState::LateSwing => "late_swing",
            KneeState::Locked => "locked",
        }
    }
}

/// One state's impedance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Impedance {
    /// k (N m/rad).
    pub stiffness_nm_rad: f64,
    /// b (N m s/rad).
    pub damping_nm_s_rad: f64,
    /// θ_eq (rad, flexion positive).
    pub equilibrium_rad: f64,
}

impl Impedance {
    /// −k (θ − θ_eq) − b θ̇ (N m).
    pub fn torque_nm(&self, knee_angle_rad: f64, knee_rate_rad_s: f64) -> f64 {
        -self.stiffness_nm_rad * (knee_angle_rad - self.equilibrium_rad)
            - self.damping_nm_s_rad * knee_rate_rad_s
    }
}

/// Every parameter of the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KneeControllerParams {
    pub pre_swing: Impedance,
    pub early_swing: Impedance,
    pub late_swing: Impedance,
    pub locked: Impedance,
    /// Early swing ends when the knee flexion reaches this angle (rad) ...
    pub late_swing_angle_rad: f64,
    /// ... or when the knee rate falls below this (rad/s): the knee extends.
    pub late_swing_rate_rad_s: f64,
    /// Torque saturation (N m), as an actuator's limit.
    pub max_torque_nm: f64,
}

impl Default for KneeControllerParams {
    /// A gentle controller the default walk survives: a little push-off flexion in
    /// double support, light damping in early swing, a spring and damper that slow
    /// the extension in late swing.
    fn default() -> Self {
        Self {
            pre_swing: Impedance {
                stiffness_nm_rad: 2.0,
                damping_nm_s_rad: 0.05,
                equilibrium_rad: 0.35,
            },
            early_swing: Impedance {
                stiffness_nm_rad: 0.0,
                damping_nm_s_rad: 0.05,
                equilibrium_rad: 0.0,
            },
            late_swing: Impedance {
                stiffness_nm_rad: 1.0,
                damping_nm_s_rad: 0.1,
                equilibrium_rad: 0.0,
            },
            locked: Impedance {
                stiffness_nm_rad: 0.0,
                damping_nm_s_rad: 0.0,
                equilibrium_rad: 0.0,
            },
            late_swing_angle_rad: 1.2,
            late_swing_rate_rad_s: 0.0,
            max_torque_nm: 30.0,
        }
    }
}

/// What is wrong with a controller's input or parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerError {
    /// A walker phase code outside 0, 1, 2.
    Phase(i32),
    /// A non-finite knee angle or rate.
    NonFinite { what: &'static str, value: f64 },
    /// A parameter outside its allowed range.
    Param {
        name: &'static str,
        value: f64,
        unit: &'static str,
        range: String,
    },
}

impl std::fmt::Display for ControllerError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControllerError::Phase(c) => write!(
                f,
                "phase = {c} is not a walker phase (0 swing, 1 locked-knee swing, 2 double support)"
            ),
            ControllerError::NonFinite { what, value } => {
                write!(f, "{what} = {value} is not a finite number")
            }
            ControllerError::Param {
                name,
                value,
                unit,
                range,
            } => write!(f, "parameter {name} = {value} {unit} is outside {range}"),
        }
    }
}

impl std::error::Error for ControllerError {}

impl KneeControllerParams {
    /// The switching rules: a function of the inputs only, so that the controller
    /// is the same whether it runs at every right-hand-side evaluation of the
    /// walker's integrator (whose trial times are not monotonic: a state with
    /// memory would be changed by rejected steps) or once per communication step.
    ///
    /// - double support (the trailing knee): pre-swing;
    /// - locked-knee swing: locked;
    /// - free swing: early swing until the knee flexion reaches
    ///   `late_swing_angle_rad` or its rate falls below `late_swing_rate_rad_s`,
    ///   then late swing. A flexing torque in early swing keeps the rate positive,
    ///   an extending one in late swing keeps it negative: the switch, made once
    ///   per swing, does not chatter.
    ///
    /// The events enter through the phase: toe-off starts early swing, the
    /// knee-lock ends late swing, heel strike starts pre-swing of the new trailing leg.
    pub fn state(
        &self,
        phase: WalkerPhase,
        knee_angle_rad: f64,
        knee_rate_rad_s: f64,
    ) -> KneeState {
        match phase {
            WalkerPhase::DoubleSupport => KneeState::PreSwing,
            WalkerPhase::LockedSwing => KneeState::Locked,
            WalkerPhase::Swing
                if knee_angle_rad >= self.late_swing_angle_rad
                    || knee_rate_rad_s < self.late_swing_rate_rad_s =>
            {
                KneeState::LateSwing
            }
            WalkerPhase::Swing => KneeState::EarlySwing,
        }
    }

    pub fn impedance(&self, state: KneeState) -> &Impedance {
        match state {
            KneeState::PreSwing => &self.pre_swing,
            KneeState::EarlySwing => &self.early_swing,
            KneeState::LateSwing => &self.late_swing,
            KneeState::Locked => &self.locked,
        }
    }

    /// The state and the knee torque (N m, positive flexes) for these inputs.
    pub fn control(
        &self,
        phase: WalkerPhase,
        knee_angle_rad: f64,
        knee_rate_rad_s: f64,
    ) -> Result<(KneeState, f64), ControllerError> {
        for (what, value) in [
            ("knee_angle", knee_angle_rad),
            ("knee_rate", knee_rate_rad_s),
        ] {
            if !value.is_finite() {
                return Err(ControllerError::NonFinite { what, value });
            }
        }
        let state = self.state(phase, knee_angle_rad, knee_rate_rad_s);
        let tau = self
            .impedance(state)
            .torque_nm(knee_angle_rad, knee_rate_rad_s)
            .clamp(-self.max_torque_nm, self.max_torque_nm);
        Ok((state, tau))
    }

    /// Every parameter within its range (the first one outside is the error).
    pub fn validate(&self) -> Result<(), ControllerError> {
        for spec in PARAM_TABLE {
            let value = (spec.get)(self);
            if !spec.range.contains(value) {
                return Err(ControllerError::Param {
                    name: spec.name,
                    value,
                    unit: spec.unit,
                    range: spec.range.text(),
                });
            }
        }
        Ok(())
    }
}

/// A parameter's allowed values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamRange {
    /// [0, max].
    NonNegative(f64),
    /// (0, max].
    Positive(f64),
    /// [min, max].
    Closed(f64, f64),
}

impl ParamRange {
    pub fn contains(self, x: f64) -> bool {
        match self {
            ParamRange::NonNegative(hi) => (0.0..=hi).contains(&x),
            ParamRange::Positive(hi) => x > 0.0 && x <= hi,
            ParamRange::Closed(lo, hi) => (lo..=hi).contains(&x),
        }
    }
    pub fn bounds(self) -> (f64, f64) {
        match self {
            ParamRange::NonNegative(hi) | ParamRange::Positive(hi) => (0.0, hi),
            ParamRange::Closed(lo, hi) => (lo, hi),
        }
    }
    /// The interval as text, e.g. "[0, 1000]".
    pub fn text(self) -> String {
        match self {
            ParamRange::NonNegative(hi) => format!("[0, {hi}]"),
            ParamRange::Positive(hi) => format!("(0, {hi}]"),
            ParamRange::Closed(lo, hi) => format!("[{lo}, {hi}]"),
        }
    }
}

/// One parameter: name, unit, description, range and its place in the parameters.
#[derive(Clone, Copy)]
pub struct ParamSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub range: ParamRange,
    pub get: fn(&KneeControllerParams) -> f64,
    pub set: fn(&mut KneeControllerParams, f64),
}

const K_MAX: f64 = 1000.0;
const B_MAX: f64 = 100.0;
const ANGLE: ParamRange = ParamRange::Closed(-0.5, 2.5);

macro_rules! impedance_params {
    ($state:ident, $label:literal) => {
        [
            ParamSpec {
                name: concat!($label, "_stiffness"),
                unit: "N.m/rad",
                description: concat!("knee stiffness k in ", $label),
                range: ParamRange::NonNegative(K_MAX),
                get: |p| p.$state.stiffness_nm_rad,
                set: |p, x| p.$state.stiffness_nm_rad = x,
            },
            ParamSpec {
                name: concat!($label, "_damping"),
                unit: "N.m.s/rad",
                description: concat!("knee damping b in ", $label),
                range: ParamRange::NonNegative(B_MAX),
                get: |p| p.$state.damping_nm_s_rad,
                set: |p, x| p.$state.damping_nm_s_rad = x,
            },
            ParamSpec {
                name: concat!($label, "_equilibrium"),
                unit: "rad",
                description: concat!("knee equilibrium flexion angle in ", $label),
                range: ANGLE,
                get: |p| p.$state.equilibrium_rad,
                set: |p, x| p.$state.equilibrium_rad = x,
            },
        ]
    };
}

const PRE: [ParamSpec; 3] = impedance_params!(pre_swing, "pre_swing");
const EARLY: [ParamSpec; 3] = impedance_params!(early_swing, "early_swing");
const LATE: [ParamSpec; 3] = impedance_params!(late_swing, "late_swing");
const LOCKED: [ParamSpec; 3] = impedance_params!(locked, "locked");

/// Every parameter, in the order of the FMU's value references.
pub const PARAM_TABLE: &[ParamSpec] = &[
    PRE[0],
    PRE[1],
    PRE[2],
    EARLY[0],
    EARLY[1],
    EARLY[2],
    LATE[0],
    LATE[1],
    LATE[2],
    LOCKED[0],
    LOCKED[1],
    LOCKED[2],
    ParamSpec {
        name: "late_swing_angle",
        unit: "rad",
        description: "early swing ends when the knee flexion reaches this angle",
        range: ANGLE,
        get: |p| p.late_swing_angle_rad,
        set: |p, x| p.late_swing_angle_rad = x,
    },
    ParamSpec {
        name: "late_swing_rate",
        unit: "rad/s",
        description: "early swing ends when the knee flexion rate falls below this (0: as soon as \
                      the knee extends)",
        range: ParamRange::Closed(-50.0, 50.0),
        get: |p| p.late_swing_rate_rad_s,
        set: |p, x| p.late_swing_rate_rad_s = x,
    },
    ParamSpec {
        name: "max_torque",
        unit: "N.m",
        description: "torque saturation: the magnitude of tau_knee never exceeds it",
        range: ParamRange::Positive(1000.0),
        get: |p| p.max_torque_nm,
        set: |p, x| p.max_torque_nm = x,
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_phase_selects_its_state_and_the_swing_switches_on_angle_or_rate() {
        let p = KneeControllerParams::default();
        assert_eq!(
            p.state(WalkerPhase::DoubleSupport, 0.3, 5.0),
            KneeState::PreSwing
        );
        assert_eq!(
            p.state(WalkerPhase::LockedSwing, 0.0, 0.0),
            KneeState::Locked
        );
        assert_eq!(p.state(WalkerPhase::Swing, 0.5, 2.0), KneeState::EarlySwing);
        assert_eq!(p.state(WalkerPhase::Swing, 0.5, -0.1), KneeState::LateSwing);
        assert_eq!(
            p.state(WalkerPhase::Swing, p.late_swing_angle_rad, 2.0),
            KneeState::LateSwing
        );
    }

    #[test]
    fn the_torque_is_a_spring_and_damper_about_the_equilibrium_and_saturates() {
        let mut p = KneeControllerParams::default();
        p.late_swing = Impedance {
            stiffness_nm_rad: 10.0,
            damping_nm_s_rad: 0.5,
            equilibrium_rad: 0.1,
        };
        let (s, tau) = p.control(WalkerPhase::Swing, 0.6, -2.0).unwrap();
        assert_eq!(s, KneeState::LateSwing);
        // −10 (0.6 − 0.1) − 0.5 (−2) = −4: extends the flexed knee.
        assert!((tau - -4.0).abs() < 1e-12, "{tau}");
        p.max_torque_nm = 1.5;
        assert_eq!(p.control(WalkerPhase::Swing, 0.6, -2.0).unwrap().1, -1.5);
    }

    #[test]
    fn bad_inputs_and_parameters_are_named() {
        let p = KneeControllerParams::default();
        assert_eq!(WalkerPhase::from_code(3), Err(ControllerError::Phase(3)));
        let e = p.control(WalkerPhase::Swing, f64::NAN, 0.0).unwrap_err();
        assert!(e.to_string().contains("knee_angle"), "{e}");
        let mut q = p;
        q.late_swing.damping_nm_s_rad = -1.0;
        let e = q.validate().unwrap_err();
        assert!(
            e.to_string()
                .contains("late_swing_damping = -1 N.m.s/rad is outside [0, 100]"),
            "{e}"
        );
        assert!(p.validate().is_ok());
    }

    #[test]
    fn parameters_read_from_json_keep_the_defaults_they_do_not_name() {
        let p: KneeControllerParams = serde_json::from_str(r#"{"max_torque_nm": 5.0}"#).unwrap();
        assert_eq!(p.max_torque_nm, 5.0);
        assert_eq!(p.late_swing, KneeControllerParams::default().late_swing);
        assert!(serde_json::from_str::<KneeControllerParams>(r#"{"k": 1}"#).is_err());
    }
}
