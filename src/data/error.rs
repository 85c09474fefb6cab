//! Errors of the data readers.

use thiserror::Error;

/// Why a data file was refused.
///
/// Every message starts with the file (the `path_label` given to the parser) and names the
/// line (1-based; the header is line 1 unless comment lines precede it) and, where there is one, the column as the header
/// names it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DataError {
    /// The file could not be read at all.
    #[error("{path}: cannot read the file: {message}")]
    Io { path: String, message: String },

    /// Nothing but whitespace in the file.
    #[error(
        "{path}: line 1: the file is empty; expected a header row naming time_s, \
         theta_deg or theta_rad, sigma_deg or sigma_rad, phi_deg or phi_rad"
    )]
    Empty { path: String },

    /// A header cell is empty.
    #[error("{path}: line {line}: column {index} has no name")]
    UnnamedColumn {
        path: String,
        line: usize,
        index: usize,
    },

    /// A header cell names a known channel with a unit the reader does not know.
    #[error("{path}: line {line}, column '{column}': unknown unit for {channel}; use {expected}")]
    UnknownUnit {
        path: String,
        line: usize,
        column: String,
        channel: String,
        expected: String,
    },

    /// A channel is given by two columns (e.g. `theta_deg` and `theta_rad`).
    #[error(
        "{path}: line {line}: channel {channel} is given twice, by columns '{first}' and '{second}'"
    )]
    DuplicateChannel {
        path: String,
        line: usize,
        channel: String,
        first: String,
        second: String,
    },

    /// No column gives this channel.
    #[error("{path}: line {line}: no column for {channel}; expected {expected}")]
    MissingChannel {
        path: String,
        line: usize,
        channel: String,
        expected: String,
    },

    /// A data row has fewer or more cells than the header has columns.
    #[error(transparent)]
    Cells(#[from] CellCountError),

    /// A cell is empty (or only whitespace).
    #[error("{path}: line {line}, column '{column}': empty cell")]
    EmptyCell {
        path: String,
        line: usize,
        column: String,
    },

    /// A cell is not a number.
    #[error("{path}: line {line}, column '{column}': '{text}' is not a number")]
    NotANumber {
        path: String,
        line: usize,
        column: String,
        text: String,
    },

    /// A cell is NaN or infinite (or overflows to infinity).
    #[error("{path}: line {line}, column '{column}': '{text}' is not a finite number")]
    NotFinite {
        path: String,
        line: usize,
        column: String,
        text: String,
    },

    /// Time does not strictly increase from one row to the next.
    #[error(
        "{path}: line {line}, column '{column}': time {current} s is not after the previous \
         time {previous} s (line {previous_line})"
    )]
    TimeNotIncreasing {
        path: String,
        line: usize,
        column: String,
        previous: String,
        previous_line: usize,
        current: String,
    },

    /// Fewer data rows than [`crate::data::MIN_DATA_ROWS`].
    #[error(
        "{path}: line {last_line}: only {rows} data rows after the header; at least {min} are needed"
    )]
    TooFewRows {
        path: String,
        last_line: usize,
        rows: usize,
        min: usize,
    },

    /// A blank line with data after it.
    #[error(
        "{path}: line {line}: blank line before further data (blank lines are allowed only \
         at the end of the file)"
    )]
    BlankLine { path: String, line: usize },

    /// The trial list (`trials.toml`) is malformed or inconsistent.
    #[error("{path}: {message}")]
    TrialList { path: String, message: String },

    /// The file is larger than [`crate::data::MAX_FILE_BYTES`].
    #[error(
        "{path}: the file is larger than {} MiB, more than any swing record; not read further",
        max_bytes >> 20
    )]
    TooLarge { path: String, max_bytes: u64 },

    /// More data rows than [`crate::data::MAX_DATA_ROWS`].
    #[error("{path}: more than {max} data rows, more than any swing record")]
    TooManyRows { path: String, max: usize },

    /// A time offset that is not finite or makes a time stamp overflow.
    #[error("{path}: time offset {offset_s} s does not give finite time stamps")]
    BadTimeOffset { path: String, offset_s: f64 },
}

/// A data row whose cell count differs from its header's column count; shared by the
/// delimited-text readers (the project's CSV, OpenSim Storage/Motion).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CellCountError {
    #[error(
        "{path}: line {line}, column '{column}': missing cell (the row has {found} cells, \
         the header names {expected} columns)"
    )]
    Missing {
        path: String,
        line: usize,
        column: String,
        found: usize,
        expected: usize,
    },

    #[error(
        "{path}: line {line}: extra cell '{text}' after column '{last_column}' (the row has \
         {found} cells, the header names {expected} columns)"
    )]
    Extra {
        path: String,
        line: usize,
        text: String,
        last_column: String,
        found: usize,
        expected: usize,
    },
}

/// The row's cells against the header's columns: as many, or which one is missing or extra.
pub fn check_cell_count<S: AsRef<str>>(
    path: &str,
    line: usize,
    cells: &[&str],
    header: &[S],
) -> Result<(), CellCountError> {
    let (found, expected) = (cells.len(), header.len());
    if found < expected {
        return Err(CellCountError::Missing {
            path: path.to_string(),
            line,
            column: header[found].as_ref().to_string(),
            found,
            expected,
        });
    }
    if found > expected {
        return Err(CellCountError::Extra {
            path: path.to_string(),
            line,
            text: cells[expected].to_string(),
            last_column: header.last().map_or("", |c| c.as_ref()).to_string(),
            found,
            expected,
        });
    }
    Ok(())
}
