//! The FMI 3.0 .fmu archive: the same library and documentation as the FMI 2.0 one,
//! with the FMI 3.0 modelDescription.xml and the binary under binaries/<platform tuple>/.

use super::model_description;
use crate::fmi2::model_description::MODEL_IDENTIFIER;
use crate::fmi2::package::{Platform, archive, documentation_html, missing_names};

/// FMI 3.0's platform tuple (`<arch>-<os>`) for the platform this was built for.
pub fn platform_tuple() -> Option<&'static str> {
    Some(if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        "x86_64-linux"
    } else if cfg!(all(target_os = "linux", target_arch = "x86")) {
        "x86-linux"
    } else if cfg!(all(target_os = "linux", target_arch = "aarch64")) {
        "aarch64-linux"
    } else if cfg!(all(target_os = "macos", target_arch = "x86_64")) {
        "x86_64-darwin"
    } else if cfg!(all(target_os = "macos", target_arch = "aarch64")) {
        "aarch64-darwin"
    } else if cfg!(all(target_os = "windows", target_arch = "x86_64")) {
        "x86_64-windows"
    } else {
        return None;
    })
}

/// The archive's bytes, with `library` (the built cdylib, which exports both the
/// fmi2 and the fmi3 functions) as the FMU's binary.
pub fn build_fmu(
    library: &[u8],
    platform: Platform,
    tuple: &str,
    generation_date_and_time: &str,
) -> zip::result::ZipResult<Vec<u8>> {
    let binary = format!(
        "binaries/{tuple}/{MODEL_IDENTIFIER}.{}",
        platform.fmu_binary_ext
    );
    archive(
        &model_description::generate(generation_date_and_time),
        &binary,
        library,
        &documentation_html(),
    )
}

/// The fmi3 names `library` lacks (empty: a build of this crate's FMU binary).
pub fn missing_exports(library: &[u8]) -> Vec<&'static str> {
    missing_names(library, super::exports::EXPORTED_FUNCTIONS)
}
