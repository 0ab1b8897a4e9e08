//! The on-disk entry format: a fixed header (magic, format version, key, lengths, checksum),
//! then a UTF-8 metadata block, then the payload. The checksum (blake3) covers metadata and
//! payload, so a truncated or damaged file is always detected.

use super::CacheKey;

pub const MAGIC: &[u8; 8] = b"FIVCACHE";
/// Bumped whenever the layout below changes; older entries are then misses, never misread.
pub const FORMAT_VERSION: u32 = 1;
pub const HEADER_LEN: usize = 8 + 4 + 32 + 4 + 8 + 32;

/// Why bytes on disk are not a usable entry.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EntryProblem {
    /// Not a fiv cache entry, or damaged (the text says how).
    Corrupt(String),
    /// Written by another entry-format version.
    FormatVersion { found: u32 },
    /// There, but this process may not read it (its permissions): not called damaged, since
    /// nothing says it is.
    Unreadable(String),
}

impl std::fmt::Display for EntryProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EntryProblem::Corrupt(why) => write!(f, "corrupt entry ({why})"),
            EntryProblem::FormatVersion { found } => write!(
                f,
                "entry format version {found}, this build reads version {FORMAT_VERSION}"
            ),
            EntryProblem::Unreadable(why) => write!(f, "unreadable entry ({why})"),
        }
    }
}

pub fn encode(key: &CacheKey, meta: &str, payload: &[u8]) -> Vec<u8> {
    let mut hasher = blake3::Hasher::new();
    hasher.update(meta.as_bytes());
    hasher.update(payload);
    let checksum = hasher.finalize();
    let mut out = Vec::with_capacity(HEADER_LEN + meta.len() + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&key.0);
    out.extend_from_slice(&(meta.len() as u32).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(checksum.as_bytes());
    out.extend_from_slice(meta.as_bytes());
    out.extend_from_slice(payload);
    out
}

/// The parts of a header, read without trusting anything after it.
pub struct Header {
    pub key: CacheKey,
    pub meta_len: usize,
    pub payload_len: u64,
    pub checksum: [u8; 32],
}

pub fn parse_header(bytes: &[u8]) -> Result<Header, EntryProblem> {
    if bytes.len() < HEADER_LEN {
        return Err(EntryProblem::Corrupt(format!(
            "{} bytes, shorter than the {HEADER_LEN}-byte header",
            bytes.len()
        )));
    }
    if &bytes[..8] != MAGIC {
        return Err(EntryProblem::Corrupt(
            "not a fiv cache entry (bad magic)".into(),
        ));
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != FORMAT_VERSION {
        return Err(EntryProblem::FormatVersion { found: version });
    }
    Ok(Header {
        key: CacheKey(bytes[12..44].try_into().expect("32 bytes")),
        meta_len: u32_at(44) as usize,
        payload_len: u64::from_le_bytes(bytes[48..56].try_into().expect("8 bytes")),
        checksum: bytes[56..88].try_into().expect("32 bytes"),
    })
}

/// Checks a whole entry and returns `(metadata, payload)`.
pub fn decode<'a>(
    bytes: &'a [u8],
    expected: &CacheKey,
) -> Result<(&'a str, &'a [u8]), EntryProblem> {
    let header = parse_header(bytes)?;
    if header.key != *expected {
        return Err(EntryProblem::Corrupt(format!(
            "holds key {} under the name of {}",
            header.key, expected
        )));
    }
    let body = &bytes[HEADER_LEN..];
    let want = header.meta_len as u64 + header.payload_len;
    if body.len() as u64 != want {
        return Err(EntryProblem::Corrupt(format!(
            "truncated or padded: header says {want} bytes follow, {} do",
            body.len()
        )));
    }
    if blake3::hash(body).as_bytes() != &header.checksum {
        return Err(EntryProblem::Corrupt("checksum mismatch".into()));
    }
    let (meta, payload) = body.split_at(header.meta_len);
    let meta = std::str::from_utf8(meta)
        .map_err(|_| EntryProblem::Corrupt("metadata is not UTF-8".into()))?;
    Ok((meta, payload))
}

/// What is at an entry's path, read without trusting it.
pub enum OnDisk {
    Missing,
    /// Exactly the header plus the lengths it declares (checked by [`decode`]).
    Bytes(Vec<u8>),
    Unusable(EntryProblem),
}

/// Reads an entry file. Only a regular file is opened (never through a symbolic link, and
/// without blocking on a FIFO), and no more is read than its header declares, so a link to
/// `/dev/zero`, a FIFO, a device or a folder under an entry's name is a corrupt entry (rebaked),
/// never an endless read, a hang or a failed render.
pub fn read(path: &std::path::Path) -> OnDisk {
    use std::io::Read;
    let corrupt = |why: String| OnDisk::Unusable(EntryProblem::Corrupt(why));
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return OnDisk::Missing,
        Err(e) => return corrupt(format!("cannot inspect it: {e}")),
    };
    if !meta.file_type().is_file() {
        return corrupt(format!(
            "not a regular file but {}",
            crate::input::kind_of(&meta.file_type())
        ));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Swapped for a link or a FIFO between the check above and here: still refused.
        options.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    let mut file = match options.open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => {
            return OnDisk::Unusable(EntryProblem::Unreadable(format!(
                "cannot open it: {e}; check its permissions"
            )))
        }
        Err(e) => return corrupt(format!("cannot open it: {e}")),
    };
    let len = match file.metadata() {
        Ok(m) if m.is_file() => m.len(),
        Ok(m) => {
            return corrupt(format!(
                "not a regular file but {}",
                crate::input::kind_of(&m.file_type())
            ))
        }
        Err(e) => return corrupt(format!("cannot inspect it: {e}")),
    };
    let mut head = Vec::with_capacity(HEADER_LEN);
    if let Err(e) = (&mut file).take(HEADER_LEN as u64).read_to_end(&mut head) {
        return corrupt(format!("cannot read it: {e}"));
    }
    let header = match parse_header(&head) {
        Ok(h) => h,
        Err(problem) => return OnDisk::Unusable(problem),
    };
    let declared = (HEADER_LEN as u64)
        .saturating_add(header.meta_len as u64)
        .saturating_add(header.payload_len);
    if declared != len {
        return corrupt(format!(
            "truncated or padded: the header declares {declared} bytes, the file has {len}"
        ));
    }
    let mut bytes = head;
    bytes.reserve_exact((declared - HEADER_LEN as u64) as usize);
    match file
        .take(declared - HEADER_LEN as u64)
        .read_to_end(&mut bytes)
    {
        Ok(_) if bytes.len() as u64 == declared => OnDisk::Bytes(bytes),
        Ok(_) => corrupt(format!(
            "truncated while reading: {} of {declared} bytes",
            bytes.len()
        )),
        Err(e) => corrupt(format!("cannot read it: {e}")),
    }
}
