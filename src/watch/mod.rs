//! Watching the files a scene is made of (algorithms are elsewhere: this only says *when* to
//! reload). Folders are watched, not files, so editors that save by writing a temporary file
//! and renaming it over the original are seen; events are debounced; and a change counts only
//! when a watched file's content hash differs from the last one seen, so a touch, or a save
//! that writes the same bytes, does nothing.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use notify::{RecursiveMode, Watcher};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum WatchError {
    #[error("cannot watch {path}: {message}", path = path.display())]
    Watch { path: PathBuf, message: String },
}

/// Content hash of a file, `None` while it is missing or unreadable (a rename in progress).
fn content_hash(path: &Path) -> Option<blake3::Hash> {
    std::fs::read(path).ok().map(|b| blake3::hash(&b))
}

/// What a set of files holds now, to be taken *before* they are read for a reload: a save
/// that lands while the reload runs then still counts as a change.
pub type Snapshot = BTreeMap<PathBuf, Option<blake3::Hash>>;

pub fn snapshot<'a>(files: impl IntoIterator<Item = &'a PathBuf>) -> Snapshot {
    files
        .into_iter()
        .map(|f| {
            let f = std::path::absolute(f).unwrap_or_else(|_| f.clone());
            let h = content_hash(&f);
            (f, h)
        })
        .collect()
}

pub struct FileWatch {
    watcher: notify::RecommendedWatcher,
    events: Receiver<notify::Result<notify::Event>>,
    folders: BTreeSet<PathBuf>,
    /// Each watched file and the hash of its content when last seen.
    files: BTreeMap<PathBuf, Option<blake3::Hash>>,
}

impl FileWatch {
    pub fn new() -> Result<FileWatch, WatchError> {
        let (tx, events) = channel();
        let watcher = notify::recommended_watcher(tx).map_err(|e| WatchError::Watch {
            path: PathBuf::from("."),
            message: e.to_string(),
        })?;
        Ok(FileWatch {
            watcher,
            events,
            folders: BTreeSet::new(),
            files: BTreeMap::new(),
        })
    }

    /// Watches exactly `files` from now on (their folders, non-recursively). Their content as
    /// seen is the one in `seen` (taken before they were read) where it has them, else what
    /// they hold now.
    pub fn set_files(
        &mut self,
        files: impl IntoIterator<Item = PathBuf>,
        seen: Option<&Snapshot>,
    ) -> Result<(), WatchError> {
        let files: Snapshot = files
            .into_iter()
            .map(|f| {
                let f = std::path::absolute(&f).unwrap_or(f);
                let h = match seen.and_then(|s| s.get(&f)) {
                    Some(h) => *h,
                    None => content_hash(&f),
                };
                (f, h)
            })
            .collect();
        let folders: BTreeSet<PathBuf> = files
            .keys()
            .filter_map(|f| f.parent().map(Path::to_path_buf))
            .collect();
        for gone in self.folders.difference(&folders) {
            let _ = self.watcher.unwatch(gone);
        }
        for new in folders.difference(&self.folders) {
            self.watcher
                .watch(new, RecursiveMode::NonRecursive)
                .map_err(|e| WatchError::Watch {
                    path: new.clone(),
                    message: e.to_string(),
                })?;
        }
        self.folders = folders;
        self.files = files;
        Ok(())
    }

    /// Blocks until a watched file's content changes (after `debounce` of quiet), and returns the
    /// changed files; `None` if `timeout` passes first.
    pub fn next_change(
        &mut self,
        debounce: Duration,
        timeout: Option<Duration>,
    ) -> Option<Vec<PathBuf>> {
        let deadline = timeout.map(|t| Instant::now() + t);
        // A change made before the folders were watched has no event: look first.
        let pending = self.changed_files();
        if !pending.is_empty() {
            return Some(pending);
        }
        loop {
            let wait = deadline.map(|d| d.saturating_duration_since(Instant::now()));
            let first = match wait {
                Some(w) => self.events.recv_timeout(w),
                None => self
                    .events
                    .recv()
                    .map_err(|_| RecvTimeoutError::Disconnected),
            };
            match first {
                Ok(_) => {}
                Err(_) => return None,
            }
            // Debounce: drain until the folders have been quiet for `debounce`.
            while self.events.recv_timeout(debounce).is_ok() {}
            let changed = self.changed_files();
            if !changed.is_empty() {
                return Some(changed);
            }
        }
    }

    /// Files whose content differs from the last seen, now marked seen.
    fn changed_files(&mut self) -> Vec<PathBuf> {
        self.files
            .iter_mut()
            .filter_map(|(f, seen)| {
                let now = content_hash(f);
                (now != *seen).then(|| {
                    *seen = now;
                    f.clone()
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sees_content_changes_and_renames_but_not_touches() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("scene.ron");
        std::fs::write(&file, "one").unwrap();
        let mut w = FileWatch::new().unwrap();
        let before = snapshot([&file]);
        w.set_files([file.clone()], None).unwrap();
        let short = Some(Duration::from_millis(600));
        let debounce = Duration::from_millis(100);
        // Same bytes again: no change.
        std::fs::write(&file, "one").unwrap();
        assert_eq!(w.next_change(debounce, short), None);
        // In place.
        std::fs::write(&file, "two").unwrap();
        let changed = w.next_change(debounce, short).unwrap();
        assert!(changed[0].ends_with("scene.ron"));
        // Write a temporary file and rename it over the original, as many editors do.
        let tmp = dir.path().join(".scene.ron.swp");
        std::fs::write(&tmp, "three").unwrap();
        std::fs::rename(&tmp, &file).unwrap();
        assert!(w.next_change(debounce, short).is_some());
        // Another file in the folder is not ours.
        std::fs::write(dir.path().join("other.txt"), "x").unwrap();
        assert_eq!(w.next_change(debounce, short), None);
        // A save that landed while a reload read the files (after the snapshot, before the
        // watch): seen at once, without an event.
        let mut late = FileWatch::new().unwrap();
        assert_eq!(before.values().next().unwrap(), &Some(blake3::hash(b"one")));
        late.set_files([file.clone()], Some(&before)).unwrap();
        assert!(late.next_change(debounce, Some(Duration::ZERO)).is_some());
    }
}
