//! The built-in prosthesis presets: a prosthetic leg's shank, foot and knee as data,
//! with the sources of their values in each file's comments and `[source]` table.

use crate::config::legs::apply_preset_text;
use crate::model::LegSpec;

/// The presets by name: the text of `data/prostheses/NAME.toml`.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "hale-1990-transfemoral",
        include_str!("../../data/prostheses/hale-1990-transfemoral.toml"),
    ),
    (
        "osl-walking",
        include_str!("../../data/prostheses/osl-walking.toml"),
    ),
];

/// A preset's text by name, or an error listing the known presets.
pub fn preset_text(name: &str) -> Result<&'static str, String> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            format!(
                "unknown prosthesis '{name}' (known: {})",
                PRESETS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}

/// The leg a preset describes.
pub fn preset_leg(name: &str) -> Result<LegSpec, String> {
    let mut leg = LegSpec::default();
    apply_preset_text(&mut leg, preset_text(name)?, name)?;
    leg.prosthesis = Some(name.to_string());
    Ok(leg)
}
