//! The torque the data ask for: a smooth joint torque as a function of swing time,
//! `hip_torque_profile` and `knee_torque_profile`.
//!
//! τ(t) = Σ_k c_k B_k(t / T): a clamped uniform B-spline of degree min(3, K − 1) with K
//! coefficients c_1 … c_K (N m, positive flexes the joint) over the span T (s from the
//! first sample; the swing's duration). At t ≤ 0 the torque is c_1, at t ≥ T it is c_K.
//! All coefficients at 0 is the baseline; the span is not fitted. A diagnosis fits
//! [`PENALISED_COEFFICIENTS`] coefficients by forward simulation like any other
//! effect, started from the least-squares profile of the inverse-dynamics remainder
//! ([`least_squares`]), with a roughness and size penalty on the coefficients
//! ([`penalty_rows`]) whose weight the BIC chooses: a penalised spline (P-spline).

use super::{Effect, EffectParam};
use nalgebra::{DMatrix, DVector, Vector3};
use std::sync::Arc;

/// The fewest and most coefficients a profile has.
pub const MIN_COEFFICIENTS: usize = 3;
pub const MAX_COEFFICIENTS: usize = 8;
/// Coefficients of the penalised profile a diagnosis fits: enough for a burst of tens of
/// milliseconds in a swing of 0.3–0.5 s; the penalty, not the count, sets its smoothness.
pub const PENALISED_COEFFICIENTS: usize = MAX_COEFFICIENTS;
/// Coefficients of a profile given by name (`--add hip_torque_profile`).
pub const DEFAULT_COEFFICIENTS: usize = 5;
/// The span of a profile given by name (s): a typical swing.
pub const DEFAULT_SPAN_S: f64 = 0.4;

/// Which joint a profile drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProfileJoint {
    Hip,
    Knee,
}

impl ProfileJoint {
    pub fn effect_name(self) -> &'static str {
        match self {
            Self::Hip => "hip_torque_profile",
            Self::Knee => "knee_torque_profile",
        }
    }

    /// The joint's index in [`crate::model::walker`] (HIP, KNEE).
    pub fn index(self) -> usize {
        match self {
            Self::Hip => crate::model::walker::HIP,
            Self::Knee => crate::model::walker::KNEE,
        }
    }
}

/// A smooth joint torque over swing time (see the module's text).
#[derive(Debug)]
pub struct TorqueProfile {
    joint: ProfileJoint,
    coefficients: usize,
    params: Vec<EffectParam>,
}

impl TorqueProfile {
    /// A profile of `coefficients` (clamped to [`MIN_COEFFICIENTS`]–[`MAX_COEFFICIENTS`])
    /// over `span_s` seconds.
    pub fn new(joint: ProfileJoint, coefficients: usize, span_s: f64) -> Self {
        let k = coefficients.clamp(MIN_COEFFICIENTS, MAX_COEFFICIENTS);
        let mut params: Vec<EffectParam> = (1..=k)
            .map(|i| {
                EffectParam {
                    name: format!("c{i}"),
                    unit: "N m",
                    lower: -300.0,
                    upper: 300.0,
                    off: 0.0,
                    start: 0.0,
                    scale: 0.5,
                    free: true,
                    plausible: [-300.0, 300.0],
                }
                .plausible(-100.0, 100.0)
            })
            .collect();
        params.push(EffectParam {
            name: "span_s".into(),
            unit: "s",
            lower: 0.05,
            upper: 5.0,
            off: span_s,
            start: span_s,
            scale: 0.01,
            free: false,
            plausible: [0.05, 5.0],
        });
        Self {
            joint,
            coefficients: k,
            params,
        }
    }

    pub fn shared(joint: ProfileJoint, coefficients: usize, span_s: f64) -> Arc<dyn Effect> {
        Arc::new(Self::new(joint, coefficients, span_s))
    }

    /// The profile's torque at `t` (s) for the parameter values `v` (coefficients, span).
    pub fn torque(&self, v: &[f64], t: f64) -> f64 {
        let k = self.coefficients;
        let b = basis(k, t / v[k]);
        b.iter().zip(&v[..k]).map(|(b, c)| b * c).sum()
    }
}

impl Effect for TorqueProfile {
    fn name(&self) -> &str {
        self.joint.effect_name()
    }
    fn description(&self) -> &str {
        match self.joint {
            ProfileJoint::Hip => "a smooth hip torque over swing time (B-spline coefficients)",
            ProfileJoint::Knee => "a smooth knee torque over swing time (B-spline coefficients)",
        }
    }
    fn params(&self) -> &[EffectParam] {
        &self.params
    }
    fn has_torques(&self) -> bool {
        true
    }
    fn torques(&self, v: &[f64], t: f64, _: &Vector3<f64>, _: &Vector3<f64>) -> [f64; 2] {
        let tau = self.torque(v, t);
        match self.joint {
            ProfileJoint::Hip => [tau, 0.0],
            ProfileJoint::Knee => [0.0, tau],
        }
    }
}

/// The K basis functions of the clamped uniform B-spline of degree min(3, K − 1) on
/// [0, 1] at `u` (clamped into [0, 1]); they sum to 1. The NURBS Book's algorithm A2.2.
pub fn basis(k: usize, u: f64) -> Vec<f64> {
    let d = 3.min(k - 1);
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let inner = k - d; // knot intervals
    let knot = |i: usize| (i.saturating_sub(d) as f64 / inner as f64).min(1.0);
    // The interval [knot(span), knot(span + 1)) holding u; u = 1 in the last one.
    let span = (d + ((u * inner as f64).floor() as usize).min(inner - 1)).min(k - 1);
    let mut n = vec![0.0; d + 1];
    let (mut left, mut right) = (vec![0.0; d + 1], vec![0.0; d + 1]);
    n[0] = 1.0;
    for j in 1..=d {
        left[j] = u - knot(span + 1 - j);
        right[j] = knot(span + j) - u;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = n[r] / (right[r + 1] + left[j - r]);
            n[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        n[j] = saved;
    }
    let mut out = vec![0.0; k];
    for (r, v) in n.into_iter().enumerate() {
        out[span - d + r] = v;
    }
    out
}

/// The least-squares coefficients of a `k`-coefficient profile over `span_s` through
/// `torque_nm` at `time_s` (s from the start of the span); None with fewer samples
/// than coefficients.
pub fn least_squares(k: usize, time_s: &[f64], torque_nm: &[f64], span_s: f64) -> Option<Vec<f64>> {
    let n = time_s.len().min(torque_nm.len());
    if n < k {
        return None;
    }
    let rows: Vec<Vec<f64>> = time_s[..n].iter().map(|t| basis(k, t / span_s)).collect();
    let a = DMatrix::from_fn(n, k, |i, j| rows[i][j]);
    let b = DVector::from_column_slice(&torque_nm[..n]);
    let c = a.svd(true, true).solve(&b, 1e-12).ok()?;
    Some(c.iter().copied().collect())
}

/// The penalty of coefficients `c` at `weight` (degrees per N m) as extra residual
/// rows of a least-squares fit: `weight · (c_{k+1} − c_k)` for each neighbouring pair
/// (a first-difference roughness penalty, Eilers & Marx 1996) and `weight · c_k` for
/// each coefficient (a ridge toward the baseline's zero torque). Where the measured
/// angles do not constrain the torque (its first tens of milliseconds trade with the
/// free toe-off velocities, its last fifth has no time left to move the leg) the
/// profile then stays level with its neighbours and small instead of wandering.
pub fn penalty_rows(c: &[f64], weight: f64) -> impl Iterator<Item = f64> + '_ {
    let roughness = c.windows(2).map(move |w| weight * (w[1] - w[0]));
    roughness.chain(c.iter().map(move |v| weight * v))
}

/// How many rows [`penalty_rows`] gives for `k` coefficients.
pub fn penalty_row_count(k: usize) -> usize {
    2 * k - 1
}

/// The Hessian of the penalty's sum of squares over the coefficients, halved:
/// `weight² (DᵀD + I)` with D the first-difference matrix (the `P` of the effective
/// parameter count tr[(JᵀJ + P)⁻¹ JᵀJ]).
pub fn penalty_matrix(k: usize, weight: f64) -> DMatrix<f64> {
    let mut d = DMatrix::zeros(penalty_row_count(k), k);
    for i in 0..k - 1 {
        d[(i, i)] = -weight;
        d[(i, i + 1)] = weight;
    }
    for i in 0..k {
        d[(k - 1 + i, i)] = weight;
    }
    d.transpose() * d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_basis_sums_to_one_and_the_ends_are_the_end_coefficients() {
        for k in MIN_COEFFICIENTS..=MAX_COEFFICIENTS {
            for i in 0..=50 {
                let b = basis(k, i as f64 / 50.0);
                assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12, "K {k}");
                assert!(b.iter().all(|v| *v >= -1e-12));
            }
            assert_eq!(basis(k, 0.0)[0], 1.0);
            assert_eq!(basis(k, 1.0)[k - 1], 1.0);
            assert_eq!(basis(k, 2.0)[k - 1], 1.0);
        }
    }

    #[test]
    fn the_penalty_matrix_is_the_rows_sum_of_squares() {
        let c = [1.0, -2.0, 4.0, 0.5];
        let rows: f64 = penalty_rows(&c, 0.3).map(|r| r * r).sum();
        let v = DVector::from_column_slice(&c);
        let quadratic = (v.transpose() * penalty_matrix(4, 0.3) * &v)[0];
        assert!((rows - quadratic).abs() < 1e-12, "{rows} {quadratic}");
        assert_eq!(penalty_rows(&c, 0.3).count(), penalty_row_count(4));
    }

    #[test]
    fn least_squares_recovers_a_spline_s_own_coefficients() {
        let p = TorqueProfile::new(ProfileJoint::Hip, 5, 0.4);
        let v = [1.0, -2.0, 4.0, 0.5, -1.0, 0.4];
        let t: Vec<f64> = (0..48).map(|i| i as f64 / 120.0).collect();
        let tau: Vec<f64> = t.iter().map(|t| p.torque(&v, *t)).collect();
        let c = least_squares(5, &t, &tau, 0.4).unwrap();
        for (a, b) in c.iter().zip(&v) {
            assert!((a - b).abs() < 1e-9, "{c:?}");
        }
        assert_eq!(least_squares(5, &t[..4], &tau[..4], 0.4), None);
    }
}
