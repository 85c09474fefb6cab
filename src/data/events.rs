//! Gait events (foot strike, foot off) of a [`Trial`], from one of three sources, in this
//! order of preference:
//!
//! 1. **The file's own events** ([`Trial::events`], e.g. C3D EVENT), taken as they are.
//! 2. **Force plates**: a foot is on a plate while the vertical force exceeds
//!    [`CONTACT_THRESHOLD_N`] (20 N, about 3 % of body weight: above the plates' noise,
//!    below the first instant of a heel strike's rise). Foot strike and foot off are the
//!    threshold crossings, interpolated linearly between the plate's samples. A contact
//!    that starts (ends) loaded at the record's first (last) sample has no strike (off).
//!    Which foot made a contact is inferred from the kinematics: at a strike the foot
//!    that lands is the one ahead, so it is the leg whose hip → ankle line points further
//!    forward at that instant (at a contact without a strike, the leg further behind at
//!    its foot off). Contacts shorter than [`MIN_CONTACT_S`] between a strike and a foot
//!    off are ignored as noise.
//! 3. **Kinematics**, from the foot markers where the trial has them (a toe, and a heel
//!    or else the ankle centre): a foot-velocity detector (after O'Connor et al. 2007
//!    and Ghoussayni et al. 2004). Foot off where the toe's forward speed rises through
//!    [`SWING_SPEED_FRAC`] of its peak; foot strike at the first minimum of the heel's
//!    (ankle's) forward speed once it has come down from above that fraction of its
//!    peak: the heel stops on the floor, then the foot rolls over it. On the Vicon
//!    sample (120 Hz) the events lie within 0.83 samples of the file's. The velocities
//!    assume a floor at rest, so a leg whose strike point travels less than
//!    [`MIN_PROGRESSION_M`] over the record (a treadmill) falls back to the leg angle:
//!    foot off at each minimum of the leg's
//!    hip → ankle angle (the foot furthest behind), foot strike at each maximum (furthest
//!    ahead). An extremum counts when the angle has moved [`KINEMATIC_SWING_RAD`] (10°)
//!    away from it on both sides (at the end of the record or of a gap, 1° after it);
//!    its time is refined by the parabola through the three
//!    samples around it. The leg reaches its most forward angle slightly before the
//!    plate feels the foot (swing-leg retraction): on the OpenSim example trial the
//!    maxima lead the plate's strikes by 1–1.7 samples at 60 Hz, the minima trail foot
//!    off by 0.4–1.1 samples.
//!
//! Events given by hand (`--events-at`; [`crate::data::cycle`]) replace all three
//! ([`EventSource::Given`]).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::markers::MIN_PROGRESSION_M;
use super::opensim::leg_name;
use super::trial::{ForcePlate, GaitEvent, GaitEventKind, Trial};
use crate::model::walker::Leg;

/// Vertical force above which a foot is on a plate, N.
pub const CONTACT_THRESHOLD_N: f64 = 20.0;
/// The shortest plate contact counted, s.
pub const MIN_CONTACT_S: f64 = 0.05;
/// How far the leg angle must move away from an extremum on both sides for it to count, rad.
pub const KINEMATIC_SWING_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// The foot-marker detector's threshold, as a fraction of the marker's peak forward
/// speed over the trial (its speed in mid-swing).
pub const SWING_SPEED_FRAC: f64 = 0.25;

/// Where a trial's gait events come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventSource {
    FileEvents,
    ForcePlates,
    Kinematics,
    /// Given by hand (`--events-at`, `--events-file`): the trial's events replaced.
    Given,
}

impl EventSource {
    /// As `--events` names it: `file`, `force_plates`, `kinematics`.
    pub fn parse(s: &str) -> Result<Self, EventError> {
        match s {
            "file" | "file_events" => Ok(Self::FileEvents),
            "force_plates" => Ok(Self::ForcePlates),
            "kinematics" => Ok(Self::Kinematics),
            _ => Err(EventError::UnknownSource { name: s.into() }),
        }
    }

    /// The JSON name (`file_events`, `force_plates`, `kinematics`).
    pub fn name(self) -> &'static str {
        match self {
            Self::FileEvents => "file_events",
            Self::ForcePlates => "force_plates",
            Self::Kinematics => "kinematics",
            Self::Given => "given",
        }
    }
}

impl std::fmt::Display for EventSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why no events could be had from a source.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EventError {
    #[error("unknown event source '{name}': expected file, force_plates or kinematics")]
    UnknownSource { name: String },
    #[error(
        "{path}: the file has no gait events of its own (use --events force_plates or kinematics)"
    )]
    NoFileEvents { path: String },
    #[error(
        "{path}: the trial has no force plates (give the ground-reaction file with --grf FILE)"
    )]
    NoForcePlates { path: String },
    #[error(
        "{path}: no foot strike or foot off on the force plates (no vertical force crosses \
         {threshold_n} N for at least {min_contact_s} s); use --events kinematics for events \
         from the motion"
    )]
    NoPlateEvents {
        path: String,
        threshold_n: f64,
        min_contact_s: f64,
    },
}

/// One contact of a foot with a plate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlateContact {
    pub plate: String,
    /// The foot, as inferred from the kinematics; None where the kinematics do not
    /// cover the contact.
    pub leg: Option<Leg>,
    /// The strike (None: loaded from the record's start).
    pub strike_s: Option<f64>,
    /// The foot off (None: loaded to the record's end).
    pub off_s: Option<f64>,
    pub peak_n: f64,
}

/// A trial's events and where they came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaitEvents {
    pub source: EventSource,
    /// Sorted by time.
    pub events: Vec<GaitEvent>,
    /// With force plates: every contact and its foot.
    pub contacts: Vec<PlateContact>,
}

impl GaitEvents {
    /// What the plates were found to be, one line per plate (`ground_force: right foot
    /// (2 contacts)`).
    pub fn plate_feet(&self) -> Vec<String> {
        let mut plates: Vec<&str> = self.contacts.iter().map(|c| c.plate.as_str()).collect();
        plates.dedup();
        plates
            .iter()
            .map(|p| {
                let of: Vec<&PlateContact> =
                    self.contacts.iter().filter(|c| c.plate == *p).collect();
                let count = |leg| of.iter().filter(|c| c.leg == Some(leg)).count();
                let (l, r) = (count(Leg::Left), count(Leg::Right));
                let unknown = of.len() - l - r;
                let mut parts = Vec::new();
                for (n, what) in [
                    (l, "left foot"),
                    (r, "right foot"),
                    (unknown, "outside the kinematics, not used"),
                ] {
                    if n > 0 {
                        parts.push(format!(
                            "{what} ({n} contact{})",
                            if n == 1 { "" } else { "s" }
                        ));
                    }
                }
                format!("{p}: {}", parts.join(", "))
            })
            .collect()
    }
}

/// The trial's events from `forced`, or else from the first source that has them
/// (file events, force plates, kinematics).
pub fn detect_events(trial: &Trial, forced: Option<EventSource>) -> Result<GaitEvents, EventError> {
    match forced {
        Some(EventSource::FileEvents) => file_events(trial),
        Some(EventSource::ForcePlates) => plate_events(trial),
        Some(EventSource::Kinematics) => Ok(kinematic_events(trial)),
        Some(EventSource::Given) => Ok(given_as_events(trial)),
        None if !trial.events.is_empty() => file_events(trial),
        None if !trial.force_plates.is_empty() => plate_events(trial),
        None => Ok(kinematic_events(trial)),
    }
}

fn file_events(trial: &Trial) -> Result<GaitEvents, EventError> {
    if trial.events.is_empty() {
        return Err(EventError::NoFileEvents {
            path: trial.path.clone(),
        });
    }
    let mut events = trial.events.clone();
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(GaitEvents {
        source: EventSource::FileEvents,
        events,
        contacts: Vec::new(),
    })
}

/// The value of `y` (sampled at `t`) at time `at`, linearly interpolated; None outside.
fn interpolate(t: &[f64], y: &[f64], at: f64) -> Option<f64> {
    if t.is_empty() || at < t[0] || at > t[t.len() - 1] {
        return None;
    }
    let i = t.partition_point(|&x| x <= at).clamp(1, t.len() - 1);
    let w = (at - t[i - 1]) / (t[i] - t[i - 1]);
    Some(y[i - 1] + w * (y[i] - y[i - 1]))
}

/// Contacts of one plate: intervals where the force exceeds the threshold.
fn contacts_of(plate: &ForcePlate) -> Vec<PlateContact> {
    let (t, f) = (&plate.time_s, &plate.vertical_n);
    let crossing = |i: usize| {
        // Between samples i-1 and i.
        let w = (CONTACT_THRESHOLD_N - f[i - 1]) / (f[i] - f[i - 1]);
        t[i - 1] + w * (t[i] - t[i - 1])
    };
    let mut out = Vec::new();
    let mut start: Option<(Option<f64>, usize)> =
        (f.first() > Some(&CONTACT_THRESHOLD_N)).then_some((None, 0));
    for i in 1..f.len() {
        let (above, was) = (f[i] > CONTACT_THRESHOLD_N, f[i - 1] > CONTACT_THRESHOLD_N);
        if above && !was {
            start = Some((Some(crossing(i)), i));
        } else if !above
            && was
            && let Some((strike, from)) = start.take()
        {
            out.push((strike, Some(crossing(i)), from, i));
        }
    }
    if let Some((strike, from)) = start {
        out.push((strike, None, from, f.len()));
    }
    out.into_iter()
        // Too short to be a step; a contact cut by the record's ends may be short.
        .filter(|&(strike, off, from, to)| {
            strike.is_none() || off.is_none() || t[to - 1] - t[from] >= MIN_CONTACT_S
        })
        .map(|(strike_s, off_s, from, to)| PlateContact {
            plate: plate.label.clone(),
            leg: None,
            strike_s,
            off_s,
            peak_n: f[from..to].iter().fold(f64::MIN, |m, &v| m.max(v)),
        })
        .collect()
}

/// The foot of a contact: the leg ahead at the strike, or the leg behind at the off.
fn foot_of(trial: &Trial, c: &PlateContact) -> Option<Leg> {
    let angle = |leg: Leg, at: f64| interpolate(&trial.time_s, &trial.leg(leg).leg_rad, at);
    let pick = |at: f64, ahead: bool| {
        let (l, r) = (angle(Leg::Left, at)?, angle(Leg::Right, at)?);
        Some(if (l > r) == ahead {
            Leg::Left
        } else {
            Leg::Right
        })
    };
    c.strike_s
        .and_then(|s| pick(s, true))
        .or_else(|| c.off_s.and_then(|o| pick(o, false)))
}

fn plate_events(trial: &Trial) -> Result<GaitEvents, EventError> {
    if trial.force_plates.is_empty() {
        return Err(EventError::NoForcePlates {
            path: trial.path.clone(),
        });
    }
    let mut contacts: Vec<PlateContact> = trial.force_plates.iter().flat_map(contacts_of).collect();
    let mut events = Vec::new();
    for c in &mut contacts {
        c.leg = foot_of(trial, c);
        let Some(leg) = c.leg else { continue };
        if let Some(time_s) = c.strike_s {
            events.push(GaitEvent {
                leg,
                kind: GaitEventKind::FootStrike,
                time_s,
            });
        }
        if let Some(time_s) = c.off_s {
            events.push(GaitEvent {
                leg,
                kind: GaitEventKind::FootOff,
                time_s,
            });
        }
    }
    if events.is_empty() {
        return Err(EventError::NoPlateEvents {
            path: trial.path.clone(),
            threshold_n: CONTACT_THRESHOLD_N,
            min_contact_s: MIN_CONTACT_S,
        });
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(GaitEvents {
        source: EventSource::ForcePlates,
        events,
        contacts,
    })
}

/// The events given by hand, which [`crate::data::read_swings`] put in the trial's
/// place of its own.
fn given_as_events(trial: &Trial) -> GaitEvents {
    let mut events = trial.events.clone();
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    GaitEvents {
        source: EventSource::Given,
        events,
        contacts: Vec::new(),
    }
}

/// Interior extrema of `y` that stand out by `swing` on both sides: (index, is maximum).
/// Runs of invalid samples end a search (no extremum is claimed across a gap).
fn extrema(y: &[f64], valid: &[bool], swing: f64) -> Vec<(usize, bool)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < y.len() {
        // One run of valid samples.
        let start = i;
        while i < y.len() && valid[i] {
            i += 1;
        }
        let run = start..i;
        i += 1;
        if run.len() < 3 {
            continue;
        }
        // Hysteresis peak search (a maximum is kept once the signal has fallen `swing`
        // below it and had risen `swing` above the previous minimum).
        let (mut hi, mut lo) = (run.start, run.start);
        let mut looking_for_max: Option<bool> = None;
        for k in run.clone() {
            if y[k] > y[hi] {
                hi = k;
            }
            if y[k] < y[lo] {
                lo = k;
            }
            match looking_for_max {
                None => {
                    if y[k] >= y[lo] + swing {
                        looking_for_max = Some(true);
                        hi = k;
                    } else if y[k] <= y[hi] - swing {
                        looking_for_max = Some(false);
                        lo = k;
                    }
                }
                Some(true) if y[k] <= y[hi] - swing => {
                    out.push((hi, true));
                    looking_for_max = Some(false);
                    lo = k;
                }
                Some(false) if y[k] >= y[lo] + swing => {
                    out.push((lo, false));
                    looking_for_max = Some(true);
                    hi = k;
                }
                _ => {}
            }
        }
        // At the run's end a turn needs to be left by a tenth of `swing` only: the
        // record may stop shortly after a foot strike.
        let last = run.end - 1;
        match looking_for_max {
            Some(true) if hi < last && y[hi] - y[last] >= 0.1 * swing => out.push((hi, true)),
            Some(false) if lo < last && y[last] - y[lo] >= 0.1 * swing => out.push((lo, false)),
            _ => {}
        }
    }
    // An extremum on a run's edge may be the edge, not the turn.
    out.retain(|&(k, _)| k > 0 && k + 1 < y.len() && valid[k - 1] && valid[k + 1]);
    out
}

/// The time of the vertex of the parabola through samples k-1, k, k+1.
fn vertex_time(t: &[f64], y: &[f64], k: usize) -> f64 {
    let (y0, y1, y2) = (y[k - 1], y[k], y[k + 1]);
    let denom = y0 - 2.0 * y1 + y2;
    if denom == 0.0 {
        return t[k];
    }
    let offset = (0.5 * (y0 - y2) / denom).clamp(-0.5, 0.5);
    let h = if offset < 0.0 {
        t[k] - t[k - 1]
    } else {
        t[k + 1] - t[k]
    };
    t[k] + offset * h
}

/// Forward velocity (m/s) of a point by central differences; None where it or its
/// neighbours are not seen.
fn forward_velocity(t: &[f64], p: &[[f64; 2]], seen: &[bool]) -> Vec<Option<f64>> {
    (0..t.len())
        .map(|i| {
            (i > 0 && i + 1 < t.len() && seen[i - 1] && seen[i] && seen[i + 1])
                .then(|| (p[i + 1][0] - p[i - 1][0]) / (t[i + 1] - t[i - 1]))
        })
        .collect()
}

/// The largest value of a series, 0 if it has none above.
fn peak(v: &[Option<f64>]) -> f64 {
    v.iter().flatten().fold(0.0, |m, &x| m.max(x))
}

/// Events of one leg from its foot markers (see the module's documentation); None
/// when the trial has no toe, or neither heel nor ankle, for that leg.
fn foot_marker_events(trial: &Trial, leg: Leg) -> Option<Vec<GaitEvent>> {
    let k = trial.leg(leg);
    let toe = k.toe_m.as_ref()?;
    let strike_point = k.heel_m.as_ref().or(k.ankle_m.as_ref())?;
    if k.foot_valid.len() != trial.len() {
        return None;
    }
    // The thresholds assume a floor at rest: on a treadmill (the foot goes nowhere in
    // the lab) the leg angle is the better guide.
    let seen: Vec<[f64; 2]> = (0..trial.len())
        .filter(|&i| k.foot_valid[i])
        .map(|i| strike_point[i])
        .collect();
    let travel_m = match (seen.first(), seen.last()) {
        (Some(a), Some(b)) => (b[0] - a[0]).abs(),
        _ => 0.0,
    };
    if travel_m < MIN_PROGRESSION_M {
        return None;
    }
    let t = &trial.time_s;
    let v_toe = forward_velocity(t, toe, &k.foot_valid);
    let v_strike = forward_velocity(t, strike_point, &k.foot_valid);
    let (toe_threshold, strike_threshold) = (
        SWING_SPEED_FRAC * peak(&v_toe),
        SWING_SPEED_FRAC * peak(&v_strike),
    );
    let event = |kind, time_s| GaitEvent { leg, kind, time_s };
    let mut events = Vec::new();
    // Foot off: the toe's forward speed rises through the threshold (once per swing:
    // it must fall below again first).
    let mut toe_ready = false;
    for i in 1..t.len() {
        match (v_toe[i - 1], v_toe[i]) {
            (Some(a), Some(b)) if toe_ready && a <= toe_threshold && b > toe_threshold => {
                let w = (toe_threshold - a) / (b - a);
                events.push(event(
                    GaitEventKind::FootOff,
                    t[i - 1] + w * (t[i] - t[i - 1]),
                ));
                toe_ready = false;
            }
            (_, Some(b)) => toe_ready |= b <= toe_threshold,
            (_, None) => toe_ready = false,
        }
    }
    // Foot strike: the first minimum of the strike point's forward speed once it has
    // come down from a swing (the heel stops on the floor, the foot then rolls on).
    let mut swinging = false;
    let y: Vec<f64> = v_strike.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
    for i in 1..t.len().saturating_sub(1) {
        let Some(v) = v_strike[i] else {
            swinging = false;
            continue;
        };
        if v > strike_threshold {
            swinging = true;
        } else if swinging
            && let (Some(before), Some(after)) = (v_strike[i - 1], v_strike[i + 1])
            && v <= before
            && v < after
        {
            events.push(event(GaitEventKind::FootStrike, vertex_time(t, &y, i)));
            swinging = false;
        }
    }
    Some(events)
}

/// Events of one leg from its hip → ankle angle (see the module's documentation).
fn leg_angle_events(trial: &Trial, leg: Leg) -> Vec<GaitEvent> {
    let k = trial.leg(leg);
    extrema(&k.leg_rad, &k.valid, KINEMATIC_SWING_RAD)
        .into_iter()
        .map(|(i, is_max)| GaitEvent {
            leg,
            kind: if is_max {
                GaitEventKind::FootStrike
            } else {
                GaitEventKind::FootOff
            },
            time_s: vertex_time(&trial.time_s, &k.leg_rad, i),
        })
        .collect()
}

/// Events from the kinematics alone: from each leg's foot markers where the trial has
/// them, else from its leg angle (see the module's documentation).
pub fn kinematic_events(trial: &Trial) -> GaitEvents {
    let mut events = Vec::new();
    for leg in [Leg::Left, Leg::Right] {
        events
            .extend(foot_marker_events(trial, leg).unwrap_or_else(|| leg_angle_events(trial, leg)));
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    GaitEvents {
        source: EventSource::Kinematics,
        events,
        contacts: Vec::new(),
    }
}

/// `left foot strike at 0.617 s`.
pub fn event_text(e: &GaitEvent) -> String {
    let kind = match e.kind {
        GaitEventKind::FootStrike => "foot strike",
        GaitEventKind::FootOff => "foot off",
    };
    format!("{} {kind} at {:.4} s", leg_name(e.leg), e.time_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrema_of_a_sine_are_its_turns_and_not_its_ends() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&x| (2.0 * std::f64::consts::PI * x).sin())
            .collect();
        let e = extrema(&y, &vec![true; y.len()], 0.5);
        let times: Vec<(f64, bool)> = e
            .iter()
            .map(|&(k, m)| (vertex_time(&t, &y, k), m))
            .collect();
        assert_eq!(times.len(), 4, "{times:?}");
        for ((got, is_max), want) in times.iter().zip([0.25, 0.75, 1.25, 1.75]) {
            assert!((got - want).abs() < 1e-3, "{got} vs {want}");
            assert_eq!(*is_max, want == 0.25 || want == 1.25);
        }
    }

    #[test]
    fn plate_contacts_are_threshold_crossings() {
        // A trapezoid: 0 N, up to 500 N over 0.1 s, down at 0.5-0.6 s.
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let f: Vec<f64> = t
            .iter()
            .map(|&x| {
                (5000.0 * (x - 0.1))
                    .clamp(0.0, 500.0)
                    .min(5000.0 * (0.6 - x))
                    .max(0.0)
            })
            .collect();
        let plate = ForcePlate {
            label: "p".into(),
            time_s: t,
            vertical_n: f,
            cop_m: None,
        };
        let c = contacts_of(&plate);
        assert_eq!(c.len(), 1);
        assert!((c[0].strike_s.unwrap() - (0.1 + 20.0 / 5000.0)).abs() < 1e-12);
        assert!((c[0].off_s.unwrap() - (0.6 - 20.0 / 5000.0)).abs() < 1e-12);
    }
}
