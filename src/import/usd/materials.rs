//! A USD mesh's colour: the bound `UsdPreviewSurface` (its `diffuseColor` value or texture),
//! else `primvars:displayColor`, else the default grey; materials shared by prim path.

use std::path::Path;

use glam::{Vec2, Vec3};
use openusd::sdf;
use openusd::usd::Prim;

use super::primvars::Primvar;
use super::{Reader, Surface};
use crate::import::material::{self, Material, Sampler, TextureBinding};
use crate::import::ImportError;

/// `UsdPreviewSurface`'s `diffuseColor` where unauthored.
const PREVIEW_SURFACE_DEFAULT: Vec3 = Vec3::splat(0.18);

impl Reader<'_> {
    /// The prim's colour inputs (see the module's note).
    pub(super) fn surface(
        &mut self,
        prim: &Prim,
        points: usize,
        counts: &[i32],
        corners: usize,
    ) -> Result<Surface, ImportError> {
        if let Some(bound) = self.bound_material(prim)? {
            let read = openusd::schemas::shade::read_preview_surface(&self.stage, &bound)
                .map_err(|e| self.fail(prim, e))?;
            if let Some(ps) = read {
                let textured = ps.diffuse_color.texture().is_some();
                let material = self.preview_material(bound.as_str(), &ps);
                let uvs = if textured {
                    let st = self.primvar(
                        prim,
                        "primvars:st",
                        // USD's t = 0 is the image's bottom; fiv's v = 0 its top.
                        |t: &openusd::gf::Vec2f| Vec2::new(t.x, 1.0 - t.y),
                        points,
                        counts,
                        corners,
                    )?;
                    if matches!(st, Primvar::None) {
                        self.raw.warnings.push(format!(
                            "{} has a diffuse texture but no primvars:st: it is sampled at (0, 0)",
                            prim.path().as_str()
                        ));
                    }
                    st
                } else {
                    Primvar::None
                };
                return Ok(Surface {
                    material,
                    colors: Primvar::None,
                    uvs,
                });
            }
        }
        let colors = self.primvar(
            prim,
            "primvars:displayColor",
            |c: &openusd::gf::Vec3f| Vec3::new(c.x, c.y, c.z),
            points,
            counts,
            corners,
        )?;
        let material = if matches!(colors, Primvar::None) {
            self.shared_material("default", Material::default_grey)
        } else {
            self.raw.material_report.use_input("displayColor");
            self.shared_material("displayColor", || Material {
                name: "displayColor".into(),
                base_color: Vec3::ONE,
                texture: None,
            })
        };
        Ok(Surface {
            material,
            colors,
            uvs: Primvar::None,
        })
    }

    pub(super) fn shared_material(&mut self, key: &str, make: impl FnOnce() -> Material) -> u32 {
        if let Some(&m) = self.materials.get(key) {
            return m;
        }
        self.raw.materials.push(make());
        let m = self.raw.materials.len() as u32 - 1;
        self.materials.insert(key.to_string(), m);
        m
    }

    /// The `material:binding` of the prim or its nearest ancestor that has one.
    pub(super) fn bound_material(&self, prim: &Prim) -> Result<Option<sdf::Path>, ImportError> {
        let mut path = Some(prim.path().clone());
        while let Some(p) = path {
            if p.is_abs_root() {
                break;
            }
            let here = self.stage.prim(p.clone());
            let targets = here
                .relationship("material:binding")
                .targets()
                .unwrap_or_default();
            if let Some(t) = targets.into_iter().next() {
                return Ok(Some(t));
            }
            path = p.parent();
        }
        Ok(None)
    }

    /// A `UsdPreviewSurface` material (read once per material prim).
    pub(super) fn preview_material(
        &mut self,
        key: &str,
        ps: &openusd::schemas::shade::ReadPreviewSurface,
    ) -> u32 {
        if let Some(&m) = self.materials.get(key) {
            return m;
        }
        use openusd::schemas::shade::Channel;
        let mut material = Material {
            name: format!("material {key}"),
            base_color: PREVIEW_SURFACE_DEFAULT,
            texture: None,
        };
        match &ps.diffuse_color {
            Channel::Value(c) => {
                self.raw.material_report.use_input("diffuseColor");
                material.base_color = Vec3::new(c.x, c.y, c.z);
            }
            Channel::Texture(file) => {
                if let Some(texture) = self.texture(file) {
                    self.raw.material_report.use_input("diffuseColor texture");
                    material.base_color = Vec3::ONE;
                    material.texture = Some(TextureBinding {
                        texture,
                        sampler: Sampler::default(),
                    });
                } else {
                    material.base_color = material::DEFAULT_ALBEDO;
                }
            }
            Channel::Unset => self
                .raw
                .material_report
                .use_input("diffuseColor (default 0.18)"),
        }
        let ignored = [
            (
                ps.metallic.is_set() || ps.roughness.is_set(),
                "metallic/roughness",
            ),
            (ps.specular_color.is_set(), "specularColor"),
            (ps.emissive_color.is_set(), "emissiveColor"),
            (ps.normal.is_set(), "normal"),
            (ps.occlusion.is_set(), "occlusion"),
            (ps.opacity.is_set(), "opacity"),
            (ps.clearcoat.is_set(), "clearcoat"),
        ];
        for (set, what) in ignored {
            if set {
                self.raw.material_report.ignore(what);
            }
        }
        self.raw.materials.push(material);
        let m = self.raw.materials.len() as u32 - 1;
        self.materials.insert(key.to_string(), m);
        m
    }

    /// A `UsdUVTexture`'s file, relative to the stage's folder: its index in the mesh's
    /// textures; a missing file is recorded, an unreadable one is a warning.
    pub(super) fn texture(&mut self, file: &str) -> Option<usize> {
        let full = self.path.parent().unwrap_or(Path::new(".")).join(file);
        let packaged = self
            .path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("usdz"));
        if packaged && !full.exists() {
            self.raw.warnings.push(format!(
                "texture \"{file}\": textures packed inside a .usdz are not read; its surfaces are grey (0.8)"
            ));
            return None;
        }
        self.raw.texture_file("texture", file, full)
    }
}
