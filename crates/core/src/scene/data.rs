//! The bytes behind a validated glTF document, read by us rather than by
//! the glTF crate's importer: buffers from the GLB's binary chunk, `data:`
//! URIs and regular files only (read with the bound of [`crate::files`]);
//! `EXT_meshopt_compression` views decoded into their fallback buffers by
//! meshoptimizer's own decoders; images decoded by the `image` crate
//! (PNG, JPEG and, for `EXT_texture_webp`, WebP) or, for
//! `KHR_texture_basisu`, transcoded from KTX2 by the `basisu` crate,
//! within the limits the validator checked in their headers.
//!
//! Everything here runs after [`super::validate`]: indices are in range
//! and views lie within their buffers, so what remains to check is what
//! only the bytes show (a compressed view that does not decode, an image
//! that is not what its header says).

use std::path::Path;

use gltf::json;
use serde::Deserialize;

use super::validate::{MAX_IMAGE_SIDE, Problem, resolve_uri};

/// KTX2's identifier: `KHR_texture_basisu` images, transcoded by `basisu`.
const KTX2_MAGIC: &[u8] = b"\xABKTX 20\xBB\r\n\x1A\n";
/// DDS (`MSFT_texture_dds`), which we do not decode: its textures fall
/// back to their `source` or are left out with a warning.
const DDS_MAGIC: &[u8] = b"DDS ";

/// A glTF document's buffers, each exactly as long as it declares (or
/// longer, for a file with bytes past its declared end).
pub fn buffers(
    root: &json::Root,
    blob: Option<Vec<u8>>,
    dir: &Path,
) -> Result<Vec<Vec<u8>>, Problem> {
    let mut blob = blob;
    let mut buffers = Vec::with_capacity(root.buffers.len());
    for (i, b) in root.buffers.iter().enumerate() {
        let at = format!("buffers[{i}]");
        let declared = b.byte_length.0 as usize;
        let bytes = match &b.uri {
            Some(uri) if uri.starts_with("data:") => super::validate::data_uri_bytes(uri)
                .ok_or_else(|| Problem {
                    path: format!("{at}.uri"),
                    message: "is a data URI that is not base64 or does not decode".into(),
                })?,
            Some(uri) => {
                let file = resolve_uri(dir, uri).ok_or_else(|| Problem {
                    path: format!("{at}.uri"),
                    message: format!(
                        "{uri:?} is neither a relative path, a file: URI nor a data: URI"
                    ),
                })?;
                crate::files::read_regular_file(&file).map_err(|e| Problem {
                    path: format!("{at}.uri"),
                    message: format!("{}: {e}", file.display()),
                })?
            }
            // The GLB's binary chunk is the first buffer's, and only its.
            None if i == 0 && blob.is_some() => blob.take().unwrap_or_default(),
            // EXT_meshopt_compression's fallback: zeros, filled below by
            // the views that decode into it (the validator budgeted it).
            None if is_meshopt_fallback(b) => vec![0; declared],
            None => {
                return Err(Problem {
                    path: at,
                    message: "has no uri and there is no binary chunk for it".into(),
                });
            }
        };
        if bytes.len() < declared {
            return Err(Problem {
                path: format!("{at}.byteLength"),
                message: format!(
                    "{declared} bytes declared, but only {} are there (a truncated or wrong file)",
                    bytes.len()
                ),
            });
        }
        buffers.push(bytes);
    }
    decode_meshopt(root, &mut buffers)?;
    Ok(buffers)
}

/// Whether a buffer is `EXT_meshopt_compression`'s fallback (no bytes of
/// its own: its views are decoded into it).
pub fn is_meshopt_fallback(b: &json::Buffer) -> bool {
    b.extensions
        .as_ref()
        .and_then(|e| e.others.get("EXT_meshopt_compression"))
        .and_then(|m| m.get("fallback"))
        .and_then(serde_json::Value::as_bool)
        .unwrap_or(false)
}

/// A buffer view's `EXT_meshopt_compression` object, as the extension
/// defines it.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Meshopt {
    pub buffer: usize,
    #[serde(default)]
    pub byte_offset: u64,
    pub byte_length: u64,
    pub byte_stride: u64,
    pub count: u64,
    pub mode: MeshoptMode,
    #[serde(default)]
    pub filter: MeshoptFilter,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum MeshoptMode {
    Attributes,
    Triangles,
    Indices,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum MeshoptFilter {
    #[default]
    None,
    Octahedral,
    Quaternion,
    Exponential,
}

impl Meshopt {
    /// A view's compression, if it has one; `Err` names what is wrong with it.
    pub fn of(view: &json::buffer::View) -> Option<Result<Self, String>> {
        let value = view
            .extensions
            .as_ref()?
            .others
            .get("EXT_meshopt_compression")?;
        Some(Self::deserialize(value).map_err(|e| e.to_string()))
    }

    /// The decoded length in bytes.
    pub fn decoded_len(&self) -> u64 {
        self.count.saturating_mul(self.byte_stride)
    }

    /// The extension's rules on stride, count and filter, as a message.
    pub fn check(&self) -> Result<(), String> {
        let stride = self.byte_stride;
        match self.mode {
            MeshoptMode::Attributes
                if !stride.is_multiple_of(4) || !(4..=256).contains(&stride) =>
            {
                return Err(format!(
                    "byteStride {stride}: ATTRIBUTES need a multiple of 4 from 4 to 256"
                ));
            }
            MeshoptMode::Triangles | MeshoptMode::Indices if stride != 2 && stride != 4 => {
                return Err(format!("byteStride {stride}: {:?} need 2 or 4", self.mode));
            }
            MeshoptMode::Triangles if !self.count.is_multiple_of(3) => {
                return Err(format!(
                    "count {}: TRIANGLES need a multiple of 3",
                    self.count
                ));
            }
            _ => {}
        }
        let filter_ok = match self.filter {
            MeshoptFilter::None => true,
            _ if self.mode != MeshoptMode::Attributes => false,
            MeshoptFilter::Octahedral => stride == 4 || stride == 8,
            MeshoptFilter::Quaternion => stride == 8,
            MeshoptFilter::Exponential => stride.is_multiple_of(4),
        };
        if !filter_ok {
            return Err(format!(
                "filter {:?} does not go with mode {:?} and byteStride {stride}",
                self.filter, self.mode
            ));
        }
        Ok(())
    }
}

/// Every `EXT_meshopt_compression` view decoded into its place in its
/// (fallback) buffer.
fn decode_meshopt(root: &json::Root, buffers: &mut [Vec<u8>]) -> Result<(), Problem> {
    for (i, view) in root.buffer_views.iter().enumerate() {
        let Some(meshopt) = Meshopt::of(view) else {
            continue;
        };
        let at = format!("bufferViews[{i}].extensions.EXT_meshopt_compression");
        let problem = |message: String| Problem {
            path: at.clone(),
            message,
        };
        let m = meshopt.map_err(&problem)?;
        m.check().map_err(&problem)?;
        let source = buffers
            .get(m.buffer)
            .and_then(|b| {
                let start = m.byte_offset as usize;
                b.get(start..start.checked_add(m.byte_length as usize)?)
            })
            .ok_or_else(|| {
                problem(format!(
                    "bytes {} + {} are not within buffers[{}]",
                    m.byte_offset, m.byte_length, m.buffer
                ))
            })?;
        if m.decoded_len() > view.byte_length.0 {
            return Err(problem(format!(
                "{} elements of {} bytes do not fit the view's {} bytes",
                m.count, m.byte_stride, view.byte_length.0
            )));
        }
        let decoded = decode(&m, source).map_err(|rc| {
            problem(format!(
                "the compressed bytes do not decode (meshoptimizer returned {rc}): a damaged file"
            ))
        })?;
        let start = view.byte_offset.map_or(0, |o| o.0) as usize;
        let target = buffers
            .get_mut(view.buffer.value())
            .and_then(|b| b.get_mut(start..start + decoded.len()))
            .ok_or_else(|| problem("its view lies outside its buffer".into()))?;
        target.copy_from_slice(&decoded);
    }
    Ok(())
}

/// One compressed view's bytes, decoded and filtered; `Err` holds
/// meshoptimizer's return code.
fn decode(m: &Meshopt, source: &[u8]) -> Result<Vec<u8>, i32> {
    use meshopt::ffi;
    let count = m.count as usize;
    let stride = m.byte_stride as usize;
    // Words, so that the filters read their 16- and 32-bit components aligned.
    let mut words = vec![0u32; (count * stride).div_ceil(4)];
    let out = words.as_mut_ptr().cast::<std::ffi::c_void>();
    // SAFETY: `out` holds `count * stride` bytes, as each decoder writes
    // (index decoders: `count` indices of `stride` bytes); `source` is a
    // live slice of the length passed. meshoptimizer's decoders are
    // written for untrusted input: they bound every read by the length
    // given and return non-zero for data that does not decode. The
    // filters rewrite `count` elements of `stride` bytes in place, with
    // the strides `Meshopt::check` allowed for each.
    let rc = unsafe {
        match m.mode {
            MeshoptMode::Attributes => {
                ffi::meshopt_decodeVertexBuffer(out, count, stride, source.as_ptr(), source.len())
            }
            MeshoptMode::Triangles => {
                ffi::meshopt_decodeIndexBuffer(out, count, stride, source.as_ptr(), source.len())
            }
            MeshoptMode::Indices => {
                ffi::meshopt_decodeIndexSequence(out, count, stride, source.as_ptr(), source.len())
            }
        }
    };
    if rc != 0 {
        return Err(rc);
    }
    // SAFETY: as above; the filters only run on decoded ATTRIBUTES.
    unsafe {
        match m.filter {
            MeshoptFilter::None => {}
            MeshoptFilter::Octahedral => ffi::meshopt_decodeFilterOct(out, count, stride),
            MeshoptFilter::Quaternion => ffi::meshopt_decodeFilterQuat(out, count, stride),
            MeshoptFilter::Exponential => ffi::meshopt_decodeFilterExp(out, count, stride),
        }
    }
    let mut bytes: Vec<u8> = words.iter().flat_map(|w| w.to_ne_bytes()).collect();
    bytes.truncate(count * stride);
    Ok(bytes)
}

/// Whether an image is in a format we do not decode (DDS), by its MIME
/// type or its bytes.
pub fn undecoded_format(im: &json::Image, bytes: &[u8]) -> bool {
    !is_ktx2(bytes)
        && (im
            .mime_type
            .as_ref()
            .is_some_and(|m| m.0 == "image/vnd-ms.dds")
            || bytes.starts_with(DDS_MAGIC))
}

/// Whether `bytes` are a KTX2 file (by its identifier).
pub fn is_ktx2(bytes: &[u8]) -> bool {
    bytes.starts_with(KTX2_MAGIC)
}

/// A KTX2 file's base width and height, from its header (`pixelWidth`
/// and `pixelHeight`, after the identifier, vkFormat and typeSize).
pub fn ktx2_dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    let word = |at: usize| Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?));
    is_ktx2(bytes).then_some(())?;
    Some((word(20)?, word(24)?))
}

/// A KTX2 image's base level transcoded to RGBA8 by the `basisu` crate
/// (Basis Universal's ETC1S and UASTC payloads, as KHR_texture_basisu
/// requires), after its header's size was checked against our limit.
fn transcode_ktx2(bytes: &[u8]) -> Result<::image::DynamicImage, String> {
    let (w, h) = ktx2_dimensions(bytes).ok_or("a KTX2 file cut short in its header")?;
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(format!(
            "a KTX2 image of {w}x{h} texels (each side from 1 to {MAX_IMAGE_SIDE})"
        ));
    }
    let transcoder = basisu::Transcoder::new(bytes)
        .map_err(|e| format!("a KTX2 image Basis Universal cannot read ({e:?})"))?;
    if transcoder.base_dimensions() != (w, h) {
        return Err("a KTX2 image whose header disagrees with itself".into());
    }
    let rgba = transcoder
        .transcode(0, basisu::TargetFormat::Rgba32, basisu::DecodeFlags::NONE)
        .map_err(|e| format!("a KTX2 image that does not transcode ({e:?})"))?;
    ::image::RgbaImage::from_raw(w, h, rgba)
        .map(::image::DynamicImage::ImageRgba8)
        .ok_or_else(|| "a KTX2 image that transcodes to the wrong size".into())
}

/// Each image of the document decoded (PNG, JPEG, WebP, KTX2); `None`
/// for a format we do not decode (DDS), which the caller warns about where
/// a texture would have used it.
pub fn images(
    root: &json::Root,
    buffers: &[Vec<u8>],
    dir: &Path,
) -> Result<Vec<Option<::image::DynamicImage>>, Problem> {
    let mut images = Vec::with_capacity(root.images.len());
    for (i, im) in root.images.iter().enumerate() {
        let at = format!("images[{i}]");
        let problem = |message: String| Problem {
            path: at.clone(),
            message,
        };
        let bytes: Vec<u8> = match (&im.uri, im.buffer_view) {
            (Some(uri), _) if uri.starts_with("data:") => super::validate::data_uri_bytes(uri)
                .ok_or_else(|| problem("is a data URI that does not decode".into()))?,
            (Some(uri), _) => {
                let file = resolve_uri(dir, uri).ok_or_else(|| {
                    problem(format!(
                        "{uri:?} is neither a relative path, a file: URI nor a data: URI"
                    ))
                })?;
                crate::files::read_regular_file(&file)
                    .map_err(|e| problem(format!("{}: {e}", file.display())))?
            }
            (None, Some(v)) => {
                let view = &root.buffer_views[v.value()];
                let start = view.byte_offset.map_or(0, |o| o.0) as usize;
                buffers
                    .get(view.buffer.value())
                    .and_then(|b| b.get(start..start + view.byte_length.0 as usize))
                    .ok_or_else(|| problem("its bufferView lies outside its buffer".into()))?
                    .to_vec()
            }
            (None, None) => return Err(problem("has neither a uri nor a bufferView".into())),
        };
        if undecoded_format(im, &bytes) {
            images.push(None);
            continue;
        }
        if is_ktx2(&bytes) {
            images.push(Some(transcode_ktx2(&bytes).map_err(problem)?));
            continue;
        }
        let mut reader = ::image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .map_err(|e| problem(format!("cannot be read: {e}")))?;
        let mut limits = ::image::Limits::default();
        limits.max_image_width = Some(MAX_IMAGE_SIDE);
        limits.max_image_height = Some(MAX_IMAGE_SIDE);
        limits.max_alloc = Some(MAX_IMAGE_SIDE as u64 * MAX_IMAGE_SIDE as u64 * 16);
        reader.limits(limits);
        let image = reader
            .decode()
            .map_err(|e| problem(format!("does not decode: {e}")))?;
        images.push(Some(image));
    }
    Ok(images)
}
