//! Legs that differ: each physical leg's own segments and knee, on top of the shared
//! bodies. One model carries both legs ([`Legs`] in [`BodyPlan`](super::walker::BodyPlan));
//! the walker built with a leg in stance takes the stance leg's segments for the
//! straight leg and the other leg's segments and knee for the swing leg, so after
//! every heel strike the legs keep their own bodies and a prosthetic leg swings every
//! other step.
//!
//! A leg left at its default is the shared leg (the Dempster thigh and shank of the
//! parameters, or the plan's bodies): a model whose two legs are both at their
//! defaults is exactly the model without them.

use super::params::Short;
use super::walker::{Leg, MAX_BODY_INERTIA_KGM2, MAX_BODY_MASS_KG};
use crate::model::params::MAX_LEG_LENGTH_M;
use serde::{Deserialize, Serialize};

/// One segment of one leg, replacing the shared bodies on that segment: one body at
/// its centre, and optionally the segment's own length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentSpec {
    pub mass_kg: f64,
    /// Centre of mass from the segment's proximal joint (hip or knee) as a fraction
    /// of its length.
    pub com_frac: f64,
    /// Rotational inertia about the centre of mass (kg m²).
    #[serde(default)]
    pub inertia_kgm2: f64,
    /// The segment's length (m); `None`: the parameters' L1 or L − L1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
}

/// A foot carried by the shank: a point mass at the ankle with its own inertia.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FootSpec {
    pub mass_kg: f64,
    #[serde(default)]
    pub inertia_kgm2: f64,
}

/// One stage of a knee's swing-phase law: separate damping while the knee flexes and
/// while it extends, and a spring toward a rest angle. Its torque on the knee
/// (positive flexes) is `−b(δ̇) δ̇ − k (δ − δ_rest)`, δ the knee flexion.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KneeStage {
    /// Damping while the knee flexes, δ̇ > 0 (N m s/rad).
    #[serde(default)]
    pub flexion_damping_nms: f64,
    /// Damping while the knee extends, δ̇ < 0 (N m s/rad).
    #[serde(default)]
    pub extension_damping_nms: f64,
    /// Spring stiffness toward `spring_rest_deg` (N m/rad; 0: no spring).
    #[serde(default)]
    pub spring_nm_per_rad: f64,
    /// The spring's rest flexion (deg).
    #[serde(default)]
    pub spring_rest_deg: f64,
}

/// A second stage of the knee's law in late swing, as a two-state swing controller
/// has it: it acts once the knee extends with less flexion than `switch_flexion_deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LateSwing {
    pub switch_flexion_deg: f64,
    #[serde(flatten)]
    pub stage: KneeStage,
}

/// What stops the knee at full extension. The walker's knee stop is plastic (the
/// knee-lock impact of the options' impact law): the shank's motion relative to the
/// thigh is taken in one impulse and the knee stays locked until toe-off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KneeStop {
    #[default]
    Plastic,
}

/// One leg's knee: its viscosity and, for a prosthetic knee, its swing-phase law.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KneeSpec {
    /// Linear knee viscosity of this leg (N m s); `None`: the parameters' b3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity_nms: Option<f64>,
    /// The knee's law from toe-off (all zero: no device).
    #[serde(flatten)]
    pub early: KneeStage,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late_swing: Option<LateSwing>,
    #[serde(default)]
    pub stop: KneeStop,
}

/// The largest knee damping or stiffness taken (N m s/rad, N m/rad): far above a
/// locked hydraulic knee, low enough that the swing stays integrable.
pub const MAX_KNEE_COEFF: f64 = 1000.0;

impl KneeStage {
    pub fn is_zero(&self) -> bool {
        self.flexion_damping_nms == 0.0
            && self.extension_damping_nms == 0.0
            && self.spring_nm_per_rad == 0.0
    }

    /// Damping (N m s/rad) at knee flexion rate `rate` (rad/s).
    pub fn damping(&self, rate: f64) -> f64 {
        if rate > 0.0 {
            self.flexion_damping_nms
        } else {
            self.extension_damping_nms
        }
    }

    fn validate(&self, what: &str) -> Result<(), String> {
        for (name, v) in [
            ("flexion_damping_nms", self.flexion_damping_nms),
            ("extension_damping_nms", self.extension_damping_nms),
            ("spring_nm_per_rad", self.spring_nm_per_rad),
        ] {
            if !(v.is_finite() && (0.0..=MAX_KNEE_COEFF).contains(&v)) {
                return Err(format!(
                    "{what}{name} = {} is out of range: allowed [0, {MAX_KNEE_COEFF}]",
                    Short(v)
                ));
            }
        }
        if !(self.spring_rest_deg.is_finite() && (-30.0..=150.0).contains(&self.spring_rest_deg)) {
            return Err(format!(
                "{what}spring_rest_deg = {} is out of range: allowed [-30, 150] deg",
                Short(self.spring_rest_deg)
            ));
        }
        Ok(())
    }
}

/// The knee's device torque and how its power splits (N m, W).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KneeTorque {
    /// Torque on the knee, positive flexes (N m).
    pub torque_nm: f64,
    /// Power the damping dissipates, ≥ 0 (W).
    pub dissipation_w: f64,
    /// Power the spring puts into the leg (W).
    pub spring_power_w: f64,
}

impl KneeSpec {
    /// Whether the knee has a swing-phase law beyond its viscosity.
    pub fn has_device(&self) -> bool {
        !self.early.is_zero() || self.late_swing.is_some_and(|l| !l.stage.is_zero())
    }

    /// The stage acting at knee flexion `flexion_rad` and rate `rate_rad_s`.
    pub fn stage(&self, flexion_rad: f64, rate_rad_s: f64) -> &KneeStage {
        match &self.late_swing {
            Some(l) if rate_rad_s < 0.0 && flexion_rad < l.switch_flexion_deg.to_radians() => {
                &l.stage
            }
            _ => &self.early,
        }
    }

    /// The device's torque at knee flexion δ and rate δ̇.
    pub fn torque(&self, flexion_rad: f64, rate_rad_s: f64) -> KneeTorque {
        let s = self.stage(flexion_rad, rate_rad_s);
        let b = s.damping(rate_rad_s);
        let spring = -s.spring_nm_per_rad * (flexion_rad - s.spring_rest_deg.to_radians());
        KneeTorque {
            torque_nm: spring - b * rate_rad_s,
            dissipation_w: b * rate_rad_s * rate_rad_s,
            spring_power_w: spring * rate_rad_s,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        if let Some(b) = self.viscosity_nms
            && !(b.is_finite() && (0.0..=MAX_KNEE_COEFF).contains(&b))
        {
            return Err(format!(
                "knee viscosity_nms = {} is out of range: allowed [0, {MAX_KNEE_COEFF}] N m s",
                Short(b)
            ));
        }
        self.early.validate("knee ")?;
        if let Some(l) = &self.late_swing {
            if !(l.switch_flexion_deg.is_finite() && (0.0..=150.0).contains(&l.switch_flexion_deg))
            {
                return Err(format!(
                    "knee late_swing switch_flexion_deg = {} is out of range: allowed [0, 150] deg",
                    Short(l.switch_flexion_deg)
                ));
            }
            l.stage.validate("knee late_swing ")?;
        }
        Ok(())
    }
}

/// One physical leg's own parts; each `None` keeps the shared one.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LegSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thigh: Option<SegmentSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shank: Option<SegmentSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot: Option<FootSpec>,
    #[serde(default)]
    pub knee: KneeSpec,
    /// The prosthesis preset this leg was built from (a record, not read by the physics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prosthesis: Option<String>,
}

impl LegSpec {
    /// Whether the leg is the shared leg unchanged.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The mass this leg's own parts carry (kg): thigh, shank and foot where given.
    pub fn own_mass_kg(&self) -> f64 {
        self.thigh.map_or(0.0, |s| s.mass_kg)
            + self.shank.map_or(0.0, |s| s.mass_kg)
            + self.foot.map_or(0.0, |f| f.mass_kg)
    }

    pub fn validate(&self) -> Result<(), String> {
        for (name, seg) in [("thigh", &self.thigh), ("shank", &self.shank)] {
            let Some(s) = seg else { continue };
            if !(s.mass_kg.is_finite() && s.mass_kg > 0.0 && s.mass_kg <= MAX_BODY_MASS_KG) {
                return Err(format!(
                    "{name}.mass_kg = {} is out of range: allowed (0, {MAX_BODY_MASS_KG}] kg",
                    Short(s.mass_kg)
                ));
            }
            if !(s.com_frac.is_finite() && (0.0..=1.0).contains(&s.com_frac)) {
                return Err(format!(
                    "{name}.com_frac = {} is out of range: allowed [0, 1] of the segment",
                    Short(s.com_frac)
                ));
            }
            if !(s.inertia_kgm2.is_finite()
                && (0.0..=MAX_BODY_INERTIA_KGM2).contains(&s.inertia_kgm2))
            {
                return Err(format!(
                    "{name}.inertia_kgm2 = {} is out of range: allowed [0, {MAX_BODY_INERTIA_KGM2}] kg m2",
                    Short(s.inertia_kgm2)
                ));
            }
            if let Some(l) = s.length_m
                && !(l.is_finite() && l > 0.0 && l < MAX_LEG_LENGTH_M)
            {
                return Err(format!(
                    "{name}.length_m = {} is out of range: allowed (0, {MAX_LEG_LENGTH_M}) m",
                    Short(l)
                ));
            }
        }
        if let Some(f) = &self.foot {
            if !(f.mass_kg.is_finite() && (0.0..=MAX_BODY_MASS_KG).contains(&f.mass_kg)) {
                return Err(format!(
                    "foot.mass_kg = {} is out of range: allowed [0, {MAX_BODY_MASS_KG}] kg",
                    Short(f.mass_kg)
                ));
            }
            if !(f.inertia_kgm2.is_finite()
                && (0.0..=MAX_BODY_INERTIA_KGM2).contains(&f.inertia_kgm2))
            {
                return Err(format!(
                    "foot.inertia_kgm2 = {} is out of range: allowed [0, {MAX_BODY_INERTIA_KGM2}] kg m2",
                    Short(f.inertia_kgm2)
                ));
            }
        }
        self.knee.validate()
    }
}

/// Both physical legs (`[legs.left]`, `[legs.right]` in a model file).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Legs {
    #[serde(default, skip_serializing_if = "LegSpec::is_default")]
    pub left: LegSpec,
    #[serde(default, skip_serializing_if = "LegSpec::is_default")]
    pub right: LegSpec,
}

impl Legs {
    pub fn is_default(&self) -> bool {
        self.left.is_default() && self.right.is_default()
    }

    pub fn get(&self, leg: Leg) -> &LegSpec {
        match leg {
            Leg::Left => &self.left,
            Leg::Right => &self.right,
        }
    }

    pub fn get_mut(&mut self, leg: Leg) -> &mut LegSpec {
        match leg {
            Leg::Left => &mut self.left,
            Leg::Right => &mut self.right,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        for leg in [Leg::Left, Leg::Right] {
            self.get(leg)
                .validate()
                .map_err(|m| format!("[legs.{}] {m}", leg.name()))?;
        }
        Ok(())
    }
}

impl Leg {
    /// "left" or "right", as model files name the legs.
    pub fn name(self) -> &'static str {
        match self {
            Leg::Left => "left",
            Leg::Right => "right",
        }
    }
}
