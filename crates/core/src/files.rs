//! Reading the files a user names (a scene, the buffers and images it
//! refers to, a map, a light rig): regular files only, never a device, a
//! FIFO, a socket or a folder (an image URI naming `/dev/urandom` would
//! otherwise be read until memory runs out), and never more bytes than
//! the file had when it was checked, nor than [`MAX_FILE_BYTES`].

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
}
