//! What the C ABI tests share.

use std::ptr::null_mut;

use usde_ffi::usde_last_error;

/// The thread's last error message, read as C reads it (its length first, then the text).
pub fn last_error() -> String {
    let n = unsafe { usde_last_error(null_mut(), 0) };
    let mut buf = vec![0 as std::ffi::c_char; n + 1];
    unsafe { usde_last_error(buf.as_mut_ptr(), buf.len()) };
    unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}
