//! A trial's file or force-plate events held against its own motion: a swing runs
//! from a leg's foot off to its foot strike, so in it that leg's hip → ankle line
//! swings forward (from furthest behind to furthest ahead, the extrema the kinematic
//! detector of [`super::events`] takes as the events), and it is shorter than the
//! leg's stride, and its foot off and foot strike lie within [`EVENT_TOLERANCE_S`] of
//! those the kinematic detector finds for the leg. Foot Strike and Foot Off labels swapped, Left and Right contexts
//! swapped, event times reversed or a plate clock running late all give "swings" that
//! are stance phases: the leg swings backward in them. Such a swing is marked with
//! [`SwingDefect::ContradictsKinematics`] (not fitted, the others still are), and its
//! defect names the evidence: how the leg moved, and where the kinematic detector puts
//! the leg's events.

use serde::Serialize;

use super::events::{EventSource, GaitEvents, kinematic_events};
use super::swings::{Swing, SwingDefect};
use super::trial::{GaitEventKind, Trial};
use crate::model::walker::Leg;

/// How far a swing leg's hip → ankle line must swing forward from foot off to foot
/// strike (deg): walking gives 35–50°; the kinematic detector's own extremum threshold.
pub const MIN_SWING_LEG_TRAVEL_DEG: f64 = 10.0;

/// How far a file's or plate's event may lie from the kinematic detector's event of
/// the same leg and kind (s): the detector agrees with good events within two samples
/// (17 ms at 120 Hz, 33 ms at 60 Hz); a plate clock 0.3 s late is well beyond.
pub const EVENT_TOLERANCE_S: f64 = 0.15;

/// How a swing's events contradict the trial's motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum EventContradiction {
    /// The leg did not swing forward between the foot off and the foot strike.
    LegNotForward {
        travel_deg: f64,
        min_deg: f64,
        /// The kinematic detector's foot off and foot strike of the leg nearest the
        /// swing's (s), where it finds them.
        kinematic_off_s: Option<f64>,
        kinematic_strike_s: Option<f64>,
    },
    /// The swing lasts longer than the leg's stride (foot strike to foot strike in the
    /// kinematics).
    LongerThanStride { swing_s: f64, stride_s: f64 },
    /// The event lies further than [`EVENT_TOLERANCE_S`] from the kinematic
    /// detector's nearest event of the leg and kind.
    AwayFromKinematics {
        event: GaitEventKind,
        event_s: f64,
        kinematic_s: f64,
    },
}

impl std::fmt::Display for EventContradiction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::LegNotForward {
                travel_deg,
                min_deg,
                kinematic_off_s,
                kinematic_strike_s,
            } => {
                write!(
                    f,
                    "the events contradict the motion: between this foot off and foot strike \
                     the leg's hip-ankle line moves {travel_deg:+.1} deg (a swing moves it \
                     forward by {min_deg} deg or more), so this is no swing (foot strike and \
                     foot off, left and right, or the event times swapped, or a late clock?)"
                )?;
                let t = |x: &Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3} s"));
                write!(
                    f,
                    "; the kinematics put this leg's nearest foot off at {}, foot strike at {} \
                     (use --events kinematics to cut by them)",
                    t(kinematic_off_s),
                    t(kinematic_strike_s)
                )
            }
            Self::LongerThanStride { swing_s, stride_s } => write!(
                f,
                "the events contradict the motion: the swing lasts {swing_s:.3} s, longer than \
                 the leg's stride of {stride_s:.3} s in the kinematics (a missing or misplaced \
                 event?; use --events kinematics to cut by the motion)"
            ),
            Self::AwayFromKinematics {
                event,
                event_s,
                kinematic_s,
            } => write!(
                f,
                "the events contradict the motion: the {} at {event_s:.3} s lies {:.3} s from \
                 the leg's nearest {0} in the kinematics ({kinematic_s:.3} s; allowed \
                 {EVENT_TOLERANCE_S} s): a clock offset between the events and the motion? \
                 (use --events kinematics to cut by the motion)",
                match event {
                    GaitEventKind::FootOff => "foot off",
                    GaitEventKind::FootStrike => "foot strike",
                },
                (event_s - kinematic_s).abs()
            ),
        }
    }
}

/// Mark every complete swing whose file or plate events contradict the trial's motion
/// (events from the kinematics themselves are not checked against themselves).
pub fn mark_contradicting_swings(trial: &Trial, events: &GaitEvents, swings: &mut [Swing]) {
    if events.source == EventSource::Kinematics {
        return;
    }
    let kinematic = kinematic_events(trial);
    for s in swings.iter_mut().filter(|s| s.complete()) {
        if let Some(c) = contradiction(trial, &kinematic, s) {
            s.defect = Some(SwingDefect::ContradictsKinematics(c));
        }
    }
}

fn contradiction(trial: &Trial, kinematic: &GaitEvents, s: &Swing) -> Option<EventContradiction> {
    let k = trial.leg(s.leg);
    let (first, last) = (s.first_sample, s.end_sample.checked_sub(1)?);
    if last <= first || !(k.valid.get(first)? & k.valid.get(last)?) {
        return None;
    }
    let travel_deg = (k.leg_rad[last] - k.leg_rad[first]).to_degrees();
    let nearest = |kind: GaitEventKind, at: Option<f64>| {
        let at = at?;
        kinematic
            .events
            .iter()
            .filter(|e| e.leg == s.leg && e.kind == kind)
            .map(|e| e.time_s)
            .min_by(|a, b| (a - at).abs().total_cmp(&(b - at).abs()))
    };
    if !(travel_deg >= MIN_SWING_LEG_TRAVEL_DEG) {
        return Some(EventContradiction::LegNotForward {
            travel_deg,
            min_deg: MIN_SWING_LEG_TRAVEL_DEG,
            kinematic_off_s: nearest(GaitEventKind::FootOff, s.toe_off_s),
            kinematic_strike_s: nearest(GaitEventKind::FootStrike, s.heel_strike_s),
        });
    }
    for (kind, at) in [
        (GaitEventKind::FootOff, s.toe_off_s),
        (GaitEventKind::FootStrike, s.heel_strike_s),
    ] {
        if let (Some(event_s), Some(kinematic_s)) = (at, nearest(kind, at))
            && (event_s - kinematic_s).abs() > EVENT_TOLERANCE_S
        {
            return Some(EventContradiction::AwayFromKinematics {
                event: kind,
                event_s,
                kinematic_s,
            });
        }
    }
    let swing_s = s.heel_strike_s? - s.toe_off_s?;
    let stride_s = median_stride_s(kinematic, s.leg)?;
    (swing_s > stride_s).then_some(EventContradiction::LongerThanStride { swing_s, stride_s })
}

/// The median time between a leg's successive kinematic foot strikes (s).
fn median_stride_s(kinematic: &GaitEvents, leg: Leg) -> Option<f64> {
    let strikes: Vec<f64> = kinematic
        .events
        .iter()
        .filter(|e| e.leg == leg && e.kind == GaitEventKind::FootStrike)
        .map(|e| e.time_s)
        .collect();
    let mut strides: Vec<f64> = strikes.windows(2).map(|w| w[1] - w[0]).collect();
    if strides.is_empty() {
        return None;
    }
    strides.sort_by(f64::total_cmp);
    Some(strides[strides.len() / 2])
}
