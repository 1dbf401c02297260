//! Helpers shared by the core integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use mediancut_core::EnvMap;

/// The shared assets folder, from `MEDIANCUT_ASSETS`. Tests that need it are
/// `#[ignore]`d; when they are asked to run, a missing folder is a failure.
pub fn assets() -> PathBuf {
    let dir = std::env::var_os("MEDIANCUT_ASSETS").expect(
        "MEDIANCUT_ASSETS is not set: point it at the shared assets folder (../shared/assets)",
    );
    let dir = PathBuf::from(dir);
    assert!(dir.join("env").is_dir(), "{}/env is missing", dir.display());
    dir
}

/// Every environment map in the assets folder.
pub fn asset_maps() -> Vec<PathBuf> {
    let mut maps: Vec<PathBuf> = std::fs::read_dir(assets().join("env"))
        .expect("read the env assets folder")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("exr" | "hdr")))
        .collect();
    maps.sort();
    assert!(
        maps.len() >= 3,
        "expected the shared env maps, found {maps:?}"
    );
    maps
}

pub fn load_asset_map(path: &std::path::Path) -> EnvMap {
    EnvMap::load(path).unwrap_or_else(|e| panic!("{e}"))
}

/// A small deterministic generator (PCG32), so tests never flake.
pub struct Pcg(u64);

impl Pcg {
    pub fn new(seed: u64) -> Self {
        Pcg(seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407))
    }
    pub fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }
    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 / (1u32 << 24) as f32
    }
    pub fn next_f64(&mut self) -> f64 {
        self.next_u32() as f64 / 4294967296.0
    }
    /// A uniformly distributed unit vector.
    pub fn unit_vector(&mut self) -> glam::DVec3 {
        let z = 1.0 - 2.0 * self.next_f64();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * std::f64::consts::PI * self.next_f64();
        glam::DVec3::new(r * phi.cos(), z, r * phi.sin())
    }
}

/// A two-sided gradient: bright toward +X and the zenith, dim elsewhere, in colour.
pub fn gradient_map(w: u32, h: u32) -> EnvMap {
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let u = (x as f32 + 0.5) / w as f32;
            let v = (y as f32 + 0.5) / h as f32;
            let s =
                0.05 + 4.0 * (1.0 - v).powi(2) + 2.0 * (std::f32::consts::TAU * u).sin().max(0.0);
            [s, 0.7 * s, 0.4 * s + 0.1]
        })
        .collect();
    EnvMap::from_texels("gradient", w, h, texels)
}

/// A fresh, empty scratch folder for one test (`name`) of this process.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mediancut-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One PNG chunk: length, kind, data and CRC-32.
pub fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    fn crc32(data: &[u8]) -> u32 {
        let mut crc = 0xffff_ffffu32;
        for &b in data {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xedb8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }
    let mut typed = kind.to_vec();
    typed.extend(data);
    let mut chunk = (data.len() as u32).to_be_bytes().to_vec();
    chunk.extend(&typed);
    chunk.extend(crc32(&typed).to_be_bytes());
    chunk
}

/// A PNG signature and header claiming `width x height` RGBA8 pixels, and
/// nothing else (callers add chunks).
pub fn png_header(width: u32, height: u32) -> Vec<u8> {
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut png = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    png.extend(png_chunk(b"IHDR", &ihdr));
    png
}
