//! The accuracy figures of one frame against its ground truth (docs/accuracy.md), as the
//! accuracy matrix and `fiv compare` report them:
//!
//! - whole-image NRMSE (background included, as conventions.md defines it);
//! - geometry-only NRMSE: only pixels that see a surface, normalised by their own range, so a
//!   bright sky neither dilutes nor inflates the error of the shading;
//! - the share of geometry pixels FIV clamps to exactly zero where the ground truth is above 1 %
//!   of that range (spurious black);
//! - FLIP after tone mapping both images with the ground truth's exposure (its log-average and
//!   key), so that what is measured is the lighting, not the exposure;
//! - where the error sits: the contact band (receiver pixels within ½ R of an occluder's surface,
//!   R its bounding radius), the rest of the receivers, and the occluders themselves — each as
//!   RMS over the geometry range and as its share of the squared error.

use glam::Vec3;
use rayon::prelude::*;

use crate::hdr::HdrImage;
use crate::raycast::RayScene;
use crate::render::Camera;
use crate::scene::TonemapDesc;

/// Where a pixel's camera ray lands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    Sky,
    /// On an object that casts shadows.
    Occluder,
    /// On a receiver-only surface within ½ R of a shadow caster's surface.
    Contact,
    /// On a receiver-only surface farther away.
    Ground,
}

/// The contact band's half-width, in bounding radii of the occluder.
pub const CONTACT_BAND: f32 = 0.5;

/// The region of every pixel (row-major), from camera rays through the pixel centres. The
/// scene's ground (instance `ground`), a caster though it is, counts as a receiver: what it
/// casts is the sky below it, not a shadow on the others.
pub fn classify(geometry: &RayScene, camera: &Camera, ground: Option<usize>) -> Vec<Region> {
    let occludes = |k: usize| geometry.instances[k].casts_shadows && Some(k) != ground;
    // Every shadow caster's world triangles and bounding sphere.
    let casters: Vec<(Vec3, f32, Vec<[Vec3; 3]>)> = (0..geometry.instances.len())
        .filter(|&k| occludes(k))
        .map(|k| &geometry.instances[k])
        .map(|i| {
            let world: Vec<Vec3> = i
                .mesh
                .positions
                .iter()
                .map(|&p| i.transform.transform_point3(p))
                .collect();
            let (lo, hi) = world.iter().fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            );
            let tris = i
                .mesh
                .triangles
                .iter()
                .map(|t| t.map(|v| world[v as usize]))
                .collect();
            // R as the grids take it: the farthest vertex from the box's centre.
            let centre = (lo + hi) * 0.5;
            let r = world
                .iter()
                .map(|p| (*p - centre).length())
                .fold(0.0, f32::max);
            (centre, r, tris)
        })
        .collect();
    (0..camera.width * camera.height)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (
                (i % camera.width) as f32 + 0.5,
                (i / camera.width) as f32 + 0.5,
            );
            let dir = camera.ray_direction(x, y);
            let Some(hit) = geometry.closest_hit(camera.origin, dir) else {
                return Region::Sky;
            };
            if occludes(hit.instance) {
                return Region::Occluder;
            }
            let p = hit.position;
            let near = casters.iter().any(|(centre, r, tris)| {
                let band = CONTACT_BAND * r;
                // Outside the bounding sphere grown by the band, no triangle is that close.
                (p - *centre).length() - r <= band
                    && tris
                        .iter()
                        .any(|t| distance_squared_to_triangle(p, t) <= band * band)
            });
            if near {
                Region::Contact
            } else {
                Region::Ground
            }
        })
        .collect()
}

/// Squared distance from `p` to triangle `t` (Ericson, Real-Time Collision Detection §5.1.5:
/// the closest point by Voronoi region). Written out: glam has no such query and a collision
/// crate for one function would be a large dependency.
fn distance_squared_to_triangle(p: Vec3, [a, b, c]: &[Vec3; 3]) -> f32 {
    let (ab, ac, ap) = (*b - *a, *c - *a, p - *a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length_squared();
    }
    let bp = p - *b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (*a + ab * v)).length_squared();
    }
    let cp = p - *c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (*a + ac * w)).length_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (*b + (*c - *b) * w)).length_squared();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (*a + ab * v + ac * w)).length_squared()
}

/// The error in one region.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RegionError {
    /// Pixels in the region.
    pub pixels: usize,
    /// RMS error over the region's pixels, over the geometry pixels' range of the reference.
    pub nrmse: f64,
    /// The region's share of the geometry pixels' squared error.
    pub share: f64,
}

/// Every figure of one frame against its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameAccuracy {
    pub nrmse: f64,
    pub geometry_nrmse: f64,
    /// Share of geometry pixels that are exactly zero in the test image where the reference
    /// exceeds 1 % of the geometry range.
    pub zero_clamped: f64,
    /// FLIP after tone mapping both with the reference's exposure: mean, and the share > 0.1.
    pub flip_mean: f64,
    pub flip_above_0_1: f64,
    pub occluder: RegionError,
    pub contact: RegionError,
    pub ground: RegionError,
}

/// The figures of `test` against `reference` (same size as `regions`), tone mapped with `tonemap`.
pub fn measure(
    reference: &HdrImage,
    test: &HdrImage,
    regions: &[Region],
    tonemap: &TonemapDesc,
) -> Result<FrameAccuracy, String> {
    if regions.len() != reference.pixels.len() || test.pixels.len() != reference.pixels.len() {
        return Err("the images and the region map differ in size".into());
    }
    let nrmse = crate::metrics::nrmse(reference, test)?;
    let geometry: Vec<bool> = regions.iter().map(|r| *r != Region::Sky).collect();
    let (lo, hi) = reference
        .pixels
        .iter()
        .zip(&geometry)
        .filter(|(_, &g)| g)
        .flat_map(|(p, _)| p.to_array())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
            (lo.min(c as f64), hi.max(c as f64))
        });
    let range = hi - lo;
    if range.is_nan() || range <= 0.0 {
        return Err(
            "no surface with any light is in view: geometry-only NRMSE is undefined".into(),
        );
    }
    let squared = |k: usize| -> f64 {
        (0..3)
            .map(|c| {
                let d = reference.pixels[k][c] as f64 - test.pixels[k][c] as f64;
                d * d
            })
            .sum::<f64>()
    };
    let region_sums = |which: Region| {
        let (n, sum) = (0..regions.len())
            .filter(|&k| regions[k] == which)
            .fold((0usize, 0.0f64), |(n, s), k| (n + 1, s + squared(k)));
        (n, sum)
    };
    let parts = [Region::Occluder, Region::Contact, Region::Ground].map(region_sums);
    let (n_geom, sum_geom) = parts
        .iter()
        .fold((0, 0.0), |(n, s), &(m, t)| (n + m, s + t));
    let geometry_nrmse = (sum_geom / (3 * n_geom) as f64).sqrt() / range;
    let region = |(n, sum): (usize, f64)| RegionError {
        pixels: n,
        nrmse: if n == 0 {
            0.0
        } else {
            (sum / (3 * n) as f64).sqrt() / range
        },
        share: if sum_geom > 0.0 { sum / sum_geom } else { 0.0 },
    };
    let lit = 0.01 * range + lo;
    let clamped = (0..regions.len())
        .filter(|&k| {
            geometry[k]
                && reference.pixels[k].max_element() as f64 > lit
                && test.pixels[k] == Vec3::ZERO
        })
        .count();
    let (shown_reference, shown_test) =
        crate::pipeline::tonemap_pair_for_display(reference, test, tonemap);
    let flip = crate::metrics::flip(&shown_reference, &shown_test)?;
    Ok(FrameAccuracy {
        nrmse,
        geometry_nrmse,
        zero_clamped: clamped as f64 / n_geom.max(1) as f64,
        flip_mean: flip.mean as f64,
        flip_above_0_1: flip.above_0_1 as f64,
        occluder: region(parts[0]),
        contact: region(parts[1]),
        ground: region(parts[2]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_distance_in_each_voronoi_region() {
        let t = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let d = |p: Vec3| distance_squared_to_triangle(p, &t).sqrt();
        assert!(
            (d(Vec3::new(0.25, 0.25, 2.0)) - 2.0).abs() < 1e-6,
            "over the face"
        );
        assert!(
            (d(Vec3::new(-1.0, -1.0, 0.0)) - 2f32.sqrt()).abs() < 1e-6,
            "vertex a"
        );
        assert!((d(Vec3::new(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-6, "vertex b");
        assert!((d(Vec3::new(0.5, -1.0, 0.0)) - 1.0).abs() < 1e-6, "edge ab");
        assert!(
            (d(Vec3::new(1.0, 1.0, 0.0)) - 0.5f32.sqrt()).abs() < 1e-6,
            "edge bc"
        );
    }
}

/// One mesh of the accuracy matrix: a file (relative to the repository) and a scene-file object
/// list fragment placing it, scaled to stand about 1 unit tall on y = 0; `{mesh}` is the path.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixMesh {
    pub name: &'static str,
    pub character: &'static str,
    pub file: &'static str,
    pub objects: &'static str,
}

/// One map of the accuracy matrix, relative to the repository.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixMap {
    pub name: &'static str,
    pub character: &'static str,
    pub file: &'static str,
    pub rotation_y: f32,
}

/// The matrix's meshes: different characters, each the kind the method is weak on somewhere.
pub const MATRIX_MESHES: [MatrixMesh; 8] = [
    MatrixMesh {
        name: "bunny",
        character: "the thesis's mesh: dense, closed, smooth",
        file: "scenes/meshes/bunny.obj",
        objects: r#"(mesh: "{mesh}", scale: 6.5, translation: (0.11, -0.214, 0.0))"#,
    },
    MatrixMesh {
        name: "table",
        character: "coarse (60 triangles, no normals), four thin legs touching the ground",
        file: "scenes/accuracy/meshes/table.obj",
        objects: r#"(mesh: "{mesh}", scale: 1.3)"#,
    },
    MatrixMesh {
        name: "teapot-usd",
        character: "USD, mixed polygons, catmullClark cage read as is, lid and spout",
        file: "tests/data/usd/UtahTeapot.usd",
        objects: r#"(mesh: "{mesh}", scale: 3.0, rotation: (0.0, 30.0, 0.0))"#,
    },
    MatrixMesh {
        name: "teapot-obj",
        character: "the same cage as OBJ without normals, turned another way",
        file: "tests/data/usd/UtahTeapot.obj",
        objects: r#"(mesh: "{mesh}", scale: 3.0, rotation: (0.0, -60.0, 0.0))"#,
    },
    MatrixMesh {
        name: "open-parts",
        character: "open, separate parts: an open shell over two spheres and an open tube",
        file: "scenes/accuracy/meshes/open_parts.obj",
        objects: r#"(mesh: "{mesh}", scale: 1.2, two_sided: true)"#,
    },
    MatrixMesh {
        name: "assembly",
        character: "multi-part: box housing open at one side, one-sided thin fins, open tube",
        file: "scenes/accuracy/meshes/assembly.obj",
        objects: r#"(mesh: "{mesh}", scale: 1.4, rotation: (0.0, 20.0, 0.0), two_sided: true)"#,
    },
    MatrixMesh {
        name: "plate",
        character: "flat and thin, lying on the ground",
        file: "scenes/accuracy/meshes/plate.obj",
        objects: r#"(mesh: "{mesh}", scale: 1.4)"#,
    },
    MatrixMesh {
        name: "pair",
        character: "two spheres 6 cm apart: overlapping occluders, each the other's receiver",
        file: "scenes/meshes/sphere.obj",
        objects: r#"(mesh: "{mesh}", scale: 0.35, translation: (-0.38, 0.36, 0.0)), (mesh: "{mesh}", scale: 0.35, translation: (0.38, 0.36, 0.0))"#,
    },
];

/// The matrix's maps: natural outdoor, overcast, indoor with lamps, sunny, and two area lights.
pub const MATRIX_MAPS: [MatrixMap; 5] = [
    MatrixMap {
        name: "kerner",
        character: "natural outdoor, a partly hazy sun (ILM)",
        file: "scenes/envmaps/KernerEnvLatLong.exr",
        rotation_y: 20.0,
    },
    MatrixMap {
        name: "overcast",
        character: "CIE overcast sky over a dim ground",
        file: "scenes/accuracy/envmaps/overcast.exr",
        rotation_y: 0.0,
    },
    MatrixMap {
        name: "studio",
        character: "indoor with lamps: a softbox and an overhead light (Poly Haven)",
        file: "scenes/envmaps/studio_small_03_1k.hdr",
        rotation_y: 0.0,
    },
    MatrixMap {
        name: "sunset",
        character: "sunny: a small bright low sun (Poly Haven)",
        file: "scenes/envmaps/venice_sunset_1k.hdr",
        rotation_y: 60.0,
    },
    MatrixMap {
        name: "area-lights",
        character: "two 30°×20° area lights, black elsewhere",
        file: "scenes/envmaps/two_area_lights.exr",
        rotation_y: 0.0,
    },
];

/// The scene file of one matrix cell: the mesh on a receiving plane under the map, seen by the
/// same camera at `width × height`; `grid` is a `fiv.grid` value (`"64x33x30"`, `Auto(...)`).
/// `root` is the repository (paths in the scene are absolute).
pub fn matrix_scene(
    root: &std::path::Path,
    mesh: &MatrixMesh,
    map: &MatrixMap,
    grid: &str,
    width: u32,
    height: u32,
) -> String {
    let objects = mesh
        .objects
        .replace("{mesh}", &root.join(mesh.file).display().to_string());
    format!(
        r#"// Accuracy matrix cell {} × {} (fiv::study::accuracy).
(
    version: 1,
    camera: (origin: (1.7, 1.5, 2.5), target: (0.0, 0.35, 0.0), fov: 40.0, width: {width}, height: {height}),
    environment: (path: "{}", rotation_y: {}),
    objects: [
        {objects},
        (mesh: "{}", scale: 3.0, albedo: (0.5, 0.5, 0.5), self_shadows: false),
    ],
    fiv: (grid: {grid}),
)
"#,
        mesh.name,
        map.name,
        root.join(map.file).display(),
        map.rotation_y,
        root.join("scenes/meshes/plane.obj").display(),
    )
}
