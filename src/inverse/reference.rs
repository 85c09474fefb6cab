//! Agreement of the inverse dynamics with the joint moments another tool computed on
//! the same trial (a C3D file's Plug-in Gait `LHipMoment`, `LKneeMoment`, …; an
//! OpenSim inverse-dynamics result, [`super::opensim_id`]).
//!
//! Plug-in Gait stores the sagittal **internal** moment per kilogram of body mass,
//! positive for hip and knee extension ([`crate::data::plugin_gait`]); walkcycle's
//! torques are positive when they flex the joint. So the reference, in walkcycle's
//! sign, is −(stored moment) × body mass. The comparison uses the net torque
//! (`torque_nm`, what any inverse dynamics reports: inertia + velocity + gravity),
//! the hip and knee of the swinging leg, over the samples that are both trusted
//! ([`super::screen::trusted_samples`]) and present in the reference: once against the
//! stored moments as they are, once against them low-passed by the same zero-lag
//! filter as the angles (over the run of the trial's samples that have them), so that
//! both series have the same bandwidth.

use super::SwingTorques;
use crate::data::ReferenceMoments;
use crate::model::walker::{HIP, KNEE};
use crate::signal::Butterworth2;
use serde::Serialize;

/// How one joint's torque agrees with the reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointAgreement {
    /// Pearson correlation over the compared samples; None when either series is
    /// constant there or fewer than 3 samples are compared.
    pub correlation: Option<f64>,
    /// Range (max − min) of walkcycle's torque over the range of the reference's, both
    /// in N m; None when the reference is constant.
    pub amplitude_ratio: Option<f64>,
    /// Compared samples.
    pub samples: usize,
    /// The same against the reference low-passed by the angles' filter (None when the
    /// angles were not filtered or the reference's run of samples is too short).
    pub filtered: Option<FilteredAgreement>,
}

/// Correlation and amplitude ratio against the reference at the angles' bandwidth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FilteredAgreement {
    pub correlation: Option<f64>,
    pub amplitude_ratio: Option<f64>,
}

/// The comparison of one swing with the reference moments of its leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceAgreement {
    /// The reference's own convention, as its reader states it.
    pub convention: String,
    /// The body mass the per-kilogram reference is multiplied by (the model's, kg).
    pub body_mass_kg: f64,
    pub hip: JointAgreement,
    pub knee: JointAgreement,
}

/// Pearson correlation of two equally long series (None if either is constant or
/// there are fewer than 3 values).
pub fn correlation(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len());
    if n < 3 {
        return None;
    }
    let mean = |x: &[f64]| x[..n].iter().sum::<f64>() / n as f64;
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (da, db) = (a[k] - ma, b[k] - mb);
        sab += da * db;
        saa += da * da;
        sbb += db * db;
    }
    (saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
}

fn range(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    hi - lo
}

fn amplitude_ratio(ours: &[f64], reference: &[f64]) -> Option<f64> {
    let r = range(reference);
    (reference.len() >= 2 && r > 0.0).then(|| range(ours) / r)
}

fn agreement(ours: &[f64], reference: &[f64], filtered: Option<&[f64]>) -> JointAgreement {
    JointAgreement {
        correlation: correlation(ours, reference),
        amplitude_ratio: amplitude_ratio(ours, reference),
        samples: ours.len(),
        filtered: filtered.map(|f| FilteredAgreement {
            correlation: correlation(ours, f),
            amplitude_ratio: amplitude_ratio(ours, f),
        }),
    }
}

/// `x` low-passed by `filter` over each run of consecutive valid samples that reaches
/// into `span`; a run too short to filter gives None there, as do invalid samples.
fn filtered_runs(
    x: &[f64],
    valid: &[bool],
    span: std::ops::Range<usize>,
    filter: &Butterworth2,
) -> Vec<Option<f64>> {
    let mut out = vec![None; x.len()];
    let mut k = span.start;
    while k < span.end.min(x.len()) {
        if !valid[k] {
            k += 1;
            continue;
        }
        let (mut lo, mut hi) = (k, k);
        while lo > 0 && valid[lo - 1] {
            lo -= 1;
        }
        while hi + 1 < x.len() && valid[hi + 1] {
            hi += 1;
        }
        if let Ok(f) = filter.filtfilt(&x[lo..=hi]) {
            for (i, v) in f.into_iter().enumerate() {
                out[lo + i] = Some(v);
            }
        }
        k = hi + 1;
    }
    out
}

/// Compare `swing` with `reference` (the swinging leg's moments over the whole trial);
/// `first_sample` is the index in the trial of the swing's first sample, `trusted` the
/// swing's samples whose torques the filter's end effects leave alone and `filter` the
/// angles' low-pass at the trial's rate (None: the angles were not filtered, and the
/// reference is compared only as stored).
pub fn compare(
    swing: &SwingTorques,
    trusted: &[bool],
    reference: &ReferenceMoments,
    first_sample: usize,
    body_mass_kg: f64,
    filter: Option<Butterworth2>,
) -> ReferenceAgreement {
    // Internal, extension positive, per kg → walkcycle's sign (flexing positive), N m.
    let nm = |per_kg: &[f64]| -> Vec<f64> { per_kg.iter().map(|v| -v * body_mass_kg).collect() };
    let along = TrialReference {
        hip_nm: &nm(&reference.hip_nm_per_kg),
        knee_nm: &nm(&reference.knee_nm_per_kg),
        valid: &reference.valid,
    };
    let [hip, knee] = compare_nm(swing, trusted, &along, first_sample, filter);
    ReferenceAgreement {
        convention: reference.convention.clone(),
        body_mass_kg,
        hip,
        knee,
    }
}

/// Another tool's hip and knee moments of one leg over a whole trial, one value per
/// trial sample, already in walkcycle's sign (positive flexing) and N m.
#[derive(Debug, Clone, Copy)]
pub struct TrialReference<'a> {
    pub hip_nm: &'a [f64],
    pub knee_nm: &'a [f64],
    /// False where the tool gave no moment.
    pub valid: &'a [bool],
}

/// The hip's and the knee's agreement of `swing` with `reference` over the swing's
/// samples that are trusted and valid in the reference (see [`compare`]).
pub fn compare_nm(
    swing: &SwingTorques,
    trusted: &[bool],
    reference: &TrialReference,
    first_sample: usize,
    filter: Option<Butterworth2>,
) -> [JointAgreement; 2] {
    let n = swing.time_s.len();
    let used: Vec<usize> = (0..n)
        .filter(|&k| trusted[k] && reference.valid.get(first_sample + k) == Some(&true))
        .collect();
    let span = first_sample..first_sample + n;
    let joint = |j: usize, theirs_nm: &[f64]| {
        let ours: Vec<f64> = used.iter().map(|&k| swing.torque_nm.joint(j)[k]).collect();
        let theirs: Vec<f64> = used.iter().map(|&k| theirs_nm[first_sample + k]).collect();
        let filtered: Option<Vec<f64>> = filter.as_ref().and_then(|f| {
            let runs = filtered_runs(theirs_nm, reference.valid, span.clone(), f);
            used.iter().map(|&k| runs[first_sample + k]).collect()
        });
        agreement(&ours, &theirs, filtered.as_deref())
    };
    [joint(HIP, reference.hip_nm), joint(KNEE, reference.knee_nm)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_is_one_for_a_scaled_copy_and_minus_one_for_a_flipped_one() {
        let a: Vec<f64> = (0..20).map(|k| (k as f64 * 0.3).sin()).collect();
        let b: Vec<f64> = a.iter().map(|v| 3.0 * v + 1.0).collect();
        let c: Vec<f64> = a.iter().map(|v| -v).collect();
        assert!((correlation(&a, &b).unwrap() - 1.0).abs() < 1e-12);
        assert!((correlation(&a, &c).unwrap() + 1.0).abs() < 1e-12);
        assert_eq!(correlation(&a, &[1.0; 20]), None);
        let g = agreement(&b, &a, None);
        assert!((g.amplitude_ratio.unwrap() - 3.0).abs() < 1e-12);
    }
}
