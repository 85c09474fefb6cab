//! OpenSim's inverse-dynamics result as a reference for the swing leg: the generalized
//! forces `.sto` its InverseDynamicsTool writes (`hip_flexion_r_moment`,
//! `knee_angle_r_moment`, …, N m), held against walkcycle's net hip and knee torques
//! of the same trial's swings ([`super::reference::compare_nm`]).
//!
//! OpenSim's generalized force is positive in its coordinate's positive direction:
//! `hip_flexion` is positive in flexion, as walkcycle's hip torque; `knee_angle` is
//! negative in flexion, so walkcycle's knee torque (positive flexing) is the negated
//! `knee_angle` moment. The rows are matched to the trial's samples by time (within a
//! quarter of the trial's sample period); a trial sample without a row has no
//! reference there. The result is compared as stored: OpenSim's tool has already
//! low-passed the coordinates it differentiated (`lowpass_cutoff_frequency_for_coordinates`).

use super::SwingTorques;
use super::reference::{JointAgreement, TrialReference, compare_nm};
use crate::data::storage::{StorageError, read_storage};
use serde::Serialize;
use std::path::Path;
use thiserror::Error;

/// What OpenSim's result is said to be, in the documents.
pub const CONVENTION: &str = "OpenSim inverse dynamics (generalized forces, N m): \
    hip = hip_flexion moment, knee = -(knee_angle moment), positive flexing";

/// Why an OpenSim inverse-dynamics file cannot serve as the reference.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OpenSimIdError {
    #[error(transparent)]
    Storage(#[from] StorageError),
    #[error(
        "{path}: no column '{column}' (an OpenSim inverse-dynamics result has \
         hip_flexion_r_moment, knee_angle_r_moment, hip_flexion_l_moment, \
         knee_angle_l_moment; this file has: {found})"
    )]
    MissingColumn {
        path: String,
        column: String,
        found: String,
    },
    #[error(
        "{path}: its rows ({first_s}-{last_s} s) meet none of the trial's samples \
         ({trial_first_s}-{trial_last_s} s): not the inverse dynamics of this trial"
    )]
    NoOverlap {
        path: String,
        first_s: f64,
        last_s: f64,
        trial_first_s: f64,
        trial_last_s: f64,
    },
}

/// One leg's OpenSim moments on the trial's samples, in walkcycle's sign.
#[derive(Debug, Clone, PartialEq)]
pub struct LegMoments {
    pub hip_nm: Vec<f64>,
    pub knee_nm: Vec<f64>,
    /// False where the file has no row at the trial's sample.
    pub valid: Vec<bool>,
}

impl LegMoments {
    pub fn reference(&self) -> TrialReference<'_> {
        TrialReference {
            hip_nm: &self.hip_nm,
            knee_nm: &self.knee_nm,
            valid: &self.valid,
        }
    }
}

/// An OpenSim inverse-dynamics result on a trial's clock.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenSimMoments {
    pub path: String,
    /// Indexed by [`crate::model::walker::Leg`] as `usize` (left 0, right 1).
    pub legs: [LegMoments; 2],
    /// Trial samples that found a row.
    pub matched: usize,
}

/// Read `path` and put its swing-leg moments on the trial's sample times `time_s`
/// (evenly sampled at `rate_hz`).
pub fn read_opensim_id(
    path: &Path,
    time_s: &[f64],
    rate_hz: f64,
) -> Result<OpenSimMoments, OpenSimIdError> {
    let sto = read_storage(path)?;
    let label = path.display().to_string();
    let column = |name: String| -> Result<&[f64], OpenSimIdError> {
        sto.column(&name)
            .ok_or_else(|| OpenSimIdError::MissingColumn {
                path: label.clone(),
                column: name,
                found: sto.labels.join(", "),
            })
    };
    let rows = sto.time_s();
    let tolerance_s = 0.25 / rate_hz;
    // The row at each trial sample: both clocks increase, so one pass.
    let mut row_of = Vec::with_capacity(time_s.len());
    let mut r = 0;
    for &t in time_s {
        while r + 1 < rows.len() && rows[r] < t - tolerance_s {
            r += 1;
        }
        row_of.push(((rows[r] - t).abs() <= tolerance_s).then_some(r));
    }
    let matched = row_of.iter().flatten().count();
    if matched == 0 {
        return Err(OpenSimIdError::NoOverlap {
            path: label,
            first_s: rows[0],
            last_s: rows[rows.len() - 1],
            trial_first_s: time_s.first().copied().unwrap_or_default(),
            trial_last_s: time_s.last().copied().unwrap_or_default(),
        });
    }
    let leg = |side: &str| -> Result<LegMoments, OpenSimIdError> {
        let hip = column(format!("hip_flexion_{side}_moment"))?;
        let knee = column(format!("knee_angle_{side}_moment"))?;
        let on_trial = |x: &[f64], sign: f64| -> Vec<f64> {
            row_of
                .iter()
                .map(|r| r.map_or(0.0, |r| sign * x[r]))
                .collect()
        };
        Ok(LegMoments {
            hip_nm: on_trial(hip, 1.0),
            knee_nm: on_trial(knee, -1.0),
            valid: row_of.iter().map(|r| r.is_some()).collect(),
        })
    };
    // In the order of `Leg as usize`: left, right.
    let legs = [leg("l")?, leg("r")?];
    Ok(OpenSimMoments {
        path: label,
        legs,
        matched,
    })
}

/// How one swing agrees with OpenSim's result for its leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OpenSimAgreement {
    pub path: String,
    pub convention: &'static str,
    pub hip: JointAgreement,
    pub knee: JointAgreement,
}

impl OpenSimMoments {
    /// `swing` (of its leg, starting at the trial's sample `first_sample`, trusted
    /// where `trusted`) against this result.
    pub fn compare(
        &self,
        swing: &SwingTorques,
        trusted: &[bool],
        first_sample: usize,
    ) -> OpenSimAgreement {
        let leg = &self.legs[swing.leg as usize];
        let [hip, knee] = compare_nm(swing, trusted, &leg.reference(), first_sample, None);
        OpenSimAgreement {
            path: self.path.clone(),
            convention: CONVENTION,
            hip,
            knee,
        }
    }
}
