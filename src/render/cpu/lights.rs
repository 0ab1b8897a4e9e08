//! The CPU twin of the GPU's shadow-map pass: each texel of a light's map holds the distance
//! from the map's near plane to the first shadow caster along the light, ray-cast at the texel
//! centre, which is where the GPU's rasterizer samples the same triangles.

use rayon::prelude::*;

use crate::raycast::RayScene;
use crate::shading::light_shadow::{ShadowFrame, ShadowMap, EMPTY_DEPTH};

/// `frame`'s shadow map over the casters of `geometry`.
pub fn shadow_map(geometry: &RayScene, frame: &ShadowFrame) -> ShadowMap {
    let n = frame.size as usize;
    let mut depth = vec![EMPTY_DEPTH; n * n];
    depth.par_chunks_mut(n).enumerate().for_each(|(j, row)| {
        for (i, d) in row.iter_mut().enumerate() {
            let origin = frame.texel_origin(i as u32, j as u32);
            if let Some(t) = geometry.caster_distance(origin, -frame.to_light) {
                *d = t;
            }
        }
    });
    ShadowMap::new(*frame, depth)
}
