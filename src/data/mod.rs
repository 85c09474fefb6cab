//! Measured joint-angle data.
//!
//! A whole walking trial from a gait-lab file is a [`Trial`] (per-leg segment angles, gait
//! events, force plates) until it is cut into swings: [`read_trial`] reads one by its
//! extension (OpenSim `.mot`/`.sto` through [`storage`] and [`opensim`]), [`events`]
//! finds its foot strikes and foot offs, [`swings`] cuts it into measurements.
//!
//! A measurement is a time series of the three absolute joint angles of the model, measured
//! from the vertical: θ (stance leg), σ (swing thigh) and φ (swing shank), from toe-off to
//! heel-strike. It is read from a CSV file with a header row that names every column with its
//! unit ([`read_measurement_csv`], [`parse_measurement_csv`]); angles are held in radians.
//!
//! The reader refuses anything it cannot take at face value (missing or non-numeric cells,
//! non-finite numbers, time that does not increase, too few rows, a channel missing or given
//! twice) with a [`DataError`] that names the file, the line and the column. Nothing is
//! dropped, resampled or clipped. Columns it does not know are ignored and listed in
//! [`Measurement::notes`].
//!
//! Before anything is fitted, a measurement passes the plausibility rules of a human swing
//! ([`plausibility::check`]).
//!
//! The thesis's five trials (2, 5, 9, 12, 17) ship as CSV files in `data/thesis/`, with the
//! added weights of each trial in `data/thesis/trials.toml` ([`parse_trials_toml`]).

pub mod assumptions;
pub mod body_mass;
mod c3d;
mod c3d_analog;
mod c3d_events;
mod csv;
pub mod cycle;
mod dispatch;
pub mod emg;
mod error;
pub mod event_check;
pub mod events;
mod markers;
pub mod opensim;
pub mod plausibility;
mod plugin_gait;
mod series;
pub mod storage;
pub mod swings;
mod trc;
mod trial;
mod trials;

pub use c3d::{AngleRoute, C3dError, MarkerOptions, read_c3d, read_c3d_points};
pub use markers::{
    ANKLE_HEIGHT_M, JointCentres, LegMarkers, LegSegments, MAPPING_KEYS, MarkerError,
    MarkerMapping, MarkerTrajectories, Progression, SubjectSegments, WalkerLeg,
    kinematics_from_centres,
};
pub use plugin_gait::{MOMENT_CONVENTION, PluginGaitError};
pub use series::SeriesError;
pub use trc::{TrcError, TrcMarkers, parse_trc, read_trc, read_trc_markers, trial_from_trc};

pub use csv::{
    MIN_DATA_ROWS, Measurement, Surroundings, csv_quote, parse_measurement_csv,
    read_measurement_csv, write_measurement_csv, write_measurement_csv_with_comments,
};
pub use dispatch::{
    CutTrial, TrialError, TrialOptions, is_trial_path, read_swings, read_trial, trial_format,
};
pub use error::{CellCountError, DataError};
pub use plausibility::{
    Implausibility, ImplausibleData, MAX_DATA_ROWS, MAX_FILE_BYTES, PlausibilityWarning, Rules,
};
pub use trial::{
    AngleSource, FileBodyMass, ForcePlate, GaitEvent, GaitEventKind, LegKinematics,
    ReferenceMoments, Trial, TrialFormat,
};
pub use trials::{AddedMassSegment, THESIS_TRIALS, TrialInfo, parse_trials_toml, read_trials_toml};
