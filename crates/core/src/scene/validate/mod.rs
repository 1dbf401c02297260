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

pub use budgets::{MAX_SCENE_TRIANGLES, MAX_UNBACKED_ACCESSOR_BYTES};
pub use images::{MAX_TEXTURE_BYTES, resolve_uri};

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

/// The error for a problem in the file at `path`.
pub fn error(path: &Path, problem: Problem) -> super::SceneError {
    super::SceneError::Invalid {
        path: PathBuf::from(path),
        problem: problem.to_string(),
    }
}
