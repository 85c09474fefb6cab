//! OpenSim inverse-kinematics coordinates and ground reaction forces as a [`Trial`].
//!
//! Coordinates → segment angles (OpenSim's ground frame: x forward, y up, z to the
//! subject's right; a rotation about z is counter-clockwise seen from the right, the
//! model's sign when the subject walks towards +x):
//!
//! - thigh σ = pelvis_tilt + hip_flexion
//! - shank φ = σ + knee_angle, with knee_angle negative in flexion (gait2354, gait2392,
//!   Gait10dof18musc); Rajagopal 2015 counts the knee positive in flexion, φ = σ − knee_angle
//! - leg line (hip → ankle) from thigh and shank drawn with lengths L1 : L2 =
//!   `thigh_length_frac` : 1 − `thigh_length_frac` (the walker's proportions, 0.42 by
//!   default): ankle − hip = L1 (sin σ, −cos σ) + L2 (sin φ, −cos φ).
//!
//! Pelvis list and rotation (3-D models) are not used: the projection holds while they
//! stay small, as they do in straight walking.

use std::path::Path;

use thiserror::Error;

use super::storage::{Storage, StorageError, read_storage};
use super::trial::{AngleSource, ForcePlate, LegKinematics, Trial, TrialFormat};
use crate::model::walker::Leg;

/// The OpenSim model a coordinate file comes from: its knee sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordinateModel {
    /// gait2354, gait2392, Gait10dof18musc: `knee_angle` negative in flexion.
    Gait2392,
    /// Rajagopal 2015: `knee_angle` positive in flexion.
    Rajagopal,
}

impl CoordinateModel {
    fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "gait2392" | "gait2354" | "gait10dof18musc" => Some(Self::Gait2392),
            "rajagopal" | "rajagopal2015" => Some(Self::Rajagopal),
            _ => None,
        }
    }

    /// +1 when knee_angle is negative in flexion, −1 when positive.
    fn knee_sign(self) -> f64 {
        match self {
            Self::Gait2392 => 1.0,
            Self::Rajagopal => -1.0,
        }
    }
}

/// Which columns hold the coordinates the angles need.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CoordinateColumns {
    pub model: CoordinateModel,
    pub pelvis_tilt: String,
    /// Indexed by [`Leg`] (left 0, right 1).
    pub hip_flexion: [String; 2],
    pub knee_angle: [String; 2],
}

impl Default for CoordinateColumns {
    /// The names shared by gait2354, gait2392, Gait10dof18musc and Rajagopal 2015.
    fn default() -> Self {
        Self {
            model: CoordinateModel::Gait2392,
            pelvis_tilt: "pelvis_tilt".into(),
            hip_flexion: ["hip_flexion_l".into(), "hip_flexion_r".into()],
            knee_angle: ["knee_angle_l".into(), "knee_angle_r".into()],
        }
    }
}

/// The keys `--columns` takes.
pub const COLUMN_KEYS: &[&str] = &[
    "model",
    "pelvis_tilt",
    "hip_flexion_l",
    "hip_flexion_r",
    "knee_angle_l",
    "knee_angle_r",
];

/// Why a `--columns` mapping was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ColumnsError {
    #[error("'{item}': expected KEY=COLUMN (keys: {keys})", keys = COLUMN_KEYS.join(", "))]
    NotKeyValue { item: String },
    #[error("unknown key '{key}' (keys: {keys})", keys = COLUMN_KEYS.join(", "))]
    UnknownKey { key: String },
    #[error("model '{value}': expected gait2354, gait2392, gait10dof18musc or rajagopal")]
    UnknownModel { value: String },
}

impl CoordinateColumns {
    /// Parse `KEY=COLUMN,...` over the defaults, e.g.
    /// `pelvis_tilt=pelvis_tilt,hip_flexion_l=hip_l,model=rajagopal`.
    pub fn parse(spec: &str) -> Result<Self, ColumnsError> {
        let mut c = Self::default();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, value) = item
                .split_once('=')
                .map(|(k, v)| (k.trim(), v.trim()))
                .filter(|(_, v)| !v.is_empty())
                .ok_or_else(|| ColumnsError::NotKeyValue { item: item.into() })?;
            let slot = match key {
                "model" => {
                    c.model = CoordinateModel::parse(value).ok_or_else(|| {
                        ColumnsError::UnknownModel {
                            value: value.into(),
                        }
                    })?;
                    continue;
                }
                "pelvis_tilt" => &mut c.pelvis_tilt,
                "hip_flexion_l" => &mut c.hip_flexion[0],
                "hip_flexion_r" => &mut c.hip_flexion[1],
                "knee_angle_l" => &mut c.knee_angle[0],
                "knee_angle_r" => &mut c.knee_angle[1],
                _ => return Err(ColumnsError::UnknownKey { key: key.into() }),
            };
            *slot = value.to_string();
        }
        Ok(c)
    }

    /// Every column name, in a fixed order.
    fn names(&self) -> [&str; 5] {
        [
            &self.pelvis_tilt,
            &self.hip_flexion[0],
            &self.hip_flexion[1],
            &self.knee_angle[0],
            &self.knee_angle[1],
        ]
    }
}

/// Why an OpenSim file could not be made into a trial.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OpenSimError {
    #[error(transparent)]
    Storage(#[from] StorageError),

    #[error(
        "{path}: missing coordinate{s} {missing} (give the names with --columns, e.g. \
         --columns pelvis_tilt=NAME,hip_flexion_l=NAME); the file has: {present}",
        s = if missing.contains(',') { "s" } else { "" }
    )]
    MissingCoordinates {
        path: String,
        missing: String,
        present: String,
    },

    #[error(
        "{path}: the header does not say whether angles are in degrees (inDegrees=yes|no); \
         add the line to the header"
    )]
    UnknownAngleUnit { path: String },

    #[error("{path}: too few samples ({rows}); a trial needs at least {min}")]
    TooFewSamples {
        path: String,
        rows: usize,
        min: usize,
    },

    #[error(
        "{path}: no force plate: no columns ending in force_vy (e.g. ground_force_vy, \
         1_ground_force_vy); the file has: {present}"
    )]
    NoForcePlate { path: String, present: String },

    #[error("{path}: force plate '{plate}': missing column{s} {missing}", s = if missing.contains(',') { "s" } else { "" })]
    IncompletePlate {
        path: String,
        plate: String,
        missing: String,
    },

    #[error(
        "{path}: line {line}, column '{column}': {value} is not a finite force; force plates \
         must not have gaps"
    )]
    NonFiniteForce {
        path: String,
        line: usize,
        column: String,
        value: f64,
    },
}

/// What the coordinate reader found worth saying (kept as the trial's notes).
#[derive(Debug, Clone, PartialEq)]
pub enum CoordinateNote {
    /// Angles labelled degrees that never leave ±π: almost certainly radians.
    LooksLikeRadians { largest_deg: f64 },
    /// The knee bends to the positive side: the wrong `model` for the knee sign.
    KneeSignLooksWrong { leg: Leg, median_flexion_deg: f64 },
    /// Samples where a coordinate is NaN: gaps.
    Gaps { samples: usize },
    /// Sampling not uniform: the rate is the mean.
    UnevenSampling { min_step_s: f64, max_step_s: f64 },
}

impl std::fmt::Display for CoordinateNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::LooksLikeRadians { largest_deg } => write!(
                f,
                "warning: the header says inDegrees=yes but no hip or knee angle exceeds \
                 {largest_deg:.3} deg; walking bends the knee by tens of degrees, so the \
                 values look like radians labelled degrees (fix the header: inDegrees=no)"
            ),
            Self::KneeSignLooksWrong {
                leg,
                median_flexion_deg,
            } => write!(
                f,
                "warning: the {} knee's median flexion is {median_flexion_deg:.1} deg \
                 (hyperextended): its sign looks reversed; for a model that counts the knee \
                 positive in flexion give --columns model=rajagopal",
                leg_name(*leg)
            ),
            Self::Gaps { samples } => write!(
                f,
                "{samples} samples have a NaN coordinate: they are gaps, never angles"
            ),
            Self::UnevenSampling {
                min_step_s,
                max_step_s,
            } => write!(
                f,
                "sample steps range from {min_step_s} s to {max_step_s} s; the rate given is \
                 the mean"
            ),
        }
    }
}

/// `left` or `right`.
pub fn leg_name(leg: Leg) -> &'static str {
    match leg {
        Leg::Left => "left",
        Leg::Right => "right",
    }
}

/// The fewest samples a trial may have.
pub const MIN_TRIAL_SAMPLES: usize = 10;

/// The hip → ankle line's angle from the vertical, from the thigh and shank angles.
pub fn leg_line_rad(thigh_rad: f64, shank_rad: f64, thigh_length_frac: f64) -> f64 {
    let (l1, l2) = (thigh_length_frac, 1.0 - thigh_length_frac);
    let dx = l1 * thigh_rad.sin() + l2 * shank_rad.sin();
    let dy = -l1 * thigh_rad.cos() - l2 * shank_rad.cos();
    dx.atan2(-dy)
}

/// Read a coordinates file (IK `.mot`, `.sto`) as a trial. `format` says which extension
/// it came with.
pub fn read_coordinates(
    path: &Path,
    format: TrialFormat,
    columns: &CoordinateColumns,
    thigh_length_frac: f64,
) -> Result<Trial, OpenSimError> {
    let s = read_storage(path)?;
    coordinates_trial(&s, format, columns, thigh_length_frac)
}

/// A trial from a parsed coordinates file.
pub fn coordinates_trial(
    s: &Storage,
    format: TrialFormat,
    columns: &CoordinateColumns,
    thigh_length_frac: f64,
) -> Result<Trial, OpenSimError> {
    let names = columns.names();
    let missing: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| s.column(n).is_none())
        .collect();
    if !missing.is_empty() {
        return Err(OpenSimError::MissingCoordinates {
            path: s.path.clone(),
            missing: missing.join(", "),
            present: s.labels[1..].join(", "),
        });
    }
    let in_degrees = s.in_degrees.ok_or_else(|| OpenSimError::UnknownAngleUnit {
        path: s.path.clone(),
    })?;
    let n = s.rows();
    if n < MIN_TRIAL_SAMPLES {
        return Err(OpenSimError::TooFewSamples {
            path: s.path.clone(),
            rows: n,
            min: MIN_TRIAL_SAMPLES,
        });
    }
    let to_rad = |v: f64| if in_degrees { v.to_radians() } else { v };
    let col = |name: &str| s.column(name).expect("checked above");
    let pelvis = col(&columns.pelvis_tilt);
    let knee_sign = columns.model.knee_sign();
    let mut notes: Vec<CoordinateNote> = Vec::new();
    let mut gap_samples = 0;
    let mut legs: [LegKinematics; 2] = Default::default();
    for leg in [Leg::Left, Leg::Right] {
        let hip = col(&columns.hip_flexion[leg as usize]);
        let knee = col(&columns.knee_angle[leg as usize]);
        let k = &mut legs[leg as usize];
        for i in 0..n {
            let ok = pelvis[i].is_finite() && hip[i].is_finite() && knee[i].is_finite();
            let (thigh, shank) = if ok {
                let thigh = to_rad(pelvis[i] + hip[i]);
                (thigh, thigh + knee_sign * to_rad(knee[i]))
            } else {
                // A gap: finite placeholders, never used (valid is false).
                (0.0, 0.0)
            };
            k.thigh_rad.push(thigh);
            k.shank_rad.push(shank);
            k.leg_rad
                .push(leg_line_rad(thigh, shank, thigh_length_frac));
            k.valid.push(ok);
        }
        let mut flexion_deg: Vec<f64> = knee
            .iter()
            .filter(|v| v.is_finite())
            .map(|&v| -knee_sign * if in_degrees { v } else { v.to_degrees() })
            .collect();
        flexion_deg.sort_by(f64::total_cmp);
        if let Some(&median) = flexion_deg.get(flexion_deg.len() / 2)
            && median < -5.0
        {
            notes.push(CoordinateNote::KneeSignLooksWrong {
                leg,
                median_flexion_deg: median,
            });
        }
    }
    for i in 0..n {
        if !(legs[0].valid[i] && legs[1].valid[i]) {
            gap_samples += 1;
        }
    }
    if gap_samples > 0 {
        notes.push(CoordinateNote::Gaps {
            samples: gap_samples,
        });
    }
    if in_degrees {
        let largest = names[1..]
            .iter()
            .flat_map(|c| col(c).iter())
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        if largest <= std::f64::consts::PI {
            notes.push(CoordinateNote::LooksLikeRadians {
                largest_deg: largest,
            });
        }
    }
    let t = s.time_s();
    let steps = t.windows(2).map(|w| w[1] - w[0]);
    let (min_step, max_step) = steps.fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
        (lo.min(d), hi.max(d))
    });
    // Files print times rounded (0.01666667 s): allow their rounding.
    if max_step - min_step > 1e-3 * max_step {
        notes.push(CoordinateNote::UnevenSampling {
            min_step_s: min_step,
            max_step_s: max_step,
        });
    }
    let mut all_notes: Vec<String> = s.notes.clone();
    all_notes.extend(notes.iter().map(ToString::to_string));
    Ok(Trial {
        path: s.path.clone(),
        format,
        rate_hz: (n - 1) as f64 / (t[n - 1] - t[0]),
        time_s: t.to_vec(),
        angles_from: AngleSource::Coordinates,
        legs,
        events: Vec::new(),
        force_plates: Vec::new(),
        reference_moments: None,
        analog: Vec::new(),
        subject: None,
        body_mass: None,
        notes: all_notes,
    })
}

/// Read an OpenSim ground-reaction file (`*_grf.mot`) as force plates: one plate per
/// prefix of a column `PREFIXforce_vy` (`ground_force_vy` → plate `ground_force`,
/// `1_ground_force_vy` → `1_ground_force`), its vertical force `..._vy` (N, up) and its
/// centre of pressure `..._px`, `..._py` (m; OpenSim's x forward, y up).
pub fn read_grf(path: &Path) -> Result<Vec<ForcePlate>, OpenSimError> {
    let s = read_storage(path)?;
    grf_plates(&s)
}

/// Force plates from a parsed ground-reaction file.
pub fn grf_plates(s: &Storage) -> Result<Vec<ForcePlate>, OpenSimError> {
    let prefixes: Vec<&str> = s
        .labels
        .iter()
        .filter_map(|l| l.strip_suffix("force_vy"))
        .collect();
    if prefixes.is_empty() {
        return Err(OpenSimError::NoForcePlate {
            path: s.path.clone(),
            present: s.labels[1..].join(", "),
        });
    }
    let mut plates = Vec::new();
    for prefix in prefixes {
        let label = format!("{prefix}force");
        let name = |axis: &str| format!("{prefix}force_{axis}");
        let missing: Vec<String> = ["vy", "px", "py"]
            .iter()
            .map(|a| name(a))
            .filter(|n| s.column(n).is_none())
            .collect();
        if !missing.is_empty() {
            return Err(OpenSimError::IncompletePlate {
                path: s.path.clone(),
                plate: label,
                missing: missing.join(", "),
            });
        }
        let get = |axis: &str| -> Result<Vec<f64>, OpenSimError> {
            let column = name(axis);
            let v = s.column(&column).expect("checked above");
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(OpenSimError::NonFiniteForce {
                    path: s.path.clone(),
                    line: s.first_data_line + i,
                    column,
                    value: v[i],
                });
            }
            Ok(v.to_vec())
        };
        let (vy, px, py) = (get("vy")?, get("px")?, get("py")?);
        plates.push(ForcePlate {
            label,
            time_s: s.time_s().to_vec(),
            vertical_n: vy,
            cop_m: Some(px.into_iter().zip(py).map(|(x, y)| [x, y]).collect()),
        });
    }
    Ok(plates)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_leg_line_of_a_straight_leg_is_the_leg() {
        assert!((leg_line_rad(0.3, 0.3, 0.42) - 0.3).abs() < 1e-15);
        // A bent knee puts the ankle behind the thigh's line.
        assert!(leg_line_rad(0.3, -0.5, 0.42) < 0.3);
    }

    #[test]
    fn columns_parse_over_the_defaults() {
        let c = CoordinateColumns::parse("hip_flexion_l=hipL, model=rajagopal").unwrap();
        assert_eq!(c.hip_flexion[0], "hipL");
        assert_eq!(c.hip_flexion[1], "hip_flexion_r");
        assert_eq!(c.model, CoordinateModel::Rajagopal);
        assert_eq!(
            CoordinateColumns::parse("hip=x").unwrap_err().to_string(),
            "unknown key 'hip' (keys: model, pelvis_tilt, hip_flexion_l, hip_flexion_r, \
             knee_angle_l, knee_angle_r)"
        );
    }
}
