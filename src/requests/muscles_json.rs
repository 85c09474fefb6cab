//! A muscles request from a JSON object of options, for programs (the Python
//! package), beside the flags of `walkcycle muscles`: the same request, the same rules.

use super::RequestError;
use super::inverse::cutoff;
use super::muscles::MusclesRequest;
use super::options::{model_option, options_object, text as option_text};
use super::trial_batch::legs;
use std::path::{Path, PathBuf};

/// The keys a muscles request's options may hold.
const KEYS: &[&str] = &[
    "model_toml",
    "emg",
    "emg_table",
    "band_hz",
    "envelope_hz",
    "onset_fraction",
    "max_delay_ms",
    "cutoff_hz",
    "leg",
];

/// The longest electromechanical delay that can be searched (ms).
pub const MAX_DELAY_LIMIT_MS: f64 = 500.0;

/// The delay search's range in seconds from one in milliseconds, refused outside
/// 0 to [`MAX_DELAY_LIMIT_MS`].
pub fn max_delay_s(ms: f64) -> Result<f64, String> {
    if ms.is_finite() && (0.0..=MAX_DELAY_LIMIT_MS).contains(&ms) {
        Ok(ms / 1000.0)
    } else {
        Err(format!("{ms}: allowed 0 to {MAX_DELAY_LIMIT_MS} ms"))
    }
}

impl MusclesRequest {
    /// A request from a JSON object of options: `{"emg": "left.hip_flexors=EMG11,...",
    /// "emg_table": "walk_emg.sto", "band_hz": [20, 450], "envelope_hz": 6,
    /// "onset_fraction": 0.25, "max_delay_ms": 150, "cutoff_hz": 6, "leg": "both",
    /// "model_toml": "..."}`; what is left out keeps the default of `walkcycle muscles`.
    /// The settings themselves are checked when the request runs.
    pub fn from_json(data: &Path, options_json: Option<&str>) -> Result<Self, RequestError> {
        Self::from_json_text(data, options_json).map_err(RequestError::invalid)
    }

    fn from_json_text(data: &Path, options_json: Option<&str>) -> Result<Self, String> {
        let obj = options_object(options_json, KEYS)?;
        let text = |key: &str| option_text(&obj, key);
        let number = |key: &str, unit: &str| -> Result<Option<f64>, String> {
            obj.get(key)
                .map(|x| {
                    x.as_f64()
                        .ok_or(format!("options JSON: {key} must be a number{unit}"))
                })
                .transpose()
        };
        let mut r = Self::new(model_option(&obj)?, data.to_path_buf());
        r.emg_map = text("emg")?.map(String::from);
        r.emg_table = text("emg_table")?.map(PathBuf::from);
        if let Some(b) = obj.get("band_hz") {
            r.settings.band_hz = b
                .as_array()
                .and_then(|a| match a.as_slice() {
                    [lo, hi] => Some([lo.as_f64()?, hi.as_f64()?]),
                    _ => None,
                })
                .ok_or("options JSON: band_hz must be [LOW, HIGH] in Hz, e.g. [20, 450]")?;
        }
        if let Some(hz) = number("envelope_hz", " of Hz")? {
            r.settings.envelope_hz = hz;
        }
        if let Some(x) = number("onset_fraction", "")? {
            r.settings.onset_fraction = x;
            r.search.onset_fraction = x;
        }
        if let Some(ms) = number("max_delay_ms", " of ms")? {
            r.search.max_delay_s =
                max_delay_s(ms).map_err(|e| format!("options JSON: max_delay_ms {e}"))?;
        }
        if let Some(hz) = number("cutoff_hz", " of Hz")? {
            r.cutoff_hz = cutoff(hz).map_err(|e| format!("options JSON: cutoff_hz {e}"))?;
        }
        if let Some(leg) = text("leg")? {
            r.legs = legs(leg).map_err(|e| format!("options JSON: {e}"))?;
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_set_what_the_flags_set_and_refuse_what_they_refuse() {
        let p = Path::new("trial.c3d");
        let r = MusclesRequest::from_json(
            p,
            Some(
                r#"{"band_hz": [10, 400], "max_delay_ms": 120, "onset_fraction": 0.3, "leg": "l"}"#,
            ),
        )
        .unwrap();
        assert_eq!(r.settings.band_hz, [10.0, 400.0]);
        assert!((r.search.max_delay_s - 0.12).abs() < 1e-15);
        assert_eq!(r.search.onset_fraction, 0.3);
        assert_eq!(r.legs, vec![crate::model::walker::Leg::Left]);
        for (bad, says) in [
            (
                r#"{"max_delay_ms": 600}"#,
                "max_delay_ms 600: allowed 0 to 500 ms",
            ),
            (r#"{"band_hz": [20]}"#, "band_hz must be [LOW, HIGH]"),
            (r#"{"emg_map": "x"}"#, "unknown key 'emg_map'"),
            (r#"{"cutoff_hz": -1}"#, "cutoff_hz -1"),
        ] {
            let e = MusclesRequest::from_json(p, Some(bad)).unwrap_err();
            assert!(e.to_string().contains(says), "{bad}: {e}");
        }
    }
}
