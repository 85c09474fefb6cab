//! The EVENT group of a C3D file, read from the parameter section directly.
//!
//! c3dio 0.8.0 takes event times from the header's 18 event slots and keeps the
//! `EVENT:LABELS` only when the header flags label support, so a Vicon file's events
//! (times in `EVENT:TIMES`, minutes and seconds) come out as unlabelled zeros. This module
//! reads `EVENT:LABELS`, `EVENT:CONTEXTS` and `EVENT:TIMES` from the parameter records
//! (C3D user guide, "The parameter section"): each record is a name length (i8, negative
//! when locked), a group id (i8, negative for a group, the owning group's id for a
//! parameter), the name, an i16 offset to the next record, then for a parameter its type
//! (−1 char, 1 byte, 2 i16, 4 f32), dimensions and data.

use std::collections::HashMap;

/// The EVENT group's three arrays (empty where the file has none).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EventParameters {
    pub labels: Vec<String>,
    pub contexts: Vec<String>,
    /// Seconds on the file's clock (minutes × 60 + seconds).
    pub times_s: Vec<f64>,
}

/// Why the parameter section could not be read.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterRecordError {
    /// Byte offset of the record in the file.
    pub offset: usize,
    pub what: &'static str,
}

#[derive(Clone, Copy)]
enum Processor {
    Intel,
    Dec,
    Mips,
}

struct Record<'a> {
    kind: i8,
    dims: Vec<usize>,
    data: &'a [u8],
}

/// The parameter section: the processor, the groups by id and the parameters.
struct Section<'a> {
    processor: Processor,
    start: usize,
    groups: HashMap<i8, String>,
    params: Vec<(i8, String, Record<'a>)>,
}

impl<'a> Section<'a> {
    /// The parameter `group:name`, if the file has it.
    fn find(&self, group: &str, name: &str) -> Option<&Record<'a>> {
        let id = self.groups.iter().find(|(_, n)| *n == group)?.0;
        self.params
            .iter()
            .find(|(i, n, _)| i == id && n == name)
            .map(|(_, _, r)| r)
    }
}

impl Processor {
    /// A 4-byte float as this processor stores it.
    fn float(self, b: [u8; 4]) -> f64 {
        match self {
            Processor::Intel => f32::from_le_bytes(b) as f64,
            Processor::Mips => f32::from_be_bytes(b) as f64,
            // DEC F-floating: the 16-bit halves swapped, exponent bias 128 not 127.
            Processor::Dec => f32::from_le_bytes([b[2], b[3], b[0], b[1]]) as f64 / 4.0,
        }
    }
}

/// A float parameter's values (empty when the file has no such parameter or it is not
/// made of floats): e.g. Vicon's `PROCESSING:Bodymass`. Names are matched in upper case.
pub fn read_float_parameter(
    bytes: &[u8],
    group: &str,
    name: &str,
) -> Result<Vec<f64>, ParameterRecordError> {
    let section = parameter_section(bytes)?;
    Ok(match section.find(group, name) {
        Some(r) if r.kind == 4 => r
            .data
            .chunks_exact(4)
            .map(|b| section.processor.float(b.try_into().expect("chunks of 4")))
            .collect(),
        _ => Vec::new(),
    })
}

/// A character parameter as one trimmed string per entry (empty when the file has no
/// such parameter or it is not made of characters): e.g. Vicon's `EMG:SIDE`.
pub fn read_string_parameter(
    bytes: &[u8],
    group: &str,
    name: &str,
) -> Result<Vec<String>, ParameterRecordError> {
    let section = parameter_section(bytes)?;
    Ok(section.find(group, name).map(strings).unwrap_or_default())
}

fn strings(r: &Record) -> Vec<String> {
    if r.kind != -1 || r.dims.is_empty() {
        return Vec::new();
    }
    let width = r.dims[0].max(1);
    r.data
        .chunks(width)
        .map(|c| String::from_utf8_lossy(c).trim().to_string())
        .collect()
}

/// Read the EVENT group from a whole C3D file's bytes.
pub fn read_event_parameters(bytes: &[u8]) -> Result<EventParameters, ParameterRecordError> {
    let section = parameter_section(bytes)?;
    let (processor, start) = (section.processor, section.start);
    let err = |offset, what| ParameterRecordError { offset, what };
    let find = |name: &str| section.find("EVENT", name);
    let float = |b: &[u8]| processor.float(b.try_into().expect("chunks of 4"));
    let times_s = match find("TIMES") {
        Some(r) if r.kind == 4 && r.dims.first() == Some(&2) => r
            .data
            .chunks_exact(8)
            .map(|mt| float(&mt[0..4]) * 60.0 + float(&mt[4..8]))
            .collect(),
        Some(_) => return Err(err(start, "EVENT:TIMES is not a 2×N array of floats")),
        None => Vec::new(),
    };
    Ok(EventParameters {
        labels: find("LABELS").map(strings).unwrap_or_default(),
        contexts: find("CONTEXTS").map(strings).unwrap_or_default(),
        times_s,
    })
}

/// Walk the parameter records of a whole C3D file's bytes.
fn parameter_section(bytes: &[u8]) -> Result<Section<'_>, ParameterRecordError> {
    let err = |offset, what| ParameterRecordError { offset, what };
    let start = match bytes.first() {
        Some(&b) if b >= 1 => (b as usize - 1) * 512,
        _ => return Err(err(0, "the header names no parameter block")),
    };
    let processor = match bytes.get(start + 3) {
        Some(84) => Processor::Intel,
        Some(85) => Processor::Dec,
        Some(86) => Processor::Mips,
        _ => return Err(err(start + 3, "unknown processor type")),
    };
    let blocks = *bytes.get(start + 2).ok_or(err(start + 2, "truncated"))? as usize;
    let end = (start + blocks * 512).min(bytes.len());
    let i16_at = |at: usize| -> Option<i16> {
        let b: [u8; 2] = bytes.get(at..at + 2)?.try_into().ok()?;
        Some(match processor {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        })
    };

    let mut groups: HashMap<i8, String> = HashMap::new();
    let mut params: Vec<(i8, String, Record)> = Vec::new();
    let mut at = start + 4;
    while at + 2 <= end {
        let name_len = (bytes[at] as i8).unsigned_abs() as usize;
        let id = bytes[at + 1] as i8;
        if name_len == 0 || id == 0 {
            break;
        }
        let name_at = at + 2;
        let name = bytes
            .get(name_at..name_at + name_len)
            .ok_or(err(at, "record name past the end of the file"))?;
        let name = String::from_utf8_lossy(name).trim().to_ascii_uppercase();
        let offset_at = name_at + name_len;
        let next = i16_at(offset_at).ok_or(err(at, "record offset past the end of the file"))?;
        if id < 0 {
            groups.insert(-id, name);
        } else {
            let body = offset_at + 2;
            let kind = *bytes.get(body).ok_or(err(at, "truncated record"))? as i8;
            let ndims = *bytes.get(body + 1).ok_or(err(at, "truncated record"))? as usize;
            let dims: Vec<usize> = bytes
                .get(body + 2..body + 2 + ndims)
                .ok_or(err(at, "truncated dimensions"))?
                .iter()
                .map(|&d| d as usize)
                .collect();
            let size = kind.unsigned_abs() as usize * dims.iter().product::<usize>();
            let data_at = body + 2 + ndims;
            let data = bytes
                .get(data_at..data_at + size)
                .ok_or(err(at, "parameter data past the end of the file"))?;
            params.push((id, name, Record { kind, dims, data }));
        }
        if next <= 0 {
            break;
        }
        at = offset_at + next as usize;
    }

    Ok(Section {
        processor,
        start,
        groups,
        params,
    })
}
