//! A trial cut into swings: each foot off of a leg to that leg's next foot strike.
//!
//! A swing of leg L is a [`Measurement`] of the kinematic samples from the first at or
//! after the foot off to the last at or before the foot strike: σ and φ are L's thigh
//! and shank, θ is the other leg's hip → ankle line (the stance leg). A swing whose foot
//! off or foot strike lies outside the record, or that has gaps, or too few samples, is
//! listed with its [`SwingDefect`] and cannot be fitted; the others are kept.

use serde::Serialize;
use thiserror::Error;

use super::csv::{MIN_DATA_ROWS, Measurement, Surroundings};
use super::events::{EventSource, GaitEvents};
use super::opensim::leg_name;
use super::trial::{GaitEventKind, Trial};
use crate::model::walker::Leg;

/// Why a swing cannot be used.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SwingDefect {
    /// The foot off lies before the record (the leg's first event is a strike).
    CutByStart,
    /// The foot strike lies after the record (the leg's last event is a foot off).
    CutByEnd,
    /// Samples without valid angles inside the swing (indices into the trial, 0-based).
    Gaps {
        samples: Vec<usize>,
        times_s: Vec<f64>,
    },
    /// Fewer samples than a fit needs.
    TooFewSamples { samples: usize, min: usize },
    /// The file's or the plates' events contradict the motion (see
    /// [`super::event_check`]).
    ContradictsKinematics(super::event_check::EventContradiction),
}

impl std::fmt::Display for SwingDefect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::CutByStart => {
                f.write_str("cut by the start of the record: its foot off is not in the trial")
            }
            Self::CutByEnd => {
                f.write_str("cut by the end of the record: its foot strike is not in the trial")
            }
            Self::Gaps { samples, times_s } => write!(
                f,
                "gaps inside the swing: {} sample{} without valid angles ({})",
                samples.len(),
                if samples.len() == 1 { "" } else { "s" },
                sample_ranges(samples, times_s)
            ),
            Self::TooFewSamples { samples, min } => {
                write!(
                    f,
                    "only {samples} samples between foot off and foot strike; a fit needs {min}"
                )
            }
            Self::ContradictsKinematics(c) => c.fmt(f),
        }
    }
}

/// `samples 12-14 (0.200-0.233 s), 20 (0.333 s)`: runs of sample indices (0-based, the
/// trial's own, as the JSON's `defect.samples` lists them) with their times.
fn sample_ranges(samples: &[usize], times_s: &[f64]) -> String {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for (k, &s) in samples.iter().enumerate() {
        match runs.last_mut() {
            Some((_, end)) if samples[*end] + 1 == s => *end = k,
            _ => runs.push((k, k)),
        }
    }
    let parts: Vec<String> = runs
        .iter()
        .map(|&(a, b)| {
            if a == b {
                format!("{} ({:.3} s)", samples[a], times_s[a])
            } else {
                format!(
                    "{}-{} ({:.3}-{:.3} s)",
                    samples[a], samples[b], times_s[a], times_s[b]
                )
            }
        })
        .collect();
    format!(
        "sample{} {}",
        if samples.len() == 1 { "" } else { "s" },
        parts.join(", ")
    )
}

/// One swing of a trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Swing {
    /// 1-based, in order of time over both legs (the number `--swing` takes).
    pub number: usize,
    pub leg: Leg,
    /// On the file's clock; None when outside the record.
    pub toe_off_s: Option<f64>,
    pub heel_strike_s: Option<f64>,
    /// The trial's samples inside the swing (0-based, end exclusive).
    pub first_sample: usize,
    pub end_sample: usize,
    pub events_from: EventSource,
    pub defect: Option<SwingDefect>,
}

impl Swing {
    pub fn samples(&self) -> usize {
        self.end_sample - self.first_sample
    }

    pub fn complete(&self) -> bool {
        self.defect.is_none()
    }

    /// `swing 3 (left, 0.788-1.246 s)`.
    pub fn label(&self) -> String {
        let t = |x: Option<f64>| x.map_or("?".to_string(), |v| format!("{v:.3}"));
        format!(
            "swing {} ({}, {}-{} s)",
            self.number,
            leg_name(self.leg),
            t(self.toe_off_s),
            t(self.heel_strike_s)
        )
    }
}

/// Why a swing could not be made into a measurement, or no swing was found.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SwingError {
    #[error("{path}: {label} cannot be used: {defect}")]
    Incomplete {
        path: String,
        label: String,
        defect: SwingDefect,
    },
    #[error("{path}: no swing {number}; the trial has {count} swings (see `walkcycle swings`)")]
    NoSuchSwing {
        path: String,
        number: usize,
        count: usize,
    },
    #[error("{path}: no complete swing{which} (events from {events_from}): {listing}")]
    NoCompleteSwing {
        path: String,
        which: String,
        events_from: EventSource,
        listing: String,
    },
}

/// Cut the trial into the swings its events delimit.
pub fn cut_swings(trial: &Trial, events: &GaitEvents) -> Vec<Swing> {
    let mut swings = Vec::new();
    let t = &trial.time_s;
    let (t_first, t_last) = (t[0], t[t.len() - 1]);
    for leg in [Leg::Left, Leg::Right] {
        // Events outside the kinematics (force plates recorded longer than the
        // coordinates) delimit no swing of this record.
        let own: Vec<_> = events
            .events
            .iter()
            .filter(|e| e.leg == leg && (t_first..=t_last).contains(&e.time_s))
            .collect();
        for (k, e) in own.iter().enumerate() {
            let (off, strike) = match e.kind {
                GaitEventKind::FootOff => {
                    let next = own.get(k + 1);
                    match next {
                        Some(n) if n.kind == GaitEventKind::FootStrike => {
                            (Some(e.time_s), Some(n.time_s))
                        }
                        // Two foot offs in a row: the strike between them is missing.
                        Some(_) => continue,
                        None => (Some(e.time_s), None),
                    }
                }
                // A strike with no foot off before it: a swing cut by the start.
                GaitEventKind::FootStrike if k == 0 => (None, Some(e.time_s)),
                GaitEventKind::FootStrike => continue,
            };
            let first_sample = t.partition_point(|&x| x < off.unwrap_or(t_first));
            let end_sample = t.partition_point(|&x| x <= strike.unwrap_or(t_last));
            let mut swing = Swing {
                number: 0,
                leg,
                toe_off_s: off,
                heel_strike_s: strike,
                first_sample,
                end_sample: end_sample.max(first_sample),
                events_from: events.source,
                defect: None,
            };
            swing.defect = defect(trial, &swing);
            swings.push(swing);
        }
    }
    let start = |s: &Swing| s.toe_off_s.or(s.heel_strike_s).unwrap_or(0.0);
    swings.sort_by(|a, b| start(a).total_cmp(&start(b)));
    for (i, s) in swings.iter_mut().enumerate() {
        s.number = i + 1;
    }
    swings
}

fn defect(trial: &Trial, s: &Swing) -> Option<SwingDefect> {
    if s.toe_off_s.is_none() {
        return Some(SwingDefect::CutByStart);
    }
    if s.heel_strike_s.is_none() {
        return Some(SwingDefect::CutByEnd);
    }
    let (swing, stance) = (trial.leg(s.leg), trial.leg(other(s.leg)));
    let gaps: Vec<usize> = (s.first_sample..s.end_sample)
        .filter(|&i| !(swing.valid[i] && stance.valid[i]))
        .collect();
    if !gaps.is_empty() {
        let times_s = gaps.iter().map(|&i| trial.time_s[i]).collect();
        return Some(SwingDefect::Gaps {
            samples: gaps,
            times_s,
        });
    }
    (s.samples() < MIN_DATA_ROWS).then_some(SwingDefect::TooFewSamples {
        samples: s.samples(),
        min: MIN_DATA_ROWS,
    })
}

/// The other leg.
pub fn other(leg: Leg) -> Leg {
    match leg {
        Leg::Left => Leg::Right,
        Leg::Right => Leg::Left,
    }
}

/// A complete swing as a measurement: θ the other leg's leg line, σ and φ the swinging
/// leg's thigh and shank, on the file's clock.
pub fn swing_measurement(trial: &Trial, s: &Swing) -> Result<Measurement, SwingError> {
    if let Some(defect) = &s.defect {
        return Err(SwingError::Incomplete {
            path: trial.path.clone(),
            label: s.label(),
            defect: defect.clone(),
        });
    }
    let r = s.first_sample..s.end_sample;
    let (swing, stance) = (trial.leg(s.leg), trial.leg(other(s.leg)));
    let angles = |i: usize| [stance.leg_rad[i], swing.thigh_rad[i], swing.shank_rad[i]];
    let usable = |i: &usize| swing.valid[*i] && stance.valid[*i];
    let most = (SURROUNDINGS_S * trial.rate_hz).round() as usize;
    let mut before_rad: Vec<[f64; 3]> = (0..r.start)
        .rev()
        .take_while(usable)
        .take(most)
        .map(angles)
        .collect();
    before_rad.reverse();
    let after_rad = (r.end..trial.len())
        .take_while(usable)
        .take(most)
        .map(angles)
        .collect();
    Ok(Measurement {
        path: format!("{} {}", trial.path, s.label()),
        time_s: trial.time_s[r.clone()].to_vec(),
        theta_rad: stance.leg_rad[r.clone()].to_vec(),
        sigma_rad: swing.thigh_rad[r.clone()].to_vec(),
        phi_rad: swing.shank_rad[r].to_vec(),
        notes: Vec::new(),
        surroundings: Surroundings {
            before_rad,
            after_rad,
        },
    })
}

/// How much of the trial on each side of a swing goes with it (s): enough for the
/// start transient of a 2nd-order low-pass at 3 Hz or above to die out.
pub const SURROUNDINGS_S: f64 = 1.0;

/// The swing numbered `number`, as a measurement.
pub fn swing_by_number(
    trial: &Trial,
    swings: &[Swing],
    number: usize,
) -> Result<Measurement, SwingError> {
    let s = swings
        .iter()
        .find(|s| s.number == number)
        .ok_or_else(|| SwingError::NoSuchSwing {
            path: trial.path.clone(),
            number,
            count: swings.len(),
        })?;
    swing_measurement(trial, s)
}

/// The complete swings among `swings` of the legs asked for; an error listing every
/// swing and why it cannot be used when none is complete.
pub fn complete_swings<'a>(
    trial: &Trial,
    swings: &'a [Swing],
    legs: &[Leg],
    source: EventSource,
) -> Result<Vec<&'a Swing>, SwingError> {
    let of_legs: Vec<&Swing> = swings.iter().filter(|s| legs.contains(&s.leg)).collect();
    let complete: Vec<&Swing> = of_legs.iter().copied().filter(|s| s.complete()).collect();
    if complete.is_empty() {
        let listing = if of_legs.is_empty() {
            "the events delimit no swing".to_string()
        } else {
            of_legs
                .iter()
                .map(|s| {
                    format!(
                        "{}: {}",
                        s.label(),
                        s.defect.as_ref().map_or(String::new(), ToString::to_string)
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        };
        let which = match legs {
            [leg] => format!(" of the {} leg", leg_name(*leg)),
            _ => String::new(),
        };
        return Err(SwingError::NoCompleteSwing {
            path: trial.path.clone(),
            which,
            events_from: source,
            listing,
        });
    }
    Ok(complete)
}
