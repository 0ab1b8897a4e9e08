//! Writing frames: linear float EXR (radiance) and 8-bit sRGB PNG (tone-mapped), and the rule
//! for what an output may be named and replace ([`naming`]).
//!
//! Images are encoded in memory first, then [`write_files`] puts each on disk under a temporary
//! name in its own folder, writes it in full, syncs it, and only when every file of the set is
//! safely written renames them all into place (and syncs the folder). So a full disk, a killed
//! process or a destination that is a folder never leaves a truncated or 0-byte image under the
//! final name, never replaces a previous good image with a bad one, and never leaves half of an
//! EXR/PNG pair: the failure is reported and the old files stay as they were.
//!
//! A temporary is created exclusively (`O_CREAT | O_EXCL`, a random name, by `tempfile`), so a
//! symbolic link planted under a temporary's name is never followed; the rename then replaces
//! whatever is at the destination (a link is replaced, never its target). Every image fiv writes
//! says so in its header (the EXR `software` attribute, a PNG `tEXt` `Software` chunk), so a
//! destination fiv did not write is reported when it is replaced ([`Replaced`]).

pub mod naming;

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::hdr::HdrImage;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: cannot write: {message}", path = path.display())]
    Write { path: PathBuf, message: String },
    #[error(
        "{path}: {count} of the image's pixels are not finite (Inf or NaN); nothing was written",
        path = path.display()
    )]
    NotFinite { path: PathBuf, count: usize },
    #[error(
        "{output}: refused: it is {input}, an input of this run (the output would replace \
         it); nothing was written. Name another output with -o",
        output = output.display(), input = input.display()
    )]
    IsAnInput { output: PathBuf, input: PathBuf },
    #[error(
        "{path}: refused: two outputs of this run have this path ({first} and {second}); \
         nothing was written",
        path = path.display()
    )]
    Shared {
        path: PathBuf,
        first: String,
        second: String,
    },
}

fn write_err(path: &Path, message: impl ToString) -> OutputError {
    OutputError::Write {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// What the images fiv writes carry in their headers, so that fiv can tell its own outputs.
pub const SOFTWARE: &str = "fiv";

/// A destination that held something fiv had not written, replaced by a write.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Replaced {
    pub path: PathBuf,
    /// What it was: "a file fiv did not write", "a symbolic link (its target is unchanged)".
    pub what: &'static str,
}

impl std::fmt::Display for Replaced {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: replaced {}", self.path.display(), self.what)
    }
}

/// What a write did: the files written, in order, and the destinations it replaced that fiv
/// had not written.
#[derive(Debug, Clone, Default)]
pub struct Written {
    pub paths: Vec<PathBuf>,
    pub replaced: Vec<Replaced>,
}

/// What is at a destination about to be replaced, when it is not an output of fiv's.
fn foreign(path: &Path) -> Option<&'static str> {
    let meta = std::fs::symlink_metadata(path).ok()?;
    if meta.file_type().is_symlink() {
        return Some("a symbolic link (the link itself; its target is unchanged)");
    }
    if !meta.is_file() {
        return Some(crate::input::kind_of(&meta.file_type()));
    }
    // Only images carry the mark; a table or a chart's SVG replaced is not judged.
    let image = ["png", "exr"]
        .iter()
        .any(|ext| naming::has_extension(path, ext));
    (image && !written_by_fiv(path)).then_some("a file fiv did not write")
}

/// Whether the file at `path` is an image fiv wrote (its header names [`SOFTWARE`]).
pub fn written_by_fiv(path: &Path) -> bool {
    use std::io::Read;
    let mut head = Vec::new();
    let opened = std::fs::File::open(path).and_then(|f| f.take(4096).read_to_end(&mut head));
    opened.is_ok() && (is_fiv_png(&head) || is_fiv_exr(&head))
}

fn is_fiv_png(head: &[u8]) -> bool {
    head.starts_with(b"\x89PNG\r\n\x1a\n") && contains(head, &png_text_marker())
}

fn is_fiv_exr(head: &[u8]) -> bool {
    let mut marker = b"software\0string\0".to_vec();
    marker.extend_from_slice(&(SOFTWARE.len() as i32).to_le_bytes());
    marker.extend_from_slice(SOFTWARE.as_bytes());
    head.starts_with(&[0x76, 0x2f, 0x31, 0x01]) && contains(head, &marker)
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

fn png_text_marker() -> Vec<u8> {
    let mut m = b"tEXtSoftware\0".to_vec();
    m.extend_from_slice(SOFTWARE.as_bytes());
    m
}

/// A PNG's bytes with a `tEXt` chunk `Software` = [`SOFTWARE`] after its `IHDR`.
fn with_software_chunk(png: Vec<u8>) -> Vec<u8> {
    // Signature (8) + IHDR (4 length + 4 type + 13 data + 4 CRC).
    const AFTER_IHDR: usize = 33;
    let body = png_text_marker();
    let mut chunk = ((body.len() - 4) as u32).to_be_bytes().to_vec();
    chunk.extend_from_slice(&body);
    chunk.extend_from_slice(&crc32fast::hash(&body).to_be_bytes());
    let mut out = Vec::with_capacity(png.len() + chunk.len());
    out.extend_from_slice(&png[..AFTER_IHDR]);
    out.extend_from_slice(&chunk);
    out.extend_from_slice(&png[AFTER_IHDR..]);
    out
}

/// Writes every `(path, bytes)` or none: all temporaries are written and synced before the
/// first rename. A failure removes the temporaries and leaves every destination untouched. Two
/// entries with one path are refused.
pub fn write_files(files: &[(&Path, &[u8])]) -> Result<Written, OutputError> {
    naming::refuse_shared(files.iter().map(|(p, _)| *p))?;
    let mut temps: Vec<(tempfile::NamedTempFile, &Path)> = Vec::with_capacity(files.len());
    for &(path, bytes) in files {
        if path.is_dir() {
            return Err(write_err(
                path,
                "it is a folder; expected the path of a file to write",
            ));
        }
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(|e| match dir.ancestors().find(|a| a.is_file()) {
            Some(file) => write_err(
                path,
                format!(
                    "{} is a file; expected a folder to write into",
                    file.display()
                ),
            ),
            None => write_err(path, e),
        })?;
        let name = path
            .file_name()
            .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
        remove_stale_temporaries(dir, &name);
        // `.NAME.PID.RANDOM.tmp`: the pid says whose it is once its writer is gone.
        let mut tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}.{}.", std::process::id()))
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(|e| write_err(path, e))?;
        tmp.write_all(bytes)
            .and_then(|()| tmp.as_file().sync_all())
            .map_err(|e| write_err(path, e))?;
        temps.push((tmp, path));
    }
    let mut written = Written::default();
    for (tmp, path) in temps {
        if let Some(what) = foreign(path) {
            written.replaced.push(Replaced {
                path: path.to_path_buf(),
                what,
            });
        }
        // A failed rename drops (deletes) this temporary and the ones after it.
        tmp.persist(path).map_err(|e| write_err(path, e.error))?;
        written.paths.push(path.to_path_buf());
    }
    // The renames are durable once the folders are (best effort: not every platform can open a
    // folder for syncing).
    for path in &written.paths {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
        }
    }
    Ok(written)
}

/// Removes `.NAME.PID.*.tmp` files a killed writer of `NAME` left (its process is gone). Only
/// where the OS lists processes under `/proc`; elsewhere they stay (hidden, harmless). Only
/// regular files are removed.
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let pid = file
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(".tmp"))
            .map(|rest| rest.split_once('.').map_or(rest, |(pid, _)| pid))
            .and_then(|pid| pid.parse::<u32>().ok());
        let regular = entry.file_type().is_ok_and(|t| t.is_file());
        if let (Some(pid), true) = (pid, regular) {
            if crate::process_has_exited(pid) == Some(true) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
}

/// Inf or NaN in a file is silent wrong output for every tool that reads it.
fn refuse_non_finite(path: &Path, image: &HdrImage) -> Result<(), OutputError> {
    match image.pixels.iter().filter(|p| !p.is_finite()).count() {
        0 => Ok(()),
        count => Err(OutputError::NotFinite {
            path: path.to_path_buf(),
            count,
        }),
    }
}

/// Linear RGB float32 OpenEXR (ZIP-compressed scanlines), in memory; refuses an image with a
/// non-finite pixel.
pub fn encode_exr(path: &Path, image: &HdrImage) -> Result<Vec<u8>, OutputError> {
    use exr::prelude::*;
    refuse_non_finite(path, image)?;
    let channels = SpecificChannels::rgb(|p: Vec2<usize>| {
        let c = image.at(p.x(), p.y());
        (c.x, c.y, c.z)
    });
    let attributes = LayerAttributes {
        software_name: Some(Text::from(SOFTWARE)),
        ..LayerAttributes::default()
    };
    let mut layer = Layer::new(
        (image.width, image.height),
        attributes,
        Encoding::SMALL_LOSSLESS,
        channels,
    );
    layer.encoding.line_order = LineOrder::Increasing;
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| write_err(path, e))?;
    Ok(bytes.into_inner())
}

/// 8-bit sRGB PNG of display values in `[0, 1]` (already tone-mapped), in memory.
pub fn encode_png(path: &Path, display: &HdrImage) -> Result<Vec<u8>, OutputError> {
    refuse_non_finite(path, display)?;
    let rgb: Vec<u8> = display
        .pixels
        .iter()
        .flat_map(|c| c.to_array().map(srgb_encode))
        .collect();
    let size = (display.width as u32, display.height as u32);
    encode_png_pixels(path, size, &rgb, image::ExtendedColorType::Rgb8)
}

/// A PNG of 8-bit pixels already encoded (`color` says how: RGB8, RGBA8), in memory.
pub fn encode_png_pixels(
    path: &Path,
    (width, height): (u32, u32),
    pixels: &[u8],
    color: image::ExtendedColorType,
) -> Result<Vec<u8>, OutputError> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    image::write_buffer_with_format(
        &mut bytes,
        pixels,
        width,
        height,
        color,
        image::ImageFormat::Png,
    )
    .map_err(|e| write_err(path, e))?;
    Ok(with_software_chunk(bytes.into_inner()))
}

/// Linear RGB float32 OpenEXR at `path`.
pub fn write_exr(path: &Path, image: &HdrImage) -> Result<Written, OutputError> {
    write_files(&[(path, &encode_exr(path, image)?)])
}

/// 8-bit sRGB PNG at `path` of display values in `[0, 1]`.
pub fn write_png(path: &Path, display: &HdrImage) -> Result<Written, OutputError> {
    write_files(&[(path, &encode_png(path, display)?)])
}
/// Linear `[0, 1]` → 8-bit sRGB.
pub fn srgb_encode(linear: f32) -> u8 {
    let c = if linear.is_finite() {
        linear.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Reads a float EXR back (used by tests and by comparisons against saved references).
pub fn read_exr(path: &Path) -> Result<HdrImage, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    decode_exr(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// An EXR in memory (as [`encode_exr`] writes it) back to an image.
pub fn decode_exr(bytes: &[u8]) -> Result<HdrImage, String> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| HdrImage::new(size.width(), size.height()),
            |img: &mut HdrImage, p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                let w = img.width;
                img.pixels[p.y() * w + p.x()] = glam::Vec3::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| e.to_string())?;
    Ok(image.layer_data.channel_data.pixels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn exr_round_trips_bit_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let mut img = HdrImage::new(5, 3);
        for (k, p) in img.pixels.iter_mut().enumerate() {
            *p = Vec3::new(k as f32 * 0.1, 1e-7 * k as f32, 65504.0 + k as f32);
        }
        let path = dir.path().join("sub/frame.exr");
        write_exr(&path, &img).unwrap();
        assert_eq!(read_exr(&path).unwrap(), img);
    }

    #[test]
    fn srgb_encoding_end_points_and_mid_grey() {
        assert_eq!(srgb_encode(0.0), 0);
        assert_eq!(srgb_encode(1.0), 255);
        assert_eq!(srgb_encode(0.18), 118);
        assert_eq!(srgb_encode(f32::NAN), 0);
        assert_eq!(srgb_encode(7.0), 255);
    }

    #[test]
    fn unwritable_destination_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "x").unwrap();
        let path = blocker.join("frame.exr");
        let e = write_exr(&path, &HdrImage::new(1, 1))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("{}: cannot write: ", path.display())),
            "{e}"
        );
    }

    #[test]
    fn a_pair_is_written_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let exr = dir.path().join("frame.exr");
        let png = dir.path().join("frame.png");
        std::fs::write(&exr, "old exr").unwrap();
        std::fs::create_dir(&png).unwrap();
        let e = write_files(&[(&exr, b"new exr"), (&png, b"new png")])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "{}: cannot write: it is a folder; expected the path of a file to write",
                png.display()
            )
        );
        assert_eq!(std::fs::read(&exr).unwrap(), b"old exr");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 2, "no temporary file is left behind");
        std::fs::remove_dir(&png).unwrap();
        write_files(&[(&exr, b"new exr"), (&png, b"new png")]).unwrap();
        assert_eq!(std::fs::read(&exr).unwrap(), b"new exr");
        assert_eq!(std::fs::read(&png).unwrap(), b"new png");
    }

    #[test]
    fn non_finite_pixels_never_reach_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let mut img = HdrImage::new(2, 2);
        img.pixels[1] = Vec3::new(f32::INFINITY, 0.0, 0.0);
        img.pixels[2] = Vec3::splat(f32::NAN);
        let path = dir.path().join("frame.exr");
        let e = write_exr(&path, &img).unwrap_err().to_string();
        assert!(e.contains("2 of the image's pixels are not finite"), "{e}");
        assert!(!path.exists());
    }

    #[test]
    fn a_killed_writers_temporary_is_removed_by_the_next_write() {
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("frame.png");
        // No process has this pid (above the kernel's pid_max).
        let stale = dir.path().join(".frame.png.4194305.Ab12Cd.tmp");
        let older = dir.path().join(".frame.png.4194305.tmp");
        std::fs::write(&older, "half").unwrap();
        let other = dir.path().join(".other.png.4194305.tmp");
        std::fs::write(&stale, "half").unwrap();
        std::fs::write(&other, "half").unwrap();
        write_files(&[(&png, b"png")]).unwrap();
        assert!(!stale.exists() && !older.exists());
        assert!(
            other.exists(),
            "only the temporaries of the file written are touched"
        );
    }

    #[test]
    fn a_link_at_the_destination_is_replaced_and_its_target_kept() {
        let dir = tempfile::tempdir().unwrap();
        let precious = dir.path().join("precious.hdr");
        std::fs::write(&precious, "the user's photograph").unwrap();
        let out = dir.path().join("frame.png");
        std::os::unix::fs::symlink(&precious, &out).unwrap();
        let written = write_files(&[(&out, b"png")]).unwrap();
        assert_eq!(std::fs::read(&precious).unwrap(), b"the user's photograph");
        assert!(!std::fs::symlink_metadata(&out).unwrap().is_symlink());
        assert_eq!(std::fs::read(&out).unwrap(), b"png");
        assert_eq!(written.replaced.len(), 1);
        assert!(written.replaced[0].what.starts_with("a symbolic link"));
    }

    #[test]
    fn a_link_planted_under_a_temporarys_old_name_is_never_followed() {
        // The temporary's name once was `.NAME.PID.tmp`, predictable: a link planted there made
        // the write go through it. Links under every name this process could pick are ignored.
        let dir = tempfile::tempdir().unwrap();
        let precious = dir.path().join("precious.exr");
        std::fs::write(&precious, "keep").unwrap();
        let planted = dir
            .path()
            .join(format!(".frame.png.{}.tmp", std::process::id()));
        std::os::unix::fs::symlink(&precious, &planted).unwrap();
        write_files(&[(&dir.path().join("frame.png"), b"png")]).unwrap();
        assert_eq!(std::fs::read(&precious).unwrap(), b"keep");
        assert!(std::fs::symlink_metadata(&planted).unwrap().is_symlink());
    }

    #[test]
    fn replacing_what_fiv_did_not_write_is_reported_and_its_own_images_are_not() {
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("frame.png");
        let exr = dir.path().join("frame.exr");
        std::fs::write(&png, "someone else's").unwrap();
        let img = HdrImage::new(3, 2);
        let pair = |w: &Written| {
            w.replaced
                .iter()
                .map(|r| r.path.clone())
                .collect::<Vec<_>>()
        };
        let first = write_files(&[
            (&exr, &encode_exr(&exr, &img).unwrap()),
            (&png, &encode_png(&png, &img).unwrap()),
        ])
        .unwrap();
        assert_eq!(pair(&first), vec![png.clone()]);
        assert_eq!(
            first.replaced[0].to_string(),
            format!("{}: replaced a file fiv did not write", png.display())
        );
        assert!(written_by_fiv(&png) && written_by_fiv(&exr));
        let again = write_png(&png, &img).unwrap();
        assert!(again.replaced.is_empty(), "{:?}", again.replaced);
        // The chunk keeps the PNG valid, and the EXR's attribute its pixels.
        let decoded = image::load_from_memory(&std::fs::read(&png).unwrap()).unwrap();
        assert_eq!((decoded.width(), decoded.height()), (3, 2));
        assert_eq!(read_exr(&exr).unwrap(), img);
    }

    #[test]
    fn two_outputs_of_one_write_never_share_a_path() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.png");
        let e = write_files(&[(&a, b"1"), (&dir.path().join("./a.png"), b"2")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("two outputs of this run have this path"), "{e}");
        assert!(!a.exists());
    }
}
