//! Inverse dynamics as a request: a single-swing CSV or the swings of a whole trial,
//! answered with the document `walkcycle inverse-dynamics --json` prints and
//! `wc_inverse_dynamics_json` returns (schema walkcycle.inverse_dynamics/1).

use super::options::{model_option, options_object, text as option_text};
use super::{RequestError, RequestErrorKind, parse_added_mass};
use crate::config::ModelConfig;
use crate::data::events::EventSource;
use crate::data::swings::{complete_swings, swing_measurement};
use crate::data::{
    Measurement, PlausibilityWarning, Rules, TrialOptions, is_trial_path, plausibility,
    read_measurement_csv, read_swings,
};
use crate::inverse::reference::{ReferenceAgreement, compare};
use crate::inverse::screen::trusted_samples;
use crate::inverse::{InverseError, Kinematics, ModelUnderTest, SwingTorques, swing_torques};
use crate::model::walker::Leg;
use crate::signal::Butterworth2;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Inverse dynamics of measured swings: the model, the data, the filter, the swings.
#[derive(Debug, Clone)]
pub struct InverseDynamicsRequest {
    pub model: ModelConfig,
    pub data: PathBuf,
    /// Low-pass cutoff (Hz); `None`: the angles are differentiated unfiltered.
    pub cutoff_hz: Option<f64>,
    /// The swing legs: of a trial, whose swings; of a single-swing CSV (which does not
    /// say), the one leg its output is named after (the right unless the left alone).
    pub legs: Vec<Leg>,
    /// Known added masses, `SEGMENT:MASS@POSITION[:LEG]`.
    pub added_mass: Vec<String>,
    /// How to read the trial `data` and find its events.
    pub trial: TrialOptions,
    /// One swing of the trial (its number in `walkcycle swings`); None: every complete
    /// swing of `legs`.
    pub swing: Option<usize>,
    /// Take swings that break the plausibility rules (as `fit` does), with a warning
    /// in every result; otherwise such a swing is refused.
    pub accept_implausible: bool,
    /// The swing itself, when a program hands it over as arrays rather than a file
    /// (`data` is then its label): used instead of reading `data`.
    pub measurement: Option<Measurement>,
}

/// The keys `wc_inverse_dynamics_json`'s options may hold.
const KEYS: &[&str] = &[
    "model_toml",
    "added_mass",
    "cutoff_hz",
    "leg",
    "swing",
    "grf",
    "events",
    "accept_implausible",
];

impl InverseDynamicsRequest {
    pub fn new(model: ModelConfig, data: PathBuf) -> Self {
        Self {
            model,
            data,
            cutoff_hz: Some(crate::inverse::DEFAULT_CUTOFF_HZ),
            legs: vec![Leg::Left, Leg::Right],
            added_mass: Vec::new(),
            trial: TrialOptions::default(),
            swing: None,
            accept_implausible: false,
            measurement: None,
        }
    }

    /// A request from a JSON object of options (the C ABI's `options_json`):
    /// `{"model_toml": "...", "added_mass": ["shank:1lb@ankle"], "cutoff_hz": 6.0,
    ///   "leg": "left"|"right"|"both", "swing": 3, "grf": "walk_grf.mot",
    ///   "events": "file"|"force_plates"|"kinematics"}`; `"cutoff_hz": 0` differentiates
    /// unfiltered.
    pub fn from_json(data: &Path, options_json: Option<&str>) -> Result<Self, RequestError> {
        Self::from_json_text(data, options_json).map_err(RequestError::invalid)
    }

    fn from_json_text(data: &Path, options_json: Option<&str>) -> Result<Self, String> {
        let obj = options_object(options_json, KEYS)?;
        let text = |key: &str| option_text(&obj, key);
        let mut r = Self::new(model_option(&obj)?, data.to_path_buf());
        if let Some(a) = obj.get("added_mass") {
            r.added_mass = a
                .as_array()
                .and_then(|a| a.iter().map(|x| x.as_str().map(String::from)).collect())
                .ok_or("options JSON: added_mass must be an array of strings")?;
        }
        if let Some(c) = obj.get("cutoff_hz") {
            let hz = c
                .as_f64()
                .ok_or("options JSON: cutoff_hz must be a number of Hz")?;
            r.cutoff_hz = cutoff(hz).map_err(|e| format!("options JSON: cutoff_hz: {e}"))?;
        }
        if let Some(leg) = text("leg")? {
            r.legs = parse_legs(leg).ok_or_else(|| {
                format!("options JSON: leg: '{leg}': expected left, right or both")
            })?;
        }
        if let Some(n) = obj.get("swing") {
            r.swing = Some(
                n.as_u64()
                    .filter(|n| *n >= 1)
                    .ok_or("options JSON: swing must be a swing number >= 1")?
                    as usize,
            );
        }
        if let Some(a) = obj.get("accept_implausible") {
            r.accept_implausible = a
                .as_bool()
                .ok_or("options JSON: accept_implausible must be true or false")?;
        }
        r.trial.grf = text("grf")?.map(PathBuf::from);
        r.trial.events = text("events")?
            .map(EventSource::parse)
            .transpose()
            .map_err(|e| format!("options JSON: events: {e}"))?;
        Ok(r)
    }
}

/// A low-pass cutoff that is neither 0 (no filter) nor a positive frequency.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{hz}: allowed a frequency > 0 Hz below the Nyquist frequency, or 0 for no filter")]
pub struct BadCutoff {
    pub hz: f64,
}

/// A cutoff in Hz as a filter setting: 0 is no filter, a positive frequency filters
/// (whether it lies below the Nyquist frequency the data decide).
pub fn cutoff(hz: f64) -> Result<Option<f64>, BadCutoff> {
    if hz.is_finite() && hz >= 0.0 {
        Ok((hz > 0.0).then_some(hz))
    } else {
        Err(BadCutoff { hz })
    }
}

/// The swing legs of `left`/`l`, `right`/`r` or `both`; `None` for anything else.
fn parse_legs(s: &str) -> Option<Vec<Leg>> {
    match s {
        "l" | "left" => Some(vec![Leg::Left]),
        "r" | "right" => Some(vec![Leg::Right]),
        "both" => Some(vec![Leg::Left, Leg::Right]),
        _ => None,
    }
}

/// One swing's inverse dynamics and, where the trial stores another tool's moments,
/// how they agree.
#[derive(Debug, Clone)]
pub struct InverseSwing {
    /// Its number in `walkcycle swings` (None: a single-swing CSV).
    pub number: Option<usize>,
    pub torques: SwingTorques,
    /// The samples the filter's end effects leave alone.
    pub trusted: Vec<bool>,
    pub reference: Option<ReferenceAgreement>,
    /// What the plausibility rules found in its data and let through
    /// (`accept_implausible`).
    pub warnings: Vec<PlausibilityWarning>,
}

/// A swing of a trial that the plausibility rules refused: the others still run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RefusedSwing {
    pub number: usize,
    pub reason: String,
}

pub(super) fn inverse_error(e: InverseError) -> RequestError {
    match e {
        InverseError::Signal { .. } | InverseError::Channel { .. } => RequestError::data(e),
        _ => RequestError::new(RequestErrorKind::Fit, e),
    }
}

/// One measured swing's inverse dynamics: a result whose every torque is finite, or
/// an error.
pub(super) fn one_swing(
    m: &Measurement,
    model: &ModelUnderTest,
    cutoff_hz: Option<f64>,
    leg: Leg,
) -> Result<(SwingTorques, Vec<bool>), RequestError> {
    let kin = Kinematics::of(m, cutoff_hz).map_err(inverse_error)?;
    let torques = swing_torques(&kin, model, leg).map_err(inverse_error)?;
    if let Some(t) = first_non_finite(&torques) {
        return Err(RequestError::new(
            RequestErrorKind::NotFinite,
            format!(
                "{}: the torques are not finite (at t = {t} s): the model or the data are \
                 outside what can be computed; no result",
                m.path
            ),
        ));
    }
    Ok((torques, trusted_samples(&kin)))
}

/// The time of the first sample with a non-finite torque or part of one.
fn first_non_finite(s: &SwingTorques) -> Option<f64> {
    let series = [
        &s.torque_nm,
        &s.inertia_nm,
        &s.velocity_nm,
        &s.gravity_nm,
        &s.viscosity_nm,
        &s.effects_nm,
        &s.remainder_nm,
    ];
    (0..s.time_s.len())
        .find(|&k| {
            !s.knee_lock_nm.get(k).is_none_or(|v| v.is_finite())
                || series
                    .iter()
                    .any(|j| (0..3).any(|c| !j.joint(c).get(k).is_none_or(|v| v.is_finite())))
        })
        .map(|k| s.time_s[k])
}

/// The plausibility rules `fit` applies, for one swing's data: its warnings, or why it
/// is refused.
fn plausible(
    m: &Measurement,
    req: &InverseDynamicsRequest,
) -> Result<Vec<PlausibilityWarning>, RequestError> {
    let rules = Rules {
        accept_implausible: req.accept_implausible,
    };
    plausibility::check(m, &rules).map_err(|e| RequestError::new(RequestErrorKind::Implausible, e))
}

/// Run an inverse-dynamics request: the document `walkcycle inverse-dynamics --json`
/// prints (schema walkcycle.inverse_dynamics/1) and the swings behind it.
pub fn run_inverse_dynamics(
    req: &InverseDynamicsRequest,
) -> Result<(Value, Vec<InverseSwing>), RequestError> {
    // The model file's model (layout and bodies too) with the known added masses, and
    // its effects at the values set for them (unset: off).
    let mut under = req.model.model();
    for s in &req.added_mass {
        under
            .layout
            .added
            .push(parse_added_mass(s).map_err(|e| RequestError::option("added_mass", e))?);
    }
    let effects = req.model.active_effects(|p| p.off);
    let model = ModelUnderTest::new(&under, &effects).map_err(inverse_error)?;
    let (source, swings, refused) = if req.measurement.is_none() && is_trial_path(&req.data) {
        trial_swings(req, &model)?
    } else {
        let m = match &req.measurement {
            Some(m) => m.clone(),
            None => read_measurement_csv(&req.data).map_err(|e| RequestError::data(e))?,
        };
        let warnings = plausible(&m, req)?;
        let leg = if req.legs == [Leg::Left] {
            Leg::Left
        } else {
            Leg::Right
        };
        let (torques, trusted) = one_swing(&m, &model, req.cutoff_hz, leg)?;
        let source = json!({"path": req.data.display().to_string(), "samples": m.len()});
        let swing = InverseSwing {
            number: None,
            torques,
            trusted,
            reference: None,
            warnings,
        };
        (source, vec![swing], Vec::new())
    };
    let docs: Vec<Value> = swings
        .iter()
        .map(|s| {
            let mut v = json!(s.torques);
            v["number"] = json!(s.number);
            if let Some(r) = &s.reference {
                v["plugin_gait"] = json!(r);
            }
            v["warnings"] = json!(s.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>());
            v
        })
        .collect();
    let mut doc = json!({
        "schema": "walkcycle.inverse_dynamics/1",
        "data": source,
        "cutoff_hz": req.cutoff_hz,
        "units": "N m; positive flexes the joint (hip: sigma - theta, knee: sigma - phi; ankle: theta, counter-clockwise)",
        "swings": docs,
    });
    if !refused.is_empty() {
        doc["refused_swings"] = json!(refused);
    }
    Ok((doc, swings))
}

/// The complete swings of a trial (or the one asked for), each compared with the
/// file's Plug-in Gait moments when it has them.
fn trial_swings(
    req: &InverseDynamicsRequest,
    model: &ModelUnderTest,
) -> Result<(Value, Vec<InverseSwing>, Vec<RefusedSwing>), RequestError> {
    let cut = read_swings(&req.data, &req.trial).map_err(|e| RequestError::data(e))?;
    let chosen: Vec<&crate::data::swings::Swing> = match req.swing {
        None => complete_swings(&cut.trial, &cut.swings, &req.legs, cut.events.source)
            .map_err(|e| RequestError::data(e))?,
        Some(n) => vec![cut.swings.iter().find(|s| s.number == n).ok_or_else(|| {
            RequestError::option(
                "swing",
                format!(
                    "{n}: {} has {} swings (see `walkcycle swings`)",
                    req.data.display(),
                    cut.swings.len()
                ),
            )
        })?],
    };
    let body_mass_kg = req.model.params.total_mass_kg;
    let filter = req
        .cutoff_hz
        .map(|fc| Butterworth2::low_pass(fc, cut.trial.rate_hz))
        .transpose()
        .map_err(|e| RequestError::option("cutoff_hz", e))?;
    let mut out = Vec::new();
    let mut refused = Vec::new();
    for s in chosen {
        let m = swing_measurement(&cut.trial, s).map_err(|e| RequestError::data(e))?;
        // A swing the rules refuse is reported and the others still run.
        let warnings = match plausible(&m, req) {
            Ok(w) => w,
            Err(e) => {
                refused.push(RefusedSwing {
                    number: s.number,
                    reason: e.message,
                });
                continue;
            }
        };
        let (torques, trusted) = one_swing(&m, model, req.cutoff_hz, s.leg)?;
        let reference = cut.trial.reference_moments.as_ref().map(|r| {
            compare(
                &torques,
                &trusted,
                &r[s.leg as usize],
                s.first_sample,
                body_mass_kg,
                filter,
            )
        });
        out.push(InverseSwing {
            number: Some(s.number),
            torques,
            trusted,
            reference,
            warnings,
        });
    }
    if out.is_empty() && !refused.is_empty() {
        return Err(RequestError::new(
            RequestErrorKind::Implausible,
            every_swing_refused(&refused),
        ));
    }
    let t = &cut.trial;
    let source = json!({
        "path": t.path,
        "format": t.format,
        "rate_hz": t.rate_hz,
        "samples": t.len(),
        "angles_from": t.angles_from,
        "events_from": cut.events.source,
        "subject": t.subject,
    });
    Ok((source, out, refused))
}

/// Every swing refused: nothing to show, each swing's reason.
fn every_swing_refused(refused: &[RefusedSwing]) -> String {
    let reasons: Vec<String> = refused
        .iter()
        .map(|r| format!("swing {}: {}", r.number, r.reason))
        .collect();
    format!(
        "every swing of the trial was refused, nothing to compute:\n{}",
        reasons.join("\n")
    )
}
