//! Published passive walkers as data, with the published gaits as guesses.

use super::{PassiveError, PassiveWalker, SectionState};
use crate::cycle::{Gait, SimOptions, Simulation};
use crate::integrate::StepperOptions;
use crate::model::Params;
use crate::model::walker::{BodyPlan, BodySpec, Layout, Segment, StanceLeg};

/// Integrator settings for limit cycles: fixed points to ~1e-12 need the map to ~1e-13.
pub fn tight_stepper() -> StepperOptions {
    StepperOptions {
        rtol: 1e-12,
        atol: 1e-14,
        h_max_s: 0.1,
        ..StepperOptions::default()
    }
}

/// Parameters with no joint viscosity (a passive walker has none unless set).
pub fn inviscid(mut p: Params) -> Params {
    p.b1 = 0.0;
    p.b2 = 0.0;
    p.b3 = 0.0;
    p
}

/// Garcia, Chatterjee, Ruina & Coleman (1998), "The simplest walking model": a point
/// mass M = 1 at the hip, point feet of mass m = `mass_ratio` · M at the ankles,
/// massless straight legs of length l = 1, g = 1 (so times are in √(l/g)), slope
/// `slope_rad`. Garcia's model is the limit m/M → 0; the stride map's fixed point
/// moves by O(m/M).
pub fn simplest_walker(mass_ratio: f64, slope_rad: f64) -> Result<PassiveWalker, PassiveError> {
    let mut p = inviscid(Params::default());
    p.leg_length_m = 1.0;
    p.gravity = 1.0;
    p.total_mass_kg = 1.0;
    p.slope_rad = slope_rad;
    let bodies = BodyPlan {
        legs: Some(vec![BodySpec {
            segment: Segment::Shank,
            mass_kg: mass_ratio,
            position_frac: 1.0,
            inertia_kgm2: 0.0,
        }]),
        hip_mass_kg: Some(1.0),
        kneeless: true,
        ..BodyPlan::default()
    };
    PassiveWalker::new(
        p,
        Layout::default(),
        bodies,
        SimOptions {
            stepper: tight_stepper(),
            ..SimOptions::default()
        },
    )
}

/// Garcia et al.'s published fixed points at γ = 0.009 (long-period stable gait and
/// short-period unstable gait), just after heel strike: θ*, θ̇*, and σ̇* = θ̇* cos 2θ*
/// (the m/M → 0 impact law; Garcia's inter-leg rate is φ̇ = θ̇ − σ̇).
pub const GARCIA_LONG: (f64, f64) = (0.20031090049483, -0.19983247291764);
pub const GARCIA_SHORT: (f64, f64) = (0.19393736960624, -0.20386692731962);

/// A Garcia fixed point (θ*, θ̇*) on this crate's section.
pub fn garcia_section(theta: f64, theta_dot: f64) -> SectionState {
    SectionState::new(theta, theta_dot, theta_dot * (2.0 * theta).cos())
}

/// Hsu Chen (2007), "Passive dynamic walking with knees: a point foot model" (MIT
/// M.Eng. thesis, Table 3.1, as transcribed with its conversion in the public
/// repository nyasuto/crane, `src/crane/references_kneed.py`): hip mass 0.5 kg, on
/// each leg a thigh point mass 0.5 kg at 0.325 m below the hip and a shank point
/// mass 0.05 kg at 0.125 m below the knee, thigh and shank 0.5 m each, g = 9.81,
/// slope 0.0504 rad; the stance leg keeps its masses at their places (knee locked).
pub fn hsu_chen_kneed() -> Result<PassiveWalker, PassiveError> {
    let mut p = inviscid(Params::default());
    p.leg_length_m = 1.0;
    p.thigh_length_frac = 0.5;
    p.gravity = 9.81;
    p.total_mass_kg = 1.6;
    p.slope_rad = 0.0504;
    let bodies = BodyPlan {
        legs: Some(vec![
            BodySpec {
                segment: Segment::Thigh,
                mass_kg: 0.5,
                position_frac: 0.325 / 0.5,
                inertia_kgm2: 0.0,
            },
            BodySpec {
                segment: Segment::Shank,
                mass_kg: 0.05,
                position_frac: 0.125 / 0.5,
                inertia_kgm2: 0.0,
            },
        ]),
        hip_mass_kg: Some(0.5),
        kneeless: false,
        ..BodyPlan::default()
    };
    PassiveWalker::new(
        p,
        Layout {
            stance: StanceLeg::Segments,
            ..Layout::default()
        },
        bodies,
        SimOptions {
            stepper: tight_stepper(),
            ..SimOptions::default()
        },
    )
}

/// Hsu Chen's printed fixed point just after heel strike, from the true vertical:
/// q1 = 0.1877, q2 = q3 = −0.2884, q̇1 = −1.1014, q̇2 = q̇3 = −0.0399 (rad, rad/s).
/// From the slope normal (this crate) every angle is q + γ; rates are unchanged.
pub const HSU_CHEN_PRINTED: (f64, f64, f64, f64) = (0.1877, -0.2884, -1.1014, -0.0399);

/// The printed fixed point on this crate's section (θ = q1 + γ).
pub fn hsu_chen_section() -> SectionState {
    let (q1, _, q1d, q2d) = HSU_CHEN_PRINTED;
    SectionState::new(q1 + 0.0504, q1d, q2d)
}

/// The thesis's walker (default parameters, with its joint viscosity) in passive
/// mode on level ground.
pub fn thesis_passive() -> Result<PassiveWalker, PassiveError> {
    PassiveWalker::new(
        Params::default(),
        Layout::default(),
        BodyPlan::default(),
        SimOptions {
            stepper: tight_stepper(),
            ..SimOptions::default()
        },
    )
}

/// A start for the thesis's walker: the built-in walk's first swing (identical in
/// both modes) ended by a passive heel strike — the state just after it.
pub fn thesis_start(w: &PassiveWalker) -> Result<SectionState, PassiveError> {
    let mut o = w.options;
    o.stop_after_heel_strikes = Some(1);
    let mut sim = Simulation::with_bodies(
        w.params,
        w.layout.clone(),
        w.bodies.clone(),
        Gait::periodic_walk(),
        o,
    )?;
    sim.run_until(10.0)?;
    let s = sim.snapshot();
    if sim.heel_strikes() != 1 {
        return Err(PassiveError::Input(format!(
            "the built-in walk's first swing did not end in a heel strike: {:?}",
            sim.end_reason()
        )));
    }
    Ok(SectionState::from_state(&s.q_rad, &s.qdot_rad_s))
}
