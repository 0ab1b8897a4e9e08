//! `fiv bake` (the cache prebuild step) and `fiv cache`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Result};

use super::progress::{bars, describe_skipped, format_bytes};
use crate::CacheAction;
use fiv::assets::{AssetCache, Outcome};
use fiv::cache::{Cache, CacheKey};
use fiv::pipeline::{bake_scene, import_scene};
use fiv::scene::load_scene;

pub(crate) fn bake(scenes: &[PathBuf], cache_dir: &Path, quiet: bool) -> Result<()> {
    let start = Instant::now();
    let assets = AssetCache::open(cache_dir)?;
    let observer = bars(quiet);
    let mut done = std::collections::HashSet::new();
    let (mut baked, mut reused, mut failed, mut bytes_written, mut bytes_total) =
        (0, 0, 0, 0u64, 0u64);
    // Scene lists, as `fiv render` takes them: a project's list prebuilds its cache.
    let expanded = super::batch::expand(scenes)?;
    let scenes = &expanded.scenes;
    for scene_path in scenes {
        let result = load_scene(scene_path)
            .map_err(fiv::pipeline::Error::from)
            .and_then(import_scene)
            .and_then(|imported| {
                for w in &imported.warnings {
                    eprintln!("warning: {}", super::terminal_safe(w));
                }
                bake_scene(&imported, &assets, &mut done, &observer)
            });
        match result {
            Ok((reports, skipped)) => {
                for s in &skipped {
                    println!("{}", describe_skipped(s));
                }
                for r in reports {
                    bytes_total += r.bytes;
                    match r.outcome {
                        Outcome::Reused => reused += 1,
                        Outcome::Baked { .. } => {
                            baked += 1;
                            bytes_written += r.bytes;
                        }
                    }
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                failed += 1;
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    if baked == 0 && failed == 0 {
        println!(
            "nothing to bake: all {reused} assets of {} scene{} are up to date in {} ({}, {secs:.2} s)",
            scenes.len(),
            if scenes.len() == 1 { "" } else { "s" },
            assets.cache.dir().display(),
            format_bytes(bytes_total)
        );
    } else {
        println!(
            "baked {baked} assets, reused {reused}; {failed} of {} scenes failed; {:.2} s; {} written, {} in use",
            scenes.len(),
            secs,
            format_bytes(bytes_written),
            format_bytes(bytes_total)
        );
    }
    if failed > 0 {
        bail!("{failed} of {} scenes failed", scenes.len());
    }
    Ok(())
}

pub(crate) fn cache_command(action: CacheAction, cache_dir: &Path) -> Result<()> {
    let cache = Cache::open_existing(cache_dir)?;
    match action {
        CacheAction::Ls => {
            let entries = cache.entries()?;
            let total: u64 = entries.iter().map(|e| e.bytes).sum();
            for e in &entries {
                let key = e
                    .key
                    .map_or("?".repeat(16), |k| k.to_string()[..16].to_string());
                match &e.meta {
                    Ok(meta) => {
                        let field = |name: &str| {
                            meta.lines()
                                .find_map(|l| l.strip_prefix(name))
                                .unwrap_or("")
                                .trim()
                                .to_string()
                        };
                        println!("{key}  {:>10}  {}", format_bytes(e.bytes), field("for:"));
                    }
                    Err(problem) => {
                        println!("{key}  {:>10}  DAMAGED: {problem}", format_bytes(e.bytes))
                    }
                }
            }
            println!(
                "{} entries, {} in {}",
                entries.len(),
                format_bytes(total),
                cache.dir().display()
            );
        }
        CacheAction::Verify => {
            let entries = cache.entries()?;
            let bad: Vec<_> = entries.iter().filter(|e| e.meta.is_err()).collect();
            for e in &bad {
                if let Err(problem) = &e.meta {
                    println!("{}: {problem}", e.path.display());
                }
            }
            if !bad.is_empty() {
                bail!(
                    "{} of {} entries are damaged (they will be rebaked when needed)",
                    bad.len(),
                    entries.len()
                );
            }
            println!("{} entries OK", entries.len());
        }
        CacheAction::Clean => {
            let freed = cache.clean()?;
            println!(
                "removed everything fiv wrote in {} ({} freed)",
                cache.dir().display(),
                format_bytes(freed)
            );
        }
        CacheAction::Gc { scenes } => {
            let assets = AssetCache::open(cache_dir)?;
            let mut keep: std::collections::HashSet<CacheKey> = std::collections::HashSet::new();
            for scene_path in &scenes {
                let imported = import_scene(load_scene(scene_path)?)?;
                for job in assets.plan(&imported.scene, &imported.meshes)?.jobs() {
                    keep.insert(job.recipe.key());
                    // An `Auto` grid keeps its choice and every candidate it may have baked.
                    for c in job.auto.iter().flat_map(|a| a.candidates.iter()) {
                        keep.insert(c.recipe.key());
                    }
                }
            }
            let fiv::cache::Collected { removed, kept } = cache.gc(&keep)?;
            let freed: u64 = removed.iter().map(|e| e.bytes).sum();
            for e in &removed {
                println!("removed {}", e.path.display());
            }
            // A needed asset that was never baked is not "kept".
            println!(
                "kept {kept} entries the scenes need ({} needed, {} not baked yet), removed {} \
                 entries ({})",
                keep.len(),
                keep.len().saturating_sub(kept),
                removed.len(),
                format_bytes(freed)
            );
        }
    }
    Ok(())
}
