//! The EXR and Radiance loaders: every layout and compression we promise,
//! clear errors on bad files, and never a panic on truncated or corrupted ones.

use crate::common;

use std::path::{Path, PathBuf};

use common::{asset_maps, load_asset_map};
use exr::prelude::{
    AnyChannel, AnyChannels, Blocks, Compression, Encoding, FlatSamples, Image as ExrImage, Layer,
    LayerAttributes, LineOrder, SmallVec, Vec2, WritableImage, f16,
};
use mediancut_core::EnvMap;
use mediancut_core::envmap::{EnvMapError, EnvMapWarning};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mediancut-loaders-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The value our synthetic maps hold at (x, y), channel c.
fn value(x: usize, y: usize, c: usize) -> f32 {
    0.25 + (x as f32 * 0.5) + (y as f32 * 2.0) + c as f32 * 0.125
}

fn write_exr(
    path: &Path,
    (w, h): (usize, usize),
    channels: &[&str],
    sample: &str,
    compression: Compression,
    blocks: Blocks,
) {
    let list: Vec<AnyChannel<FlatSamples>> = channels
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let values = (0..w * h).map(|i| value(i % w, i / w, c));
            let samples = match sample {
                "f16" => FlatSamples::F16(values.map(f16::from_f32).collect()),
                "f32" => FlatSamples::F32(values.collect()),
                "u32" => FlatSamples::U32(values.map(|v| v as u32).collect()),
                other => panic!("{other}"),
            };
            AnyChannel::new(*name, samples)
        })
        .collect();
    let encoding = Encoding {
        compression,
        blocks,
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new(
        (w, h),
        LayerAttributes::named("map"),
        encoding,
        AnyChannels::sort(SmallVec::from_vec(list)),
    );
    ExrImage::from_layer(layer)
        .write()
        .to_file(path)
        .unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
}

#[test]
fn exr_layouts_and_compressions_load() {
    let (w, h) = (64, 32);
    let compressions = [
        ("none", Compression::Uncompressed, 0.0),
        ("rle", Compression::RLE, 0.0),
        ("zip1", Compression::ZIP1, 0.0),
        ("zip16", Compression::ZIP16, 0.0),
        ("piz", Compression::PIZ, 0.0),
        ("pxr24", Compression::PXR24, 1e-2),
        ("b44", Compression::B44, 5e-2),
        ("dwaa", Compression::DWAA(None), 5e-2),
        ("dwab", Compression::DWAB(None), 5e-2),
    ];
    let blocks = [
        ("scan", Blocks::ScanLines),
        ("tiled", Blocks::Tiles(Vec2(16, 16))),
    ];
    for (cname, compression, tolerance) in compressions {
        for (bname, block) in blocks {
            for sample in ["f16", "f32"] {
                let path = scratch(&format!("rgba_{cname}_{bname}_{sample}.exr"));
                write_exr(
                    &path,
                    (w, h),
                    &["R", "G", "B", "A"],
                    sample,
                    compression,
                    block,
                );
                let map = EnvMap::load(&path).unwrap_or_else(|e| panic!("{e}"));
                assert_eq!((map.width(), map.height()), (w as u32, h as u32));
                for (x, y) in [(0, 0), (5, 3), (63, 31), (20, 17)] {
                    let t = map.texel(x as u32, y as u32);
                    for c in 0..3 {
                        let expect = value(x, y, c);
                        let tol = (tolerance as f32).max(1e-3) * expect.abs();
                        assert!(
                            (t[c] - expect).abs() <= tol,
                            "{}: ({x},{y}) channel {c}: {} vs {expect}",
                            path.display(),
                            t[c]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn exr_rgb_luminance_and_uint_channels_load() {
    let (w, h) = (32, 16);
    let path = scratch("rgb.exr");
    write_exr(
        &path,
        (w, h),
        &["B", "G", "R"],
        "f32",
        Compression::ZIP16,
        Blocks::ScanLines,
    );
    let map = EnvMap::load(&path).unwrap();
    // Channels are stored sorted (B, G, R); they are matched by name.
    assert_eq!(
        map.texel(3, 2),
        [value(3, 2, 2), value(3, 2, 1), value(3, 2, 0)]
    );

    let path = scratch("y.exr");
    write_exr(
        &path,
        (w, h),
        &["Y"],
        "f16",
        Compression::PIZ,
        Blocks::ScanLines,
    );
    let map = EnvMap::load(&path).unwrap();
    let y = value(7, 5, 0);
    let t = map.texel(7, 5);
    assert!((t[0] - y).abs() < 1e-2 && t[0] == t[1] && t[1] == t[2]);

    let path = scratch("u32.exr");
    write_exr(
        &path,
        (w, h),
        &["R", "G", "B"],
        "u32",
        Compression::RLE,
        Blocks::ScanLines,
    );
    let map = EnvMap::load(&path).unwrap();
    assert_eq!(map.texel(10, 3)[0], value(10, 3, 0).floor());

    let path = scratch("depth.exr");
    write_exr(
        &path,
        (w, h),
        &["Z", "mask"],
        "f32",
        Compression::ZIP16,
        Blocks::ScanLines,
    );
    match EnvMap::load(&path) {
        Err(EnvMapError::NoColorChannels { found, .. }) => assert!(found.contains('Z')),
        other => panic!("expected NoColorChannels, got {other:?}"),
    }
}

#[test]
fn radiance_hdr_flat_and_rle_load() {
    // The image crate's encoder writes RLE scanlines for widths 8..=32767
    // and flat ones otherwise; both are read back.
    for (w, h) in [(64u32, 32u32), (4, 2)] {
        let pixels: Vec<::image::Rgb<f32>> = (0..(w * h) as usize)
            .map(|i| ::image::Rgb([value(i % w as usize, i / w as usize, 0), 1.0, 0.5]))
            .collect();
        let path = scratch(&format!("map_{w}.hdr"));
        let file = std::fs::File::create(&path).unwrap();
        ::image::codecs::hdr::HdrEncoder::new(file)
            .encode(&pixels, w as usize, h as usize)
            .unwrap();
        let map = EnvMap::load(&path).unwrap();
        assert_eq!((map.width(), map.height()), (w, h));
        let expect = value(3, 1, 0);
        // RGBE keeps 8 bits of mantissa.
        assert!((map.texel(3, 1)[0] - expect).abs() < expect * 0.01);
    }
}

#[test]
fn bad_files_give_errors_that_name_them() {
    let path = scratch("not_a_map.txt");
    std::fs::write(&path, "hello, I am text").unwrap();
    let err = EnvMap::load(&path).unwrap_err();
    assert!(matches!(err, EnvMapError::UnknownFormat { .. }));
    assert!(err.to_string().contains("not_a_map.txt"), "{err}");

    let err = EnvMap::load(scratch("missing.exr")).unwrap_err();
    assert!(matches!(err, EnvMapError::Io { .. }) && err.to_string().contains("missing.exr"));

    let path = scratch("empty.hdr");
    std::fs::write(&path, b"").unwrap();
    assert!(EnvMap::load(&path).is_err());

    // A header that claims 200000 x 100000 pixels is refused before allocating.
    let path = scratch("huge.hdr");
    std::fs::write(
        &path,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 200000\n",
    )
    .unwrap();
    let err = EnvMap::load(&path).unwrap_err();
    assert!(matches!(err, EnvMapError::TooLarge { .. }), "{err}");
    assert!(err.to_string().contains("huge.hdr"));
}

#[test]
fn maps_that_are_not_two_to_one_load_with_a_warning() {
    let path = scratch("square.exr");
    write_exr(
        &path,
        (32, 32),
        &["R", "G", "B"],
        "f32",
        Compression::ZIP16,
        Blocks::ScanLines,
    );
    let map = EnvMap::load(&path).unwrap();
    assert!(map.warnings.contains(&EnvMapWarning::NotTwoToOne {
        width: 32,
        height: 32
    }));
}

/// Truncate and corrupt a file in many ways; every decode is an error or a
/// map, never a panic.
fn mangle_and_decode(path: &Path, bytes: &[u8]) {
    let mut cases: Vec<Vec<u8>> = Vec::new();
    for frac in [0.0, 0.01, 0.1, 0.3, 0.5, 0.9, 0.999] {
        cases.push(bytes[..(bytes.len() as f64 * frac) as usize].to_vec());
    }
    let mut state = 0x9e3779b97f4a7c15u64;
    for k in 0..24 {
        let mut b = bytes.to_vec();
        for _ in 0..(1 + k * 4) {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Most corruption near the header, where it hurts most.
            let limit = if k % 2 == 0 {
                b.len().min(2048)
            } else {
                b.len()
            };
            let i = (state as usize) % limit;
            b[i] = (state >> 32) as u8;
        }
        cases.push(b);
    }
    for case in cases {
        let result = std::panic::catch_unwind(|| EnvMap::decode(path, &case));
        assert!(result.is_ok(), "{}: decode panicked", path.display());
    }
}

#[test]
fn truncated_and_corrupted_synthetic_files_never_panic() {
    let path = scratch("mangle.exr");
    write_exr(
        &path,
        (64, 32),
        &["R", "G", "B", "A"],
        "f16",
        Compression::PIZ,
        Blocks::Tiles(Vec2(16, 16)),
    );
    mangle_and_decode(&path, &std::fs::read(&path).unwrap());
    let path = scratch("mangle_zip.exr");
    write_exr(
        &path,
        (64, 32),
        &["R", "G", "B"],
        "f32",
        Compression::ZIP16,
        Blocks::ScanLines,
    );
    mangle_and_decode(&path, &std::fs::read(&path).unwrap());
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn every_shared_map_loads() {
    for path in asset_maps() {
        let map = load_asset_map(&path);
        assert_eq!(map.width(), 2 * map.height(), "{}", path.display());
        let integral = map.integral();
        assert!(
            integral.iter().all(|c| c.is_finite() && *c > 0.0),
            "{}: {integral:?}",
            path.display()
        );
        println!(
            "{}: {}x{}, integral {integral:?}, warnings {:?}",
            path.display(),
            map.width(),
            map.height(),
            map.warnings
        );
    }
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn truncated_and_corrupted_shared_maps_never_panic() {
    for path in asset_maps() {
        let bytes = std::fs::read(&path).unwrap();
        mangle_and_decode(&path, &bytes);
    }
}
