//! Where a measured swing breaks what the model assumes of the stance leg.
//!
//! The walker stands on a straight leg: its hip moves on a circle of radius L (the leg's
//! length) about a fixed stance ankle. A swing of a trial carries the stance leg's own
//! thigh and shank, so both assumptions can be checked: crouch gait stands on a knee
//! flexed 55–80°, and the hip then comes closer to the ankle than a straight leg allows.
//! The fit still runs; its result says the model was held against data it cannot be.

use serde::Serialize;
use std::fmt;

use super::opensim::leg_name;
use super::swings::{Swing, other};
use super::trial::Trial;

/// The stance knee's mean flexion over the swing beyond which the straight stance leg is
/// said to be broken, deg: normal walking flexes the stance knee 15–20° in loading
/// response and about 5° in mid stance (Perry & Burnfield 2010; OpenSim's example trial:
/// means of 10°, peaks of 22–25° as the swing starts); crouch gait 30° and more.
pub const STANCE_KNEE_LIMIT_DEG: f64 = 20.0;
/// How far (fraction of the leg's length) the hip may come nearer the stance ankle than
/// the straight leg's circle before it is said to leave it (3 %: a knee flexed about 28°).
pub const HIP_CIRCLE_LIMIT_FRAC: f64 = 0.03;

/// An assumption of the model the measured stance leg breaks.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BrokenAssumption {
    /// The stance knee is flexed beyond [`STANCE_KNEE_LIMIT_DEG`] on average over the swing.
    StanceKneeFlexed {
        leg: &'static str,
        max_deg: f64,
        mean_deg: f64,
        limit_deg: f64,
    },
    /// The hip comes nearer the stance ankle than the straight leg's circle allows.
    HipOffCircle {
        leg: &'static str,
        /// The largest shortfall of the hip → ankle distance, fraction of the leg length.
        max_shortfall_frac: f64,
        limit_frac: f64,
    },
}

impl fmt::Display for BrokenAssumption {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::StanceKneeFlexed {
                leg,
                max_deg,
                mean_deg,
                limit_deg,
            } => write!(
                f,
                "the model's stance leg is straight, but the measured stance ({leg}) knee is \
                 flexed by {mean_deg:.1} deg on average over the swing (up to {max_deg:.1} \
                 deg), beyond {limit_deg} deg: the fitted effects stand in for a stance leg \
                 the model does not have"
            ),
            Self::HipOffCircle {
                leg,
                max_shortfall_frac,
                limit_frac,
            } => write!(
                f,
                "the model's hip moves on a circle of the leg's length about the stance \
                 ankle, but the measured hip comes up to {:.1} % of the leg length nearer \
                 the stance ({leg}) ankle (beyond {:.0} %)",
                100.0 * max_shortfall_frac,
                100.0 * limit_frac
            ),
        }
    }
}

/// The assumptions the stance leg of a trial's swing breaks (none for a swing without
/// samples). `thigh_length_frac` draws the leg as the trial's reader drew it.
pub fn broken_assumptions(
    trial: &Trial,
    s: &Swing,
    thigh_length_frac: f64,
) -> Vec<BrokenAssumption> {
    let stance_leg = other(s.leg);
    let stance = trial.leg(stance_leg);
    let samples: Vec<usize> = (s.first_sample..s.end_sample)
        .filter(|&i| stance.valid[i])
        .collect();
    if samples.is_empty() {
        return Vec::new();
    }
    let leg = leg_name(stance_leg);
    let mut out = Vec::new();
    // Knee flexion is thigh − shank (σ − φ on the swing side).
    let flexion_deg: Vec<f64> = samples
        .iter()
        .map(|&i| (stance.thigh_rad[i] - stance.shank_rad[i]).to_degrees())
        .collect();
    let mean_deg = flexion_deg.iter().sum::<f64>() / flexion_deg.len() as f64;
    if mean_deg > STANCE_KNEE_LIMIT_DEG {
        out.push(BrokenAssumption::StanceKneeFlexed {
            leg,
            max_deg: flexion_deg.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v)),
            mean_deg,
            limit_deg: STANCE_KNEE_LIMIT_DEG,
        });
    }
    // Hip → ankle distance of thigh and shank drawn with lengths L1 : L2, over L.
    let (l1, l2) = (thigh_length_frac, 1.0 - thigh_length_frac);
    let max_shortfall_frac = samples
        .iter()
        .map(|&i| {
            let (a, b) = (stance.thigh_rad[i], stance.shank_rad[i]);
            let (x, y) = (l1 * a.sin() + l2 * b.sin(), l1 * a.cos() + l2 * b.cos());
            1.0 - x.hypot(y)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    if max_shortfall_frac > HIP_CIRCLE_LIMIT_FRAC {
        out.push(BrokenAssumption::HipOffCircle {
            leg,
            max_shortfall_frac,
            limit_frac: HIP_CIRCLE_LIMIT_FRAC,
        });
    }
    out
}
