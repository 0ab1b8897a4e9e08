//! Lat-long HDR environment maps: Radiance `.hdr` (with `image`) and OpenEXR (with `exr`).
//!
//! Invariant of a [`LatLongMap`]: every texel is finite and non-negative. Texels that were not
//! are counted in [`TexelRepairs`] and set to zero, so nothing downstream sees a NaN.

use std::path::{Path, PathBuf};

use glam::{Vec3, Vec3A};

use super::ImportError;

/// An equirectangular map, row 0 at the zenith, linear Rec.709 radiance.
#[derive(Debug, Clone, PartialEq)]
pub struct LatLongMap {
    pub width: usize,
    pub height: usize,
    /// Row-major, `texels[j * width + i]`.
    pub texels: Vec<Vec3>,
    pub repairs: TexelRepairs,
    pub source_files: Vec<PathBuf>,
}

/// Counts of channel values that were replaced by 0 on import.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TexelRepairs {
    pub negative: usize,
    pub nan: usize,
    pub infinite: usize,
    /// Values above `MAX_RADIANCE`, lowered to it.
    pub huge: usize,
}

/// The largest radiance a texel keeps (brighter than the Sun's disc seen from Earth, about 2e9
/// W/(sr m²) in these units only if a map is scaled absurdly): beyond it the irradiance
/// integrals, squared errors and tone-mapping sums overflow f32 to Inf.
pub const MAX_RADIANCE: f32 = 1e9;

impl TexelRepairs {
    pub fn total(&self) -> usize {
        self.negative + self.nan + self.infinite + self.huge
    }
}

impl std::fmt::Display for TexelRepairs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} negative, {} NaN and {} infinite channel values clamped to 0",
            self.negative, self.nan, self.infinite
        )?;
        if self.huge > 0 {
            write!(f, "; {} above {MAX_RADIANCE:e} lowered to it", self.huge)?;
        }
        Ok(())
    }
}

impl LatLongMap {
    /// Builds a map from raw texels, clamping what is not finite and non-negative.
    pub fn from_texels(width: usize, height: usize, mut texels: Vec<Vec3>) -> LatLongMap {
        assert_eq!(
            texels.len(),
            width * height,
            "texel count must match the size"
        );
        let mut repairs = TexelRepairs::default();
        for t in &mut texels {
            for c in t.as_mut() {
                if c.is_nan() {
                    repairs.nan += 1;
                } else if c.is_infinite() {
                    repairs.infinite += 1;
                } else if *c < 0.0 {
                    repairs.negative += 1;
                } else if *c > MAX_RADIANCE {
                    repairs.huge += 1;
                    *c = MAX_RADIANCE;
                    continue;
                } else {
                    continue;
                }
                *c = 0.0;
            }
        }
        LatLongMap {
            width,
            height,
            texels,
            repairs,
            source_files: Vec::new(),
        }
    }

    pub fn texel(&self, i: usize, j: usize) -> Vec3 {
        self.texels[j * self.width + i]
    }

    /// Radiance seen along `d` (map space, unit), bilinear, wrapping in u and clamping in v.
    pub fn sample(&self, d: Vec3) -> Vec3 {
        let (u, v) = direction_to_latlong(d);
        let x = u * self.width as f32 - 0.5;
        let y = (v * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (crate::approx::floor(x), crate::approx::floor(y));
        let (fx, fy) = (x - x0, y - y0);
        // A unit direction's `u` is in [0, 1), so `x0` is in [−1, width − 1]: the column left
        // of the first wraps to the last, the one right of the last to the first (a NaN `u`
        // reads column 0).
        let w = self.width;
        let i0 = if x0 < 0.0 {
            w - 1
        } else {
            (crate::approx::index_part(x0) as usize).min(w - 1)
        };
        let i1 = if i0 + 1 == w { 0 } else { i0 + 1 };
        let j0 = crate::approx::index_part(y0) as usize;
        let j1 = (j0 + 1).min(self.height - 1);
        // Four lanes a texel, the lerps as `Vec3::lerp` takes them (the same sums, bit for bit).
        let texel = |i: usize, j: usize| Vec3A::from(self.texels[j * w + i]);
        let lerp = |a: Vec3A, b: Vec3A, s: f32| a * (1.0 - s) + b * s;
        let top = lerp(texel(i0, j0), texel(i1, j0), fx);
        let bottom = lerp(texel(i0, j1), texel(i1, j1), fx);
        lerp(top, bottom, fy).into()
    }
}

/// The lat-long mapping of conventions.md (Mitsuba's): `u` from the azimuth (0 toward −Z, a
/// quarter toward +X), `v` from the zenith angle.
/// `(u, v)` lat-long coordinates of a unit direction.
pub fn direction_to_latlong(d: Vec3) -> (f32, f32) {
    // Azimuth and polar angle in one call (every background pixel takes one).
    let y = d.y.clamp(-1.0, 1.0);
    let angles = crate::approx::atan2v(
        glam::Vec3A::new(d.x, ((1.0 - y) * (1.0 + y)).sqrt(), 0.0),
        glam::Vec3A::new(-d.z, y, 1.0),
    );
    let u = angles.x / std::f32::consts::TAU;
    let u = if u < 0.0 { u + 1.0 } else { u };
    let u = if u >= 1.0 { 0.0 } else { u };
    (u, angles.y / std::f32::consts::PI)
}

/// The unit direction of lat-long coordinates `(u, v)`.
pub fn latlong_to_direction(u: f32, v: f32) -> Vec3 {
    let (phi, theta) = (std::f32::consts::TAU * u, std::f32::consts::PI * v);
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// Reads a `.hdr` or `.exr` lat-long map, chosen by extension.
pub fn read_envmap(path: &Path) -> Result<LatLongMap, ImportError> {
    read_image(path, "environment map")
}

/// Reads any `.hdr` or `.exr` image (a photograph to tone-map, say) with the same checks and
/// repairs as an environment map; `width × height` texels, row 0 at the top.
pub fn read_hdr_image(path: &Path) -> Result<LatLongMap, ImportError> {
    read_image(path, "HDR image")
}

fn read_image(path: &Path, kind: &'static str) -> Result<LatLongMap, ImportError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let mut map = match ext.as_str() {
        "hdr" | "pic" => read_hdr(path, kind)?,
        "exr" => read_exr(path, kind)?,
        _ => {
            return Err(ImportError::UnsupportedFormat {
                path: path.to_path_buf(),
                extension: ext,
                expected: if kind == "environment map" {
                    "an environment map: .hdr or .exr"
                } else {
                    "an HDR image: .hdr or .exr"
                },
            })
        }
    };
    map.source_files = vec![path.to_path_buf()];
    Ok(map)
}

fn env_err(path: &Path, kind: &'static str, message: impl Into<String>) -> ImportError {
    ImportError::EnvMap {
        path: path.to_path_buf(),
        kind,
        message: message.into(),
    }
}

/// The largest image read: 16384 texels on a side and 16384 × 8192 in all (the largest
/// lat-long maps published), 1.6 GB as RGB f32.
pub const MAX_IMAGE_SIDE: usize = 16384;
pub const MAX_IMAGE_TEXELS: usize = 16384 * 8192;

fn check_limits(
    path: &Path,
    kind: &'static str,
    width: usize,
    height: usize,
) -> Result<(), ImportError> {
    if width > MAX_IMAGE_SIDE
        || height > MAX_IMAGE_SIDE
        || width.saturating_mul(height) > MAX_IMAGE_TEXELS
    {
        return Err(env_err(
            path,
            kind,
            format!(
                "is {width}x{height}; expected at most {MAX_IMAGE_SIDE} texels on a side and \
                 {MAX_IMAGE_TEXELS} in all"
            ),
        ));
    }
    Ok(())
}

/// The most decoded bytes (12 a texel, RGB f32) a file of `file_len` bytes may declare: no
/// compression OpenEXR or Radiance uses packs more than about 2,000 decoded bytes into one
/// (deflate's limit is about 1,032:1 on the half floats), so a header declaring more than 8,192
/// times the file describes pixels the file does not hold. 16 MiB of slack for tiny files.
const MAX_DECODED_PER_FILE_BYTE: u64 = 8192;

/// Refuses a header that declares far more pixels than its file can hold, or more than this
/// process may allocate, before the pixels are allocated.
fn check_declared(
    path: &Path,
    kind: &'static str,
    (width, height): (usize, usize),
    file_len: usize,
) -> Result<(), ImportError> {
    let decoded = (width as u64)
        .saturating_mul(height as u64)
        .saturating_mul(12);
    let bound = (file_len as u64)
        .saturating_mul(MAX_DECODED_PER_FILE_BYTE)
        .saturating_add(16 << 20);
    if decoded > bound {
        return Err(env_err(
            path,
            kind,
            format!(
                "declares {width}x{height} texels ({:.2} GB decoded) in a file of {file_len} \
                 bytes, more than any compression packs; the header or the file is damaged",
                decoded as f64 / 1e9
            ),
        ));
    }
    if let Some(available) = crate::memory::available() {
        if decoded > available {
            return Err(env_err(
                path,
                kind,
                format!(
                    "is {width}x{height}: decoding it needs about {:.2} GB and {:.2} GB is \
                     available",
                    decoded as f64 / 1e9,
                    available as f64 / 1e9
                ),
            ));
        }
    }
    Ok(())
}

fn check_size(
    path: &Path,
    kind: &'static str,
    width: usize,
    height: usize,
) -> Result<(), ImportError> {
    if width == 0 || height == 0 {
        return Err(env_err(path, kind, format!("is empty ({width}x{height})")));
    }
    if width < 2 && kind == "environment map" {
        return Err(env_err(
            path,
            kind,
            format!("is {width}x{height}; a lat-long map needs at least 2 columns"),
        ));
    }
    Ok(())
}

fn read_hdr(path: &Path, kind: &'static str) -> Result<LatLongMap, ImportError> {
    let bytes = crate::input::read(path, crate::input::MAX_BINARY_BYTES).map_err(|error| {
        ImportError::Read {
            path: path.to_path_buf(),
            error,
        }
    })?;
    let bytes = signature_first(bytes);
    let exposure = hdr_exposure(&bytes).map_err(|e| env_err(path, kind, e))?;
    let declared_bound = (bytes.len() as u64)
        .saturating_mul(MAX_DECODED_PER_FILE_BYTE)
        .saturating_add(16 << 20);
    let mut reader =
        image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Hdr);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE as u32);
    limits.max_image_height = Some(MAX_IMAGE_SIDE as u32);
    // The decoded RGB f32 image and the crate's own buffer.
    limits.max_alloc = Some((2 * 12 * MAX_IMAGE_TEXELS as u64).min(2 * declared_bound));
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| {
            env_err(
                path,
                kind,
                format!("is not a readable Radiance HDR file: {e}"),
            )
        })?
        .into_rgb32f();
    let (w, h) = (img.width() as usize, img.height() as usize);
    check_size(path, kind, w, h)?;
    // Radiance: a pixel's value is its radiance times the header's EXPOSURE (their product,
    // where several lines give one).
    let scale = 1.0 / exposure;
    let texels = img
        .pixels()
        .map(|p| Vec3::new(p.0[0], p.0[1], p.0[2]) * scale)
        .collect();
    Ok(LatLongMap::from_texels(w, h, texels))
}

/// The product of a Radiance header's `EXPOSURE=` lines (1 without one); an exposure that is
/// not a finite positive number is an error naming its header line.
fn hdr_exposure(bytes: &[u8]) -> Result<f32, String> {
    let header_end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .unwrap_or(bytes.len())
        .min(64 * 1024);
    let header = String::from_utf8_lossy(&bytes[..header_end]);
    let mut exposure = 1.0f64;
    for (n, line) in header.lines().enumerate() {
        let Some(value) = line.trim_start().strip_prefix("EXPOSURE=") else {
            continue;
        };
        match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => exposure *= v,
            _ => {
                return Err(format!(
                    "header line {}: EXPOSURE={}: expected a finite number > 0",
                    n + 1,
                    value.trim()
                ))
            }
        }
    }
    if !(exposure.is_finite() && exposure > 0.0 && (exposure as f32).is_normal()) {
        return Err(format!(
            "the header's EXPOSURE lines multiply to {exposure:e}, outside what a float holds"
        ));
    }
    Ok(exposure as f32)
}

/// Radiance's own readers accept header lines before the `#?RADIANCE` signature line (files that
/// went through `pvalue`/`pflip`, such as Debevec's memorial.hdr, start with `VIEW=`), the `image`
/// crate does not: move the signature line to the front. Only the header is touched.
fn signature_first(bytes: Vec<u8>) -> Vec<u8> {
    if bytes.starts_with(b"#?") {
        return bytes;
    }
    // The header ends at the first empty line; look for the signature only there.
    let header_end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .unwrap_or(0)
        .min(64 * 1024);
    let Some(start) = bytes[..header_end].windows(3).position(|w| w == b"\n#?") else {
        return bytes;
    };
    let line_start = start + 1;
    let line_end = bytes[line_start..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |e| line_start + e + 1);
    let mut out = Vec::with_capacity(bytes.len());
    out.extend_from_slice(&bytes[line_start..line_end]);
    out.extend_from_slice(&bytes[..line_start]);
    out.extend_from_slice(&bytes[line_end..]);
    out
}

fn read_exr(path: &Path, kind: &'static str) -> Result<LatLongMap, ImportError> {
    use exr::prelude::*;
    // The pixels are allocated from the header's size: check it first, so a hostile header is an
    // error, not an aborted allocation.
    let bytes = crate::input::read(path, crate::input::MAX_BINARY_BYTES).map_err(|error| {
        ImportError::Read {
            path: path.to_path_buf(),
            error,
        }
    })?;
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(&bytes[..]), false)
        .map_err(|e| env_err(path, kind, describe_exr_error(e)))?;
    for header in &meta.headers {
        let size = header.layer_size;
        check_limits(path, kind, size.width(), size.height())?;
        check_declared(path, kind, (size.width(), size.height()), bytes.len())?;
    }
    struct Pixels {
        width: usize,
        texels: Vec<Vec3>,
    }
    // Pedantic: a damaged chunk offset table is an error, not rows silently left black (31 of
    // 32 rows of one such file once read as black).
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: Vec2<usize>, _: &RgbaChannels| Pixels {
                width: size.width(),
                texels: vec![Vec3::ZERO; size.area()],
            },
            |px: &mut Pixels, at: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                px.texels[at.y() * px.width + at.x()] = Vec3::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .pedantic()
        .from_buffered(std::io::Cursor::new(&bytes[..]))
        .map_err(|e| env_err(path, kind, describe_exr_error(e)))?;
    let layer = image.layer_data;
    let cube = layer.attributes.environment_map == Some(exr::meta::attribute::EnvironmentMap::Cube);
    if cube && kind == "environment map" {
        return Err(env_err(
            path,
            kind,
            "is a cube map (header envmap = cube); fiv reads lat-long (equirectangular) maps only",
        ));
    }
    let (w, h) = (layer.size.width(), layer.size.height());
    check_size(path, kind, w, h)?;
    Ok(LatLongMap::from_texels(
        w,
        h,
        layer.channel_data.pixels.texels,
    ))
}

fn describe_exr_error(e: exr::error::Error) -> String {
    match e {
        exr::error::Error::NotSupported(what) => format!(
            "uses an OpenEXR feature the reader does not support: {what} \
             (fiv reads flat, non-subsampled RGB(A) images, scanline or tiled; of a mip map, level 0)"
        ),
        exr::error::Error::Invalid(what) => {
            if what.contains("channel") || what.contains("layer") {
                format!("has no R, G, B channels in any layer ({what}); fiv needs an RGB(A) image")
            } else {
                format!("is not a valid OpenEXR file: {what}")
            }
        }
        exr::error::Error::Io(io) => format!("cannot be read: {io}"),
        exr::error::Error::Aborted => "reading was aborted".to_string(),
    }
}
