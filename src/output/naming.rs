//! The output rule, one for every command:
//!
//! - `-o` names exactly what is written. A frame (an EXR and a PNG) at `-o NAME` is
//!   `NAME.exr` and `NAME.png`, every dot of `NAME` kept (`take.001` → `take.001.exr`); only a
//!   `NAME` that already ends in `.exr` or `.png` has that ending replaced by the pair's
//!   ([`frame_files`]). A PNG alone (tone mapping) is `NAME` when it ends in `.png`, else
//!   `NAME.png` ([`png_file`]).
//! - `-o` ending in `/`, or naming an existing folder, is a folder ([`is_folder`]); it is
//!   created when missing.
//! - A frame of a sequence is `NAME` with its last run of `#` replaced by the frame's number,
//!   zero-padded to the run's length (Blender's rule: `walk_####` → `walk_0007`); a `NAME`
//!   without `#` gets `_####` appended ([`sequence_frame_base`]).
//! - Several inputs written into one folder are named by their stems, told apart where two
//!   would share a name ([`distinct_names`]).
//! - An output that is (after symbolic links, or as a hard link) any input of the same run is
//!   refused before anything is written ([`refuse_inputs`]), and two outputs of one run never
//!   share a path ([`refuse_shared`]).

use std::path::{Component, Path, PathBuf};

use super::OutputError;

/// Whether `-o` names a folder: written with a trailing separator, or an existing folder.
pub fn is_folder(output: &Path) -> bool {
    let text = output.as_os_str().to_string_lossy();
    text.ends_with(std::path::MAIN_SEPARATOR) || text.ends_with('/') || output.is_dir()
}

/// Whether `path`'s extension is `ext`, in any case.
pub(super) fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// `path` with `.ext` appended to its name (never replacing part of it).
fn append_extension(path: &Path, ext: &str) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

/// The EXR and the PNG of a frame written at `base`.
pub fn frame_files(base: &Path) -> [PathBuf; 2] {
    let stem = if has_extension(base, "exr") || has_extension(base, "png") {
        base.with_extension("")
    } else {
        base.to_path_buf()
    };
    [
        append_extension(&stem, "exr"),
        append_extension(&stem, "png"),
    ]
}

/// The base ([`frame_files`] adds `.exr` and `.png`) of frame `frame` of a sequence written at
/// `base`: the last run of `#` in its file name replaced by the number, zero-padded to the run's
/// length (a longer number is written whole), or `_####` appended where the name has none.
pub fn sequence_frame_base(base: &Path, frame: u64) -> PathBuf {
    let [exr, _] = frame_files(base);
    let stem = exr.with_extension("");
    let name = stem
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let name = if name.contains('#') {
        name
    } else {
        format!("{name}_####")
    };
    let end = name.rfind('#').map_or(0, |i| i + 1);
    let start = name[..end].trim_end_matches('#').len();
    let numbered = format!(
        "{}{:0width$}{}",
        &name[..start],
        frame,
        &name[end..],
        width = end - start
    );
    stem.with_file_name(numbered)
}

/// The PNG written at `path`.
pub fn png_file(path: &Path) -> PathBuf {
    if has_extension(path, "png") {
        path.to_path_buf()
    } else {
        append_extension(path, "png")
    }
}

/// Names (relative paths, without an image extension) for `inputs` written into one folder,
/// one each and all different:
/// 1. the input's stem (`scenes/bunny.ron` → `bunny`);
/// 2. where inputs share a stem, their whole file names (`a.hdr`, `a.exr` → `a.hdr`, `a.exr`);
/// 3. where they share the file name too, their paths below the folder they have in common
///    (`x/s.ron`, `y/s.ron` → `x/s`, `y/s`);
/// 4. anything still shared gets `~2`, `~3`… in the order given.
pub fn distinct_names(inputs: &[PathBuf]) -> Vec<PathBuf> {
    let stem = |p: &PathBuf| PathBuf::from(p.file_stem().unwrap_or(p.as_os_str()));
    let mut names: Vec<PathBuf> = inputs.iter().map(stem).collect();
    let shared = |names: &[PathBuf], k: usize| names.iter().filter(|n| **n == names[k]).count() > 1;
    let before = names.clone();
    for (k, input) in inputs.iter().enumerate() {
        if shared(&before, k) {
            names[k] = PathBuf::from(input.file_name().unwrap_or(input.as_os_str()));
        }
    }
    let before = names.clone();
    for k in 0..inputs.len() {
        if !shared(&before, k) {
            continue;
        }
        let group: Vec<PathBuf> = (0..inputs.len())
            .filter(|&j| before[j] == before[k] && inputs[j].file_name() == inputs[k].file_name())
            .map(|j| lexical_absolute(&inputs[j]))
            .collect();
        if group.len() < 2 {
            continue;
        }
        let common = common_folder(&group);
        let own = lexical_absolute(&inputs[k]);
        let below = own.strip_prefix(&common).unwrap_or(&own);
        names[k] = below.with_file_name(stem(&inputs[k]));
    }
    let mut taken: Vec<PathBuf> = Vec::with_capacity(names.len());
    for name in &mut names {
        if taken.contains(name) {
            let mut n = 2;
            let base = name.as_os_str().to_os_string();
            *name = loop {
                let mut candidate = base.clone();
                candidate.push(format!("~{n}"));
                let candidate = PathBuf::from(candidate);
                if !taken.contains(&candidate) {
                    break candidate;
                }
                n += 1;
            };
        }
        taken.push(name.clone());
    }
    names
}

/// The folder every path of `paths` is in (their longest common ancestor).
fn common_folder(paths: &[PathBuf]) -> PathBuf {
    let mut common: Vec<Component> = match paths.first().and_then(|p| p.parent()) {
        Some(parent) => parent.components().collect(),
        None => return PathBuf::new(),
    };
    for p in &paths[1..] {
        let parent: Vec<Component> = p.parent().map_or(Vec::new(), |d| d.components().collect());
        let same = common
            .iter()
            .zip(&parent)
            .take_while(|(a, b)| a == b)
            .count();
        common.truncate(same);
    }
    common.iter().collect()
}

/// `path` made absolute against the working folder, `.` and `..` resolved by name.
fn lexical_absolute(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Where a path to be written lands: its folder resolved through links where the folder
/// exists, joined with its own name (which is replaced, never followed).
fn destination(path: &Path) -> PathBuf {
    let absolute = lexical_absolute(path);
    match (absolute.parent(), absolute.file_name()) {
        (Some(dir), Some(name)) => std::fs::canonicalize(dir)
            .map(|d| d.join(name))
            .unwrap_or(absolute),
        _ => absolute,
    }
}

/// Refuses a run whose outputs share a path.
pub fn refuse_shared<'a>(outputs: impl IntoIterator<Item = &'a Path>) -> Result<(), OutputError> {
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for path in outputs {
        let at = destination(path);
        if let Some((_, first)) = seen.iter().find(|(d, _)| *d == at) {
            return Err(OutputError::Shared {
                path: path.to_path_buf(),
                first: first.display().to_string(),
                second: path.display().to_string(),
            });
        }
        seen.push((at, path));
    }
    Ok(())
}

/// The identity of an existing file, links followed: its device and inode where the OS has
/// them (so a hard link is the same file), else its canonical path.
#[derive(PartialEq, Eq)]
enum FileId {
    #[cfg(unix)]
    Inode(u64, u64),
    #[cfg_attr(unix, allow(dead_code))]
    Canonical(PathBuf),
}

fn file_id(path: &Path) -> Option<FileId> {
    let meta = std::fs::metadata(path).ok()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let _ = &meta;
        Some(FileId::Inode(meta.dev(), meta.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        std::fs::canonicalize(path).ok().map(FileId::Canonical)
    }
}

/// The input files of a run, each resolved once (its identity and where it lies), so that a
/// batch of many scenes checks every output against them without resolving them again.
#[derive(Default)]
pub struct Inputs {
    files: Vec<(PathBuf, Option<FileId>, PathBuf)>,
}

impl Inputs {
    pub fn new(paths: &[PathBuf]) -> Inputs {
        let mut inputs = Inputs::default();
        inputs.add(paths);
        inputs
    }

    pub fn add(&mut self, paths: &[PathBuf]) {
        self.files.extend(
            paths
                .iter()
                .map(|p| (p.clone(), file_id(p), destination(p))),
        );
    }

    /// Refuses outputs that would replace one of these inputs: the same file after symbolic
    /// links (either side may be a link) or through a hard link, or, for an output not yet
    /// there, the same destination.
    pub fn refuse(&self, outputs: &[&Path]) -> Result<(), OutputError> {
        for output in outputs {
            let id = file_id(output);
            let at = destination(output);
            let hit = self.files.iter().find(|(_, input_id, input_at)| {
                (id.is_some() && id == *input_id) || at == *input_at
            });
            if let Some((input, _, _)) = hit {
                return Err(OutputError::IsAnInput {
                    output: output.to_path_buf(),
                    input: input.clone(),
                });
            }
        }
        Ok(())
    }
}

/// [`Inputs::refuse`] for inputs used once.
pub fn refuse_inputs(outputs: &[&Path], inputs: &[PathBuf]) -> Result<(), OutputError> {
    Inputs::new(inputs).refuse(outputs)
}

#[cfg(test)]
mod tests {

    #[test]
    fn sequence_frames_number_the_last_run_of_hashes() {
        let base = |b: &str, k| sequence_frame_base(Path::new(b), k);
        assert_eq!(base("renders/walk_####", 7), Path::new("renders/walk_0007"));
        assert_eq!(base("renders/walk", 12), Path::new("renders/walk_0012"));
        assert_eq!(base("a#b/take.##.v2", 3), Path::new("a#b/take.03.v2"));
        assert_eq!(base("shot_#", 123), Path::new("shot_123"));
        assert_eq!(base("out/f_###.exr", 5), Path::new("out/f_005"));
        let [exr, png] = frame_files(&base("renders/walk_####", 1));
        assert_eq!(exr, Path::new("renders/walk_0001.exr"));
        assert_eq!(png, Path::new("renders/walk_0001.png"));
    }

    use super::*;

    fn paths(list: &[&str]) -> Vec<PathBuf> {
        list.iter().map(PathBuf::from).collect()
    }

    #[test]
    fn a_names_dots_are_kept_and_only_an_image_ending_is_replaced() {
        let f = |s: &str| frame_files(Path::new(s)).map(|p| p.display().to_string());
        assert_eq!(
            f("envmaps/Kerner.v2"),
            ["envmaps/Kerner.v2.exr", "envmaps/Kerner.v2.png"]
        );
        assert_eq!(f("out/take.001"), ["out/take.001.exr", "out/take.001.png"]);
        assert_eq!(f("out/frame.PNG"), ["out/frame.exr", "out/frame.png"]);
        assert_eq!(f("out/frame.exr"), ["out/frame.exr", "out/frame.png"]);
        assert_eq!(f("photo.hdr"), ["photo.hdr.exr", "photo.hdr.png"]);
        assert_eq!(png_file(Path::new("photo.hdr")), Path::new("photo.hdr.png"));
        assert_eq!(png_file(Path::new("a.png")), Path::new("a.png"));
    }

    #[test]
    fn a_trailing_slash_is_a_folder_before_it_exists() {
        let dir = tempfile::tempdir().unwrap();
        let new = dir.path().join("newdir");
        assert!(!is_folder(&new));
        let mut slash = new.into_os_string();
        slash.push("/");
        assert!(is_folder(Path::new(&slash)));
        assert!(is_folder(dir.path()));
    }

    #[test]
    fn names_in_one_folder_are_told_apart_by_the_stated_rule() {
        assert_eq!(
            distinct_names(&paths(&["a/bunny.ron", "b/tiny.ron"])),
            paths(&["bunny", "tiny"])
        );
        assert_eq!(
            distinct_names(&paths(&["in/a.hdr", "in/a.exr", "in/b.exr"])),
            paths(&["a.hdr", "a.exr", "b"])
        );
        assert_eq!(
            distinct_names(&paths(&["/s/x/s.ron", "/s/y/deep/s.ron", "/s/t.ron"])),
            paths(&["x/s", "y/deep/s", "t"])
        );
        // The rule's second step can meet a first-step name: the later one is numbered.
        assert_eq!(
            distinct_names(&paths(&["a.hdr", "a.exr", "a.hdr.exr"])),
            paths(&["a.hdr", "a.exr", "a.hdr~2"])
        );
    }

    #[test]
    fn an_output_that_is_an_input_by_any_path_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("map.exr");
        std::fs::write(&input, "map").unwrap();
        let link = dir.path().join("link.exr");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        let hard = dir.path().join("hard.exr");
        std::fs::hard_link(&input, &hard).unwrap();
        let dotted = dir.path().join("./sub/../map.exr");
        for output in [&input, &link, &hard, &dotted] {
            let e = refuse_inputs(&[output], std::slice::from_ref(&input)).unwrap_err();
            assert!(
                e.to_string().contains("an input of this run"),
                "{}: {e}",
                output.display()
            );
        }
        // The other way round: the input is a link to the output.
        let e = refuse_inputs(&[input.as_path()], std::slice::from_ref(&link));
        assert!(e.is_err());
        let other = dir.path().join("other.exr");
        refuse_inputs(&[other.as_path()], &[input]).unwrap();
    }
}
