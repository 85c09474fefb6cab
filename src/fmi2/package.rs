//! The .fmu archive: modelDescription.xml, the binary under binaries/<platform>/ and
//! documentation/index.html, written with the zip crate (entries dated 1980-01-01,
//! so the same inputs give the same bytes).

use super::model_description::{self, MODEL_IDENTIFIER, guid};
use super::variables::{table_row, variables};
use std::io::{Cursor, Write};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

/// Source of documentation/index.html; `{{VARIABLES}}`, `{{EXAMPLE}}`, `{{GUID}}` and
/// `{{VERSION}}` are filled in.
pub const DOC_TEMPLATE: &str = include_str!("../../fmu/documentation/index.html");

/// The worked co-simulation example (an fmpy script; tests/fmu runs it).
pub const EXAMPLE: &str = include_str!("../../fmu/cosim_example.py");

/// The FMI platform folder and the file names of the built library and of the FMU's binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Platform {
    pub folder: &'static str,
    pub cargo_library: &'static str,
    pub fmu_binary_ext: &'static str,
}

impl Platform {
    /// Where an FMI 2.0 archive keeps the binary of `model_identifier`.
    pub fn binary(&self, model_identifier: &str) -> String {
        format!(
            "binaries/{}/{model_identifier}.{}",
            self.folder, self.fmu_binary_ext
        )
    }
}

/// The platform this packager was built for (the library is built for the same).
pub fn host_platform() -> Option<Platform> {
    let (folder, cargo_library, fmu_binary_ext) =
        if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
            ("linux64", "libwalkcycle.so", "so")
        } else if cfg!(all(target_os = "linux", target_arch = "x86")) {
            ("linux32", "libwalkcycle.so", "so")
        } else if cfg!(all(target_os = "macos", target_pointer_width = "64")) {
            ("darwin64", "libwalkcycle.dylib", "dylib")
        } else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
            ("win64", "walkcycle.dll", "dll")
        } else {
            return None;
        };
    Some(Platform {
        folder,
        cargo_library,
        fmu_binary_ext,
    })
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The variables as an HTML table.
pub fn variables_html() -> String {
    let mut s = String::from(
        "<table>\n<thead><tr><th>name</th><th>vr</th><th>type</th><th>causality</th>\
         <th>variability</th><th>unit</th><th>start</th><th>description</th></tr></thead>\n<tbody>\n",
    );
    for v in variables() {
        let [name, rest @ ..] = table_row(v).map(|c| html_escape(&c));
        s += &format!(
            "<tr><td><code>{name}</code></td><td>{}</td></tr>\n",
            rest.join("</td><td>")
        );
    }
    s + "</tbody>\n</table>"
}

pub fn documentation_html() -> String {
    DOC_TEMPLATE
        .replace("{{VARIABLES}}", &variables_html())
        .replace("{{EXAMPLE}}", &html_escape(EXAMPLE))
        .replace("{{GUID}}", guid())
        .replace("{{VERSION}}", env!("CARGO_PKG_VERSION"))
}

/// The archive's bytes, with `library` (the built cdylib) as the FMU's binary.
pub fn build_fmu(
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

/// An .fmu archive: `model_description`, `library` at `binary` and
/// documentation/index.html (the walker's FMI 2.0 and 3.0 builds and the knee
/// controller differ only in these).
pub fn archive(
    model_description: &str,
    binary: &str,
    library: &[u8],
    documentation_html: &str,
) -> zip::result::ZipResult<Vec<u8>> {
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let text = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .unix_permissions(0o644);
    zip.start_file("modelDescription.xml", text)?;
    zip.write_all(model_description.as_bytes())?;
    zip.start_file(binary, text.unix_permissions(0o755))?;
    zip.write_all(library)?;
    zip.start_file("documentation/index.html", text)?;
    zip.write_all(documentation_html.as_bytes())?;
    Ok(zip.finish()?.into_inner())
}

/// Does `library` look like a build of this crate's FMU binary (exports every fmi2 name)?
pub fn missing_exports(library: &[u8]) -> Vec<&'static str> {
    missing_names(library, super::exports::EXPORTED_FUNCTIONS)
}

/// The `names` that `library` does not contain as NUL-terminated symbol names.
pub fn missing_names(library: &[u8], names: &[&'static str]) -> Vec<&'static str> {
    names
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
