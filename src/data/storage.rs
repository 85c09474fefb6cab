//! Reader for OpenSim Storage and Motion files (`.sto`, `.mot`).
//!
//! Format (version 1): an optional first line naming the data (`Coordinates`,
//! `subject01_walk1_grf.mot`), `key=value` lines (`version=1`, `nRows=151`,
//! `nColumns=11`, `inDegrees=yes|no`) and free text, up to a line `endheader`; then one
//! row of column labels starting with `time`, then one row per sample. Labels are
//! separated by tabs (or by spaces when the row has no tab); cells by any whitespace.
//! Every column is read, whatever its number. Cells may be `NaN` (OpenSim writes it for
//! frames it could not solve): the values are kept and the users of a column decide.
//!
//! Anything else is refused with a [`StorageError`] naming the file, the line and, for a
//! cell, the column.

use std::path::Path;

use thiserror::Error;

use super::error::{CellCountError, check_cell_count};
use super::plausibility::{MAX_DATA_ROWS, MAX_FILE_BYTES, read_at_most};

/// Why a Storage/Motion file was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StorageError {
    #[error("{path}: cannot read the file: {message}")]
    Io { path: String, message: String },

    #[error(
        "{path}: not an OpenSim Storage/Motion file: the content is not text (a .mot or .sto \
         file is text: a header ending in 'endheader', a row of column labels, rows of numbers)"
    )]
    NotText { path: String },

    #[error(
        "{path}: not an OpenSim Storage/Motion file: no line 'endheader' (a .mot or .sto file \
         starts with a header ending in 'endheader', then a row of column labels)"
    )]
    NoEndHeader { path: String },

    #[error("{path}: line {line}: {key}={value}: expected {key}=yes or {key}=no")]
    BadFlag {
        path: String,
        line: usize,
        key: String,
        value: String,
    },

    #[error("{path}: line {line}: no row of column labels after 'endheader'")]
    NoLabels { path: String, line: usize },

    #[error("{path}: line {line}: the first column is '{found}'; expected 'time'")]
    FirstColumnNotTime {
        path: String,
        line: usize,
        found: String,
    },

    #[error("{path}: line {line}: column {index} has no label")]
    UnnamedColumn {
        path: String,
        line: usize,
        index: usize,
    },

    #[error(
        "{path}: line {line}: column '{column}' is labelled twice (columns {first} and {second})"
    )]
    DuplicateColumn {
        path: String,
        line: usize,
        column: String,
        first: usize,
        second: usize,
    },

    #[error(transparent)]
    Cells(#[from] CellCountError),

    #[error("{path}: line {line}, column '{column}': '{text}' is not a number")]
    NotANumber {
        path: String,
        line: usize,
        column: String,
        text: String,
    },

    #[error("{path}: line {line}, column 'time': '{text}' is not a finite number")]
    TimeNotFinite {
        path: String,
        line: usize,
        text: String,
    },

    #[error(
        "{path}: line {line}, column 'time': time {current} s is not after the previous time \
         {previous} s"
    )]
    TimeNotIncreasing {
        path: String,
        line: usize,
        previous: f64,
        current: f64,
    },

    #[error("{path}: line {line}: no data rows after the column labels")]
    NoRows { path: String, line: usize },

    #[error("{path}: {rows} data rows: a trial file may have at most {max}")]
    TooManyRows {
        path: String,
        rows: usize,
        max: usize,
    },
}

/// An OpenSim Storage/Motion file: its header and its columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Storage {
    /// The file, as given.
    pub path: String,
    /// The first line when it is a name rather than `key=value` (e.g. `Coordinates`).
    pub name: Option<String>,
    /// `inDegrees=yes|no`, if the header says.
    pub in_degrees: Option<bool>,
    /// Column labels, `time` first.
    pub labels: Vec<String>,
    /// One vector per column, in label order, one value per row.
    pub columns: Vec<Vec<f64>>,
    /// The line (1-based) of the first data row.
    pub first_data_line: usize,
    /// What the reader did that is worth knowing but not an error.
    pub notes: Vec<String>,
}

impl Storage {
    /// The sample times (the first column), s.
    pub fn time_s(&self) -> &[f64] {
        &self.columns[0]
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns[0].len()
    }

    /// The column labelled `name`, or (OpenSim 4 state files) `.../name/value`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let path_suffix = format!("/{name}/value");
        self.labels
            .iter()
            .position(|l| l == name || l.ends_with(&path_suffix))
            .map(|i| self.columns[i].as_slice())
    }
}

/// Read a Storage/Motion file. See [`parse_storage`] for the rules.
pub fn read_storage(path: &Path) -> Result<Storage, StorageError> {
    let label = path.display().to_string();
    let bytes = read_at_most(path, MAX_FILE_BYTES).map_err(|e| StorageError::Io {
        path: label.clone(),
        message: e.to_string(),
    })?;
    let text = String::from_utf8(bytes).map_err(|_| StorageError::NotText {
        path: label.clone(),
    })?;
    parse_storage(&text, &label)
}

fn flag(path: &str, line: usize, key: &str, value: &str) -> Result<bool, StorageError> {
    match value.to_ascii_lowercase().as_str() {
        "yes" | "true" => Ok(true),
        "no" | "false" => Ok(false),
        _ => Err(StorageError::BadFlag {
            path: path.to_string(),
            line,
            key: key.to_string(),
            value: value.to_string(),
        }),
    }
}

/// Parse Storage/Motion text; `path` names the source in messages.
pub fn parse_storage(text: &str, path: &str) -> Result<Storage, StorageError> {
    if text.contains('\0') {
        return Err(StorageError::NotText {
            path: path.to_string(),
        });
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect();
    let end = lines
        .iter()
        .position(|l| l.trim().eq_ignore_ascii_case("endheader"))
        .ok_or_else(|| StorageError::NoEndHeader {
            path: path.to_string(),
        })?;

    let mut name = None;
    let mut in_degrees = None;
    let mut n_rows = None;
    for (i, raw) in lines[..end].iter().enumerate() {
        let line = raw.trim();
        match line.split_once('=') {
            Some((key, value)) => {
                let (key, value) = (key.trim(), value.trim());
                if key.eq_ignore_ascii_case("inDegrees") {
                    in_degrees = Some(flag(path, i + 1, key, value)?);
                } else if key.eq_ignore_ascii_case("nRows") {
                    n_rows = value.parse::<usize>().ok();
                }
            }
            None if i == 0 && !line.is_empty() => name = Some(line.to_string()),
            None => {}
        }
    }

    let Some(label_index) = (end + 1..lines.len()).find(|&i| !lines[i].trim().is_empty()) else {
        return Err(StorageError::NoLabels {
            path: path.to_string(),
            line: end + 2,
        });
    };
    let label_line = lines[label_index];
    let label_no = label_index + 1;
    let labels: Vec<String> = if label_line.contains('\t') {
        let mut cells: Vec<&str> = label_line.split('\t').map(str::trim).collect();
        while cells.last().is_some_and(|c| c.is_empty()) {
            cells.pop();
        }
        cells.into_iter().map(str::to_string).collect()
    } else {
        label_line.split_whitespace().map(str::to_string).collect()
    };
    if let Some(i) = labels.iter().position(String::is_empty) {
        return Err(StorageError::UnnamedColumn {
            path: path.to_string(),
            line: label_no,
            index: i + 1,
        });
    }
    if !labels[0].eq_ignore_ascii_case("time") {
        return Err(StorageError::FirstColumnNotTime {
            path: path.to_string(),
            line: label_no,
            found: labels[0].clone(),
        });
    }
    for (j, l) in labels.iter().enumerate() {
        if let Some(first) = labels[..j].iter().position(|k| k == l) {
            return Err(StorageError::DuplicateColumn {
                path: path.to_string(),
                line: label_no,
                column: l.clone(),
                first: first + 1,
                second: j + 1,
            });
        }
    }

    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); labels.len()];
    let mut notes = Vec::new();
    let data_lines = &lines[label_index + 1..];
    let last = data_lines.iter().rposition(|l| !l.trim().is_empty());
    let rows = last.map_or(0, |l| l + 1);
    if rows > MAX_DATA_ROWS {
        return Err(StorageError::TooManyRows {
            path: path.to_string(),
            rows,
            max: MAX_DATA_ROWS,
        });
    }
    for (k, line) in data_lines[..last.map_or(0, |l| l + 1)].iter().enumerate() {
        let line_no = label_no + 1 + k;
        let cells: Vec<&str> = line.split_whitespace().collect();
        check_cell_count(path, line_no, &cells, &labels)?;
        for (j, cell) in cells.iter().enumerate() {
            let value: f64 = cell.parse().map_err(|_| StorageError::NotANumber {
                path: path.to_string(),
                line: line_no,
                column: labels[j].clone(),
                text: cell.to_string(),
            })?;
            columns[j].push(value);
        }
        let t = *columns[0].last().unwrap_or(&0.0);
        if !t.is_finite() {
            return Err(StorageError::TimeNotFinite {
                path: path.to_string(),
                line: line_no,
                text: cells[0].to_string(),
            });
        }
        if let [.., previous, current] = columns[0][..]
            && current <= previous
        {
            return Err(StorageError::TimeNotIncreasing {
                path: path.to_string(),
                line: line_no,
                previous,
                current,
            });
        }
    }
    if columns[0].is_empty() {
        return Err(StorageError::NoRows {
            path: path.to_string(),
            line: label_no,
        });
    }
    if let Some(n) = n_rows
        && n != columns[0].len()
    {
        notes.push(format!(
            "the header says nRows={n}; the file has {} data rows (all were read)",
            columns[0].len()
        ));
    }
    Ok(Storage {
        path: path.to_string(),
        name,
        in_degrees,
        labels,
        columns,
        first_data_line: label_no + 1,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "Coordinates\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\n\
                         time a b\n0 1 2\n0.5 3 NaN\n";

    #[test]
    fn space_separated_with_nan_reads_every_column() {
        let s = parse_storage(SMALL, "x.sto").unwrap();
        assert_eq!(s.name.as_deref(), Some("Coordinates"));
        assert_eq!(s.in_degrees, Some(false));
        assert_eq!(s.labels, ["time", "a", "b"]);
        assert_eq!(s.time_s(), [0.0, 0.5]);
        assert_eq!(s.column("a").unwrap(), [1.0, 3.0]);
        assert!(s.column("b").unwrap()[1].is_nan());
        assert!(s.notes.is_empty());
    }

    #[test]
    fn opensim4_state_labels_are_found_by_coordinate_name() {
        let t = "version=1\nendheader\ntime\t/jointset/hip_r/hip_flexion_r/value\n0\t0.1\n";
        let s = parse_storage(t, "s.sto").unwrap();
        assert_eq!(s.column("hip_flexion_r").unwrap(), [0.1]);
    }

    #[test]
    fn defects_name_line_and_column() {
        let cases = [
            (
                "endheader\ntime a\n0 1\n0.1 x\n",
                "f.mot: line 4, column 'a': 'x' is not a number",
            ),
            (
                "endheader\ntime a\n0 1\n0 2\n",
                "f.mot: line 4, column 'time': time 0 s is not after the previous time 0 s",
            ),
            (
                "endheader\ntime a b\n0 1\n",
                "f.mot: line 3, column 'b': missing cell (the row has 2 cells, the header names 3 columns)",
            ),
            (
                "inDegrees=maybe\nendheader\ntime a\n0 1\n",
                "f.mot: line 1: inDegrees=maybe: expected inDegrees=yes or inDegrees=no",
            ),
            (
                "endheader\nframe a\n0 1\n",
                "f.mot: line 2: the first column is 'frame'; expected 'time'",
            ),
            (
                "endheader\ntime a a\n0 1 2\n",
                "f.mot: line 2: column 'a' is labelled twice (columns 2 and 3)",
            ),
            (
                "endheader\ntime a\n",
                "f.mot: line 2: no data rows after the column labels",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(parse_storage(text, "f.mot").unwrap_err().to_string(), want);
        }
    }
}
