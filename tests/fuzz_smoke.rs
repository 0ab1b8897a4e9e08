//! A bounded smoke run of the fuzz targets (`fuzz/targets.rs`, the bodies `cargo fuzz` runs) on
//! stable Rust, so CI exercises them on every change: each target's seeds (`fuzz/seeds.txt`) as
//! they are, then a fixed number of deterministic mutations of them (bit flips, interesting
//! bytes, insertions, deletions, truncations, splices). A panic is a failure; the input that
//! caused it is saved under `target/fuzz-smoke-findings/` to replay with `cargo fuzz run`.
//! The long runs (≥ 1 M executions a target) are `fuzz/run`; their figures are in docs/.

#[path = "../fuzz/targets.rs"]
mod targets;

mod common;

/// Mutated inputs per target: about a second or two each on the reference machine.
const MUTATIONS: usize = 400;

/// xorshift64*: the mutations must be the same on every run (a failure reproduces).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(rng: &mut Rng, seeds: &[Vec<u8>], input: &mut Vec<u8>) {
    const INTERESTING: [u8; 8] = [0x00, 0xff, 0x7f, 0x80, b'\n', b'"', b'(', b'9'];
    for _ in 0..1 + rng.below(4) {
        let len = input.len();
        match rng.below(7) {
            0 if len > 0 => {
                let at = rng.below(len);
                input[at] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let at = rng.below(len);
                input[at] = INTERESTING[rng.below(INTERESTING.len())];
            }
            2 => {
                let at = rng.below(len + 1);
                let bytes: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next() as u8).collect();
                input.splice(at..at, bytes);
            }
            3 if len > 0 => {
                let at = rng.below(len);
                let end = (at + 1 + rng.below(64)).min(len);
                input.drain(at..end);
            }
            4 => input.truncate(rng.below(len + 1)),
            5 if len > 0 => {
                // Repeat a chunk (counts, nesting, and lengths that no longer match).
                let at = rng.below(len);
                let end = (at + 1 + rng.below(256)).min(len);
                let chunk = input[at..end].to_vec();
                input.splice(at..at, chunk);
            }
            _ => {
                let other = &seeds[rng.below(seeds.len())];
                let at = rng.below(len + 1);
                let from = rng.below(other.len() + 1);
                input.truncate(at);
                input.extend_from_slice(&other[from..]);
            }
        }
    }
}

#[test]
fn every_fuzz_target_survives_its_seeds_and_their_mutations() {
    let repo = common::repo();
    let findings = repo.join("target/fuzz-smoke-findings");
    let mut failed = Vec::new();
    for name in targets::TARGETS {
        let files = targets::seed_files(&repo, name);
        assert!(!files.is_empty(), "fuzz target {name} has no seed files");
        let seeds: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap()).collect();
        let mut rng =
            Rng(0x9e37_79b9_7f4a_7c15 ^ name.len() as u64 ^ (name.as_bytes()[0] as u64) << 32);
        let inputs = seeds.iter().cloned().chain((0..MUTATIONS).map(|_| {
            let mut input = seeds[rng.below(seeds.len())].clone();
            mutate(&mut rng, &seeds, &mut input);
            input
        }));
        for (i, input) in inputs.enumerate() {
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                targets::run(name, &input)
            }));
            if outcome.is_err() {
                std::fs::create_dir_all(&findings).unwrap();
                let saved = findings.join(format!("{name}-{i}.bin"));
                std::fs::write(&saved, &input).unwrap();
                failed.push(format!(
                    "{name}: input {i} panicked (saved to {})",
                    saved.display()
                ));
            }
        }
    }
    let _ = std::fs::remove_dir_all(
        std::env::temp_dir().join(format!("fiv-fuzz-{}", std::process::id())),
    );
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}
