//! Validation of a glTF document before any of it is used: a damaged file
//! (a truncated download, a hand edit) must give an error that names the
//! file and the JSON path, never a panic in the importer, a hang, an
//! allocation the data cannot back, or a silently different scene.
//!
//! Checked, in order: every index in range (scene, nodes, meshes,
//! accessors, buffer views, buffers, materials, textures, images,
//! samplers, cameras, skins, animations); accessor extents within their
//! buffer views, buffer views within their buffers, buffers no longer than
//! the bytes behind them; the node graph a forest (at most one parent, no
//! cycle); camera parameters; embedded images that name their MIME type;
//! image dimensions, read from each image's header, within a limit.

use std::path::{Path, PathBuf};

use gltf::json;
use gltf::json::validation::Checked;

/// The largest image side we decode (its header is read first).
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// One problem: where in the JSON, and what.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub path: String,
    pub message: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

/// The bytes behind each buffer, as far as they can be had without the
/// importer: the GLB's BIN chunk, an external file's length, a data URI's
/// decoded length. `None` where unknown (then only the JSON is checked).
pub struct BufferSources<'a> {
    pub blob: Option<&'a [u8]>,
    pub dir: &'a Path,
}

/// Check `root` (from the file at `dir`); the first problem found.
pub fn validate(root: &json::Root, sources: &BufferSources) -> Result<(), Problem> {
    let mut v = Validator {
        root,
        problems: Vec::new(),
    };
    v.indices();
    if v.problems.is_empty() {
        v.extents(sources);
        v.node_forest();
        v.cameras();
    }
    // Images are read through views and buffers only once those are sound.
    if v.problems.is_empty() {
        v.images(sources);
    }
    match v.problems.into_iter().next() {
        Some(p) => Err(p),
        None => Ok(()),
    }
}

struct Validator<'a> {
    root: &'a json::Root,
    problems: Vec<Problem>,
}

impl Validator<'_> {
    fn problem(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            path: path.into(),
            message: message.into(),
        });
    }

    /// An index into an array of `len` items called `target`.
    fn index(&mut self, path: impl Into<String>, index: usize, target: &str, len: usize) {
        if index >= len {
            self.problem(
                path,
                format!("{index} is out of range ({target} has {len} entries)"),
            );
        }
    }

    fn indices(&mut self) {
        let r = self.root;
        let (n_nodes, n_meshes, n_accessors) = (r.nodes.len(), r.meshes.len(), r.accessors.len());
        let (n_views, n_buffers) = (r.buffer_views.len(), r.buffers.len());
        if let Some(s) = r.scene {
            self.index("scene", s.value(), "scenes", r.scenes.len());
        }
        for (i, s) in r.scenes.iter().enumerate() {
            for (j, n) in s.nodes.iter().enumerate() {
                self.index(
                    format!("scenes[{i}].nodes[{j}]"),
                    n.value(),
                    "nodes",
                    n_nodes,
                );
            }
        }
        for (i, n) in r.nodes.iter().enumerate() {
            for (j, c) in n.children.iter().flatten().enumerate() {
                self.index(
                    format!("nodes[{i}].children[{j}]"),
                    c.value(),
                    "nodes",
                    n_nodes,
                );
            }
            if let Some(m) = n.mesh {
                self.index(format!("nodes[{i}].mesh"), m.value(), "meshes", n_meshes);
            }
            if let Some(c) = n.camera {
                self.index(
                    format!("nodes[{i}].camera"),
                    c.value(),
                    "cameras",
                    r.cameras.len(),
                );
            }
            if let Some(s) = n.skin {
                self.index(
                    format!("nodes[{i}].skin"),
                    s.value(),
                    "skins",
                    r.skins.len(),
                );
            }
        }
        for (i, m) in r.meshes.iter().enumerate() {
            for (j, p) in m.primitives.iter().enumerate() {
                let at = format!("meshes[{i}].primitives[{j}]");
                for (semantic, a) in &p.attributes {
                    let name = match semantic {
                        Checked::Valid(s) => s.to_string(),
                        Checked::Invalid => "?".into(),
                    };
                    self.index(
                        format!("{at}.attributes.{name}"),
                        a.value(),
                        "accessors",
                        n_accessors,
                    );
                }
                if let Some(a) = p.indices {
                    self.index(format!("{at}.indices"), a.value(), "accessors", n_accessors);
                }
                if let Some(m) = p.material {
                    self.index(
                        format!("{at}.material"),
                        m.value(),
                        "materials",
                        r.materials.len(),
                    );
                }
                for (k, t) in p.targets.iter().flatten().enumerate() {
                    for (name, a) in [
                        ("POSITION", t.positions),
                        ("NORMAL", t.normals),
                        ("TANGENT", t.tangents),
                    ] {
                        if let Some(a) = a {
                            self.index(
                                format!("{at}.targets[{k}].{name}"),
                                a.value(),
                                "accessors",
                                n_accessors,
                            );
                        }
                    }
                }
            }
        }
        for (i, a) in r.accessors.iter().enumerate() {
            if let Some(v) = a.buffer_view {
                self.index(
                    format!("accessors[{i}].bufferView"),
                    v.value(),
                    "bufferViews",
                    n_views,
                );
            }
            if let Some(s) = &a.sparse {
                self.index(
                    format!("accessors[{i}].sparse.indices.bufferView"),
                    s.indices.buffer_view.value(),
                    "bufferViews",
                    n_views,
                );
                self.index(
                    format!("accessors[{i}].sparse.values.bufferView"),
                    s.values.buffer_view.value(),
                    "bufferViews",
                    n_views,
                );
            }
        }
        for (i, v) in r.buffer_views.iter().enumerate() {
            self.index(
                format!("bufferViews[{i}].buffer"),
                v.buffer.value(),
                "buffers",
                n_buffers,
            );
        }
        for (i, m) in r.materials.iter().enumerate() {
            let pbr = &m.pbr_metallic_roughness;
            let textures = [
                (
                    "pbrMetallicRoughness.baseColorTexture",
                    pbr.base_color_texture.as_ref().map(|t| t.index),
                ),
                (
                    "pbrMetallicRoughness.metallicRoughnessTexture",
                    pbr.metallic_roughness_texture.as_ref().map(|t| t.index),
                ),
                ("normalTexture", m.normal_texture.as_ref().map(|t| t.index)),
                (
                    "occlusionTexture",
                    m.occlusion_texture.as_ref().map(|t| t.index),
                ),
                (
                    "emissiveTexture",
                    m.emissive_texture.as_ref().map(|t| t.index),
                ),
            ];
            for (name, t) in textures {
                if let Some(t) = t {
                    self.index(
                        format!("materials[{i}].{name}.index"),
                        t.value(),
                        "textures",
                        r.textures.len(),
                    );
                }
            }
        }
        for (i, t) in r.textures.iter().enumerate() {
            self.index(
                format!("textures[{i}].source"),
                t.source.value(),
                "images",
                r.images.len(),
            );
            if let Some(s) = t.sampler {
                self.index(
                    format!("textures[{i}].sampler"),
                    s.value(),
                    "samplers",
                    r.samplers.len(),
                );
            }
        }
        for (i, im) in r.images.iter().enumerate() {
            if let Some(v) = im.buffer_view {
                self.index(
                    format!("images[{i}].bufferView"),
                    v.value(),
                    "bufferViews",
                    n_views,
                );
                if im.mime_type.is_none() {
                    self.problem(
                        format!("images[{i}].mimeType"),
                        "an image in a buffer view must name its MIME type",
                    );
                }
            } else if im.uri.is_none() {
                self.problem(format!("images[{i}]"), "has neither a uri nor a bufferView");
            }
        }
        for (i, s) in r.skins.iter().enumerate() {
            for (j, n) in s.joints.iter().enumerate() {
                self.index(
                    format!("skins[{i}].joints[{j}]"),
                    n.value(),
                    "nodes",
                    n_nodes,
                );
            }
            if let Some(a) = s.inverse_bind_matrices {
                self.index(
                    format!("skins[{i}].inverseBindMatrices"),
                    a.value(),
                    "accessors",
                    n_accessors,
                );
            }
            if let Some(n) = s.skeleton {
                self.index(format!("skins[{i}].skeleton"), n.value(), "nodes", n_nodes);
            }
        }
        for (i, a) in r.animations.iter().enumerate() {
            for (j, c) in a.channels.iter().enumerate() {
                self.index(
                    format!("animations[{i}].channels[{j}].sampler"),
                    c.sampler.value(),
                    "this animation's samplers",
                    a.samplers.len(),
                );
                self.index(
                    format!("animations[{i}].channels[{j}].target.node"),
                    c.target.node.value(),
                    "nodes",
                    n_nodes,
                );
            }
            for (j, s) in a.samplers.iter().enumerate() {
                self.index(
                    format!("animations[{i}].samplers[{j}].input"),
                    s.input.value(),
                    "accessors",
                    n_accessors,
                );
                self.index(
                    format!("animations[{i}].samplers[{j}].output"),
                    s.output.value(),
                    "accessors",
                    n_accessors,
                );
            }
        }
    }

    /// Accessors within their views, views within their buffers, buffers
    /// within the bytes behind them: all in u64, before anything is read.
    fn extents(&mut self, sources: &BufferSources) {
        let r = self.root;
        for (i, b) in r.buffers.iter().enumerate() {
            let declared = b.byte_length.0;
            let available = match &b.uri {
                None if i == 0 => sources.blob.map(|blob| blob.len() as u64),
                None => None,
                Some(uri) if uri.starts_with("data:") => data_uri_length(uri),
                Some(uri) => resolve_uri(sources.dir, uri)
                    .and_then(|p| std::fs::metadata(p).ok())
                    .map(|m| m.len()),
            };
            match available {
                Some(n) if n < declared => self.problem(
                    format!("buffers[{i}].byteLength"),
                    format!("{declared} bytes declared, but only {n} are there (a truncated or wrong file)"),
                ),
                None if b.uri.is_none() => self.problem(
                    format!("buffers[{i}]"),
                    "has no uri and there is no binary chunk for it",
                ),
                _ => {}
            }
        }
        for (i, v) in r.buffer_views.iter().enumerate() {
            let Some(buffer) = r.buffers.get(v.buffer.value()) else {
                continue;
            };
            let start = v.byte_offset.map_or(0, |o| o.0);
            let end = start.checked_add(v.byte_length.0);
            if end.is_none_or(|e| e > buffer.byte_length.0) {
                self.problem(
                    format!("bufferViews[{i}]"),
                    format!(
                        "bytes {start} + {} run past buffers[{}] ({} bytes)",
                        v.byte_length.0,
                        v.buffer.value(),
                        buffer.byte_length.0
                    ),
                );
            }
            if let Some(s) = v.byte_stride
                && !(4..=252).contains(&s.0)
            {
                self.problem(
                    format!("bufferViews[{i}].byteStride"),
                    format!("{} is not from 4 to 252", s.0),
                );
            }
        }
        for (i, a) in r.accessors.iter().enumerate() {
            let (Checked::Valid(component), Checked::Valid(kind)) = (&a.component_type, &a.type_)
            else {
                self.problem(
                    format!("accessors[{i}]"),
                    "has an invalid componentType or type",
                );
                continue;
            };
            let element = (component.0.size() * kind.multiplicity()) as u64;
            if let Some(view) = a.buffer_view.and_then(|v| r.buffer_views.get(v.value())) {
                let stride = view.byte_stride.map_or(element, |s| s.0 as u64);
                let offset = a.byte_offset.map_or(0, |o| o.0);
                let count = a.count.0;
                let needed = count
                    .checked_sub(1)
                    .map_or(Some(0), |c| {
                        c.checked_mul(stride).and_then(|b| b.checked_add(element))
                    })
                    .and_then(|b| b.checked_add(offset));
                if needed.is_none_or(|n| n > view.byte_length.0) {
                    self.problem(
                        format!("accessors[{i}].count"),
                        format!(
                            "{count} elements of {element} bytes (stride {stride}, offset {offset}) exceed bufferViews[{}] ({} bytes)",
                            a.buffer_view.map_or(0, |v| v.value()),
                            view.byte_length.0
                        ),
                    );
                }
            }
            if let Some(s) = &a.sparse {
                let count = s.count.0;
                let index_size = match &s.indices.component_type {
                    Checked::Valid(c) => c.0.size() as u64,
                    Checked::Invalid => 4,
                };
                for (name, view, offset, size) in [
                    (
                        "indices",
                        s.indices.buffer_view,
                        s.indices.byte_offset.0,
                        index_size,
                    ),
                    (
                        "values",
                        s.values.buffer_view,
                        s.values.byte_offset.0,
                        element,
                    ),
                ] {
                    let Some(v) = r.buffer_views.get(view.value()) else {
                        continue;
                    };
                    let needed = count.checked_mul(size).and_then(|b| b.checked_add(offset));
                    if needed.is_none_or(|n| n > v.byte_length.0) {
                        self.problem(
                            format!("accessors[{i}].sparse.{name}"),
                            format!(
                                "{count} entries of {size} bytes exceed bufferViews[{}] ({} bytes)",
                                view.value(),
                                v.byte_length.0
                            ),
                        );
                    }
                }
                if count > a.count.0 {
                    self.problem(
                        format!("accessors[{i}].sparse.count"),
                        format!("{count} is more than the accessor's count {}", a.count.0),
                    );
                }
            }
        }
    }

    /// Every node has at most one parent, no node is its own ancestor, and
    /// a scene's root nodes have no parent.
    fn node_forest(&mut self) {
        let nodes = &self.root.nodes;
        let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            for c in n.children.iter().flatten() {
                let c = c.value();
                if let Some(p) = parent[c] {
                    self.problem(
                        format!("nodes[{i}].children"),
                        format!(
                            "node {c} already has the parent {p}: the node graph must be a forest"
                        ),
                    );
                    return;
                }
                parent[c] = Some(i);
            }
        }
        // Walk up from each node, marking the walk; a walk that meets its
        // own marks is a cycle, one that meets an earlier walk's (or a
        // root) is done. Each node is walked through once: linear.
        const UNSEEN: usize = usize::MAX;
        let mut walk = vec![UNSEEN; nodes.len()];
        for start in 0..nodes.len() {
            let mut at = start;
            while walk[at] == UNSEEN {
                walk[at] = start;
                match parent[at] {
                    Some(p) => at = p,
                    None => break,
                }
            }
            if walk[at] == start && parent[at].is_some() {
                self.problem(
                    format!("nodes[{at}]"),
                    "is its own ancestor: the node graph has a cycle",
                );
                return;
            }
        }
        for (i, s) in self.root.scenes.iter().enumerate() {
            for (j, n) in s.nodes.iter().enumerate() {
                if let Some(p) = parent[n.value()] {
                    self.problem(
                        format!("scenes[{i}].nodes[{j}]"),
                        format!(
                            "node {} is a root of the scene but a child of node {p}",
                            n.value()
                        ),
                    );
                }
            }
        }
    }

    fn cameras(&mut self) {
        for (i, c) in self.root.cameras.iter().enumerate() {
            if let Some(p) = &c.perspective {
                let ok_fov = p.yfov.is_finite() && p.yfov > 0.0 && p.yfov < std::f32::consts::PI;
                if !ok_fov {
                    self.problem(
                        format!("cameras[{i}].perspective.yfov"),
                        format!("{} is not an angle between 0 and pi radians", p.yfov),
                    );
                }
                if !(p.znear.is_finite() && p.znear > 0.0) {
                    self.problem(
                        format!("cameras[{i}].perspective.znear"),
                        format!("{} must be above 0", p.znear),
                    );
                }
                if let Some(far) = p.zfar
                    && (far.is_nan() || far <= p.znear)
                {
                    self.problem(
                        format!("cameras[{i}].perspective.zfar"),
                        format!("{far} must be above znear {}", p.znear),
                    );
                }
                if let Some(a) = p.aspect_ratio
                    && !(a.is_finite() && a > 0.0)
                {
                    self.problem(
                        format!("cameras[{i}].perspective.aspectRatio"),
                        format!("{a} must be above 0"),
                    );
                }
            }
            if let Some(o) = &c.orthographic
                && !(o.xmag != 0.0 && o.ymag != 0.0 && o.zfar > o.znear && o.znear >= 0.0)
            {
                self.problem(
                    format!("cameras[{i}].orthographic"),
                    "needs non-zero xmag and ymag and 0 <= znear < zfar",
                );
            }
        }
    }

    /// Each image's dimensions from its header, before anything decodes it.
    fn images(&mut self, sources: &BufferSources) {
        let r = self.root;
        // External and data-URI buffers, read once however many images they hold.
        let mut buffers: Vec<Option<Option<Vec<u8>>>> = vec![None; r.buffers.len()];
        for (i, im) in r.images.iter().enumerate() {
            let bytes: Option<Vec<u8>> = match (&im.uri, im.buffer_view) {
                (Some(uri), _) if uri.starts_with("data:") => data_uri_bytes(uri),
                (Some(uri), _) => resolve_uri(sources.dir, uri).and_then(|p| std::fs::read(p).ok()),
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
                                std::fs::read(resolve_uri(sources.dir, uri)?).ok()
                            }
                        }),
                    };
                    data.as_ref()?.get(start..end).map(<[u8]>::to_vec)
                }),
                _ => None,
            };
            let Some(bytes) = bytes else { continue };
            let reader =
                ::image::ImageReader::new(std::io::Cursor::new(&bytes)).with_guessed_format();
            match reader.map(|r| r.into_dimensions()) {
                Ok(Ok((w, h))) if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE => self.problem(
                    format!("images[{i}]"),
                    format!("{w}x{h} pixels, above the limit of {MAX_IMAGE_SIDE} on a side"),
                ),
                Ok(Ok(_)) => {}
                Ok(Err(e)) => {
                    self.problem(format!("images[{i}]"), format!("not a readable image: {e}"))
                }
                Err(e) => self.problem(format!("images[{i}]"), format!("cannot be read: {e}")),
            }
        }
    }
}

/// The decoded length of a base64 data URI, if it is one.
fn data_uri_length(uri: &str) -> Option<u64> {
    let (_, data) = uri.split_once(";base64,")?;
    let data = data.trim_end_matches('=');
    Some(data.len() as u64 * 3 / 4)
}

/// The bytes of a base64 data URI, if it is one and decodes.
fn data_uri_bytes(uri: &str) -> Option<Vec<u8>> {
    use base64::Engine;
    let (_, data) = uri.split_once(";base64,")?;
    base64::engine::general_purpose::STANDARD.decode(data).ok()
}

/// The file a (non-data) URI names, resolved as the glTF importer does:
/// percent-decoded, relative to the glTF file's folder, `file:` URIs
/// absolute.
pub fn resolve_uri(dir: &Path, uri: &str) -> Option<PathBuf> {
    if uri.starts_with("data:") {
        return None;
    }
    let decoded = percent_decode(uri);
    match decoded.strip_prefix("file://") {
        Some(absolute) => Some(PathBuf::from(absolute)),
        None => match decoded.strip_prefix("file:") {
            Some(path) => Some(PathBuf::from(path)),
            None => Some(dir.join(decoded)),
        },
    }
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

/// The error for a problem in the file at `path`.
pub fn error(path: &Path, problem: Problem) -> super::SceneError {
    super::SceneError::Invalid {
        path: PathBuf::from(path),
        problem: problem.to_string(),
    }
}
