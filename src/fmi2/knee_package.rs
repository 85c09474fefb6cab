//! The knee controller's .fmu archive: its modelDescription.xml (crate
//! knee-controller), its cdylib (crate knee-controller-fmu) under binaries/<platform>/
//! and a short documentation/index.html with the variable table. Built beside the
//! walker's by `cargo fmu`.

use super::package::{Platform, archive};
use knee_controller::model_description::{self, MODEL_IDENTIFIER, guid};
use knee_controller::variables::markdown_table;

/// The file name cargo gives the controller's cdylib on `platform`.
pub fn cargo_library(platform: Platform) -> String {
    platform
        .cargo_library
        .replace("walkcycle", "knee_controller_fmu")
}

fn documentation_html() -> String {
    let table = markdown_table()
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{MODEL_IDENTIFIER} \
         FMU</title></head>\n<body>\n<h1>{MODEL_IDENTIFIER} &mdash; FMI 2.0 Co-Simulation FMU</h1>\n\
         <p>GUID <code>{}</code>. {}</p>\n<p>Couple it with the WalkCycle FMU: its outputs \
         <code>knee_angle</code>, <code>knee_rate</code> and <code>phase</code> to the inputs of \
         the same names, <code>tau_knee</code> back to the walker's <code>tau_knee</code>. In each \
         state the torque is -k (knee_angle - equilibrium) - b knee_rate.</p>\n<pre>\n{table}</pre>\n\
         </body>\n</html>\n",
        guid(),
        model_description::DESCRIPTION
    )
}

/// The archive's bytes, with `library` (the built controller cdylib) as its binary.
pub fn build_knee_fmu(
    library: &[u8],
    platform: Platform,
    generation_date_and_time: &str,
) -> zip::result::ZipResult<Vec<u8>> {
    archive(
        &model_description::generate(generation_date_and_time),
        &platform.binary(MODEL_IDENTIFIER),
        library,
        &documentation_html(),
    )
}
