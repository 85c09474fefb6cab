//! A joint fit as a request: one fit of many swings (every complete swing of a trial,
//! the files of a batch, several trials), the request's `free` parameters shared by all
//! swings and each swing with its own toe-off state; answered with the document
//! `walkcycle fit --joint --json` prints (schema walkcycle.fit_joint/1).

use super::FitRequest;
use super::RequestError;
use crate::batch::{BatchFile, file_request};
use crate::fit::joint::{JointError, JointProblem, JointReport, fit_joint};
use serde_json::{Value, json};

/// The JSON schema of a joint fit.
pub const SCHEMA: &str = "walkcycle.fit_joint/1";

impl From<JointError> for RequestError {
    fn from(e: JointError) -> Self {
        match e {
            JointError::Fit(e) => e.into(),
            // What is shared, and how many swings: the request's options.
            other => RequestError::invalid(other),
        }
    }
}

/// Fit `files` (each with the `template`'s settings, as a batch runs them) jointly:
/// the report and its JSON document.
pub fn run_joint_fit(
    template: &FitRequest,
    files: &[BatchFile],
) -> Result<(JointReport, Value), RequestError> {
    if !template.add.is_empty() {
        return Err(RequestError::option(
            "add",
            "a joint fit fits all swings at once and does not add effects",
        ));
    }
    let problems = files
        .iter()
        .map(|f| file_request(template, f).problem())
        .collect::<Result<Vec<_>, _>>()?;
    let problem = JointProblem::new(problems, &template.free)?;
    let report = fit_joint(&problem, template.method)?;
    let doc = document(&report, files, template)?;
    Ok((report, doc))
}

/// The JSON document (schema [`SCHEMA`]).
fn document(
    report: &JointReport,
    files: &[BatchFile],
    req: &FitRequest,
) -> Result<Value, RequestError> {
    let internal = |e: &dyn std::fmt::Display| RequestError::invalid(e);
    let mut v = serde_json::to_value(report).map_err(|e| internal(&e))?;
    v["schema"] = json!(SCHEMA);
    v["method"] = json!(req.method.name());
    for (swing, file) in v["swings"]
        .as_array_mut()
        .ok_or_else(|| internal(&"a joint report has swings"))?
        .iter_mut()
        .zip(files)
    {
        swing["input"] = serde_json::to_value(file).map_err(|e| internal(&e))?;
        swing["added_mass"] = json!(
            req.added_mass
                .iter()
                .chain(&file.added_mass)
                .collect::<Vec<_>>()
        );
    }
    Ok(v)
}
