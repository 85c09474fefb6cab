//! One entry for every lab format: [`read_trial`] picks the reader by the file's
//! extension and checks that the content is what the extension says.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::c3d::{AngleRoute, C3dError, MarkerOptions, read_c3d};
use super::cycle::{
    CycleClock, CycleError, CycleOptions, cycle_trial, given_events, parse_given_events,
    swings_of_one_cycle,
};
use super::events::{EventError, EventSource, GaitEvents, detect_events};
use super::markers::{MarkerError, MarkerMapping};
use super::opensim::{ColumnsError, CoordinateColumns, OpenSimError, read_coordinates, read_grf};
use super::swings::{Swing, cut_swings};
use super::trc::{TrcError, read_trc};
use super::trial::{Trial, TrialFormat};
use crate::model::Params;

/// How to read a trial and find its events.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialOptions {
    /// Coordinate names, `KEY=COLUMN,...` (see [`CoordinateColumns::parse`]); None: the
    /// OpenSim models' defaults.
    pub columns: Option<String>,
    /// Force one event source; None: file events, else force plates, else kinematics.
    pub events: Option<EventSource>,
    /// A separate ground-reaction file (OpenSim `*_grf.mot`).
    pub grf: Option<PathBuf>,
    /// A marker mapping (`left_hip=GTG,...`), for the marker readers.
    pub markers: Option<String>,
    /// Where a C3D file's segment angles come from (Plug-in Gait's angle outputs when the
    /// file has them and no mapping is given, by default).
    #[serde(default)]
    pub angles: AngleRoute,
    /// Thigh length over leg length, used to draw the leg line from thigh and shank
    /// angles (the walker's L1/L by default).
    pub thigh_length_frac: f64,
    /// The file is one normalised gait cycle of this stride (`--cycle-s`, `--cadence`).
    #[serde(default)]
    pub cycle: Option<CycleOptions>,
    /// Gait events given by hand, `LEG.EVENT=TIME,...` on the file's own time axis
    /// (`--events-at`, `--events-file`); they replace the trial's own.
    #[serde(default)]
    pub events_at: Option<String>,
}

impl Default for TrialOptions {
    fn default() -> Self {
        Self {
            columns: None,
            events: None,
            grf: None,
            markers: None,
            angles: AngleRoute::Auto,
            thigh_length_frac: Params::default().thigh_length_frac,
            cycle: None,
            events_at: None,
        }
    }
}

/// Why a trial could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrialError {
    #[error(
        "{path}: unknown trial format '{extension}'; walkcycle reads C3D (.c3d) and OpenSim \
         .mot, .sto and .trc (and joint-angle .csv swings)"
    )]
    UnknownExtension { path: String, extension: String },

    #[error(
        "{path}: a .csv joint-angle file is one swing already, not a whole trial: fit or \
         diagnose it directly"
    )]
    CsvIsASwing { path: String },

    #[error("{path}: not a {expected} file: {why}")]
    WrongContent {
        path: String,
        expected: &'static str,
        why: String,
    },

    /// `--markers` that do not parse (the message names the flag).
    #[error(transparent)]
    Markers(#[from] MarkerError),

    #[error(transparent)]
    C3d(#[from] C3dError),

    #[error(transparent)]
    Trc(#[from] TrcError),

    #[error("--columns: {0}")]
    Columns(#[from] ColumnsError),

    #[error(transparent)]
    OpenSim(#[from] OpenSimError),

    #[error("--grf: {0}")]
    Grf(OpenSimError),

    #[error(transparent)]
    Events(#[from] EventError),

    #[error(transparent)]
    Cycle(#[from] CycleError),

    #[error("--events {forced} and --events-at: give the events one way")]
    TwoEventSources { forced: EventSource },
}

/// The trial format an extension stands for (`mot`, `sto`, `trc`, `c3d`, `csv`).
pub fn trial_format(path: &Path) -> Option<TrialFormat> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "mot" => Some(TrialFormat::Mot),
        "sto" => Some(TrialFormat::Sto),
        "trc" => Some(TrialFormat::Trc),
        "c3d" => Some(TrialFormat::C3d),
        "csv" => Some(TrialFormat::Csv),
        _ => None,
    }
}

/// Whether `path` names a whole trial (a lab format, not a one-swing CSV).
pub fn is_trial_path(path: &Path) -> bool {
    trial_format(path).is_some_and(|f| f != TrialFormat::Csv)
}

/// The first bytes of a file (for the content check of binary formats).
fn head(path: &Path, n: usize) -> Result<Vec<u8>, TrialError> {
    use std::io::Read;
    let mut buf = vec![0; n];
    let read = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut buf))
        .map_err(|e| {
            OpenSimError::Storage(super::storage::StorageError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })
        })?;
    buf.truncate(read);
    Ok(buf)
}

/// The marker options of `options`: `--markers` parsed, the C3D angle route.
fn marker_options(options: &TrialOptions) -> Result<MarkerOptions, TrialError> {
    let mapping = options
        .markers
        .as_deref()
        .map(MarkerMapping::parse)
        .transpose()?;
    Ok(MarkerOptions {
        mapping,
        angles: options.angles,
        ignore_model_centres: false,
    })
}

/// Read a whole trial: OpenSim coordinates (`.mot`, `.sto`), with force plates from
/// `options.grf`; C3D files (markers, Plug-in Gait outputs, events, force plates); OpenSim
/// `.trc` markers (with a `--markers` mapping).
pub fn read_trial(path: &Path, options: &TrialOptions) -> Result<Trial, TrialError> {
    Ok(read_clocked_trial(path, options)?.0)
}

/// As [`read_trial`], with the cycle's clock when `options.cycle` makes one normalised
/// cycle a trial in seconds.
fn read_clocked_trial(
    path: &Path,
    options: &TrialOptions,
) -> Result<(Trial, Option<CycleClock>), TrialError> {
    let trial = read_file_trial(path, options)?;
    match options.cycle {
        Some(c) => {
            let (trial, clock) = cycle_trial(trial, c)?;
            Ok((trial, Some(clock)))
        }
        None => Ok((trial, None)),
    }
}

fn read_file_trial(path: &Path, options: &TrialOptions) -> Result<Trial, TrialError> {
    let label = path.display().to_string();
    let format = trial_format(path).ok_or_else(|| TrialError::UnknownExtension {
        path: label.clone(),
        extension: path
            .extension()
            .map_or(String::new(), |e| format!(".{}", e.to_string_lossy())),
    })?;
    match format {
        TrialFormat::Csv => Err(TrialError::CsvIsASwing { path: label }),
        TrialFormat::C3d => {
            // A C3D's second byte is 0x50, the key of its parameter section.
            let bytes = head(path, 2)?;
            if bytes.get(1) != Some(&0x50) {
                return Err(TrialError::WrongContent {
                    path: label,
                    expected: "C3D",
                    why: "its second byte is not 0x50, the C3D key".into(),
                });
            }
            Ok(read_c3d(path, &marker_options(options)?)?)
        }
        TrialFormat::Trc => {
            let bytes = head(path, 12)?;
            if !bytes.starts_with(b"PathFileType") {
                return Err(TrialError::WrongContent {
                    path: label,
                    expected: "TRC marker",
                    why: "it does not start with 'PathFileType'".into(),
                });
            }
            Ok(read_trc(path, &marker_options(options)?)?)
        }
        TrialFormat::Mot | TrialFormat::Sto => {
            let columns = match &options.columns {
                Some(spec) => CoordinateColumns::parse(spec)?,
                None => CoordinateColumns::default(),
            };
            let mut trial = read_coordinates(path, format, &columns, options.thigh_length_frac)?;
            if let Some(grf) = &options.grf {
                trial.force_plates = read_grf(grf).map_err(TrialError::Grf)?;
            }
            Ok(trial)
        }
    }
}

/// A trial with its events and swings.
#[derive(Debug, Clone)]
pub struct CutTrial {
    pub trial: Trial,
    pub events: GaitEvents,
    pub swings: Vec<Swing>,
    /// For one normalised cycle: its axis and stride.
    pub cycle: Option<CycleClock>,
}

/// Read a trial, find its events and cut its swings.
pub fn read_swings(path: &Path, options: &TrialOptions) -> Result<CutTrial, TrialError> {
    let (mut trial, cycle) = read_clocked_trial(path, options)?;
    let forced = match &options.events_at {
        Some(spec) => {
            if let Some(forced) = options.events.filter(|&e| e != EventSource::Given) {
                return Err(TrialError::TwoEventSources { forced });
            }
            trial.events = given_events(&trial, &parse_given_events(spec)?, cycle.as_ref())?;
            Some(EventSource::Given)
        }
        None => options.events,
    };
    let events = detect_events(&trial, forced)?;
    let mut swings = cut_swings(&trial, &events);
    // A normalised cycle is laid twice end to end, a continuous record: its events by
    // hand are held against its motion as a recorded trial's are, before one swing per
    // leg is kept (a complete one where the repeat has it).
    super::event_check::mark_contradicting_swings(&trial, &events, &mut swings);
    if cycle.is_some() {
        swings = swings_of_one_cycle(swings);
    }
    Ok(CutTrial {
        trial,
        events,
        swings,
        cycle,
    })
}
