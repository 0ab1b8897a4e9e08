//! Concurrent bakes of one scene on one cache (a job array's tasks started together): the wall
//! time of three `fiv bake` processes started at once against one process alone, each round on
//! a fresh cache, and how many entries the three baked in all (each entry once is the target:
//! the others wait on the entry's lock and take the first's entry). Target: three take at most
//! 1.3× one.
//!
//! `cargo bench --bench shared_bake` (the shipped bunny scene, 3 rounds, about 2 minutes on 2
//! cores), or `-- --scene scenes/tiny.ron --rounds 5 --processes 4`.

mod common;
use common::arg;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// Runs `processes` bakes of `scene` at once on a fresh cache: the wall seconds until the last
/// ends, and the entries they baked in all (their `baked … because:` lines).
fn bake_together(fiv: &str, scene: &Path, processes: usize) -> (f64, usize) {
    let cache = tempfile::tempdir().expect("a cache folder");
    let start = Instant::now();
    let children: Vec<_> = (0..processes)
        .map(|_| {
            Command::new(fiv)
                .args(["bake", "--cache-dir"])
                .arg(cache.path())
                .arg(scene)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("fiv bake")
        })
        .collect();
    let mut baked = 0;
    for child in children {
        let out = child.wait_with_output().expect("fiv bake");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        baked += text
            .lines()
            .filter(|l| l.starts_with("baked ") && l.contains(" because: "))
            .count();
    }
    (start.elapsed().as_secs_f64(), baked)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<String> = std::env::args().collect();
    let scene = root.join(arg(&args, "--scene", "scenes/bunny.ron".to_string()));
    let rounds: usize = arg(&args, "--rounds", 3);
    let processes: usize = arg(&args, "--processes", 3);
    let fiv = env!("CARGO_BIN_EXE_fiv");
    let (mut alone, mut together, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    let (mut entries, mut baked_together) = (0, Vec::new());
    // One and many in turn, so a drift in the machine's speed falls on both.
    for round in 0..rounds {
        let (one, n) = bake_together(fiv, &scene, 1);
        let (many, baked) = bake_together(fiv, &scene, processes);
        entries = n;
        println!(
            "round {round}: one bake {one:.2} s ({n} entries), {processes} at once {many:.2} s \
             ({baked} entries baked in all), ×{:.2}",
            many / one
        );
        alone.push(one);
        together.push(many);
        ratios.push(many / one);
        baked_together.push(baked);
    }
    let ratio = median(ratios);
    println!(
        "{}: one bake {:.2} s, {processes} at once {:.2} s (medians of {rounds}); ratio ×{ratio:.2} \
         (target ≤ ×1.3: {}); entries baked by {processes} processes: {:?} of {entries} each round",
        scene.display(),
        median(alone),
        median(together),
        if ratio <= 1.3 { "met" } else { "MISSED" },
        baked_together
    );
}
