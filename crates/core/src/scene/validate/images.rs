//! Images: their sources readable, their sizes within bounds; and the
//! `data:` and relative URIs they and the buffers use.

use std::path::{Path, PathBuf};

use super::{BufferSources, MAX_IMAGE_SIDE, Validator};

impl Validator<'_> {
    /// Each image's dimensions from its header, before anything decodes it.
    pub(super) fn images(&mut self, sources: &BufferSources) {
        let r = self.root;
        // Each image's size, for the texture budget below.
        let mut sizes: Vec<Option<(u32, u32)>> = vec![None; r.images.len()];
        // External and data-URI buffers, read once however many images they hold.
        let mut buffers: Vec<Option<Option<Vec<u8>>>> = vec![None; r.buffers.len()];
        for (i, im) in r.images.iter().enumerate() {
            let bytes: Option<Vec<u8>> = match (&im.uri, im.buffer_view) {
                (Some(uri), _) if uri.starts_with("data:") => data_uri_bytes(uri),
                (Some(uri), _) => {
                    // An external image: its header alone, from a regular file.
                    if let Some(p) = resolve_uri(sources.dir, uri) {
                        sizes[i] = self.image_file(i, &p);
                    }
                    continue;
                }
                (None, Some(v)) => r.buffer_views.get(v.value()).and_then(|view| {
                    let buffer = r.buffers.get(view.buffer.value())?;
                    let start = view.byte_offset.map_or(0, |o| o.0) as usize;
                    let end = start.checked_add(view.byte_length.0 as usize)?;
                    let data = match &buffer.uri {
                        None => return sources.blob?.get(start..end).map(<[u8]>::to_vec),
                        Some(uri) => buffers[view.buffer.value()].get_or_insert_with(|| {
                            if uri.starts_with("data:") {
                                data_uri_bytes(uri)
                            } else {
                                crate::files::read_regular_file(&resolve_uri(sources.dir, uri)?)
                                    .ok()
                            }
                        }),
                    };
                    data.as_ref()?.get(start..end).map(<[u8]>::to_vec)
                }),
                _ => None,
            };
            let Some(bytes) = bytes else { continue };
            let at = format!("images[{i}]");
            // DDS is not decoded: its textures fall back or go.
            if crate::scene::data::undecoded_format(im, &bytes) {
                continue;
            }
            if crate::scene::data::is_ktx2(&bytes) {
                match crate::scene::data::ktx2_dimensions(&bytes) {
                    Some((w, h)) => {
                        self.image_size(&at, w, h);
                        sizes[i] = Some((w, h));
                    }
                    None => self.problem(at, "a KTX2 file cut short in its header"),
                }
                continue;
            }
            let reader =
                ::image::ImageReader::new(std::io::Cursor::new(&bytes)).with_guessed_format();
            match reader.map(|r| r.into_dimensions()) {
                Ok(Ok((w, h))) => {
                    self.image_size(&at, w, h);
                    sizes[i] = Some((w, h));
                }
                Ok(Err(e)) => self.problem(at, format!("not a readable image: {e}")),
                Err(e) => self.problem(at, format!("cannot be read: {e}")),
            }
        }
        self.texture_budget(&sizes);
    }

    /// The bytes the importer decodes the images to (RGBA, 4 bytes a texel
    /// for 8-bit images), plus the packed RGBA8 mip chain (4/3 of the
    /// texels) that each material's use of a texture gets, within
    /// the texture budget ([`super::Budgets`]; three 8K textures take 1.8
    /// GiB, and the GPU's own limit, one storage binding for all the packed
    /// texels, is lower on most adapters): a small file may name one huge image from a
    /// thousand materials.
    fn texture_budget(&mut self, sizes: &[Option<(u32, u32)>]) {
        let r = self.root;
        let texels = |image: usize| {
            sizes
                .get(image)
                .copied()
                .flatten()
                .map_or(0, |(w, h)| w as u64 * h as u64)
        };
        let mut bytes: u64 = (0..sizes.len()).map(|i| 4 * texels(i)).sum();
        for m in &r.materials {
            let pbr = &m.pbr_metallic_roughness;
            let used = [
                pbr.base_color_texture.as_ref().map(|t| t.index.value()),
                pbr.metallic_roughness_texture
                    .as_ref()
                    .map(|t| t.index.value()),
                m.normal_texture.as_ref().map(|t| t.index.value()),
                m.emissive_texture.as_ref().map(|t| t.index.value()),
            ];
            for t in used.into_iter().flatten() {
                let image = r.textures.get(t).and_then(super::texture_image);
                bytes = bytes.saturating_add(image.map_or(0, |i| 4 * texels(i) * 4 / 3));
            }
        }
        if bytes > self.budgets.texture_bytes {
            self.problem(
                "images",
                format!(
                    "the textures decode to {bytes} bytes (each image, and each material's use of one), {}",
                    self.budgets.above(self.budgets.texture_bytes)
                ),
            );
        }
    }
}

impl Validator<'_> {
    /// An external image's dimensions, read from its header alone.
    fn image_file(&mut self, i: usize, path: &Path) -> Option<(u32, u32)> {
        let at = format!("images[{i}]");
        if let Err(e) = crate::files::regular_file_len(path) {
            self.problem(at, format!("{}: {e}", path.display()));
            return None;
        }
        // A KTX2 file's size is in its header; any other's the image crate reads.
        let mut head = [0u8; 28];
        let head_len = std::fs::File::open(path)
            .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
            .unwrap_or(0);
        if crate::scene::data::is_ktx2(&head[..head_len]) {
            let size = crate::scene::data::ktx2_dimensions(&head[..head_len]);
            match size {
                Some((w, h)) => self.image_size(&at, w, h),
                None => self.problem(at, "a KTX2 file cut short in its header"),
            }
            return size;
        }
        let reader = ::image::ImageReader::open(path).and_then(|r| r.with_guessed_format());
        match reader.map(|r| r.into_dimensions()) {
            Ok(Ok((w, h))) => {
                self.image_size(&at, w, h);
                Some((w, h))
            }
            Ok(Err(e)) => {
                self.problem(at, format!("not a readable image: {e}"));
                None
            }
            Err(e) => {
                self.problem(at, format!("cannot be read: {e}"));
                None
            }
        }
    }

    fn image_size(&mut self, at: &str, w: u32, h: u32) {
        if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
            self.problem(
                at,
                format!("{w}x{h} pixels, above the limit of {MAX_IMAGE_SIDE} on a side"),
            );
        }
    }
}

/// The decoded length of a base64 data URI, if it is one.
pub(super) fn data_uri_length(uri: &str) -> Option<u64> {
    let (_, data) = uri.split_once(";base64,")?;
    let data = data.trim_end_matches('=');
    Some(data.len() as u64 * 3 / 4)
}

/// The bytes of a base64 data URI, if it is one and decodes.
pub fn data_uri_bytes(uri: &str) -> Option<Vec<u8>> {
    use base64::Engine;
    let (_, data) = uri.split_once(";base64,")?;
    base64::engine::general_purpose::STANDARD.decode(data).ok()
}

/// The file a (non-data) URI names, resolved exactly as the glTF importer
/// (gltf 1.4's `Scheme::parse`) opens it, so that the checks look at the
/// file that will be read: a URI with a `:` is `data:`, `file://` or
/// `file:` (taken as written, not percent-decoded) or unsupported (no
/// file: the importer refuses it); one without is percent-decoded and
/// relative to the glTF file's folder.
pub fn resolve_uri(dir: &Path, uri: &str) -> Option<PathBuf> {
    if uri.contains(':') {
        if uri.starts_with("data:") {
            return None;
        }
        return uri
            .strip_prefix("file://")
            .or_else(|| uri.strip_prefix("file:"))
            .map(PathBuf::from);
    }
    Some(dir.join(percent_decode(uri)))
}

/// `%XX` escapes decoded (as UTF-8; a malformed escape is kept as it is).
fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        match (
            bytes[i],
            bytes.get(i + 1).and_then(|&b| hex(b)),
            bytes.get(i + 2).and_then(|&b| hex(b)),
        ) {
            (b'%', Some(hi), Some(lo)) => {
                out.push((hi * 16 + lo) as u8);
                i += 3;
            }
            (b, _, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}
