//! The fallback of a diagnosis no built-in effect explains: the torque the data ask
//! for. For the hip and the knee, a smooth torque profile over swing time
//! ([`crate::effects::profile`]) is fitted by forward simulation on top of the
//! baseline, for each count in [`COUNTS`], started from the least-squares profile of the
//! joint's inverse-dynamics remainder; the count with the lowest BIC is kept.

use super::FailedCandidate;
use crate::effects::profile::{ProfileJoint, TorqueProfile, least_squares};
use crate::fit::{FitReport, Method, Problem, fit};
use crate::inverse::screen::trusted_samples;
use crate::inverse::{DEFAULT_CUTOFF_HZ, Kinematics, ModelUnderTest, swing_torques};
use crate::model::Model;
use crate::model::walker::{KNEE, Leg};
use rayon::prelude::*;
use serde::Serialize;

/// The coefficient counts tried per joint (the one with the lowest BIC is kept).
pub const COUNTS: [usize; 4] = [3, 4, 5, 6];

/// One joint's fitted profile, with the inverse-dynamics remainder it is drawn against.
#[derive(Debug, Clone, Serialize)]
pub struct ProfileFit {
    pub effect: &'static str,
    /// The count of [`COUNTS`] whose fit has the lowest BIC.
    pub coefficients: usize,
    pub span_s: f64,
    /// The fitted B-spline coefficients (N m).
    pub values_nm: Vec<f64>,
    pub rms_deg: f64,
    /// Against the baseline fit (negative: better).
    pub delta_bic: f64,
    /// From the first sample (s).
    pub time_s: Vec<f64>,
    /// The fitted profile at the sample times (N m, positive flexes).
    pub torque_nm: Vec<f64>,
    /// The joint's inverse-dynamics remainder under the baseline model (N m; 6 Hz).
    pub remainder_nm: Vec<f64>,
    /// The samples whose remainder the filter's end effects and the knee-lock leave
    /// alone (the ones the coefficient count was chosen on).
    pub trusted: Vec<bool>,
}

/// The profiles fitted when a diagnosis ends unexplained, best (lowest ΔBIC) first.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TorqueProfiles {
    pub fits: Vec<ProfileFit>,
    pub failed: Vec<FailedCandidate>,
}

type Remainders = (Vec<f64>, [(Vec<f64>, Vec<bool>); 2], Option<f64>);

/// The inverse-dynamics remainder of `base`'s data under its model, per joint, with
/// the trusted samples of each joint (the knee's end at its lock), the sample times
/// from the first sample and the measured knee-lock (s from the first sample).
fn remainders(base: &Problem) -> Result<Remainders, String> {
    let kin = Kinematics::of(&base.data, Some(DEFAULT_CUTOFF_HZ)).map_err(|e| e.to_string())?;
    let under = Model {
        params: base.params,
        layout: base.layout.clone(),
        bodies: base.bodies.clone(),
    };
    let model = ModelUnderTest::new(&under, &base.effects).map_err(|e| e.to_string())?;
    let s = swing_torques(&kin, &model, Leg::Right).map_err(|e| e.to_string())?;
    let trusted = trusted_samples(&kin);
    let mut knee_trusted = trusted.clone();
    if let Some(l) = kin.knee_lock {
        knee_trusted[l..].iter_mut().for_each(|t| *t = false);
    }
    let t0 = kin.time_s[0];
    let time: Vec<f64> = kin.time_s.iter().map(|t| t - t0).collect();
    let lock_s = kin.knee_lock.map(|l| time[l]);
    Ok((
        time,
        [
            (s.remainder_nm.hip, trusted),
            (s.remainder_nm.knee, knee_trusted),
        ],
        lock_s,
    ))
}

/// Fit one joint's profile of `k` coefficients over `span_s` on top of the baseline,
/// started from the least-squares profile of the joint's remainder.
#[allow(clippy::too_many_arguments)]
fn fit_joint(
    base: &Problem,
    base_fit: &FitReport,
    joint: ProfileJoint,
    k: usize,
    span_s: f64,
    time_s: &[f64],
    remainder: &[f64],
    trusted: &[bool],
) -> Result<ProfileFit, String> {
    let (t, r): (Vec<f64>, Vec<f64>) = time_s
        .iter()
        .zip(remainder)
        .zip(trusted)
        .filter(|(_, ok)| **ok)
        .map(|((t, r), _)| (*t, *r))
        .unzip();
    let start = least_squares(k, &t, &r, span_s)
        .ok_or_else(|| format!("{} trusted samples are too few for a profile", t.len()))?;
    let profile = TorqueProfile::new(joint, k, span_s);
    let mut p = super::with_effect(base, &base_fit.fitted, std::sync::Arc::new(profile));
    let last = p.effects.len() - 1;
    let bounds = &p.effects[last].effect.params()[..k];
    let starts: Vec<f64> = start
        .iter()
        .zip(bounds)
        .map(|(c, b)| c.clamp(b.lower, b.upper))
        .collect();
    p.effects[last].values[..k].copy_from_slice(&starts);
    let rep = fit(&p, Method::LevenbergMarquardt).map_err(|e| e.to_string())?;
    let fitted = p.apply(&rep.fitted).map_err(|e| e.to_string())?;
    let values = fitted.effects[last].values.clone();
    let shape = TorqueProfile::new(joint, k, span_s);
    Ok(ProfileFit {
        effect: joint.effect_name(),
        coefficients: k,
        span_s,
        values_nm: values[..k].to_vec(),
        rms_deg: rep.rms_deg,
        delta_bic: rep.bic - base_fit.bic,
        time_s: time_s.to_vec(),
        torque_nm: time_s.iter().map(|t| shape.torque(&values, *t)).collect(),
        remainder_nm: remainder.to_vec(),
        trusted: trusted.to_vec(),
    })
}

/// The hip and knee torque profiles on top of the fitted baseline `base_fit` of
/// `base`, fitted in parallel.
pub fn fit_profiles(base: &Problem, base_fit: &FitReport) -> TorqueProfiles {
    let joints = [ProfileJoint::Hip, ProfileJoint::Knee];
    let failed_all = |error: String| TorqueProfiles {
        fits: Vec::new(),
        failed: joints
            .iter()
            .map(|j| FailedCandidate {
                effect: j.effect_name().to_string(),
                error: error.clone(),
            })
            .collect(),
    };
    let (time, per_joint, knee_lock_s) = match remainders(base) {
        Ok(r) => r,
        Err(e) => return failed_all(format!("no inverse dynamics: {e}")),
    };
    // The hip's profile spans the swing, the knee's the swing until the measured lock
    // (after which the lock, not the profile, holds the knee).
    let span_s = time[time.len() - 1];
    let knee_span_s = knee_lock_s.unwrap_or(span_s);
    // Every (joint, count) pair in parallel; per joint the count with the lowest BIC.
    let tries: Vec<(ProfileJoint, usize)> = joints
        .iter()
        .flat_map(|&j| COUNTS.map(|k| (j, k)))
        .collect();
    let fits: Vec<Result<ProfileFit, String>> = tries
        .par_iter()
        .map(|&(j, k)| {
            let (r, trusted) = &per_joint[usize::from(j.index() == KNEE)];
            let span_s = if j == ProfileJoint::Knee {
                knee_span_s
            } else {
                span_s
            };
            fit_joint(base, base_fit, j, k, span_s, &time, r, trusted)
        })
        .collect();
    let outcomes = joints.iter().map(|&j| {
        let mine = tries.iter().zip(&fits).filter(|((jj, _), _)| *jj == j);
        let best = mine
            .clone()
            .filter_map(|(_, f)| f.as_ref().ok())
            .min_by(|a, b| a.delta_bic.total_cmp(&b.delta_bic));
        match best {
            Some(f) => Ok(f.clone()),
            None => Err(FailedCandidate {
                effect: j.effect_name().to_string(),
                error: mine
                    .filter_map(|(_, f)| f.as_ref().err().cloned())
                    .next()
                    .unwrap_or_default(),
            }),
        }
    });
    let mut out = TorqueProfiles::default();
    for o in outcomes {
        match o {
            Ok(f) => out.fits.push(f),
            Err(f) => out.failed.push(f),
        }
    }
    out.fits.sort_by(|a, b| a.delta_bic.total_cmp(&b.delta_bic));
    out
}
