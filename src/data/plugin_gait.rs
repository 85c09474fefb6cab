//! Plug-in Gait (Vicon's clinical gait model) outputs stored in a C3D file as points.
//!
//! Angles (degrees, one point per joint, the x component sagittal):
//! - `LPelvisAngles` x: pelvic tilt, **anterior tilt positive** (the pelvis rotating
//!   forward, top towards the direction of walking);
//! - `LHipAngles` x: hip flexion positive (thigh forward of the pelvis);
//! - `LKneeAngles` x: knee flexion positive (shank behind the thigh's line);
//! the right side's angles follow the same clinical signs.
//!
//! Seen from the subject's side with the walking direction to the right, anterior tilt
//! turns the pelvis clockwise, hip flexion turns the thigh counter-clockwise relative to
//! the pelvis, knee flexion turns the shank clockwise relative to the thigh. So the
//! model's absolute angles (from the vertical, counter-clockwise positive) are
//!
//! σ (thigh) = hip flexion − pelvic tilt,   φ (shank) = σ − knee flexion.
//!
//! The pelvis's own anatomical reference (ASIS–PSIS line) cancels: hip flexion is the
//! thigh relative to that same pelvis frame. What does not cancel is that Plug-in Gait
//! measures each rotation as a Cardan angle in the segments' anatomical frames, not as a
//! projection onto the plane of progression; with the hip abducted or rotated the two
//! differ by a degree or so.
//!
//! Moments (`LHipMoment`, `LKneeMoment`, `LAnkleMoment`; N mm/kg, `POINT:MOMENT_UNITS`),
//! x component: the sagittal **internal** joint moment in the distal segment's frame,
//! positive for hip extension, knee extension and ankle plantarflexion (Vicon's clinical
//! convention: the late-stance plantarflexor moment peaks near +1.4 N m/kg).

use thiserror::Error;

use super::markers::{
    JointCentres, LegSegments, MarkerError, MarkerTrajectories, add, cross, dot, norm, scale, sub,
    unit,
};
use super::trial::{LegKinematics, ReferenceMoments};

/// Why Plug-in Gait angles could not be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PluginGaitError {
    #[error(
        "no Plug-in Gait angle outputs: missing {}; the file has: {}",
        .missing.join(", "),
        .available.join(", ")
    )]
    MissingAngles {
        missing: Vec<String>,
        available: Vec<String>,
    },
}

const ANGLES: [[&str; 3]; 2] = [
    ["LPelvisAngles", "LHipAngles", "LKneeAngles"],
    ["RPelvisAngles", "RHipAngles", "RKneeAngles"],
];
const MOMENTS: [[&str; 3]; 2] = [
    ["LHipMoment", "LKneeMoment", "LAnkleMoment"],
    ["RHipMoment", "RKneeMoment", "RAnkleMoment"],
];

/// Plug-in Gait's sagittal moment convention, as stored in [`ReferenceMoments`].
pub const MOMENT_CONVENTION: &str = "Plug-in Gait, internal sagittal moments (x component), \
     N m/kg: hip and knee extension positive, ankle plantarflexion positive";

/// Where a file keeps Plug-in Gait's outputs (point indices, per leg).
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    angles: [[Option<usize>; 3]; 2],
    moments: [[Option<usize>; 3]; 2],
}

impl Outputs {
    /// Look the outputs up by their labels.
    pub fn find(points: &MarkerTrajectories) -> Self {
        let look = |names: &[[&str; 3]; 2]| names.map(|leg| leg.map(|n| points.index(n)));
        Self {
            angles: look(&ANGLES),
            moments: look(&MOMENTS),
        }
    }

    /// Whether pelvis, hip and knee angles are there for both legs.
    pub fn has_angles(&self) -> bool {
        self.angles.iter().flatten().all(Option::is_some)
    }

    /// Segment angles of both legs from the angle outputs (points in file units: degrees).
    /// The leg line θ (hip → ankle) is drawn from σ and φ with the thigh and shank
    /// lengths of the joint centres (medians over the trial); a leg without them takes
    /// the walker's default proportions of a unit leg.
    pub fn leg_kinematics(
        &self,
        points: &MarkerTrajectories,
        segments: &[Option<LegSegments>; 2],
    ) -> Result<[LegKinematics; 2], PluginGaitError> {
        if !self.has_angles() {
            let missing = ANGLES
                .iter()
                .flatten()
                .filter(|n| points.index(n).is_none())
                .map(|n| n.to_string())
                .collect();
            return Err(PluginGaitError::MissingAngles {
                missing,
                available: points.labels.clone(),
            });
        }
        Ok([0, 1].map(|leg| {
            let [pelvis, hip, knee] = self.angles[leg].map(|i| i.expect("has_angles"));
            let (thigh_m, shank_m) = segments[leg].map_or_else(
                || {
                    let frac = crate::model::Params::default().thigh_length_frac;
                    (frac, 1.0 - frac)
                },
                |s| (s.thigh_m, s.shank_m),
            );
            let frames = points.frames();
            let mut k = LegKinematics::default();
            for f in 0..frames {
                let valid = [pelvis, hip, knee].iter().all(|&i| points.present[i][f]);
                let x = |i: usize| points.positions_m[i][f][0].to_radians();
                let (thigh, shank) = if valid {
                    let thigh = x(hip) - x(pelvis);
                    (thigh, thigh - x(knee))
                } else {
                    (0.0, 0.0)
                };
                let dx = thigh_m * thigh.sin() + shank_m * shank.sin();
                let dy = -thigh_m * thigh.cos() - shank_m * shank.cos();
                k.leg_rad.push(if valid { dx.atan2(-dy) } else { 0.0 });
                k.thigh_rad.push(thigh);
                k.shank_rad.push(shank);
                k.valid.push(valid);
            }
            k
        }))
    }

    /// The sagittal moments of both legs, N m/kg (None unless all six are there).
    pub fn moments(&self, points: &MarkerTrajectories) -> Option<[ReferenceMoments; 2]> {
        let idx: Vec<usize> = self
            .moments
            .iter()
            .flatten()
            .copied()
            .collect::<Option<_>>()?;
        let series = |i: usize| -> Vec<f64> {
            points.positions_m[i]
                .iter()
                .map(|p| p[0] / 1000.0)
                .collect()
        };
        Some([0, 1].map(|leg| {
            let [hip, knee, ankle] = [idx[3 * leg], idx[3 * leg + 1], idx[3 * leg + 2]];
            ReferenceMoments {
                convention: MOMENT_CONVENTION.into(),
                hip_nm_per_kg: series(hip),
                knee_nm_per_kg: series(knee),
                ankle_nm_per_kg: series(ankle),
                valid: (0..points.frames())
                    .map(|f| [hip, knee, ankle].iter().all(|&i| points.present[i][f]))
                    .collect(),
            }
        }))
    }
}

/// The Plug-in Gait markers the marker-only joint centres need.
pub const PLUGIN_GAIT_MARKERS: [&str; 7] = ["LASI", "RASI", "SACR", "LKNE", "LANK", "RKNE", "RANK"];

/// Joint centres from the Plug-in Gait markers alone, for files without the model's
/// outputs: the hip joint centre by Harrington et al.'s regression (J Biomech 2007,
/// 40:595) from the pelvis markers, the knee and ankle by the lateral markers `LKNE`,
/// `LANK` (in the sagittal projection a lateral marker and its joint centre differ only
/// across the plane). The pelvis frame: origin midway between the ASIS, z towards the
/// right ASIS, x forwards from the sacrum marker (or the PSIS midpoint) made orthogonal
/// to z, y = z × x up; with pelvic width PW (ASIS to ASIS) and depth PD (mid-ASIS to
/// mid-PSIS), in mm, the hip centre is at x = −0.24 PD − 9.9, y = −0.30 PW − 10.9,
/// z = ±(0.33 PW + 7.3).
pub fn marker_joint_centres(
    markers: &MarkerTrajectories,
) -> Result<[JointCentres; 2], MarkerError> {
    let idx = markers.require(&PLUGIN_GAIT_MARKERS)?;
    let [lasi, rasi, sacr, lkne, lank, rkne, rank] =
        [0, 1, 2, 3, 4, 5, 6].map(|k| markers.trajectory(idx[k]));
    let frames = markers.frames();
    let mut legs: [JointCentres; 2] = Default::default();
    for f in 0..frames {
        let hips = match (lasi[f], rasi[f], sacr[f]) {
            (Some(l), Some(r), Some(s)) => Some(harrington_hips(l, r, s)),
            _ => None,
        };
        for (leg, (knee, ankle)) in [(&lkne, &lank), (&rkne, &rank)].into_iter().enumerate() {
            legs[leg].hip.push(hips.map(|h| h[leg]));
            legs[leg].knee.push(knee[f]);
            legs[leg].ankle.push(ankle[f]);
        }
    }
    Ok(legs)
}

/// Left and right hip joint centres (m) from LASI, RASI and the sacrum (m).
fn harrington_hips(lasi: [f64; 3], rasi: [f64; 3], sacr: [f64; 3]) -> [[f64; 3]; 2] {
    let origin = scale(add(lasi, rasi), 0.5);
    let z = unit(sub(rasi, lasi));
    let back = sub(origin, sacr);
    let x = unit(sub(back, scale(z, dot(back, z))));
    let y = cross(z, x);
    let pw_mm = norm(sub(rasi, lasi)) * 1e3;
    let pd_mm = norm(back) * 1e3;
    let along_x = (-0.24 * pd_mm - 9.9) * 1e-3;
    let along_y = (-0.30 * pw_mm - 10.9) * 1e-3;
    let along_z = (0.33 * pw_mm + 7.3) * 1e-3;
    let centre = add(origin, add(scale(x, along_x), scale(y, along_y)));
    [
        sub(centre, scale(z, along_z)),
        add(centre, scale(z, along_z)),
    ]
}
