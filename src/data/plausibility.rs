//! Is a measurement one human swing? The checks every reader's result passes before
//! anything is fitted to it, so that data in the wrong unit, on the wrong clock or
//! with a broken cell are refused instead of coming back as a confident, wrong fit.
//!
//! [`check`] applies the rules to a [`Measurement`] (whatever file it was read from):
//! - every angle within the range a human swing can have ([`ANGLE_RANGES_DEG`]);
//! - the shank moves by at least [`MIN_SHANK_MOTION_DEG`] (a swing that hardly moves
//!   is usually radians in a `_deg` column);
//! - no angle changes faster than [`MAX_ANGULAR_RATE_DEG_S`] between two samples;
//! - every sampling interval within [`SAMPLING_INTERVAL_S`] (20 Hz to 5 kHz);
//! - the swing lasts [`SWING_DURATION_S`] (0.2–1.5 s; a time axis in milliseconds
//!   labelled seconds is named as such);
//! - the first sample at t ≥ 0 (a clock that starts earlier is given an explicit offset).
//!
//! What breaks a rule refuses the data with [`ImplausibleData`], which names every
//! broken rule and how to override it; with [`Rules::accept_implausible`] the same
//! findings come back as [`PlausibilityWarning`]s, which every output then carries.
//! File size and row count are capped by the readers themselves ([`MAX_FILE_BYTES`],
//! [`MAX_DATA_ROWS`], [`read_capped`]).

use std::fmt;
use std::io::Read;
use std::path::Path;

use thiserror::Error;

use super::csv::Measurement;
use super::error::DataError;

/// The largest data file a reader takes (bytes): a swing at 5 kHz is a few hundred kB.
pub const MAX_FILE_BYTES: u64 = 64 << 20;
/// The most data rows a swing file may have (1.5 s at 5 kHz is 7500).
pub const MAX_DATA_ROWS: usize = 100_000;

/// The angle ranges a human swing can have, degrees from the vertical (counter-clockwise
/// positive): well beyond normal walking (θ about −30…+15°, σ −25…+35°, φ −70…+40°) so
/// that fast walking, running and pathological gait pass.
pub const ANGLE_RANGES_DEG: [(AngleChannel, f64, f64); 3] = [
    (AngleChannel::Theta, -60.0, 60.0),
    (AngleChannel::Sigma, -70.0, 100.0),
    (AngleChannel::Phi, -120.0, 80.0),
];
/// The smallest range of motion of the shank over a swing (deg); walking gives 50–80°.
pub const MIN_SHANK_MOTION_DEG: f64 = 10.0;
/// The fastest an angle may change between two samples (deg/s); the shank peaks at
/// 400–700 deg/s in walking and about 1200 deg/s in sprinting.
pub const MAX_ANGULAR_RATE_DEG_S: f64 = 2000.0;
/// Sampling intervals allowed (s): 20 Hz to 5 kHz.
pub const SAMPLING_INTERVAL_S: (f64, f64) = (2e-4, 0.05);
/// How long a swing lasts (s), toe-off to heel strike.
pub const SWING_DURATION_S: (f64, f64) = (0.2, 1.5);

/// One of the three measured angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngleChannel {
    Theta,
    Sigma,
    Phi,
}

impl AngleChannel {
    pub const ALL: [AngleChannel; 3] = [Self::Theta, Self::Sigma, Self::Phi];

    /// The column stem of the CSV format (`theta` of `theta_deg`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Theta => "theta",
            Self::Sigma => "sigma",
            Self::Phi => "phi",
        }
    }

    fn what(self) -> &'static str {
        match self {
            Self::Theta => "stance-leg angle theta",
            Self::Sigma => "thigh angle sigma",
            Self::Phi => "shank angle phi",
        }
    }

    fn series(self, m: &Measurement) -> &[f64] {
        match self {
            Self::Theta => &m.theta_rad,
            Self::Sigma => &m.sigma_rad,
            Self::Phi => &m.phi_rad,
        }
    }
}

/// What to do with data that break a rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rules {
    /// Take the data anyway; every finding becomes a [`PlausibilityWarning`].
    pub accept_implausible: bool,
}

/// One broken rule, with the numbers that break it.
#[derive(Debug, Clone, PartialEq)]
pub enum Implausibility {
    /// An angle outside the range of a human swing.
    AngleOutOfRange {
        channel: AngleChannel,
        sample: usize,
        time_s: f64,
        value_deg: f64,
        lower_deg: f64,
        upper_deg: f64,
    },
    /// The shank hardly moves; `radians_likely` when every number is within ±π as well.
    TooLittleMotion {
        range_deg: f64,
        radians_likely: bool,
    },
    /// An angle jumps between two samples.
    AngularRateTooHigh {
        channel: AngleChannel,
        sample: usize,
        time_s: f64,
        rate_deg_s: f64,
    },
    /// Times look like milliseconds in a `time_s` column.
    TimeInMilliseconds { duration: f64, interval: f64 },
    /// A sampling interval outside [`SAMPLING_INTERVAL_S`].
    SamplingInterval {
        sample: usize,
        time_s: f64,
        interval_s: f64,
    },
    /// The record is shorter or longer than a swing.
    SwingDuration { duration_s: f64 },
    /// The first sample is before t = 0.
    NegativeStart { time_s: f64 },
}

/// A number as messages print it: four significant digits, however large.
pub(crate) struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
            write!(f, "{v:.3e}")
        } else {
            let s = format!("{v:.4}");
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.')
            } else {
                &s
            };
            f.write_str(s)
        }
    }
}

impl fmt::Display for Implausibility {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::AngleOutOfRange {
                channel,
                sample,
                time_s,
                value_deg,
                lower_deg,
                upper_deg,
            } => write!(
                f,
                "the {} is {} deg at sample {} (t = {} s), outside the {}..{} deg a human swing can have",
                channel.what(),
                Num(value_deg),
                sample + 1,
                Num(time_s),
                lower_deg,
                upper_deg
            ),
            Self::TooLittleMotion {
                range_deg,
                radians_likely,
            } => {
                write!(
                    f,
                    "the shank moves by only {} deg over the record (a swing moves it by {MIN_SHANK_MOTION_DEG} deg or more)",
                    Num(range_deg)
                )?;
                if radians_likely {
                    f.write_str(
                        "; every angle is within ±3.2, so these look like radians in _deg columns: \
                         name the columns theta_rad, sigma_rad, phi_rad",
                    )?;
                }
                Ok(())
            }
            Self::AngularRateTooHigh {
                channel,
                sample,
                time_s,
                rate_deg_s,
            } => write!(
                f,
                "the {} changes at {} deg/s between samples {} and {} (t = {} s); no human swing moves faster than {MAX_ANGULAR_RATE_DEG_S} deg/s (a broken cell or a jump in the record?)",
                channel.what(),
                Num(rate_deg_s),
                sample,
                sample + 1,
                Num(time_s)
            ),
            Self::TimeInMilliseconds { duration, interval } => write!(
                f,
                "the record lasts {} s sampled every {} s: the time column looks like milliseconds; give seconds in time_s",
                Num(duration),
                Num(interval)
            ),
            Self::SamplingInterval {
                sample,
                time_s,
                interval_s,
            } => write!(
                f,
                "samples {} and {} (t = {} s) are {} s apart, outside the {}..{} s of a motion-capture record (20 Hz to 5 kHz)",
                sample,
                sample + 1,
                Num(time_s),
                Num(interval_s),
                SAMPLING_INTERVAL_S.0,
                SAMPLING_INTERVAL_S.1
            ),
            Self::SwingDuration { duration_s } => write!(
                f,
                "the record lasts {} s; a swing, toe-off to heel strike, lasts {}..{} s",
                Num(duration_s),
                SWING_DURATION_S.0,
                SWING_DURATION_S.1
            ),
            Self::NegativeStart { time_s } => write!(
                f,
                "the first sample is at t = {} s; a swing record starts at t >= 0 (if the clock starts earlier, \
                 shift it with --time-offset-s, JSON option time_offset_s)",
                Num(time_s)
            ),
        }
    }
}

/// Data refused as implausible: every broken rule, and how to override.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{path}: the data do not look like a human swing: {}. If they are right, run again with \
     --accept-implausible (JSON option accept_implausible: true); every result then carries a warning",
    findings.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
)]
pub struct ImplausibleData {
    pub path: String,
    pub findings: Vec<Implausibility>,
}

/// What the checks let through but every output must say.
#[derive(Debug, Clone, PartialEq)]
pub enum PlausibilityWarning {
    /// A broken rule overridden with `--accept-implausible`.
    Accepted(Implausibility),
    /// The swing's stance leg breaks what the model assumes of it (a trial's swing).
    ModelAssumption(super::assumptions::BrokenAssumption),
}

impl fmt::Display for PlausibilityWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Accepted(finding) => {
                write!(
                    f,
                    "implausible data accepted (--accept-implausible): {finding}"
                )
            }
            Self::ModelAssumption(broken) => write!(f, "{broken}"),
        }
    }
}

/// Check a measurement against the rules of a human swing.
pub fn check(m: &Measurement, rules: &Rules) -> Result<Vec<PlausibilityWarning>, ImplausibleData> {
    let findings = findings(m);
    if findings.is_empty() {
        return Ok(Vec::new());
    }
    if rules.accept_implausible {
        return Ok(findings
            .into_iter()
            .map(PlausibilityWarning::Accepted)
            .collect());
    }
    Err(ImplausibleData {
        path: m.path.clone(),
        findings,
    })
}

/// Every broken rule, at most one per rule and channel (the first sample that breaks it).
pub fn findings(m: &Measurement) -> Vec<Implausibility> {
    let mut out = Vec::new();
    let t = &m.time_s;
    if t.len() < 2 {
        return out;
    }
    time_findings(t, &mut out);
    for (channel, lower_deg, upper_deg) in ANGLE_RANGES_DEG {
        let series = channel.series(m);
        if let Some((sample, v)) = series
            .iter()
            .map(|v| v.to_degrees())
            .enumerate()
            .find(|(_, v)| !(lower_deg..=upper_deg).contains(v))
        {
            out.push(Implausibility::AngleOutOfRange {
                channel,
                sample,
                time_s: t[sample],
                value_deg: v,
                lower_deg,
                upper_deg,
            });
        }
        let rate = |i: usize| (series[i + 1] - series[i]).to_degrees() / (t[i + 1] - t[i]);
        if let Some(i) = (0..t.len() - 1).find(|&i| rate(i).abs() > MAX_ANGULAR_RATE_DEG_S) {
            out.push(Implausibility::AngularRateTooHigh {
                channel,
                sample: i + 1,
                time_s: t[i],
                rate_deg_s: rate(i),
            });
        }
    }
    let phi_deg = || m.phi_rad.iter().map(|v| v.to_degrees());
    let range_deg =
        phi_deg().fold(f64::NEG_INFINITY, f64::max) - phi_deg().fold(f64::INFINITY, f64::min);
    if range_deg < MIN_SHANK_MOTION_DEG {
        let radians_likely = AngleChannel::ALL
            .iter()
            .flat_map(|c| c.series(m))
            .all(|v| v.to_degrees().abs() <= 3.2);
        out.push(Implausibility::TooLittleMotion {
            range_deg,
            radians_likely,
        });
    }
    out
}

fn time_findings(t: &[f64], out: &mut Vec<Implausibility>) {
    let n = t.len();
    let duration = t[n - 1] - t[0];
    let mut intervals: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let first_bad = intervals
        .iter()
        .position(|h| !(SAMPLING_INTERVAL_S.0..=SAMPLING_INTERVAL_S.1).contains(h));
    intervals.sort_by(f64::total_cmp);
    let median = intervals[intervals.len() / 2];
    let ms = |v: f64, (lo, hi): (f64, f64)| (lo..=hi).contains(&(v * 1e-3));
    let duration_ok = (SWING_DURATION_S.0..=SWING_DURATION_S.1).contains(&duration);
    if !duration_ok && ms(duration, SWING_DURATION_S) && ms(median, SAMPLING_INTERVAL_S) {
        out.push(Implausibility::TimeInMilliseconds {
            duration,
            interval: median,
        });
    } else {
        if let Some(i) = first_bad {
            out.push(Implausibility::SamplingInterval {
                sample: i + 1,
                time_s: t[i],
                interval_s: t[i + 1] - t[i],
            });
        }
        if !duration_ok {
            out.push(Implausibility::SwingDuration {
                duration_s: duration,
            });
        }
    }
    if t[0] < 0.0 {
        out.push(Implausibility::NegativeStart { time_s: t[0] });
    }
}

/// A file's bytes, refused beyond [`MAX_FILE_BYTES`] without reading further (so a
/// device such as `/dev/zero` given as a data file ends in an error, not a hang).
pub fn read_capped(path: &Path) -> Result<Vec<u8>, DataError> {
    read_at_most(path, MAX_FILE_BYTES).map_err(|e| match e {
        CappedReadError::Io(message) => DataError::Io {
            path: path.display().to_string(),
            message,
        },
        CappedReadError::TooLarge { max_bytes } => DataError::TooLarge {
            path: path.display().to_string(),
            max_bytes,
        },
    })
}

/// Why [`read_at_most`] gave no bytes; each reader words it in its own error type.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CappedReadError {
    #[error("{0}")]
    Io(String),
    #[error("it holds more than {max_bytes} bytes, the most this reader takes: not read further")]
    TooLarge { max_bytes: u64 },
}

/// A file's bytes if it holds at most `max_bytes`: a regular file larger than that is
/// refused from its size before it is opened, and anything else (a device such as
/// `/dev/zero`, a pipe) is read no further than `max_bytes + 1` bytes, so an endless
/// stream ends in an error instead of filling the memory.
pub fn read_at_most(path: &Path, max_bytes: u64) -> Result<Vec<u8>, CappedReadError> {
    let io = |e: std::io::Error| CappedReadError::Io(e.to_string());
    let too_large = CappedReadError::TooLarge { max_bytes };
    if let Ok(meta) = std::fs::metadata(path)
        && meta.is_file()
        && meta.len() > max_bytes
    {
        return Err(too_large);
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large);
    }
    Ok(bytes)
}
