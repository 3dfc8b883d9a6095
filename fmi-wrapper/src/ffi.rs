//! Small helpers shared by the C adapters.

use crate::instance::{Core, Fail, St, Status, INSTANCE_MAGIC, R};
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".into()
    }
}

/// CString from arbitrary text (interior NULs replaced).
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).unwrap_or_default()
}

/// Borrow a C string; `Err` if NULL or not UTF-8.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that outlives `'a`.
pub unsafe fn str_arg<'a>(p: *const c_char, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    CStr::from_ptr(p)
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// Borrow `n` elements; `Err` if the pointer is NULL while `n > 0` or `n` is absurd.
///
/// # Safety
/// `p` is NULL or points to `n` initialized elements that outlive `'a`.
pub unsafe fn slice_arg<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL but its length is {n}"));
    }
    if n > (isize::MAX as usize) / std::mem::size_of::<T>().max(1) {
        return Err(format!("{what}: length {n} is too large"));
    }
    Ok(std::slice::from_raw_parts(p, n))
}

/// Mutable variant of [`slice_arg`].
///
/// # Safety
/// `p` is NULL or points to `n` writable elements, not aliased, that outlive `'a`.
pub unsafe fn slice_mut_arg<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL but its length is {n}"));
    }
    if n > (isize::MAX as usize) / std::mem::size_of::<T>().max(1) {
        return Err(format!("{what}: length {n} is too large"));
    }
    Ok(std::slice::from_raw_parts_mut(p, n))
}

/// Run `f` on the instance behind `c`: NULL/foreign pointer → Error,
/// Fatal state → Error, panic → Fatal (instance moves to Fatal state).
///
/// # Safety
/// `c` is NULL or a pointer returned by this library's Instantiate and not yet freed
/// (the magic number catches most other pointers, but cannot make them safe).
pub unsafe fn with_core(
    c: *mut c_void,
    fname: &'static str,
    f: impl FnOnce(&mut Core) -> R,
) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    let p = c as *mut Core;
    let r = catch_unwind(AssertUnwindSafe(|| {
        let core = &mut *p;
        if core.magic != INSTANCE_MAGIC {
            return Err(Fail(Status::Error));
        }
        if core.st == St::Fatal {
            return Err(core.fail(
                fname,
                "the instance is in the Fatal state; only FreeInstance is allowed",
            ));
        }
        core.trace(|| fname.to_string());
        f(core)
    }));
    match r {
        Ok(Ok(())) => Status::Ok,
        Ok(Err(Fail(s))) => s,
        Err(payload) => {
            let msg = format!("panic: {}", panic_message(&*payload));
            let _ = catch_unwind(AssertUnwindSafe(|| {
                let core = &mut *p;
                core.fatal(fname, &msg);
            }));
            // make sure the state is Fatal even if logging panicked
            let _ = catch_unwind(AssertUnwindSafe(|| (*p).st = St::Fatal));
            Status::Fatal
        }
    }
}

/// Helper: map an argument error to a logged failure.
pub fn arg<T>(core: &Core, fname: &str, r: Result<T, String>) -> R<T> {
    r.map_err(|e| core.fail(fname, e))
}

/// Percent-decode and strip `file://` from an FMI 2.0 resource URI.
pub fn file_uri_to_path(uri: &str) -> Option<std::path::PathBuf> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        // file:///abs or file://localhost/abs
        r.strip_prefix("localhost").unwrap_or(r)
    } else {
        uri.strip_prefix("file:")?
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let h = std::str::from_utf8(&bytes[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            if let Some(b) = h {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let s = String::from_utf8(out).ok()?;
    Some(std::path::PathBuf::from(s))
}

#[cfg(test)]
mod tests {
    #[test]
    fn uri() {
        use super::file_uri_to_path as f;
        assert_eq!(
            f("file:///tmp/a%20b/resources").unwrap().to_str().unwrap(),
            "/tmp/a b/resources"
        );
        assert_eq!(f("file:/tmp/x").unwrap().to_str().unwrap(), "/tmp/x");
        assert_eq!(
            f("file://localhost/tmp/x").unwrap().to_str().unwrap(),
            "/tmp/x"
        );
        assert!(f("http://x").is_none());
    }
}
