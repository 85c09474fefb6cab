//! The walking cycle: phases, events, impacts, the leg swap, energy books.
//!
//! swing → knee-lock → locked swing → heel-strike (legs swap) → double support →
//! toe-off (muscle work restores the gait's toe-off velocities) → swing ...
//!
//! Rooms: `anatomy` (the swing leg's joint ranges), `gait` (the toe-off state walked), `options` (integrator, impact law, stop
//! rules, mode), `error` (why a run fails), `records` (events and their details,
//! step books, warnings, end reasons, snapshots), `engine` (the run's state,
//! integration, event location), `events` (what each event does to the run and its
//! books), `passive_mode` (the passive heel strike), `saved` (a run as bytes),
//! `phase` (the equations of each phase), `impacts` (the impact maps), `symmetry` (books per leg, left/right asymmetry).

pub mod anatomy;
mod engine;
mod error;
mod events;
mod gait;
pub mod impacts;
mod options;
mod passive_mode;
pub mod phase;
mod records;
mod saved;
pub mod symmetry;

pub use engine::{EventStop, Simulation};
pub use error::{SimError, UnknownChoice};
pub use gait::{DoubleSupportTorques, Gait};
pub use impacts::ImpactLaw;
pub use options::{MAX_STEPS_PER_PHASE, MIN_STEP_S, SimOptions, ToeOffRule};
pub use phase::{ConstantTorques, Phase, State, TorqueError, TorqueSource};
pub use records::{
    EndReason, Event, EventDetail, EventKind, Fall, Snapshot, StepRecord, Warning, as_messages,
    energy_lost_j,
};
pub use symmetry::{LegBooks, Symmetry};
