//! The torque the data ask for: a smooth joint torque as a function of swing time,
//! `hip_torque_profile` and `knee_torque_profile`.
//!
//! τ(t) = Σ_k c_k B_k(t / T): a clamped cubic B-spline (degree min(3, K − 1)) with K
//! coefficients c_1 … c_K (N m, positive flexes the joint) over the span T (s from the
//! first sample; the swing's duration). At t ≤ 0 the torque is c_1, at t ≥ T it is c_K.
//! All coefficients at 0 is the baseline; the span and the knots are not fitted. A
//! profile given by name has uniform knots. A diagnosis fits [`PENALISED_COEFFICIENTS`]
//! coefficients on knots at equal steps of the joint's measured travel
//! ([`TorqueProfile::by_travel`]) by forward simulation like any other effect, started
//! from the penalised least-squares profile of the inverse-dynamics remainder
//! ([`TorqueProfile::start_through`]), with a roughness and size penalty on the
//! coefficients ([`penalty_rows`]) whose weight the BIC chooses: a penalised spline
//! (P-spline).

use super::{Effect, EffectParam};
use crate::cycle::anatomy::Joint;
use nalgebra::{DMatrix, DVector, Vector3};
use std::sync::Arc;

/// The fewest and most coefficients a profile has.
pub const MIN_COEFFICIENTS: usize = 3;
pub const MAX_COEFFICIENTS: usize = 10;
/// Coefficients of the penalised profile a diagnosis fits: enough for a burst of tens of
/// milliseconds in a swing of 0.3–0.5 s; the penalty, not the count, sets its smoothness.
/// (With travel knots, 8 followed the hidden hip burst of the synthetic tests less
/// closely: over seeds 1–8 the median correlation fell from 0.97 to 0.94.)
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

    /// The anatomical joint it drives (whose flexion it flexes).
    pub fn joint(self) -> Joint {
        match self {
            Self::Hip => Joint::Hip,
            Self::Knee => Joint::Knee,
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
    /// The interior knots as fractions of the span, strictly increasing inside (0, 1):
    /// K − degree − 1 of them.
    knots: Vec<f64>,
    params: Vec<EffectParam>,
}

/// The degree of a profile of `k` coefficients.
fn degree(k: usize) -> usize {
    3.min(k - 1)
}

/// How many knot intervals a profile of `k` coefficients has.
fn intervals(k: usize) -> usize {
    k - degree(k)
}

impl TorqueProfile {
    /// A profile of `coefficients` (clamped to [`MIN_COEFFICIENTS`]–[`MAX_COEFFICIENTS`])
    /// over `span_s` seconds, its knots uniform in time.
    pub fn new(joint: ProfileJoint, coefficients: usize, span_s: f64) -> Self {
        let k = coefficients.clamp(MIN_COEFFICIENTS, MAX_COEFFICIENTS);
        let n = intervals(k);
        Self::with_knots(
            joint,
            k,
            span_s,
            (1..n).map(|i| i as f64 / n as f64).collect(),
        )
    }

    /// A profile whose knots divide the joint's travel over the span, ∫|δ̇| dt, into
    /// equal steps, from the joint's angular rate `rate_rad_s` at `time_s` (s from the
    /// start of the span; trapezoids). The knots crowd where the joint moves fast,
    /// where a torque that depends on the joint's angle or rate (a spring, a damper, a
    /// muscle) changes fastest; the penalty on neighbouring coefficients then asks for
    /// a torque smooth per degree of motion rather than per second. Uniform knots when
    /// the joint does not move.
    pub fn by_travel(
        joint: ProfileJoint,
        coefficients: usize,
        span_s: f64,
        time_s: &[f64],
        rate_rad_s: &[f64],
    ) -> Self {
        let uniform = Self::new(joint, coefficients, span_s);
        // (fraction of the span, travel so far) at each sample time within the span.
        let mut at = vec![(0.0, 0.0)];
        for (t, r) in time_s.windows(2).zip(rate_rad_s.windows(2)) {
            if t[0] >= span_s {
                break;
            }
            let end = t[1].min(span_s);
            let travel = at[at.len() - 1].1 + 0.5 * (r[0].abs() + r[1].abs()) * (end - t[0]);
            at.push((end / span_s, travel));
        }
        let total = at[at.len() - 1].1;
        if !(total > 0.0 && total.is_finite()) {
            return uniform;
        }
        let n = intervals(uniform.coefficients);
        let knots: Vec<f64> = (1..n)
            .map(|i| {
                let step = total * i as f64 / n as f64;
                let j = at
                    .iter()
                    .position(|(_, v)| *v >= step)
                    .unwrap_or(at.len() - 1);
                let ((u0, v0), (u1, v1)) = (at[j - 1], at[j]);
                u0 + (u1 - u0) * (step - v0) / (v1 - v0)
            })
            .collect();
        let increasing = knots.windows(2).all(|w| w[0] < w[1]);
        if increasing && knots.iter().all(|u| *u > 0.0 && *u < 1.0) {
            Self::with_knots(joint, uniform.coefficients, span_s, knots)
        } else {
            uniform
        }
    }

    fn with_knots(joint: ProfileJoint, k: usize, span_s: f64, knots: Vec<f64>) -> Self {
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
            knots,
            params,
        }
    }

    pub fn shared(joint: ProfileJoint, coefficients: usize, span_s: f64) -> Arc<dyn Effect> {
        Arc::new(Self::new(joint, coefficients, span_s))
    }

    /// The profile's torque at `t` (s) for the parameter values `v` (coefficients, span).
    pub fn torque(&self, v: &[f64], t: f64) -> f64 {
        let k = self.coefficients;
        let b = basis(k, &self.knots, t / v[k]);
        b.iter().zip(&v[..k]).map(|(b, c)| b * c).sum()
    }

    /// The interior knots as fractions of the span.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The span the profile was made with (s).
    pub fn span_s(&self) -> f64 {
        self.params[self.coefficients].off
    }

    /// The coefficients of the profile over its span through `torque_nm` at `time_s` (s
    /// from the start of the span), penalised as [`penalty_rows`] at a weight of 1 (a
    /// difference between neighbours or a coefficient of 1 N m costs as much as 1 N m
    /// of misfit at one sample): defined for any number of samples, the baseline's
    /// zeros for none.
    pub fn start_through(&self, time_s: &[f64], torque_nm: &[f64]) -> Vec<f64> {
        let (k, span_s) = (self.coefficients, self.span_s());
        let mut normal = penalty_matrix(k, 1.0);
        let mut rhs = DVector::zeros(k);
        for (t, tau) in time_s.iter().zip(torque_nm) {
            let b = DVector::from_vec(basis(k, &self.knots, t / span_s));
            normal += &b * b.transpose();
            rhs += &b * *tau;
        }
        // The penalty's ridge makes the normal matrix positive definite.
        normal
            .cholesky()
            .map_or_else(|| vec![0.0; k], |c| c.solve(&rhs).iter().copied().collect())
    }
}

impl Effect for TorqueProfile {
    fn class(&self) -> super::EffectClass {
        super::EffectClass::Active
    }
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

/// The K basis functions of the clamped B-spline of degree min(3, K − 1) on [0, 1]
/// with the interior knots `knots` (strictly increasing inside (0, 1), K − degree − 1 of
/// them) at `u` (clamped into [0, 1]); they sum to 1. The NURBS Book's algorithm A2.2.
pub fn basis(k: usize, knots: &[f64], u: f64) -> Vec<f64> {
    let d = degree(k);
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    // The clamped knot vector: d + 1 zeros, the interior knots, d + 1 ones.
    let knot = |i: usize| match i {
        i if i <= d => 0.0,
        i if i - d <= knots.len() => knots[i - d - 1],
        _ => 1.0,
    };
    // The interval [knot(span), knot(span + 1)) holding u; u = 1 in the last one.
    let span = d + knots.iter().filter(|v| **v <= u).count();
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

    fn uniform(k: usize) -> Vec<f64> {
        TorqueProfile::new(ProfileJoint::Hip, k, 1.0)
            .knots()
            .to_vec()
    }

    #[test]
    fn the_basis_sums_to_one_and_the_ends_are_the_end_coefficients() {
        for k in MIN_COEFFICIENTS..=MAX_COEFFICIENTS {
            let crowded: Vec<f64> = uniform(k).iter().map(|u| u.sqrt()).collect();
            for knots in [uniform(k), crowded] {
                for i in 0..=50 {
                    let b = basis(k, &knots, i as f64 / 50.0);
                    assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12, "K {k}");
                    assert!(b.iter().all(|v| *v >= -1e-12));
                }
                assert!((basis(k, &knots, 0.0)[0] - 1.0).abs() < 1e-12);
                assert!((basis(k, &knots, 1.0)[k - 1] - 1.0).abs() < 1e-12);
                assert!((basis(k, &knots, 2.0)[k - 1] - 1.0).abs() < 1e-12);
            }
        }
    }

    /// The Cox–de Boor recursion on the clamped knot vector (the textbook definition,
    /// independent of A2.2), for u < 1.
    fn cox_de_boor(knots: &[f64], i: usize, d: usize, u: f64) -> f64 {
        if d == 0 {
            return f64::from(u8::from(knots[i] <= u && u < knots[i + 1]));
        }
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        ratio(u - knots[i], knots[i + d] - knots[i]) * cox_de_boor(knots, i, d - 1, u)
            + ratio(knots[i + d + 1] - u, knots[i + d + 1] - knots[i + 1])
                * cox_de_boor(knots, i + 1, d - 1, u)
    }

    #[test]
    fn the_basis_is_the_cox_de_boor_recursion() {
        for k in MIN_COEFFICIENTS..=MAX_COEFFICIENTS {
            let d = degree(k);
            let crowded: Vec<f64> = uniform(k).iter().map(|u| u.sqrt()).collect();
            for interior in [uniform(k), crowded] {
                let mut knots = vec![0.0; d + 1];
                knots.extend(&interior);
                knots.extend(vec![1.0; d + 1]);
                for i in 0..50 {
                    let u = i as f64 / 50.0;
                    let b = basis(k, &interior, u);
                    for (j, v) in b.iter().enumerate() {
                        let expected = cox_de_boor(&knots, j, d, u);
                        assert!(
                            (v - expected).abs() < 1e-12,
                            "K {k} u {u} B{j}: {v} {expected}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn travel_knots_crowd_where_the_joint_moves_fast() {
        let t: Vec<f64> = (0..=40).map(|i| i as f64 / 100.0).collect();
        let steady = TorqueProfile::by_travel(ProfileJoint::Knee, 8, 0.4, &t, &[2.0; 41]);
        for (a, b) in steady.knots().iter().zip(uniform(8)) {
            assert!((a - b).abs() < 1e-12, "{:?}", steady.knots());
        }
        // Still for the first half, 3 rad/s after: every knot in the second half, evenly.
        let rate: Vec<f64> = t
            .iter()
            .map(|t| if *t <= 0.2 { 0.0 } else { -3.0 })
            .collect();
        let late = TorqueProfile::by_travel(ProfileJoint::Knee, 8, 0.4, &t, &rate);
        let expected = [0.6, 0.7, 0.8, 0.9];
        for (a, b) in late.knots().iter().zip(expected) {
            assert!((a - b).abs() < 0.02, "{:?}", late.knots());
        }
        // A joint that does not move: uniform knots.
        let still = TorqueProfile::by_travel(ProfileJoint::Knee, 8, 0.4, &t, &[0.0; 41]);
        assert_eq!(still.knots(), uniform(8));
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
    fn the_start_follows_a_smooth_torque_and_is_the_baseline_without_samples() {
        let p = TorqueProfile::new(ProfileJoint::Hip, 6, 0.4);
        let v = [1.0, 2.0, 3.0, 3.0, 2.0, 1.0, 0.4];
        let t: Vec<f64> = (0..48).map(|i| i as f64 / 120.0).collect();
        let tau: Vec<f64> = t.iter().map(|t| p.torque(&v, *t)).collect();
        let c = p.start_through(&t, &tau);
        for (a, b) in c.iter().zip(&v) {
            // The penalty shrinks: 48 samples against a penalty of weight 1.
            assert!((a - b).abs() < 0.25 * b, "{c:?}");
        }
        assert_eq!(p.start_through(&[], &[]), vec![0.0; 6]);
    }
}
