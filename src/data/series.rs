//! A measured swing handed over as arrays by a program (the Python package's
//! `Swing.from_arrays`) rather than read from a file: the same rules as the CSV
//! reader (finite numbers, time strictly increasing, at least [`MIN_DATA_ROWS`]
//! samples), with the sample named by its index instead of a line.

use super::csv::{MIN_DATA_ROWS, Measurement, Surroundings};
use super::plausibility::MAX_DATA_ROWS;
use thiserror::Error;

/// Why arrays were refused as a swing. Every message starts with the swing's label.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SeriesError {
    /// The four series differ in length.
    #[error(
        "{label}: the arrays differ in length: time_s {time}, theta {theta}, sigma {sigma}, phi {phi} samples"
    )]
    Lengths {
        label: String,
        time: usize,
        theta: usize,
        sigma: usize,
        phi: usize,
    },

    /// Fewer samples than a fit needs.
    #[error("{label}: {samples} samples; at least {min} are needed")]
    TooFew {
        label: String,
        samples: usize,
        min: usize,
    },

    /// More samples than any swing has.
    #[error("{label}: {samples} samples; at most {max} are read")]
    TooMany {
        label: String,
        samples: usize,
        max: usize,
    },

    /// A value is NaN or infinite.
    #[error("{label}: {channel}[{index}] = {value} is not a finite number")]
    NotFinite {
        label: String,
        channel: &'static str,
        index: usize,
        value: f64,
    },

    /// Time does not increase from one sample to the next.
    #[error(
        "{label}: time_s[{index}] = {current} s does not increase from time_s[{previous_index}] = {previous} s"
    )]
    TimeNotIncreasing {
        label: String,
        index: usize,
        previous_index: usize,
        previous: f64,
        current: f64,
    },
}

impl Measurement {
    /// A swing from its time stamps (s) and its three absolute angles θ, σ, φ (rad),
    /// checked as the CSV reader checks a file; `label` names it in messages and in
    /// [`Measurement::path`].
    pub fn from_series(
        label: &str,
        time_s: Vec<f64>,
        theta_rad: Vec<f64>,
        sigma_rad: Vec<f64>,
        phi_rad: Vec<f64>,
    ) -> Result<Self, SeriesError> {
        let label = label.to_string();
        let n = time_s.len();
        if [theta_rad.len(), sigma_rad.len(), phi_rad.len()] != [n; 3] {
            return Err(SeriesError::Lengths {
                label,
                time: n,
                theta: theta_rad.len(),
                sigma: sigma_rad.len(),
                phi: phi_rad.len(),
            });
        }
        if n < MIN_DATA_ROWS {
            return Err(SeriesError::TooFew {
                label,
                samples: n,
                min: MIN_DATA_ROWS,
            });
        }
        if n > MAX_DATA_ROWS {
            return Err(SeriesError::TooMany {
                label,
                samples: n,
                max: MAX_DATA_ROWS,
            });
        }
        for (channel, values) in [
            ("time_s", &time_s),
            ("theta", &theta_rad),
            ("sigma", &sigma_rad),
            ("phi", &phi_rad),
        ] {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(SeriesError::NotFinite {
                    label,
                    channel,
                    index,
                    value,
                });
            }
        }
        if let Some(i) = (1..n).find(|&i| time_s[i] <= time_s[i - 1]) {
            return Err(SeriesError::TimeNotIncreasing {
                label,
                index: i,
                previous_index: i - 1,
                previous: time_s[i - 1],
                current: time_s[i],
            });
        }
        Ok(Measurement {
            path: label,
            time_s,
            theta_rad,
            sigma_rad,
            phi_rad,
            notes: Vec::new(),
            surroundings: Surroundings::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 * 0.01).collect()
    }

    #[test]
    fn arrays_obey_the_csv_readers_rules() {
        let ok = Measurement::from_series("s", ramp(12), ramp(12), ramp(12), ramp(12)).unwrap();
        assert_eq!((ok.len(), ok.path.as_str()), (12, "s"));
        let e = Measurement::from_series("s", ramp(12), ramp(11), ramp(12), ramp(12)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s: the arrays differ in length: time_s 12, theta 11, sigma 12, phi 12 samples"
        );
        let e = Measurement::from_series("s", ramp(9), ramp(9), ramp(9), ramp(9)).unwrap_err();
        assert_eq!(e.to_string(), "s: 9 samples; at least 10 are needed");
        let mut phi = ramp(12);
        phi[4] = f64::NAN;
        let e = Measurement::from_series("s", ramp(12), ramp(12), ramp(12), phi).unwrap_err();
        assert_eq!(e.to_string(), "s: phi[4] = NaN is not a finite number");
        let mut t = ramp(12);
        t[7] = t[6];
        let e = Measurement::from_series("s", t, ramp(12), ramp(12), ramp(12)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s: time_s[7] = 0.06 s does not increase from time_s[6] = 0.06 s"
        );
    }
}
