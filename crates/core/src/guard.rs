//! The last guard around third-party decoders (EXR, Radiance, glTF): they
//! promise not to panic on bad input, and our checks run first, but a
//! damaged file that still breaks that promise must become an error that
//! names the file, not a crash, and not a panic message on the terminal.

use std::cell::Cell;
use std::panic::{self, UnwindSafe};
use std::sync::Once;

thread_local! {
    /// Whether this thread is inside [`catch_panic`].
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

/// Run `decode`, turning a panic inside it into `Err(message)`. Nothing is
/// printed for it (the caller reports the error); panics elsewhere, on this
/// thread or others, are reported as before.
pub fn catch_panic<T>(decode: impl FnOnce() -> T + UnwindSafe) -> Result<T, String> {
    // One hook for the process, installed once: quiet only for a thread
    // inside a guard, the previous hook for every other panic.
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(Cell::get) {
                previous(info);
            }
        }));
    });
    let outer = GUARDED.with(|g| g.replace(true));
    let result = panic::catch_unwind(decode);
    GUARDED.with(|g| g.set(outer));
    result.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into())
    })
}
