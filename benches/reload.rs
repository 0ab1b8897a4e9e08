//! Hot-reload latency: how long after a scene file is saved `fiv watch` has the new frame
//! written. The frame bench's crowd scenes (1 and 60 objects, 512²) run under `fiv watch
//! --headless --backend cpu` with a warm asset cache; the ground's albedo is edited in place
//! (a change that bakes nothing), and each reload is timed from the write to the watcher's
//! `rendered` line, which it prints once `OUT.exr` and `OUT.png` are in place. So a reload is
//! the file watcher's wake-up, the scene's parse, import and preparation, the cache reads, one
//! frame and the two files.
//!
//! `cargo bench --bench reload` (about a minute on 2 cores), or `-- --counts 1 --reloads 10
//! --backend gpu`. The grids come from `target/bench-cache`, shared with the frame bench.

mod common;
use common::{arg, list_arg};
#[path = "common/crowd.rs"]
mod crowd;
use crowd::crowd_scene;

use std::io::BufRead;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

/// How long a reload (or the first frame, or a cold bake) may take before the bench gives up.
const WAIT: Duration = Duration::from_secs(600);

/// The ground's albedo in the crowd scene, and the edit that toggles it.
const GROUND: &str = "albedo: (0.5, 0.5, 0.5)";
const EDITED: &str = "albedo: (0.5, 0.5, 0.52)";

/// Waits for a line of `lines` starting with `prefix`; the instant it arrived.
fn until(lines: &Receiver<(Instant, String)>, prefix: &str) -> Instant {
    let deadline = Instant::now() + WAIT;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match lines.recv_timeout(left) {
            Ok((at, line)) if line.starts_with(prefix) => return at,
            Ok(_) => {}
            Err(e) => panic!("no `{prefix}` line from fiv watch: {e}"),
        }
    }
}

/// The latencies of `reloads` edits of the scene at `scene` under one watcher.
fn reload_latencies(scene: &Path, cache: &Path, backend: &str, reloads: u32) -> Vec<f64> {
    let fiv = env!("CARGO_BIN_EXE_fiv");
    let bake = Command::new(fiv)
        .args(["bake", "-q", "--cache-dir"])
        .arg(cache)
        .arg(scene)
        .stdout(Stdio::null())
        .status()
        .expect("run fiv bake");
    assert!(bake.success(), "fiv bake {} failed", scene.display());
    let text = std::fs::read_to_string(scene).expect("read scene");
    assert!(
        text.contains(GROUND),
        "the crowd scene has no ground albedo"
    );
    let out = scene.with_extension("");
    let mut child = Command::new(fiv)
        .args([
            "watch",
            "--headless",
            "-q",
            "--backend",
            backend,
            "--reloads",
        ])
        .arg(reloads.to_string())
        .arg("-o")
        .arg(&out)
        .arg("--cache-dir")
        .arg(cache)
        .arg(scene)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("run fiv watch");
    let stdout = child.stdout.take().expect("watcher's output");
    let (send, lines) = channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout)
            .lines()
            .map_while(Result::ok)
        {
            if send.send((Instant::now(), line)).is_err() {
                break;
            }
        }
    });
    until(&lines, "rendered ");
    let mut latencies = Vec::new();
    for k in 0..reloads {
        // Past the watcher's settling, so that each save is a reload of its own.
        std::thread::sleep(Duration::from_secs(1));
        let edited = if k % 2 == 0 {
            text.replace(GROUND, EDITED)
        } else {
            text.clone()
        };
        let saved = Instant::now();
        std::fs::write(scene, edited).expect("save scene");
        let rendered = until(&lines, "rendered ");
        latencies.push(rendered.duration_since(saved).as_secs_f64());
    }
    assert!(
        child.wait().expect("fiv watch").success(),
        "fiv watch failed"
    );
    latencies
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let counts: Vec<usize> = list_arg(&args, "--counts", "1,60");
    let reloads: u32 = arg(&args, "--reloads", 6);
    let backend: String = arg(&args, "--backend", "cpu".to_string());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cache = root.join("target/bench-cache");
    let temp = tempfile::tempdir().expect("temp dir");
    println!("fiv watch --headless --backend {backend}, 512x512, {reloads} reloads a scene:");
    println!();
    println!("| objects | median reload (s) | fastest (s) | slowest (s) |");
    println!("|---|---|---|---|");
    for &count in &counts {
        let scene = crowd_scene(temp.path(), count, 0, 512, "CapOverlap");
        let mut latencies = reload_latencies(&scene, &cache, &backend, reloads.max(1));
        latencies.sort_by(f64::total_cmp);
        let n = latencies.len();
        let median = (latencies[(n - 1) / 2] + latencies[n / 2]) / 2.0;
        println!(
            "| {count} | {median:.3} | {:.3} | {:.3} |",
            latencies[0],
            latencies[n - 1]
        );
    }
}
