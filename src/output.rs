//! Writing frames: linear float EXR (radiance) and 8-bit sRGB PNG (tone-mapped).
//!
//! Images are encoded in memory first, then [`write_files`] puts each on disk under a temporary
//! name in its own folder, writes it in full, syncs it, and only when every file of the set is
//! safely written renames them all into place (and syncs the folder). So a full disk, a killed
//! process or a destination that is a folder never leaves a truncated or 0-byte image under the
//! final name, never replaces a previous good image with a bad one, and never leaves half of an
//! EXR/PNG pair: the failure is reported and the old files stay as they were.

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
}

fn write_err(path: &Path, message: impl ToString) -> OutputError {
    OutputError::Write {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// Writes every `(path, bytes)` or none: all temporaries are written and synced before the
/// first rename. A failure removes the temporaries and leaves every destination untouched.
pub fn write_files(files: &[(&Path, &[u8])]) -> Result<(), OutputError> {
    let mut temps: Vec<(PathBuf, &Path)> = Vec::with_capacity(files.len());
    let result = (|| {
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
            std::fs::create_dir_all(dir).map_err(|e| {
                match dir.ancestors().find(|a| a.is_file()) {
                    Some(file) => write_err(
                        path,
                        format!(
                            "{} is a file; expected a folder to write into",
                            file.display()
                        ),
                    ),
                    None => write_err(path, e),
                }
            })?;
            let name = path
                .file_name()
                .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
            remove_stale_temporaries(dir, &name);
            let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
            let mut file = std::fs::File::create(&tmp).map_err(|e| write_err(path, e))?;
            temps.push((tmp, path));
            file.write_all(bytes)
                .and_then(|()| file.sync_all())
                .map_err(|e| write_err(path, e))?;
        }
        for (tmp, path) in &temps {
            std::fs::rename(tmp, path).map_err(|e| write_err(path, e))?;
        }
        // The renames are durable once the folders are (best effort: not every platform
        // can open a folder for syncing).
        for (_, path) in &temps {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
            }
        }
        Ok(())
    })();
    if result.is_err() {
        for (tmp, _) in &temps {
            let _ = std::fs::remove_file(tmp);
        }
    }
    result
}

/// Removes `.NAME.PID.tmp` files a killed writer of `NAME` left (its process is gone). Only
/// where the OS lists processes under `/proc`; elsewhere they stay (hidden, harmless).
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
            .and_then(|pid| pid.parse::<u32>().ok());
        if let Some(pid) = pid {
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
    let mut layer = Layer::new(
        (image.width, image.height),
        LayerAttributes::default(),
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
    let mut bytes = std::io::Cursor::new(Vec::new());
    image::write_buffer_with_format(
        &mut bytes,
        &rgb,
        display.width as u32,
        display.height as u32,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| write_err(path, e))?;
    Ok(bytes.into_inner())
}

/// Linear RGB float32 OpenEXR at `path`.
pub fn write_exr(path: &Path, image: &HdrImage) -> Result<(), OutputError> {
    write_files(&[(path, &encode_exr(path, image)?)])
}

/// 8-bit sRGB PNG at `path` of display values in `[0, 1]`.
pub fn write_png(path: &Path, display: &HdrImage) -> Result<(), OutputError> {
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
        let stale = dir.path().join(".frame.png.4194305.tmp");
        let other = dir.path().join(".other.png.4194305.tmp");
        std::fs::write(&stale, "half").unwrap();
        std::fs::write(&other, "half").unwrap();
        write_files(&[(&png, b"png")]).unwrap();
        assert!(!stale.exists());
        assert!(
            other.exists(),
            "only the temporaries of the file written are touched"
        );
    }
}
