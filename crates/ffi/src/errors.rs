//! Errors at the boundary: the result codes, the last error's message per thread, and the
//! guard every call runs in (it catches panics, so none crosses into C).

use std::cell::RefCell;
use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The outcome of every fallible call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_result {
    /// Success.
    Ok = 0,
    /// A required pointer was NULL.
    NullPointer = 1,
    /// A parameter was refused (non-positive `k`, NaN, a gain not positive definite, ...).
    InvalidArgument = 2,
    /// An array length did not match the arm's joint count.
    DimensionMismatch = 3,
    /// The URDF could not be read or used.
    Urdf = 4,
    /// A panic inside usde was caught (a bug: please report it).
    Panic = 5,
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// A failure: its code and one-line message.
pub(crate) struct Failure(pub(crate) usde_result, pub(crate) String);

impl From<usde_core::error::Error> for Failure {
    fn from(e: usde_core::error::Error) -> Self {
        let code = match e {
            usde_core::error::Error::DimensionMismatch { .. } => usde_result::DimensionMismatch,
            _ => usde_result::InvalidArgument,
        };
        // The feedback gain `K` is the config's `gains` field: name it as C spells it.
        Failure(code, e.renamed("K", "gains").to_string())
    }
}

pub(crate) fn invalid(message: String) -> Failure {
    Failure(usde_result::InvalidArgument, message)
}

pub(crate) fn null(what: &str) -> Failure {
    Failure(usde_result::NullPointer, format!("`{what}` is NULL"))
}

/// Runs `f`, catching panics; records the message of a failure.
pub(crate) fn guard(f: impl FnOnce() -> Result<(), Failure>) -> usde_result {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => usde_result::Ok,
        Ok(Err(Failure(code, message))) => {
            set_error(message);
            code
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            set_error(format!(
                "a panic inside usde was caught (a bug: please report it): {what}"
            ));
            usde_result::Panic
        }
    }
}

/// The panic guard every call runs in, for tests of the panic path only (not in the header):
/// `f` may panic, and the result and `usde_last_error` are what a C caller would see.
#[doc(hidden)]
pub fn guarded_for_tests(f: impl FnOnce() -> Result<(), String>) -> usde_result {
    guard(|| f().map_err(invalid))
}

/// Keeps `message` as the thread's last error, made safe to print: what it echoes from an input
/// (a URDF's names) has its control bytes spelled as escapes, and it is cut to a screen
/// (`usde_urdf::words::for_people`, as the CLI and Python print theirs).
pub(crate) fn set_error(message: String) {
    LAST_ERROR.with(|e| *e.borrow_mut() = usde_urdf::words::for_people(&message));
}

/// `text`, NUL-terminated and truncated to at most `len - 1` bytes at a character's boundary
/// (never inside a UTF-8 sequence), into `buf`; its full length.
///
/// # Safety
/// `buf` is NULL or has room for `len` bytes.
pub(crate) unsafe fn write_text(text: &str, buf: *mut c_char, len: usize) -> usize {
    if !buf.is_null() && len > 0 {
        let mut n = text.len().min(len - 1);
        while !text.is_char_boundary(n) {
            n -= 1;
        }
        // SAFETY: buf has room for len >= n + 1 bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr().cast::<c_char>(), buf, n);
            buf.add(n).write(0);
        }
    }
    text.len()
}

/// The message of this thread's last error, NUL-terminated and truncated to `len` bytes, into
/// `buf`; returns the full message length (without the NUL), as `snprintf` does. `buf` may be
/// NULL with `len` 0 to ask for the length.
///
/// # Safety
/// `buf` is NULL or has room for `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn usde_last_error(buf: *mut c_char, len: usize) -> usize {
    // SAFETY: the caller's promise, passed on.
    LAST_ERROR.with(|e| unsafe { write_text(&e.borrow(), buf, len) })
}
