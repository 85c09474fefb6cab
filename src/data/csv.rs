//! Reader and writer for joint-angle CSV files.
//!
//! Format: comma-separated, one header row then one row per sample. The header names every
//! column with its unit: `time_s`, and one of `theta_deg`/`theta_rad`, `sigma_deg`/`sigma_rad`,
//! `phi_deg`/`phi_rad`, in any order (names are matched ignoring ASCII case). Other columns are
//! ignored and listed in [`Measurement::notes`]; their cells are not checked beyond the cell
//! count. Cells are trimmed of surrounding whitespace. Lines starting with `#` before the
//! header are comments (e.g. where a swing was cut from) and kept in [`Measurement::notes`]. CRLF line ends, a final newline and blank
//! lines at the end of the file are accepted; a blank line with data after it is an error.

use std::path::Path;

use super::error::{DataError, check_cell_count};
use super::plausibility::{MAX_DATA_ROWS, read_capped};

/// The fewest data rows a measurement file may have.
pub const MIN_DATA_ROWS: usize = 10;

/// A measured swing: time and the three absolute joint angles (radians, from the vertical).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Where the data came from (the path, or the label given to the parser).
    pub path: String,
    /// Sample times in seconds, strictly increasing.
    pub time_s: Vec<f64>,
    /// Stance-leg angle θ, radians.
    pub theta_rad: Vec<f64>,
    /// Swing-thigh angle σ, radians.
    pub sigma_rad: Vec<f64>,
    /// Swing-shank angle φ, radians.
    pub phi_rad: Vec<f64>,
    /// What the reader did that is worth knowing but not an error (ignored columns, a removed
    /// byte-order mark).
    pub notes: Vec<String>,
    /// The record's samples just outside this one, when it was cut from a longer record.
    pub surroundings: Surroundings,
}

/// The samples of a longer record (a trial) just before and after a measurement cut from
/// it (a swing), evenly sampled at the measurement's own rate. They are not part of the
/// measurement: a low-pass filter runs through them so that the measurement's ends need
/// no padding. Empty for a measurement read on its own.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Surroundings {
    /// [θ, σ, φ] (rad) of the samples before the first one, oldest first.
    pub before_rad: Vec<[f64; 3]>,
    /// [θ, σ, φ] (rad) of the samples after the last one.
    pub after_rad: Vec<[f64; 3]>,
}

impl Measurement {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The same swing on a clock shifted by `offset_s` (added to every time stamp).
    pub fn shifted(mut self, offset_s: f64) -> Result<Self, DataError> {
        if offset_s == 0.0 {
            return Ok(self);
        }
        for t in &mut self.time_s {
            *t += offset_s;
        }
        if !offset_s.is_finite() || !self.time_s.iter().all(|t| t.is_finite()) {
            return Err(DataError::BadTimeOffset {
                path: self.path,
                offset_s,
            });
        }
        self.notes
            .push(format!("added {offset_s} s to every time stamp"));
        Ok(self)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channel {
    Time,
    Theta,
    Sigma,
    Phi,
}

impl Channel {
    const ALL: [Channel; 4] = [Channel::Time, Channel::Theta, Channel::Sigma, Channel::Phi];

    fn name(self) -> &'static str {
        match self {
            Channel::Time => "time",
            Channel::Theta => "theta",
            Channel::Sigma => "sigma",
            Channel::Phi => "phi",
        }
    }

    fn expected(self) -> &'static str {
        match self {
            Channel::Time => "time_s",
            Channel::Theta => "theta_deg or theta_rad",
            Channel::Sigma => "sigma_deg or sigma_rad",
            Channel::Phi => "phi_deg or phi_rad",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unit {
    Seconds,
    Degrees,
    Radians,
}

/// What a header cell means: a channel with its unit, or a column to ignore.
fn classify(path: &str, line: usize, name: &str) -> Result<Option<(Channel, Unit)>, DataError> {
    let lower = name.to_ascii_lowercase();
    let known = match lower.as_str() {
        "time_s" => Some((Channel::Time, Unit::Seconds)),
        "theta_deg" => Some((Channel::Theta, Unit::Degrees)),
        "theta_rad" => Some((Channel::Theta, Unit::Radians)),
        "sigma_deg" => Some((Channel::Sigma, Unit::Degrees)),
        "sigma_rad" => Some((Channel::Sigma, Unit::Radians)),
        "phi_deg" => Some((Channel::Phi, Unit::Degrees)),
        "phi_rad" => Some((Channel::Phi, Unit::Radians)),
        _ => None,
    };
    if known.is_some() {
        return Ok(known);
    }
    // A channel's name without a unit, or with one we do not know, is a mistake rather than
    // an extra column: refuse it instead of ignoring it and then reporting the channel missing.
    for channel in Channel::ALL {
        let stem = channel.name();
        if lower == stem
            || lower
                .strip_prefix(stem)
                .is_some_and(|rest| rest.starts_with('_'))
        {
            return Err(DataError::UnknownUnit {
                path: path.to_string(),
                line,
                column: name.to_string(),
                channel: stem.to_string(),
                expected: channel.expected().to_string(),
            });
        }
    }
    Ok(None)
}

/// Read a measurement CSV file. See [`parse_measurement_csv`] for the rules.
pub fn read_measurement_csv(path: &Path) -> Result<Measurement, DataError> {
    let label = path.display().to_string();
    let bytes = read_capped(path)?;
    let text = String::from_utf8(bytes).map_err(|e| DataError::Io {
        path: label.clone(),
        message: format!("stream did not contain valid UTF-8 ({e})"),
    })?;
    parse_measurement_csv(&text, &label)
}

/// Parse measurement CSV text; `path_label` names the source in messages and in
/// [`Measurement::path`]. Angles given in degrees are converted to radians.
pub fn parse_measurement_csv(text: &str, path_label: &str) -> Result<Measurement, DataError> {
    let path = path_label;
    let mut notes = Vec::new();
    let text = match text.strip_prefix('\u{feff}') {
        Some(rest) => {
            notes.push("removed a UTF-8 byte-order mark at the start of the file".to_string());
            rest
        }
        None => text,
    };

    let lines: Vec<&str> = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect();
    let is_blank = |l: &str| l.trim().is_empty();
    let Some(last) = lines.iter().rposition(|l| !is_blank(l)) else {
        return Err(DataError::Empty {
            path: path.to_string(),
        });
    };
    if let Some(i) = lines[..=last].iter().position(|l| is_blank(l)) {
        return Err(DataError::BlankLine {
            path: path.to_string(),
            line: i + 1,
        });
    }

    if last > MAX_DATA_ROWS {
        return Err(DataError::TooManyRows {
            path: path.to_string(),
            max: MAX_DATA_ROWS,
        });
    }

    // Comments, then the header.
    let skip = lines.iter().take_while(|l| l.starts_with('#')).count();
    for c in &lines[..skip] {
        notes.push(format!("comment: {}", c[1..].trim()));
    }
    let header_line = skip + 1;
    if skip > last {
        return Err(DataError::Empty {
            path: path.to_string(),
        });
    }
    let header: Vec<&str> = lines[skip].split(',').map(str::trim).collect();
    // For each channel: the header column giving it, and its unit.
    let mut slots: [Option<(usize, Unit)>; 4] = [None; 4];
    for (col, name) in header.iter().enumerate() {
        if name.is_empty() {
            return Err(DataError::UnnamedColumn {
                path: path.to_string(),
                line: header_line,
                index: col + 1,
            });
        }
        match classify(path, header_line, name)? {
            Some((channel, unit)) => {
                let slot = &mut slots[channel.index()];
                if let Some((first, _)) = *slot {
                    return Err(DataError::DuplicateChannel {
                        path: path.to_string(),
                        line: header_line,
                        channel: channel.name().to_string(),
                        first: header[first].to_string(),
                        second: name.to_string(),
                    });
                }
                *slot = Some((col, unit));
            }
            None => notes.push(format!("ignored column '{}' (column {})", name, col + 1)),
        }
    }
    // The used columns in file order, so the first defect on a line is the one reported.
    let mut order: Vec<(usize, Channel, Unit)> = Vec::with_capacity(Channel::ALL.len());
    for channel in Channel::ALL {
        let (col, unit) = slots[channel.index()].ok_or_else(|| DataError::MissingChannel {
            path: path.to_string(),
            line: header_line,
            channel: channel.name().to_string(),
            expected: channel.expected().to_string(),
        })?;
        order.push((col, channel, unit));
    }
    order.sort_by_key(|&(col, _, _)| col);

    // Data rows.
    let mut values: [Vec<f64>; 4] = Default::default();
    let mut previous_time: Option<(f64, &str, usize)> = None;
    for (index, line) in lines[skip + 1..=last].iter().enumerate() {
        let line_no = index + header_line + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        check_cell_count(path, line_no, &cells, &header)?;
        for &(col, channel, unit) in &order {
            let text = cells[col];
            let column = header[col];
            if text.is_empty() {
                return Err(DataError::EmptyCell {
                    path: path.to_string(),
                    line: line_no,
                    column: column.to_string(),
                });
            }
            let Ok(value) = text.parse::<f64>() else {
                return Err(DataError::NotANumber {
                    path: path.to_string(),
                    line: line_no,
                    column: column.to_string(),
                    text: text.to_string(),
                });
            };
            if !value.is_finite() {
                return Err(DataError::NotFinite {
                    path: path.to_string(),
                    line: line_no,
                    column: column.to_string(),
                    text: text.to_string(),
                });
            }
            if channel == Channel::Time {
                if let Some((prev, prev_text, prev_line)) = previous_time
                    && value <= prev
                {
                    return Err(DataError::TimeNotIncreasing {
                        path: path.to_string(),
                        line: line_no,
                        column: column.to_string(),
                        previous: prev_text.to_string(),
                        previous_line: prev_line,
                        current: text.to_string(),
                    });
                }
                previous_time = Some((value, text, line_no));
            }
            let value = match unit {
                Unit::Degrees => value.to_radians(),
                Unit::Radians | Unit::Seconds => value,
            };
            values[channel.index()].push(value);
        }
    }

    let rows = last - skip; // lines header_line+1..=last+1 are data
    if rows < MIN_DATA_ROWS {
        return Err(DataError::TooFewRows {
            path: path.to_string(),
            last_line: last + 1,
            rows,
            min: MIN_DATA_ROWS,
        });
    }

    let [time_s, theta_rad, sigma_rad, phi_rad] = values;
    Ok(Measurement {
        path: path.to_string(),
        time_s,
        theta_rad,
        sigma_rad,
        phi_rad,
        notes,
        surroundings: Surroundings::default(),
    })
}

/// Write a measurement as CSV with the header `time_s,theta_deg,sigma_deg,phi_deg` and a final
/// newline. Numbers are written with Rust's shortest round-trip formatting, so reading the
/// text back gives the same times and the same angles up to the degree/radian conversion
/// (a few ulps). Notes are not written.
///
/// # Panics
/// If the four series differ in length (a `Measurement` from the reader never does).
pub fn write_measurement_csv(m: &Measurement) -> String {
    write_measurement_csv_with_comments(m, &[])
}

/// [`write_measurement_csv`] with comment lines (`# ...`) before the header, e.g. where
/// the swing was cut from; the reader keeps them in [`Measurement::notes`].
///
/// # Panics
/// As [`write_measurement_csv`], and if a comment holds a line break.
pub fn write_measurement_csv_with_comments(m: &Measurement, comments: &[String]) -> String {
    let n = m.time_s.len();
    assert!(
        comments.iter().all(|c| !c.contains(['\n', '\r'])),
        "write_measurement_csv: a comment holds a line break"
    );
    assert!(
        m.theta_rad.len() == n && m.sigma_rad.len() == n && m.phi_rad.len() == n,
        "write_measurement_csv: {}: series lengths differ (time {}, theta {}, sigma {}, phi {})",
        m.path,
        n,
        m.theta_rad.len(),
        m.sigma_rad.len(),
        m.phi_rad.len()
    );
    let mut out: String = comments.iter().map(|c| format!("# {c}\n")).collect();
    out.push_str("time_s,theta_deg,sigma_deg,phi_deg\n");
    for i in 0..n {
        out.push_str(&format!(
            "{},{},{},{}\n",
            m.time_s[i],
            m.theta_rad[i].to_degrees(),
            m.sigma_rad[i].to_degrees(),
            m.phi_rad[i].to_degrees()
        ));
    }
    out
}

/// A CSV field in double quotes, inner quotes doubled (RFC 4180), for free text such
/// as file names and error messages in output tables.
pub fn csv_quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}
