//! The subject's body mass that joint torques are normalised by (N m/kg) and that
//! per-kilogram moments of other tools (Plug-in Gait) are multiplied by: given by the
//! user, else recorded in the trial's file, else the model's total mass; whichever it
//! is, it must be a human body mass ([`BODY_MASS_RANGE_KG`]).

use std::fmt;

use serde::Serialize;
use thiserror::Error;

use super::trial::FileBodyMass;

/// The body masses accepted (kg): a small child to a very heavy adult.
pub const BODY_MASS_RANGE_KG: (f64, f64) = (10.0, 300.0);

/// Where a body mass came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "from")]
pub enum BodyMassSource {
    /// Given with the request (`body_mass_kg`, `--body-mass-kg`).
    Given,
    /// Recorded in the trial's file.
    File { path: String, parameter: String },
    /// Neither: the model's total mass (`total_mass_kg`).
    Model,
}

impl fmt::Display for BodyMassSource {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Self::Given => write!(f, "given"),
            Self::File { path, parameter } => write!(f, "from {path}, {parameter}"),
            Self::Model => write!(
                f,
                "the model's total mass: the file records none; give the subject's"
            ),
        }
    }
}

/// A body mass and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyMass {
    pub kg: f64,
    pub source: BodyMassSource,
}

/// A body mass that no human has.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{kg} kg ({from}) is not a human body mass: allowed {}-{} kg",
    BODY_MASS_RANGE_KG.0,
    BODY_MASS_RANGE_KG.1
)]
pub struct ImplausibleBodyMass {
    pub kg: f64,
    /// Where it came from (not `source`: that is an error's cause).
    pub from: BodyMassSource,
}

impl BodyMass {
    /// The body mass of a request: `given`, else the file's (of the trial read from
    /// `path`), else `model_kg`; refused unless within [`BODY_MASS_RANGE_KG`].
    pub fn resolve(
        given: Option<f64>,
        file: Option<&FileBodyMass>,
        path: &str,
        model_kg: f64,
    ) -> Result<Self, ImplausibleBodyMass> {
        let (kg, source) = match (given, file) {
            (Some(kg), _) => (kg, BodyMassSource::Given),
            (None, Some(f)) => (
                f.kg,
                BodyMassSource::File {
                    path: path.to_string(),
                    parameter: f.parameter.clone(),
                },
            ),
            (None, None) => (model_kg, BodyMassSource::Model),
        };
        let (lo, hi) = BODY_MASS_RANGE_KG;
        if kg.is_finite() && (lo..=hi).contains(&kg) {
            Ok(Self { kg, source })
        } else {
            Err(ImplausibleBodyMass { kg, from: source })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(kg: f64) -> FileBodyMass {
        FileBodyMass {
            kg,
            parameter: "PROCESSING:Bodymass".into(),
        }
    }

    #[test]
    fn given_beats_the_file_and_the_file_beats_the_model() {
        let f = file(61.5);
        let given = BodyMass::resolve(Some(80.0), Some(&f), "a.c3d", 70.0).unwrap();
        assert_eq!((given.kg, given.source), (80.0, BodyMassSource::Given));
        let from_file = BodyMass::resolve(None, Some(&f), "a.c3d", 70.0).unwrap();
        assert_eq!(from_file.kg, 61.5);
        assert_eq!(
            from_file.source.to_string(),
            "from a.c3d, PROCESSING:Bodymass"
        );
        let model = BodyMass::resolve(None, None, "a.mot", 70.0).unwrap();
        assert_eq!((model.kg, model.source), (70.0, BodyMassSource::Model));
    }

    #[test]
    fn a_mass_no_human_has_is_refused_naming_where_it_came_from() {
        for (given, f, needle) in [
            (Some(0.0), None, "0 kg (given)"),
            (Some(f64::NAN), None, "NaN kg (given)"),
            (Some(301.0), None, "301 kg (given)"),
            (
                None,
                Some(file(2000.0)),
                "2000 kg (from a.c3d, PROCESSING:Bodymass)",
            ),
            (None, Some(file(9.9)), "9.9 kg (from a.c3d"),
        ] {
            let e = BodyMass::resolve(given, f.as_ref(), "a.c3d", 70.0).unwrap_err();
            let text = e.to_string();
            assert!(
                text.contains(needle) && text.contains("allowed 10-300 kg"),
                "{text}"
            );
        }
        // The range's ends are human.
        for kg in [10.0, 300.0] {
            assert!(BodyMass::resolve(Some(kg), None, "", 70.0).is_ok());
        }
    }
}
