//! Validation of a glTF document before any of it is used: a damaged file
//! (a truncated download, a hand edit) must give an error that names the
//! file and the JSON path, never a panic in the importer, a hang, an
//! allocation the data cannot back, or a silently different scene.
//!
//! Checked, in order: every index in range (scene, nodes, meshes,
//! accessors, buffer views, buffers, materials, textures, images,
//! samplers, cameras, skins, animations); accessor extents within their
//! buffer views, buffer views within their buffers, buffers no longer than
//! the bytes behind them; accessors of the types their use allows, aligned,
//! with strides of whole elements; the node graph a forest (at most one
//! parent, no cycle); budgets over the whole document; camera parameters; embedded images that name their MIME type;
//! image dimensions, read from each image's header, within a limit.

use std::path::{Path, PathBuf};

use gltf::json;

mod budgets;
mod extents;
mod images;
mod indices;
mod nodes;
mod types;

pub use budgets::{Budgets, MAX_NODES, human_bytes};
pub use images::{data_uri_bytes, resolve_uri};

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

/// Check `root` (from the file at `dir`) within `budgets`; the first
/// problem found.
pub fn validate(
    root: &json::Root,
    sources: &BufferSources,
    budgets: &Budgets,
) -> Result<(), Problem> {
    let mut v = Validator {
        root,
        budgets: *budgets,
        problems: Vec::new(),
    };
    v.indices();
    if v.problems.is_empty() {
        v.extents(sources);
        v.accessor_types();
        v.node_forest();
        v.cameras();
    }
    // The budgets walk the node graph, so only once it is a forest.
    if v.problems.is_empty() {
        v.budgets();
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
    budgets: Budgets,
    problems: Vec<Problem>,
}

impl Validator<'_> {
    pub(super) fn problem(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            path: path.into(),
            message: message.into(),
        });
    }

    /// An index into an array of `len` items called `target`.
    pub(super) fn index(
        &mut self,
        path: impl Into<String>,
        index: usize,
        target: &str,
        len: usize,
    ) {
        if index >= len {
            self.problem(
                path,
                format!("{index} is out of range ({target} has {len} entries)"),
            );
        }
    }
}

/// The image a texture shows: `EXT_texture_webp`'s or
/// `KHR_texture_basisu`'s source where it has one (we decode WebP and
/// KTX2), else its own `source` (absent only where an extension gives one).
pub fn texture_image(t: &json::Texture) -> Option<usize> {
    let source = t.source.value();
    texture_images(
        t.extensions.as_ref().map(|e| &e.others),
        (source != u32::MAX as usize).then_some(source),
    )
    .next()
}

/// Every image a texture may show, in order of preference: its image
/// extensions' sources ([`IMAGE_EXTENSIONS`]), then its own `source`. The
/// importer takes the first it has decoded.
pub fn texture_images<'a>(
    extensions: Option<&'a serde_json::Map<String, serde_json::Value>>,
    source: Option<usize>,
) -> impl Iterator<Item = usize> + 'a {
    IMAGE_EXTENSIONS
        .iter()
        .filter_map(move |e| extensions?.get(*e)?.get("source")?.as_u64())
        .map(|s| s as usize)
        .chain(source)
}

/// The texture extensions that give a texture its image (we decode both).
pub const IMAGE_EXTENSIONS: [&str; 2] = ["EXT_texture_webp", "KHR_texture_basisu"];

/// The error for a problem in the file at `path`.
pub fn error(path: &Path, problem: Problem) -> super::SceneError {
    super::SceneError::Invalid {
        path: PathBuf::from(path),
        problem: problem.to_string(),
    }
}

/// After the import, what only the buffers' bytes show: each sparse
/// accessor's indices strictly increasing and within its count, as the
/// specification requires (the importer would otherwise apply the values
/// it meets in order and drop the rest: a silently different scene).
pub fn sparse_indices(document: &gltf::Document, buffers: &[Vec<u8>]) -> Result<(), Problem> {
    for a in document.accessors() {
        let Some(sparse) = a.sparse() else { continue };
        let indices = sparse.indices();
        let view = indices.view();
        let Some(data) = buffers.get(view.buffer().index()) else {
            continue;
        };
        let size = indices.index_type().size();
        let start = view.offset() + indices.offset();
        let path = format!("accessors[{}].sparse.indices", a.index());
        let mut previous: Option<u64> = None;
        for k in 0..sparse.count() {
            let at = start + k * size;
            // Within the view: the validator checked it before the import.
            let Some(bytes) = data.get(at..at + size) else {
                return Err(Problem {
                    path,
                    message: "reach past their buffer".into(),
                });
            };
            let index = match size {
                1 => bytes[0] as u64,
                2 => u16::from_le_bytes([bytes[0], bytes[1]]) as u64,
                _ => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as u64,
            };
            if index >= a.count() as u64 {
                return Err(Problem {
                    path,
                    message: format!(
                        "index {index} (entry {k}) is not below the accessor's count {}",
                        a.count()
                    ),
                });
            }
            if previous.is_some_and(|p| index <= p) {
                return Err(Problem {
                    path,
                    message: format!(
                        "index {index} (entry {k}) does not follow {}: sparse indices must strictly increase",
                        previous.unwrap_or(0)
                    ),
                });
            }
            previous = Some(index);
        }
    }
    Ok(())
}
