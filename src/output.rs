//! Writing frames: linear float EXR (radiance) and 8-bit sRGB PNG (tone-mapped). Every file is
//! written to a temporary name in the same folder and renamed into place, so a failed or killed
//! write never leaves a truncated image under the final name.

use std::path::{Path, PathBuf};

use crate::hdr::HdrImage;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: cannot write: {message}", path = path.display())]
    Write { path: PathBuf, message: String },
}

fn write_err(path: &Path, message: impl ToString) -> OutputError {
    OutputError::Write {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// Writes via `path.<pid>.tmp` + rename; `write` receives the temporary path.
fn atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), OutputError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| write_err(path, e))?;
    }
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    // Keep the real extension last: the encoders pick the format from it.
    let tmp = path.with_extension(format!("tmp{}.{ext}", std::process::id()));
    let result = write(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|m| write_err(path, m))
}

/// Linear RGB float32 OpenEXR (ZIP-compressed scanlines).
pub fn write_exr(path: &Path, image: &HdrImage) -> Result<(), OutputError> {
    use exr::prelude::*;
    atomically(path, |tmp| {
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
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .map_err(|e| e.to_string())
    })
}

/// 8-bit sRGB PNG of display values in `[0, 1]` (already tone-mapped).
pub fn write_png(path: &Path, display: &HdrImage) -> Result<(), OutputError> {
    let bytes: Vec<u8> = display
        .pixels
        .iter()
        .flat_map(|c| c.to_array().map(srgb_encode))
        .collect();
    atomically(path, |tmp| {
        image::save_buffer(
            tmp,
            &bytes,
            display.width as u32,
            display.height as u32,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| e.to_string())
    })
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
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |size, _| HdrImage::new(size.width(), size.height()),
        |img: &mut HdrImage, p, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width;
            img.pixels[p.y() * w + p.x()] = glam::Vec3::new(r, g, b);
        },
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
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
}
