//! `fiv inspect`: what an importer reads from a mesh or an environment map.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};

pub(crate) fn inspect(file: &Path) -> Result<()> {
    let ext = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let start = Instant::now();
    if matches!(ext.as_str(), "hdr" | "exr" | "pic") {
        let map = fiv::import::read_envmap(file)?;
        let secs = start.elapsed().as_secs_f64();
        let (index, peak) = map
            .texels
            .iter()
            .map(|&t| fiv::hdr::luminance(t))
            .enumerate()
            .fold(
                (0, 0.0f32),
                |best, (i, y)| if y > best.1 { (i, y) } else { best },
            );
        let (u, v) = (
            ((index % map.width) as f32 + 0.5) / map.width as f32,
            ((index / map.width) as f32 + 0.5) / map.height as f32,
        );
        let d = fiv::env::latlong_to_direction(u, v);
        println!(
            "{}: lat-long {}x{}, peak luminance {:.4} at u={u:.4} v={v:.4} (direction {:.3?}); {}; read in {:.3} s",
            file.display(),
            map.width,
            map.height,
            peak,
            d.to_array(),
            map.repairs,
            secs
        );
        // What a scene's default `environment.lights` (Auto) would split off this map.
        let start = Instant::now();
        let extraction = fiv::env::extract_lights(&map, &fiv::scene::LightsDesc::default());
        for line in extraction.summary() {
            println!("  {line}");
        }
        println!(
            "  (light extraction {:.3} s)",
            start.elapsed().as_secs_f64()
        );
    } else {
        let mesh = fiv::import::read_mesh(file).with_context(|| "import failed")?;
        let secs = start.elapsed().as_secs_f64();
        let (lo, hi) = mesh.bounds();
        println!(
            "{}: {} vertices, {} triangles ({} unreferenced vertices in the file, {} degenerate triangles dropped, {} normals computed, {} vertices split on their creases)\n  bounds {:?} .. {:?}\n  \
             import {:.3} s, mesh data {:.2} MiB, process peak memory {}",
            file.display(),
            mesh.positions.len(),
            mesh.triangles.len(),
            mesh.stats.unreferenced_vertices,
            mesh.stats.degenerate_dropped,
            mesh.stats.normals_computed,
            mesh.stats.crease_splits,
            lo.to_array(),
            hi.to_array(),
            secs,
            mesh.memory_bytes() as f64 / (1024.0 * 1024.0),
            fiv::peak_memory_bytes()
                .map_or("unknown".to_string(), |b| format!("{:.1} MiB", b as f64 / (1024.0 * 1024.0))),
        );
        for (k, m) in mesh.materials.iter().enumerate() {
            let triangles = mesh
                .triangle_materials
                .iter()
                .filter(|&&t| t as usize == k)
                .count();
            if triangles == 0 {
                continue;
            }
            let texture = m.texture.map_or(String::new(), |b| {
                let t = &mesh.textures[b.texture];
                format!(
                    ", texture {} ({}x{}, {} mip levels, {:?})",
                    t.name,
                    t.width(),
                    t.height(),
                    t.levels.len(),
                    b.sampler
                )
            });
            println!(
                "  {}: base colour {:.3?}{texture}, {triangles} triangles",
                m.name,
                m.base_color.to_array()
            );
        }
        if !mesh.colors.is_empty() {
            println!("  vertex colours");
        }
        // Said among the warnings when something was left out.
        if let Some(summary) = mesh
            .stats
            .materials
            .as_ref()
            .filter(|s| !mesh.stats.warnings.contains(s))
        {
            println!("  {summary}");
        }
        for w in &mesh.stats.warnings {
            println!("  warning: {w}");
        }
    }
    Ok(())
}
