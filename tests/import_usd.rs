//! USD import: the shipped samples (counts and bounds from independent sources), a stage
//! written here to exercise the xform stack, up axis, units, polygons, orientation, normals and
//! skipped schemas (expected values worked out by hand), broken files, and a render of the
//! teapot against the same cage exported to OBJ by `tests/data/usd/usda_to_obj.py`.

mod common;

use std::path::Path;

use common::*;
use fiv::import::{read_mesh, ImportError};
use fiv::metrics::nrmse;
use fiv::pipeline::SizeOverride;
use fiv::render::cpu::GroundTruthOptions;
use glam::Vec3;

fn usd(name: &str) -> std::path::PathBuf {
    data().join("usd").join(name)
}

#[test]
fn the_teapot_is_its_control_cage() {
    let m = read_mesh(&usd("UtahTeapot.usd")).unwrap();
    // tests/data/SOURCES.md: 1,286 points and 1,236 quads, i.e. 2,472 triangles (also counted
    // by usda_to_obj.py from the text).
    assert_eq!((m.positions.len(), m.triangles.len()), (1286, 2472));
    // The file's own `extent`.
    let (lo, hi) = bounds(&m.positions);
    assert!(
        lo.abs_diff_eq(Vec3::new(-0.1526284, -7.450581e-9, -0.262063), 1e-6),
        "{lo}"
    );
    assert!(
        hi.abs_diff_eq(Vec3::new(0.1526284, 0.22956148, 0.2289426), 1e-6),
        "{hi}"
    );
    assert!(
        m.stats
            .warnings
            .iter()
            .any(|w| w.contains("/UtahTeapot/Geometry")
                && w.contains("catmullClark")
                && w.contains("control cage")
                // The scene's report names the file once, before the mesh's own remark.
                && !w.contains("UtahTeapot.usd")),
        "{:?}",
        m.stats.warnings
    );
    assert_eq!(m.stats.normals_computed, 1286);
}

#[test]
fn a_usdz_package_with_binary_layers_is_read() {
    let m = read_mesh(&usd("BoxAnimated.usdz")).unwrap();
    // tests/data/SOURCES.md: two meshes, 320 points in all, with vertex normals.
    assert_eq!(m.positions.len(), 320);
    assert_eq!(m.stats.normals_computed, 0);
    assert!(!m.triangles.is_empty());
}

fn bounds(p: &[Vec3]) -> (Vec3, Vec3) {
    p.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &v| (lo.min(v), hi.max(v)),
    )
}

const STAGE: &str = r#"#usda 1.0
(
    upAxis = "Z"
    metersPerUnit = 0.5
)

def Xform "Root"
{
    double3 xformOp:translate = (10, 0, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]

    def Xform "Scaled"
    {
        double3 xformOp:scale = (2, 2, 2)
        uniform token[] xformOpOrder = ["xformOp:scale"]

        def Mesh "Pentagon"
        {
            int[] faceVertexCounts = [5]
            int[] faceVertexIndices = [0, 1, 2, 3, 4]
            point3f[] points = [(1, 0, 0), (0.309017, 0.951057, 0), (-0.809017, 0.587785, 0), (-0.809017, -0.587785, 0), (0.309017, -0.951057, 0), (5, 5, 5)]
            uniform token subdivisionScheme = "none"
        }
    }

    def Mesh "Flipped"
    {
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        normal3f[] normals = [(0, 0, -1), (0, 0, -1), (0, 0, -1)] (
            interpolation = "faceVarying"
        )
        uniform token orientation = "leftHanded"
        uniform token subdivisionScheme = "none"
    }

    def Sphere "Ball"
    {
        double radius = 1
    }
}
"#;

#[test]
fn xforms_up_axis_units_polygons_orientation_and_normals() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "stage.usda", STAGE);
    let m = read_mesh(&path).unwrap();
    // The pentagon: 5 used points (1 unused), 3 fan triangles; the triangle: 3 points with
    // face-varying normals, 1 triangle.
    assert_eq!((m.positions.len(), m.triangles.len()), (8, 4));
    assert_eq!(m.stats.unreferenced_vertices, 1);
    // Pentagon vertex 0 = (1, 0, 0): ×2 (Scaled), +10 in x (Root) = (12, 0, 0) in Z-up units;
    // Z-up → Y-up maps (x, y, z) to (x, z, −y); metersPerUnit 0.5 halves it: (6, 0, 0).
    // Vertex 1 (0.309, 0.951, 0) → (10.618, 1.902, 0) → (10.618, 0, −1.902) → ×0.5.
    assert!(
        m.positions[0].abs_diff_eq(Vec3::new(6.0, 0.0, 0.0), 1e-5),
        "{}",
        m.positions[0]
    );
    assert!(
        m.positions[1].abs_diff_eq(Vec3::new(5.309017, 0.0, -0.951057), 1e-5),
        "{}",
        m.positions[1]
    );
    // The pentagon faces +Z in its file (counter-clockwise seen from +Z): +Y here.
    for t in &m.triangles[..3] {
        let [a, b, c] = t.map(|i| m.positions[i as usize]);
        assert!((b - a).cross(c - a).normalize().abs_diff_eq(Vec3::Y, 1e-5));
    }
    // The leftHanded triangle (0,0,0) (1,0,0) (0,1,0): counter-clockwise seen from +Z, so by
    // the left-hand rule its front faces −Z in the file; (x, y, z) → (x, z, −y) takes −Z to −Y.
    let [a, b, c] = m.triangles[3].map(|i| m.positions[i as usize]);
    let face = (b - a).cross(c - a).normalize();
    assert!(face.abs_diff_eq(-Vec3::Y, 1e-5), "{face}");
    // Its authored normals (0, 0, −1) agree with that winding, and are kept (not recomputed).
    for i in m.triangles[3] {
        assert!(m.normals[i as usize].abs_diff_eq(-Vec3::Y, 1e-5));
    }
    assert!(
        m.stats
            .warnings
            .iter()
            .any(|w| w.contains("/Root/Ball") && w.contains("Sphere")),
        "{:?}",
        m.stats.warnings
    );
}

#[test]
fn broken_files_name_the_file_and_the_prim() {
    let dir = tempfile::tempdir().unwrap();
    let bad_index = STAGE.replace("[0, 1, 2, 3, 4]", "[0, 1, 2, 3, 9]");
    let path = write(dir.path(), "bad.usda", &bad_index);
    let e = read_mesh(&path).unwrap_err();
    assert!(matches!(e, ImportError::Usd { .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("bad.usda")
            && text.contains("/Root/Scaled/Pentagon")
            && text.contains("faceVertexIndices[4] = 9"),
        "{text}"
    );
    let garbage = write(
        dir.path(),
        "garbage.usda",
        "#usda 1.0\ndef Mesh \"M\" {\n  int[] faceVertexCounts = [3\n",
    );
    let text = read_mesh(&garbage).unwrap_err().to_string();
    assert!(
        text.starts_with(&format!("{}: USD", garbage.display())),
        "{text}"
    );
    let empty = write(
        dir.path(),
        "empty.usda",
        "#usda 1.0\ndef Xform \"Nothing\" {}\n",
    );
    let text = read_mesh(&empty).unwrap_err().to_string();
    assert!(text.contains("no Mesh prim"), "{text}");
}

fn teapot_scene(dir: &Path, mesh: &str) -> std::path::PathBuf {
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    for f in ["UtahTeapot.usd", "UtahTeapot.obj"] {
        std::fs::copy(usd(f), dir.join("meshes").join(f)).unwrap();
    }
    copy_mesh(dir, "plane.obj");
    std::fs::create_dir_all(dir.join("envmaps")).unwrap();
    std::fs::copy(
        scenes().join("envmaps/KernerEnvLatLong.exr"),
        dir.join("envmaps/sky.exr"),
    )
    .unwrap();
    write(
        dir,
        &format!("{mesh}.ron"),
        &format!(
            r#"(version: 1,
                camera: (origin: (0, 1.2, 2.0), target: (0, 0.35, 0), fov: 40, width: 48, height: 36),
                environment: (path: "envmaps/sky.exr", cube_size: 8),
                objects: [
                  (mesh: "meshes/{mesh}", scale: 3),
                  (mesh: "meshes/plane.obj", scale: 3, casts_shadows: false, self_shadows: false)])"#
        ),
    )
}

#[test]
fn the_teapot_renders_as_its_obj_export_does() {
    let dir = tempfile::tempdir().unwrap();
    let render = |mesh: &str| {
        let (p, _) = prepared(&teapot_scene(dir.path(), mesh), &dir.path().join("cache"));
        let cam = p.camera(SizeOverride::default()).unwrap();
        p.render_ground_truth(&cam, GroundTruthOptions::default(), &|_| {})
            .0
    };
    let (from_usd, from_obj) = (render("UtahTeapot.usd"), render("UtahTeapot.obj"));
    let e = nrmse(&from_obj, &from_usd).unwrap();
    // Same points, same fan triangulation; the normals differ only where the OBJ's computed
    // ones keep an 80° crease (`OBJ_CREASE_DEG`; USD smooths them all, as Hydra does): 0.0084.
    assert!(e < 0.012, "NRMSE {e}");
    // And the teapot is in the picture: the images differ from the plane alone.
    let covered = from_usd
        .pixels
        .iter()
        .filter(|c| c.max_element() > 0.0)
        .count();
    assert!(covered > 100);
}

#[test]
fn references_and_instances_are_composed_and_hashed() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "part.usda",
        r#"#usda 1.0
(
    defaultPrim = "Part"
    upAxis = "Y"
    metersPerUnit = 1
)
def Xform "Part"
{
    def Mesh "Tri"
    {
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        uniform token subdivisionScheme = "none"
    }
}
"#,
    );
    let path = write(
        dir.path(),
        "assembly.usda",
        r#"#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
)
def Xform "A" (
    prepend references = @./part.usda@
)
{
    double3 xformOp:translate = (5, 0, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Xform "B" (
    instanceable = true
    prepend references = @./part.usda@
)
{
    double3 xformOp:translate = (0, 0, -3)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Xform "C"
{
    double3 xformOp:translate = (100, 0, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def Xform "Alone"
    {
        double3 xformOp:translate = (0, 7, 0)
        uniform token[] xformOpOrder = ["!resetXformStack!", "xformOp:translate"]
        def Mesh "Tri" (
            prepend references = @./part.usda@</Part/Tri>
        )
        {
        }
    }
}
"#,
    );
    let m = read_mesh(&path).unwrap();
    assert_eq!((m.positions.len(), m.triangles.len()), (9, 3));
    let has = |p: Vec3| m.positions.iter().any(|q| q.abs_diff_eq(p, 1e-6));
    // A's reference moved by (5, 0, 0); B's instance by (0, 0, −3); C/Alone resets the stack,
    // so C's (100, 0, 0) does not apply: only its own (0, 7, 0).
    assert!(has(Vec3::new(6.0, 0.0, 0.0)) && has(Vec3::new(5.0, 1.0, 0.0)));
    assert!(has(Vec3::new(1.0, 0.0, -3.0)) && has(Vec3::new(0.0, 1.0, -3.0)));
    assert!(has(Vec3::new(1.0, 7.0, 0.0)), "{:?}", m.positions);
    // The referenced layer is part of the content the cache hashes.
    assert!(
        m.source_files.iter().any(|f| f.ends_with("part.usda")),
        "{:?}",
        m.source_files
    );
}

/// A UsdSkel asset's meshes sit under a `SkelRoot`: they are read, placed by the root's
/// transform, in their rest points, and the skinning left out is said.
#[test]
fn a_skel_roots_meshes_are_read_unskinned_and_said_so() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "skel.usda",
        r#"#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
)

def SkelRoot "Character"
{
    double3 xformOp:translate = (0, 2, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]

    def Skeleton "Skel"
    {
        uniform token[] joints = ["root"]
        uniform matrix4d[] bindTransforms = [((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))]
    }

    def Mesh "Body"
    {
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        uniform token subdivisionScheme = "none"
    }
}
"#,
    );
    let m = read_mesh(&path).unwrap();
    assert_eq!(m.triangles.len(), 1);
    assert!(
        m.positions[0].abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-6),
        "{}",
        m.positions[0]
    );
    assert!(
        (m.stats.warnings.iter()).any(|w| w == "/Character: a UsdSkel root: its skinning is not applied (its meshes are shown in their rest points)"),
        "{:?}",
        m.stats.warnings
    );
}
