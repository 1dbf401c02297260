//! Reading the files a user names (a scene, the buffers and images it
//! refers to, a map, a light rig): regular files only, never a device, a
//! FIFO, a socket or a folder (an image URI naming `/dev/urandom` would
//! otherwise be read until memory runs out), and never more bytes than
//! the file had when it was checked, nor than [`MAX_FILE_BYTES`]. And
//! writing outputs whole or not at all ([`write_atomically`]).

use std::io::{self, Read};
use std::path::Path;

/// The largest input file read: 4 GiB, far above any map or model we can
/// render (the GPU limits come first), far below a machine's memory.
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// The size of the regular file at `path` (following symbolic links), or
/// an error saying what it is instead.
pub fn regular_file_len(path: &Path) -> io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = match meta.is_dir() {
            true => "a folder",
            false => "not a regular file (a device, FIFO or socket)",
        };
        return Err(io::Error::new(io::ErrorKind::InvalidInput, what));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} bytes, above the limit of {MAX_FILE_BYTES} bytes for an input file",
                meta.len()
            ),
        ));
    }
    Ok(meta.len())
}

/// The bytes of the regular file at `path`: at most the length it had when
/// checked (a file that grows while read is cut there).
pub fn read_regular_file(path: &Path) -> io::Result<Vec<u8>> {
    let len = regular_file_len(path)?;
    let mut bytes = Vec::with_capacity(len as usize);
    std::fs::File::open(path)?
        .take(len)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// [`read_regular_file`] as UTF-8 text.
pub fn read_regular_text(path: &Path) -> io::Result<String> {
    String::from_utf8(read_regular_file(path)?)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

/// Write `path` through a temporary file beside it, renamed over `path`
/// only once `write` has succeeded: a failure (a full disk, a crash, an
/// encoder's error) never leaves a half-written output, nor destroys the
/// file that was there. `rename_error` turns the rename's failure into the
/// caller's error.
pub fn write_atomically<E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
    rename_error: impl FnOnce(io::Error) -> E,
) -> Result<(), E> {
    let name = path
        .file_name()
        .map_or("output".into(), |n| n.to_string_lossy());
    let temporary = path.with_file_name(format!(".{name}.{}.partial", std::process::id()));
    // On disk before the rename, so that a crash leaves the old file or the
    // new one, never a renamed empty one.
    let result = write(&temporary).and_then(|()| {
        std::fs::File::open(&temporary)
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&temporary, path))
            .map_err(rename_error)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_are_read() {
        let dir = std::env::temp_dir().join(format!("mediancut-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a.txt");
        std::fs::write(&file, b"abc").unwrap();
        assert_eq!(read_regular_file(&file).unwrap(), b"abc");
        let folder = read_regular_file(&dir).unwrap_err();
        assert!(folder.to_string().contains("folder"), "{folder}");
        #[cfg(unix)]
        for device in ["/dev/zero", "/dev/urandom", "/dev/null"] {
            let e = read_regular_file(Path::new(device)).unwrap_err();
            assert!(
                e.to_string().contains("not a regular file"),
                "{device}: {e}"
            );
        }
        #[cfg(unix)]
        {
            // A symbolic link is followed: to a device it is refused too.
            let link = dir.join("random");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink("/dev/urandom", &link).unwrap();
            assert!(read_regular_file(&link).is_err());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_neither_a_partial_file_nor_a_changed_one() {
        let dir = std::env::temp_dir().join(format!("mediancut-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("out.txt");
        std::fs::write(&out, b"before").unwrap();
        // A writer that fails half way: the old file stays, nothing else.
        let failed: Result<(), io::Error> = write_atomically(
            &out,
            |tmp| {
                std::fs::write(tmp, b"half")?;
                Err(io::Error::other("disk full"))
            },
            |e| e,
        );
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&out).unwrap(), b"before");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "a temporary file was left: {left:?}");
        // A writer that succeeds replaces it whole.
        write_atomically(&out, |tmp| std::fs::write(tmp, b"after"), |e| e).unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"after");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
