//! USD attributes as fiv needs them: `int[]` arrays, and primvars (normals, colours, UVs) by
//! their interpolation, indexed or not.

use glam::Vec3;
use openusd::sdf;
use openusd::usd::Prim;

use super::Reader;
use crate::import::ImportError;

impl Reader<'_> {
    /// An `int[]` attribute (the crate decodes arrays of ints to `sdf::Value` only).
    pub(super) fn int_array(
        &self,
        prim: &Prim,
        name: &str,
    ) -> Result<Option<Vec<i32>>, ImportError> {
        let value: Option<sdf::Value> =
            prim.attribute(name).get().map_err(|e| self.fail(prim, e))?;
        Ok(match value {
            None => None,
            Some(sdf::Value::IntVec(v)) => Some(v),
            Some(sdf::Value::Int64Vec(v)) => Some(
                v.into_iter()
                    .map(|x| x.clamp(i32::MIN as i64, i32::MAX as i64) as i32)
                    .collect(),
            ),
            Some(sdf::Value::UintVec(v)) => Some(
                v.into_iter()
                    .map(|x| x.min(i32::MAX as u32) as i32)
                    .collect(),
            ),
            Some(other) => {
                let kind: &'static str = (&other).into();
                return Err(self.fail(prim, format!("{name} is {kind}, expected int[]")));
            }
        })
    }

    /// The mesh's normals by their interpolation: `primvars:normals` (with its indices) over
    /// `normals`, as USD specifies.
    pub(super) fn normals(
        &self,
        prim: &Prim,
        points: usize,
        counts: &[i32],
        corners: usize,
    ) -> Result<Primvar<Vec3>, ImportError> {
        let to_vec3 = |v: &openusd::gf::Vec3f| Vec3::new(v.x, v.y, v.z);
        let primvar = self.primvar(prim, "primvars:normals", to_vec3, points, counts, corners)?;
        if !matches!(primvar, Primvar::None) {
            return Ok(primvar);
        }
        let plain = prim.attribute("normals");
        match plain
            .get::<Vec<openusd::gf::Vec3f>>()
            .map_err(|e| self.fail(prim, e))?
        {
            Some(v) => self.interpolate(
                prim,
                "normals",
                &plain,
                v.iter().map(to_vec3).collect(),
                points,
                counts,
                corners,
            ),
            None => Ok(Primvar::None),
        }
    }

    /// Primvar `name` (an array of `T` read as `V`) with its `:indices`, by its interpolation.
    pub(super) fn primvar<T, V>(
        &self,
        prim: &Prim,
        name: &str,
        convert: impl Fn(&T) -> V,
        points: usize,
        counts: &[i32],
        corners: usize,
    ) -> Result<Primvar<V>, ImportError>
    where
        Vec<T>: TryFrom<sdf::Value>,
        <Vec<T> as TryFrom<sdf::Value>>::Error: std::error::Error + Send + Sync + 'static,
    {
        let attr = prim.attribute(name);
        let values: Vec<T> = match attr.get::<Vec<T>>() {
            Ok(Some(v)) => v,
            _ => return Ok(Primvar::None),
        };
        let values: Vec<V> = match self.int_array(prim, &format!("{name}:indices"))? {
            Some(idx) => idx
                .iter()
                .map(|&i| {
                    values.get(i as usize).map(&convert).ok_or_else(|| {
                        self.fail(
                            prim,
                            format!(
                                "{name}:indices holds {i}, beyond the {} values",
                                values.len()
                            ),
                        )
                    })
                })
                .collect::<Result<_, _>>()?,
            None => values.iter().map(convert).collect(),
        };
        self.interpolate(prim, name, &attr, values, points, counts, corners)
    }

    /// `values` of attribute `name` laid out by its `interpolation` metadata (inferred from the
    /// count where unauthored, as readers commonly do).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn interpolate<V>(
        &self,
        prim: &Prim,
        name: &str,
        attr: &openusd::usd::Attribute,
        values: Vec<V>,
        points: usize,
        counts: &[i32],
        corners: usize,
    ) -> Result<Primvar<V>, ImportError> {
        let interpolation: Option<openusd::tf::Token> =
            attr.get_metadata("interpolation").unwrap_or(None);
        let interpolation = interpolation.as_ref().map(|t| t.as_str().to_string());
        let n = values.len();
        let kind = match interpolation.as_deref() {
            Some("vertex" | "varying") => "vertex",
            Some("faceVarying") => "faceVarying",
            Some("uniform") => "uniform",
            Some("constant") => "constant",
            // Unauthored: infer from the count, as readers commonly do.
            _ if n == points => "vertex",
            _ if n == corners => "faceVarying",
            _ if n == counts.len() => "uniform",
            _ => "unknown",
        };
        let expected = match kind {
            "vertex" => points,
            "faceVarying" => corners,
            "uniform" => counts.len(),
            "constant" => 1,
            _ => usize::MAX,
        };
        if n != expected {
            return Err(self.fail(
                prim,
                format!(
                    "{name}: {} values do not fit interpolation {} ({} points, {} faces, {corners} face-vertices)",
                    n,
                    interpolation.as_deref().unwrap_or("(unauthored)"),
                    points,
                    counts.len()
                ),
            ));
        }
        Ok(match kind {
            "vertex" => Primvar::PerPoint(values),
            "faceVarying" => Primvar::PerCorner(values),
            _ => {
                let mut face_of = Vec::with_capacity(corners);
                for (f, &c) in counts.iter().enumerate() {
                    let f = if kind == "constant" { 0 } else { f as u32 };
                    face_of.extend(std::iter::repeat_n(f, c as usize));
                }
                Primvar::PerFace(values, face_of)
            }
        })
    }
}

/// A primvar's values by interpolation.
pub(super) enum Primvar<V> {
    None,
    PerPoint(Vec<V>),
    PerCorner(Vec<V>),
    /// Per face (or one for all), with the face (or 0) of every corner.
    PerFace(Vec<V>, Vec<u32>),
}

impl<V: Copy> Primvar<V> {
    pub(super) fn at(&self, i: u32) -> Option<V> {
        match self {
            Primvar::None => None,
            Primvar::PerPoint(v) | Primvar::PerCorner(v) | Primvar::PerFace(v, _) => {
                v.get(i as usize).copied()
            }
        }
    }

    /// The value index of face-vertex `corner`, which is point `point`.
    pub(super) fn index(&self, corner: usize, point: u32) -> u32 {
        match self {
            Primvar::None => 0,
            Primvar::PerPoint(_) => point,
            Primvar::PerCorner(_) => corner as u32,
            Primvar::PerFace(_, face_of) => face_of[corner],
        }
    }
}
