//! A surface point's albedo: the scene's override, or the mesh's material — base colour ×
//! vertex colour × texture — with the texture filtered as a GPU filters it (wrap modes,
//! nearest/bilinear, mip level from the pixel's UV footprint, trilinear between levels), so the
//! CPU twin, the ground truth and the GPU path see the same texels. (No crate samples a mip
//! chain the way the GPU's sampler does, which is the point here, so it is written out.)

use glam::{Vec2, Vec3};

use crate::import::material::{srgb_to_linear, Filter, Sampler, Texture, TextureLevel, Wrap};
use crate::raycast::{Instance, SurfaceHit};

/// The albedo at `hit` on `inst`. `origin` and `neighbours` are the camera ray's origin and the
/// directions through the next pixel to the right and below (for the texture's mip level);
/// without them level 0 is sampled.
pub fn surface_albedo(
    inst: &Instance,
    hit: &SurfaceHit,
    origin: Vec3,
    neighbours: Option<[Vec3; 2]>,
) -> Vec3 {
    if let Some(albedo) = inst.albedo {
        return albedo;
    }
    let mesh = &inst.mesh;
    let material = mesh.material_of(hit.triangle);
    let [a, b, c] = mesh.triangles[hit.triangle].map(|v| v as usize);
    let w = hit.barycentric;
    let mut albedo = material.base_color;
    if !mesh.colors.is_empty() {
        albedo *= mesh.colors[a] * w[0] + mesh.colors[b] * w[1] + mesh.colors[c] * w[2];
    }
    if let (Some(binding), false) = (&material.texture, mesh.uvs.is_empty()) {
        let uv_at = |w: [f32; 3]| mesh.uvs[a] * w[0] + mesh.uvs[b] * w[1] + mesh.uvs[c] * w[2];
        let uv = uv_at(w);
        let texture = &mesh.textures[binding.texture];
        let lod = match neighbours {
            Some(dirs) => {
                let size = Vec2::new(texture.width() as f32, texture.height() as f32);
                let world = [a, b, c].map(|v| inst.transform.transform_point3(mesh.positions[v]));
                let [dx, dy] = dirs.map(|d| match plane_barycentric(&world, origin, d) {
                    Some(wn) => ((uv_at(wn) - uv) * size).length(),
                    // The neighbour's ray runs parallel to the plane: the footprint is unbounded.
                    None => f32::INFINITY,
                });
                dx.max(dy).log2()
            }
            None => 0.0,
        };
        albedo *= sample(texture, &binding.sampler, uv, lod);
    }
    albedo.clamp(Vec3::ZERO, Vec3::ONE)
}

/// Whether [`surface_albedo`] may sample a texture on `inst` (and so use the footprint): the
/// mesh has textures and UVs and no albedo override replaces them.
pub fn samples_texture(inst: &Instance) -> bool {
    inst.albedo.is_none() && !inst.mesh.textures.is_empty() && !inst.mesh.uvs.is_empty()
}

/// Barycentric weights (not clamped: the point may lie outside) of where `origin + t·dir` meets
/// the plane of the world-space triangle `[a, b, c]`.
fn plane_barycentric(&[a, b, c]: &[Vec3; 3], origin: Vec3, dir: Vec3) -> Option<[f32; 3]> {
    let n = (b - a).cross(c - a);
    let denom = n.dot(dir);
    if denom.abs() <= 1e-12 * n.length() {
        return None;
    }
    let p = origin + dir * (n.dot(a - origin) / denom);
    // Signed sub-triangle areas over the whole, along the normal.
    let area = n.length_squared();
    let wa = (c - b).cross(p - b).dot(n) / area;
    let wb = (a - c).cross(p - c).dot(n) / area;
    Some([wa, wb, 1.0 - wa - wb])
}

/// `texture` at `uv` with the level of detail `lod` (log2 of the footprint in level-0 texels), as
/// the Vulkan/WebGPU sampling rules define it: magnified (lod ≤ 0) with the magnification
/// filter, else minified with the minification filter on the chosen level(s).
pub fn sample(texture: &Texture, sampler: &Sampler, uv: Vec2, lod: f32) -> Vec3 {
    let levels = match sampler.mipmaps {
        Some(_) => texture.levels.len(),
        None => 1,
    };
    if lod.is_nan() || lod <= 0.0 {
        return filtered(&texture.levels[0], sampler, sampler.magnify, uv);
    }
    let max = (levels - 1) as f32;
    let d = lod.min(max);
    match sampler.mipmaps {
        None => filtered(&texture.levels[0], sampler, sampler.minify, uv),
        Some(Filter::Nearest) => {
            // Vulkan: level ⌈d + ½⌉ − 1, i.e. the nearest, rounding halves down.
            let level = ((d + 0.5).ceil() - 1.0).clamp(0.0, max) as usize;
            filtered(&texture.levels[level], sampler, sampler.minify, uv)
        }
        Some(Filter::Linear) => {
            let lo = d.floor() as usize;
            let hi = (lo + 1).min(levels - 1);
            let t = d - lo as f32;
            let a = filtered(&texture.levels[lo], sampler, sampler.minify, uv);
            if t == 0.0 || hi == lo {
                return a;
            }
            a.lerp(
                filtered(&texture.levels[hi], sampler, sampler.minify, uv),
                t,
            )
        }
    }
}

fn filtered(level: &TextureLevel, sampler: &Sampler, filter: Filter, uv: Vec2) -> Vec3 {
    let (w, h) = (level.width as i64, level.height as i64);
    let texel = |i: i64, j: i64| {
        let x = wrap(i, w, sampler.wrap[0]);
        let y = wrap(j, h, sampler.wrap[1]);
        let t = level.texels[(y * w + x) as usize];
        Vec3::new(
            srgb_to_linear(t[0]),
            srgb_to_linear(t[1]),
            srgb_to_linear(t[2]),
        )
    };
    // Texel space; a huge or non-finite UV must not overflow the integer part.
    let u = (uv.x as f64 * w as f64).clamp(-1e12, 1e12);
    let v = (uv.y as f64 * h as f64).clamp(-1e12, 1e12);
    match filter {
        Filter::Nearest => texel(u.floor() as i64, v.floor() as i64),
        Filter::Linear => {
            let (u, v) = (u - 0.5, v - 0.5);
            let (i, j) = (u.floor(), v.floor());
            let (fu, fv) = ((u - i) as f32, (v - j) as f32);
            let (i, j) = (i as i64, j as i64);
            let top = texel(i, j).lerp(texel(i + 1, j), fu);
            let bottom = texel(i, j + 1).lerp(texel(i + 1, j + 1), fu);
            top.lerp(bottom, fv)
        }
    }
}

/// Texel index `i` wrapped into `0..n`.
fn wrap(i: i64, n: i64, mode: Wrap) -> i64 {
    match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let t = i.rem_euclid(2 * n);
            if t >= n {
                2 * n - 1 - t
            } else {
                t
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::material::linear_to_srgb;

    fn checker() -> Texture {
        // 4×2: texel (x, y) has red = x, green = y (as sRGB bytes of linear x/4, y/2).
        let texels = (0..2)
            .flat_map(|y| {
                (0..4).map(move |x| {
                    [
                        linear_to_srgb(x as f32 / 4.0),
                        linear_to_srgb(y as f32 / 2.0),
                        0,
                        255,
                    ]
                })
            })
            .collect();
        Texture::from_srgb8("t".into(), 4, 2, texels)
    }

    #[test]
    fn texel_centres_read_back_exactly_and_wrap_modes_fold() {
        let t = checker();
        let s = Sampler::default();
        let at = |u: f32, v: f32| sample(&t, &s, Vec2::new(u, v), 0.0);
        let expect = |x: u32, y: u32| {
            let b = t.levels[0].texels[(y * 4 + x) as usize];
            Vec3::new(srgb_to_linear(b[0]), srgb_to_linear(b[1]), 0.0)
        };
        // The centre of texel (2, 1) is at ((2 + ½)/4, (1 + ½)/2).
        assert!(at(0.625, 0.75).abs_diff_eq(expect(2, 1), 1e-6));
        // Repeat: u + 1 is the same point.
        assert!(at(1.625, 0.75).abs_diff_eq(expect(2, 1), 1e-6));
        let mirrored = Sampler {
            wrap: [Wrap::MirroredRepeat, Wrap::ClampToEdge],
            ..s
        };
        // Mirrored: u = 1.125 reads texel 3 - 0 = 3 (centre of the first mirrored texel).
        let m = sample(&t, &mirrored, Vec2::new(1.125, 5.0), 0.0);
        assert!(m.abs_diff_eq(expect(3, 1), 1e-6));
        // Half-way between texel centres is the mean, in linear space.
        let mid = at(0.5, 0.25);
        assert!(mid.abs_diff_eq((expect(1, 0) + expect(2, 0)) * 0.5, 1e-6));
    }

    #[test]
    fn minified_lookups_blend_mip_levels() {
        let t = checker();
        let s = Sampler::default();
        let uv = Vec2::new(0.5, 0.5);
        let l1 = filtered(&t.levels[1], &s, Filter::Linear, uv);
        let l2 = filtered(&t.levels[2], &s, Filter::Linear, uv);
        assert!(sample(&t, &s, uv, 1.0).abs_diff_eq(l1, 1e-6));
        assert!(sample(&t, &s, uv, 1.5).abs_diff_eq((l1 + l2) * 0.5, 1e-6));
        // Beyond the last level: the last level.
        assert!(sample(&t, &s, uv, 40.0)
            .abs_diff_eq(filtered(&t.levels[2], &s, Filter::Linear, uv), 1e-6));
        let no_mips = Sampler { mipmaps: None, ..s };
        assert!(sample(&t, &no_mips, uv, 3.0)
            .abs_diff_eq(filtered(&t.levels[0], &s, Filter::Linear, uv), 1e-6));
    }
}
