//! Electromyography: the analog channels of a trial, which muscle of which leg each
//! records, and EMG tables (CSV, OpenSim Storage).
//!
//! Channels come from a C3D file's ANALOG group (every channel no force plate uses:
//! label, description, unit, rate; c3dio has subtracted the offset and applied the
//! channel and general scale) or from a table of time plus one column per channel
//! ([`read_emg_table`]). [`assign`] says which channels record which muscle group of
//! which leg, and why:
//!
//! 1. a mapping (`--emg left.hip_flexors=EMG11,right.hip_flexors=EMG12,...`) names the
//!    channels; with a mapping no other channel is used;
//! 2. otherwise a channel's label or description names a muscle ([`Muscle::named_in`]),
//!    and its side comes from the file's side parameter (Vicon's `EMG:SIDE`, `L`/`R`),
//!    else from the label or description ([`side_named_in`]: left/right, gauche/droite,
//!    or an `L`/`R`/`G`/`D` prefix or suffix);
//! 3. named channels without a side that come in pairs (two consecutive channels naming
//!    the same muscle) are taken as left then right, the Vicon convention; the
//!    assignment says so, and a mapping overrides it.

use std::fmt;
use std::path::Path;

use serde::Serialize;
use thiserror::Error;

use super::storage::read_storage;
use crate::model::walker::Leg;

/// One analog channel on the trial's clock.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogChannel {
    /// The file's label (`EMG11`, a column name).
    pub label: String,
    /// The file's description (C3D `ANALOG:DESCRIPTIONS`; empty for tables).
    pub description: String,
    /// The file's unit (`V`, `mV`; empty when it says none).
    pub unit: String,
    pub rate_hz: f64,
    /// Time of the first sample on the trial's clock (s).
    pub start_s: f64,
    /// The values in the file's unit (offset and scales applied).
    pub values: Vec<f64>,
    /// The side the file's own side parameter gives (Vicon `EMG:SIDE`), if any.
    pub side: Option<Leg>,
}

impl AnalogChannel {
    /// The time of sample `k` (s).
    pub fn time_s(&self, k: usize) -> f64 {
        self.start_s + k as f64 / self.rate_hz
    }

    /// The time of the last sample (s).
    pub fn end_s(&self) -> f64 {
        self.time_s(self.values.len().saturating_sub(1))
    }
}

/// The muscle groups the vocabulary knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Muscle {
    HipFlexors,
    RectusFemoris,
    Hamstrings,
    Quadriceps,
    Gastrocnemius,
    TibialisAnterior,
    GluteusMaximus,
}

/// The words that name each group in a label or description (lower case; separators
/// `_`, `-`, `.` read as spaces).
const VOCABULARY: &[(Muscle, &[&str])] = &[
    (
        Muscle::HipFlexors,
        &["hip flexor", "iliopsoas", "psoas", "iliacus"],
    ),
    (Muscle::RectusFemoris, &["rectus femoris", "rect fem"]),
    (
        Muscle::Hamstrings,
        &[
            "hamstring",
            "semimembranosus",
            "semitendinosus",
            "biceps femoris",
            "bic fem",
        ],
    ),
    (
        Muscle::Quadriceps,
        &["quadriceps", "quads", "vastus", "vasti"],
    ),
    (Muscle::Gastrocnemius, &["gastrocnemius", "gastroc"]),
    (Muscle::TibialisAnterior, &["tibialis anterior", "tib ant"]),
    (Muscle::GluteusMaximus, &["gluteus maximus", "glut max"]),
];

impl Muscle {
    pub const ALL: [Muscle; 7] = [
        Muscle::HipFlexors,
        Muscle::RectusFemoris,
        Muscle::Hamstrings,
        Muscle::Quadriceps,
        Muscle::Gastrocnemius,
        Muscle::TibialisAnterior,
        Muscle::GluteusMaximus,
    ];

    /// The name used in mappings and documents (`hip_flexors`).
    pub fn key(self) -> &'static str {
        match self {
            Muscle::HipFlexors => "hip_flexors",
            Muscle::RectusFemoris => "rectus_femoris",
            Muscle::Hamstrings => "hamstrings",
            Muscle::Quadriceps => "quadriceps",
            Muscle::Gastrocnemius => "gastrocnemius",
            Muscle::TibialisAnterior => "tibialis_anterior",
            Muscle::GluteusMaximus => "gluteus_maximus",
        }
    }

    /// The group named in `text` (a label or description), if any. Rectus femoris is
    /// looked for before the quadriceps and hip flexors it belongs to.
    pub fn named_in(text: &str) -> Option<Muscle> {
        let t = normalised(text);
        let order = [1, 0, 2, 3, 4, 5, 6];
        order
            .into_iter()
            .map(|i| VOCABULARY[i])
            .find_map(|(m, words)| {
                words
                    .iter()
                    .any(|w| t.contains(w) || t.replace(' ', "").contains(&w.replace(' ', "")))
                    .then_some(m)
            })
    }

    fn from_key(key: &str) -> Option<Muscle> {
        Muscle::ALL.into_iter().find(|m| m.key() == key)
    }
}

impl fmt::Display for Muscle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.key().replace('_', " "))
    }
}

fn normalised(text: &str) -> String {
    text.to_lowercase()
        .chars()
        .map(|c| if matches!(c, '_' | '-' | '.') { ' ' } else { c })
        .collect()
}

/// The side a label or description names: the words left/right (gauche/droite), or a
/// single `L`/`R`/`G`/`D` before a separator or a capital (`L_HAM`, `LHamstrings`,
/// `R Hip Flexors`) or after a separator at the end (`HAM_L`).
pub fn side_named_in(text: &str) -> Option<Leg> {
    let t = normalised(text);
    let words: Vec<&str> = t.split_whitespace().collect();
    for w in &words {
        match *w {
            "left" | "gauche" => return Some(Leg::Left),
            "right" | "droite" => return Some(Leg::Right),
            _ => {}
        }
    }
    let letter = |c: char| match c.to_ascii_uppercase() {
        'L' | 'G' => Some(Leg::Left),
        'R' | 'D' => Some(Leg::Right),
        _ => None,
    };
    let chars: Vec<char> = text.trim().chars().collect();
    if chars.len() >= 2 {
        let second = chars[1];
        if matches!(second, '_' | '-' | '.' | ' ')
            || (second.is_uppercase() && chars.len() > 2 && chars[2].is_lowercase())
        {
            if let Some(leg) = letter(chars[0]) {
                return Some(leg);
            }
        }
    }
    if words.len() >= 2 {
        let last = words[words.len() - 1];
        if last.len() == 1 {
            return last.chars().next().and_then(letter);
        }
    }
    None
}

/// Why a channel records the muscle it is taken for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AssignedBy {
    /// The mapping named it.
    Mapping,
    /// Its label or description names the muscle, the file's side parameter the side.
    FileSide,
    /// Its label or description names the muscle and the side.
    Name,
    /// Its label or description names the muscle; one of a pair without sides, taken
    /// as left then right.
    PairOrder,
}

impl fmt::Display for AssignedBy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AssignedBy::Mapping => "named by the mapping",
            AssignedBy::FileSide => "muscle from its label or description, side from the file's side parameter",
            AssignedBy::Name => "muscle and side from its label or description",
            AssignedBy::PairOrder => "muscle from its description; one of an unnamed pair, taken as left then right (override with --emg)",
        })
    }
}

/// One channel taken for one muscle group of one leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Assignment {
    /// Index into the trial's channels.
    #[serde(skip)]
    pub index: usize,
    pub channel: String,
    pub leg: Leg,
    pub muscle: Muscle,
    pub by: AssignedBy,
    pub why: String,
}

/// A channel not used, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unused {
    pub channel: String,
    pub why: String,
}

/// Why channels could not be assigned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EmgMapError {
    #[error(
        "--emg: '{entry}': expected LEG.MUSCLE=CHANNEL with LEG left or right and MUSCLE one of {}",
        muscle_keys()
    )]
    Entry { entry: String },
    #[error("--emg: channel '{name}' does not exist; the channels are: {}", available.join(", "))]
    MissingChannel {
        name: String,
        available: Vec<String>,
    },
    #[error("the trial has no EMG channel (no analog channel besides the force plates')")]
    NoChannels,
}

fn muscle_keys() -> String {
    Muscle::ALL.map(Muscle::key).join(", ")
}

/// `left.hip_flexors=EMG11,right.hamstrings=EMG4`: (leg, muscle, channel label) entries.
pub fn parse_emg_map(spec: &str) -> Result<Vec<(Leg, Muscle, String)>, EmgMapError> {
    spec.split(',')
        .map(str::trim)
        .filter(|e| !e.is_empty())
        .map(|entry| {
            let bad = || EmgMapError::Entry {
                entry: entry.to_string(),
            };
            let (key, channel) = entry.split_once('=').ok_or_else(bad)?;
            let (leg, muscle) = key.trim().split_once('.').ok_or_else(bad)?;
            let leg = match leg.trim().to_lowercase().as_str() {
                "left" | "l" => Leg::Left,
                "right" | "r" => Leg::Right,
                _ => return Err(bad()),
            };
            let muscle = Muscle::from_key(muscle.trim()).ok_or_else(bad)?;
            let channel = channel.trim();
            if channel.is_empty() {
                return Err(bad());
            }
            Ok((leg, muscle, channel.to_string()))
        })
        .collect()
}

fn leg_name(leg: Leg) -> &'static str {
    match leg {
        Leg::Left => "left",
        Leg::Right => "right",
    }
}

/// Assign `channels` to muscles: by `map` when given, else by the vocabulary (see the
/// module's rules). Returns the assignments and the channels left unused.
pub fn assign(
    channels: &[AnalogChannel],
    map: Option<&[(Leg, Muscle, String)]>,
) -> Result<(Vec<Assignment>, Vec<Unused>), EmgMapError> {
    if channels.is_empty() {
        return Err(EmgMapError::NoChannels);
    }
    let mut out = Vec::new();
    if let Some(map) = map {
        for (leg, muscle, name) in map {
            let index = channels
                .iter()
                .position(|c| c.label.eq_ignore_ascii_case(name))
                .ok_or_else(|| EmgMapError::MissingChannel {
                    name: name.clone(),
                    available: channels.iter().map(|c| c.label.clone()).collect(),
                })?;
            out.push(Assignment {
                index,
                channel: channels[index].label.clone(),
                leg: *leg,
                muscle: *muscle,
                by: AssignedBy::Mapping,
                why: format!(
                    "{}.{}={}: {}",
                    leg_name(*leg),
                    muscle.key(),
                    name,
                    AssignedBy::Mapping
                ),
            });
        }
        let unused = channels
            .iter()
            .enumerate()
            .filter(|(i, _)| !out.iter().any(|a| a.index == *i))
            .map(|(_, c)| Unused {
                channel: c.label.clone(),
                why: "not in the mapping".into(),
            })
            .collect();
        return Ok((out, unused));
    }
    let named: Vec<Option<Muscle>> = channels
        .iter()
        .map(|c| Muscle::named_in(&c.label).or_else(|| Muscle::named_in(&c.description)))
        .collect();
    let mut unused = Vec::new();
    let mut k = 0;
    while k < channels.len() {
        let c = &channels[k];
        let Some(muscle) = named[k] else {
            unused.push(Unused {
                channel: c.label.clone(),
                why: format!(
                    "its label and description ('{}') name no muscle of the vocabulary; name it with --emg",
                    c.description
                ),
            });
            k += 1;
            continue;
        };
        let side = c.side.map(|s| (s, AssignedBy::FileSide)).or_else(|| {
            side_named_in(&c.label)
                .or_else(|| side_named_in(&c.description))
                .map(|s| (s, AssignedBy::Name))
        });
        if let Some((leg, by)) = side {
            out.push(assignment(k, c, leg, muscle, by));
            k += 1;
            continue;
        }
        // A pair of sideless channels naming the same muscle: left, then right.
        let pair = k + 1 < channels.len()
            && named[k + 1] == Some(muscle)
            && channels[k + 1].side.is_none()
            && side_named_in(&channels[k + 1].label).is_none()
            && side_named_in(&channels[k + 1].description).is_none();
        if pair {
            out.push(assignment(k, c, Leg::Left, muscle, AssignedBy::PairOrder));
            out.push(assignment(
                k + 1,
                &channels[k + 1],
                Leg::Right,
                muscle,
                AssignedBy::PairOrder,
            ));
            k += 2;
        } else {
            unused.push(Unused {
                channel: c.label.clone(),
                why: format!("names the {muscle} but no side; give it with --emg"),
            });
            k += 1;
        }
    }
    Ok((out, unused))
}

fn assignment(
    index: usize,
    c: &AnalogChannel,
    leg: Leg,
    muscle: Muscle,
    by: AssignedBy,
) -> Assignment {
    Assignment {
        index,
        channel: c.label.clone(),
        leg,
        muscle,
        by,
        why: format!("{} {muscle}: {by}", leg_name(leg)),
    }
}

/// Why an EMG table was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EmgTableError {
    #[error("{path}: cannot read the file: {message}")]
    Io { path: String, message: String },
    #[error("{path}: {message}")]
    Storage { path: String, message: String },
    #[error("{path}, line {line}: {why}")]
    Line {
        path: String,
        line: usize,
        why: String,
    },
    #[error("{path}: {why}")]
    Table { path: String, why: String },
}

/// An EMG table: a CSV file (a header row `time,NAME [UNIT],...`, then one row per
/// sample, time in s) or an OpenSim Storage file (`.sto`/`.mot`, `time` then one column
/// per channel); every column after time is a channel, its unit from a trailing
/// `[UNIT]` of its label. The rows must be evenly spaced in time.
pub fn read_emg_table(path: &Path) -> Result<Vec<AnalogChannel>, EmgTableError> {
    let label = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let (labels, columns) = if ext == "sto" || ext == "mot" {
        let s = read_storage(path).map_err(|e| EmgTableError::Storage {
            path: label.clone(),
            message: e.to_string(),
        })?;
        (s.labels, s.columns)
    } else {
        let text = std::fs::read_to_string(path).map_err(|e| EmgTableError::Io {
            path: label.clone(),
            message: e.to_string(),
        })?;
        parse_csv_table(&text, &label)?
    };
    channels_of_table(&label, &labels, &columns)
}

fn parse_csv_table(text: &str, path: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), EmgTableError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or(EmgTableError::Table {
        path: path.into(),
        why: "empty: expected a header row 'time,NAME,...'".into(),
    })?;
    let labels: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let mut columns = vec![Vec::new(); labels.len()];
    for (i, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != labels.len() {
            return Err(EmgTableError::Line {
                path: path.into(),
                line: i + 1,
                why: format!("{} cells, the header has {}", cells.len(), labels.len()),
            });
        }
        for (c, cell) in cells.iter().enumerate() {
            let v: f64 = cell.trim().parse().map_err(|_| EmgTableError::Line {
                path: path.into(),
                line: i + 1,
                why: format!("column '{}': '{}' is not a number", labels[c], cell.trim()),
            })?;
            if !v.is_finite() {
                return Err(EmgTableError::Line {
                    path: path.into(),
                    line: i + 1,
                    why: format!("column '{}': {v} is not finite", labels[c]),
                });
            }
            columns[c].push(v);
        }
    }
    Ok((labels, columns))
}

fn channels_of_table(
    path: &str,
    labels: &[String],
    columns: &[Vec<f64>],
) -> Result<Vec<AnalogChannel>, EmgTableError> {
    let bad = |why: String| EmgTableError::Table {
        path: path.into(),
        why,
    };
    let time = match labels.first().map(|l| l.to_lowercase()) {
        Some(t) if t.starts_with("time") => &columns[0],
        _ => {
            return Err(bad(
                "the first column must be the time (s), labelled 'time'".into(),
            ));
        }
    };
    if labels.len() < 2 {
        return Err(bad("no channel column after the time".into()));
    }
    let rate_hz = crate::signal::sample_rate_hz(time).map_err(|e| bad(format!("time: {e}")))?;
    Ok(labels[1..]
        .iter()
        .zip(&columns[1..])
        .map(|(l, values)| {
            let (name, unit) = match l.rsplit_once('[') {
                Some((n, u)) if u.ends_with(']') => (
                    n.trim().to_string(),
                    u.trim_end_matches(']').trim().to_string(),
                ),
                _ => (l.trim().to_string(), String::new()),
            };
            AnalogChannel {
                label: name,
                description: String::new(),
                unit,
                rate_hz,
                start_s: time[0],
                values: values.clone(),
                side: None,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(label: &str, description: &str) -> AnalogChannel {
        AnalogChannel {
            label: label.into(),
            description: description.into(),
            unit: "V".into(),
            rate_hz: 1000.0,
            start_s: 0.0,
            values: vec![0.0; 10],
            side: None,
        }
    }

    #[test]
    fn the_vocabulary_names_muscles_and_sides() {
        assert_eq!(Muscle::named_in("Hip Flexors"), Some(Muscle::HipFlexors));
        assert_eq!(Muscle::named_in("L_RectFem"), Some(Muscle::RectusFemoris));
        assert_eq!(
            Muscle::named_in("Vastus Lateralis"),
            Some(Muscle::Quadriceps)
        );
        assert_eq!(
            Muscle::named_in("Lateral Hamstrings"),
            Some(Muscle::Hamstrings)
        );
        assert_eq!(Muscle::named_in("EMG Channel #13"), None);
        assert_eq!(side_named_in("LHamstrings"), Some(Leg::Left));
        assert_eq!(side_named_in("R_VL"), Some(Leg::Right));
        assert_eq!(side_named_in("Gastroc droite"), Some(Leg::Right));
        assert_eq!(side_named_in("HAM_G"), Some(Leg::Left));
        assert_eq!(side_named_in("Lateral Hamstrings"), None);
        assert_eq!(side_named_in("EMG11"), None);
    }

    #[test]
    fn unnamed_pairs_are_left_then_right_and_a_mapping_overrides() {
        let chans = vec![
            channel("EMG11", "Hip Flexors"),
            channel("EMG12", "Hip Flexors"),
            channel("EMG13", "EMG Channel #13"),
            channel("R_Hamstrings", ""),
        ];
        let (a, unused) = assign(&chans, None).unwrap();
        assert_eq!(a.len(), 3);
        assert_eq!((a[0].leg, a[0].by), (Leg::Left, AssignedBy::PairOrder));
        assert_eq!((a[1].leg, a[1].by), (Leg::Right, AssignedBy::PairOrder));
        assert_eq!((a[2].leg, a[2].muscle), (Leg::Right, Muscle::Hamstrings));
        assert_eq!(unused[0].channel, "EMG13");
        let map = parse_emg_map("right.hip_flexors=EMG11, left.hip_flexors=emg12").unwrap();
        let (a, _) = assign(&chans, Some(&map)).unwrap();
        assert_eq!((a[0].channel.as_str(), a[0].leg), ("EMG11", Leg::Right));
        let map = parse_emg_map("left.hamstrings=EMG3").unwrap();
        let e = assign(&chans, Some(&map)).unwrap_err().to_string();
        assert!(
            e.contains("'EMG3' does not exist") && e.contains("EMG11, EMG12, EMG13, R_Hamstrings"),
            "{e}"
        );
        let e = parse_emg_map("left.biceps=EMG3").unwrap_err().to_string();
        assert!(e.contains("hip_flexors, rectus_femoris"), "{e}");
    }

    #[test]
    fn a_csv_table_gives_one_channel_per_column() {
        let text = "time,L_HAM [mV],R_HAM [mV]\n0,1,2\n0.001,3,4\n0.002,5,6\n0.003,7,8\n";
        let (labels, columns) = parse_csv_table(text, "t.csv").unwrap();
        let c = channels_of_table("t.csv", &labels, &columns).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!((c[1].label.as_str(), c[1].unit.as_str()), ("R_HAM", "mV"));
        assert!((c[0].rate_hz - 1000.0).abs() < 1e-6);
        assert_eq!(c[1].values, vec![2.0, 4.0, 6.0, 8.0]);
        let e = parse_csv_table("time,a\n0,x\n", "t.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 2") && e.contains("'x' is not a number"),
            "{e}"
        );
    }
}
