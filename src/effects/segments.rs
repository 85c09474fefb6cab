//! `realistic_segments`: the swing leg's thigh and shank moved from the baseline's
//! segments toward the published ones of the `realistic-segments` preset (Winter's
//! table after Dempster: masses, centres of mass with the foot in the shank, radii of
//! gyration), by one fraction. `segment_inertia` adds one radius of gyration to both
//! segments and cannot move the shank's centre of mass (0.437 of its length in the
//! thesis, 0.523 of the knee-to-floor shank with the foot): this candidate reaches the
//! published segments exactly, at 1.

use super::builtin::param;
use super::{Effect, EffectParam, ModelInputs};
use crate::config::ModelConfig;
use crate::model::{ParamError, Params};

/// The preset whose segments the blend goes toward.
pub const PRESET: &str = "realistic-segments";

/// The blend (see the module's text).
#[derive(Debug)]
pub struct SegmentBlend {
    params: Vec<EffectParam>,
    /// The preset's parameters and values (its `[params]`).
    published: Vec<(String, f64)>,
}

impl SegmentBlend {
    pub fn new() -> Self {
        Self {
            params: vec![param("fraction", "1", 0.0, 1.5, 0.0, 0.5, 0.1).plausible(0.0, 1.2)],
            published: published(),
        }
    }
}

impl Default for SegmentBlend {
    fn default() -> Self {
        Self::new()
    }
}

/// The parameters the built-in preset [`PRESET`] sets, with their values, as the model
/// file reader reads them (tested to be all six).
fn published() -> Vec<(String, f64)> {
    let Ok(preset) = ModelConfig::default().with_preset(PRESET) else {
        return Vec::new();
    };
    let params = preset.params;
    preset
        .params_given
        .into_iter()
        .filter_map(|name| Some((name.clone(), params.get(&name).ok()?)))
        .collect()
}

/// Whether `name` is a radius of gyration (blended in quadrature: the moment of
/// inertia, mass × radius², moves linearly with the fraction as the masses do).
fn is_gyration(name: &str) -> bool {
    name.ends_with("_gyration_frac")
}

impl Effect for SegmentBlend {
    fn class(&self) -> super::EffectClass {
        super::EffectClass::Passive
    }
    fn name(&self) -> &str {
        "realistic_segments"
    }
    fn description(&self) -> &str {
        "the swing leg's segments moved from the baseline's toward the realistic-segments preset (0: baseline, 1: the preset)"
    }
    fn params(&self) -> &[EffectParam] {
        &self.params
    }
    fn apply(&self, v: &[f64], m: &mut ModelInputs) -> Result<(), ParamError> {
        let f = v[0];
        let base: Params = m.params;
        for (name, target) in &self.published {
            let from = base.get(name)?;
            let value = if is_gyration(name) {
                (from * from + f * (target * target - from * from))
                    .max(0.0)
                    .sqrt()
            } else {
                from + f * (target - from)
            };
            m.params.set(name, value)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ModelConfig;
    use crate::model::walker::Layout;

    #[test]
    fn the_blend_reaches_the_preset_at_one_and_is_the_baseline_at_zero() {
        let blend = SegmentBlend::new();
        assert_eq!(blend.published.len(), 6, "{:?}", blend.published);
        let preset = ModelConfig::default().with_preset(PRESET).unwrap().params;
        let thesis = Params::default();
        let at = |f: f64, params: Params| {
            let mut m = ModelInputs {
                params,
                layout: Layout::default(),
            };
            blend.apply(&[f], &mut m).unwrap();
            m.params
        };
        assert_eq!(at(0.0, thesis), thesis);
        let full = at(1.0, thesis);
        for (name, _) in &blend.published {
            let (a, b) = (full.get(name).unwrap(), preset.get(name).unwrap());
            assert!((a - b).abs() < 1e-12, "{name}: {a} vs {b}");
        }
        // Half way: the shank's centre of mass half way, its inertia half the preset's.
        let half = at(0.5, thesis);
        assert!((half.get("Z2_frac").unwrap() - 0.5 * (0.437 + 0.523)).abs() < 1e-12);
        let r = half.get("shank_gyration_frac").unwrap();
        assert!((r * r - 0.5 * 0.359 * 0.359).abs() < 1e-12, "{r}");
        // On the preset itself the blend changes nothing.
        assert_eq!(at(0.7, preset), preset);
    }
}
