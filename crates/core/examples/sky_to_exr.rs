//! Write the built-in sky (the map every command uses without `--env`) as a
//! linear OpenEXR, for renderers that need the map as a file:
//! `scripts/mitsuba-equal-time.py` lights Mitsuba 3's scene with it.
//!
//! Usage: cargo run --release --example sky_to_exr -- [WIDTH] OUT.exr
//! (WIDTH defaults to 1024, the built-in sky's width in mediancut).

use std::path::PathBuf;

use mediancut_core::image::Image;
use mediancut_core::sky::default_sky;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (width, out) = match args.as_slice() {
        [out] => (1024, out),
        [width, out] => (width.parse()?, out),
        _ => return Err("usage: sky_to_exr [WIDTH] OUT.exr".into()),
    };
    Image::from_env_map(&default_sky(width)).write_exr(&PathBuf::from(out))?;
    Ok(())
}
