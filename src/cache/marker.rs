//! What marks a folder as a fiv cache, and which names in one are fiv's: a render or bake
//! uses only a marked folder (or one holding nothing but what a cache holds), and `clean` and
//! `gc` remove only these names, never another file found there.

use std::path::{Path, PathBuf};

use super::CacheKey;

/// The file that marks a folder as a fiv cache: a cache directory tag
/// (<https://bford.info/cachedir/>, which backup tools skip), naming fiv.
pub const MARKER: &str = "CACHEDIR.TAG";

pub(super) const MARKER_TEXT: &str = "Signature: 8a477f597d28d172789f06886806bc55\n\
# This file is a cache directory tag created by fiv: the folder is fiv's asset cache.\n\
# For information about cache directory tags, see https://bford.info/cachedir/\n";

/// Whether `dir` carries fiv's marker.
pub(super) fn is_marked(dir: &Path) -> bool {
    let path = dir.join(MARKER);
    std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file())
        && crate::input::read_text(&path, 4096).is_ok_and(|t| {
            t.starts_with("Signature: 8a477f597d28d172789f06886806bc55") && t.contains("fiv")
        })
}

/// Whether `name` is a temporary of an entry being written (`NAME.PID.N.part`) or a bake's
/// lock (`<key>.lock`).
pub(super) fn is_part_name(name: &str) -> bool {
    name.ends_with(".part")
        || name
            .strip_suffix(".lock")
            .is_some_and(|k| CacheKey::from_hex(k).is_some())
}

/// Whether `name` is an index record's (`<64 hex digits>.txt`).
pub(super) fn is_index_name(name: &str) -> bool {
    name.strip_suffix(".txt")
        .is_some_and(|k| CacheKey::from_hex(k).is_some())
}

/// Whether `name` is an entry's (`<64 hex digits>.fiv`).
fn is_entry_name(name: &str) -> bool {
    name.strip_suffix(".fiv")
        .is_some_and(|k| CacheKey::from_hex(k).is_some())
}

/// The first thing in `dir` (and its `tmp/`, `index/`) that fiv does not write in a cache, or
/// `None` when it holds only entries, index records, temporaries (or nothing, or is missing).
pub(super) fn first_foreign_item(dir: &Path) -> Option<PathBuf> {
    let listed = |d: &Path| -> Vec<(PathBuf, String, bool)> {
        std::fs::read_dir(d).map_or(Vec::new(), |rd| {
            rd.flatten()
                .map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
                    (e.path(), name, is_dir)
                })
                .collect()
        })
    };
    for (path, name, is_dir) in listed(dir) {
        let ours = match name.as_str() {
            "tmp" if is_dir => listed(&path).iter().all(|(_, n, d)| !d && is_part_name(n)),
            "index" if is_dir => listed(&path).iter().all(|(_, n, d)| !d && is_index_name(n)),
            n => n == MARKER || is_entry_name(n),
        };
        if !ours {
            return Some(path);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cache::{Cache, Recipe};

    #[test]
    fn a_cache_is_marked_at_creation_and_a_folder_of_the_users_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let new = dir.path().join("new");
        Cache::open(&new).unwrap();
        assert_eq!(
            std::fs::read_to_string(new.join(MARKER)).unwrap(),
            MARKER_TEXT
        );
        Cache::open_existing(&new).unwrap();
        // The user's folder: nothing in it is touched by any cache command.
        let home = dir.path().join("home");
        std::fs::create_dir_all(home.join("tmp")).unwrap();
        std::fs::create_dir_all(home.join("index")).unwrap();
        for f in ["tmp/notes.txt", "index/list.txt", "work.fiv", "photo.hdr"] {
            std::fs::write(home.join(f), f).unwrap();
        }
        let e = Cache::open(&home).unwrap_err().to_string();
        assert!(
            e.contains("is not a fiv cache") && e.contains("did not write"),
            "{e}"
        );
        let e = Cache::open_existing(&home).unwrap_err().to_string();
        assert!(e.contains("has no CACHEDIR.TAG written by fiv"), "{e}");
        for f in ["tmp/notes.txt", "index/list.txt", "work.fiv", "photo.hdr"] {
            assert_eq!(std::fs::read_to_string(home.join(f)).unwrap(), f);
        }
        assert!(!home.join(MARKER).exists());
    }

    #[test]
    fn an_older_unmarked_cache_is_adopted_and_clean_removes_only_what_fiv_wrote() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::open(dir.path()).unwrap();
        let recipe = Recipe {
            baker: "test",
            version: 1,
            settings: "s".into(),
            inputs: vec![],
        };
        cache.put(&recipe, "id", "meta", b"payload").unwrap();
        // As an older fiv left it: no marker.
        std::fs::remove_file(dir.path().join(MARKER)).unwrap();
        assert!(Cache::open_existing(dir.path()).is_err());
        let cache = Cache::open(dir.path()).unwrap();
        assert!(is_marked(dir.path()));
        // Files put there by hand since are not fiv's: clean keeps them.
        std::fs::write(dir.path().join("mine.fiv"), "mine").unwrap();
        std::fs::write(dir.path().join("index/mine.txt"), "mine").unwrap();
        std::fs::write(dir.path().join("tmp/mine.txt"), "mine").unwrap();
        assert!(cache.clean().unwrap() > 0);
        assert!(cache.get(&recipe, "id").is_err());
        for f in ["mine.fiv", "index/mine.txt", "tmp/mine.txt", MARKER] {
            assert!(dir.path().join(f).exists(), "{f}");
        }
    }
}
