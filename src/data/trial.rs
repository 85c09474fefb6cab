//! A whole walking trial as a gait lab records it, before it is cut into swings.
//!
//! Every reader of a lab format (OpenSim `.mot`/`.sto`/`.trc`, C3D) ends in a [`Trial`]:
//! one clock, and for each leg the three absolute segment angles the model needs,
//! measured in the plane of progression. Gait events and swings are found from a
//! `Trial` alone, whatever file it came from.
//!
//! Conventions (the model's): angles in radians from the vertical, counter-clockwise
//! positive when the subject walks towards +x of the plane of progression; positions in
//! metres in that plane, x forward along the progression, y up. A swing of leg L uses
//! L's thigh and shank as σ and φ and the other leg's hip → ankle line as θ.

use serde::{Deserialize, Serialize};

use super::markers::SubjectSegments;
use crate::model::walker::Leg;

/// The file format a trial was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialFormat {
    Csv,
    Mot,
    Sto,
    Trc,
    C3d,
}

/// How the segment angles of a trial were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleSource {
    /// OpenSim generalised coordinates (inverse-kinematics output).
    Coordinates,
    /// Joint centres computed from marker trajectories.
    Markers,
    /// Plug-in Gait's own angle outputs stored in the file.
    PluginGaitAngles,
}

/// What happened at a gait event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GaitEventKind {
    /// Initial contact (heel strike).
    FootStrike,
    /// Toe-off.
    FootOff,
}

/// One gait event on the file's clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaitEvent {
    pub leg: Leg,
    pub kind: GaitEventKind,
    pub time_s: f64,
}

/// One leg's kinematics over the whole trial, one value per sample of [`Trial::time_s`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LegKinematics {
    /// The line from the hip to the ankle, from the vertical (θ when this leg stands).
    pub leg_rad: Vec<f64>,
    /// The thigh, hip to knee, from the vertical (σ when this leg swings).
    pub thigh_rad: Vec<f64>,
    /// The shank, knee to ankle, from the vertical (φ when this leg swings).
    pub shank_rad: Vec<f64>,
    /// False where a marker or coordinate the angles need is missing (a gap: the angles
    /// there are meaningless and must not be used).
    pub valid: Vec<bool>,
    /// Heel and toe in the plane of progression (x forward, y up; m), where the source
    /// has them; used by the kinematic event detector.
    pub heel_m: Option<Vec<[f64; 2]>>,
    pub toe_m: Option<Vec<[f64; 2]>>,
    /// The ankle joint centre in the plane of progression (m), where the source has
    /// joint centres: the foot-strike point of the event detector without a heel marker.
    pub ankle_m: Option<Vec<[f64; 2]>>,
    /// With foot positions: false where a foot point above (ankle, heel, toe) is not
    /// seen; empty without them.
    pub foot_valid: Vec<bool>,
}

/// One force plate's signals on its own clock (analog rate).
#[derive(Debug, Clone, PartialEq)]
pub struct ForcePlate {
    /// How the file names the plate (`1`, `ground_force`, `1_ground_force`, ...).
    pub label: String,
    /// Sample times on the trial's clock, s.
    pub time_s: Vec<f64>,
    /// Vertical ground reaction force, N, positive upwards (the floor pushing on the foot).
    pub vertical_n: Vec<f64>,
    /// Centre of pressure in the plane of progression (x forward, y up; m) where the
    /// source gives it; NaN-free, samples without load may hold any finite value.
    pub cop_m: Option<Vec<[f64; 2]>>,
}

/// Sagittal joint moments another tool computed for one leg (for comparison with
/// walkcycle's inverse dynamics), one value per sample of [`Trial::time_s`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReferenceMoments {
    /// Which tool and convention the values follow (e.g. "Plug-in Gait, N m/kg, ...").
    pub convention: String,
    pub hip_nm_per_kg: Vec<f64>,
    pub knee_nm_per_kg: Vec<f64>,
    pub ankle_nm_per_kg: Vec<f64>,
    /// False where the tool gave no moment (a gap: the values there are meaningless).
    pub valid: Vec<bool>,
}

/// The subject's body mass as the file records it (the default of the torques' per
/// kilogram normalisation).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileBodyMass {
    pub kg: f64,
    /// Where the file keeps it, e.g. `PROCESSING:Bodymass` of a C3D file.
    pub parameter: String,
}

/// A whole walking trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// The file it was read from, as given.
    pub path: String,
    pub format: TrialFormat,
    /// Kinematic sample rate, Hz.
    pub rate_hz: f64,
    /// Sample times on the file's own clock, s, strictly increasing.
    pub time_s: Vec<f64>,
    pub angles_from: AngleSource,
    /// Indexed by [`Leg`] as `usize` (left 0, right 1).
    pub legs: [LegKinematics; 2],
    /// The file's own gait events (e.g. C3D EVENT), sorted by time; empty if it has none.
    pub events: Vec<GaitEvent>,
    /// Force plates stored in the file or read from a separate ground-reaction file.
    pub force_plates: Vec<ForcePlate>,
    /// Joint moments another tool stored in the file, per leg, if any.
    pub reference_moments: Option<[ReferenceMoments; 2]>,
    /// Analog channels besides the force plates' (EMG), on the trial's clock; a C3D
    /// file's ANALOG group, or an EMG table read with the trial.
    pub analog: Vec<super::emg::AnalogChannel>,
    /// The subject's segments as the joint centres measure them (trials from markers).
    pub subject: Option<SubjectSegments>,
    /// The subject's body mass, where the file records it.
    pub body_mass: Option<FileBodyMass>,
    /// What the reader did that is worth knowing but not an error.
    pub notes: Vec<String>,
}

impl Trial {
    /// One leg's kinematics.
    pub fn leg(&self, leg: Leg) -> &LegKinematics {
        &self.legs[leg as usize]
    }

    /// Number of kinematic samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True if the trial has no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}
