//! From marker trajectories to the model's segment angles.
//!
//! A reader of a marker format (C3D, OpenSim `.trc`) gives [`MarkerTrajectories`]: every
//! marker's lab position per frame, and whether it was seen. The joint centres of each leg
//! come from a [`MarkerMapping`] (markers that stand for the hip, knee and ankle centres),
//! and the segment angles are measured in the plane of progression found from the data
//! ([`Progression`]): its vertical is the lab axis along which the hips lie above the
//! ankles, its forward direction the horizontal direction of the pelvis's travel from the
//! first to the last frame where both hips are seen, or, when the pelvis travels less
//! than [`MIN_PROGRESSION_M`] (a treadmill), the axis along which the ankles swing fore
//! and aft of the hips, forward being the way they move fast (in swing). The lab's own x
//! axis plays no part.

use std::collections::HashSet;

use serde::Serialize;
use thiserror::Error;

use super::trial::LegKinematics;
use crate::model::walker::Leg;

/// Marker positions in the lab, one row per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerTrajectories {
    /// Marker names as the file gives them (a C3D subject prefix `Name:` removed).
    pub labels: Vec<String>,
    /// `positions_m[marker][frame]`: lab coordinates, metres.
    pub positions_m: Vec<Vec<[f64; 3]>>,
    /// `present[marker][frame]`: false where the marker was not seen (a gap).
    pub present: Vec<Vec<bool>>,
}

impl MarkerTrajectories {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.present.first().map_or(0, Vec::len)
    }

    /// The index of a marker by name (exact, then ignoring ASCII case).
    pub fn index(&self, name: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == name).or_else(|| {
            self.labels
                .iter()
                .position(|l| l.eq_ignore_ascii_case(name))
        })
    }

    /// The indices of the named markers, or an error naming every missing one.
    pub fn require(&self, names: &[&str]) -> Result<Vec<usize>, MarkerError> {
        let missing: Vec<String> = names
            .iter()
            .filter(|n| self.index(n).is_none())
            .map(|n| n.to_string())
            .collect();
        if !missing.is_empty() {
            // A label a file repeats (a marker set listed twice) is named once.
            let mut available: Vec<String> = Vec::new();
            for l in &self.labels {
                if !available.contains(l) {
                    available.push(l.clone());
                }
            }
            return Err(MarkerError::MissingMarkers { missing, available });
        }
        Ok(names.iter().filter_map(|n| self.index(n)).collect())
    }

    /// One marker's trajectory, `None` in the frames where it is missing.
    pub fn trajectory(&self, index: usize) -> Vec<Option<[f64; 3]>> {
        self.positions_m[index]
            .iter()
            .zip(&self.present[index])
            .map(|(p, &seen)| seen.then_some(*p))
            .collect()
    }
}

/// Why marker trajectories could not be turned into segment angles.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MarkerError {
    #[error("missing marker{}: {}; the file has: {}", plural(.missing.len()), .missing.join(", "), .available.join(", "))]
    MissingMarkers {
        missing: Vec<String>,
        available: Vec<String>,
    },

    /// A marker file without a mapping whose markers are not Plug-in Gait's.
    #[error(
        "not a Plug-in Gait marker set: missing marker{} {}; the file has: {}. Name the \
         markers at the joint centres with --markers KEY=MARKER,... (keys {}), e.g. \
         --markers left_hip=LGT,left_knee=LKNEE,left_ankle=LMAL,right_hip=RGT,\
         right_knee=RKNEE,right_ankle=RMAL with the file's own names (docs/data.md)",
        plural(.missing.len()),
        .missing.join(", "),
        .available.join(", "),
        MAPPING_KEYS.join(", ")
    )]
    NotPluginGait {
        missing: Vec<String>,
        available: Vec<String>,
    },

    #[error("--markers: '{text}' is not KEY=MARKER")]
    MappingSyntax { text: String },

    #[error("--markers: unknown key '{key}'; the keys are {}", MAPPING_KEYS.join(", "))]
    MappingUnknownKey { key: String },

    #[error("--markers: key '{key}' is given twice")]
    MappingDuplicateKey { key: String },

    #[error("--markers: no marker for {}; give all of {}", .missing.join(", "), REQUIRED_KEYS.join(", "))]
    MappingIncomplete { missing: Vec<String> },

    #[error(
        "no frame in which both hip centres and both ankle centres are seen, so the plane \
         of progression cannot be found"
    )]
    NoCompleteFrame,

    #[error(
        "the pelvis travels only {travel_m:.3} m horizontally over the trial (less than \
         {min_m} m) and the ankles do not swing fore and aft of it, so there is no direction \
         of walking to measure the angles in"
    )]
    NoProgression { travel_m: f64, min_m: f64 },

    #[error(
        "the {what} measures {length_m:.3} m between its joint centres (median over the \
         trial), no human's does: allowed {} to {} m{}",
        .range_m[0], .range_m[1], unit_hint(*.length_m, *.range_m)
    )]
    ImplausibleSegment {
        what: &'static str,
        length_m: f64,
        range_m: [f64; 2],
    },
}

/// What a length outside its range by a factor of 10, 100 or 1000 suggests.
fn unit_hint(length_m: f64, [lo, hi]: [f64; 2]) -> String {
    let fits = |v: f64| (lo..=hi).contains(&v);
    for (factor, said, are) in [(1e3, "m", "mm"), (1e2, "m", "cm"), (10.0, "cm", "mm")] {
        if fits(length_m / factor) {
            return format!(
                "; {factor}x too long: the coordinates look like {are} while the file's units \
                 say {said} (fix the units in the file's header)"
            );
        }
        if fits(length_m * factor) {
            return format!(
                "; {factor}x too short: the coordinates look like {said} while the file's \
                 units say {are} (fix the units in the file's header)"
            );
        }
    }
    "; check the --markers mapping and the file's units".into()
}

/// Lengths a human thigh (hip to knee centre) and shank (knee to ankle centre) can
/// have, m: children to the tallest adults, with room for markers placed off the
/// joint centres (e.g. a hip at the pelvis's front).
pub const SEGMENT_LENGTH_M: [f64; 2] = [0.15, 0.8];
/// Distances a human's two hip centres can be apart, m.
pub const PELVIS_WIDTH_M: [f64; 2] = [0.05, 0.7];

/// The trial's segments (`segments`, from `centres`) checked against the human ranges
/// [`SEGMENT_LENGTH_M`] and [`PELVIS_WIDTH_M`]: a file whose units are wrong (mm
/// labelled m gives a 400 m thigh and reverses the walking direction) is refused
/// instead of giving swings that are stance phases.
pub fn check_segment_lengths(
    centres: &[JointCentres; 2],
    segments: &[Option<LegSegments>; 2],
) -> Result<(), MarkerError> {
    let out_of = |what, length_m: f64, range_m: [f64; 2]| {
        (!(range_m[0]..=range_m[1]).contains(&length_m)).then_some(
            MarkerError::ImplausibleSegment {
                what,
                length_m,
                range_m,
            },
        )
    };
    for (s, [thigh, shank]) in segments
        .iter()
        .zip([["left thigh", "left shank"], ["right thigh", "right shank"]])
    {
        if let Some(s) = s {
            if let Some(e) = out_of(thigh, s.thigh_m, SEGMENT_LENGTH_M)
                .or_else(|| out_of(shank, s.shank_m, SEGMENT_LENGTH_M))
            {
                return Err(e);
            }
        }
    }
    let widths: Vec<f64> = centres[0]
        .hip
        .iter()
        .zip(&centres[1].hip)
        .filter_map(|(l, r)| Some(norm(sub((*l)?, (*r)?))))
        .collect();
    if widths.is_empty() {
        return Ok(());
    }
    match out_of(
        "pelvis (hip centre to hip centre)",
        quantile(widths, 0.5),
        PELVIS_WIDTH_M,
    ) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// The keys of `--markers`, in the order of the help text.
pub const MAPPING_KEYS: [&str; 10] = [
    "left_hip",
    "left_knee",
    "left_ankle",
    "left_heel",
    "left_toe",
    "right_hip",
    "right_knee",
    "right_ankle",
    "right_heel",
    "right_toe",
];

const REQUIRED_KEYS: [&str; 6] = [
    "left_hip",
    "left_knee",
    "left_ankle",
    "right_hip",
    "right_knee",
    "right_ankle",
];

/// The markers (or joint-centre outputs) that stand for one leg's joint centres.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LegMarkers {
    pub hip: String,
    pub knee: String,
    pub ankle: String,
    /// Heel and toe, for the kinematic event detector (optional).
    pub heel: Option<String>,
    pub toe: Option<String>,
}

impl LegMarkers {
    fn new(hip: &str, knee: &str, ankle: &str, heel: Option<&str>, toe: Option<&str>) -> Self {
        Self {
            hip: hip.into(),
            knee: knee.into(),
            ankle: ankle.into(),
            heel: heel.map(Into::into),
            toe: toe.map(Into::into),
        }
    }
}

/// Which markers stand for the joint centres of each leg (indexed by [`Leg`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MarkerMapping {
    pub legs: [LegMarkers; 2],
}

impl MarkerMapping {
    /// Parse `left_hip=GTG,left_knee=CDEG,...` (the six joint keys required, `*_heel` and
    /// `*_toe` optional).
    pub fn parse(text: &str) -> Result<Self, MarkerError> {
        let mut given: Vec<(&str, &str)> = Vec::new();
        for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, marker) = pair
                .split_once('=')
                .map(|(k, m)| (k.trim(), m.trim()))
                .filter(|(k, m)| !k.is_empty() && !m.is_empty())
                .ok_or_else(|| MarkerError::MappingSyntax { text: pair.into() })?;
            if !MAPPING_KEYS.contains(&key) {
                return Err(MarkerError::MappingUnknownKey { key: key.into() });
            }
            if given.iter().any(|(k, _)| *k == key) {
                return Err(MarkerError::MappingDuplicateKey { key: key.into() });
            }
            given.push((key, marker));
        }
        let get = |key: &str| given.iter().find(|(k, _)| *k == key).map(|(_, m)| *m);
        let missing: Vec<String> = REQUIRED_KEYS
            .iter()
            .filter(|k| get(k).is_none())
            .map(|k| k.to_string())
            .collect();
        if !missing.is_empty() {
            return Err(MarkerError::MappingIncomplete { missing });
        }
        let leg = |side: &str| {
            let key = |joint: &str| get(&format!("{side}_{joint}")).unwrap_or_default();
            let optional = |joint: &str| get(&format!("{side}_{joint}"));
            LegMarkers::new(
                key("hip"),
                key("knee"),
                key("ankle"),
                optional("heel"),
                optional("toe"),
            )
        };
        Ok(Self {
            legs: [leg("left"), leg("right")],
        })
    }

    /// Plug-in Gait's own joint-centre outputs: femur proximal (hip), femur origin
    /// (knee) and tibia origin (ankle) of its segment frames, with the heel and toe
    /// markers.
    pub fn plugin_gait_outputs() -> Self {
        Self {
            legs: [
                LegMarkers::new("LFEP", "LFEO", "LTIO", Some("LHEE"), Some("LTOE")),
                LegMarkers::new("RFEP", "RFEO", "RTIO", Some("RHEE"), Some("RTOE")),
            ],
        }
    }

    /// Every marker name the mapping uses.
    pub fn names(&self) -> Vec<&str> {
        let mut names = Vec::new();
        for leg in &self.legs {
            names.extend([leg.hip.as_str(), leg.knee.as_str(), leg.ankle.as_str()]);
            names.extend(leg.heel.as_deref());
            names.extend(leg.toe.as_deref());
        }
        names
    }

    /// Whether every marker the mapping uses is in the file.
    pub fn fits(&self, markers: &MarkerTrajectories) -> bool {
        self.names().iter().all(|n| markers.index(n).is_some())
    }

    /// The joint centres of both legs from the mapped markers.
    pub fn joint_centres(
        &self,
        markers: &MarkerTrajectories,
    ) -> Result<[JointCentres; 2], MarkerError> {
        let mut unique: Vec<&str> = Vec::new();
        let mut seen = HashSet::new();
        for n in self.names() {
            if seen.insert(n) {
                unique.push(n);
            }
        }
        markers.require(&unique)?;
        let traj = |name: &str| markers.trajectory(markers.index(name).expect("required above"));
        let leg = |m: &LegMarkers| JointCentres {
            hip: traj(&m.hip),
            knee: traj(&m.knee),
            ankle: traj(&m.ankle),
            heel: m.heel.as_deref().map(traj),
            toe: m.toe.as_deref().map(traj),
        };
        Ok([leg(&self.legs[0]), leg(&self.legs[1])])
    }
}

/// One leg's joint centres per frame in the lab (m), `None` where they cannot be had.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointCentres {
    pub hip: Vec<Option<[f64; 3]>>,
    pub knee: Vec<Option<[f64; 3]>>,
    pub ankle: Vec<Option<[f64; 3]>>,
    pub heel: Option<Vec<Option<[f64; 3]>>>,
    pub toe: Option<Vec<Option<[f64; 3]>>>,
}

/// The sagittal plane the angles are measured in: unit vectors in lab coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progression {
    /// Horizontal direction of walking.
    pub forward: [f64; 3],
    /// Upwards (against gravity).
    pub up: [f64; 3],
}

/// Shortest horizontal pelvis travel from which a direction of walking is taken, m.
pub const MIN_PROGRESSION_M: f64 = 0.3;

impl Progression {
    /// The plane of progression of a trial from its joint centres (see the module text).
    pub fn from_centres(legs: &[JointCentres; 2]) -> Result<Self, MarkerError> {
        let complete: Vec<usize> = (0..legs[0].hip.len())
            .filter(|&i| {
                legs.iter()
                    .all(|l| l.hip[i].is_some() && l.ankle[i].is_some())
            })
            .collect();
        let (&first, &last) = complete
            .first()
            .zip(complete.last())
            .ok_or(MarkerError::NoCompleteFrame)?;
        // Up: the signed lab axis along which the hips lie farthest above the ankles.
        let mut hip_over_ankle = [0.0; 3];
        for &i in &complete {
            for l in legs {
                let d = sub(l.hip[i].expect("complete"), l.ankle[i].expect("complete"));
                (0..3).for_each(|k| hip_over_ankle[k] += d[k]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| hip_over_ankle[a].abs().total_cmp(&hip_over_ankle[b].abs()))
            .expect("three axes");
        let mut up = [0.0; 3];
        up[axis] = hip_over_ankle[axis].signum();
        let mid_hip = |i: usize| {
            let (l, r) = (
                legs[0].hip[i].expect("complete"),
                legs[1].hip[i].expect("complete"),
            );
            [
                (l[0] + r[0]) / 2.0,
                (l[1] + r[1]) / 2.0,
                (l[2] + r[2]) / 2.0,
            ]
        };
        let horizontal = |v: [f64; 3]| sub(v, scale(up, dot(v, up)));
        let travel = horizontal(sub(mid_hip(last), mid_hip(first)));
        let travel_m = norm(travel);
        if travel_m >= MIN_PROGRESSION_M {
            return Ok(Self {
                forward: scale(travel, 1.0 / travel_m),
                up,
            });
        }
        // On a treadmill (or in a frame moving with the subject) the pelvis stays put:
        // the feet then swing fore and aft of it, along the principal horizontal axis of
        // ankle − mid-hip, and forward is where they move fast (swing), not slowly
        // (stance): the sign of the third moment of their velocity along that axis.
        let [a, b] = [(axis + 1) % 3, (axis + 2) % 3];
        let mut rel: Vec<Vec<[f64; 2]>> = Vec::new();
        let mut cov = [0.0; 3];
        for l in legs {
            let track: Vec<[f64; 2]> = complete
                .iter()
                .map(|&i| {
                    let d = sub(l.ankle[i].expect("complete"), mid_hip(i));
                    [d[a], d[b]]
                })
                .collect();
            let n = track.len() as f64;
            let mean = track
                .iter()
                .fold([0.0, 0.0], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
            for p in &track {
                let (x, y) = (p[0] - mean[0], p[1] - mean[1]);
                cov[0] += x * x;
                cov[1] += x * y;
                cov[2] += y * y;
            }
            rel.push(track);
        }
        let angle = 0.5 * (2.0 * cov[1]).atan2(cov[0] - cov[2]);
        let (dir_a, dir_b) = (angle.cos(), angle.sin());
        let mut third_moment = 0.0;
        for track in &rel {
            for w in track.windows(2) {
                let v = (w[1][0] - w[0][0]) * dir_a + (w[1][1] - w[0][1]) * dir_b;
                third_moment += v * v * v;
            }
        }
        if third_moment == 0.0 {
            return Err(MarkerError::NoProgression {
                travel_m,
                min_m: MIN_PROGRESSION_M,
            });
        }
        let mut forward = [0.0; 3];
        forward[a] = dir_a * third_moment.signum();
        forward[b] = dir_b * third_moment.signum();
        Ok(Self { forward, up })
    }

    /// A lab point in the plane: (forward, up) coordinates, m (lab origin at 0).
    pub fn project(&self, p: [f64; 3]) -> [f64; 2] {
        [dot(p, self.forward), dot(p, self.up)]
    }

    /// The angle of the segment from `proximal` to `distal` from the downward vertical,
    /// counter-clockwise positive seen with the walking direction to the right, rad.
    pub fn segment_angle_rad(&self, proximal: [f64; 3], distal: [f64; 3]) -> f64 {
        let [x, y] = self.project(sub(distal, proximal));
        x.atan2(-y)
    }

    /// A leg's segment angles from its joint centres; frames where a centre is missing
    /// are gaps (`valid` false, angles 0).
    pub fn leg_kinematics(&self, centres: &JointCentres) -> LegKinematics {
        let n = centres.hip.len();
        let mut k = LegKinematics {
            leg_rad: Vec::with_capacity(n),
            thigh_rad: Vec::with_capacity(n),
            shank_rad: Vec::with_capacity(n),
            valid: Vec::with_capacity(n),
            heel_m: centres.heel.as_ref().map(|h| self.project_or_zero(h)),
            toe_m: centres.toe.as_ref().map(|t| self.project_or_zero(t)),
            ankle_m: Some(self.project_or_zero(&centres.ankle)),
            foot_valid: (0..n)
                .map(|i| {
                    let seen = |p: &Option<Vec<Option<[f64; 3]>>>| {
                        p.as_ref().is_none_or(|p| p[i].is_some())
                    };
                    centres.ankle[i].is_some() && seen(&centres.heel) && seen(&centres.toe)
                })
                .collect(),
        };
        for i in 0..n {
            match (centres.hip[i], centres.knee[i], centres.ankle[i]) {
                (Some(hip), Some(knee), Some(ankle)) => {
                    k.leg_rad.push(self.segment_angle_rad(hip, ankle));
                    k.thigh_rad.push(self.segment_angle_rad(hip, knee));
                    k.shank_rad.push(self.segment_angle_rad(knee, ankle));
                    k.valid.push(true);
                }
                _ => {
                    k.leg_rad.push(0.0);
                    k.thigh_rad.push(0.0);
                    k.shank_rad.push(0.0);
                    k.valid.push(false);
                }
            }
        }
        k
    }

    /// Projected points; a missing point becomes the origin (`valid` and `foot_valid`
    /// mark those frames).
    fn project_or_zero(&self, points: &[Option<[f64; 3]>]) -> Vec<[f64; 2]> {
        points
            .iter()
            .map(|p| p.map_or([0.0, 0.0], |p| self.project(p)))
            .collect()
    }
}

impl std::fmt::Display for Progression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x, y, z] = self.forward;
        let [u, v, w] = self.up;
        write!(
            f,
            "plane of progression: forward ({x:.3}, {y:.3}, {z:.3}), up ({u:.0}, {v:.0}, {w:.0}) in the lab"
        )
    }
}

/// One leg's segments as its joint centres measure them (medians over the trial's
/// complete frames), m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LegSegments {
    /// Hip to knee centre.
    pub thigh_m: f64,
    /// Knee to ankle centre.
    pub shank_m: f64,
    /// The ankle centre's height above the lab's floor (its up-coordinate, the lab's
    /// origin taken to be on the floor) at its lowest, the 5th percentile over the trial:
    /// the foot flat on the floor in stance. None when that is not within
    /// [`ANKLE_HEIGHT_M`], so the origin is not on the floor.
    pub ankle_height_m: Option<f64>,
}

/// Plausible ankle-centre heights over the floor, m.
pub const ANKLE_HEIGHT_M: [f64; 2] = [0.02, 0.2];

impl LegSegments {
    /// From one leg's joint centres in a plane whose `up` is known; None without a
    /// single frame with all three centres.
    pub fn from_centres(c: &JointCentres, up: [f64; 3]) -> Option<Self> {
        let (mut thigh, mut shank, mut height) = (Vec::new(), Vec::new(), Vec::new());
        for f in 0..c.hip.len() {
            if let (Some(h), Some(k), Some(a)) = (c.hip[f], c.knee[f], c.ankle[f]) {
                thigh.push(norm(sub(k, h)));
                shank.push(norm(sub(a, k)));
                height.push(dot(a, up));
            }
        }
        if thigh.is_empty() {
            return None;
        }
        let lowest = quantile(height, 0.05);
        Some(Self {
            thigh_m: quantile(thigh, 0.5),
            shank_m: quantile(shank, 0.5),
            ankle_height_m: (ANKLE_HEIGHT_M[0]..=ANKLE_HEIGHT_M[1])
                .contains(&lowest)
                .then_some(lowest),
        })
    }
}

/// The subject's segments, both legs, and the walker they scale to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SubjectSegments {
    /// Indexed by [`Leg`] as `usize` (left 0, right 1).
    pub legs: [LegSegments; 2],
    /// The walker scaled to them; None without both ankle heights.
    pub walker: Option<WalkerLeg>,
}

/// The walker's leg for a subject: its ankle is on the floor, so its shank runs from
/// the knee to the floor (knee to ankle centre plus the ankle's height); both legs
/// averaged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WalkerLeg {
    /// The parameter `L` (hip to floor), m.
    #[serde(rename = "L")]
    pub leg_length_m: f64,
    /// The parameter `L1_frac` (thigh over `L`).
    #[serde(rename = "L1_frac")]
    pub thigh_length_frac: f64,
}

impl SubjectSegments {
    /// Both legs' segments, if both have them.
    pub fn of(legs: [Option<LegSegments>; 2]) -> Option<Self> {
        let [Some(left), Some(right)] = legs else {
            return None;
        };
        let legs = [left, right];
        let walker = (|| {
            let (mut thigh, mut total) = (0.0, 0.0);
            for l in &legs {
                thigh += l.thigh_m;
                total += l.thigh_m + l.shank_m + l.ankle_height_m?;
            }
            Some(WalkerLeg {
                leg_length_m: 0.5 * total,
                thigh_length_frac: thigh / total,
            })
        })();
        Some(Self { legs, walker })
    }
}

impl std::fmt::Display for SubjectSegments {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let leg = |l: &LegSegments| {
            let ankle = l
                .ankle_height_m
                .map_or("not on the lab's floor".into(), |h| format!("{h:.3} m up"));
            format!(
                "thigh {:.3} m, shank {:.3} m, ankle {ankle}",
                l.thigh_m, l.shank_m
            )
        };
        write!(
            f,
            "subject's segments (joint centres): left {}; right {}",
            leg(&self.legs[0]),
            leg(&self.legs[1])
        )?;
        if let Some(w) = self.walker {
            write!(
                f,
                "; the walker scaled to them: --param L={:.3} --param L1_frac={:.3}",
                w.leg_length_m, w.thigh_length_frac
            )?;
        }
        Ok(())
    }
}

/// The `q`-quantile (0..=1, nearest rank) of a non-empty `v`.
pub(crate) fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Both legs' kinematics in the plane of progression found from their joint centres.
pub fn kinematics_from_centres(
    legs: &[JointCentres; 2],
) -> Result<(Progression, [LegKinematics; 2]), MarkerError> {
    let plane = Progression::from_centres(legs)?;
    let left = plane.leg_kinematics(&legs[Leg::Left as usize]);
    let right = plane.leg_kinematics(&legs[Leg::Right as usize]);
    Ok((plane, [left, right]))
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn unit(a: [f64; 3]) -> [f64; 3] {
    scale(a, 1.0 / norm(a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trajectories(names: &[&str]) -> MarkerTrajectories {
        MarkerTrajectories {
            labels: names.iter().map(|s| s.to_string()).collect(),
            positions_m: vec![vec![[0.0; 3]; 2]; names.len()],
            present: vec![vec![true; 2]; names.len()],
        }
    }

    /// A leg walking along +x with z up: thigh 0.42 m, shank 0.38 m, the ankle 0.07 m
    /// up in stance (the first 60 % of frames) and higher in swing, one frame without a
    /// knee.
    fn walking_leg(frames: usize) -> JointCentres {
        let mut c = JointCentres::default();
        for f in 0..frames {
            let t = f as f64 / frames as f64;
            let (s, p) = (0.4 * (6.0 * t).sin(), 0.3 * (6.0 * t).cos() - 0.2);
            let lift = if t < 0.6 { 0.0 } else { 0.1 * (t - 0.6) };
            let hip = [t, 0.1, 0.07 + lift + 0.42 * s.cos() + 0.38 * p.cos()];
            let knee = add(hip, [0.42 * s.sin(), 0.0, -0.42 * s.cos()]);
            let ankle = add(knee, [0.38 * p.sin(), 0.0, -0.38 * p.cos()]);
            c.hip.push(Some(hip));
            c.knee.push((f != 3).then_some(knee));
            c.ankle.push(Some(ankle));
        }
        c
    }

    #[test]
    fn segments_are_the_joint_centres_medians_and_scale_the_walker() {
        let up = [0.0, 0.0, 1.0];
        let leg = walking_leg(200);
        let l = LegSegments::from_centres(&leg, up).unwrap();
        assert!((l.thigh_m - 0.42).abs() < 1e-12, "{l:?}");
        assert!((l.shank_m - 0.38).abs() < 1e-12, "{l:?}");
        assert!((l.ankle_height_m.unwrap() - 0.07).abs() < 1e-12, "{l:?}");
        let s = SubjectSegments::of([Some(l), Some(l)]).unwrap();
        let w = s.walker.unwrap();
        assert!((w.leg_length_m - 0.87).abs() < 1e-12, "{w:?}");
        assert!((w.thigh_length_frac - 0.42 / 0.87).abs() < 1e-12, "{w:?}");
        assert!(
            s.to_string()
                .ends_with("--param L=0.870 --param L1_frac=0.483"),
            "{s}"
        );
        // A lab whose origin is not on the floor gives no ankle height and no walker.
        let mut raised = leg.clone();
        for a in raised.ankle.iter_mut().flatten() {
            a[2] += 1.0;
        }
        let r = LegSegments::from_centres(&raised, up).unwrap();
        assert_eq!(r.ankle_height_m, None);
        assert_eq!(
            SubjectSegments::of([Some(r), Some(l)]).unwrap().walker,
            None
        );
        assert_eq!(SubjectSegments::of([None, Some(l)]), None);
        assert_eq!(
            LegSegments::from_centres(&JointCentres::default(), up),
            None
        );
    }

    #[test]
    fn mapping_parses_and_names_what_is_wrong() {
        let m = MarkerMapping::parse(
            "left_hip=GTG,left_knee=CDEG,left_ankle=MALG,right_hip=GTD,right_knee=CDED,right_ankle=MALD,left_heel=HEEG",
        )
        .unwrap();
        assert_eq!(m.legs[0].hip, "GTG");
        assert_eq!(m.legs[1].ankle, "MALD");
        assert_eq!(m.legs[0].heel.as_deref(), Some("HEEG"));
        assert_eq!(m.legs[1].heel, None);
        assert_eq!(
            MarkerMapping::parse("left_hip=GTG")
                .unwrap_err()
                .to_string(),
            "--markers: no marker for left_knee, left_ankle, right_hip, right_knee, right_ankle; \
             give all of left_hip, left_knee, left_ankle, right_hip, right_knee, right_ankle"
        );
        assert_eq!(
            MarkerMapping::parse("left_elbow=X")
                .unwrap_err()
                .to_string(),
            "--markers: unknown key 'left_elbow'; the keys are left_hip, left_knee, left_ankle, \
             left_heel, left_toe, right_hip, right_knee, right_ankle, right_heel, right_toe"
        );
        assert_eq!(
            MarkerMapping::parse("left_hip").unwrap_err().to_string(),
            "--markers: 'left_hip' is not KEY=MARKER"
        );
        assert_eq!(
            MarkerMapping::parse("left_hip=A,left_hip=B")
                .unwrap_err()
                .to_string(),
            "--markers: key 'left_hip' is given twice"
        );
    }

    #[test]
    fn missing_markers_are_named_with_those_that_exist() {
        let t = trajectories(&["LASI", "RASI"]);
        assert_eq!(
            t.require(&["LASI", "LKNE", "LANK"])
                .unwrap_err()
                .to_string(),
            "missing markers: LKNE, LANK; the file has: LASI, RASI"
        );
        // A file that lists a marker twice has it named once.
        let twice = trajectories(&["LASI", "RKNE", "RKNE"]);
        assert_eq!(
            twice.require(&["LANK"]).unwrap_err().to_string(),
            "missing marker: LANK; the file has: LASI, RKNE"
        );
    }

    #[test]
    fn plane_comes_from_the_walking_direction_not_the_lab_axes() {
        // Walking along the lab's (1, 1, 0)/√2 with z up; the thigh flexed by 20°.
        let f = unit([1.0, 1.0, 0.0]);
        let side = unit([1.0, -1.0, 0.0]);
        let frames = 5;
        let mut legs: [JointCentres; 2] = Default::default();
        for (j, leg) in legs.iter_mut().enumerate() {
            let offset = scale(side, if j == 0 { -0.1 } else { 0.1 });
            for i in 0..frames {
                let hip = add(add(scale(f, 0.3 * i as f64), offset), [0.0, 0.0, 0.9]);
                let a = 20f64.to_radians();
                let knee = add(
                    hip,
                    add(scale(f, 0.45 * a.sin()), [0.0, 0.0, -0.45 * a.cos()]),
                );
                let ankle = add(knee, [0.0, 0.0, -0.45]);
                leg.hip.push(Some(hip));
                leg.knee.push(Some(knee));
                leg.ankle.push(if i == 2 { None } else { Some(ankle) });
            }
        }
        let (plane, k) = kinematics_from_centres(&legs).unwrap();
        assert_eq!(plane.up, [0.0, 0.0, 1.0]);
        assert!((dot(plane.forward, f) - 1.0).abs() < 1e-12);
        assert!((k[0].thigh_rad[0].to_degrees() - 20.0).abs() < 1e-9);
        assert!(k[1].shank_rad[1].abs() < 1e-12);
        assert_eq!(k[0].valid, vec![true, true, false, true, true]);
    }
}
