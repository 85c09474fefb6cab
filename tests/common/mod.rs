//! Helpers shared by the test crates.

use std::process::Command;

/// Run the `walkcycle` binary: exit code (-1 when killed by a signal), stdout, stderr.
pub fn cli(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_walkcycle"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A JSON array of strings as string slices (e.g. a diagnosis's `final_effects`).
#[allow(dead_code)]
pub fn strings(v: &serde_json::Value) -> Vec<&str> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|e| e.as_str().unwrap_or_else(|| panic!("not a string: {e}")))
        .collect()
}

/// A C ABI `wc_*_json(path, options, &out)` call as a test sees it: the status and
/// either the document or, when none came back, the thread's error message.
#[allow(dead_code)]
pub fn c_json_document(
    call: unsafe extern "C" fn(
        *const std::ffi::c_char,
        *const std::ffi::c_char,
        *mut *mut std::ffi::c_char,
    ) -> std::ffi::c_int,
    path: &std::path::Path,
    options: &str,
) -> (i32, String) {
    use std::ffi::{CStr, CString};
    let p = CString::new(path.to_str().unwrap()).unwrap();
    let o = CString::new(options).unwrap();
    let mut out = std::ptr::null_mut();
    // SAFETY: valid C strings and an out pointer, as the functions' contract asks.
    let rc = unsafe { call(p.as_ptr(), o.as_ptr(), &mut out) };
    if out.is_null() {
        let msg = unsafe { CStr::from_ptr(walkcycle::capi::wc_last_error_message()) };
        return (rc, msg.to_string_lossy().into_owned());
    }
    let text = unsafe { CStr::from_ptr(out) }
        .to_string_lossy()
        .into_owned();
    unsafe { walkcycle::capi::wc_string_free(out) };
    (rc, text)
}
