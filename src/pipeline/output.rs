//! The frame to the user: tone-mapped display values, and the EXR and PNG written together.

use std::path::Path;

use super::Error;
use crate::hdr::HdrImage;
use crate::output::{encode_exr, encode_png, write_files};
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

/// Writes `<base>.exr` (radiance) and `<base>.png` (tone-mapped), both or neither; returns both
/// paths.
pub fn write_frame(
    base: &Path,
    image: &HdrImage,
    tonemap: &TonemapDesc,
) -> Result<[std::path::PathBuf; 2], Error> {
    let exr = base.with_extension("exr");
    let png = base.with_extension("png");
    let exr_bytes = encode_exr(&exr, image)?;
    let png_bytes = encode_png(&png, &tonemap_for_display(image, tonemap))?;
    write_files(&[(&exr, &exr_bytes), (&png, &png_bytes)])?;
    Ok([exr, png])
}
