//! The content-addressed asset cache. No GPU types, no knowledge of what a payload means.
//!
//! - A key is blake3 over the baker's name and version, the fingerprint of the baking code
//!   ([`BAKER_CODE`], computed from the sources at build time), the build's floating-point
//!   target ([`float_build`]), its canonical settings text, and
//!   the content hash of every input file, with each input's role. Never a path or an mtime: renaming
//!   or touching a file changes nothing, changing a byte of it changes the key.
//! - An entry (`<dir>/<key>.fiv`, format in [`entry`]) is written to `<dir>/tmp/` and renamed
//!   into place, so a killed writer never leaves a valid-looking partial entry, and two writers
//!   of one key each rename a complete file (the first to land wins; the second is dropped).
//! - A damaged, truncated or other-format entry is a miss with a reason, and is rebaked.
//! - `<dir>/index/` remembers, per asset identity (which *may* contain paths: it only explains),
//!   the recipe last baked for it, so a miss can say which input, setting or version changed.

pub mod entry;
mod marker;

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

pub use entry::{EntryProblem, FORMAT_VERSION};
pub use marker::MARKER;
use marker::{first_foreign_item, is_index_name, is_marked, is_part_name, MARKER_TEXT};

/// The fingerprint of the code that bakes (build/baker_code.rs): part of every key, so assets
/// baked by other baking code are misses, never silently reused.
pub const BAKER_CODE: &str = env!("FIV_BAKER_CODE");

/// What besides the sources decides how a bake's floating point rounds: the target (its
/// maths library) and whether the build fuses multiply-adds. With FMA enabled
/// (`-C target-cpu=x86-64-v3` or `native`) glam computes `mul_add` fused, so the same sources
/// bake a bunny's grid with about 3,300 of its 3 million bytes different. Part of every key, so
/// two builds sharing a cache folder never read each other's entries as their own.
pub fn float_build() -> String {
    let fma = if cfg!(target_feature = "fma") {
        "fma"
    } else {
        "no-fma"
    };
    let (arch, os) = (std::env::consts::ARCH, std::env::consts::OS);
    format!("{arch}-{os} {fma}")
}

/// The environment variable that overrides the default cache folder.
pub const CACHE_DIR_ENV: &str = "FIV_CACHE_DIR";

#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    #[error("cache {path}: {message}", path = path.display())]
    Io { path: PathBuf, message: String },
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> CacheError {
    CacheError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CacheKey(pub [u8; 32]);

impl std::fmt::Display for CacheKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&blake3::Hash::from_bytes(self.0).to_hex())
    }
}

impl CacheKey {
    /// The key a 64-digit hex name spells (as [`Display`](std::fmt::Display) writes it).
    pub fn from_hex(s: &str) -> Option<CacheKey> {
        blake3::Hash::from_hex(s)
            .ok()
            .map(|h| CacheKey(*h.as_bytes()))
    }
}

/// Deletes what sits under an entry's name, a folder included (the cache folder is ours).
fn remove_entry(path: &Path) -> Result<(), CacheError> {
    let is_dir = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir());
    if is_dir {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    }
    .map_err(|e| io_err(path, e))
}

/// Content hash of a file: a regular one (a FIFO or a device would block or never end).
pub fn hash_file(path: &Path) -> Result<[u8; 32], CacheError> {
    let mut hasher = blake3::Hasher::new();
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => {
            return Err(io_err(path, "not a regular file; expected an asset file"))
        }
        _ => {}
    }
    let mut file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    std::io::copy(&mut file, &mut hasher).map_err(|e| io_err(path, e))?;
    Ok(*hasher.finalize().as_bytes())
}

/// Everything a baked artifact depends on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recipe {
    /// Baker name, e.g. `occluder-grid`.
    pub baker: &'static str,
    /// Bumped when the baker's output changes for the same inputs.
    pub version: u32,
    /// Canonical settings text (same settings → same text).
    pub settings: String,
    /// `(role, content hash)` of every input, in a fixed order.
    pub inputs: Vec<(String, [u8; 32])>,
}

impl Recipe {
    pub fn key(&self) -> CacheKey {
        self.key_with_code(BAKER_CODE)
    }

    /// The key as baking code with fingerprint `code` would compute it.
    pub fn key_with_code(&self, code: &str) -> CacheKey {
        let mut h = blake3::Hasher::new();
        h.update(b"fiv-cache-key\0");
        for part in [
            self.baker.as_bytes(),
            &self.version.to_le_bytes(),
            code.as_bytes(),
            float_build().as_bytes(),
            self.settings.as_bytes(),
        ] {
            h.update(&(part.len() as u64).to_le_bytes());
            h.update(part);
        }
        for (role, hash) in &self.inputs {
            h.update(&(role.len() as u64).to_le_bytes());
            h.update(role.as_bytes());
            h.update(hash);
        }
        CacheKey(*h.finalize().as_bytes())
    }

    /// The index record: one `name value` line per component.
    fn record(&self, identity: &str) -> String {
        let mut s = format!(
            "identity {identity}\nkey {}\nbaker {} v{}\ncode {BAKER_CODE}\nfloat {}\nsettings {}\n",
            self.key(),
            self.baker,
            self.version,
            float_build(),
            self.settings
        );
        for (role, hash) in &self.inputs {
            s.push_str(&format!("input {role} {}\n", CacheKey(*hash)));
        }
        s
    }

    /// What differs between a previously recorded recipe and this one.
    fn explain_change(&self, previous: &str) -> String {
        let mut old_baker = None;
        let mut old_code = None;
        let mut old_float = None;
        let mut old_settings = None;
        let mut old_inputs = Vec::new();
        for line in previous.lines() {
            if let Some(v) = line.strip_prefix("baker ") {
                old_baker = Some(v.to_string());
            } else if let Some(v) = line.strip_prefix("code ") {
                old_code = Some(v.to_string());
            } else if let Some(v) = line.strip_prefix("float ") {
                old_float = Some(v.to_string());
            } else if let Some(v) = line.strip_prefix("settings ") {
                old_settings = Some(v.to_string());
            } else if let Some(v) = line.strip_prefix("input ") {
                if let Some((role, hash)) = v.rsplit_once(' ') {
                    old_inputs.push((role.to_string(), hash.to_string()));
                }
            }
        }
        let baker = format!("{} v{}", self.baker, self.version);
        if old_baker.as_deref() != Some(baker.as_str()) {
            return format!(
                "baker version changed ({} -> {baker})",
                old_baker.unwrap_or_default()
            );
        }
        if old_code.as_deref() != Some(BAKER_CODE) {
            return format!(
                "the baking code changed (fiv was built from other sources: {} -> {BAKER_CODE})",
                old_code.as_deref().unwrap_or("none recorded")
            );
        }
        let float = float_build();
        if old_float.as_deref() != Some(float.as_str()) {
            return format!(
                "fiv was built for another floating-point target ({} -> {float})",
                old_float.as_deref().unwrap_or("none recorded")
            );
        }
        let changed: Vec<&str> = self
            .inputs
            .iter()
            .filter(|(role, hash)| {
                !old_inputs
                    .iter()
                    .any(|(r, h)| r == role && *h == CacheKey(*hash).to_string())
            })
            .map(|(role, _)| role.as_str())
            .collect();
        if !changed.is_empty() {
            return format!("input changed: {}", changed.join(", "));
        }
        if old_settings.as_deref() != Some(self.settings.as_str()) {
            return format!(
                "settings changed ({} -> {})",
                old_settings.unwrap_or_default(),
                self.settings
            );
        }
        "missing (the entry was removed)".to_string()
    }
}

/// Why an entry had to be baked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MissReason {
    NeverBaked,
    Changed(String),
    Unusable(EntryProblem),
}

impl std::fmt::Display for MissReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MissReason::NeverBaked => write!(f, "missing (never baked)"),
            MissReason::Changed(what) => write!(f, "{what}"),
            MissReason::Unusable(p) => write!(f, "{p}"),
        }
    }
}

/// One entry as `fiv cache ls` shows it.
#[derive(Debug, Clone)]
pub struct EntryInfo {
    pub key: Option<CacheKey>,
    pub path: PathBuf,
    pub bytes: u64,
    /// The entry's metadata (what it belongs to), or what is wrong with it.
    pub meta: Result<String, EntryProblem>,
}

/// What [`Cache::gc`] did: the entries it removed, and how many it kept.
#[derive(Debug, Default)]
pub struct Collected {
    pub removed: Vec<EntryInfo>,
    pub kept: usize,
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

#[derive(Debug, Clone)]
pub struct Cache {
    dir: PathBuf,
}

impl Cache {
    /// The cache folder: `explicit`, else `$FIV_CACHE_DIR`, else `cache/`.
    pub fn resolve_dir(explicit: Option<&Path>) -> PathBuf {
        explicit
            .map(Path::to_path_buf)
            .or_else(|| std::env::var_os(CACHE_DIR_ENV).map(PathBuf::from))
            .unwrap_or_else(|| PathBuf::from("cache"))
    }

    /// The cache at `dir`, created (with its [`MARKER`]) where there is none. A folder that
    /// exists without the marker is taken as a cache only when it holds nothing but what fiv
    /// writes in one (an older fiv's cache, which is then marked); a folder of anything else is
    /// refused, so a mistyped `--cache-dir` never fills (or, later, cleans) a folder of the
    /// user's.
    pub fn open(dir: &Path) -> Result<Cache, CacheError> {
        if dir.exists() && !dir.is_dir() {
            return Err(io_err(
                dir,
                "is a file, not a folder; expected the cache folder (or a path to create one at)",
            ));
        }
        if !is_marked(dir) {
            if let Some(foreign) = first_foreign_item(dir) {
                return Err(io_err(
                    dir,
                    format!(
                        "is not a fiv cache: it has no {MARKER} of fiv's and holds {}, which fiv \
                         did not write; give --cache-dir an empty or new folder",
                        foreign.display()
                    ),
                ));
            }
        }
        for sub in ["", "tmp", "index"] {
            let d = dir.join(sub);
            std::fs::create_dir_all(&d).map_err(|e| io_err(&d, e))?;
        }
        let cache = Cache {
            dir: dir.to_path_buf(),
        };
        if !is_marked(dir) {
            cache.write_atomically(&dir.join(MARKER), MARKER_TEXT.as_bytes(), |_| false)?;
        }
        cache.remove_dead_writers_parts();
        Ok(cache)
    }

    /// The cache at `dir`, which must exist and carry fiv's [`MARKER`]: for commands that
    /// inspect or delete (`ls`, `verify`, `clean`, `gc`), where creating an empty one would
    /// report success on a mistyped path, and where a folder fiv did not make must never lose
    /// a file.
    pub fn open_existing(dir: &Path) -> Result<Cache, CacheError> {
        if !dir.exists() {
            return Err(io_err(
                dir,
                "no such folder; expected an existing cache folder (bake creates one)",
            ));
        }
        if !is_marked(dir) {
            return Err(io_err(
                dir,
                format!(
                    "is not a fiv cache (it has no {MARKER} written by fiv); nothing was read \
                     or removed. A cache an older fiv made is marked by the next `fiv bake \
                     --cache-dir {}`",
                    dir.display()
                ),
            ));
        }
        Cache::open(dir)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Holds `tmp/<key>.lock` exclusively until the guard is dropped (waiting while another
    /// process or thread holds it), so that concurrent bakes of one entry bake it once: the
    /// second finds the first's entry when its turn comes. `None` where locking is not
    /// possible (the bake then goes ahead, as before: the first complete entry wins).
    pub fn lock_key(&self, key: &CacheKey) -> Option<std::fs::File> {
        let path = self.dir.join("tmp").join(format!("{key}.lock"));
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(path)
            .ok()?;
        file.lock().ok()?;
        Some(file)
    }

    pub fn entry_path(&self, key: &CacheKey) -> PathBuf {
        self.dir.join(format!("{key}.fiv"))
    }

    fn index_path(&self, identity: &str) -> PathBuf {
        self.dir.join("index").join(format!(
            "{}.txt",
            blake3::hash(identity.as_bytes()).to_hex()
        ))
    }

    /// The payload stored under `recipe`'s key, or why there is none usable.
    pub fn get(&self, recipe: &Recipe, identity: &str) -> Result<Vec<u8>, MissReason> {
        self.get_with_meta(recipe, identity)
            .map(|(_, payload)| payload)
    }

    /// As [`Cache::get`], with the entry's metadata text (what `put` was given as `meta`).
    pub fn get_with_meta(
        &self,
        recipe: &Recipe,
        identity: &str,
    ) -> Result<(String, Vec<u8>), MissReason> {
        let key = recipe.key();
        match entry::read(&self.entry_path(&key)) {
            entry::OnDisk::Bytes(bytes) => match entry::decode(&bytes, &key) {
                Ok((meta, payload)) => Ok((meta.to_string(), payload.to_vec())),
                Err(problem) => Err(MissReason::Unusable(problem)),
            },
            entry::OnDisk::Unusable(problem) => Err(MissReason::Unusable(problem)),
            entry::OnDisk::Missing => {
                Err(match std::fs::read_to_string(self.index_path(identity)) {
                    Ok(previous) => MissReason::Changed(recipe.explain_change(&previous)),
                    Err(_) => MissReason::NeverBaked,
                })
            }
        }
    }

    /// Stores a payload atomically and records the recipe for `identity`.
    pub fn put(
        &self,
        recipe: &Recipe,
        identity: &str,
        meta: &str,
        payload: &[u8],
    ) -> Result<(), CacheError> {
        let key = recipe.key();
        let bytes = entry::encode(&key, meta, payload);
        let target = self.entry_path(&key);
        self.write_atomically(&target, &bytes, |existing| {
            // First complete entry wins: an identical key means identical content.
            matches!(entry::read(existing), entry::OnDisk::Bytes(b) if entry::decode(&b, &key).is_ok())
        })?;
        let index = self.index_path(identity);
        self.write_atomically(&index, recipe.record(identity).as_bytes(), |_| false)
    }

    /// Records that `identity` now uses `recipe` (after a hit under a new name or path), so a
    /// later miss explains itself against the right recipe. Best effort: the index only explains.
    pub fn note(&self, recipe: &Recipe, identity: &str) {
        let index = self.index_path(identity);
        let record = recipe.record(identity);
        if std::fs::read_to_string(&index).ok().as_deref() != Some(record.as_str()) {
            let _ = self.write_atomically(&index, record.as_bytes(), |_| false);
        }
    }

    fn write_atomically(
        &self,
        target: &Path,
        bytes: &[u8],
        keep_existing: impl Fn(&Path) -> bool,
    ) -> Result<(), CacheError> {
        use std::io::Write;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = self.dir.join("tmp").join(format!(
            "{name}.{}.{}.part",
            std::process::id(),
            TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(bytes)?;
            f.sync_all()?;
            if let Ok(meta) = std::fs::symlink_metadata(target) {
                if keep_existing(target) {
                    std::fs::remove_file(&tmp)?;
                    return Ok(());
                }
                // A folder, link or FIFO squatting on the name: rename cannot replace a folder,
                // and the others are not ours to follow.
                if meta.is_dir() {
                    std::fs::remove_dir_all(target)?;
                } else if !meta.file_type().is_file() {
                    std::fs::remove_file(target)?;
                }
            }
            std::fs::rename(&tmp, target)
        })();
        result.map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io_err(target, format!("cannot write: {e}"))
        })
    }

    /// Removes `tmp/NAME.PID.N.part` files whose writer process is gone (killed mid-write): they
    /// were never renamed into place, so nothing refers to them. Only where the OS lists
    /// processes under `/proc`; elsewhere `cache gc` and `cache clean` remove them.
    fn remove_dead_writers_parts(&self) {
        let Ok(entries) = std::fs::read_dir(self.dir.join("tmp")) else {
            return;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let pid = name
                .strip_suffix(".part")
                .and_then(|rest| rest.rsplit('.').nth(1))
                .and_then(|pid| pid.parse::<u32>().ok());
            if let Some(pid) = pid {
                if crate::process_has_exited(pid) == Some(true) {
                    let _ = std::fs::remove_file(entry.path());
                }
            }
        }
    }

    /// Every entry file, sorted by name, with its metadata or its problem.
    pub fn entries(&self) -> Result<Vec<EntryInfo>, CacheError> {
        let mut out = Vec::new();
        let rd = std::fs::read_dir(&self.dir).map_err(|e| io_err(&self.dir, e))?;
        for item in rd.flatten() {
            let path = item.path();
            if path.extension().and_then(|e| e.to_str()) != Some("fiv") {
                continue;
            }
            let key = path
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(CacheKey::from_hex);
            let size = std::fs::symlink_metadata(&path).map_or(0, |m| m.len());
            let meta = match (key, entry::read(&path)) {
                (None, _) => Err(EntryProblem::Corrupt("file name is not a cache key".into())),
                (Some(k), entry::OnDisk::Bytes(bytes)) => {
                    entry::decode(&bytes, &k).map(|(m, _)| m.to_string())
                }
                (Some(_), entry::OnDisk::Unusable(problem)) => Err(problem),
                (Some(_), entry::OnDisk::Missing) => continue,
            };
            out.push(EntryInfo {
                key,
                path,
                bytes: size,
                meta,
            });
        }
        out.sort_by(|a, b| a.path.cmp(&b.path));
        Ok(out)
    }

    /// Deletes every entry, index record and leftover temporary file; returns bytes freed.
    pub fn clean(&self) -> Result<u64, CacheError> {
        let mut freed = 0;
        for e in self.entries()?.into_iter().filter(|e| e.key.is_some()) {
            remove_entry(&e.path)?;
            freed += e.bytes;
        }
        for (sub, ours) in [
            ("tmp", is_part_name as fn(&str) -> bool),
            ("index", is_index_name),
        ] {
            let d = self.dir.join(sub);
            for item in std::fs::read_dir(&d).map_err(|e| io_err(&d, e))?.flatten() {
                let name = item.file_name().to_string_lossy().into_owned();
                if ours(&name) && item.file_type().is_ok_and(|t| t.is_file()) {
                    freed += item.metadata().map_or(0, |m| m.len());
                    let _ = std::fs::remove_file(item.path());
                }
            }
        }
        Ok(freed)
    }

    /// Deletes entries whose key is not in `keep` (and unusable ones, and leftover temporary
    /// files); returns the removed entries.
    pub fn gc(&self, keep: &HashSet<CacheKey>) -> Result<Collected, CacheError> {
        let mut collected = Collected::default();
        // A `.fiv` whose name is no key is not fiv's: it is left alone.
        for e in self.entries()?.into_iter().filter(|e| e.key.is_some()) {
            let needed = e.meta.is_ok() && e.key.is_some_and(|k| keep.contains(&k));
            if needed {
                collected.kept += 1;
            } else {
                remove_entry(&e.path)?;
                collected.removed.push(e);
            }
        }
        let tmp = self.dir.join("tmp");
        for item in std::fs::read_dir(&tmp)
            .map_err(|e| io_err(&tmp, e))?
            .flatten()
        {
            let name = item.file_name().to_string_lossy().into_owned();
            if is_part_name(&name) && item.file_type().is_ok_and(|t| t.is_file()) {
                let _ = std::fs::remove_file(item.path());
            }
        }
        Ok(collected)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opening_removes_only_the_parts_of_writers_that_are_gone() {
        let dir = tempfile::tempdir().unwrap();
        Cache::open(dir.path()).unwrap();
        // No process has pid 4194305 (above the kernel's pid_max); this one is alive.
        let dead = dir.path().join("tmp/abc.fiv.4194305.0.part");
        let alive = dir
            .path()
            .join(format!("tmp/abc.fiv.{}.7.part", std::process::id()));
        std::fs::write(&dead, "half").unwrap();
        std::fs::write(&alive, "half").unwrap();
        Cache::open(dir.path()).unwrap();
        assert!(!dead.exists());
        assert!(alive.exists(), "a live writer's part is left to it");
    }

    #[test]
    fn keys_spell_as_hex_and_back() {
        let key = CacheKey(*blake3::hash(b"x").as_bytes());
        let text = key.to_string();
        assert_eq!(text.len(), 64);
        assert_eq!(CacheKey::from_hex(&text), Some(key));
        assert_eq!(CacheKey::from_hex(&text[..63]), None);
        assert_eq!(CacheKey::from_hex(&"g".repeat(64)), None);
    }

    #[test]
    fn a_recipe_recorded_by_another_floating_point_build_is_explained() {
        let recipe = Recipe {
            baker: "occluder-grid",
            version: 1,
            settings: "s".into(),
            inputs: vec![],
        };
        let record = recipe.record("grid of a.obj");
        assert!(record.contains(&format!("\nfloat {}\n", float_build())));
        assert_eq!(
            recipe.explain_change(&record),
            "missing (the entry was removed)"
        );
        let other = record.replace(&float_build(), "aarch64-macos fma");
        assert_eq!(
            recipe.explain_change(&other),
            format!(
                "fiv was built for another floating-point target (aarch64-macos fma -> {})",
                float_build()
            )
        );
        // Written before the key named it: said so, not taken for the same build.
        let older = record.replace(&format!("float {}\n", float_build()), "");
        assert!(recipe.explain_change(&older).contains("(none recorded -> "));
    }
}
