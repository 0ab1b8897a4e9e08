//! Environment-map import: the shipped Radiance and OpenEXR maps, OpenEXR files in every
//! supported encoding (written here with the `exr` crate and read back), and bad maps.

mod common;

use common::*;
use exr::prelude::*;
use fiv::import::{read_envmap, ImportError};
use glam::Vec3;

#[test]
fn shipped_radiance_hdr() {
    let map = read_envmap(&scenes().join("envmaps/venice_sunset_1k.hdr")).unwrap();
    assert_eq!((map.width, map.height), (1024, 512));
    assert_eq!(map.repairs.total(), 0);
    // shared/data/SOURCES.md: peak ≈ 2,091 (luminance of the sun).
    let peak = map
        .texels
        .iter()
        .map(|&t| fiv::hdr::luminance(t))
        .fold(0.0, f32::max);
    assert!((peak - 2091.0).abs() < 2.0, "peak {peak}");
}

#[test]
fn shipped_tiled_mipmapped_zip_half_exr() {
    let map = read_envmap(&scenes().join("envmaps/KernerEnvLatLong.exr")).unwrap();
    // Level 0 of the mip chain: 1024×512 (SOURCES.md), peak ≈ 1,678.
    assert_eq!((map.width, map.height), (1024, 512));
    let peak = map
        .texels
        .iter()
        .map(|t| t.max_element())
        .fold(0.0, f32::max);
    assert!((peak - 1678.0).abs() < 1.0, "peak {peak}");
}

fn pattern(x: usize, y: usize) -> (f32, f32, f32) {
    (
        x as f32 * 0.25,
        y as f32 * 0.5 + 0.125,
        1.0 + (x * y) as f32,
    )
}

/// Writes a 16×8 pattern with the given encoding, sample type and channels; reads it back.
fn round_trip(compression: Compression, half: bool, alpha: bool, tiled: bool) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.exr");
    let (w, h) = (16usize, 8usize);
    let blocks = if tiled {
        Blocks::Tiles(Vec2(8, 4))
    } else {
        Blocks::ScanLines
    };
    let encoding = Encoding {
        compression,
        blocks,
        line_order: LineOrder::Increasing,
    };
    macro_rules! write_with {
        ($channels:expr) => {
            Image::from_layer(Layer::new(
                (w, h),
                LayerAttributes::default(),
                encoding,
                $channels,
            ))
            .write()
            .to_file(&path)
            .unwrap()
        };
    }
    match (half, alpha) {
        (false, false) => write_with!(SpecificChannels::rgb(|p: Vec2<usize>| pattern(
            p.x(),
            p.y()
        ))),
        (false, true) => write_with!(SpecificChannels::rgba(|p: Vec2<usize>| {
            let (r, g, b) = pattern(p.x(), p.y());
            (r, g, b, 0.5f32)
        })),
        (true, false) => write_with!(SpecificChannels::rgb(|p: Vec2<usize>| {
            let (r, g, b) = pattern(p.x(), p.y());
            (f16::from_f32(r), f16::from_f32(g), f16::from_f32(b))
        })),
        (true, true) => write_with!(SpecificChannels::rgba(|p: Vec2<usize>| {
            let (r, g, b) = pattern(p.x(), p.y());
            (
                f16::from_f32(r),
                f16::from_f32(g),
                f16::from_f32(b),
                f16::ONE,
            )
        })),
    }
    let map = read_envmap(&path).unwrap();
    assert_eq!((map.width, map.height), (w, h));
    for y in 0..h {
        for x in 0..w {
            let (r, g, b) = pattern(x, y);
            // Every pattern value is exact in f16 too.
            assert_eq!(
                map.texel(x, y),
                Vec3::new(r, g, b),
                "{compression:?} half={half} alpha={alpha} at {x},{y}"
            );
        }
    }
}

#[test]
fn exr_encodings_round_trip() {
    for compression in [
        Compression::Uncompressed,
        Compression::ZIP16,
        Compression::ZIP1,
        Compression::PIZ,
        Compression::RLE,
    ] {
        for half in [false, true] {
            for alpha in [false, true] {
                for tiled in [false, true] {
                    round_trip(compression, half, alpha, tiled);
                }
            }
        }
    }
}

#[test]
fn non_finite_and_negative_texels_are_clamped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.exr");
    write_latlong_exr(&path, 4, 2, |x, y| match (x, y) {
        (0, 0) => Vec3::new(f32::NAN, 1.0, 1.0),
        (1, 0) => Vec3::new(f32::INFINITY, f32::NEG_INFINITY, 1.0),
        (2, 1) => Vec3::new(-0.5, -0.25, 2.0),
        _ => Vec3::ONE,
    });
    let map = read_envmap(&path).unwrap();
    assert_eq!(
        (map.repairs.nan, map.repairs.infinite, map.repairs.negative),
        (1, 2, 2)
    );
    assert!(map
        .texels
        .iter()
        .all(|t| t.is_finite() && t.min_element() >= 0.0));
    assert_eq!(map.texel(0, 0), Vec3::new(0.0, 1.0, 1.0));
    assert_eq!(map.texel(2, 1), Vec3::new(0.0, 0.0, 2.0));
    assert_eq!(
        map.repairs.to_string(),
        "2 negative, 1 NaN and 2 infinite channel values clamped to 0"
    );
}

#[test]
fn cube_map_exr_is_refused_with_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cube.exr");
    let mut layer = Layer::new(
        (4, 24),
        LayerAttributes::default(),
        Encoding::UNCOMPRESSED,
        SpecificChannels::rgb(|_p: Vec2<usize>| (1.0f32, 1.0f32, 1.0f32)),
    );
    layer.attributes.environment_map = Some(exr::meta::attribute::EnvironmentMap::Cube);
    Image::from_layer(layer).write().to_file(&path).unwrap();
    assert_eq!(
        read_envmap(&path).unwrap_err().to_string(),
        format!(
            "{}: environment map is a cube map (header envmap = cube); fiv reads lat-long (equirectangular) maps only",
            path.display()
        )
    );
}

#[test]
fn exr_without_rgb_channels_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("luma.exr");
    let channels = AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new(
        "Y",
        FlatSamples::F32(vec![1.0; 8]),
    )]));
    Image::from_layer(Layer::new(
        (4, 2),
        LayerAttributes::default(),
        Encoding::UNCOMPRESSED,
        channels,
    ))
    .write()
    .to_file(&path)
    .unwrap();
    let e = read_envmap(&path).unwrap_err();
    assert!(matches!(e, ImportError::EnvMap { .. }));
    let text = e.to_string();
    assert!(
        text.starts_with(&format!(
            "{}: environment map has no R, G, B channels",
            path.display()
        )),
        "{text}"
    );
}

#[test]
fn corrupt_and_truncated_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let hdr = write(dir.path(), "junk.hdr", "this is not radiance");
    let e = read_envmap(&hdr).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!(
            "{}: environment map is not a readable Radiance HDR file",
            hdr.display()
        )),
        "{e}"
    );

    let full = std::fs::read(scenes().join("envmaps/KernerEnvLatLong.exr")).unwrap();
    let cut = dir.path().join("cut.exr");
    std::fs::write(&cut, &full[..full.len() / 3]).unwrap();
    let e = read_envmap(&cut).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: environment map ", cut.display())),
        "{e}"
    );

    let png = write(dir.path(), "sky.png", "x");
    assert_eq!(
        read_envmap(&png).unwrap_err().to_string(),
        format!(
            "{}: unsupported file type '.png' (expected an environment map: .hdr or .exr)",
            png.display()
        )
    );
}

/// The shipped Radiance map with `lines` added to its header after the signature.
fn hdr_with_header_lines(dir: &std::path::Path, lines: &str) -> std::path::PathBuf {
    let bytes = std::fs::read(scenes().join("envmaps/venice_sunset_1k.hdr")).unwrap();
    let after_signature = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    let mut out = bytes[..after_signature].to_vec();
    out.extend_from_slice(lines.as_bytes());
    out.extend_from_slice(&bytes[after_signature..]);
    let path = dir.join("exposed.hdr");
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn radiance_exposure_lines_are_divided_out() {
    // Radiance's pixels are radiance times EXPOSURE, the product of every EXPOSURE= line.
    let dir = tempfile::tempdir().unwrap();
    let plain = read_envmap(&scenes().join("envmaps/venice_sunset_1k.hdr")).unwrap();
    let exposed = read_envmap(&hdr_with_header_lines(
        dir.path(),
        "EXPOSURE=2\nEXPOSURE= 4.0\n",
    ))
    .unwrap();
    assert_eq!(plain.texels.len(), exposed.texels.len());
    for (a, b) in plain.texels.iter().zip(&exposed.texels) {
        assert_eq!(*a * 0.125, *b);
    }
    for bad in [
        "EXPOSURE=0\n",
        "EXPOSURE=-1\n",
        "EXPOSURE=nan\n",
        "EXPOSURE=x\n",
    ] {
        let e = read_envmap(&hdr_with_header_lines(dir.path(), bad))
            .unwrap_err()
            .to_string();
        let value = bad.trim().strip_prefix("EXPOSURE=").unwrap();
        assert!(
            e.contains(&format!(
                "header line 2: EXPOSURE={value}: expected a finite number > 0"
            )),
            "{e}"
        );
    }
}

#[test]
fn a_damaged_chunk_offset_table_is_an_error_not_black_rows() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.exr");
    let (w, h) = (8, 32);
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding {
            compression: Compression::Uncompressed,
            blocks: Blocks::ScanLines,
            line_order: LineOrder::Increasing,
        },
        SpecificChannels::rgb(|_: Vec2<usize>| (1.0f32, 1.0f32, 1.0f32)),
    );
    Image::from_layer(layer).write().to_file(&path).unwrap();
    assert_eq!(read_envmap(&path).unwrap().texels.len(), w * h);
    // Uncompressed scanlines: one chunk a row, so the table is 32 ascending u64 offsets, the
    // first pointing just past the table itself.
    let mut bytes = std::fs::read(&path).unwrap();
    let table = (0..bytes.len() - 8)
        .find(|&at| {
            u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) == (at + 8 * h) as u64
        })
        .expect("the offset table");
    let first = bytes[table..table + 8].to_vec();
    for row in 1..h {
        bytes[table + 8 * row..table + 8 * row + 8].copy_from_slice(&first);
    }
    std::fs::write(&path, &bytes).unwrap();
    let e = read_envmap(&path).unwrap_err().to_string();
    assert!(
        e.contains("map.exr") && e.contains("chunk offset table"),
        "{e}"
    );
}
