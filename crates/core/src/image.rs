//! Rendered images: linear RGBA in f32, written as OpenEXR (linear) or as
//! tone-mapped sRGB PNG.

use std::path::{Path, PathBuf};

use crate::color::srgb_from_linear;

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: cannot write the EXR: {message}")]
    WriteExr { path: PathBuf, message: String },
    #[error("{path}: cannot write the image: {message}")]
    WritePng { path: PathBuf, message: String },
    #[error("{path}: cannot read the EXR: {message}")]
    ReadExr { path: PathBuf, message: String },
    #[error(
        "{path}: tone-mapped images are written as .png or .jpg (linear radiance as .exr); give one of those extensions"
    )]
    UnknownFormat { path: PathBuf },
}

/// The 8-bit formats a tone-mapped image is written in, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ToneMappedFormat {
    Png,
    Jpeg,
}

impl ToneMappedFormat {
    /// The format `path`'s extension names (any case), or an error naming the file.
    pub fn of(path: &Path) -> Result<Self, ImageError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(ToneMappedFormat::Png),
            Some("jpg" | "jpeg") => Ok(ToneMappedFormat::Jpeg),
            _ => Err(ImageError::UnknownFormat {
                path: path.to_owned(),
            }),
        }
    }
}

/// A linear RGBA image, row-major from the top-left.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    pixels: Vec<[f32; 4]>,
}

impl Image {
    pub fn new(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            pixels: vec![[0.0; 4]; width as usize * height as usize],
        }
    }

    /// # Panics
    /// If `pixels.len() != width * height`.
    pub fn from_pixels(width: u32, height: u32, pixels: Vec<[f32; 4]>) -> Self {
        assert_eq!(pixels.len(), width as usize * height as usize);
        Image {
            width,
            height,
            pixels,
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    pub fn pixels(&self) -> &[[f32; 4]] {
        &self.pixels
    }
    /// An environment map's texels as an opaque image (to write it as EXR).
    pub fn from_env_map(map: &crate::envmap::EnvMap) -> Image {
        let pixels = map
            .texels()
            .iter()
            .map(|t| [t[0], t[1], t[2], 1.0])
            .collect();
        Image::from_pixels(map.width(), map.height(), pixels)
    }

    /// Box-filtered down by a whole factor until at most `max_width` wide.
    pub fn shrunk(&self, max_width: u32) -> Image {
        let f = self.width.div_ceil(max_width).max(1);
        if f == 1 {
            return self.clone();
        }
        let (w, h) = ((self.width / f).max(1), (self.height / f).max(1));
        let mut pixels = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0.0f32; 4];
                for dy in 0..f {
                    for dx in 0..f {
                        let p = self.pixel(
                            (x * f + dx).min(self.width - 1),
                            (y * f + dy).min(self.height - 1),
                        );
                        for c in 0..4 {
                            sum[c] += p[c];
                        }
                    }
                }
                pixels.push(sum.map(|s| s / (f * f) as f32));
            }
        }
        Image::from_pixels(w, h, pixels)
    }

    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Linear OpenEXR, 32-bit float R, G, B, A.
    pub fn write_exr(&self, path: &Path) -> Result<(), ImageError> {
        let w = self.width as usize;
        let error = |message: String| ImageError::WriteExr {
            path: path.to_owned(),
            message,
        };
        crate::files::write_atomically(
            path,
            |tmp| {
                exr::prelude::write_rgba_file(tmp, w, self.height as usize, |x, y| {
                    let p = self.pixels[y * w + x];
                    (p[0], p[1], p[2], p[3])
                })
                .map_err(|e| error(e.to_string()))
            },
            |e| error(e.to_string()),
        )
    }

    /// Read back an RGBA EXR (A defaults to 1 when absent).
    pub fn read_exr(path: &Path) -> Result<Self, ImageError> {
        let image = exr::prelude::read_first_rgba_layer_from_file(
            path,
            |resolution, _| Image::new(resolution.width() as u32, resolution.height() as u32),
            |image: &mut Image,
             position: exr::prelude::Vec2<usize>,
             (r, g, b, a): (f32, f32, f32, f32)| {
                let w = image.width as usize;
                image.pixels[position.y() * w + position.x()] = [r, g, b, a];
            },
        )
        .map_err(|e| ImageError::ReadExr {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        Ok(image.layer_data.channel_data.pixels)
    }

    /// sRGB-encoded 8-bit RGBA after scaling radiance by `2^exposure` and
    /// clamping (alpha kept opaque: the background is part of the picture).
    pub fn to_srgb8(&self, exposure: f32) -> Vec<u8> {
        let scale = 2f32.powf(exposure);
        let mut out = Vec::with_capacity(self.pixels.len() * 4);
        for p in &self.pixels {
            let c = tone_map_texel([p[0], p[1], p[2]], scale);
            out.extend(c.iter().map(|&v| (v * 255.0 + 0.5) as u8));
            out.push(255);
        }
        out
    }

    /// A tone-mapped sRGB PNG (exposure in stops).
    pub fn write_png(&self, path: &Path, exposure: f32) -> Result<(), ImageError> {
        self.write_tone_mapped(path, exposure, ToneMappedFormat::Png)
    }

    /// A tone-mapped sRGB image in the format `path`'s extension names
    /// (PNG, or JPEG at quality 95), exposure in stops.
    pub fn write_tone_mapped_as_named(&self, path: &Path, exposure: f32) -> Result<(), ImageError> {
        self.write_tone_mapped(path, exposure, ToneMappedFormat::of(path)?)
    }

    fn write_tone_mapped(
        &self,
        path: &Path,
        exposure: f32,
        format: ToneMappedFormat,
    ) -> Result<(), ImageError> {
        let rgba = self.to_srgb8(exposure);
        let error = |message: String| ImageError::WritePng {
            path: path.to_owned(),
            message,
        };
        // Encoded in memory, then written and checked: an encoder writing
        // to the file itself drops its last bytes' errors (PNG's end chunk
        // is written as its writer is dropped).
        let bytes = self
            .encode_tone_mapped(&rgba, format)
            .map_err(|e| error(e.to_string()))?;
        crate::files::write_atomically(
            path,
            |tmp| std::fs::write(tmp, &bytes).map_err(|e| error(e.to_string())),
            |e| error(e.to_string()),
        )
    }

    /// Encode sRGB8 `rgba` of this image's size as `format`.
    fn encode_tone_mapped(
        &self,
        rgba: &[u8],
        format: ToneMappedFormat,
    ) -> Result<Vec<u8>, ::image::ImageError> {
        use ::image::ImageEncoder;
        let mut bytes = Vec::new();
        match format {
            ToneMappedFormat::Png => ::image::codecs::png::PngEncoder::new(&mut bytes)
                .write_image(
                    rgba,
                    self.width,
                    self.height,
                    ::image::ExtendedColorType::Rgba8,
                )?,
            ToneMappedFormat::Jpeg => {
                // JPEG has no alpha; ours is always opaque.
                let rgb: Vec<u8> = rgba
                    .chunks_exact(4)
                    .flat_map(|p| [p[0], p[1], p[2]])
                    .collect();
                ::image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 95).encode(
                    &rgb,
                    self.width,
                    self.height,
                    ::image::ExtendedColorType::Rgb8,
                )?
            }
        }
        Ok(bytes)
    }
}

/// The one auto-exposure rule (maps, renders, reports): the exposure, in
/// stops, that puts the median of the positive luminances at mid-grey
/// (0.18); 0 when there are none.
pub fn exposure_for_median(luminances: impl Iterator<Item = f32>) -> f32 {
    let mut lum: Vec<f32> = luminances.filter(|l| *l > 0.0 && l.is_finite()).collect();
    if lum.is_empty() {
        return 0.0;
    }
    let mid = lum.len() / 2;
    let (_, median, _) = lum.select_nth_unstable_by(mid, f32::total_cmp);
    (0.18 / *median).log2().clamp(-20.0, 20.0)
}

impl Image {
    /// The auto exposure of a render: [`exposure_for_median`] over the
    /// pixels that see geometry (alpha above one half), or over all of them
    /// when none does, so that the objects, not the sky, set it.
    pub fn auto_exposure(&self) -> f32 {
        let lum = |p: &[f32; 4]| crate::color::luminance([p[0], p[1], p[2]]);
        let covered = self.pixels.iter().filter(|p| p[3] > 0.5);
        if covered.clone().next().is_some() {
            exposure_for_median(covered.map(lum))
        } else {
            exposure_for_median(self.pixels.iter().map(lum))
        }
    }
}

/// Scale, clamp to [0, 1] and sRGB-encode one linear RGB value.
#[inline]
pub fn tone_map_texel(rgb: [f32; 3], scale: f32) -> [f32; 3] {
    rgb.map(|c| {
        let v = c * scale;
        if v.is_finite() {
            srgb_from_linear(v.clamp(0.0, 1.0))
        } else {
            0.0
        }
    })
}

/// Linear RGB radiance as an RGBD PNG (`EXT_lights_image_based`'s HDR
/// images): each texel's RGB times `D` in the colour channels and `D` in
/// alpha, so that `rgb / alpha` is the radiance, `D` the largest of
/// `1/255, 2/255, ... 1` that keeps every channel at most 1 (a range up
/// to 255). Stored linearly, as the extension defines the decoding; what
/// is above 255 is clipped (scale the map down first).
pub fn encode_rgbd_png(width: u32, height: u32, rgb: &[[f32; 3]]) -> Result<Vec<u8>, String> {
    use ::image::ImageEncoder;
    assert_eq!(rgb.len(), width as usize * height as usize);
    let mut rgbd = Vec::with_capacity(rgb.len() * 4);
    for t in rgb {
        let max = t.iter().cloned().fold(0.0f32, f32::max);
        let d = if max > 1.0 {
            ((255.0 / max).floor() / 255.0).clamp(1.0 / 255.0, 1.0)
        } else {
            1.0
        };
        let q = |v: f32| ((v * d).clamp(0.0, 1.0) * 255.0).round() as u8;
        rgbd.extend_from_slice(&[q(t[0]), q(t[1]), q(t[2]), (d * 255.0).round() as u8]);
    }
    let mut bytes = Vec::new();
    ::image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&rgbd, width, height, ::image::ExtendedColorType::Rgba8)
        .map_err(|e| e.to_string())?;
    Ok(bytes)
}
