//! Approximations of library functions that the per-pixel loops call once per occluder, with
//! their error bounds (tested). Written by hand: what they replace is a libm call each, and the
//! crates that offer fast versions trade far more accuracy than a grid index or a clipped cap
//! can spare.

use glam::Vec3A;

/// Cephes' `atanf` polynomial in `z = t²`, highest power first: [`atan2v`]'s, and the
/// shaders' `fiv_atan2` (generated from this, `render::gpu::constants`).
pub const ATAN_POLYNOMIAL: [f32; 4] = [0.080_537_446, -0.138_776_86, 0.199_777_1, -0.333_329_5];

/// `atan2(y, x)` in `[−π, π]` in each of three lanes, `0` at the origin: Cephes' `atanf` (range
/// reduction at `tan(π/8)`, a polynomial of degree 9), 2e-8 relative to the angle before `f32`
/// rounding, so within a few ulp of the library's `atan2f`. A grid lookup needs two, a clipped
/// cap two more and an intersection of two caps three, per occluder (or pair) and pixel: the
/// library's is one scalar call each, several times the cost of these multiply-adds, which run
/// on three lanes at once.
pub fn atan2v(y: Vec3A, x: Vec3A) -> Vec3A {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI, SQRT_2};
    let (ax, ay) = (x.abs(), y.abs());
    let (big, small) = (ax.max(ay), ax.min(ay));
    let origin = big.cmpeq(Vec3A::ZERO);
    let t = small / Vec3A::select(origin, Vec3A::ONE, big);
    let reduced = t.cmpgt(Vec3A::splat(SQRT_2 - 1.0));
    let t = Vec3A::select(reduced, (small - big) / (small + big), t);
    let base = Vec3A::select(reduced, Vec3A::splat(FRAC_PI_4), Vec3A::ZERO);
    let z = t * t;
    let [c0, c1, c2, c3] = ATAN_POLYNOMIAL;
    // Not `mul_add`: without FMA in the target that is a library call.
    let poly = (((c0 * z + c1) * z + c2) * z + c3) * z;
    let a = base + (poly * t + t);
    let a = Vec3A::select(ay.cmpgt(ax), FRAC_PI_2 - a, a);
    let a = Vec3A::select(x.cmplt(Vec3A::ZERO), PI - a, a);
    let a = Vec3A::select(y.cmplt(Vec3A::ZERO), -a, a);
    Vec3A::select(origin, Vec3A::ZERO, a)
}

/// [`atan2v`] of one pair.
pub fn atan2(y: f32, x: f32) -> f32 {
    atan2v(Vec3A::splat(y), Vec3A::splat(x)).x
}

/// `acos x` in each lane, `x` clamped to `[−1, 1]`, from [`atan2v`]: within 4e-7 rad.
pub fn acosv(x: Vec3A) -> Vec3A {
    let x = x.clamp(Vec3A::NEG_ONE, Vec3A::ONE);
    atan2v(((1.0 - x) * (1.0 + x)).sqrt(), x)
}

/// [`acosv`] of one value.
pub fn acos(x: f32) -> f32 {
    acosv(Vec3A::splat(x)).x
}

/// `x.floor()`, exactly, for `|x| < 2³¹` (texel coordinates; larger or non-finite values
/// must be clamped first). The baseline x86-64 target has no rounding instruction (SSE4.1), so
/// `f32::floor` is a library call there, and this takes the integer conversion instead; the
/// shadow filter takes two a tap. Where the target has one (the x86-64-v2 build of
/// `.cargo/config.toml`, or any other architecture) it is `f32::floor`, one instruction: the
/// same value on that range (but for the sign of a zero), so every caller's result is the same.
pub fn floor(x: f32) -> f32 {
    #[cfg(all(
        any(target_arch = "x86", target_arch = "x86_64"),
        not(target_feature = "sse4.1")
    ))]
    {
        let t = x as i32 as f32;
        if t > x {
            t - 1.0
        } else {
            t
        }
    }
    #[cfg(not(all(
        any(target_arch = "x86", target_arch = "x86_64"),
        not(target_feature = "sse4.1")
    )))]
    {
        x.floor()
    }
}

/// [`floor`] for `f64`, exactly, for `|x| < 2⁶³`.
pub fn floor_f64(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The integer part of `x ≥ 0` as an index (`x as u32`: saturating, NaN to 0). On the baseline
/// x86-64 target a conversion between `f32` and `u64`/`usize` takes several instructions and a
/// branch each way, one between `f32` and `u32` one or two: a grid lookup, a cube-map read and
/// the shadow pyramid's blocks convert at every pixel, and their indices are far below 2³².
pub fn index_part(x: f32) -> u32 {
    x as u32
}

/// `⌈log₂ x⌉` for `x ≥ 1`, exactly, from the bits of `x` (no `log2f` call; the shadow filter
/// needs one a pixel). Non-finite or smaller values give what their bits say, at least 0.
pub fn ceil_log2(x: f32) -> u32 {
    let bits = x.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32 - 127;
    let power_of_two = bits & 0x7f_ffff == 0;
    (exponent + i32::from(!power_of_two)).max(0) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_is_within_its_bound_everywhere() {
        let (mut worst, mut worst_relative) = (0.0f64, 0.0f64);
        for k in 0..200_000 {
            let a = -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / 200_000.0;
            for r in [1e-3, 1.0, 7.5e3] {
                let (y, x) = ((r * a.sin()) as f32, (r * a.cos()) as f32);
                let exact = (y as f64).atan2(x as f64);
                let mut d = (atan2(y, x) as f64 - exact).abs();
                d = d.min(std::f64::consts::TAU - d); // ±π are the same angle
                worst = worst.max(d);
                // Near 0, relative to the angle (what a small cap needs; near ±π and ±π/2 the
                // result is a multiple of π in f32, as the library's is).
                if exact.abs() < 0.5 && exact != 0.0 {
                    worst_relative = worst_relative.max(d / exact.abs());
                }
            }
        }
        assert!(worst < 5e-7, "worst {worst:e} rad");
        assert!(worst_relative < 3e-7, "worst relative {worst_relative:e}");
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert_eq!(atan2(-0.0, -0.0), 0.0);
        assert_eq!(atan2(0.0, -1.0), std::f32::consts::PI);
        assert_eq!(atan2(1.0, 0.0), std::f32::consts::FRAC_PI_2);
    }

    #[test]
    fn acos_is_within_its_bound_everywhere() {
        let worst = (0..=200_000)
            .map(|k| {
                let x = -1.0 + 2.0 * k as f32 / 200_000.0;
                (acos(x) as f64 - (x as f64).acos()).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 4e-7, "worst {worst:e} rad");
        assert_eq!(acos(2.0), 0.0);
    }

    #[test]
    fn index_part_is_the_integer_part() {
        for x in [0.0f32, 0.25, 1.0, 1.999_999_9, 63.5, 8_388_607.5, 4.0e9] {
            assert_eq!(index_part(x) as f32, x.trunc(), "{x}");
            assert_eq!(index_part(x) as usize, x as usize, "{x}");
        }
        // Saturating as `as` is: what a clamp after it expects.
        assert_eq!(index_part(1.0e20), u32::MAX);
        assert_eq!(index_part(f32::NAN), 0);
        assert_eq!(index_part(-3.5), 0);
    }

    #[test]
    fn floor_is_exact() {
        for x in [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999_8,
            -2.999_999_8,
            8_388_607.5,
            -8_388_607.5,
            1.0e9,
            -1.0e9,
            1.0e-30,
            -1.0e-30,
        ] {
            assert_eq!(floor(x), x.floor(), "{x}");
            assert_eq!(floor_f64(x as f64 + 0.25), (x as f64 + 0.25).floor(), "{x}");
        }
    }

    #[test]
    fn lanes_are_independent() {
        let (y, x) = (Vec3A::new(0.0, -2.0, 1e-3), Vec3A::new(-1.0, 0.5, 3.0));
        let v = atan2v(y, x);
        for k in 0..3 {
            assert_eq!(v[k], atan2(y[k], x[k]), "lane {k}");
        }
        let c = Vec3A::new(-1.0, 0.3, 0.999_999);
        let v = acosv(c);
        for k in 0..3 {
            assert_eq!(v[k], acos(c[k]), "lane {k}");
        }
    }

    #[test]
    fn ceil_log2_is_exact() {
        for x in [
            1.0f32,
            1.000_000_1,
            1.5,
            2.0,
            2.000_000_2,
            3.0,
            4.0,
            1023.9,
            1024.0,
            1024.1,
            3.0e7,
        ] {
            assert_eq!(ceil_log2(x), x.log2().ceil() as u32, "{x}");
        }
    }
}
