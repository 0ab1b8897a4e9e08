//! Scene files: the shipped scenes parse, defaults apply, instances share meshes, and every kind
//! of bad scene gets the exact error (file, line:column, field).

mod common;

use common::*;
use fiv::scene::{
    load_scene, GridChoice, GridSize, OverlapMode, PartialMode, SceneError, SCENE_VERSION,
};
use std::path::Path;

const ENV: &str = "envmaps/sky.exr";

/// A temp folder with an env map and a mesh, ready for scenes to reference.
fn scene_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("envmaps")).unwrap();
    write_latlong_exr(&dir.path().join(ENV), 8, 4, |_, _| glam::Vec3::ONE);
    copy_mesh(dir.path(), "plane.obj");
    dir
}

fn error_of(dir: &Path, text: &str) -> (String, std::path::PathBuf) {
    let p = write(dir, "scene.ron", text);
    (load_scene(&p).unwrap_err().to_string(), p)
}

#[test]
fn shipped_scenes_load() {
    for name in ["bunny.ron", "tiny.ron", "wide_ground.ron"] {
        let s = load_scene(&scenes().join(name)).unwrap();
        assert_eq!(s.desc.version, SCENE_VERSION);
        assert!(s.environment.is_file());
        assert!(s.meshes.iter().all(|m| m.is_file()));
    }
}

#[test]
fn minimal_scene_gets_defaults() {
    let dir = scene_dir();
    let p = write(
        dir.path(),
        "scene.ron",
        &format!(
            r#"(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)), environment: (path: "{ENV}"),
               objects: [(mesh: "meshes/plane.obj")])"#
        ),
    );
    let s = load_scene(&p).unwrap();
    let c = &s.desc.camera;
    assert_eq!(
        (c.up, c.fov, c.width, c.height),
        ([0.0, 1.0, 0.0], 45.0, 512, 512)
    );
    let e = &s.desc.environment;
    assert_eq!((e.intensity, e.rotation_y, e.cube_size), (1.0, 0.0, 32));
    let o = &s.objects[0];
    assert_eq!(o.albedo, None, "absent: the mesh's own materials");
    assert!(!o.two_sided && o.casts_shadows && o.self_shadows);
    assert_eq!(o.transform, glam::Affine3A::IDENTITY);
    assert_eq!(s.desc.fiv.grid, GridChoice::Fixed(GridSize::DEFAULT));
    assert!(s.desc.fiv.bake_only_needed);
    assert_eq!(
        (s.desc.fiv.partial, s.desc.fiv.overlap),
        (PartialMode::CapFit, OverlapMode::CapOverlap)
    );
    // Relative paths resolve against the scene file's folder.
    assert_eq!(s.environment, dir.path().join(ENV));
}

#[test]
fn instances_share_one_mesh_and_transforms_compose() {
    let dir = scene_dir();
    let p = write(
        dir.path(),
        "scene.ron",
        &format!(
            r#"(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)), environment: (path: "{ENV}"),
               objects: [
                 (mesh: "meshes/plane.obj", translation: (1, 2, 3), scale: 2),
                 (mesh: "./meshes/plane.obj", rotation: (0, 90, 0), scale: (1, 2, 3)),
                 (mesh: "meshes/plane.obj", name: Some("third")),
               ])"#
        ),
    );
    let s = load_scene(&p).unwrap();
    assert_eq!(s.meshes.len(), 1, "three instances, one mesh");
    assert!(s.objects.iter().all(|o| o.mesh == 0));
    let t0 = s.objects[0].transform;
    assert!(t0
        .transform_point3(glam::Vec3::X)
        .abs_diff_eq(glam::Vec3::new(3.0, 2.0, 3.0), 1e-6));
    // Scale, then 90° about +Y (which turns +Z toward +X): local +Z (scaled ×3) ends on +X.
    let t1 = s.objects[1].transform;
    assert!(t1
        .transform_point3(glam::Vec3::Z)
        .abs_diff_eq(glam::Vec3::new(3.0, 0.0, 0.0), 1e-5));
    assert_eq!(s.objects[2].name, "third");
    assert_eq!(s.objects[0].name, "objects[0]");
}

#[test]
fn malformed_ron_is_located() {
    let dir = scene_dir();
    let (e, p) = error_of(
        dir.path(),
        "(\n    version: 1,\n    camera: (origin: (0, 1, 3) target: (0, 0, 0)),\n)",
    );
    assert_eq!(
        e,
        format!("{}:3:32: syntax error: Expected comma", p.display())
    );
}

#[test]
fn unknown_field_is_named_with_its_section() {
    let dir = scene_dir();
    let text = format!(
        "(\n  version: 1,\n  camera: (origin: (0, 1, 3), target: (0, 0, 0)),\n  environment: (path: \"{ENV}\", intensty: 2.0),\n)"
    );
    let (e, p) = error_of(dir.path(), &text);
    assert_eq!(
        e,
        format!(
            "{}:4:42: unknown field `intensty` in `environment`; expected one of: path, intensity, rotation_y, cube_size, lights, animation",
            p.display()
        )
    );
}

#[test]
fn wrong_type_names_the_field() {
    let dir = scene_dir();
    let text = format!(
        "(\n  version: 1,\n  camera: (origin: (0, 1, 3), target: (0, 0, 0),\n    width: \"wide\"),\n  environment: (path: \"{ENV}\"),\n)"
    );
    let (e, p) = error_of(dir.path(), &text);
    assert_eq!(
        e,
        format!("{}:4:11: field `width`: Expected integer", p.display())
    );
}

#[test]
fn missing_required_field_is_named() {
    let dir = scene_dir();
    let text = format!(
        "(\n  version: 1,\n  camera: (origin: (0, 1, 3)),\n  environment: (path: \"{ENV}\"),\n)"
    );
    let (e, p) = error_of(dir.path(), &text);
    assert_eq!(
        e,
        format!(
            "{}:3:29: missing required field `target` in `camera`",
            p.display()
        )
    );
    let (e, p) = error_of(
        dir.path(),
        "(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)))",
    );
    assert_eq!(
        e,
        format!(
            "{}:1:60: missing required field `environment` in the scene",
            p.display()
        )
    );
}

#[test]
fn out_of_range_values_are_located() {
    let dir = scene_dir();
    let cases = [
        (
            "fov: 180",
            10,
            "field `fov`: expected a field of view in degrees, 0 < fov < 180, found 180.0",
        ),
        (
            "width: 0",
            12,
            "field `width`: expected an image size from 1 to 16384 pixels, found 0",
        ),
    ];
    for (field, col, message) in cases {
        let text = format!(
            "(\n  version: 1,\n  camera: (origin: (0, 1, 3), target: (0, 0, 0),\n    {field}),\n  environment: (path: \"{ENV}\"),\n)"
        );
        let (e, p) = error_of(dir.path(), &text);
        assert_eq!(e, format!("{}:4:{col}: {message}", p.display()), "{field}");
    }
    let text = format!(
        "(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)), environment: (path: \"{ENV}\"),\n fiv: (grid: \"64x32x30\"))"
    );
    let (e, p) = error_of(dir.path(), &text);
    assert_eq!(
        e,
        format!(
            "{}:2:15: field `grid`: grid φ must be θ/2 + 1 = 33 (poles included), found 32",
            p.display()
        )
    );
    for (grid, message) in [
        (
            "Auto(max_nrmse: -1)",
            "Auto's max_nrmse must be positive, found -1",
        ),
        (
            "Auto(max_error: 0.1)",
            "unknown field `max_error` of Auto, expected `max_nrmse`",
        ),
        (
            "Auto()",
            "Expected a grid size such as \"64x33x30\" or Auto(max_nrmse: 0.01)",
        ),
    ] {
        let text = format!(
            "(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)), environment: (path: \"{ENV}\"),\n fiv: (grid: {grid}))"
        );
        let (e, _) = error_of(dir.path(), &text);
        assert!(e.contains(".ron:2:") && e.contains(message), "{grid}: {e}");
    }
    let text = format!(
        "(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)), environment: (path: \"{ENV}\"),\n objects: [(mesh: \"meshes/plane.obj\", albedo: (1.5, 0, 0))])"
    );
    let (e, _) = error_of(dir.path(), &text);
    assert!(e.ends_with("field `albedo`: expected an RGB albedo with each channel in [0, 1], found [1.5, 0.0, 0.0]"), "{e}");
}

#[test]
fn auto_grid_reads_and_writes_back() {
    let dir = scene_dir();
    let p = write(
        dir.path(),
        "scene.ron",
        &format!(
            r#"(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)), environment: (path: "{ENV}"),
               fiv: (grid: Auto(max_nrmse: 0.004), bake_only_needed: false))"#
        ),
    );
    let s = load_scene(&p).unwrap();
    assert_eq!(s.desc.fiv.grid, GridChoice::Auto { max_nrmse: 0.004 });
    assert!(!s.desc.fiv.bake_only_needed);
    assert_eq!(s.desc.fiv.grid.to_string(), "Auto(max_nrmse: 0.004)");
    let text = ron::to_string(&s.desc.fiv).unwrap();
    let back: fiv::scene::FivDesc = ron::from_str(&text).unwrap();
    assert_eq!(back, s.desc.fiv, "{text}");
}

#[test]
fn degenerate_camera_is_an_error() {
    let dir = scene_dir();
    let text = format!("(\n  version: 1,\n  camera: (origin: (0, 3, 0), target: (0, 0, 0)),\n  environment: (path: \"{ENV}\"),\n)");
    let (e, p) = error_of(dir.path(), &text);
    assert_eq!(
        e,
        format!(
            "{}:3:3: field `camera.up`: `up` (default (0, 1, 0)) must not be zero or parallel to the view direction",
            p.display()
        )
    );
}

#[test]
fn all_missing_files_are_reported_together() {
    let dir = scene_dir();
    let text = "(\n  version: 1,\n  camera: (origin: (0, 1, 3), target: (0, 0, 0)),\n  environment: (path: \"envmaps/none.hdr\"),\n  objects: [\n    (mesh: \"meshes/plane.obj\"),\n    (mesh: \"meshes/gone.obj\"),\n    (mesh: \"meshes/gone.obj\"),\n  ],\n)";
    let p = write(dir.path(), "scene.ron", text);
    let err = load_scene(&p).unwrap_err();
    let SceneError::MissingFiles { files, .. } = &err else {
        panic!("{err}")
    };
    let summary: Vec<_> = files
        .iter()
        .map(|f| (f.field.as_str(), f.written.as_str(), f.line, f.col))
        .collect();
    assert_eq!(
        summary,
        [
            ("environment.path", "envmaps/none.hdr", 4, 23),
            ("objects[1].mesh", "meshes/gone.obj", 7, 12),
            ("objects[2].mesh", "meshes/gone.obj", 8, 12),
        ]
    );
    assert_eq!(files[1].resolved, dir.path().join("meshes/gone.obj"));
    let d = dir.path().display();
    assert_eq!(
        err.to_string(),
        format!(
            "{}: 3 missing files:\n  line 4:23: environment.path = \"envmaps/none.hdr\" (resolved to {d}/envmaps/none.hdr)\n  \
             line 7:12: objects[1].mesh = \"meshes/gone.obj\" (resolved to {d}/meshes/gone.obj)\n  \
             line 8:12: objects[2].mesh = \"meshes/gone.obj\" (resolved to {d}/meshes/gone.obj)",
            p.display()
        )
    );
}

#[test]
fn other_versions_are_refused_by_version() {
    let dir = scene_dir();
    // A future file with fields this version does not know: the version is what is reported.
    let text = format!("(\n  version: 2,\n  camera: (origin: (0, 1, 3), target: (0, 0, 0), aperture: 0.1),\n  environment: (path: \"{ENV}\"),\n)");
    let (e, p) = error_of(dir.path(), &text);
    assert_eq!(
        e,
        format!(
            "{}:2:3: field `version`: this fiv reads scene version 1, the file is version 2",
            p.display()
        )
    );
}

#[test]
fn unreadable_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("absent.ron");
    let e = load_scene(&p).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }));
    assert!(e
        .to_string()
        .starts_with(&format!("{}: cannot read scene file: ", p.display())));
}
