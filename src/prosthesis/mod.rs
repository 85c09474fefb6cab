//! Prosthesis design: presets of prosthetic legs (`data/prostheses/*.toml`, each with
//! its sources) and the design of a prosthetic leg whose swing matches the sound
//! leg's (`walkcycle prosthesis`).

pub mod design;
pub mod presets;

pub use presets::{PRESETS, preset_text};
