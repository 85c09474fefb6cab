//! OpenSim `.trc` marker files into [`MarkerTrajectories`] and a [`Trial`].
//!
//! Layout (tab-separated): line 1 `PathFileType 4 (X/Y/Z) name`; line 2 the names and
//! line 3 the values of `DataRate CameraRate NumFrames NumMarkers Units ...`; line 4
//! `Frame# Time` and the marker names (each over three columns); line 5 the coordinate
//! names `X1 Y1 Z1 ...`; then one row per frame: frame number, time (s) and X, Y, Z per
//! marker in `Units` (`mm`, `cm` or `m`). A marker not seen in a frame has empty cells
//! there: a gap. Blank lines are skipped.

use std::path::Path;

use thiserror::Error;

use super::c3d::MarkerOptions;
use super::markers::{
    LegSegments, MarkerError, MarkerTrajectories, SubjectSegments, kinematics_from_centres,
};
use super::plausibility::{MAX_DATA_ROWS, MAX_FILE_BYTES, read_at_most};
use super::trial::{AngleSource, Trial, TrialFormat};

/// Why a `.trc` file was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrcError {
    #[error("{path}: cannot read the file: {message}")]
    Io { path: String, message: String },

    #[error("{path}: line 1: not an OpenSim .trc file: expected 'PathFileType', found '{found}'")]
    NotTrc { path: String, found: String },

    #[error("{path}: line {line}: {what}")]
    Header {
        path: String,
        line: usize,
        what: String,
    },

    #[error("{path}: line {line}, column {column} ({name}): '{text}' is not a finite number")]
    NotANumber {
        path: String,
        line: usize,
        column: usize,
        name: String,
        text: String,
    },

    #[error(
        "{path}: line {line}, marker {marker}: {given} of its three coordinates given; a marker is either seen (X, Y, Z) or missing (three empty cells)"
    )]
    PartialMarker {
        path: String,
        line: usize,
        marker: String,
        given: usize,
    },

    #[error("{path}: line {line}: time {time_s} s is not after the previous row's")]
    TimeNotIncreasing {
        path: String,
        line: usize,
        time_s: f64,
    },

    #[error("{path}: only {rows} frames; a trial needs at least 2")]
    TooFewFrames { path: String, rows: usize },

    #[error("{path}: {rows} frames: a trial file may have at most {max}")]
    TooManyFrames {
        path: String,
        rows: usize,
        max: usize,
    },

    #[error("{path}: {source}")]
    Markers { path: String, source: MarkerError },

    #[error(
        "{path}: a .trc file has no joint centres of its own: name the markers that stand for \
         them with --markers (left_hip=...,left_knee=...,left_ankle=...,right_hip=...,\
         right_knee=...,right_ankle=...); the file has: {}", .available.join(", ")
    )]
    NoMapping {
        path: String,
        available: Vec<String>,
    },
}

/// A `.trc` file's markers, in metres, with its frame times (s) and rate (Hz).
#[derive(Debug, Clone, PartialEq)]
pub struct TrcMarkers {
    pub rate_hz: f64,
    pub time_s: Vec<f64>,
    pub markers: MarkerTrajectories,
}

/// Read a `.trc` file's markers.
pub fn read_trc_markers(path: &Path) -> Result<TrcMarkers, TrcError> {
    let label = path.display().to_string();
    let bytes = read_at_most(path, MAX_FILE_BYTES).map_err(|e| TrcError::Io {
        path: label.clone(),
        message: e.to_string(),
    })?;
    let text = String::from_utf8(bytes).map_err(|_| TrcError::Io {
        path: label.clone(),
        message: "the content is not UTF-8 text (a .trc file is tab-separated text)".into(),
    })?;
    parse_trc(&text, &label)
}

/// Read a `.trc` file into a [`Trial`]: joint centres from `options.mapping` (required:
/// a `.trc` carries no model outputs), angles in the plane of progression.
pub fn read_trc(path: &Path, options: &MarkerOptions) -> Result<Trial, TrcError> {
    let trc = read_trc_markers(path)?;
    trial_from_trc(trc, &path.display().to_string(), options)
}

/// A [`Trial`] from parsed `.trc` markers (see [`read_trc`]).
pub fn trial_from_trc(
    trc: TrcMarkers,
    path: &str,
    options: &MarkerOptions,
) -> Result<Trial, TrcError> {
    let with_path = |source| TrcError::Markers {
        path: path.into(),
        source,
    };
    let mapping = options.mapping.clone().ok_or_else(|| TrcError::NoMapping {
        path: path.into(),
        available: trc.markers.labels.clone(),
    })?;
    let centres = mapping.joint_centres(&trc.markers).map_err(with_path)?;
    let (plane, legs) = kinematics_from_centres(&centres).map_err(with_path)?;
    let segments = centres
        .each_ref()
        .map(|c| LegSegments::from_centres(c, plane.up));
    super::markers::check_segment_lengths(&centres, &segments).map_err(with_path)?;
    Ok(Trial {
        path: path.into(),
        format: TrialFormat::Trc,
        rate_hz: trc.rate_hz,
        time_s: trc.time_s,
        angles_from: AngleSource::Markers,
        legs,
        events: Vec::new(),
        force_plates: Vec::new(),
        reference_moments: None,
        analog: Vec::new(),
        subject: SubjectSegments::of(segments),
        body_mass: None,
        notes: vec![
            format!(
                "segment angles from the joint centres {}",
                mapping.names().join(", ")
            ),
            plane.to_string(),
        ],
    })
}

/// Parse the text of a `.trc` file (`path_label` names it in errors).
pub fn parse_trc(text: &str, path_label: &str) -> Result<TrcMarkers, TrcError> {
    let path = || path_label.to_string();
    let header = |line: usize, what: String| TrcError::Header {
        path: path(),
        line,
        what,
    };
    let lines: Vec<&str> = text.lines().collect();
    let first = lines.first().copied().unwrap_or("");
    if !first.trim_start().starts_with("PathFileType") {
        return Err(TrcError::NotTrc {
            path: path(),
            found: first.chars().take(40).collect(),
        });
    }
    let get = |i: usize| {
        lines
            .get(i)
            .copied()
            .ok_or_else(|| header(i + 1, "the header ends early".into()))
    };
    let keys: Vec<&str> = get(1)?.split('\t').map(str::trim).collect();
    let values: Vec<&str> = get(2)?.split('\t').map(str::trim).collect();
    let value = |key: &str| {
        keys.iter()
            .position(|k| *k == key)
            .and_then(|i| values.get(i).copied())
            .ok_or_else(|| header(3, format!("no {key} in the header")))
    };
    let rate_text = value("DataRate")?;
    let rate_hz: f64 = rate_text
        .parse()
        .ok()
        .filter(|r: &f64| r.is_finite() && *r > 0.0)
        .ok_or_else(|| {
            header(
                3,
                format!("DataRate '{rate_text}' is not a positive number"),
            )
        })?;
    let units = value("Units")?;
    let metres_per_unit = match units {
        "mm" => 1e-3,
        "cm" => 1e-2,
        "m" => 1.0,
        _ => {
            return Err(header(
                3,
                format!("unknown Units '{units}'; expected mm, cm or m"),
            ));
        }
    };
    let names_row: Vec<&str> = get(3)?.split('\t').collect();
    if names_row.len() < 3 || !names_row[0].trim().starts_with("Frame") {
        return Err(header(
            4,
            "expected 'Frame#', 'Time' and the marker names".into(),
        ));
    }
    // Marker names stand every third column from column 3.
    let labels: Vec<String> = names_row[2..]
        .iter()
        .step_by(3)
        .map(|n| n.trim().to_string())
        .filter(|n| !n.is_empty())
        .collect();
    let count = labels.len();
    let mut markers = MarkerTrajectories {
        labels,
        positions_m: vec![Vec::new(); count],
        present: vec![Vec::new(); count],
    };
    let rows = lines.len().saturating_sub(5);
    if rows > MAX_DATA_ROWS {
        return Err(TrcError::TooManyFrames {
            path: path(),
            rows,
            max: MAX_DATA_ROWS,
        });
    }
    let mut time_s: Vec<f64> = Vec::new();
    for (i, row) in lines.iter().enumerate().skip(5) {
        let line = i + 1;
        if row.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = row.split('\t').map(str::trim).collect();
        let number = |column: usize, name: &str| -> Result<Option<f64>, TrcError> {
            let text = cells.get(column).copied().unwrap_or("");
            if text.is_empty() {
                return Ok(None);
            }
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or_else(|| TrcError::NotANumber {
                    path: path(),
                    line,
                    column: column + 1,
                    name: name.into(),
                    text: text.into(),
                })
        };
        let t = number(1, "Time")?.ok_or_else(|| TrcError::NotANumber {
            path: path(),
            line,
            column: 2,
            name: "Time".into(),
            text: String::new(),
        })?;
        if time_s.last().is_some_and(|&prev| t <= prev) {
            return Err(TrcError::TimeNotIncreasing {
                path: path(),
                line,
                time_s: t,
            });
        }
        time_s.push(t);
        for m in 0..count {
            let name = &markers.labels[m];
            let xyz: Vec<Option<f64>> = (0..3)
                .map(|k| number(2 + 3 * m + k, name))
                .collect::<Result<_, _>>()?;
            let given = xyz.iter().filter(|v| v.is_some()).count();
            match given {
                3 => {
                    let p = [
                        xyz[0].unwrap_or_default(),
                        xyz[1].unwrap_or_default(),
                        xyz[2].unwrap_or_default(),
                    ];
                    markers.positions_m[m].push(p.map(|v| v * metres_per_unit));
                    markers.present[m].push(true);
                }
                0 => {
                    markers.positions_m[m].push([0.0; 3]);
                    markers.present[m].push(false);
                }
                _ => {
                    return Err(TrcError::PartialMarker {
                        path: path(),
                        line,
                        marker: name.clone(),
                        given,
                    });
                }
            }
        }
    }
    if time_s.len() < 2 {
        return Err(TrcError::TooFewFrames {
            path: path(),
            rows: time_s.len(),
        });
    }
    Ok(TrcMarkers {
        rate_hz,
        time_s,
        markers,
    })
}
