//! One normalised gait cycle as a trial on a clock in seconds, and gait events given by
//! hand.
//!
//! Gait labs publish and exchange one stride, heel strike to heel strike, on a 0–1 or
//! 0–100 % axis. Given the stride time ([`CycleOptions::stride_s`], from `--cycle-s` or
//! a cadence), [`cycle_trial`] puts the axis into seconds and lays the cycle twice end
//! to end (the stride is periodic), so a swing that wraps around the cycle's end, toe-off
//! late in the cycle and heel strike early in the next, is whole in the record. A last
//! sample at 1 (100 %) is the first sample's instant of the next stride and is dropped
//! from the repeat. Foot positions are dropped (they do not repeat: the foot has
//! walked a stride on), so the kinematic event detector uses the leg angle. The samples
//! must cover at least 90 % of the axis (a record of 2.5 s is not 2.5 % of a cycle).
//!
//! Events by hand ([`parse_given_events`]): `left.toe_off=0.62,left.heel_strike=1.0`,
//! times on the file's own axis as written (a fraction or per cent of the cycle for a
//! normalised cycle, seconds otherwise). In a cycle each leg has at most one toe-off and
//! one heel strike; a heel strike at or before its toe-off lies in the next stride.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::opensim::leg_name;
use super::swings::Swing;
use super::trial::{GaitEvent, GaitEventKind, Trial};
use crate::model::walker::Leg;

/// Stride times a walking human has, s (cadence 24–240 steps/min).
pub const STRIDE_RANGE_S: [f64; 2] = [0.5, 5.0];

/// How to read a trial that is one normalised cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CycleOptions {
    /// The stride time (heel strike to the same foot's next heel strike), s.
    pub stride_s: f64,
}

impl CycleOptions {
    /// From a cadence in steps per minute (two steps a stride).
    pub fn from_cadence(steps_per_min: f64) -> Result<Self, CycleError> {
        if !(steps_per_min.is_finite() && steps_per_min > 0.0) {
            return Err(CycleError::BadCadence {
                value: steps_per_min,
            });
        }
        Self::new(120.0 / steps_per_min)
    }

    pub fn new(stride_s: f64) -> Result<Self, CycleError> {
        let [lo, hi] = STRIDE_RANGE_S;
        if !(stride_s.is_finite() && (lo..=hi).contains(&stride_s)) {
            return Err(CycleError::BadStride { stride_s, lo, hi });
        }
        Ok(Self { stride_s })
    }
}

/// The axis a normalised cycle is written on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CycleAxis {
    /// 0 to 1.
    Fraction,
    /// 0 to 100.
    Percent,
}

impl CycleAxis {
    /// The axis's length: one stride.
    pub fn period(self) -> f64 {
        match self {
            Self::Fraction => 1.0,
            Self::Percent => 100.0,
        }
    }
}

/// A trial made from one cycle: its axis and stride.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CycleClock {
    pub axis: CycleAxis,
    pub stride_s: f64,
    /// Samples of the file's one cycle (the record holds them twice).
    pub samples: usize,
}

impl CycleClock {
    /// Seconds of a time on the file's axis.
    pub fn seconds(&self, on_axis: f64) -> f64 {
        on_axis * self.stride_s / self.axis.period()
    }
}

/// A gait event given by hand, at a time on the file's own axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GivenEvent {
    pub leg: Leg,
    pub kind: GaitEventKind,
    pub at: f64,
}

/// Why a cycle or the events given by hand were refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CycleError {
    #[error(
        "--cycle-s {stride_s}: a stride of a walking human takes {lo}-{hi} s (heel strike to \
         the same foot's next heel strike)"
    )]
    BadStride { stride_s: f64, lo: f64, hi: f64 },
    #[error("--cadence {value}: expected a positive number of steps per minute")]
    BadCadence { value: f64 },
    #[error(
        "{path}: not one normalised cycle: its time axis runs {first}-{last}; a cycle runs \
         from 0 to 1 or from 0 to 100 (%). Give --cycle-s only with such a file"
    )]
    NotACycle { path: String, first: f64, last: f64 },
    #[error(
        "{path}: a normalised cycle has no clock for force plates; give the events with \
         --events-at instead of --grf"
    )]
    PlatesInACycle { path: String },
    #[error(
        "--events-at '{item}': expected LEG.EVENT=TIME with LEG left or right and EVENT \
         toe_off or heel_strike, e.g. left.toe_off=0.62"
    )]
    BadItem { item: String },
    #[error("--events-at {item}: {value} lies outside the record's time axis {first}-{last}")]
    OutsideRecord {
        item: String,
        value: f64,
        first: f64,
        last: f64,
    },
    #[error("--events-at: the {leg} leg has two {kind} events; one cycle has one of each per leg")]
    TwiceInACycle {
        leg: &'static str,
        kind: &'static str,
    },
    #[error("--events-at: no events given")]
    NoEvents,
}

/// `toe_off` or `heel_strike`.
fn kind_name(kind: GaitEventKind) -> &'static str {
    match kind {
        GaitEventKind::FootOff => "toe_off",
        GaitEventKind::FootStrike => "heel_strike",
    }
}

/// Parse `LEG.EVENT=TIME` items separated by commas, white space or new lines (`#`
/// starts a comment to the end of its line: an events file takes the same items).
pub fn parse_given_events(spec: &str) -> Result<Vec<GivenEvent>, CycleError> {
    let mut out = Vec::new();
    let uncommented: Vec<&str> = spec
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .collect();
    for item in uncommented
        .iter()
        .flat_map(|l| l.split(|c: char| c == ',' || c.is_whitespace()))
        .filter(|s| !s.is_empty())
    {
        let bad = || CycleError::BadItem { item: item.into() };
        let (key, value) = item.split_once('=').ok_or_else(bad)?;
        let (leg, kind) = key.split_once('.').ok_or_else(bad)?;
        let leg = match leg.to_ascii_lowercase().as_str() {
            "l" | "left" => Leg::Left,
            "r" | "right" => Leg::Right,
            _ => return Err(bad()),
        };
        let kind = match kind.to_ascii_lowercase().as_str() {
            "toe_off" | "foot_off" => GaitEventKind::FootOff,
            "heel_strike" | "foot_strike" => GaitEventKind::FootStrike,
            _ => return Err(bad()),
        };
        let at = value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(bad)?;
        out.push(GivenEvent { leg, kind, at });
    }
    if out.is_empty() {
        return Err(CycleError::NoEvents);
    }
    Ok(out)
}

/// The trial of one normalised cycle on a clock in seconds, the cycle laid twice (see
/// the module's documentation).
pub fn cycle_trial(
    mut trial: Trial,
    options: CycleOptions,
) -> Result<(Trial, CycleClock), CycleError> {
    let t = &trial.time_s;
    let (first, last) = (t[0], t[t.len() - 1]);
    let axis = if last <= 1.0 + 1e-9 {
        CycleAxis::Fraction
    } else {
        CycleAxis::Percent
    };
    let period = axis.period();
    // One cycle covers (nearly) its whole axis: a record of 2.5 s is not 2.5 %.
    if first < -1e-9 * period || last > period * (1.0 + 1e-9) || last - first < 0.9 * period {
        return Err(CycleError::NotACycle {
            path: trial.path.clone(),
            first,
            last,
        });
    }
    if !trial.force_plates.is_empty() {
        return Err(CycleError::PlatesInACycle {
            path: trial.path.clone(),
        });
    }
    // A last sample at the period is the first's instant one stride on.
    let closes = first.abs() <= 1e-9 * period && (last - period).abs() <= 1e-9 * period;
    let one = if closes { t.len() - 1 } else { t.len() };
    let clock = CycleClock {
        axis,
        stride_s: options.stride_s,
        samples: one,
    };
    let twice = |v: &[f64]| -> Vec<f64> { v[..one].iter().chain(&v[..one]).copied().collect() };
    trial.time_s = (0..2 * one)
        .map(|i| clock.seconds(t[i % one] + if i < one { 0.0 } else { period }))
        .collect();
    for leg in &mut trial.legs {
        leg.leg_rad = twice(&leg.leg_rad);
        leg.thigh_rad = twice(&leg.thigh_rad);
        leg.shank_rad = twice(&leg.shank_rad);
        leg.valid = leg.valid[..one]
            .iter()
            .chain(&leg.valid[..one])
            .copied()
            .collect();
        leg.heel_m = None;
        leg.toe_m = None;
        leg.ankle_m = None;
        leg.foot_valid = Vec::new();
    }
    if let Some(moments) = &mut trial.reference_moments {
        for m in moments.iter_mut() {
            m.hip_nm_per_kg = twice(&m.hip_nm_per_kg);
            m.knee_nm_per_kg = twice(&m.knee_nm_per_kg);
            m.ankle_nm_per_kg = twice(&m.ankle_nm_per_kg);
            m.valid = m.valid[..one]
                .iter()
                .chain(&m.valid[..one])
                .copied()
                .collect();
        }
    }
    // The file's own events lie on its axis; events of a cycle are given by hand.
    trial.events.clear();
    let n = trial.time_s.len();
    trial.rate_hz = (n - 1) as f64 / (trial.time_s[n - 1] - trial.time_s[0]);
    trial.notes.push(format!(
        "one normalised cycle (0-{} on the file's axis) read as a stride of {} s and laid \
         twice end to end, so a swing may wrap around the cycle's end",
        period, options.stride_s
    ));
    Ok((trial, clock))
}

/// The events given by hand on the trial's clock (seconds): in a cycle, converted from
/// the file's axis, a heel strike at or before its leg's toe-off moved to the next stride.
pub fn given_events(
    trial: &Trial,
    given: &[GivenEvent],
    cycle: Option<&CycleClock>,
) -> Result<Vec<GaitEvent>, CycleError> {
    let mut events = Vec::new();
    for g in given {
        let item = format!("{}.{}={}", leg_name(g.leg), kind_name(g.kind), g.at);
        let (first, last) = match cycle {
            Some(c) => (0.0, c.axis.period()),
            None => (trial.time_s[0], trial.time_s[trial.len() - 1]),
        };
        if !(first..=last).contains(&g.at) {
            return Err(CycleError::OutsideRecord {
                item,
                value: g.at,
                first,
                last,
            });
        }
        let time_s = match cycle {
            Some(c) => {
                let twice = given
                    .iter()
                    .filter(|o| o.leg == g.leg && o.kind == g.kind)
                    .count();
                if twice > 1 {
                    return Err(CycleError::TwiceInACycle {
                        leg: leg_name(g.leg),
                        kind: kind_name(g.kind),
                    });
                }
                let off = given
                    .iter()
                    .find(|o| o.leg == g.leg && o.kind == GaitEventKind::FootOff);
                let wraps =
                    g.kind == GaitEventKind::FootStrike && off.is_some_and(|o| g.at <= o.at);
                c.seconds(g.at + if wraps { c.axis.period() } else { 0.0 })
            }
            None => g.at,
        };
        events.push(GaitEvent {
            leg: g.leg,
            kind: g.kind,
            time_s,
        });
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(events)
}

/// A cycle's swings: one per leg (the repeat holds the same swings again), the first
/// complete one of each leg, else its first; numbered anew from 1 in order of time. A
/// detector may miss a swing next to the record's start: its repeat a stride later is
/// whole.
pub fn swings_of_one_cycle(swings: Vec<Swing>) -> Vec<Swing> {
    let mut kept: Vec<Swing> = Vec::new();
    for leg in [Leg::Left, Leg::Right] {
        let of_leg: Vec<&Swing> = swings.iter().filter(|s| s.leg == leg).collect();
        if let Some(s) = of_leg
            .iter()
            .find(|s| s.complete())
            .or_else(|| of_leg.first())
        {
            kept.push((*s).clone());
        }
    }
    let start = |s: &Swing| s.toe_off_s.or(s.heel_strike_s).unwrap_or(0.0);
    kept.sort_by(|a, b| start(a).total_cmp(&start(b)));
    for (i, s) in kept.iter_mut().enumerate() {
        s.number = i + 1;
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_by_hand_parse_with_comments_and_refuse_what_they_cannot_read() {
        let e =
            parse_given_events("left.toe_off=0.62, left.heel_strike=1.0\n# right\nr.foot_off=12")
                .unwrap();
        assert_eq!(e.len(), 3);
        assert_eq!(
            (e[0].leg, e[0].kind, e[0].at),
            (Leg::Left, GaitEventKind::FootOff, 0.62)
        );
        assert_eq!(
            (e[2].leg, e[2].kind, e[2].at),
            (Leg::Right, GaitEventKind::FootOff, 12.0)
        );
        for bad in [
            "left.toe=0.6",
            "middle.toe_off=0.6",
            "left.toe_off",
            "left.toe_off=x",
        ] {
            let err = parse_given_events(bad).unwrap_err().to_string();
            assert!(err.contains(bad) && err.contains("LEG.EVENT=TIME"), "{err}");
        }
        assert_eq!(parse_given_events(" # none\n"), Err(CycleError::NoEvents));
    }

    #[test]
    fn a_cadence_is_two_steps_a_stride() {
        assert!((CycleOptions::from_cadence(109.1).unwrap().stride_s - 1.1).abs() < 1e-3);
        assert!(CycleOptions::new(0.1).is_err() && CycleOptions::from_cadence(-3.0).is_err());
    }
}
