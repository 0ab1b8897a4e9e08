//! Diffuse materials as the importers read them: a base colour, an optional sRGB texture with
//! its sampler and mip chain, per part of a mesh. The lighting model is the thesis's diffuse one,
//! so only what sets the diffuse colour is kept; the rest is named in the mesh's report.
//!
//! The mip chain is built here, once, so that every renderer (the GPU path, the CPU twin and the
//! ground truth) samples the very same texels.

use std::sync::LazyLock;

use glam::Vec3;

/// The albedo of a surface whose file has no material (and of the scene file's default).
pub const DEFAULT_ALBEDO: Vec3 = Vec3::splat(0.8);

/// The largest texture side accepted: beyond any GPU's 2D limit, and 16384² RGBA8 is 1 GiB.
pub const MAX_TEXTURE_SIDE: u32 = 16384;

/// One material of a mesh: `albedo = base_color × vertex colour × texture(uv)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Where it came from, for messages (`material 0 "Texture"`, `usemtl red`).
    pub name: String,
    /// Linear RGB.
    pub base_color: Vec3,
    pub texture: Option<TextureBinding>,
}

impl Material {
    /// The material of a file that has none.
    pub fn default_grey() -> Material {
        Material {
            name: "default".into(),
            base_color: DEFAULT_ALBEDO,
            texture: None,
        }
    }
}

/// A texture as a material samples it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextureBinding {
    /// Index into [`super::Mesh::textures`].
    pub texture: usize,
    pub sampler: Sampler,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Filter {
    Nearest,
    Linear,
}

/// glTF's sampler model (which OBJ and USD textures fit too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Sampler {
    /// `[u, v]`.
    pub wrap: [Wrap; 2],
    pub magnify: Filter,
    pub minify: Filter,
    /// How mip levels are chosen; `None` samples level 0 only.
    pub mipmaps: Option<Filter>,
}

impl Default for Sampler {
    /// Repeat and trilinear: glTF leaves unset filters to the renderer, and this is the usual choice.
    fn default() -> Sampler {
        Sampler {
            wrap: [Wrap::Repeat; 2],
            magnify: Filter::Linear,
            minify: Filter::Linear,
            mipmaps: Some(Filter::Linear),
        }
    }
}

/// One mip level: sRGB-encoded RGBA8 texels, row 0 at the top (v = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct TextureLevel {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[u8; 4]>,
}

/// A colour texture with its full mip chain (level 0 is the image).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// The file or embedded image it came from, for messages.
    pub name: String,
    /// Shared: a mesh re-posed each frame (`crate::deform`) is a new mesh with the same
    /// textures.
    pub levels: std::sync::Arc<[TextureLevel]>,
}

/// sRGB-encoded byte → linear value (IEC 61966-2-1), as a GPU's `*UnormSrgb` formats decode.
pub fn srgb_to_linear(byte: u8) -> f32 {
    static TABLE: LazyLock<[f32; 256]> = LazyLock::new(|| {
        std::array::from_fn(|i| {
            let c = i as f32 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        })
    });
    TABLE[byte as usize]
}

/// Linear value → the nearest sRGB-encoded byte.
pub fn linear_to_srgb(value: f32) -> u8 {
    let c = value.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

impl Texture {
    /// A texture from sRGB RGBA8 texels (`width × height`, row 0 at the top), with its mip chain:
    /// each level halves the last (rounding down, at least 1) by a 2×2 box filter in linear space,
    /// then is encoded back to sRGB bytes, as the GPU will store it.
    pub fn from_srgb8(name: String, width: u32, height: u32, texels: Vec<[u8; 4]>) -> Texture {
        debug_assert_eq!(texels.len(), width as usize * height as usize);
        let mut levels = vec![TextureLevel {
            width,
            height,
            texels,
        }];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            levels.push(half_level(last));
        }
        Texture {
            name,
            levels: levels.into(),
        }
    }

    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// Bytes of all levels.
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|l| l.texels.len() * 4).sum()
    }
}

fn half_level(src: &TextureLevel) -> TextureLevel {
    let (w, h) = ((src.width / 2).max(1), (src.height / 2).max(1));
    let mut texels = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0.0f32; 4];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let sx = (2 * x + dx).min(src.width - 1);
                let sy = (2 * y + dy).min(src.height - 1);
                let t = src.texels[(sy * src.width + sx) as usize];
                for c in 0..3 {
                    sum[c] += srgb_to_linear(t[c]);
                }
                sum[3] += t[3] as f32 / 255.0;
            }
            texels.push([
                linear_to_srgb(sum[0] / 4.0),
                linear_to_srgb(sum[1] / 4.0),
                linear_to_srgb(sum[2] / 4.0),
                (sum[3] / 4.0 * 255.0 + 0.5) as u8,
            ]);
        }
    }
    TextureLevel {
        width: w,
        height: h,
        texels,
    }
}

/// Decodes an image file's bytes (PNG or JPEG) to a texture, checking its size before decoding.
pub fn decode_texture(name: String, bytes: &[u8]) -> Result<Texture, String> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    if reader.format().is_none() {
        return Err("not a PNG or JPEG image".into());
    }
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| format!("cannot read the image header: {e}"))?;
    check_size(w, h)?;
    // The decoded image and its RGBA8 copy, against what this process may still allocate.
    let needed = u64::from(w) * u64::from(h) * 8;
    if let Some(available) = crate::memory::available() {
        if needed > available {
            return Err(format!(
                "the image is {w}x{h}: decoding it needs about {:.2} GB and {:.2} GB is available",
                needed as f64 / 1e9,
                available as f64 / 1e9
            ));
        }
    }
    let image = image::load_from_memory(bytes).map_err(|e| e.to_string())?;
    let rgba = image.to_rgba8();
    let (w, h) = rgba.dimensions();
    let texels = rgba.pixels().map(|p| p.0).collect();
    Ok(Texture::from_srgb8(name, w, h, texels))
}

/// That a texture is non-empty and no larger than [`MAX_TEXTURE_SIDE`] a side.
pub fn check_size(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 || width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE {
        return Err(format!(
            "the image is {width}x{height}; expected 1 to {MAX_TEXTURE_SIDE} texels a side"
        ));
    }
    Ok(())
}

/// What a mesh's materials used and what the diffuse model left out, said once per mesh.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MaterialReport {
    pub used: Vec<String>,
    pub ignored: Vec<String>,
}

impl MaterialReport {
    pub fn use_input(&mut self, what: &str) {
        if !self.used.iter().any(|u| u == what) {
            self.used.push(what.to_string());
        }
    }

    pub fn ignore(&mut self, what: &str) {
        if !self.ignored.iter().any(|u| u == what) {
            self.ignored.push(what.to_string());
        }
    }

    /// One line, or `None` when the file had no material inputs at all.
    pub fn summary(&self) -> Option<String> {
        if self.used.is_empty() && self.ignored.is_empty() {
            return None;
        }
        let used = if self.used.is_empty() {
            "none".to_string()
        } else {
            self.used.join(", ")
        };
        Some(if self.ignored.is_empty() {
            format!("materials: used {used}")
        } else {
            format!(
                "materials: used {used}; ignored {} (the lighting model is diffuse)",
                self.ignored.join(", ")
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_every_byte() {
        for b in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(b)), b);
        }
        assert!((srgb_to_linear(255) - 1.0).abs() < 1e-7);
        // The curve's known mid point: sRGB 0.5 is about 0.214 linear.
        assert!((srgb_to_linear(128) - 0.2158605).abs() < 1e-5);
    }

    #[test]
    fn mip_chain_halves_down_to_one_texel_and_averages_in_linear() {
        // Black and white columns: the average is linear 0.5, not sRGB 0.5.
        let texels = (0..8 * 4)
            .map(|i| if i % 2 == 0 { [0, 0, 0, 255] } else { [255; 4] })
            .collect();
        let t = Texture::from_srgb8("stripes".into(), 8, 4, texels);
        let sizes: Vec<(u32, u32)> = t.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(8, 4), (4, 2), (2, 1), (1, 1)]);
        assert_eq!(linear_to_srgb(0.5), 188);
        assert_eq!(t.levels[1].texels[0], [188, 188, 188, 255]);
        assert_eq!(t.levels[3].texels[0], [188, 188, 188, 255]);
    }
}
