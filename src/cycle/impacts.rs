//! Impact maps: knee-lock and heel-strike, physically consistent by default and the
//! thesis's laws as an option.
//!
//! Physical law (perfectly plastic, impulsive constraint J q̇⁺ = 0):
//! M (q̇⁺ − q̇⁻) = Jᵀ Λ, so q̇⁺ = q̇⁻ − M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ J q̇⁻.

use super::error::UnknownChoice;
use crate::model::Walker;
use crate::model::chain::Chain;
use crate::model::walker::lift_base;
use nalgebra::{DMatrix, DVector, SVector, Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Which impact laws to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImpactLaw {
    /// Generalised-momentum balance with the impulsive constraint (default).
    Physical,
    /// Thesis 6.2 (total linear momentum conserved) and 6.3 (Euclidean projection).
    Thesis,
}

impl ImpactLaw {
    pub fn parse(s: &str) -> Result<Self, UnknownChoice> {
        match s {
            "physical" => Ok(Self::Physical),
            "thesis" => Ok(Self::Thesis),
            _ => Err(UnknownChoice::new(
                "impact law",
                s,
                "'physical' or 'thesis'",
            )),
        }
    }
}

/// Result of a plastic impact: post-impact velocities and the impulses Λ (one per
/// constraint row: N s for translations, N m s for angles).
#[derive(Debug, Clone, PartialEq)]
pub struct Impact<const N: usize> {
    pub qd_after: SVector<f64, N>,
    pub impulse: Vec<f64>,
}

/// Plastic impact of `chain` at q with constraint rows `j` (k × N).
pub fn plastic_impact<const N: usize>(
    chain: &Chain<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    j: &DMatrix<f64>,
) -> Option<Impact<N>> {
    let m = DMatrix::from_column_slice(N, N, chain.mass_matrix(q).as_slice());
    let chol = m.cholesky()?;
    let minv_jt = chol.solve(&j.transpose());
    let a = j * &minv_jt;
    let v = DVector::from_column_slice(qd.as_slice());
    let impulse = a.lu().solve(&(-(j * &v)))?;
    let dq = &minv_jt * &impulse;
    Some(Impact {
        qd_after: qd + SVector::<f64, N>::from_column_slice(dq.as_slice()),
        impulse: impulse.iter().copied().collect(),
    })
}

/// Knee-lock: σ̇⁺ = φ̇⁺, stance ankle pinned.
pub fn knee_lock(
    law: ImpactLaw,
    walker: &Walker,
    q: &Vector3<f64>,
    qd: &Vector3<f64>,
) -> Option<Impact<3>> {
    match law {
        ImpactLaw::Physical => {
            let j = DMatrix::from_row_slice(1, 3, &[0.0, 1.0, -1.0]);
            plastic_impact(&walker.chain, q, qd, &j)
        }
        ImpactLaw::Thesis => knee_lock_thesis(walker, q, qd),
    }
}

/// Thesis 6.2: the x and y components of total linear momentum are kept, with σ̇* = φ̇*.
/// (Physically questionable: the pinned stance ankle can take an impulse.) With
/// P = A q̇ the chain's momentum Jacobian and q̇* = T r (r = (θ̇*, σ̇*)), solve A T r = A q̇.
fn knee_lock_thesis(walker: &Walker, q: &Vector3<f64>, qd: &Vector3<f64>) -> Option<Impact<3>> {
    let kinds = &walker.chain.kinds;
    let mut a = nalgebra::Matrix2x3::<f64>::zeros();
    for b in &walker.chain.bodies {
        a += b.mass_kg * b.point.jacobian(kinds, q);
    }
    let t = nalgebra::Matrix3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 1.0);
    let r = (a * t).lu().solve(&(a * qd))?;
    Some(Impact {
        qd_after: Vector3::new(r[0], r[1], r[1]),
        impulse: Vec::new(),
    })
}

/// The heel-strike map for the leg swap: swing coordinates just before the strike
/// (knee locked) to double-support coordinates (θ*, σ*, φ*) = (σ, θ, θ), with the
/// new stance ankle (the old heel) at the origin.
#[derive(Debug, Clone, PartialEq)]
pub struct HeelStrike {
    pub q_after: Vector3<f64>,
    /// Velocities in the new coordinates just before the impact (roles swapped).
    pub qd_relabelled: Vector3<f64>,
    pub qd_after: Vector3<f64>,
    /// Velocity of the striking heel before the impact (m/s).
    pub heel_velocity: Vector2<f64>,
    /// Trailing toe relative to the new stance ankle (m).
    pub toe: Vector2<f64>,
    /// Kinetic energy just before the impact with the roles swapped, including the
    /// motion of the striking heel (J).
    pub kinetic_relabelled_j: f64,
    /// Physical law: heel impulse (x, y, N s) and foot compression impulse (N s).
    pub impulse: Vec<f64>,
}

/// The state just before a heel strike with the legs' roles swapped, shared by the
/// active and the passive maps.
struct Relabelled {
    /// Velocity of the striking heel (m/s).
    heel_velocity: Vector2<f64>,
    /// (θ*, σ*, φ*) = (σ, θ, θ): the new stance leg is the old swing leg.
    q_after: Vector3<f64>,
    qd_relabelled: Vector3<f64>,
    /// The old stance ankle (now the trailing ankle) with its foot flat: toe d ahead (m).
    toe: Vector2<f64>,
    /// The chain with a free base at the striking heel, and its state
    /// (x_b, y_b, θ*, σ*, φ*) with the base at the origin moving with the heel.
    chain: Chain<5>,
    qe: SVector<f64, 5>,
    qde: SVector<f64, 5>,
    /// Kinetic energy of that floating chain (J).
    kinetic_relabelled_j: f64,
}

impl Relabelled {
    /// The impact's outcome: these velocities after it, with this impulse.
    fn strike(self, qd_after: Vector3<f64>, impulse: Vec<f64>) -> HeelStrike {
        HeelStrike {
            q_after: self.q_after,
            qd_relabelled: self.qd_relabelled,
            qd_after,
            heel_velocity: self.heel_velocity,
            toe: self.toe,
            kinetic_relabelled_j: self.kinetic_relabelled_j,
            impulse,
        }
    }
}

fn relabel(walker: &Walker, q: &Vector3<f64>, qd: &Vector3<f64>) -> Relabelled {
    let kinds = &walker.chain.kinds;
    let heel = walker.ankle.position(kinds, q);
    let heel_velocity = walker.ankle.velocity(kinds, q, qd);
    let q_after = Vector3::new(q[1], q[0], q[0]);
    let qd_relabelled = Vector3::new(qd[1], qd[0], qd[0]);
    let toe = -heel + Vector2::new(walker.foot_length_m, 0.0);
    let base = |q3: &Vector3<f64>, v: Vector2<f64>| {
        SVector::<f64, 5>::from([v.x, v.y, q3[0], q3[1], q3[2]])
    };
    let chain = walker.floating_chain();
    let qe = base(&q_after, Vector2::zeros());
    let qde = base(&qd_relabelled, heel_velocity);
    let kinetic_relabelled_j = chain.kinetic_energy(&qe, &qde);
    Relabelled {
        heel_velocity,
        q_after,
        qd_relabelled,
        toe,
        chain,
        qe,
        qde,
        kinetic_relabelled_j,
    }
}

/// Heel strike of the locked swing leg at (q, q̇) (swing coordinates, φ = σ).
pub fn heel_strike(
    law: ImpactLaw,
    walker: &Walker,
    q: &Vector3<f64>,
    qd: &Vector3<f64>,
) -> Option<HeelStrike> {
    let r = relabel(walker, q, qd);
    let (chain, qe, qde) = (&r.chain, &r.qe, &r.qde);
    let kinds = &walker.chain.kinds;
    match law {
        ImpactLaw::Physical => {
            let ankle = lift_base(&walker.ankle);
            let arm = ankle.position(&chain.kinds, qe) - r.toe;
            let foot_row =
                ankle.jacobian(&chain.kinds, qe).transpose() * arm / walker.foot_length_m;
            let mut rows = vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
            rows.extend(foot_row.iter());
            let j3 = DMatrix::from_row_slice(3, 5, &rows);
            let imp = plastic_impact(chain, qe, qde, &j3)?;
            let qd_after = Vector3::new(imp.qd_after[2], imp.qd_after[3], imp.qd_after[4]);
            Some(r.strike(qd_after, imp.impulse))
        }
        ImpactLaw::Thesis => {
            // Thesis 6.3: V = (θ̇*, σ̇*, φ̇*, α̇*) projected (Euclidean) onto the subspace
            // orthogonal to the two toe-velocity constraint vectors, at α* = 0.
            let ja = walker.ankle.jacobian(kinds, &r.q_after);
            let d = walker.foot_length_m;
            let v1 = Vector4::new(ja[(0, 0)], ja[(0, 1)], ja[(0, 2)], 0.0);
            let v2 = Vector4::new(ja[(1, 0)], ja[(1, 1)], ja[(1, 2)], -d);
            let u1 = v1.normalize();
            let u2 = (v2 - v2.dot(&u1) * u1).normalize();
            let qdr = &r.qd_relabelled;
            let v = Vector4::new(qdr[0], qdr[1], qdr[2], 0.0);
            let vp = v - v.dot(&u1) * u1 - v.dot(&u2) * u2;
            Some(r.strike(Vector3::new(vp[0], vp[1], vp[2]), Vec::new()))
        }
    }
}

// --- passive walking: heel strike without double support ---

/// Passive heel strike: the swing heel becomes the new stance ankle and is pinned,
/// the trailing leg leaves the floor at the impact (no impulse on it: there is no
/// double support) and moves rigidly through the impact, its knee locked as it was
/// in stance, so the new swing leg starts with σ̇* = φ̇* (the shank moving with the
/// thigh). Physical (plastic) law: `M (q̇⁺ − q̇⁻) = Jᵀ Λ`, `J q̇⁺ = 0`, on the floating
/// chain reduced to (x_b, y_b, θ*, σ* = φ*). The reduction is exact for the rigid
/// trailing leg, and it also holds when the three-angle mass matrix is singular
/// (a straight leg whose only body is a point foot). It conserves the angular
/// momentum of the whole walker about the striking heel and that of the trailing
/// leg about the hip. `toe` is where the trailing toe would be (unused in passive
/// mode); `impulse` holds the heel's (x, y) impulse (N s).
pub fn heel_strike_passive(
    walker: &Walker,
    q: &Vector3<f64>,
    qd: &Vector3<f64>,
) -> Option<HeelStrike> {
    use nalgebra::{Matrix4, SMatrix};
    let r = relabel(walker, q, qd);
    let (chain, qe, qde) = (&r.chain, &r.qe, &r.qde);
    #[rustfmt::skip]
    let t = SMatrix::<f64, 5, 4>::from_row_slice(&[
        1.0, 0.0, 0.0, 0.0,
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 0.0, 1.0,
    ]);
    let m4: Matrix4<f64> = t.transpose() * chain.mass_matrix(qe) * t;
    let r_before = nalgebra::Vector4::new(qde[0], qde[1], qde[2], qde[3]);
    // The heel's impulse acts on (x_b, y_b) only, so the momenta conjugate to θ* and
    // σ* = φ* are conserved, and J q̇⁺ = 0 pins the heel: with r⁺ = (0, 0, ω),
    // M_ωω ω = (M r⁻)_ω. This 2×2 solve stays well conditioned when a foot's mass is
    // tiny (M⁻¹ of the floating chain would carry 1/m). Then Λ = (M (r⁺ − r⁻))_(x,y).
    let p = m4 * r_before;
    let (a, b, d) = (m4[(2, 2)], m4[(2, 3)], m4[(3, 3)]);
    let det = a * d - b * b;
    if !(det > 0.0 && det.is_finite()) {
        return None;
    }
    let w0 = (d * p[2] - b * p[3]) / det;
    let w1 = (a * p[3] - b * p[2]) / det;
    let r_after = nalgebra::Vector4::new(0.0, 0.0, w0, w1);
    let dp = m4 * (r_after - r_before);
    let lambda = nalgebra::Vector2::new(dp[0], dp[1]);
    if !r_after.iter().all(|v| v.is_finite()) {
        return None;
    }
    let qd_after = Vector3::new(r_after[2], r_after[3], r_after[3]);
    Some(r.strike(qd_after, vec![lambda[0], lambda[1]]))
}
