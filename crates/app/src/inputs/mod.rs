//! What every command and the viewer share: the arguments ([`args`]),
//! reading the scene and the map ([`load`]), output checks ([`outputs`]),
//! and timing. One home, so that `render`, `compare`, `lights` and `view`
//! behave alike.

pub mod args;
pub mod load;
pub mod outputs;

use std::time::Instant;

pub use args::*;
pub use load::*;
pub use outputs::*;

/// Time a step: its result and how long it took, in milliseconds.
pub fn timed<T>(step: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let value = step();
    (value, ms(t))
}

pub fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
