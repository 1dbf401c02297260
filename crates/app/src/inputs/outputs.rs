//! Writing the outputs: every output checked before any work (no input
//! overwritten, no two outputs on one path), and the JSON writer.

use std::path::{Path, PathBuf};

use crate::error::{Result, io, usage};

/// Where a path will point once written: its folder made absolute. An
/// error when the folder does not exist or the path is a folder, so that
/// no work is done for an output that cannot be written.
fn resolved(path: &Path) -> Result<PathBuf> {
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    let dir = match parent {
        None => std::env::current_dir().map_err(io(Path::new("."), "cannot read the folder"))?,
        Some(p) if p.is_dir() => {
            std::fs::canonicalize(p).map_err(io(p, "cannot read the folder"))?
        }
        Some(p) => {
            return Err(usage(format!(
                "{}: the folder {} does not exist; create it first",
                path.display(),
                p.display()
            )));
        }
    };
    match path.file_name() {
        Some(name) if !path.is_dir() => Ok(dir.join(name)),
        _ => Err(usage(format!(
            "{}: is a folder; give a file name",
            path.display()
        ))),
    }
}

/// Refuse outputs that cannot be written (no such folder), that would
/// overwrite an input (a map, a scene or a file the scene refers to), or
/// each other: checked before any work.
pub fn check_outputs(outputs: &[&Path], inputs: &[PathBuf]) -> Result<()> {
    let inputs: Vec<PathBuf> = inputs
        .iter()
        .filter_map(|p| std::fs::canonicalize(p).ok())
        .collect();
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for output in outputs {
        let out = resolved(output)?;
        if inputs.contains(&out) {
            return Err(usage(format!(
                "{}: refusing to overwrite an input file with an output; choose another output path",
                output.display()
            )));
        }
        if let Some((_, other)) = seen.iter().find(|(p, _)| *p == out) {
            return Err(usage(format!(
                "{}: given for two outputs ({} and {}); choose different paths",
                output.display(),
                other.display(),
                output.display()
            )));
        }
        seen.push((out, output));
    }
    Ok(())
}

pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("a JSON value always serialises") + "\n";
    write_text(path, &text)
}

/// Write `text` to `path` whole or not at all (a temporary file renamed).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    mediancut_core::files::write_atomically(
        path,
        |tmp| std::fs::write(tmp, text).map_err(io(path, "cannot write")),
        io(path, "cannot write"),
    )
}

/// Whether `path` ends in `.ext` (any case).
pub fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
