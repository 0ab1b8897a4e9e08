//! Batch rendering: scene lists, shards, and the summary table.
//!
//! A scene-list file is either a RON list of paths (`["a.ron", "lists/more.txt"]`) or a text
//! file with one path a line (`#` starts a comment); paths are relative to the list's folder and
//! may name further lists. `--shard i/n` keeps every n-th scene from the i-th (0-based) of the
//! expanded list, so a job array of n tasks covers the list once.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// One part of a scene list split `count` ways.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Shard {
    pub index: usize,
    pub count: usize,
}

/// `--shard i/n` with `0 ≤ i < n`.
pub(crate) fn parse_shard(s: &str) -> Result<Shard, String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected i/n (for example 0/4), got `{s}`"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{v}` in `{s}` is not a whole number"))
    };
    let (index, count) = (parse(i)?, parse(n)?);
    if count == 0 || index >= count {
        return Err(format!("shard `{s}`: need 0 ≤ i < n"));
    }
    Ok(Shard { index, count })
}

/// Whether a file is a scene list rather than a scene.
fn is_list(path: &Path, text: &str) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if matches!(ext, "txt" | "list") {
        return true;
    }
    // A RON list: the first thing that is not a comment is `[` (a scene starts with `(`).
    let mut rest = text.trim_start();
    while let Some(after) = rest.strip_prefix("//") {
        rest = after.split_once('\n').map_or("", |(_, r)| r).trim_start();
    }
    ext == "ron" && rest.starts_with('[')
}

/// The most entries the lists of one command may name in all, counting every time a list is
/// reached: lists that name each other (within the nesting limit) would otherwise fan out
/// exponentially.
pub(crate) const MAX_LIST_ENTRIES: usize = 100_000;

/// The command line's scenes with every list expanded in place.
#[derive(Debug, Default)]
pub(crate) struct Expanded {
    /// Each scene once, in the order first named.
    pub scenes: Vec<PathBuf>,
    /// Every list file read (inputs of the run, which no output may replace).
    pub lists: Vec<PathBuf>,
    /// Scenes named again after their first time (rendered once).
    pub repeated: Vec<PathBuf>,
    entries: usize,
}

/// The scenes named on the command line, with every list expanded in place; a scene named
/// twice (the same file by any path) is kept once.
pub(crate) fn expand(inputs: &[PathBuf]) -> Result<Expanded> {
    let mut out = Expanded::default();
    let mut seen = std::collections::HashSet::new();
    for input in inputs {
        expand_into(input, 0, &mut out, &mut seen)?;
    }
    Ok(out)
}

fn push_scene(path: &Path, out: &mut Expanded, seen: &mut std::collections::HashSet<PathBuf>) {
    let identity = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    if seen.insert(identity) {
        out.scenes.push(path.to_path_buf());
    } else {
        out.repeated.push(path.to_path_buf());
    }
}

fn expand_into(
    path: &Path,
    depth: usize,
    out: &mut Expanded,
    seen: &mut std::collections::HashSet<PathBuf>,
) -> Result<()> {
    out.entries += 1;
    if out.entries > MAX_LIST_ENTRIES {
        bail!(
            "{}: the scene lists name more than {MAX_LIST_ENTRIES} entries in all (lists that \
             name each other?)",
            path.display()
        );
    }
    // A file that cannot be read (missing, a FIFO, a device) is left for the renderer to
    // report, as a failed scene.
    let Ok(text) = fiv::input::read_text(path, fiv::input::MAX_TEXT_BYTES) else {
        push_scene(path, out, seen);
        return Ok(());
    };
    if !is_list(path, &text) {
        push_scene(path, out, seen);
        return Ok(());
    }
    if depth >= 8 {
        bail!(
            "{}: scene lists nest more than 8 deep (a list that includes itself?)",
            path.display()
        );
    }
    if !out.lists.iter().any(|l| l == path) {
        out.lists.push(path.to_path_buf());
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let entries: Vec<String> = if path.extension().and_then(|e| e.to_str()) == Some("ron") {
        ron::from_str(&text).map_err(|e| {
            anyhow::anyhow!(
                "{}:{}:{}: a scene list must be a RON list of paths: {}",
                path.display(),
                e.span.start.line,
                e.span.start.col,
                e.code
            )
        })?
    } else {
        text.lines()
            .map(|l| l.split('#').next().unwrap_or("").trim().to_string())
            .filter(|l| !l.is_empty())
            .collect()
    };
    for entry in entries {
        expand_into(&base.join(&entry), depth + 1, out, seen)
            .with_context(|| format!("in scene list {}", path.display()))?;
    }
    Ok(())
}

/// Keeps the shard's part of `scenes`.
pub(crate) fn shard<T>(scenes: Vec<T>, shard: Option<Shard>) -> Vec<T> {
    match shard {
        None => scenes,
        Some(s) => scenes
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % s.count == s.index)
            .map(|(_, p)| p)
            .collect(),
    }
}

/// One line of the summary.
pub(crate) struct Outcome {
    pub scene: PathBuf,
    pub seconds: f64,
    pub result: Result<PathBuf, String>,
}

/// The table printed after a batch: scene, time, output, status.
pub(crate) fn summary(outcomes: &[Outcome]) -> String {
    let mut s = String::from("| scene | time (s) | output | status |\n|---|---|---|---|\n");
    for o in outcomes {
        let (output, status) = match &o.result {
            Ok(p) => (p.display().to_string(), "ok".to_string()),
            Err(e) => (
                "–".to_string(),
                format!("FAILED: {}", e.lines().next().unwrap_or("")),
            ),
        };
        s.push_str(&format!(
            "| {} | {:.2} | {output} | {status} |\n",
            o.scene.display(),
            o.seconds
        ));
    }
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    let mut s = super::terminal_safe(&s);
    s.push_str(&format!(
        "{} of {} scenes rendered{}\n",
        outcomes.len() - failed,
        outcomes.len(),
        if failed > 0 {
            format!(", {failed} failed")
        } else {
            String::new()
        }
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_the_list_once() {
        let scenes: Vec<PathBuf> = (0..7).map(|i| PathBuf::from(format!("{i}.ron"))).collect();
        let mut all: Vec<PathBuf> = (0..3)
            .flat_map(|i| shard(scenes.clone(), Some(Shard { index: i, count: 3 })))
            .collect();
        all.sort();
        assert_eq!(all, scenes);
        assert_eq!(parse_shard("1/4"), Ok(Shard { index: 1, count: 4 }));
        assert!(
            parse_shard("4/4").is_err() && parse_shard("x").is_err() && parse_shard("1/0").is_err()
        );
    }

    #[test]
    fn lists_expand_relative_to_their_folder() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir_all(d.join("sub")).unwrap();
        std::fs::write(d.join("a.ron"), "(version: 1)").unwrap();
        std::fs::write(d.join("sub/b.ron"), "// a scene\n(version: 1)").unwrap();
        std::fs::write(d.join("sub/more.txt"), "# more\nb.ron\n\n").unwrap();
        std::fs::write(
            d.join("all.ron"),
            "// the lot\n[\"a.ron\", \"sub/more.txt\"]",
        )
        .unwrap();
        let got = expand(&[d.join("all.ron"), d.join("a.ron")]).unwrap();
        assert_eq!(
            got.scenes,
            vec![d.join("a.ron"), d.join("sub").join("b.ron")]
        );
        assert_eq!(got.repeated, vec![d.join("a.ron")]);
        assert_eq!(got.lists, vec![d.join("all.ron"), d.join("sub/more.txt")]);
        std::fs::write(d.join("bad.ron"), "[\"a.ron\", 3]").unwrap();
        let e = expand(&[d.join("bad.ron")]).unwrap_err().to_string();
        assert!(
            e.contains("bad.ron:1:") && e.contains("list of paths"),
            "{e}"
        );
        std::fs::write(d.join("loop.txt"), "loop.txt\n").unwrap();
        assert!(format!("{:#}", expand(&[d.join("loop.txt")]).unwrap_err()).contains("nest"));
    }

    #[test]
    fn lists_that_name_each_other_are_bounded_in_total_not_only_in_depth() {
        // Seven lists, each naming the next ten times, the last one scene ten times: 10^7
        // entries within the depth limit.
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("s.ron"), "(version: 1)").unwrap();
        for k in 0..7 {
            let next = if k == 6 {
                "s.ron".to_string()
            } else {
                format!("l{}.txt", k + 1)
            };
            std::fs::write(d.join(format!("l{k}.txt")), format!("{next}\n").repeat(10)).unwrap();
        }
        let ok = expand(&[d.join("l3.txt")]).unwrap();
        assert_eq!((ok.scenes.len(), ok.repeated.len()), (1, 9999));
        let e = format!("{:#}", expand(&[d.join("l0.txt")]).unwrap_err());
        assert!(
            e.contains("the scene lists name more than 100000 entries in all"),
            "{e}"
        );
    }
}
