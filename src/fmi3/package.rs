//! The FMI 3.0 .fmu archive: the same library and documentation as the FMI 2.0 one,
//! with the FMI 3.0 modelDescription.xml and the binary under binaries/<platform tuple>/.

use super::model_description;
use crate::fmi2::model_description::MODEL_IDENTIFIER;
use crate::fmi2::package::{Platform, documentation_html};
use std::io::{Cursor, Write};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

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
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let text = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .unix_permissions(0o644);
    zip.start_file("modelDescription.xml", text)?;
    zip.write_all(model_description::generate(generation_date_and_time).as_bytes())?;
    let binary = format!(
        "binaries/{tuple}/{MODEL_IDENTIFIER}.{}",
        platform.fmu_binary_ext
    );
    zip.start_file(binary, text.unix_permissions(0o755))?;
    zip.write_all(library)?;
    zip.start_file("documentation/index.html", text)?;
    zip.write_all(documentation_html().as_bytes())?;
    Ok(zip.finish()?.into_inner())
}

/// The fmi3 names `library` lacks (empty: a build of this crate's FMU binary).
pub fn missing_exports(library: &[u8]) -> Vec<&'static str> {
    super::exports::EXPORTED_FUNCTIONS
        .iter()
        .copied()
        .filter(|name| {
            let mut needle = name.as_bytes().to_vec();
            needle.push(0);
            !library
                .windows(needle.len())
                .any(|w| w == needle.as_slice())
        })
        .collect()
}
