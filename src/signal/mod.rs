//! Zero-lag low-pass filtering and differentiation of evenly sampled signals.
//!
//! The filter is the gait lab's usual one: a 2nd-order Butterworth low-pass run
//! forwards and then backwards (zero phase lag, 4th-order roll-off, the amplitude
//! response squared: −6 dB at the cutoff, `|H|² = 1 / (1 + (tan(πf/fs) / tan(πfc/fs))⁴)`,
//! close to `1 / (1 + (f/fc)⁴)` well below the Nyquist frequency). It is exactly
//! `scipy.signal.filtfilt(*butter(2, fc / (fs / 2)), x, padlen=P)` with
//! P = [`pad_samples`]: the signal is extended at each end by P samples of odd
//! reflection about the end sample (`2 x₀ − x_k`), and each pass starts from the
//! filter's steady state for the first value it sees. P is as long as the record
//! allows up to the length over which the filter's start transient decays by 10⁶
//! (62 samples at 6 Hz and 120 Hz); scipy's default of 9 samples leaves a straight
//! line bent by 0.2 % of its range at the ends.
//!
//! [`smooth_and_differentiate`] pads differently: odd reflection with the end's
//! curvature kept (plain odd reflection keeps the value and the slope at an end but
//! flips the curvature, which makes the end samples' second derivative vanish), and
//! takes five-point central differences on the filtered, still extended signal, so
//! the end samples have neighbours too. docs/inverse_dynamics.md quantifies the end
//! effects.

use thiserror::Error;

pub mod emg;

/// The fewest samples a signal may have.
pub const MIN_SAMPLES: usize = 4;

/// The filter's start transient must decay by this factor within the padding.
const TRANSIENT_DECAY: f64 = 1e-6;

/// Largest departure of one sample interval from the mean interval (fraction).
pub const SPACING_TOLERANCE: f64 = 0.01;
/// Time stamps written to the millisecond (OpenSim's `.trc` at 60 Hz: 0.017, 0.033,
/// 0.050 s) make intervals that depart from the mean by up to this much (s); such
/// departures are allowed up to [`STAMP_ROUNDING_FRACTION`] of the mean interval, so
/// that a dropped sample is still caught.
pub const STAMP_ROUNDING_S: f64 = 1e-3;
/// See [`STAMP_ROUNDING_S`] (fraction of the mean interval).
pub const STAMP_ROUNDING_FRACTION: f64 = 0.25;

/// Why a signal could not be filtered or differentiated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    #[error("need at least {MIN_SAMPLES} samples to filter and differentiate, got {0}")]
    TooShort(usize),
    #[error(
        "samples are not evenly spaced: the interval before sample {index} (t = {time_s} s) \
         is {interval_s} s, the mean interval is {mean_s} s (allowed ±{}%, or ±{} ms of time \
         stamps rounded to the millisecond up to {}% of the interval)",
        SPACING_TOLERANCE * 100.0,
        STAMP_ROUNDING_S * 1e3,
        STAMP_ROUNDING_FRACTION * 100.0
    )]
    UnevenSampling {
        index: usize,
        time_s: f64,
        interval_s: f64,
        mean_s: f64,
    },
    #[error(
        "cutoff {cutoff_hz} Hz is out of range: allowed (0, {nyquist_hz}) Hz below the \
         Nyquist frequency of the {rate_hz} Hz sampling"
    )]
    Cutoff {
        cutoff_hz: f64,
        rate_hz: f64,
        nyquist_hz: f64,
    },
}

/// The sample rate (Hz) of evenly spaced times.
pub fn sample_rate_hz(time_s: &[f64]) -> Result<f64, SignalError> {
    let n = time_s.len();
    if n < MIN_SAMPLES {
        return Err(SignalError::TooShort(n));
    }
    let mean = (time_s[n - 1] - time_s[0]) / (n - 1) as f64;
    // The rounding's own departure, with room for the binary representation of the
    // stamps (1e-9 s).
    let rounding = (STAMP_ROUNDING_S + 1e-9).min(STAMP_ROUNDING_FRACTION * mean);
    let allowed = (SPACING_TOLERANCE * mean).max(rounding);
    for i in 1..n {
        let dt = time_s[i] - time_s[i - 1];
        if !((dt - mean).abs() <= allowed) {
            return Err(SignalError::UnevenSampling {
                index: i,
                time_s: time_s[i],
                interval_s: dt,
                mean_s: mean,
            });
        }
    }
    Ok(1.0 / mean)
}

/// `x` with `pad` samples of odd reflection about each end sample (`pad < x.len()`).
fn odd_extension(x: &[f64], pad: usize) -> Vec<f64> {
    let n = x.len();
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
    ext
}

/// Curvature (per sample²) of the least-squares parabola through the first `m` samples.
fn end_curvature(x: impl Iterator<Item = f64>, m: usize) -> f64 {
    // Normal equations of x = a + b k + c k² over k = 0..m, on centred k for conditioning.
    let xs: Vec<f64> = x.take(m).collect();
    let m = xs.len() as f64;
    let mid = 0.5 * (m - 1.0);
    let (mut s2, mut s4, mut sx, mut sx2) = (0.0, 0.0, 0.0, 0.0);
    for (k, v) in xs.iter().enumerate() {
        let u = k as f64 - mid;
        s2 += u * u;
        s4 += u.powi(4);
        sx += v;
        sx2 += v * u * u;
    }
    // With centred u the odd moments vanish: c = (m Σx u² − Σu² Σx) / (m Σu⁴ − (Σu²)²).
    let det = m * s4 - s2 * s2;
    if det.abs() < 1e-300 {
        0.0
    } else {
        (m * sx2 - s2 * sx) / det
    }
}

/// `x` extended by `pad` samples at each end: the odd reflection about the end sample
/// with the end's curvature taken out before and put back after (the least-squares
/// parabola through `m` end samples), so the extension continues the value, the slope
/// and the curvature. Plain odd reflection flips the curvature: the end samples'
/// second derivative then vanishes.
fn curved_extension(x: &[f64], pad: usize, m: usize) -> Vec<f64> {
    let n = x.len();
    let c0 = end_curvature(x.iter().copied(), m);
    let c1 = end_curvature(x.iter().rev().copied(), m);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend(
        (1..=pad)
            .rev()
            .map(|k| 2.0 * x[0] - x[k] + 2.0 * c0 * (k * k) as f64),
    );
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k] + 2.0 * c1 * (k * k) as f64));
    ext
}

/// Samples of odd reflection at each end of a record of `n` samples: enough for the
/// start transient of `filter` to decay by 10⁶, at most `n − 1`, at least 2 (the
/// stencils' neighbours).
pub fn pad_samples(filter: Option<&Butterworth2>, n: usize) -> usize {
    let decay = filter.map_or(2, |f| {
        // The poles' radius is √a₂; the transient falls as its power.
        (TRANSIENT_DECAY.ln() / (0.5 * f.a[2].ln())).ceil() as usize
    });
    decay.clamp(2, n.saturating_sub(1).max(2))
}

/// A 2nd-order Butterworth low-pass section, `b` over `a` with `a₀ = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    pub b: [f64; 3],
    pub a: [f64; 3],
}

impl Butterworth2 {
    /// The digital low-pass of cutoff `cutoff_hz` at `rate_hz` (bilinear transform with
    /// the cutoff pre-warped, as scipy's `butter`).
    pub fn low_pass(cutoff_hz: f64, rate_hz: f64) -> Result<Self, SignalError> {
        let nyquist_hz = 0.5 * rate_hz;
        if !(cutoff_hz > 0.0 && cutoff_hz < nyquist_hz) {
            return Err(SignalError::Cutoff {
                cutoff_hz,
                rate_hz,
                nyquist_hz,
            });
        }
        let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
        let s2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + s2 * k + k * k);
        let b0 = k * k * norm;
        Ok(Self {
            b: [b0, 2.0 * b0, b0],
            a: [
                1.0,
                2.0 * (k * k - 1.0) * norm,
                (1.0 - s2 * k + k * k) * norm,
            ],
        })
    }

    /// The digital high-pass of cutoff `cutoff_hz` at `rate_hz` (the same bilinear
    /// transform; scipy's `butter(2, fc / (fs / 2), "highpass")`).
    pub fn high_pass(cutoff_hz: f64, rate_hz: f64) -> Result<Self, SignalError> {
        let low = Self::low_pass(cutoff_hz, rate_hz)?;
        let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
        // Same poles; the numerator k² (1 + 2z⁻¹ + z⁻²) becomes (1 − 2z⁻¹ + z⁻²).
        let b0 = low.b[0] / (k * k);
        Ok(Self {
            b: [b0, -2.0 * b0, b0],
            a: low.a,
        })
    }

    /// The state (direct form II transposed) in which a constant input 1 gives output 1
    /// (scipy's `lfilter_zi`).
    fn steady_state(&self) -> [f64; 2] {
        let [b0, b1, b2] = self.b;
        let [_, a1, a2] = self.a;
        let (r0, r1) = (b1 - a1 * b0, b2 - a2 * b0);
        let z0 = (r0 + r1) / (1.0 + a1 + a2);
        [z0, r1 - a2 * z0]
    }

    /// One causal pass in place, started from the steady state of the first value.
    fn run(&self, x: &mut [f64]) {
        let zi = self.steady_state();
        let mut z = [zi[0] * x[0], zi[1] * x[0]];
        let [b0, b1, b2] = self.b;
        let [_, a1, a2] = self.a;
        for v in x.iter_mut() {
            let u = *v;
            let y = b0 * u + z[0];
            z[0] = b1 * u - a1 * y + z[1];
            z[1] = b2 * u - a2 * y;
            *v = y;
        }
    }

    /// Forwards then backwards over an extended signal, in place.
    fn filtfilt_in_place(&self, ext: &mut [f64]) {
        self.run(ext);
        ext.reverse();
        self.run(ext);
        ext.reverse();
    }

    /// The zero-lag filtered signal (`x` must have at least [`MIN_SAMPLES`] samples).
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, SignalError> {
        if x.len() < MIN_SAMPLES {
            return Err(SignalError::TooShort(x.len()));
        }
        let pad = pad_samples(Some(self), x.len());
        let mut ext = odd_extension(x, pad);
        self.filtfilt_in_place(&mut ext);
        Ok(ext[pad..pad + x.len()].to_vec())
    }
}

/// A signal with its first and second time derivatives, one value per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Derivatives {
    pub value: Vec<f64>,
    /// Per second.
    pub rate: Vec<f64>,
    /// Per second squared.
    pub acceleration: Vec<f64>,
}

/// Low-pass (unless `cutoff_hz` is `None`) and differentiate `x` sampled at `rate_hz`.
/// The signal is extended by odd reflection with its ends' curvature kept
/// ([`curved_extension`]), so second derivatives at the ends do not vanish; the
/// filtered values therefore differ from [`Butterworth2::filtfilt`]'s (plain odd
/// reflection, as scipy) near the ends.
pub fn smooth_and_differentiate(
    x: &[f64],
    rate_hz: f64,
    cutoff_hz: Option<f64>,
) -> Result<Derivatives, SignalError> {
    let n = x.len();
    if n < MIN_SAMPLES {
        return Err(SignalError::TooShort(n));
    }
    let filter = cutoff_hz
        .map(|fc| Butterworth2::low_pass(fc, rate_hz))
        .transpose()?;
    let pad = pad_samples(filter.as_ref(), n);
    // The end's curvature from about one cutoff period of samples (five unfiltered).
    let m = cutoff_hz.map_or(5, |fc| (rate_hz / fc).round() as usize);
    let mut ext = curved_extension(x, pad, m.clamp(3, n));
    if let Some(f) = &filter {
        f.filtfilt_in_place(&mut ext);
    }
    let mut d = Derivatives {
        value: Vec::with_capacity(n),
        rate: Vec::with_capacity(n),
        acceleration: Vec::with_capacity(n),
    };
    for i in pad..pad + n {
        let (m2, m1, c, p1, p2) = (ext[i - 2], ext[i - 1], ext[i], ext[i + 1], ext[i + 2]);
        d.value.push(c);
        // Fourth-order stencils: error (ω h)⁴/30 and (ω h)⁴/90 of a sinusoid's
        // derivatives, 3e-4 and 1e-4 at 6 Hz sampled at 120 Hz.
        d.rate
            .push((m2 - 8.0 * m1 + 8.0 * p1 - p2) * rate_hz / 12.0);
        d.acceleration
            .push((-m2 + 16.0 * m1 - 30.0 * c + 16.0 * p1 - p2) * rate_hz * rate_hz / 12.0);
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_design_matches_scipy_butter() {
        // scipy.signal.butter(2, 6 / 60): b, a
        let f = Butterworth2::low_pass(6.0, 120.0).unwrap();
        let b = [
            0.02008336556421123,
            0.04016673112842246,
            0.02008336556421123,
        ];
        let a = [1.0, -1.5610180758007182, 0.6413515380575631];
        for k in 0..3 {
            assert!((f.b[k] - b[k]).abs() < 1e-15, "{:?}", f.b);
            assert!((f.a[k] - a[k]).abs() < 1e-15, "{:?}", f.a);
        }
    }

    #[test]
    fn filtfilt_matches_scipy_with_the_same_padding() {
        // scipy 1.x: t = arange(20)/120; x = sin(2π 2t) + 0.3 cos(2π 11t) + t²;
        // filtfilt(*butter(2, 0.1), x, padlen=19)
        let want = [
            0.29957224820566797,
            0.32487049257858946,
            0.35351577274207885,
            0.3888252894240158,
            0.43364737083667426,
            0.4895702938957384,
            0.556138021315044,
            0.6304721600160546,
            0.7075407302603212,
            0.7810794910780972,
            0.8449380453606141,
            0.8944668568761336,
            0.9275330884497078,
            0.9448614945771181,
            0.9496057436801071,
            0.946297011831522,
            0.9395114121599534,
            0.9326817408672258,
            0.9274238126856272,
            0.9235699568654404,
        ];
        let x: Vec<f64> = (0..20)
            .map(|i| {
                let t = i as f64 / 120.0;
                let w = 2.0 * std::f64::consts::PI;
                (w * 2.0 * t).sin() + 0.3 * (w * 11.0 * t).cos() + t * t
            })
            .collect();
        let y = Butterworth2::low_pass(6.0, 120.0)
            .unwrap()
            .filtfilt(&x)
            .unwrap();
        for i in 0..20 {
            assert!(
                (y[i] - want[i]).abs() < 1e-12,
                "{i}: {} vs {}",
                y[i],
                want[i]
            );
        }
    }

    #[test]
    fn a_straight_line_passes_almost_unchanged_to_its_ends() {
        // 48 samples (a swing at 120 Hz): 47 samples of padding leave the start
        // transient at 0.8^47 of the line's slope mismatch.
        let x: Vec<f64> = (0..48).map(|i| 0.3 - 0.02 * i as f64).collect();
        let d = smooth_and_differentiate(&x, 120.0, Some(6.0)).unwrap();
        for i in 0..x.len() {
            assert!(
                (d.value[i] - x[i]).abs() < 1e-5,
                "{i}: {}",
                d.value[i] - x[i]
            );
            assert!((d.rate[i] + 2.4).abs() < 1e-3, "{i}: {}", d.rate[i]);
            assert!(d.acceleration[i].abs() < 0.1, "{i}: {}", d.acceleration[i]);
        }
    }

    #[test]
    fn the_amplitude_response_is_the_butterworth_squared_and_has_no_lag() {
        // Away from the ends a sinusoid comes out scaled by 1 / (1 + (f/fc)^4), in phase.
        let (fs, fc) = (120.0, 6.0);
        for f in [1.0, 3.0, 6.0, 9.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let x: Vec<f64> = (0..600).map(|i| (w * i as f64 / fs).sin()).collect();
            let y = Butterworth2::low_pass(fc, fs)
                .unwrap()
                .filtfilt(&x)
                .unwrap();
            let warp = |f: f64| (std::f64::consts::PI * f / fs).tan();
            let gain = 1.0 / (1.0 + (warp(f) / warp(fc)).powi(4));
            for i in 200..400 {
                assert!(
                    (y[i] - gain * x[i]).abs() < 2e-3,
                    "{f} Hz sample {i}: {} vs {}",
                    y[i],
                    gain * x[i]
                );
            }
        }
    }

    #[test]
    fn derivatives_of_a_band_limited_signal_are_fourth_order_accurate() {
        let fs = 120.0;
        let w = 2.0 * std::f64::consts::PI * 3.0;
        let x: Vec<f64> = (0..200).map(|i| (w * i as f64 / fs).cos()).collect();
        let d = smooth_and_differentiate(&x, fs, None).unwrap();
        for i in 10..190 {
            let t = i as f64 / fs;
            assert!((d.rate[i] + w * (w * t).sin()).abs() < 1e-4 * w);
            assert!((d.acceleration[i] + w * w * (w * t).cos()).abs() < 1e-4 * w * w);
        }
    }

    #[test]
    fn a_parabola_keeps_its_curvature_at_the_ends() {
        // Plain odd reflection would give zero acceleration at the end samples.
        let fs = 120.0;
        let x: Vec<f64> = (0..20).map(|i| 1.5 * (i as f64 / fs).powi(2)).collect();
        let d = smooth_and_differentiate(&x, fs, None).unwrap();
        for i in 0..20 {
            assert!(
                (d.acceleration[i] - 3.0).abs() < 1e-6,
                "{i}: {}",
                d.acceleration[i]
            );
            assert!((d.rate[i] - 3.0 * i as f64 / fs).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_input_is_refused_with_what_is_wrong() {
        assert_eq!(
            smooth_and_differentiate(&[0.0; 3], 120.0, Some(6.0)),
            Err(SignalError::TooShort(3))
        );
        assert!(matches!(
            Butterworth2::low_pass(60.0, 120.0),
            Err(SignalError::Cutoff { .. })
        ));
        assert!(matches!(
            Butterworth2::low_pass(f64::NAN, 120.0),
            Err(SignalError::Cutoff { .. })
        ));
        let mut t: Vec<f64> = (0..20).map(|i| i as f64 / 120.0).collect();
        t[7] += 0.002;
        assert!(matches!(
            sample_rate_hz(&t),
            Err(SignalError::UnevenSampling { index: 7, .. })
        ));
        t[7] -= 0.002;
        assert!((sample_rate_hz(&t).unwrap() - 120.0).abs() < 1e-9);
    }
}
