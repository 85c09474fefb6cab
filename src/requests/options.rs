//! The options JSON of a request (the C ABI's, the Python package's): an object whose
//! keys the request knows.

use super::model_from_toml_text;
use crate::config::ModelConfig;
use serde_json::{Map, Value};

/// `options_json` as an object, refusing a key not in `known` (none or blank: `{}`).
pub(crate) fn options_object(
    options_json: Option<&str>,
    known: &[&str],
) -> Result<Map<String, Value>, String> {
    let v: Value = match options_json {
        Some(t) if !t.trim().is_empty() => {
            serde_json::from_str(t).map_err(|e| format!("options JSON: {e}"))?
        }
        _ => Value::Object(Map::new()),
    };
    let Value::Object(obj) = v else {
        return Err("options JSON must be an object".into());
    };
    if let Some(k) = obj.keys().find(|k| !known.contains(&k.as_str())) {
        return Err(format!(
            "options JSON: unknown key '{k}' (known: {})",
            known.join(", ")
        ));
    }
    Ok(obj)
}

/// The string at `key`, if given.
pub(crate) fn text<'a>(obj: &'a Map<String, Value>, key: &str) -> Result<Option<&'a str>, String> {
    obj.get(key)
        .map(|x| {
            x.as_str()
                .ok_or(format!("options JSON: {key} must be a string"))
        })
        .transpose()
}

/// The model of the options' `model_toml`, else the default walker.
pub(crate) fn model_option(obj: &Map<String, Value>) -> Result<ModelConfig, String> {
    match text(obj, "model_toml")? {
        Some(t) => model_from_toml_text(t).map_err(|e| e.message),
        None => Ok(ModelConfig::default()),
    }
}
