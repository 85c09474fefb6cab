//! A C3D file's analog channels besides the force plates' (EMG among them), through
//! c3dio 0.8: `ANALOG:LABELS`, `DESCRIPTIONS`, `UNITS`, `RATE`; c3dio has subtracted
//! `ANALOG:OFFSET` and multiplied by `ANALOG:SCALE` and `GEN_SCALE` for integer and
//! floating-point files alike (the C3D rule: value = (stored − offset) × scale ×
//! general scale). c3dio does not read the EMG group, so Vicon's `EMG:SIDE` (one `L`,
//! `R` or `N` per analog channel) is read from the parameter section directly.

use c3dio::C3d;

use super::c3d_events::read_string_parameter;
use super::emg::AnalogChannel;
use crate::model::walker::Leg;

/// The analog channels no force plate uses, on the trial's clock (first sample at
/// `t0_s`, the time of the first POINT frame).
pub fn analog_channels(c3d: &C3d, bytes: &[u8], t0_s: f64) -> Vec<AnalogChannel> {
    let analog = &c3d.analog;
    let rate_hz = analog.rate as f64;
    if !(rate_hz.is_finite() && rate_hz > 0.0) || analog.cols() == 0 {
        return Vec::new();
    }
    let plate_channels: Vec<usize> = c3d
        .forces
        .force_platforms
        .iter()
        .flat_map(|p| p.channels.iter().map(|&c| c as usize))
        .filter(|&c| c >= 1)
        .collect();
    let sides = read_string_parameter(bytes, "EMG", "SIDE").unwrap_or_default();
    let text = |v: &[String], i: usize| v.get(i).map_or(String::new(), |s| s.trim().to_string());
    (0..analog.cols())
        .filter(|i| !plate_channels.contains(&(i + 1)))
        .map(|i| AnalogChannel {
            label: text(&analog.labels, i),
            description: text(&analog.descriptions, i),
            unit: text(&analog.units, i),
            rate_hz,
            start_s: t0_s,
            values: (0..analog.rows()).map(|k| analog[k][i]).collect(),
            side: match sides.get(i).map(|s| s.as_str()) {
                Some("L") => Some(Leg::Left),
                Some("R") => Some(Leg::Right),
                _ => None,
            },
        })
        .collect()
}
