//! Writes one accuracy-matrix cell as a scene file, to look at with `fiv compare` or
//! `fiv watch`: `cargo run --release --example matrix_scene -- MESH MAP OUT.ron [GRID] [WxH]`
//! (names from `fiv::study::accuracy::MATRIX_MESHES` and `MATRIX_MAPS`).

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: matrix_scene MESH MAP OUT.ron [GRID] [WxH]";
    let (Some(mesh), Some(map), Some(out)) = (args.get(1), args.get(2), args.get(3)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let grid = args.get(4).map_or("\"64x33x30\"".to_string(), |g| {
        if g.starts_with("Auto") {
            g.clone()
        } else {
            format!("\"{g}\"")
        }
    });
    let (w, h) = args
        .get(5)
        .and_then(|s| s.split_once('x'))
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
        .unwrap_or((160, 120));
    use fiv::study::accuracy::{matrix_scene, MATRIX_MAPS, MATRIX_MESHES};
    let find_mesh = MATRIX_MESHES.iter().find(|m| m.name == mesh);
    let find_map = MATRIX_MAPS.iter().find(|m| m.name == map);
    let (Some(mesh), Some(map)) = (find_mesh, find_map) else {
        let names = |v: Vec<&str>| v.join(", ");
        eprintln!(
            "{usage}\nmeshes: {}\nmaps: {}",
            names(MATRIX_MESHES.iter().map(|m| m.name).collect()),
            names(MATRIX_MAPS.iter().map(|m| m.name).collect())
        );
        std::process::exit(2);
    };
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::write(out, matrix_scene(root, mesh, map, &grid, w, h)).expect("write scene");
}
