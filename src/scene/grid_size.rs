//! `fiv.grid`: an occluder grid's size (θ×φ×ρ, as the thesis's presets name them), or an error
//! target that leaves the size to the asset pipeline.

use serde::{Deserialize, Deserializer, Serialize};

/// Samples of an occluder grid in azimuth θ, polar angle φ and radius ρ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GridSize {
    pub theta: u32,
    pub phi: u32,
    pub rho: u32,
}

impl GridSize {
    pub const DEFAULT: GridSize = GridSize {
        theta: 64,
        phi: 33,
        rho: 30,
    };
    /// The thesis's presets.
    pub const PRESETS: [GridSize; 5] = [
        GridSize {
            theta: 32,
            phi: 17,
            rho: 15,
        },
        GridSize {
            theta: 64,
            phi: 33,
            rho: 15,
        },
        GridSize {
            theta: 64,
            phi: 33,
            rho: 30,
        },
        GridSize {
            theta: 128,
            phi: 65,
            rho: 30,
        },
        GridSize {
            theta: 256,
            phi: 129,
            rho: 30,
        },
    ];

    /// Bounds on a grid: 16 times the samples of the largest preset (570 MB at f32), so a typo
    /// is an error, not minutes of baking or an aborted allocation.
    pub const MAX_SAMPLES: u64 = 16 * 256 * 129 * 30;
    pub const MAX_THETA: u32 = 1024;
    pub const MAX_RHO: u32 = 256;

    /// Parses `"θxφxρ"`; φ must be θ/2 + 1 (both poles sampled, equal angular steps).
    pub fn parse(s: &str) -> Result<GridSize, String> {
        let parts: Vec<&str> = s.split(['x', 'X', '×']).collect();
        let bad = || format!("expected a grid size \"θxφxρ\" such as \"64x33x30\", found \"{s}\"");
        let [t, p, r] = parts.as_slice() else {
            return Err(bad());
        };
        let num = |x: &str| x.trim().parse::<u32>().map_err(|_| bad());
        let g = GridSize {
            theta: num(t)?,
            phi: num(p)?,
            rho: num(r)?,
        };
        if g.theta < 4 || !g.theta.is_multiple_of(2) {
            return Err(format!(
                "grid θ must be even and at least 4, found {}",
                g.theta
            ));
        }
        if g.phi != g.theta / 2 + 1 {
            return Err(format!(
                "grid φ must be θ/2 + 1 = {} (poles included), found {}",
                g.theta / 2 + 1,
                g.phi
            ));
        }
        if g.rho < 2 {
            return Err(format!("grid ρ needs at least 2 shells, found {}", g.rho));
        }
        if g.theta > Self::MAX_THETA || g.rho > Self::MAX_RHO || g.samples() > Self::MAX_SAMPLES {
            return Err(format!(
                "grid {s} has {} samples ({:.1} GB at f32); expected θ ≤ {}, ρ ≤ {} and at most \
                 {} samples (16 times the largest preset, 256x129x30)",
                g.samples(),
                (g.samples() * 36) as f64 / 1e9,
                Self::MAX_THETA,
                Self::MAX_RHO,
                Self::MAX_SAMPLES
            ));
        }
        Ok(g)
    }

    pub fn samples(&self) -> u64 {
        self.theta as u64 * self.phi as u64 * self.rho as u64
    }
}

impl Serialize for GridSize {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl std::fmt::Display for GridSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}x{}", self.theta, self.phi, self.rho)
    }
}

/// `fiv.grid`: a fixed size or an error target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GridChoice {
    Fixed(GridSize),
    Auto { max_nrmse: f32 },
}

impl GridChoice {
    /// The fixed size, if it is one.
    pub fn fixed(&self) -> Option<GridSize> {
        match self {
            GridChoice::Fixed(g) => Some(*g),
            GridChoice::Auto { .. } => None,
        }
    }
}

impl std::fmt::Display for GridChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GridChoice::Fixed(g) => write!(f, "{g}"),
            GridChoice::Auto { max_nrmse } => write!(f, "Auto(max_nrmse: {max_nrmse})"),
        }
    }
}

impl Serialize for GridChoice {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            GridChoice::Fixed(g) => g.serialize(s),
            GridChoice::Auto { max_nrmse } => {
                use serde::ser::SerializeStructVariant;
                let mut v = s.serialize_struct_variant("GridChoice", 1, "Auto", 1)?;
                v.serialize_field("max_nrmse", max_nrmse)?;
                v.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for GridChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<GridChoice, D::Error> {
        struct Choice;
        const EXPECTED: &str = "a grid size such as \"64x33x30\" or Auto(max_nrmse: 0.01)";
        fn target<E: serde::de::Error>(v: f64) -> Result<GridChoice, E> {
            if v.is_finite() && v > 0.0 {
                Ok(GridChoice::Auto {
                    max_nrmse: v as f32,
                })
            } else {
                Err(E::custom(format!(
                    "Auto's max_nrmse must be positive, found {v}"
                )))
            }
        }
        impl<'de> serde::de::Visitor<'de> for Choice {
            type Value = GridChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<GridChoice, E> {
                GridSize::parse(v).map(GridChoice::Fixed).map_err(E::custom)
            }
            // RON reads `Auto(max_nrmse: X)` as a named struct when the type is not known.
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<GridChoice, A::Error> {
                let mut value = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key != "max_nrmse" {
                        return Err(serde::de::Error::custom(format!(
                            "unknown field `{key}` of Auto, expected `max_nrmse`"
                        )));
                    }
                    value = Some(map.next_value::<f64>()?);
                }
                match value {
                    Some(v) => target(v),
                    None => Err(serde::de::Error::custom("Auto needs `max_nrmse`")),
                }
            }
            fn visit_enum<A: serde::de::EnumAccess<'de>>(
                self,
                data: A,
            ) -> Result<GridChoice, A::Error> {
                use serde::de::VariantAccess;
                let (name, variant): (String, _) = data.variant()?;
                if name != "Auto" {
                    return Err(serde::de::Error::custom(format!(
                        "expected {EXPECTED}, found {name}"
                    )));
                }
                variant.struct_variant(&["max_nrmse"], self)
            }
        }
        d.deserialize_any(Choice)
    }
}
