//! The CPU twin of the GPU's shadow-map pass: each texel of a light's map holds the distance
//! from the map's near plane to the first shadow caster along the light and that caster's
//! instance, ray-cast at the texel centre, which is where the GPU's rasterizer samples the same
//! triangles; where that instance does not shadow itself, a second ray past it finds the
//! nearest other caster (the GPU's second pass).

use rayon::prelude::*;

use crate::raycast::RayScene;
use crate::shading::light_shadow::{ShadowFrame, ShadowMap, EMPTY_DEPTH, NO_OWNER};

/// `frame`'s shadow map over the casters of `geometry`.
pub fn shadow_map(geometry: &RayScene, frame: &ShadowFrame) -> ShadowMap {
    let n = frame.size as usize;
    let texels = |f: &(dyn Fn(usize, usize) -> (f32, u32) + Sync)| -> Vec<(f32, u32)> {
        let mut out = vec![(EMPTY_DEPTH, NO_OWNER); n * n];
        out.par_chunks_mut(n).enumerate().for_each(|(j, row)| {
            for (i, t) in row.iter_mut().enumerate() {
                *t = f(i, j);
            }
        });
        out
    };
    let cast = |i: usize, j: usize, except: Option<usize>| {
        let origin = frame.texel_origin(i as u32, j as u32);
        geometry
            .caster_hit(origin, -frame.to_light, except)
            .map_or((EMPTY_DEPTH, NO_OWNER), |(t, k)| (t, k as u32))
    };
    let nearest = texels(&|i, j| cast(i, j, None));
    let skips_itself = |o: u32| o != NO_OWNER && !geometry.instances[o as usize].self_shadows;
    let past_owner = nearest.iter().any(|&(_, o)| skips_itself(o)).then(|| {
        texels(&|i, j| match nearest[j * n + i] {
            (_, o) if skips_itself(o) => cast(i, j, Some(o as usize)),
            first => first,
        })
        .into_iter()
        .map(|(t, _)| t)
        .collect()
    });
    let (depth, owner) = nearest.into_iter().unzip();
    ShadowMap::new(*frame, depth, owner, past_owner)
}
