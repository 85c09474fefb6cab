//! What a run records: its events (with a typed detail), the energy books of each
//! step, its warnings, why it ended, and the snapshot every boundary reads.

use super::anatomy::BeyondRange;
use super::error::UnknownChoice;
use super::phase::Phase;
use crate::model::walker::Leg;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    KneeLock,
    HeelStrike,
    ToeOff,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            EventKind::KneeLock => "knee_lock",
            EventKind::HeelStrike => "heel_strike",
            EventKind::ToeOff => "toe_off",
        }
    }
}

/// One event. Angles before the event are in the coordinates of the phase that
/// ended; `q_after_rad` and `qdot_after_rad_s` in those of the phase that begins
/// (at heel-strike the legs swap roles).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub kind: EventKind,
    pub t_s: f64,
    pub step: usize,
    #[serde(with = "leg_index")]
    pub stance_leg: Leg,
    pub q_rad: [f64; 3],
    pub q_after_rad: [f64; 3],
    pub qdot_before_rad_s: [f64; 3],
    pub qdot_after_rad_s: [f64; 3],
    pub energy_before_j: f64,
    pub energy_after_j: f64,
    /// Why it happened, e.g. which toe-off condition fired.
    pub detail: EventDetail,
}

/// Energy books of one step: from just after one toe-off (or the start) to just
/// after the next (or the end of the run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub index: usize,
    #[serde(with = "leg_index")]
    pub stance_leg: Leg,
    pub t_start_s: f64,
    pub duration_s: f64,
    pub step_length_m: f64,
    pub energy_start_j: f64,
    pub energy_end_j: f64,
    pub knee_lock_loss_j: f64,
    pub heel_strike_loss_j: f64,
    /// Kinetic-energy change from relabelling the legs in the thesis's lumped layout
    /// (the swing leg's two masses become the stance leg's single mass and back).
    pub layout_change_j: f64,
    pub viscous_loss_j: f64,
    pub input_work_j: f64,
    pub muscle_work_j: f64,
    /// The energy the step dissipated (J): see [`energy_lost_j`].
    pub energy_lost_j: f64,
    /// Step length / duration (m/s).
    pub speed_m_s: f64,
    /// Mechanical energy lost per metre walked (J/m).
    pub energy_lost_per_m_j: f64,
    /// Energy lost / (M_T g step length).
    pub cost_of_transport: f64,
    /// False when the run ended before the step's toe-off.
    pub complete: bool,
}

impl StepRecord {
    /// start − losses − layout change + input work + muscle work − end (J).
    pub fn books_residual_j(&self) -> f64 {
        self.energy_start_j - self.energy_lost_j - self.layout_change_j
            + self.input_work_j
            + self.muscle_work_j
            - self.energy_end_j
    }
}

/// Why a run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum EndReason {
    /// The requested number of heel strikes was reached.
    Completed,
    /// The heel struck with the knee still flexed; the stance leg must be straight.
    HeelStrikeKneeFlexed { t_s: f64, knee_flexion_deg: f64 },
    /// No heel strike within the allowed swing time.
    NoHeelStrike { t_s: f64 },
    /// The trailing heel was pushed back into the floor during double support.
    TrailingHeelDown { t_s: f64 },
    /// Passive mode: the walker fell (the stance leg or the swing thigh reached the
    /// horizontal).
    Fell { t_s: f64, fall: Fall },
}

impl EndReason {
    /// The reason as text (its [`Display`](std::fmt::Display)).
    pub fn message(&self) -> String {
        self.to_string()
    }
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndReason::Completed => f.write_str("completed"),
            EndReason::HeelStrikeKneeFlexed {
                t_s,
                knee_flexion_deg,
            } => write!(
                f,
                "heel struck at t = {t_s:.6} s with the knee still flexed by {knee_flexion_deg:.2} deg: \
                 the swing ends there (this model's stance leg must be straight)"
            ),
            EndReason::NoHeelStrike { t_s } => write!(
                f,
                "no heel strike by t = {t_s:.3} s: the swing leg never reached the floor"
            ),
            EndReason::TrailingHeelDown { t_s } => write!(
                f,
                "the trailing heel was pushed back into the floor at t = {t_s:.6} s in double support"
            ),
            EndReason::Fell { t_s, fall } => write!(f, "fell at t = {t_s:.6} s: {fall}"),
        }
    }
}

/// Which part of a passive walker reached the horizontal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Fall {
    /// The stance leg: the hip is on the floor.
    StanceLeg { theta_rad: f64 },
    /// The swing thigh: the hip is below the knee.
    SwingThigh { sigma_rad: f64 },
}

impl std::fmt::Display for Fall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fall::StanceLeg { theta_rad } => write!(
                f,
                "the stance leg reached the horizontal (theta = {theta_rad:.4} rad): the hip is on the floor"
            ),
            Fall::SwingThigh { sigma_rad } => write!(
                f,
                "the swing thigh reached the horizontal (sigma = {sigma_rad:.4} rad): the hip is below the knee"
            ),
        }
    }
}

/// The one meaning of `energy_lost_j` in the library and at every boundary: the
/// mechanical energy dissipated, knee-lock + heel-strike impacts + joint viscosity
/// (J). The lumped stance leg's relabelling at heel strike (`layout_change_j`) moves
/// kinetic energy between the books but dissipates nothing, so it is not a loss;
/// muscle work and input work are gains, booked apart.
pub fn energy_lost_j(knee_lock_loss_j: f64, heel_strike_loss_j: f64, viscous_loss_j: f64) -> f64 {
    knee_lock_loss_j + heel_strike_loss_j + viscous_loss_j
}

/// Everything the boundaries report about the current instant (SI units, world
/// frame: x along the floor in the walking direction, y up from it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub t_s: f64,
    pub phase: Phase,
    #[serde(with = "leg_index")]
    pub stance_leg: Leg,
    pub q_rad: [f64; 3],
    pub qdot_rad_s: [f64; 3],
    /// Trailing foot angle from the floor in double support, else 0 (rad).
    pub alpha_rad: f64,
    pub kinetic_j: f64,
    pub potential_j: f64,
    pub energy_j: f64,
    pub knee_lock_loss_j: f64,
    pub heel_strike_loss_j: f64,
    pub viscous_loss_j: f64,
    pub layout_change_j: f64,
    pub input_work_j: f64,
    pub muscle_work_j: f64,
    pub hip_m: [f64; 2],
    pub heel_m: [f64; 2],
    pub toe_m: [f64; 2],
    pub heel_strikes: usize,
    pub event_count: usize,
    pub last_event_t_s: f64,
    /// Kind of the last event; `None` before the first.
    #[serde(default)]
    pub last_event_kind: Option<EventKind>,
    pub last_event_loss_j: f64,
    pub last_step_length_m: f64,
    pub last_cost_of_transport: f64,
}

impl Snapshot {
    /// Thigh and shank of each physical leg (left, right) from the downward vertical,
    /// counter-clockwise positive (rad): θ, σ, φ swap legs at every heel strike, these
    /// do not. The straight stance leg's thigh and shank both lie at θ.
    pub fn leg_segments_rad(&self) -> [[f64; 2]; 2] {
        let [theta, sigma, phi] = self.q_rad;
        let (stance, swing) = ([theta, theta], [sigma, phi]);
        match self.stance_leg {
            Leg::Left => [stance, swing],
            Leg::Right => [swing, stance],
        }
    }

    /// The physical leg whose knee the torque inputs drive: the swing leg (the trailing
    /// leg in double support), the one that is not the stance leg.
    pub fn swing_leg(&self) -> Leg {
        self.stance_leg.other()
    }

    /// Knee flexion of the swing (or trailing) leg, σ − φ (rad, flexion positive;
    /// 0 while the knee is locked).
    pub fn knee_flexion_rad(&self) -> f64 {
        self.q_rad[1] - self.q_rad[2]
    }

    /// Rate of [`Self::knee_flexion_rad`] (rad/s).
    pub fn knee_flexion_rate_rad_s(&self) -> f64 {
        self.qdot_rad_s[1] - self.qdot_rad_s[2]
    }

    /// Energy dissipated since the start (J), as [`energy_lost_j`] defines it.
    pub fn energy_lost_j(&self) -> f64 {
        energy_lost_j(
            self.knee_lock_loss_j,
            self.heel_strike_loss_j,
            self.viscous_loss_j,
        )
    }
}

impl StepRecord {
    /// A step opened at time `t` with energy `energy` (J): empty books.
    pub(super) fn open(index: usize, stance_leg: Leg, t: f64, energy: f64) -> Self {
        StepRecord {
            index,
            stance_leg,
            t_start_s: t,
            duration_s: 0.0,
            step_length_m: 0.0,
            energy_start_j: energy,
            energy_end_j: energy,
            knee_lock_loss_j: 0.0,
            heel_strike_loss_j: 0.0,
            layout_change_j: 0.0,
            viscous_loss_j: 0.0,
            input_work_j: 0.0,
            muscle_work_j: 0.0,
            energy_lost_j: 0.0,
            speed_m_s: 0.0,
            energy_lost_per_m_j: 0.0,
            cost_of_transport: 0.0,
            complete: false,
        }
    }
}

/// Why an event happened, where there is more to say than its kind. `Display` gives
/// the text the boundaries print (empty for [`Plain`](Self::Plain)); the JSON holds
/// that text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum EventDetail {
    /// Nothing beyond the kind (a knee-lock, an ordinary heel strike).
    Plain,
    /// The heel struck with the knee still flexed: the run ends there, no impact.
    KneeFlexed,
    /// Passive mode: the support moved to the heel, the trailing leg left the floor.
    PassiveSupportMoved,
    /// Toe-off: the foot angle reached the toe-off angle.
    FootAngleReached,
    /// Toe-off: the toe's normal force reached zero.
    ToeForceZero,
    /// Toe-off at once: the toe was unloaded when double support began.
    ToeUnloadedAtStart,
}

impl EventDetail {
    pub const ALL: [EventDetail; 6] = [
        EventDetail::Plain,
        EventDetail::KneeFlexed,
        EventDetail::PassiveSupportMoved,
        EventDetail::FootAngleReached,
        EventDetail::ToeForceZero,
        EventDetail::ToeUnloadedAtStart,
    ];

    pub fn text(self) -> &'static str {
        match self {
            EventDetail::Plain => "",
            EventDetail::KneeFlexed => "knee flexed: no impact applied",
            EventDetail::PassiveSupportMoved => {
                "passive: support moved to the heel, the trailing leg left the floor"
            }
            EventDetail::FootAngleReached => "foot angle reached the toe-off angle",
            EventDetail::ToeForceZero => "toe normal force reached zero",
            EventDetail::ToeUnloadedAtStart => {
                "toe normal force is not positive at the start of double support"
            }
        }
    }
}

impl std::fmt::Display for EventDetail {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.text())
    }
}

impl From<EventDetail> for String {
    fn from(d: EventDetail) -> String {
        d.text().to_string()
    }
}

/// Read back from the JSON: the one variant whose text it is.
impl TryFrom<String> for EventDetail {
    type Error = UnknownChoice;
    fn try_from(s: String) -> Result<Self, UnknownChoice> {
        EventDetail::ALL
            .into_iter()
            .find(|d| d.text() == s)
            .ok_or_else(|| UnknownChoice::new("event detail", &s, "the text of an EventDetail"))
    }
}

/// Something a run did that the caller should know about, though the run went on.
/// `Display` gives the message.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Warning {
    /// The swing ankle passed below the floor this close to the stance ankle: a
    /// straight-leg scuff near mid-swing, not a heel strike.
    Scuff { t_s: f64, ahead_m: f64 },
    /// Toe-off restored a velocity with the knee hyperextended.
    HyperextendedToeOff { t_s: f64, hyperextension_deg: f64 },
    /// Passive mode: after the heel strike the trailing foot moves into the floor; it
    /// is let through.
    TrailingFootIntoFloor { t_s: f64, velocity_m_s: f64 },
    /// Passive mode: the straight swing knee would hyperextend at once, so it stays
    /// locked for this swing.
    KneeStaysLocked { t_s: f64, knee_accel_rad_s2: f64 },
    /// A swing-leg joint left its anatomical range (flagged once per joint).
    BeyondRange(BeyondRange),
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Warning::Scuff { t_s, ahead_m } => write!(
                f,
                "swing ankle passed below the floor at t = {t_s:.6} s while {:.1} mm from the \
                 stance ankle (a scuff, not a heel strike)",
                ahead_m * 1e3
            ),
            Warning::HyperextendedToeOff {
                t_s,
                hyperextension_deg,
            } => write!(
                f,
                "t = {t_s:.6} s: toe-off with the knee hyperextended by {hyperextension_deg:.3} deg"
            ),
            Warning::TrailingFootIntoFloor { t_s, velocity_m_s } => write!(
                f,
                "t = {t_s:.6} s: the trailing foot moves into the floor after the heel strike \
                 ({velocity_m_s:.3e} m/s); it is let through (foot scuffing is ignored)"
            ),
            Warning::KneeStaysLocked {
                t_s,
                knee_accel_rad_s2,
            } => write!(
                f,
                "t = {t_s:.6} s: the straight swing knee would hyperextend at once \
                 ({knee_accel_rad_s2:.3e} rad/s2); it stays locked for this swing"
            ),
            Warning::BeyondRange(b) => b.fmt(f),
        }
    }
}

/// Serialise any list of displayable outcomes (warnings) as their messages: the JSON
/// documents hold the text.
pub fn as_messages<T: std::fmt::Display, S: serde::Serializer>(
    items: &[T],
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_seq(items.iter().map(|w| w.to_string()))
}

/// The stance leg in records and JSON: 0 left, 1 right (the boundaries' numbering).
pub(super) mod leg_index {
    use crate::model::walker::Leg;
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(leg: &Leg, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(u8::from(*leg))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Leg, D::Error> {
        let i = u8::deserialize(d)?;
        Leg::from_index(i)
            .ok_or_else(|| D::Error::custom(format!("stance leg {i}: allowed 0 or 1")))
    }
}
