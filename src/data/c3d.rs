//! C3D files (the binary standard of Vicon, Qualisys, Motion Analysis, ...) into a
//! [`Trial`], through the c3dio crate.
//!
//! - POINT: labels, rate, scale (c3dio applies it to integer files), units (`mm`, `cm`,
//!   `m`). A sample with a negative residual (the C3D "invalid" flag, −1 × |scale|) or
//!   all three coordinates exactly zero is a gap.
//! - EVENT: labels, contexts and times ([`super::c3d_events`]); `Foot Strike` / `Foot Off`
//!   with a `Left` / `Right` context become [`GaitEvent`]s, other events are noted.
//! - FORCE_PLATFORM / ANALOG: type 2 and 4 plates (Fx, Fy, Fz, Mx, My, Mz channels), with
//!   the analog offset, channel scale and general scale applied by c3dio; see
//!   [`force_plate`] for the plate frame and the centre of pressure.
//! - ANALOG channels no force plate uses (EMG): [`super::c3d_analog`].
//! - Plug-in Gait outputs stored as points: the joint centres `LFEP`/`LFEO`/`LTIO`, the
//!   angles (`LPelvisAngles`, `LHipAngles`, `LKneeAngles`) and moments (`LHipMoment`, ...);
//!   see [`super::plugin_gait`].
//!
//! Frame `k` of the file (1-based, `POINT` first frame `f0`) is at time `(k − 1) / rate`,
//! the clock Vicon's event times use.

use std::path::Path;

use c3dio::{C3d, ForcePlatformType};
use thiserror::Error;

use super::c3d_events::{read_event_parameters, read_float_parameter};
use super::markers::{
    LegSegments, MarkerError, MarkerMapping, MarkerTrajectories, Progression, SubjectSegments, add,
    cross, dot, norm, scale, sub, unit,
};
use super::plausibility::{MAX_FILE_BYTES, read_at_most};
use super::plugin_gait::{self, PluginGaitError};
use super::trial::{
    AngleSource, FileBodyMass, ForcePlate, GaitEvent, GaitEventKind, Trial, TrialFormat,
};
use crate::model::walker::Leg;

/// How a marker file becomes segment angles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MarkerOptions {
    /// Markers that stand for the joint centres; None: the format's default.
    pub mapping: Option<MarkerMapping>,
    /// Which route gives the angles of a C3D file.
    pub angles: AngleRoute,
    /// Compute the joint centres from the Plug-in Gait markers even when the file has
    /// the model's joint-centre outputs (no effect with a mapping).
    pub ignore_model_centres: bool,
}

/// Where the segment angles of a C3D file come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleRoute {
    /// Plug-in Gait's angle outputs when the file has them (and no mapping is given),
    /// else joint centres from markers.
    #[default]
    Auto,
    /// Joint centres from markers, even when the file has Plug-in Gait angles.
    Markers,
    /// Plug-in Gait's angle outputs (an error if the file has none).
    PluginGaitAngles,
}

/// Why a C3D file was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum C3dError {
    #[error("{path}: cannot read the file: {message}")]
    Io { path: String, message: String },

    #[error("{path}: not a C3D file: byte 2 of the header is {found:#04x}, a C3D file has 0x50")]
    NotC3d { path: String, found: u8 },

    #[error("{path}: malformed C3D file: {record}")]
    Malformed { path: String, record: String },

    #[error("{path}: parameter {parameter}: {why}")]
    Parameter {
        path: String,
        parameter: &'static str,
        why: String,
    },

    #[error("{path}: {source}")]
    Markers { path: String, source: MarkerError },

    #[error("{path}: {source}")]
    PluginGait {
        path: String,
        source: PluginGaitError,
    },
}

/// Read a C3D file into a [`Trial`].
pub fn read_c3d(path: &Path, options: &MarkerOptions) -> Result<Trial, C3dError> {
    let (c3d, bytes, label) = load(path)?;
    build_trial(&c3d, &bytes, label, options)
}

/// A C3D file's POINT entries (markers and model outputs) in file units, with the
/// point rate (Hz) and unit text (`POINT:UNITS`).
pub fn read_c3d_points(path: &Path) -> Result<(f64, String, MarkerTrajectories), C3dError> {
    let (c3d, _, _) = load(path)?;
    Ok((
        c3d.points.frame_rate as f64,
        point_units(&c3d),
        points(&c3d),
    ))
}

/// `POINT:UNITS` as text ("mm", "cm", "m"), padding trimmed.
fn point_units(c3d: &C3d) -> String {
    c3d.points
        .units
        .iter()
        .collect::<String>()
        .trim()
        .to_string()
}

fn load(path: &Path) -> Result<(C3d, Vec<u8>, String), C3dError> {
    let label = path.display().to_string();
    let bytes = read_at_most(path, MAX_FILE_BYTES).map_err(|e| C3dError::Io {
        path: label.clone(),
        message: e.to_string(),
    })?;
    match bytes.get(1) {
        Some(0x50) => {}
        found => {
            return Err(C3dError::NotC3d {
                path: label,
                found: found.copied().unwrap_or(0),
            });
        }
    }
    // c3dio indexes and unwraps on the header's block numbers; a damaged file must be an
    // error, not a crash of the caller. (Its `from_bytes` refuses Vicon files that
    // `load_path` reads, so the file is read from disk.)
    // Caught without the panic hook printing c3dio's message: the error below says it.
    let parsed = crate::boundary::catch_quietly(|| C3d::load_path(path.to_path_buf()));
    match parsed {
        Ok(Ok(c3d)) => Ok((c3d, bytes, label)),
        Ok(Err(e)) => Err(C3dError::Malformed {
            path: label,
            record: format!("{e:?}"),
        }),
        Err(_) => Err(C3dError::Malformed {
            path: label,
            record: "the header's block numbers or sizes do not fit the file".into(),
        }),
    }
}

fn build_trial(
    c3d: &C3d,
    bytes: &[u8],
    path: String,
    options: &MarkerOptions,
) -> Result<Trial, C3dError> {
    let rate_hz = c3d.points.frame_rate as f64;
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(C3dError::Parameter {
            path,
            parameter: "POINT:RATE",
            why: format!("{rate_hz} Hz is not a sample rate"),
        });
    }
    let frames = c3d.points.rows();
    if frames < 2 {
        return Err(C3dError::Parameter {
            path,
            parameter: "POINT:FRAMES",
            why: format!("{frames} frames; a trial needs at least 2"),
        });
    }
    let units = point_units(c3d);
    let metres_per_unit = match units.as_str() {
        "mm" => 1e-3,
        "cm" => 1e-2,
        "m" => 1.0,
        _ => {
            return Err(C3dError::Parameter {
                path,
                parameter: "POINT:UNITS",
                why: format!("unknown unit '{units}'; expected mm, cm or m"),
            });
        }
    };
    let first = c3d.points.first_frame.max(1) as f64;
    let time_s: Vec<f64> = (0..frames)
        .map(|i| (first - 1.0 + i as f64) / rate_hz)
        .collect();
    let points = points(c3d);
    let markers = points.scaled(metres_per_unit);

    let mut notes = Vec::new();
    let pig = plugin_gait::Outputs::find(&points);
    let use_pig_angles = match options.angles {
        AngleRoute::PluginGaitAngles => true,
        AngleRoute::Markers => false,
        AngleRoute::Auto => options.mapping.is_none() && pig.has_angles(),
    };
    let mapping = match &options.mapping {
        Some(m) => m.clone(),
        None => {
            // Heel and toe only where the marker set has them (LHEE is not in every
            // Plug-in Gait file).
            let mut m = MarkerMapping::plugin_gait_outputs();
            for leg in &mut m.legs {
                leg.heel = leg.heel.take().filter(|n| markers.index(n).is_some());
                leg.toe = leg.toe.take().filter(|n| markers.index(n).is_some());
            }
            m
        }
    };
    let with_path = |source| C3dError::Markers {
        path: path.clone(),
        source,
    };
    // Without a mapping and without the model's joint-centre outputs, the centres come
    // from the Plug-in Gait markers themselves.
    let from_markers =
        options.mapping.is_none() && (options.ignore_model_centres || !mapping.fits(&markers));
    let centres = if from_markers {
        // Without a mapping, markers that are not Plug-in Gait's call for one.
        plugin_gait::marker_joint_centres(&markers).map_err(|e| match e {
            MarkerError::MissingMarkers { missing, available } => {
                MarkerError::NotPluginGait { missing, available }
            }
            e => e,
        })
    } else {
        mapping.joint_centres(&markers)
    }
    .map_err(with_path)?;
    let (plane, mut legs) = super::markers::kinematics_from_centres(&centres).map_err(with_path)?;
    let segments = centres
        .each_ref()
        .map(|c| LegSegments::from_centres(c, plane.up));
    super::markers::check_segment_lengths(&centres, &segments).map_err(with_path)?;
    let angles_from = if use_pig_angles {
        let pig_legs =
            pig.leg_kinematics(&points, &segments)
                .map_err(|source| C3dError::PluginGait {
                    path: path.clone(),
                    source,
                })?;
        for (leg, mut from_pig) in legs.iter_mut().zip(pig_legs) {
            from_pig.heel_m = leg.heel_m.take();
            from_pig.toe_m = leg.toe_m.take();
            from_pig.ankle_m = leg.ankle_m.take();
            from_pig.foot_valid = std::mem::take(&mut leg.foot_valid);
            *leg = from_pig;
        }
        notes.push(
            "segment angles from the file's Plug-in Gait angle outputs (pelvis tilt, hip and \
             knee flexion), the leg line from them with the thigh and shank lengths of the \
             joint centres"
                .into(),
        );
        AngleSource::PluginGaitAngles
    } else {
        notes.push(if from_markers {
            "segment angles from joint centres of the Plug-in Gait markers (hip: Harrington's \
             regression on LASI, RASI, SACR; knee and ankle: LKNE, LANK, RKNE, RANK)"
                .to_string()
        } else {
            format!(
                "segment angles from the joint centres {}",
                mapping.names().join(", ")
            )
        });
        AngleSource::Markers
    };
    notes.push(plane.to_string());

    let events = gait_events(bytes, &path, &mut notes)?;
    let force_plates = force_plates(c3d, &plane, time_s[0], metres_per_unit, &mut notes);
    let reference_moments = pig.moments(&points);
    let analog = super::c3d_analog::analog_channels(c3d, bytes, time_s[0]);

    Ok(Trial {
        path,
        format: TrialFormat::C3d,
        rate_hz,
        time_s,
        angles_from,
        legs,
        events,
        force_plates,
        reference_moments,
        analog,
        subject: SubjectSegments::of(segments),
        body_mass: body_mass(bytes, &mut notes),
        notes,
    })
}

/// Where C3D files keep the subject's body mass (kg), the first found wins: Vicon
/// Nexus's processing parameters, then a SUBJECTS group that carries it.
const BODY_MASS_PARAMETERS: [(&str, &str); 3] = [
    ("PROCESSING", "Bodymass"),
    ("SUBJECTS", "Bodymass"),
    ("SUBJECTS", "Mass"),
];

/// The subject's body mass from the file's parameters; a value of zero or less (how
/// Nexus leaves it unset) is no body mass, and said in `notes`.
fn body_mass(bytes: &[u8], notes: &mut Vec<String>) -> Option<FileBodyMass> {
    for (group, name) in BODY_MASS_PARAMETERS {
        let values = read_float_parameter(bytes, group, &name.to_ascii_uppercase());
        let Some(kg) = values.ok().and_then(|v| v.first().copied()) else {
            continue;
        };
        if kg.is_finite() && kg > 0.0 {
            return Some(FileBodyMass {
                kg,
                parameter: format!("{group}:{name}"),
            });
        }
        notes.push(format!(
            "{group}:{name} is {kg} (unset): no body mass from the file"
        ));
    }
    None
}

/// Every POINT entry in file units (markers, and the model outputs stored as points).
fn points(c3d: &C3d) -> MarkerTrajectories {
    let grid = &c3d.points;
    let (frames, count) = (grid.rows(), grid.cols());
    let mut positions = vec![Vec::with_capacity(frames); count];
    let mut present = vec![Vec::with_capacity(frames); count];
    for f in 0..frames {
        for m in 0..count {
            let p = grid[f][m];
            let xyz = [p.point[0] as f64, p.point[1] as f64, p.point[2] as f64];
            let seen = p.residual >= 0.0 && xyz != [0.0; 3] && xyz.iter().all(|v| v.is_finite());
            positions[m].push(xyz);
            present[m].push(seen);
        }
    }
    let labels = (0..count)
        .map(|m| {
            let label = grid.labels.get(m).map_or("", |l| l.trim());
            // A Vicon subject prefix ("Subject:LASI") is not part of the marker's name.
            label.rsplit(':').next().unwrap_or(label).trim().to_string()
        })
        .collect();
    MarkerTrajectories {
        labels,
        positions_m: positions,
        present,
    }
}

impl MarkerTrajectories {
    /// The same trajectories with every coordinate multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let mut out = self.clone();
        for track in &mut out.positions_m {
            for p in track {
                *p = scale(*p, factor);
            }
        }
        out
    }
}

/// The file's foot strikes and foot offs, sorted by time.
fn gait_events(
    bytes: &[u8],
    path: &str,
    notes: &mut Vec<String>,
) -> Result<Vec<GaitEvent>, C3dError> {
    let params = read_event_parameters(bytes).map_err(|e| C3dError::Parameter {
        path: path.into(),
        parameter: "EVENT",
        why: format!("byte {}: {}", e.offset, e.what),
    })?;
    let mut events = Vec::new();
    let mut ignored = 0;
    for (i, &time_s) in params.times_s.iter().enumerate() {
        let label = params.labels.get(i).map_or("", String::as_str);
        let context = params.contexts.get(i).map_or("", String::as_str);
        let kind = match label.to_ascii_lowercase().as_str() {
            "foot strike" => Some(GaitEventKind::FootStrike),
            "foot off" => Some(GaitEventKind::FootOff),
            _ => None,
        };
        let leg = match context.to_ascii_lowercase().as_str() {
            "left" => Some(Leg::Left),
            "right" => Some(Leg::Right),
            _ => None,
        };
        match (kind, leg) {
            (Some(kind), Some(leg)) if time_s.is_finite() => {
                events.push(GaitEvent { leg, kind, time_s })
            }
            _ => ignored += 1,
        }
    }
    if ignored > 0 {
        notes.push(format!(
            "{ignored} EVENT entries are not a Left/Right Foot Strike or Foot Off and were ignored"
        ));
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(events)
}

/// Force plates of type 2 or 4 as vertical force and centre of pressure in the plane.
fn force_plates(
    c3d: &C3d,
    plane: &Progression,
    t0_s: f64,
    metres_per_unit: f64,
    notes: &mut Vec<String>,
) -> Vec<ForcePlate> {
    let analog = &c3d.analog;
    let rate = analog.rate as f64;
    let mut plates = Vec::new();
    for (i, plate) in c3d.forces.force_platforms.iter().enumerate() {
        let label = (i + 1).to_string();
        let supported = matches!(
            plate.plate_type,
            ForcePlatformType::Type2 | ForcePlatformType::Type4
        );
        let channels: Vec<usize> = plate.channels[..6].iter().map(|&c| c as usize).collect();
        let in_range = channels.iter().all(|&c| c >= 1 && c <= analog.cols());
        if !supported || !in_range || !(rate > 0.0) {
            notes.push(format!(
                "force plate {label}: type {:?} or its channels {:?} are not read (types 2 and 4 are)",
                plate.plate_type, channels
            ));
            continue;
        }
        let geometry = PlateGeometry::new(plate, metres_per_unit, plane.up);
        let cal = match plate.plate_type {
            ForcePlatformType::Type4 => plate.cal_matrix,
            _ => None,
        };
        let wrench = |k: usize| {
            let mut raw = [0.0; 6];
            for (j, &c) in channels.iter().enumerate() {
                raw[j] = analog[k][c - 1];
            }
            if let Some(m) = cal {
                let v = raw;
                for (r, row) in m.iter().enumerate() {
                    raw[r] = row.iter().zip(&v).map(|(a, b)| *a as f64 * b).sum();
                }
            }
            raw
        };
        let unit = analog
            .units
            .get(channels[3] - 1)
            .map(|u| u.trim().to_string());
        let declared = moment_unit(unit.as_deref(), metres_per_unit);
        // Some files declare their moments in N m and store N mm (c3d.org's Vicon sample
        // does): the centre of pressure then falls metres off the plate. The declared
        // unit is kept unless it puts the loaded centre of pressure off the plate and a
        // thousandth of it puts it on.
        let on_plate =
            |moment_per_unit: f64| geometry.share_on_plate(analog.rows(), &wrench, moment_per_unit);
        let moment_per_unit = if on_plate(declared) < 0.9 && on_plate(declared * 1e-3) >= 0.9 {
            notes.push(format!(
                "force plate {label}: moments declared in {} put the centre of pressure off \
                 the plate; read as N mm",
                unit.as_deref().unwrap_or("no unit")
            ));
            declared * 1e-3
        } else {
            declared
        };
        let samples = analog.rows();
        let mut fp = ForcePlate {
            label,
            time_s: (0..samples).map(|k| t0_s + k as f64 / rate).collect(),
            vertical_n: Vec::with_capacity(samples),
            cop_m: Some(Vec::with_capacity(samples)),
        };
        for k in 0..samples {
            let raw = wrench(k);
            let force = [raw[0], raw[1], raw[2]];
            let moment = scale([raw[3], raw[4], raw[5]], moment_per_unit);
            let (vertical, cop) = geometry.reaction(force, moment, plane);
            fp.vertical_n.push(vertical);
            if let Some(c) = fp.cop_m.as_mut() {
                c.push(cop);
            }
        }
        // Which way the channels point differs between manufacturers and files; the
        // floor can only push, so a plate whose load reads negative is turned over
        // (force and moment together, which leaves the centre of pressure as it is).
        let (lo, hi) = fp
            .vertical_n
            .iter()
            .fold((0.0f64, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        if -lo > hi {
            fp.vertical_n.iter_mut().for_each(|v| *v = -*v);
            notes.push(format!(
                "force plate {}: its signals give the force on the foot, not on the plate; \
                 read as such",
                fp.label
            ));
        }
        plates.push(fp);
    }
    plates
}

/// Metres per moment unit of an analog channel (`Nmm` → 1e-3, `Nm` → 1; unknown: the
/// point unit).
fn moment_unit(unit: Option<&str>, metres_per_unit: f64) -> f64 {
    match unit.map(|u| u.trim().to_ascii_lowercase()).as_deref() {
        Some("nmm" | "n.mm" | "n*mm") => 1e-3,
        Some("nm" | "n.m" | "n*m") => 1.0,
        _ => metres_per_unit,
    }
}

/// A plate's frame in the lab.
///
/// The plate axes follow the corner numbering of the C3D standard (corners 1–4 in the
/// plate's +x+y, −x+y, −x−y, +x−y quadrants): x from corner 2 to corner 1, y from corner 4
/// to corner 1, z = x × y. `ORIGIN` is the position of the transducer's origin relative to
/// the centre of the plate's surface, in plate axes; the transducer lies below the
/// surface, so its vertical component is taken pointing down whatever its sign in the file
/// (Vicon stores it positive, as c3d.org's sample 2 notes).
struct PlateGeometry {
    centre: [f64; 3],
    axes: [[f64; 3]; 3],
    origin_plate: [f64; 3],
    /// Half the plate's length along its x and y axes, m.
    half_size: [f64; 2],
}

/// Vertical load above which a plate's centre of pressure is taken as meaningful, N.
const COP_MIN_LOAD_N: f64 = 20.0;

impl PlateGeometry {
    fn new(plate: &c3dio::ForcePlatform, metres_per_unit: f64, up: [f64; 3]) -> Self {
        let corner = |i: usize| {
            let c = plate.corners[i];
            scale([c[0] as f64, c[1] as f64, c[2] as f64], metres_per_unit)
        };
        let (c1, c2, c3, c4) = (corner(0), corner(1), corner(2), corner(3));
        let centre = scale(add(add(c1, c2), add(c3, c4)), 0.25);
        let x = unit(sub(c1, c2));
        let y = unit(sub(c1, c4));
        let z = cross(x, y);
        let o = &plate.origin;
        let mut origin_plate = scale([o[0] as f64, o[1] as f64, o[2] as f64], metres_per_unit);
        // Below the surface: along −up in the lab, i.e. along +z if z points down.
        let z_points_down = dot(z, up) < 0.0;
        origin_plate[2] = if z_points_down {
            origin_plate[2].abs()
        } else {
            -origin_plate[2].abs()
        };
        Self {
            centre,
            axes: [x, y, z],
            origin_plate,
            half_size: [norm(sub(c1, c2)) / 2.0, norm(sub(c1, c4)) / 2.0],
        }
    }

    fn to_lab(&self, v: [f64; 3]) -> [f64; 3] {
        add(
            add(scale(self.axes[0], v[0]), scale(self.axes[1], v[1])),
            scale(self.axes[2], v[2]),
        )
    }

    /// The centre of pressure relative to the surface's centre, in plate axes (m), from
    /// the force (N) and moment (N m, at the transducer) in plate axes; None without load.
    fn cop_on_plate(&self, force: [f64; 3], moment: [f64; 3]) -> Option<[f64; 2]> {
        let [fx, fy, fz] = force;
        let [mx, my, _] = moment;
        if fz.abs() < COP_MIN_LOAD_N {
            return None;
        }
        // The surface lies at h = −ORIGIN_z from the transducer along plate z; a force
        // at (x, y, h) has the moment M = r × F (+ a free moment about z): solved for x, y.
        let h = -self.origin_plate[2];
        let x = (h * fx - my) / fz;
        let y = (h * fy + mx) / fz;
        // COP = transducer + (x, y, h) = centre + ORIGIN + (x, y, h), on the surface.
        Some([x + self.origin_plate[0], y + self.origin_plate[1]])
    }

    /// The share of loaded samples whose centre of pressure lies on the plate (5 cm
    /// margin), with moments scaled by `moment_per_unit`.
    fn share_on_plate(
        &self,
        samples: usize,
        wrench: &dyn Fn(usize) -> [f64; 6],
        moment_per_unit: f64,
    ) -> f64 {
        let (mut loaded, mut on) = (0usize, 0usize);
        for k in 0..samples {
            let w = wrench(k);
            let moment = scale([w[3], w[4], w[5]], moment_per_unit);
            if let Some([x, y]) = self.cop_on_plate([w[0], w[1], w[2]], moment) {
                loaded += 1;
                if x.abs() <= self.half_size[0] + 0.05 && y.abs() <= self.half_size[1] + 0.05 {
                    on += 1;
                }
            }
        }
        if loaded == 0 {
            1.0
        } else {
            on as f64 / loaded as f64
        }
    }

    /// From the force and moment on the plate's transducer (plate axes, N and N m) to the
    /// vertical ground reaction (N, up positive) and the centre of pressure on the surface
    /// in the plane of progression (m); without load the centre of pressure is put at
    /// the plate's centre.
    fn reaction(&self, force: [f64; 3], moment: [f64; 3], plane: &Progression) -> (f64, [f64; 2]) {
        let vertical = -dot(self.to_lab(force), plane.up);
        let cop = match self.cop_on_plate(force, moment) {
            Some([x, y]) => add(self.centre, self.to_lab([x, y, 0.0])),
            None => self.centre,
        };
        (vertical, plane.project(cop))
    }
}
