//! The bad-input corpus: every file in `tests/bad_input/` is one hostile input or fault, with the
//! command to run, the exit code and the message expected, and what must hold of the files
//! afterwards. Each case runs the real binary in a folder of its own, bounded in time: a panic, a
//! hang, a wrong exit code, a message that does not say what it must, or an output file that was
//! lost, half-written or holds Inf/NaN fails the case. All cases run; the failures are listed.
//!
//! Case format (`#` lines are comments):
//!
//! ```text
//! args: render tiny.ron -o out/frame        the fiv command line, run in the case's folder
//! exit: 1                                   the expected exit code
//! stderr: tiny.ron:3:5: field `key`         substrings stderr must contain ({dir}: the folder)
//! stdout: ...                               substrings stdout must contain
//! setup: tiny                               the shipped tiny scene, its mesh and map copied in
//! setup: run render tiny.ron -o out/frame   a command that must succeed before the case
//! setup: replace-entries fifo|dir|zero-link|truncate N   every cache entry replaced so
//! setup: mkdir P | remove P | fifo P | symlink P -> T   file system objects
//! setup: copy R P                          a repository file R copied to P
//! setup: hardlink P -> T                   P a hard link to the case's file T
//! setup: file-size-limit KB                 the case's command runs under `ulimit -f KB`
//!                                           (writes past it fail with EFBIG, as on a full disk)
//! setup: address-space-limit MB             the case's command runs under `ulimit -v` (RLIMIT_AS)
//! check: unchanged P                        P holds what it held before the command
//! check: absent P | exists P                P does (not) exist after the command
//! check: finite P                           the EXR at P has only finite pixels
//! check: no-temporaries P                   the folder P has no leftover temporary files
//! check: untouched                          every file, link and FIFO there before the command,
//!                                           outside `out/` and `cache/`, is there after it as
//!                                           it was (the same bytes, the same link target)
//! --- text: P                               a file written before the case (until the next ---)
//! --- hex: P                                the same, as hex bytes
//! ```

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// No case may run longer: a hang is a failure, not a stuck CI job.
const CASE_TIMEOUT: Duration = Duration::from_secs(120);

#[derive(Debug, Default)]
struct Case {
    name: String,
    args: Vec<String>,
    exit: Option<i32>,
    stderr: Vec<String>,
    stdout: Vec<String>,
    setup: Vec<String>,
    checks: Vec<String>,
    files: Vec<(String, Vec<u8>)>,
    /// `ulimit` options the case's command runs under (`-f KB`, `-v KB`).
    ulimits: Vec<String>,
}

fn parse_case(name: &str, text: &str) -> Case {
    let mut case = Case {
        name: name.to_string(),
        ..Case::default()
    };
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix("--- ") {
            let (kind, path) = rest.split_once(": ").expect("--- text: P or --- hex: P");
            let mut body = String::new();
            while let Some(l) = lines.peek() {
                if l.starts_with("--- ") {
                    break;
                }
                body.push_str(l);
                body.push('\n');
                lines.next();
            }
            let bytes = match kind {
                "text" => body.into_bytes(),
                "hex" => body
                    .split_whitespace()
                    .map(|h| u8::from_str_radix(h, 16).expect("hex byte"))
                    .collect(),
                other => panic!("{name}: unknown file kind {other}"),
            };
            case.files.push((path.trim().to_string(), bytes));
            continue;
        }
        let (key, value) = line
            .split_once(':')
            .unwrap_or_else(|| panic!("{name}: bad line {line:?}"));
        let value = value.trim().to_string();
        match key {
            "args" => case.args = split_args(&value),
            "exit" => case.exit = Some(value.parse().expect("exit code")),
            "stderr" => case.stderr.push(value),
            "stdout" => case.stdout.push(value),
            "setup" => {
                if let Some(kb) = value.strip_prefix("file-size-limit ") {
                    let kb: u64 = kb.parse().expect("KB");
                    case.ulimits.push(format!("-f {kb}"));
                } else if let Some(mb) = value.strip_prefix("address-space-limit ") {
                    let mb: u64 = mb.parse().expect("MB");
                    case.ulimits.push(format!("-v {}", mb * 1024));
                } else {
                    case.setup.push(value);
                }
            }
            "check" => case.checks.push(value),
            other => panic!("{name}: unknown key {other}"),
        }
    }
    assert!(!case.args.is_empty(), "{name}: no args");
    assert!(case.exit.is_some(), "{name}: no exit code");
    case
}

/// Whitespace-separated, with "double quotes" grouping.
fn split_args(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut any = false;
    for c in s.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                any = true;
            }
            c if c.is_whitespace() && !quoted => {
                if any {
                    out.push(std::mem::take(&mut cur));
                    any = false;
                }
            }
            c => {
                cur.push(c);
                any = true;
            }
        }
    }
    if any {
        out.push(cur);
    }
    out
}

struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    timed_out: bool,
}

fn run_fiv(dir: &Path, args: &[String], ulimits: &[String]) -> Outcome {
    let bin = env!("CARGO_BIN_EXE_fiv");
    let mut cmd = if ulimits.is_empty() {
        Command::new(bin)
    } else {
        // SIGXFSZ ignored, so an over-long write fails with EFBIG like a full disk would.
        let limits: String = ulimits.iter().map(|u| format!("ulimit {u}; ")).collect();
        let mut c = Command::new("bash");
        c.arg("-c")
            .arg(format!("trap '' XFSZ; {limits}exec \"$0\" \"$@\""))
            .arg(bin);
        c
    };
    cmd.args(args)
        .current_dir(dir)
        .env_remove("FIV_CACHE_DIR")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("start fiv");
    let stdout = child.stdout.take().unwrap();
    let stderr = child.stderr.take().unwrap();
    let read = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = r.read_to_end(&mut s);
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let (out, err) = (read(Box::new(stdout)), read(Box::new(stderr)));
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > CASE_TIMEOUT {
            timed_out = true;
            let _ = child.kill();
            break child.wait().expect("wait");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Outcome {
        code: status.code(),
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
        timed_out,
    }
}

fn copy_tiny(dir: &Path) {
    let scenes = common::repo().join("scenes");
    for f in [
        "tiny.ron",
        "meshes/sphere.obj",
        "meshes/plane.obj",
        "envmaps/venice_sunset_1k.hdr",
    ] {
        let to = dir.join(f);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(scenes.join(f), &to).unwrap();
    }
}

fn replace_entries(dir: &Path, how: &str) -> Result<(), String> {
    let cache = dir.join("cache");
    let mut n = 0;
    for e in std::fs::read_dir(&cache)
        .map_err(|e| e.to_string())?
        .flatten()
    {
        let p = e.path();
        if p.extension().and_then(|x| x.to_str()) != Some("fiv") {
            continue;
        }
        n += 1;
        let bytes = std::fs::read(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        let mut words = how.split_whitespace();
        match words.next() {
            Some("fifo") => mkfifo(&p),
            Some("dir") => std::fs::create_dir(&p).unwrap(),
            Some("zero-link") => std::os::unix::fs::symlink("/dev/zero", &p).unwrap(),
            Some("truncate") => {
                let keep: usize = words.next().unwrap().parse().unwrap();
                std::fs::write(&p, &bytes[..keep.min(bytes.len())]).unwrap();
            }
            Some("flip-last-byte") => {
                let mut b = bytes;
                *b.last_mut().unwrap() ^= 0xff;
                std::fs::write(&p, b).unwrap();
            }
            _ => return Err(format!("unknown replace-entries {how}")),
        }
    }
    if n == 0 {
        return Err("replace-entries: the cache has no entries".into());
    }
    Ok(())
}

fn mkfifo(p: &Path) {
    let ok = Command::new("mkfifo").arg(p).status().unwrap().success();
    assert!(ok, "mkfifo {}", p.display());
}

fn setup(dir: &Path, case: &Case) -> Result<(), String> {
    for (path, bytes) in &case.files {
        let p = dir.join(path);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    for step in &case.setup {
        let (verb, rest) = step.split_once(' ').unwrap_or((step, ""));
        match verb {
            "tiny" => copy_tiny(dir),
            "mkdir" => std::fs::create_dir_all(dir.join(rest)).unwrap(),
            "remove" => std::fs::remove_file(dir.join(rest)).unwrap(),
            "copy" => {
                let (from, to) = rest.split_once(' ').expect("copy REPO-PATH P");
                let to = dir.join(to);
                std::fs::create_dir_all(to.parent().unwrap()).unwrap();
                std::fs::copy(common::repo().join(from), to).unwrap();
            }
            "fifo" => {
                let p = dir.join(rest);
                std::fs::create_dir_all(p.parent().unwrap()).unwrap();
                mkfifo(&p)
            }
            "symlink" => {
                let (p, target) = rest.split_once(" -> ").expect("symlink P -> T");
                std::os::unix::fs::symlink(target, dir.join(p)).unwrap();
            }
            "hardlink" => {
                let (p, target) = rest.split_once(" -> ").expect("hardlink P -> T");
                std::fs::hard_link(dir.join(target), dir.join(p)).unwrap();
            }
            "replace-entries" => replace_entries(dir, rest)?,
            "run" => {
                let o = run_fiv(dir, &split_args(rest), &[]);
                if o.code != Some(0) {
                    return Err(format!("setup `{rest}` failed: {}", o.stderr));
                }
            }
            other => return Err(format!("unknown setup {other}")),
        }
    }
    Ok(())
}

/// What is in the case's folder outside `out/` and `cache/`: each file's bytes, each link's
/// target, each FIFO (never opened).
fn snapshot(dir: &Path) -> HashMap<String, String> {
    fn walk(root: &Path, at: &Path, into: &mut HashMap<String, String>) {
        for e in std::fs::read_dir(at).into_iter().flatten().flatten() {
            let path = e.path();
            let rel = path.strip_prefix(root).unwrap().display().to_string();
            if rel == "out" || rel == "cache" {
                continue;
            }
            let Ok(t) = e.file_type() else { continue };
            let what = if t.is_symlink() {
                format!("link to {}", std::fs::read_link(&path).unwrap().display())
            } else if t.is_dir() {
                walk(root, &path, into);
                continue;
            } else if t.is_file() {
                format!("{:?}", fingerprint(&std::fs::read(&path).unwrap()))
            } else {
                "special file".to_string()
            };
            into.insert(rel, what);
        }
    }
    let mut into = HashMap::new();
    walk(dir, dir, &mut into);
    into
}

/// A file's bytes, summarised for comparison (length and a 64-bit FNV-1a hash).
fn fingerprint(bytes: &[u8]) -> (usize, u64) {
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    });
    (bytes.len(), hash)
}

/// Every pixel of an EXR, or why it cannot be read.
fn exr_is_finite(p: &Path) -> Result<bool, String> {
    let img = fiv::output::read_exr(p)?;
    Ok(img.pixels.iter().all(|c| c.is_finite()))
}

/// Runs a case; `Ok` carries its error line, else the last line of its stderr (for the report).
fn run_case(case: &Case) -> Result<String, String> {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    setup(dir, case)?;
    let mut before: HashMap<String, Option<Vec<u8>>> = HashMap::new();
    for c in &case.checks {
        if let Some(p) = c.strip_prefix("unchanged ") {
            before.insert(p.to_string(), std::fs::read(dir.join(p)).ok());
        }
    }
    let untouched = case
        .checks
        .iter()
        .any(|c| c == "untouched")
        .then(|| snapshot(dir));
    let o = run_fiv(dir, &case.args, &case.ulimits);
    let subst = |s: &str| s.replace("{dir}", &dir.display().to_string());
    let mut problems = Vec::new();
    if o.timed_out {
        problems.push(format!("hung: killed after {CASE_TIMEOUT:?}"));
    }
    if o.stderr.contains("panicked") || o.code == Some(101) {
        problems.push("panicked".to_string());
    }
    if o.code != case.exit {
        problems.push(format!("exit {:?}, expected {:?}", o.code, case.exit));
    }
    for want in &case.stderr {
        if !o.stderr.contains(&subst(want)) {
            problems.push(format!("stderr lacks {:?}", subst(want)));
        }
    }
    for want in &case.stdout {
        if !o.stdout.contains(&subst(want)) {
            problems.push(format!("stdout lacks {:?}", subst(want)));
        }
    }
    for c in &case.checks {
        let (verb, p) = c.split_once(' ').unwrap_or((c, ""));
        let path = dir.join(p);
        let ok = match verb {
            "unchanged" => before[p] == std::fs::read(&path).ok(),
            "untouched" => {
                let after = snapshot(dir);
                let changed: Vec<&String> = untouched
                    .iter()
                    .flatten()
                    .filter(|(p, what)| after.get(*p) != Some(what))
                    .map(|(p, _)| p)
                    .collect();
                if !changed.is_empty() {
                    problems.push(format!("changed or removed: {changed:?}"));
                }
                changed.is_empty()
            }
            "absent" => !path.exists() && path.symlink_metadata().is_err(),
            "exists" => path.is_file(),
            "finite" => exr_is_finite(&path).unwrap_or(false),
            "no-temporaries" => std::fs::read_dir(&path).is_ok_and(|rd| {
                rd.flatten().all(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    !(n.ends_with(".tmp") || n.ends_with(".part"))
                })
            }),
            other => return Err(format!("unknown check {other}")),
        };
        if !ok {
            problems.push(format!("check failed: {c}"));
        }
    }
    if problems.is_empty() {
        let error = o.stderr.lines().find(|l| l.starts_with("error:"));
        let last = o.stderr.lines().rev().find(|l| !l.trim().is_empty());
        let line = error.or(last).unwrap_or("");
        Ok(line.replace(&dir.display().to_string(), "{dir}"))
    } else {
        Err(format!(
            "{}\n    args: {:?}\n    stderr: {}\n    stdout: {}",
            problems.join("; "),
            case.args,
            o.stderr.trim(),
            o.stdout.trim()
        ))
    }
}

fn corpus() -> Vec<(PathBuf, Case)> {
    let dir = common::repo().join("tests/bad_input");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("case"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&p).unwrap();
            let case = parse_case(&name, &text);
            (p, case)
        })
        .collect()
}

#[test]
fn every_bad_input_gets_its_expected_error_and_loses_nothing() {
    let cases = corpus();
    assert!(cases.len() >= 60, "the corpus has {} cases", cases.len());
    // Only cases matching FIV_CASE run when it is set (for working on one).
    let only = std::env::var("FIV_CASE").ok();
    let selected: Vec<&Case> = cases
        .iter()
        .map(|(_, c)| c)
        .filter(|c| only.as_deref().is_none_or(|o| c.name.contains(o)))
        .collect();
    let results: Vec<(&Case, Result<String, String>)> = std::thread::scope(|s| {
        let chunks: Vec<_> = selected
            .chunks(selected.len().div_ceil(2).max(1))
            .map(|chunk| {
                s.spawn(move || chunk.iter().map(|c| (*c, run_case(c))).collect::<Vec<_>>())
            })
            .collect();
        chunks.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    // FIV_CORPUS_REPORT=FILE: each case's exit code and message, a Markdown table (docs/).
    if let Ok(report) = std::env::var("FIV_CORPUS_REPORT") {
        let mut table = String::from("| case | exit | message (the error line, else the last line of stderr) |\n|---|---|---|\n");
        for (c, r) in &results {
            if let Ok(message) = r {
                table.push_str(&format!(
                    "| {} | {} | {} |\n",
                    c.name,
                    c.exit.unwrap_or(-1),
                    message.replace('|', "\\|")
                ));
            }
        }
        std::fs::write(report, table).unwrap();
    }
    let failures: Vec<String> = results
        .iter()
        .filter_map(|(c, r)| r.as_ref().err().map(|e| format!("{}: {e}", c.name)))
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        selected.len(),
        failures.join("\n")
    );
    eprintln!("{} bad-input cases passed", selected.len());
}
