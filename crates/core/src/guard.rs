//! The last guard around third-party decoders (EXR, Radiance, glTF): they
//! promise not to panic on bad input, and our checks run first, but a
//! damaged file that still breaks that promise must become an error that
//! names the file, not a crash, and not a panic message on the terminal.

use std::panic::{self, UnwindSafe};

/// Run `decode`, turning a panic inside it into `Err(message)`. The panic
/// hook is silenced meanwhile, so that nothing is printed: the caller
/// reports the error.
pub fn catch_panic<T>(decode: impl FnOnce() -> T + UnwindSafe) -> Result<T, String> {
    let previous = panic::take_hook();
    panic::set_hook(Box::new(|_| {}));
    let result = panic::catch_unwind(decode);
    panic::set_hook(previous);
    result.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into())
    })
}
