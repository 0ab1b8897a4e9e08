//! Opening the user's files: one way for every reader (scene files, scene lists, OBJ and MTL,
//! textures, maps, photographs).
//!
//! Only a regular file is read. The file is opened without blocking (a FIFO would otherwise wait
//! forever for a writer), checked for what it is on the open descriptor (so a file swapped for a
//! FIFO between a check and the open is still refused), and read no further than its size said
//! and the caller's limit allows (a device such as `/dev/zero` never ends). Errors are
//! `std::io::Error`s whose text says what the path is and what was expected, so every reader's
//! own error type carries them unchanged; a missing file keeps [`std::io::ErrorKind::NotFound`].

use std::io::Read;
use std::path::Path;

/// The most bytes a text input (a scene file, a scene list, an `.mtl` or `.usda` layer) may
/// have: far past any hand-written file, and small enough to hold in memory at once.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;

/// The most bytes a binary input (a mesh, a texture, an env map, a photograph) may have.
pub const MAX_BINARY_BYTES: u64 = 4 << 30;

/// What a file type is, in words, for messages ("a FIFO (named pipe)", "a folder").
pub fn kind_of(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a folder"
    } else if t.is_symlink() {
        "a symbolic link"
    } else if t.is_file() {
        "a regular file"
    } else {
        "a special file"
    }
}

/// What sits at `path` when it exists and is not a regular file (after symbolic links), for a
/// "missing file" report that would otherwise call a folder or a FIFO missing.
pub fn not_a_file(path: &Path) -> Option<&'static str> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => Some(kind_of(&m.file_type())),
        _ => None,
    }
}

fn refused(kind: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("is {kind}, not a regular file; expected a file to read"),
    )
}

/// The bytes of the regular file at `path`, at most `limit` of them.
pub fn read(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Opening a FIFO for reading blocks until a writer opens it; non-blocking, it returns
        // at once and the check below refuses it.
        options.custom_flags(libc::O_NONBLOCK);
    }
    let mut file = options.open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(refused(kind_of(&meta.file_type())));
    }
    let len = meta.len();
    if len > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!("is {len} bytes, more than the {limit} bytes fiv reads from one input file"),
        ));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    // One byte past the size: a file that grows while it is read is still bounded.
    (&mut file).take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!("grew past the {limit} bytes fiv reads from one input file while being read"),
        ));
    }
    Ok(bytes)
}

/// The text of the regular file at `path` (UTF-8), at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    String::from_utf8(read(path, limit)?).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "is not UTF-8 text (byte {} is not part of a character); expected a text file",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_file_is_read_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        std::fs::write(&p, "hello").unwrap();
        assert_eq!(read_text(&p, 5).unwrap(), "hello");
        let e = read(&p, 4).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
        assert_eq!(
            e.to_string(),
            "is 5 bytes, more than the 4 bytes fiv reads from one input file"
        );
    }

    #[test]
    fn folders_devices_and_fifos_are_refused_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let e = read(dir.path(), 10).unwrap_err();
        assert_eq!(
            e.to_string(),
            "is a folder, not a regular file; expected a file to read"
        );
        let e = read(Path::new("/dev/zero"), 10).unwrap_err();
        assert_eq!(
            e.to_string(),
            "is a device, not a regular file; expected a file to read"
        );
        let fifo = dir.path().join("pipe");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        // Blocking here would hang the test: the refusal must come without a writer.
        let e = read_text(&fifo, 10).unwrap_err();
        assert_eq!(
            e.to_string(),
            "is a FIFO (named pipe), not a regular file; expected a file to read"
        );
        assert_eq!(not_a_file(&fifo), Some("a FIFO (named pipe)"));
        assert_eq!(not_a_file(&dir.path().join("none")), None);
    }

    #[test]
    fn missing_stays_not_found_and_bad_text_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let e = read(&dir.path().join("none"), 10).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::NotFound);
        let p = dir.path().join("bin");
        std::fs::write(&p, [b'a', 0xff]).unwrap();
        assert!(read_text(&p, 10)
            .unwrap_err()
            .to_string()
            .starts_with("is not UTF-8 text (byte 1"));
    }
}
