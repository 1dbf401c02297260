//! Reading maps from files: OpenEXR (through `exr`) and Radiance `.hdr`
//! (through `image`), recognised by their first bytes; sizes checked from
//! the header before pixel memory is allocated.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use super::EnvMap;

/// The largest map we accept, in texels (16384 x 8192). Checked against the
/// file's header before any pixel memory is allocated.
pub const MAX_TEXELS: u64 = 16384 * 8192;
/// The largest width or height we accept.
pub const MAX_DIMENSION: u32 = 65536;

/// Errors from loading an environment map. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum EnvMapError {
    #[error("{path}: cannot read the file: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error(
        "{path}: unknown image format (expected an OpenEXR file or a Radiance .hdr file; the first bytes are neither)"
    )]
    UnknownFormat { path: PathBuf },
    #[error("{path}: not a valid OpenEXR file: {message}")]
    Exr { path: PathBuf, message: String },
    #[error("{path}: not a valid Radiance .hdr file: {message}")]
    Hdr { path: PathBuf, message: String },
    #[error(
        "{path}: the map is {width}x{height}; maps above {max} texels are refused (downsample it first)"
    )]
    TooLarge {
        path: PathBuf,
        width: u64,
        height: u64,
        max: u64,
    },
    #[error("{path}: the map has no pixels ({width}x{height})")]
    Empty {
        path: PathBuf,
        width: u32,
        height: u32,
    },
    #[error(
        "{path}: no usable colour channels (found {found}; expected R, G, B or a single Y channel)"
    )]
    NoColorChannels { path: PathBuf, found: String },
    #[error("{path}: the decoder failed unexpectedly on this file (it is probably corrupt)")]
    DecoderPanic { path: PathBuf },
}

impl EnvMap {
    /// Load an OpenEXR or Radiance .hdr map, recognised by its first bytes.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, EnvMapError> {
        let path = path.as_ref();
        let bytes = crate::files::read_regular_file(path).map_err(|error| EnvMapError::Io {
            path: path.to_owned(),
            error,
        })?;
        Self::decode(path, &bytes)
    }

    /// Decode a map from the bytes of a file; `path` only names it in errors.
    pub fn decode(path: &Path, bytes: &[u8]) -> Result<Self, EnvMapError> {
        // Third-party decoders promise not to panic; a corrupt file that breaks
        // that promise still becomes an error for our users.
        if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
            catch_decoder_panic(path, || decode_exr(path, bytes))
        } else if bytes.starts_with(b"#?") {
            catch_decoder_panic(path, || decode_hdr(path, bytes))
        } else {
            Err(EnvMapError::UnknownFormat {
                path: path.to_owned(),
            })
        }
    }
}

fn catch_decoder_panic(
    path: &Path,
    load: impl FnOnce() -> Result<EnvMap, EnvMapError> + std::panic::UnwindSafe,
) -> Result<EnvMap, EnvMapError> {
    crate::guard::catch_panic(load).unwrap_or_else(|_| {
        Err(EnvMapError::DecoderPanic {
            path: path.to_owned(),
        })
    })
}

fn check_size(path: &Path, width: u64, height: u64) -> Result<(), EnvMapError> {
    if width == 0 || height == 0 {
        return Err(EnvMapError::Empty {
            path: path.to_owned(),
            width: width as u32,
            height: height as u32,
        });
    }
    if width * height > MAX_TEXELS || width > MAX_DIMENSION as u64 || height > MAX_DIMENSION as u64
    {
        return Err(EnvMapError::TooLarge {
            path: path.to_owned(),
            width,
            height,
            max: MAX_TEXELS,
        });
    }
    Ok(())
}

fn decode_hdr(path: &Path, bytes: &[u8]) -> Result<EnvMap, EnvMapError> {
    use ::image::ImageDecoder;
    use ::image::codecs::hdr::HdrDecoder;

    let hdr_error = |e: ::image::ImageError| EnvMapError::Hdr {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let decoder = HdrDecoder::new(Cursor::new(bytes)).map_err(hdr_error)?;
    let meta = decoder.metadata();
    check_size(path, meta.width as u64, meta.height as u64)?;
    let (width, height) = (meta.width, meta.height);
    let mut bytes = vec![0u8; decoder.total_bytes() as usize];
    decoder.read_image(&mut bytes).map_err(hdr_error)?;
    let texels: Vec<[f32; 3]> = bytemuck_cast_rgb(&bytes);
    Ok(EnvMap::from_texels(
        path.display().to_string(),
        width,
        height,
        texels,
    ))
}

fn bytemuck_cast_rgb(bytes: &[u8]) -> Vec<[f32; 3]> {
    bytes
        .chunks_exact(12)
        .map(|c| {
            let f = |i: usize| f32::from_ne_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
            [f(0), f(4), f(8)]
        })
        .collect()
}

fn decode_exr(path: &Path, bytes: &[u8]) -> Result<EnvMap, EnvMapError> {
    use exr::prelude::*;

    let exr_error = |e: exr::error::Error| EnvMapError::Exr {
        path: path.to_owned(),
        message: e.to_string(),
    };
    // Read the header alone first, so that absurd sizes are refused before
    // any pixel memory is allocated.
    let meta = MetaData::read_from_buffered(Cursor::new(bytes), false).map_err(exr_error)?;
    let header = meta.headers.first().ok_or_else(|| EnvMapError::Exr {
        path: path.to_owned(),
        message: "the file has no layers".into(),
    })?;
    let size = header.layer_size;
    check_size(path, size.width() as u64, size.height() as u64)?;

    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(exr_error)?;
    let layer = &image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    check_size(path, width as u64, height as u64)?;
    let channels = &layer.channel_data.list;
    let short_name = |c: &AnyChannel<FlatSamples>| {
        let name = c.name.to_string();
        name.rsplit('.').next().unwrap_or("").to_ascii_uppercase()
    };
    let find = |wanted: &str| channels.iter().find(|c| short_name(c) == wanted);
    // Subsampled or short channels would not line up with the pixels.
    for c in channels.iter() {
        if c.sample_data.len() != width * height {
            return Err(EnvMapError::Exr {
                path: path.to_owned(),
                message: format!(
                    "channel {} holds {} samples for {}x{} pixels (subsampled channels are not supported)",
                    c.name,
                    c.sample_data.len(),
                    width,
                    height
                ),
            });
        }
    }
    let values =
        |c: &AnyChannel<FlatSamples>| -> Vec<f32> { c.sample_data.values_as_f32().collect() };
    let texel_count = width * height;
    let texels: Vec<[f32; 3]> = match (find("R"), find("G"), find("B"), find("Y")) {
        (Some(r), Some(g), Some(b), _) => {
            let (r, g, b) = (values(r), values(g), values(b));
            (0..texel_count).map(|i| [r[i], g[i], b[i]]).collect()
        }
        (_, _, _, Some(y)) => values(y).into_iter().map(|y| [y, y, y]).collect(),
        _ if channels.len() == 1 => values(&channels[0])
            .into_iter()
            .map(|y| [y, y, y])
            .collect(),
        _ => {
            let found: Vec<String> = channels.iter().map(|c| c.name.to_string()).collect();
            return Err(EnvMapError::NoColorChannels {
                path: path.to_owned(),
                found: if found.is_empty() {
                    "none".into()
                } else {
                    found.join(", ")
                },
            });
        }
    };
    if texels.len() != texel_count {
        return Err(EnvMapError::Exr {
            path: path.to_owned(),
            message: format!(
                "expected {texel_count} pixels, the channels hold {}",
                texels.len()
            ),
        });
    }
    Ok(EnvMap::from_texels(
        path.display().to_string(),
        width as u32,
        height as u32,
        texels,
    ))
}
