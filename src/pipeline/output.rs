//! The frame to the user: tone-mapped display values, and the EXR and PNG written together.

use std::path::Path;

use super::Error;
use crate::hdr::HdrImage;
use crate::output::naming::{frame_files, Inputs};
use crate::output::{encode_exr, encode_png, write_files, Written};
use crate::scene::TonemapDesc;
use crate::tonemap::{tonemap, TonemapParams};

/// Display values of a frame under the scene's tone-mapping settings.
pub fn tonemap_for_display(image: &HdrImage, desc: &TonemapDesc) -> HdrImage {
    tonemap(image, &TonemapParams::from_desc(desc)).display
}

/// Display values of a reference frame and of a frame compared with it, both tone-mapped with
/// the reference's exposure (its log-average): with each image's own, a difference in exposure
/// (say, a few black pixels dragging one log-average) would be measured as error everywhere.
pub fn tonemap_pair_for_display(
    reference: &HdrImage,
    test: &HdrImage,
    desc: &TonemapDesc,
) -> (HdrImage, HdrImage) {
    let params = TonemapParams::from_desc(desc);
    let reference = tonemap(reference, &params);
    let test = tonemap(
        test,
        &TonemapParams {
            log_average: Some(reference.log_average),
            ..params
        },
    );
    (reference.display, test.display)
}

/// Writes the frame's EXR (radiance) and PNG (tone-mapped) at `base`
/// ([`frame_files`](crate::output::naming::frame_files): `<base>.exr`, `<base>.png`), both or
/// neither, refusing to replace any of `inputs`; `paths` of what it returns are the EXR and the
/// PNG.
pub fn write_frame(
    base: &Path,
    image: &HdrImage,
    tonemap: &TonemapDesc,
    inputs: &[&Inputs],
) -> Result<Written, Error> {
    let [exr, png] = frame_files(base);
    for set in inputs {
        set.refuse(&[&exr, &png])?;
    }
    let exr_bytes = encode_exr(&exr, image)?;
    let png_bytes = encode_png(&png, &tonemap_for_display(image, tonemap))?;
    Ok(write_files(&[(&exr, &exr_bytes), (&png, &png_bytes)])?)
}

/// [`write_frame`] for a frame of a sequence: its PNG tone-mapped with `exposure`'s adapted
/// log-average (the first frame with its own), which then moves on by this frame's, so the
/// exposure follows the sequence as a camera's auto-exposure would instead of pumping with
/// every frame.
pub fn write_sequence_frame(
    base: &Path,
    image: &HdrImage,
    tonemap_desc: &TonemapDesc,
    exposure: &mut crate::tonemap::temporal::AdaptiveExposure,
    inputs: &[&Inputs],
) -> Result<Written, Error> {
    let [exr, png] = frame_files(base);
    for set in inputs {
        set.refuse(&[&exr, &png])?;
    }
    let params = TonemapParams {
        log_average: exposure.current(),
        ..TonemapParams::from_desc(tonemap_desc)
    };
    let mapped = tonemap(image, &params);
    exposure.observe(mapped.log_average);
    let exr_bytes = encode_exr(&exr, image)?;
    let png_bytes = encode_png(&png, &mapped.display)?;
    Ok(write_files(&[(&exr, &exr_bytes), (&png, &png_bytes)])?)
}
