//! Byte layouts of baked payloads (little-endian). Decoding checks every length and value it
//! relies on, so a payload that passed the entry checksum but came from a buggy or hostile
//! writer is an error, not a panic.

use glam::Vec3;
use half::f16;

use super::grid::{storage_bytes, FivGrid, GridSpec};
use crate::env::{CubeMap, Fiv};
use crate::scene::{GridSize, RadialSpacing, Storage};

#[derive(Default)]
pub struct Writer(pub Vec<u8>);

impl Writer {
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn vec3(&mut self, v: Vec3) {
        v.to_array().into_iter().for_each(|c| self.f32(c));
    }
    pub fn fivs(&mut self, data: &[Fiv], storage: Storage) {
        self.u32(match storage {
            Storage::F32 => 0,
            Storage::F16 => 1,
        });
        self.u32(data.len() as u32);
        self.floats(data.iter().flat_map(|f| f.to_array()), storage);
    }
    /// RGB values at the storage precision, after a count.
    pub fn vec3s(&mut self, data: &[Vec3], storage: Storage) {
        self.u32(data.len() as u32);
        self.floats(data.iter().flat_map(|v| v.to_array()), storage);
    }
    fn floats(&mut self, values: impl Iterator<Item = f32>, storage: Storage) {
        for c in values {
            match storage {
                Storage::F32 => self.f32(c),
                Storage::F16 => self.0.extend_from_slice(&f16::from_f32(c).to_le_bytes()),
            }
        }
    }
    pub fn cube(&mut self, cube: &CubeMap) {
        self.u32(cube.n as u32);
        cube.texels.iter().for_each(|&t| self.vec3(t));
    }
}

pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Reader<'a> {
        Reader { bytes, at: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| {
                format!(
                    "payload truncated: needs {} bytes at offset {}, has {}",
                    n,
                    self.at,
                    self.bytes.len()
                )
            })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    pub fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub fn vec3(&mut self) -> Result<Vec3, String> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
    pub fn fivs(&mut self, expected_len: Option<usize>) -> Result<(Vec<Fiv>, Storage), String> {
        let storage = match self.u32()? {
            0 => Storage::F32,
            1 => Storage::F16,
            other => return Err(format!("unknown storage code {other}")),
        };
        let len = self.u32()? as usize;
        if expected_len.is_some_and(|e| e != len) {
            return Err(format!(
                "{len} FIVs where {} were expected",
                expected_len.unwrap_or(0)
            ));
        }
        let values = self.floats(len, 9, storage)?;
        let fivs = values
            .chunks_exact(9)
            .map(|c| Fiv::from_array(c.try_into().expect("9 values")))
            .collect();
        Ok((fivs, storage))
    }
    /// What [`Writer::vec3s`] wrote, `expected_len` values at `storage` precision.
    pub fn vec3s(&mut self, expected_len: usize, storage: Storage) -> Result<Vec<Vec3>, String> {
        let len = self.u32()? as usize;
        if len != expected_len {
            return Err(format!(
                "{len} RGB values where {expected_len} were expected"
            ));
        }
        let values = self.floats(len, 3, storage)?;
        Ok(values.chunks_exact(3).map(Vec3::from_slice).collect())
    }
    /// `len` records of `per` floats each at `storage` precision.
    fn floats(&mut self, len: usize, per: usize, storage: Storage) -> Result<Vec<f32>, String> {
        let width = storage_bytes(storage) as usize;
        let bytes = len
            .checked_mul(per * width)
            .ok_or_else(|| format!("{len} records overflow"))?;
        let raw = self.take(bytes)?;
        Ok(match storage {
            Storage::F32 => raw
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4")))
                .collect(),
            Storage::F16 => raw
                .chunks_exact(2)
                .map(|c| f16::from_le_bytes(c.try_into().expect("2")).to_f32())
                .collect(),
        })
    }
    fn at_end(&self) -> bool {
        self.at == self.bytes.len()
    }
    pub fn cube(&mut self) -> Result<CubeMap, String> {
        let n = self.u32()? as usize;
        if n == 0 || n > 4096 {
            return Err(format!("cube size {n} out of range"));
        }
        let texels = (0..6 * n * n)
            .map(|_| self.vec3())
            .collect::<Result<_, _>>()?;
        Ok(CubeMap { n, texels })
    }
    pub fn finish(self) -> Result<(), String> {
        if self.at == self.bytes.len() {
            Ok(())
        } else {
            Err(format!(
                "{} unexpected bytes after the payload",
                self.bytes.len() - self.at
            ))
        }
    }
}

fn spacing_code(s: RadialSpacing) -> u32 {
    match s {
        RadialSpacing::Linear => 0,
        RadialSpacing::Geometric => 1,
        RadialSpacing::InverseDistance => 2,
    }
}

pub fn encode_grid(grid: &FivGrid, storage: Storage) -> Vec<u8> {
    let mut w = Writer::default();
    let s = &grid.spec;
    [
        s.size.theta,
        s.size.phi,
        s.size.rho,
        spacing_code(s.spacing),
    ]
    .into_iter()
    .for_each(|v| w.u32(v));
    w.f32(s.rho_min_factor);
    w.f32(s.rho_max_factor);
    w.vec3(grid.center);
    w.f32(grid.radius);
    // Validity as a bit mask, 8 samples a byte.
    let mut bits = vec![0u8; grid.valid.len().div_ceil(8)];
    for (i, _) in grid.valid.iter().enumerate().filter(|(_, &v)| v) {
        bits[i / 8] |= 1 << (i % 8);
    }
    w.0.extend_from_slice(&bits);
    w.fivs(&grid.data, storage);
    // The blocked radiance, when baked, follows as a section of its own (entries without it
    // end here).
    if grid.spec.with_mass {
        w.vec3s(&grid.mass, storage);
    }
    w.0
}

pub fn decode_grid(bytes: &[u8]) -> Result<(FivGrid, Storage), String> {
    let mut r = Reader::new(bytes);
    let (theta, phi, rho) = (r.u32()?, r.u32()?, r.u32()?);
    let size = GridSize::parse(&format!("{theta}x{phi}x{rho}"))?;
    let spacing = match r.u32()? {
        0 => RadialSpacing::Linear,
        1 => RadialSpacing::Geometric,
        2 => RadialSpacing::InverseDistance,
        other => return Err(format!("unknown radial spacing code {other}")),
    };
    let mut spec = GridSpec {
        size,
        spacing,
        rho_min_factor: r.f32()?,
        rho_max_factor: r.f32()?,
        with_mass: false,
    };
    let center = r.vec3()?;
    let radius = r.f32()?;
    let n = spec.samples();
    let bits = r.take(n.div_ceil(8))?;
    let valid = (0..n).map(|i| bits[i / 8] & (1 << (i % 8)) != 0).collect();
    let (data, storage) = r.fivs(Some(n))?;
    spec.with_mass = !r.at_end();
    let mass = if spec.with_mass {
        r.vec3s(n, storage)?
    } else {
        Vec::new()
    };
    r.finish()?;
    Ok((
        FivGrid {
            spec,
            center,
            radius,
            data,
            valid,
            mass,
        },
        storage,
    ))
}

/// Largest error f16 storage adds to a set of FIVs, relative to their largest component.
pub fn f16_relative_error(data: &[Fiv]) -> f32 {
    let (mut worst, mut peak) = (0.0f32, 0.0f32);
    for f in data {
        for c in f.to_array() {
            peak = peak.max(c.abs());
            worst = worst.max((f16::from_f32(c).to_f32() - c).abs());
        }
    }
    if peak > 0.0 {
        worst / peak
    } else {
        0.0
    }
}
