//! Scene loads for the window off its event-loop thread: reading, importing and above all baking
//! a big scene takes seconds to minutes, and the window must keep presenting its last frame and
//! answering the mouse meanwhile. One load runs at a time; saves made while it runs coalesce
//! into one more load after it (the newest files win), so a burst of edits costs two loads, not
//! one per save.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use crate::commands::live::{LoadedScene, SceneLoads};
use fiv::assets::AssetCache;
use fiv::watch::Snapshot;

/// A finished load.
pub(crate) struct Loaded {
    /// The scene, or the error that kept it from loading (with its file and line).
    pub scene: Result<LoadedScene, String>,
    /// The watched files as they were when the load began, so a save during the load is seen.
    pub seen: Snapshot,
    pub seconds: f64,
}

/// What a load runs: given the files to snapshot, the finished load.
pub(crate) type LoadFn = dyn Fn(&[PathBuf]) -> Loaded + Send + Sync;

/// Where finished loads go (the window's event loop; a channel in tests).
pub(crate) type DeliverFn = dyn Fn(Loaded) + Send + Sync;

pub(crate) struct SceneLoader {
    load: Arc<LoadFn>,
    deliver: Arc<DeliverFn>,
    busy: bool,
    /// The files of a load asked for while one ran.
    queued: Option<Vec<PathBuf>>,
}

/// The real load: snapshot the watched files, then read, prepare and bake the scene.
pub(crate) fn scene_load(scene: &Path, assets: AssetCache) -> Arc<LoadFn> {
    let scene = scene.to_path_buf();
    let loads = SceneLoads::new(assets);
    Arc::new(move |watched: &[PathBuf]| {
        let seen = fiv::watch::snapshot(watched);
        let start = Instant::now();
        let scene = loads.load(&scene).map_err(|e| format!("{e:#}"));
        Loaded {
            scene,
            seen,
            seconds: start.elapsed().as_secs_f64(),
        }
    })
}

impl SceneLoader {
    pub fn new(load: Arc<LoadFn>, deliver: Arc<DeliverFn>) -> SceneLoader {
        SceneLoader {
            load,
            deliver,
            busy: false,
            queued: None,
        }
    }

    /// Loads on this thread (the first load, before the window opens: its size is the scene's).
    pub fn load_now(&self, watched: &[PathBuf]) -> Loaded {
        (self.load)(watched)
    }

    /// Asks for a load watching `watched`: it starts now unless one is running, in which case
    /// it runs when that one has been delivered. Whether it started now.
    pub fn request(&mut self, watched: Vec<PathBuf>) -> bool {
        if self.busy {
            self.queued = Some(watched);
            return false;
        }
        self.spawn(watched);
        true
    }

    /// Called by the owner once it has a delivered load: starts the queued one, if any. Whether
    /// one started.
    pub fn finished(&mut self) -> bool {
        self.busy = false;
        match self.queued.take() {
            Some(watched) => {
                self.spawn(watched);
                true
            }
            None => false,
        }
    }

    pub fn busy(&self) -> bool {
        self.busy
    }

    fn spawn(&mut self, watched: Vec<PathBuf>) {
        self.busy = true;
        let (load, deliver) = (self.load.clone(), self.deliver.clone());
        std::thread::spawn(move || deliver(load(&watched)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::{channel, Receiver, Sender};
    use std::sync::Mutex;

    /// A load that waits until the test lets it finish, and says which files it was given.
    fn gated() -> (Arc<LoadFn>, Sender<()>, Receiver<Vec<PathBuf>>) {
        let (release, gate) = channel::<()>();
        let (started_tx, started) = channel::<Vec<PathBuf>>();
        let gate = Mutex::new(gate);
        let started_tx = Mutex::new(started_tx);
        let load = Arc::new(move |watched: &[PathBuf]| {
            started_tx.lock().unwrap().send(watched.to_vec()).unwrap();
            gate.lock().unwrap().recv().unwrap();
            Loaded {
                scene: Err("gated".into()),
                seen: fiv::watch::snapshot(&[]),
                seconds: 0.0,
            }
        });
        (load, release, started)
    }

    fn collecting() -> (Arc<DeliverFn>, Receiver<Loaded>) {
        let (tx, rx) = channel();
        let tx = Mutex::new(tx);
        (
            Arc::new(move |l: Loaded| tx.lock().unwrap().send(l).unwrap()),
            rx,
        )
    }

    #[test]
    fn requests_during_a_load_coalesce_into_one_more() {
        let (load, release, started) = gated();
        let (deliver, delivered) = collecting();
        let mut loader = SceneLoader::new(load, deliver);
        let files = |name: &str| vec![PathBuf::from(name)];
        assert!(loader.request(files("first")));
        assert_eq!(started.recv().unwrap(), files("first"));
        // The load is held: the caller was not (it got here), and later saves queue.
        assert!(loader.busy());
        assert!(!loader.request(files("second")));
        assert!(!loader.request(files("third")));
        release.send(()).unwrap();
        delivered.recv().unwrap();
        // One more load, with the newest files.
        assert!(loader.finished());
        assert_eq!(started.recv().unwrap(), files("third"));
        release.send(()).unwrap();
        delivered.recv().unwrap();
        assert!(!loader.finished());
        assert!(!loader.busy());
        assert!(started.try_recv().is_err(), "no third load");
    }

    #[test]
    fn a_real_scene_loads_on_the_worker_and_a_broken_one_reports_its_line() {
        let cache = tempfile::tempdir().unwrap();
        let assets = AssetCache::open(cache.path()).unwrap();
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let (deliver, delivered) = collecting();
        let scene = root.join("scenes/tiny.ron");
        let mut loader = SceneLoader::new(scene_load(&scene, assets), deliver);
        assert!(loader.request(vec![scene.clone()]));
        let loaded = delivered.recv().unwrap();
        let ok = loaded.scene.expect("tiny loads");
        assert!(ok.files.contains(&scene) && !ok.fiv.grids.is_empty());
        assert!(!loader.finished());

        let dir = tempfile::tempdir().unwrap();
        let broken = dir.path().join("broken.ron");
        std::fs::write(&broken, "(\n  version: 1,\n  camera: oops,\n)\n").unwrap();
        let (deliver, delivered) = collecting();
        let assets = AssetCache::open(cache.path()).unwrap();
        let mut loader = SceneLoader::new(scene_load(&broken, assets), deliver);
        loader.request(vec![broken.clone()]);
        let err = delivered
            .recv()
            .unwrap()
            .scene
            .err()
            .expect("a broken scene fails");
        assert!(err.contains("broken.ron:3"), "{err}");
    }
}
