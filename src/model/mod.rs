//! Physics: the generic planar chain, the walker's layout and parameters, the model
//! they make together ([`Model`]), the thesis's errata, and the equations of motion.
//! Nothing here knows about phases, events or boundaries.
pub mod chain;
mod definition;
pub mod dynamics;
pub mod errata;
pub mod legs;
pub mod params;
pub mod walker;

pub use definition::{Model, ModelError};
pub use errata::{Errata, Erratum};
pub use legs::{KneeSpec, KneeStage, LateSwing, LegSpec, Legs};
pub use params::{PARAM_TABLE, ParamError, Params};
pub use walker::Walker;
