//! EMG processing, the usual way: zero-lag band-pass (2nd-order Butterworth high-pass
//! and low-pass, each run forwards and backwards; 20–450 Hz by default), full-wave
//! rectification, a zero-lag low-pass envelope (6 Hz by default), normalised to the
//! envelope's peak over the whole record.
//!
//! Onset and offset ([`burst`]): within a window (a swing), the burst is the run of
//! samples around the envelope's peak that lie above `min + fraction × (peak − min)` of
//! the window's envelope (25 % by default); its first sample is the onset, its last the
//! offset.
//!
//! Before processing, a channel is checked ([`check`]): at least [`MIN_EMG_RATE_HZ`],
//! not flat, not saturated (more than [`SATURATED_FRACTION`] of its samples at its
//! extreme values, as a clipped amplifier gives).

use serde::Serialize;
use thiserror::Error;

use super::{Butterworth2, SignalError};
use crate::data::emg::AnalogChannel;

/// The lowest sampling rate accepted for EMG (Hz): surface EMG has most of its power
/// between 20 and 250 Hz.
pub const MIN_EMG_RATE_HZ: f64 = 500.0;

/// A channel with more than this fraction of its samples at its minimum or maximum is
/// taken as saturated.
pub const SATURATED_FRACTION: f64 = 0.01;

/// How EMG is processed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EmgSettings {
    /// Band-pass edges (Hz); the upper one is dropped where it reaches the Nyquist
    /// frequency.
    pub band_hz: [f64; 2],
    /// Envelope low-pass cutoff (Hz).
    pub envelope_hz: f64,
    /// Onset threshold, a fraction of the window's envelope range above its minimum.
    pub onset_fraction: f64,
}

impl Default for EmgSettings {
    fn default() -> Self {
        Self {
            band_hz: [20.0, 450.0],
            envelope_hz: 6.0,
            onset_fraction: 0.25,
        }
    }
}

/// Why a channel cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EmgError {
    #[error(
        "EMG channel {channel}: sampled at {rate_hz:.0} Hz; EMG needs at least {MIN_EMG_RATE_HZ} Hz"
    )]
    RateTooLow { channel: String, rate_hz: f64 },
    #[error("EMG channel {channel}: flat (every sample is {value} {unit}): no signal")]
    Flat {
        channel: String,
        value: f64,
        unit: String,
    },
    #[error(
        "EMG channel {channel}: saturated: {percent:.1} % of its samples sit at its extreme values \
         ({low} and {high} {unit}), more than the {:.0} % allowed",
        SATURATED_FRACTION * 100.0
    )]
    Saturated {
        channel: String,
        percent: f64,
        low: f64,
        high: f64,
        unit: String,
    },
    #[error("EMG channel {channel}: {source}")]
    Filter {
        channel: String,
        #[source]
        source: SignalError,
    },
    #[error("EMG settings: {0}")]
    Settings(String),
}

impl EmgSettings {
    /// Refuse settings that cannot be meant.
    pub fn validate(&self) -> Result<(), EmgError> {
        let [lo, hi] = self.band_hz;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi) {
            return Err(EmgError::Settings(format!(
                "band-pass {lo}-{hi} Hz: allowed 0 < low < high"
            )));
        }
        if !(self.envelope_hz.is_finite() && self.envelope_hz > 0.0 && self.envelope_hz < lo) {
            return Err(EmgError::Settings(format!(
                "envelope cutoff {} Hz: allowed above 0 and below the band-pass's low edge {lo} Hz",
                self.envelope_hz
            )));
        }
        if !(self.onset_fraction > 0.0 && self.onset_fraction < 1.0) {
            return Err(EmgError::Settings(format!(
                "onset threshold {}: allowed a fraction between 0 and 1",
                self.onset_fraction
            )));
        }
        Ok(())
    }
}

/// Refuse a channel that is sampled too slowly, flat or saturated.
pub fn check(c: &AnalogChannel) -> Result<(), EmgError> {
    if !(c.rate_hz >= MIN_EMG_RATE_HZ) {
        return Err(EmgError::RateTooLow {
            channel: c.label.clone(),
            rate_hz: c.rate_hz,
        });
    }
    let (lo, hi) = c
        .values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    if !(hi > lo) {
        return Err(EmgError::Flat {
            channel: c.label.clone(),
            value: if lo.is_finite() { lo } else { 0.0 },
            unit: c.unit.clone(),
        });
    }
    let tol = 1e-9 * (hi - lo);
    let at_ends = c
        .values
        .iter()
        .filter(|v| (*v - lo).abs() <= tol || (hi - *v).abs() <= tol)
        .count();
    let fraction = at_ends as f64 / c.values.len() as f64;
    if fraction > SATURATED_FRACTION {
        return Err(EmgError::Saturated {
            channel: c.label.clone(),
            percent: 100.0 * fraction,
            low: lo,
            high: hi,
            unit: c.unit.clone(),
        });
    }
    Ok(())
}

/// A processed channel: the envelope on the channel's own clock.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    pub channel: String,
    pub rate_hz: f64,
    pub start_s: f64,
    /// Normalised to its peak over the record (1 at the peak).
    pub values: Vec<f64>,
    /// The envelope's peak in the channel's unit (the normalisation).
    pub peak: f64,
    pub unit: String,
    /// False where the band-pass's upper edge reached the Nyquist frequency and was left out.
    pub low_passed: bool,
}

impl Envelope {
    /// The envelope at time `t_s` (linear interpolation; None outside the record).
    pub fn at(&self, t_s: f64) -> Option<f64> {
        let x = (t_s - self.start_s) * self.rate_hz;
        if x < 0.0 || x > (self.values.len() - 1) as f64 {
            return None;
        }
        let k = (x.floor() as usize).min(self.values.len() - 2);
        let f = x - k as f64;
        Some(self.values[k] * (1.0 - f) + self.values[k + 1] * f)
    }

    /// The time of the last sample (s).
    pub fn end_s(&self) -> f64 {
        self.start_s + (self.values.len() - 1) as f64 / self.rate_hz
    }
}

/// Check, band-pass, rectify, low-pass and normalise a channel.
pub fn envelope(c: &AnalogChannel, settings: &EmgSettings) -> Result<Envelope, EmgError> {
    settings.validate()?;
    check(c)?;
    let filter_err = |source| EmgError::Filter {
        channel: c.label.clone(),
        source,
    };
    let [lo, hi] = settings.band_hz;
    let mean = c.values.iter().sum::<f64>() / c.values.len() as f64;
    let centred: Vec<f64> = c.values.iter().map(|v| v - mean).collect();
    let mut x = Butterworth2::high_pass(lo, c.rate_hz)
        .and_then(|f| f.filtfilt(&centred))
        .map_err(filter_err)?;
    let low_passed = hi < 0.5 * c.rate_hz;
    if low_passed {
        x = Butterworth2::low_pass(hi, c.rate_hz)
            .and_then(|f| f.filtfilt(&x))
            .map_err(filter_err)?;
    }
    x.iter_mut().for_each(|v| *v = v.abs());
    let mut env = Butterworth2::low_pass(settings.envelope_hz, c.rate_hz)
        .and_then(|f| f.filtfilt(&x))
        .map_err(filter_err)?;
    // The filter can undershoot below zero next to a burst: an envelope is not negative.
    env.iter_mut().for_each(|v| *v = v.max(0.0));
    let peak = env.iter().copied().fold(0.0, f64::max);
    if !(peak > 0.0) {
        return Err(EmgError::Flat {
            channel: c.label.clone(),
            value: mean,
            unit: c.unit.clone(),
        });
    }
    env.iter_mut().for_each(|v| *v /= peak);
    Ok(Envelope {
        channel: c.label.clone(),
        rate_hz: c.rate_hz,
        start_s: c.start_s,
        values: env,
        peak,
        unit: c.unit.clone(),
        low_passed,
    })
}

/// The onset, peak and offset (indices into `x`) of the burst around the peak of `x`:
/// the run of samples above `min + fraction × (peak − min)` that contains the peak.
pub fn burst(x: &[f64], fraction: f64) -> Option<[usize; 3]> {
    let (mut lo, mut hi, mut at) = (f64::INFINITY, f64::NEG_INFINITY, 0);
    for (k, v) in x.iter().enumerate() {
        lo = lo.min(*v);
        if *v > hi {
            hi = *v;
            at = k;
        }
    }
    if !(hi > lo) {
        return None;
    }
    let threshold = lo + fraction * (hi - lo);
    let mut onset = at;
    while onset > 0 && x[onset - 1] > threshold {
        onset -= 1;
    }
    let mut offset = at;
    while offset + 1 < x.len() && x[offset + 1] > threshold {
        offset += 1;
    }
    Some([onset, at, offset])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(values: Vec<f64>, rate_hz: f64) -> AnalogChannel {
        AnalogChannel {
            label: "EMG1".into(),
            description: String::new(),
            unit: "V".into(),
            rate_hz,
            start_s: 0.0,
            values,
            side: None,
        }
    }

    #[test]
    fn the_high_pass_blocks_a_constant_and_passes_fast_signals() {
        let f = Butterworth2::high_pass(20.0, 1800.0).unwrap();
        // Gain at DC and at the Nyquist frequency: z = 1 and z = −1.
        let gain = |z: f64| {
            (f.b[0] + f.b[1] * z + f.b[2] * z * z) / (f.a[0] + f.a[1] * z + f.a[2] * z * z)
        };
        assert!(gain(1.0).abs() < 1e-12);
        assert!((gain(-1.0) - 1.0).abs() < 1e-12);
        // −3 dB at the cutoff (one pass): |H(e^{jω})|² = 1/2.
        let w = 2.0 * std::f64::consts::PI * 20.0 / 1800.0;
        let (c, s) = (w.cos(), w.sin());
        let h = |p: [f64; 3]| {
            // p0 + p1 e^{-jω} + p2 e^{-2jω}
            let re = p[0] + p[1] * c + p[2] * (2.0 * w).cos();
            let im = -p[1] * s - p[2] * (2.0 * w).sin();
            re * re + im * im
        };
        assert!((h(f.b) / h(f.a) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn a_burst_of_noise_gives_an_envelope_that_peaks_there() {
        // 2 s at 1800 Hz: a 150 Hz carrier amplitude-modulated by a burst at 1.0 s.
        let rate = 1800.0;
        let x: Vec<f64> = (0..3600)
            .map(|k| {
                let t = k as f64 / rate;
                let a = 0.05 + (-((t - 1.0) / 0.08f64).powi(2)).exp();
                1.3 + a * (2.0 * std::f64::consts::PI * 150.0 * t).sin()
            })
            .collect();
        let e = envelope(&channel(x, rate), &EmgSettings::default()).unwrap();
        let [on, peak, off] = burst(&e.values, 0.25).unwrap();
        let t = |k: usize| k as f64 / rate;
        assert!((t(peak) - 1.0).abs() < 0.01, "peak at {}", t(peak));
        assert!(t(on) > 0.85 && t(on) < 0.95 && t(off) > 1.05 && t(off) < 1.15);
        assert_eq!(e.values[peak], 1.0);
        // The mean of |sin| is 2/π of the amplitude.
        assert!(
            (e.peak - 2.0 / std::f64::consts::PI).abs() < 0.05,
            "{}",
            e.peak
        );
    }

    #[test]
    fn bad_channels_are_refused_by_name() {
        let flat = channel(vec![0.3; 2000], 1000.0);
        let e = envelope(&flat, &EmgSettings::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("EMG1") && e.contains("flat"), "{e}");
        let slow = channel((0..200).map(|k| (k as f64).sin()).collect(), 100.0);
        let e = check(&slow).unwrap_err().to_string();
        assert!(e.contains("EMG1") && e.contains("100 Hz"), "{e}");
        let clipped = channel(
            (0..2000)
                .map(|k| (3.0 * (k as f64 * 0.05).sin()).clamp(-1.0, 1.0))
                .collect(),
            1000.0,
        );
        let e = check(&clipped).unwrap_err().to_string();
        assert!(e.contains("EMG1") && e.contains("saturated"), "{e}");
        let ok = channel(
            (0..2000)
                .map(|k| (k as f64 * 0.7).sin() * (k as f64 * 0.013).cos())
                .collect(),
            1000.0,
        );
        assert!(check(&ok).is_ok());
    }
}
