//! `fiv tonemap`: HDR photographs (or a folder of them) to sRGB PNGs.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};

use super::device::LazyDevice;
use crate::{DetectorArg, Op, TonemapArgs};
use fiv::render::Backend;
use fiv::tonemap::gpu::GpuTonemapper;

pub(crate) fn tonemap_command(args: &TonemapArgs, backend: Backend) -> Result<()> {
    let positive = |name: &str, v: f32| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(anyhow::anyhow!(
                "--{name} must be a finite number > 0, got {v}"
            ))
        }
    };
    positive("key", args.key)?;
    positive("phi", args.phi)?;
    positive("epsilon", args.epsilon)?;
    for (name, v) in [
        ("threshold", args.threshold),
        ("feather", args.feather),
        ("tolerance", args.tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("--{name} must be a finite number >= 0, got {v}");
        }
    }
    let desc = fiv::scene::TonemapDesc {
        operator: match args.op {
            Op::Global => fiv::scene::TonemapOperator::Global,
            Op::Local => fiv::scene::TonemapOperator::Local,
            Op::Selective => fiv::scene::TonemapOperator::Selective,
        },
        key: args.key,
        l_white: args.l_white,
        phi: args.phi,
        epsilon: args.epsilon,
        scales: args.scales,
        detector: match args.detector {
            DetectorArg::Departure => fiv::scene::TonemapDetector::Departure,
            DetectorArg::Sobel => fiv::scene::TonemapDetector::Sobel,
        },
        tolerance: args.tolerance,
        threshold: args.threshold,
        dilate: args.dilate,
        feather: args.feather,
    };
    let params = fiv::tonemap::TonemapParams::from_desc(&desc);
    let device = LazyDevice::new(backend);
    let mapper = std::cell::OnceCell::new();
    // The GPU tone mapper, built once for all images when the device has a GPU.
    let gpu = || -> Result<Option<&GpuTonemapper<'_>>> {
        if let Some(m) = mapper.get() {
            return Ok(Option::as_ref(m));
        }
        let made = match &device.get()?.gpu {
            Some(ctx) => Some(GpuTonemapper::new(ctx)?),
            None => None,
        };
        Ok(Option::as_ref(mapper.get_or_init(|| made)))
    };
    // Every picture of the run and where it goes, decided (and refused) before any is read.
    let inputs: Vec<PathBuf> = if args.input.is_dir() {
        let mut inputs: Vec<PathBuf> = std::fs::read_dir(&args.input)
            .with_context(|| format!("{}: cannot list folder", args.input.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                matches!(
                    p.extension()
                        .and_then(|e| e.to_str())
                        .map(str::to_ascii_lowercase)
                        .as_deref(),
                    Some("hdr" | "exr")
                )
            })
            .collect();
        inputs.sort();
        if inputs.is_empty() {
            bail!(
                "{}: no .hdr or .exr images in this folder",
                args.input.display()
            );
        }
        inputs
    } else {
        vec![args.input.clone()]
    };
    let folder = args.input.is_dir();
    let names = fiv::output::naming::distinct_names(&inputs);
    // A folder of pictures writes into a folder; one picture to `-o` itself unless it names one.
    let place = |out: &Path, name: &Path| {
        if folder || fiv::output::naming::is_folder(out) {
            fiv::output::naming::png_file(&out.join(name))
        } else {
            fiv::output::naming::png_file(out)
        }
    };
    let jobs: Vec<(PathBuf, PathBuf, Option<PathBuf>)> = inputs
        .iter()
        .zip(&names)
        .map(|(input, name)| {
            let out = place(&args.output, name);
            let mask = args.mask.as_deref().map(|m| place(m, name));
            (input.clone(), out, mask)
        })
        .collect();
    let outputs: Vec<&Path> = jobs
        .iter()
        .flat_map(|(_, out, mask)| std::iter::once(out.as_path()).chain(mask.as_deref()))
        .collect();
    fiv::output::naming::refuse_shared(outputs.iter().copied())?;
    fiv::output::naming::refuse_inputs(&outputs, &inputs)?;
    let mut failed = 0;
    for (input, out, mask) in &jobs {
        let result = tonemap_one(input, out, mask.as_deref(), &params, gpu);
        if !folder {
            return result;
        }
        if let Err(e) = result {
            eprintln!("error: {e:#}");
            failed += 1;
        }
    }
    if failed > 0 {
        bail!("{failed} of {} images failed", inputs.len());
    }
    Ok(())
}

pub(crate) fn tonemap_one<'g, 'c, G>(
    input: &Path,
    output: &Path,
    mask: Option<&Path>,
    params: &fiv::tonemap::TonemapParams,
    gpu: G,
) -> Result<()>
where
    G: FnOnce() -> Result<Option<&'g GpuTonemapper<'c>>>,
    'c: 'g,
{
    let map = fiv::import::read_hdr_image(input)?;
    if map.repairs.total() > 0 {
        eprintln!("warning: {}: {}", input.display(), map.repairs);
    }
    let image = fiv::hdr::HdrImage {
        width: map.width,
        height: map.height,
        pixels: map.texels,
    };
    let mapper = gpu()?;
    let start = Instant::now();
    let mapped = match mapper {
        Some(m) => m.tonemap(&image, params)?,
        None => fiv::tonemap::tonemap(&image, params),
    };
    let secs = start.elapsed().as_secs_f64();
    // The picture and its mask are one result: both are written, or neither.
    let mut files = vec![(
        output.to_path_buf(),
        fiv::output::encode_png(output, &mapped.display)?,
    )];
    if let (Some(path), Some(m)) = (mask, &mapped.mask) {
        let grey = fiv::hdr::HdrImage {
            width: m.width,
            height: m.height,
            pixels: m.data.iter().map(|&v| glam::Vec3::splat(v)).collect(),
        };
        files.push((path.to_path_buf(), fiv::output::encode_png(path, &grey)?));
    }
    let files: Vec<(&Path, &[u8])> = files
        .iter()
        .map(|(p, b)| (p.as_path(), b.as_slice()))
        .collect();
    super::progress::report_replaced(&fiv::output::write_files(&files)?);
    println!(
        "{}: {:?} ({}) {}x{} in {:.3} s, local operator on {:.1} % of the image -> {}",
        input.display(),
        params.operator,
        if mapper.is_some() { "gpu" } else { "cpu" },
        image.width,
        image.height,
        secs,
        100.0 * mapped.local_fraction,
        output.display()
    );
    Ok(())
}
