//! The specular power `x^α`: one deterministic implementation, used by the
//! scalar and the 4-lane model alike (so they agree bit for bit), instead of
//! the platform's `powf`.
//!
//! `x^α = 2^(α·log2 x)`, evaluated in `f64` with range reduction on the
//! exponent bits and short polynomials (Estrin's scheme, for a short
//! dependency chain), branch-free and generic over [`Wide`] so that one lane
//! (`f64`) and four ([`F64x4`], which the compiler keeps in SSE2 registers)
//! run the same operations; the result is rounded to `f32` once, at the end.
//! Only IEEE `+ − × ÷`, bit operations and exact conversions are used, so the
//! result is the same on every platform, for every lane and every run.
//!
//! The model calls [`pow_in_lobe_wide`]: the same evaluation without the
//! clamps that only matter outside the lobe's domain `(zero_below(α), 1]`
//! (where the model discards the lanes), so bit for bit the full-domain
//! `pow` there; the tests check both.
//!
//! # Accuracy
//!
//! The `f64` evaluation is good to about 1e-10 relative over the model's
//! domain (`x ∈ (0, 1]`, `α ∈ [0, 1e4]`, `|α·log2 x| ≤ 150`), far below `f32`
//! resolution, so the result is `x^α` correctly rounded to `f32` except in
//! rare near-ties: the relative error against `f64::powf` is at most 6.5e-8
//! (half an `f32` ulp is up to 2^-24 = 5.96e-8; measured worst 5.97e-8)
//! wherever the result is at least `1e-30`; the test
//! `pow_is_within_its_documented_bound` pins it. Results below `2^-150`
//! (which round to zero in `f32`) are 0.
//!
//! Why not `f32` arithmetic: `α·log2 x` reaches magnitude ~100 where the
//! result is still ≥ 1e-30, and one `f32` rounding of it there is worth
//! `100·ln 2·2^-24 ≈ 4e-6` relative in the result; the negative test shows
//! such a pow failing the bound (measured 6.2e-6).

use core::f64::consts::{LN_2, LOG2_E};
use core::ops::{Add, Div, Mul, Sub};

use glam::Vec4;

/// `f64` lanes for `pow_wide`: `f64` itself, or [`F64x4`].
pub(crate) trait Wide:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// The raw bits, one `u64` per lane.
    type Bits: Copy;
    /// `v` in every lane.
    fn splat(v: f64) -> Self;
    /// The IEEE bits of each lane.
    fn to_bits(self) -> Self::Bits;
    /// Each lane from its IEEE bits.
    fn from_bits(bits: Self::Bits) -> Self;
    /// `f` applied to each lane's bits (integer operations only).
    fn map_bits(bits: Self::Bits, f: impl Fn(u64) -> u64) -> Self::Bits;
    /// `f` applied to each lane's bits, giving an `f64` (table look-ups).
    fn look_up(bits: Self::Bits, f: impl Fn(u64) -> f64) -> Self;
    /// `if self < bound { self } else { bound }` per lane.
    fn min(self, bound: f64) -> Self;
    /// `if self > bound { self } else { bound }` per lane (so NaN gives `bound`).
    fn max(self, bound: f64) -> Self;
    /// `if self > bound { if_true } else { if_false }` per lane.
    fn select_gt(self, bound: f64, if_true: Self, if_false: Self) -> Self;
    /// `if self >= bound { if_true } else { if_false }` per lane (false for NaN).
    fn select_ge(self, bound: f64, if_true: Self, if_false: Self) -> Self;
}

impl Wide for f64 {
    type Bits = u64;
    #[inline]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline]
    fn to_bits(self) -> u64 {
        f64::to_bits(self)
    }
    #[inline]
    fn from_bits(bits: u64) -> Self {
        f64::from_bits(bits)
    }
    #[inline]
    fn map_bits(bits: u64, f: impl Fn(u64) -> u64) -> u64 {
        f(bits)
    }
    #[inline]
    fn look_up(bits: u64, f: impl Fn(u64) -> f64) -> Self {
        f(bits)
    }
    #[inline]
    fn min(self, bound: f64) -> Self {
        if self < bound { self } else { bound }
    }
    #[inline]
    fn max(self, bound: f64) -> Self {
        if self > bound { self } else { bound }
    }
    #[inline]
    fn select_gt(self, bound: f64, if_true: Self, if_false: Self) -> Self {
        if self > bound { if_true } else { if_false }
    }
    #[inline]
    fn select_ge(self, bound: f64, if_true: Self, if_false: Self) -> Self {
        if self >= bound { if_true } else { if_false }
    }
}

/// Four `f64` lanes, each operation applied lane by lane exactly as on one
/// `f64` (plain arrays, which the compiler turns into SSE2 `pd` operations).
///
/// Every operation is written out lane by lane (no `array::map` or closure
/// arguments: those did not always inline, and a call per operation costs
/// more than the arithmetic), and the selections compare and pick without a
/// branch, so the whole `pow_wide` stays straight-line code.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F64x4(pub(crate) [f64; 4]);

/// `[f(0), f(1), f(2), f(3)]`, spelled out so that it always inlines.
macro_rules! lanes {
    (|$i:ident| $body:expr) => {{
        [
            {
                let $i = 0;
                $body
            },
            {
                let $i = 1;
                $body
            },
            {
                let $i = 2;
                $body
            },
            {
                let $i = 3;
                $body
            },
        ]
    }};
}

impl F64x4 {
    /// The four `f32` lanes of `v`, widened exactly.
    #[inline(always)]
    pub(crate) fn from_vec4(v: Vec4) -> Self {
        let a = v.to_array();
        Self(lanes!(|i| f64::from(a[i])))
    }

    /// Each lane rounded to the nearest `f32`.
    #[inline(always)]
    pub(crate) fn to_vec4(self) -> Vec4 {
        let a = self.0;
        Vec4::from_array(lanes!(|i| a[i] as f32))
    }
}

macro_rules! f64x4_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F64x4 {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let (a, b) = (self.0, other.0);
                Self(lanes!(|i| a[i] $op b[i]))
            }
        }
    };
}
f64x4_op!(Add, add, +);
f64x4_op!(Sub, sub, -);
f64x4_op!(Mul, mul, *);
f64x4_op!(Div, div, /);

/// `if take { if_true } else { if_false }` on the bits, without a branch.
#[inline(always)]
fn pick(take: bool, if_true: f64, if_false: f64) -> f64 {
    let mask = u64::from(take).wrapping_neg();
    f64::from_bits((if_true.to_bits() & mask) | (if_false.to_bits() & !mask))
}

impl Wide for F64x4 {
    type Bits = [u64; 4];
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; 4])
    }
    #[inline(always)]
    fn to_bits(self) -> [u64; 4] {
        let a = self.0;
        lanes!(|i| a[i].to_bits())
    }
    #[inline(always)]
    fn from_bits(bits: [u64; 4]) -> Self {
        Self(lanes!(|i| f64::from_bits(bits[i])))
    }
    #[inline(always)]
    fn map_bits(bits: [u64; 4], f: impl Fn(u64) -> u64) -> [u64; 4] {
        lanes!(|i| f(bits[i]))
    }
    #[inline(always)]
    fn look_up(bits: [u64; 4], f: impl Fn(u64) -> f64) -> Self {
        Self(lanes!(|i| f(bits[i])))
    }
    #[inline(always)]
    fn min(self, bound: f64) -> Self {
        let a = self.0;
        Self(lanes!(|i| pick(a[i] < bound, a[i], bound)))
    }
    #[inline(always)]
    fn max(self, bound: f64) -> Self {
        let a = self.0;
        Self(lanes!(|i| pick(a[i] > bound, a[i], bound)))
    }
    #[inline(always)]
    fn select_gt(self, bound: f64, if_true: Self, if_false: Self) -> Self {
        let (a, t, f) = (self.0, if_true.0, if_false.0);
        Self(lanes!(|i| pick(a[i] > bound, t[i], f[i])))
    }
    #[inline(always)]
    fn select_ge(self, bound: f64, if_true: Self, if_false: Self) -> Self {
        let (a, t, f) = (self.0, if_true.0, if_false.0);
        Self(lanes!(|i| pick(a[i] >= bound, t[i], f[i])))
    }
}

/// The bits of √½: `x`'s bits minus these split `x = z·2^k` with
/// `z ∈ [√½, √2)`, and their top four mantissa bits pick a sub-interval.
const SQRT_HALF_BITS: u64 = 0x3fe6_a09e_667f_3bcd;

/// Per sub-interval `i` of `z ∈ [√½, √2)` (16 of equal width in the bits):
/// `(1/c, −log2(1/c))` for `c` its midpoint (`c = 1` for the one that
/// contains 1, so that `x` near 1 loses nothing), `−log2` correctly rounded
/// (generated with 200-bit arithmetic; `log2_table_is_consistent` checks it).
/// Then `|z/c − 1| ≤ 0.04`.
#[rustfmt::skip]
const LOG2_TABLE: [(f64, f64); 16] = [
    (f64::from_bits(0x3ff62362d2d996ff), f64::from_bits(0xbfddfb603190cde8)),
    (f64::from_bits(0x3ff5387df431f3ff), f64::from_bits(0xbfda12d0deeafbec)),
    (f64::from_bits(0x3ff4604b51df14ee), f64::from_bits(0xbfd652e534bd83a3)),
    (f64::from_bits(0x3ff398a55b4e7c87), f64::from_bits(0xbfd2b870f604dab0)),
    (f64::from_bits(0x3ff2dfb788c82650), f64::from_bits(0xbfce8146e8c4ac84)),
    (f64::from_bits(0x3ff233eff3c6537b), f64::from_bits(0xbfc7d1f499250d13)),
    (f64::from_bits(0x3ff193f3e6ed96e0), f64::from_bits(0xbfc15e6ce8b02ef4)),
    (f64::from_bits(0x3ff0fe96b526099a), f64::from_bits(0xbfb6454c86554991)),
    (f64::from_bits(0x3ff072d254b2fde0), f64::from_bits(0xbfa46bf16e89719e)),
    (f64::from_bits(0x3ff0000000000000), f64::from_bits(0x0000000000000000)),
    (f64::from_bits(0x3fede4c262921dcf), f64::from_bits(0x3fb925f95d6cce18)),
    (f64::from_bits(0x3fec3e982b34b14f), f64::from_bits(0x3fc70d90928df58a)),
    (f64::from_bits(0x3feac49267376f56), f64::from_bits(0x3fd07c078ab86c96)),
    (f64::from_bits(0x3fe9701cc0584fc5), f64::from_bits(0x3fd53094acc22e98)),
    (f64::from_bits(0x3fe83be1c47c479d), f64::from_bits(0x3fd9aab683cf7f93)),
    (f64::from_bits(0x3fe72382d6da170f), f64::from_bits(0x3fddefd4d524980b)),
];

/// `bits(2^(j/32)) − (j << 47)`, j = 0..32 (200-bit arithmetic, correctly
/// rounded; `exp2_table_is_consistent` checks it): adding `m << 47` for an
/// integer `m` with `m mod 32 = j` gives the bits of `2^(m/32)`.
#[rustfmt::skip]
const EXP2_TABLE: [u64; 32] = [
    0x3ff0000000000000,
    0x3fefd9b0d3158574,
    0x3fefb5586cf9890f,
    0x3fef9301d0125b51,
    0x3fef72b83c7d517b,
    0x3fef54873168b9aa,
    0x3fef387a6e756238,
    0x3fef1e9df51fdee1,
    0x3fef06fe0a31b715,
    0x3feef1a7373aa9cb,
    0x3feedea64c123422,
    0x3feece086061892d,
    0x3feebfdad5362a27,
    0x3feeb42b569d4f82,
    0x3feeab07dd485429,
    0x3feea47eb03a5585,
    0x3feea09e667f3bcd,
    0x3fee9f75e8ec5f74,
    0x3feea11473eb0187,
    0x3feea589994cce13,
    0x3feeace5422aa0db,
    0x3feeb737b0cdc5e5,
    0x3feec49182a3f090,
    0x3feed503b23e255d,
    0x3feee89f995ad3ad,
    0x3feeff76f2fb5e47,
    0x3fef199bdd85529c,
    0x3fef3720dcef9069,
    0x3fef5818dcfba487,
    0x3fef7c97337b9b5f,
    0x3fefa4afa2a490da,
    0x3fefd0765b6e4540,
];

/// 1.5·2^52/32: adding and subtracting it rounds an f64 of magnitude < 2^46
/// to the nearest multiple of 1/32 (ties to even) in the default rounding
/// mode, and leaves 32 times that in the low bits of the sum.
const SHIFT: f64 = 211_106_232_532_992.0;

/// `x^alpha` for `x` in (0, 1] and finite `alpha ≥ 0` (the specular lobe).
///
/// `pow(x, 0) = 1` (also for `x = 0`), `pow(1, α) = 1`, and the result lies
/// in [0, 1]. Outside that domain it is still deterministic and never NaN:
/// the sign of `x` is ignored, `x = 0` gives 0 for `α ≥ 0.15` (a tiny
/// positive value for smaller α; the model never passes 0), and results
/// beyond `2^128` are `+inf` (so are those for an infinite or NaN `x` with
/// `α > 0`).
///
/// The model itself calls [`pow_in_lobe_wide`], which equals this on the
/// lobe's domain; this full-domain form is the reference the tests hold it
/// to.
#[cfg(test)]
#[inline]
pub(crate) fn pow(x: f32, alpha: f32) -> f32 {
    pow_wide(f64::from(x), f64::from(alpha)) as f32
}

/// A bound at or below which `pow(x, alpha)` is exactly 0 for every
/// `x > 0`, for the model to skip the power there (the same bits as
/// computing it): the largest `f32` `c` with `α·log2 c ≤ −150.4` (about
/// `2^(−150.4/α)`), or 0 where that underflows (small α) or α = 0.
///
/// Why it holds: for `0 < x ≤ c` the exact `α·log2 x ≤ −150.4`, and
/// `pow_wide` evaluates `α·log2 x` to about 1e-10 relative, so its `y`
/// stays below −150, where it returns 0. The platform's `log2` and `exp2`
/// only place the bound (an ulp either way stays inside the 0.4 margin and
/// changes no result), so results stay platform-independent.
pub(crate) fn zero_below(alpha: f32) -> f32 {
    if !(alpha > 0.0 && alpha.is_finite()) {
        return 0.0;
    }
    let alpha = f64::from(alpha);
    let mut c = (-150.5 / alpha).exp2() as f32;
    // Rounding to f32 can land above the bound (for huge α, on 1).
    while c > 0.0 && f64::from(c).log2() * alpha > -150.4 {
        c = c.next_down();
    }
    c
}

/// [`pow`] before the final rounding, per lane.
///
/// `log2 x = k + log2 c + log2(1 + r)` with `x = z·2^k`, `c` from
/// [`LOG2_TABLE`] and `r = z/c − 1` (a degree-7 series, |r| ≤ 0.04, leaves
/// 2e-11 relative); `2^y = 2^(m/32) · e^t` with `m` the integer nearest
/// `32y`, `2^(m/32)` from [`EXP2_TABLE`] and `|t| ≤ ln 2/64` (Taylor to t⁴
/// leaves 2e-12). Polynomials by Estrin's scheme (short dependency chains).
#[cfg(test)]
#[inline(always)]
pub(crate) fn pow_wide<W: Wide>(x: W, alpha: f64) -> W {
    pow_core::<W, true>(x, alpha)
}

/// `pow_wide` for the specular lobe: bit for bit the same result where
/// `x ∈ (zero_below(α), 1]` and `α > 0` (the only lanes the model keeps);
/// other lanes are unspecified (finite or not; never a panic).
///
/// Why it holds: there the computed `y = α·log2 x` lies in `[−151, 0]`:
/// `y ≤ 0` as `x ≤ 1`, and `y > −150.4 − 1e-7` because `x` is above the
/// largest `f32` `c` with `α·log2 c ≤ −150.4` (and above 0 with
/// `|α·log2 x| ≤ 149·α < 150` where [`zero_below`] is 0, α < 1.004), with
/// `y` good to 1e-10 relative. On `[−151, 129]` the clamp of `pow_wide` is
/// the identity and its overflow select never fires, so both are skipped.
#[inline(always)]
pub(crate) fn pow_in_lobe_wide<W: Wide>(x: W, alpha: f64) -> W {
    pow_core::<W, false>(x, alpha)
}

/// `pow_wide` (`FULL_DOMAIN`) or [`pow_in_lobe_wide`]: one evaluation.
#[inline(always)]
fn pow_core<W: Wide, const FULL_DOMAIN: bool>(x: W, alpha: f64) -> W {
    let splat = W::splat;
    let bits = x.to_bits();
    let offset = W::map_bits(bits, |b| b.wrapping_sub(SQRT_HALF_BITS));
    // k + 1024 ∈ [1, 2048] as an f64, exactly, by the 2^52 trick.
    let k = W::from_bits(W::map_bits(offset, |t| {
        ((t >> 52).wrapping_add(1024) & 0xfff) | 0x4330_0000_0000_0000
    })) - splat(4_503_599_627_370_496.0 + 1024.0);
    let z = W::from_bits(W::map_bits(bits, |b| {
        b.wrapping_sub(b.wrapping_sub(SQRT_HALF_BITS) & 0xfff0_0000_0000_0000)
    }));
    let inverse_c = W::look_up(offset, |t| LOG2_TABLE[(t >> 48) as usize & 15].0);
    let log2_c = W::look_up(offset, |t| LOG2_TABLE[(t >> 48) as usize & 15].1);
    let r = z * inverse_c - splat(1.0);
    let r2 = r * r;
    let r4 = r2 * r2;
    let series = (splat(LOG2_E) + r * splat(-LOG2_E / 2.0))
        + r2 * (splat(LOG2_E / 3.0) + r * splat(-LOG2_E / 4.0))
        + r4 * ((splat(LOG2_E / 5.0) + r * splat(-LOG2_E / 6.0)) + r2 * splat(LOG2_E / 7.0));
    let log2_x = (k + log2_c) + r * series;
    let y = splat(alpha) * log2_x;
    // Clamped into [−151, 129] (NaN to −151) so the bits below stay valid;
    // the clamped lanes are replaced at the end.
    let clamped = if FULL_DOMAIN {
        y.min(129.0).max(-151.0)
    } else {
        y
    };
    let shifted = clamped + splat(SHIFT);
    let t = (clamped - (shifted - splat(SHIFT))) * splat(LN_2);
    let scale = W::from_bits(W::map_bits(shifted.to_bits(), |m| {
        EXP2_TABLE[m as usize & 31].wrapping_add(m << 47)
    }));
    let t2 = t * t;
    let exp_t = (splat(1.0) + t)
        + t2 * ((splat(1.0 / 2.0) + t * splat(1.0 / 6.0)) + t2 * splat(1.0 / 24.0));
    let power = exp_t * scale;
    let power = if FULL_DOMAIN {
        y.select_gt(128.0, splat(f64::INFINITY), power)
    } else {
        power
    };
    y.select_ge(-150.0, power, splat(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::SQRT_2;

    /// The documented bound on `|pow(x, α) − x^α| / x^α` (with `x^α` from
    /// `f64::powf`) for `x ∈ (0, 1]`, `α ∈ [0, 1e4]` and `x^α ≥ 1e-30`: a
    /// little over half an `f32` ulp (2^-24 = 5.96e-8), i.e. correct rounding
    /// up to near-ties.
    const RELATIVE_ERROR_BOUND: f64 = 6.5e-8;

    /// The worst relative error of `candidate` against `f64::powf` over a
    /// deterministic sweep of x ∈ (0, 1] (uniform, near 1, and geometric
    /// down to 1e-30) and α ∈ [0, 1e4] (the model's special values and a
    /// geometric sweep), where the exact result is ≥ 1e-30; and whether every
    /// result below that stays in [0, 1e-30·(1 + bound)].
    fn worst_error(candidate: impl Fn(f32, f32) -> f32) -> (f64, bool) {
        let mut xs: Vec<f32> = (1..=2000).map(|i| i as f32 / 2000.0).collect();
        xs.extend((1..=2000).map(|i| 1.0 - i as f32 * 1e-7));
        xs.extend((1..=2000).map(|i| 1.0 - i as f32 * 3e-5));
        xs.extend((0..=300).map(|i| 10f32.powf(-0.1 * i as f32)));
        xs.extend([
            f32::MIN_POSITIVE,
            f32::from_bits(1),
            1.0 - f32::EPSILON / 2.0,
        ]);
        let mut alphas = vec![0.0f32, 1.0, 2.0, 7.5, 32.0, 64.0, 1e4];
        alphas.extend((0..=160).map(|i| 10f32.powf(-4.0 + 0.05 * i as f32)));
        let mut worst = 0.0f64;
        let mut small_ok = true;
        for &alpha in &alphas {
            for &x in &xs {
                let exact = f64::from(x).powf(f64::from(alpha));
                let got = f64::from(candidate(x, alpha));
                if exact >= 1e-30 {
                    worst = worst.max((got - exact).abs() / exact);
                } else {
                    small_ok &= (0.0..=1e-30 * (1.0 + RELATIVE_ERROR_BOUND)).contains(&got);
                }
            }
        }
        (worst, small_ok)
    }

    #[test]
    fn pow_is_within_its_documented_bound() {
        let (worst, small_ok) = worst_error(pow);
        println!("pow: worst relative error {worst:e}");
        assert!(
            worst <= RELATIVE_ERROR_BOUND,
            "worst relative error {worst:e}"
        );
        assert!(small_ok);
        // Negative test: the obvious all-f32 exp2(α·log2 x) fails the bound
        // (its product α·log2 x is rounded to f32).
        let (crude, _) = worst_error(|x, alpha| (alpha * x.log2()).exp2());
        println!("all-f32 exp2(α·log2 x): worst relative error {crude:e}");
        assert!(crude > RELATIVE_ERROR_BOUND * 10.0, "crude pow: {crude:e}");
        // And so does the same f64 scheme with a log series one term short.
        let short = |x: f32, alpha: f32| {
            let x = f64::from(x);
            let bits = x.to_bits();
            let e = ((bits >> 52) & 0x7ff) as i32 - 1023;
            let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
            let (m, e) = if m > SQRT_2 { (m * 0.5, e + 1) } else { (m, e) };
            let s = (m - 1.0) / (m + 1.0);
            let z = s * s;
            let log2_x = f64::from(e) + 2.0 * s * (1.0 + z / 3.0) * LOG2_E;
            (f64::from(alpha) * log2_x).exp2() as f32
        };
        let (short_error, _) = worst_error(short);
        println!("short log series: worst relative error {short_error:e}");
        assert!(
            short_error > RELATIVE_ERROR_BOUND,
            "short series: {short_error:e}"
        );
    }

    /// Skipping the power at or below `zero_below(α)` changes nothing:
    /// `pow` is exactly 0 there (for α up to `f32::MAX`); and the bound is
    /// not loose (just above the true threshold 2^(−150/α) the power is no
    /// longer 0).
    #[test]
    fn pow_is_zero_at_and_below_the_cutoff() {
        let mut alphas: Vec<f32> = (0..=200)
            .map(|i| 10f32.powf(-1.0 + 0.025 * i as f32))
            .collect();
        alphas.extend([1.0, 2.0, 7.5, 32.0, 64.0, 128.0, 1e4, f32::MAX]);
        let mut tested = 0;
        for &alpha in &alphas {
            // The model only calls the power for cosines > 0 (and now
            // > cutoff): what is skipped is (0, cutoff].
            let cutoff = zero_below(alpha);
            let mut x = cutoff;
            while x > 0.0 && x > cutoff * 0.999_99 {
                assert_eq!(pow(x, alpha), 0.0, "{x}^{alpha} (cutoff {cutoff})");
                x = x.next_down();
            }
            for step in 1..1000 {
                let x = cutoff * (1.0 - step as f32 * 1e-3);
                if x > 0.0 {
                    assert_eq!(pow(x, alpha), 0.0, "{x}^{alpha}");
                }
            }
            if cutoff > 0.0 && alpha <= 1e4 {
                tested += 1;
                // Not too conservative: a little above 2^(−150/α) the power
                // is a (subnormal) non-zero f32.
                let above = (-149.0 / f64::from(alpha)).exp2() as f32;
                assert!(pow(above, alpha) > 0.0, "{above}^{alpha}");
            }
        }
        assert!(tested > 150);
        assert_eq!(zero_below(0.0), 0.0);
        assert_eq!(zero_below(1.0), 0.0);
        assert_eq!(zero_below(f32::MAX), 1.0f32.next_down());
        for alpha in [0.1f32, 0.15, 0.2, 1.0, 3.0] {
            assert_eq!(pow(0.0, alpha) == 0.0, alpha >= 0.15, "0^{alpha}");
        }
        // Negative test: a cutoff one unit of exponent too high skips
        // non-zero powers, and the check above would catch it.
        let alpha = 64.0f32;
        let too_high = (-148.5f64 / 64.0).exp2() as f32;
        assert!(pow(too_high, alpha) > 0.0);
    }

    /// The lobe's power is [`pow`]'s, bit for bit, on its whole domain
    /// `(zero_below(α), 1]` (from just above the cutoff up to 1, for α from
    /// 0.1 to `f32::MAX`), one lane and four; and out of that domain (a huge
    /// `x`, where `pow` clamps) it differs, so the check can fail.
    #[test]
    fn the_lobe_power_is_pow_on_its_domain() {
        let mut alphas: Vec<f32> = (0..=120)
            .map(|i| 10f32.powf(-1.0 + 0.05 * i as f32))
            .collect();
        alphas.extend([1.0, 1.003, 1.004, 2.0, 7.5, 64.0, 1e4, 1e6, f32::MAX]);
        let lobe = |x: f32, alpha: f32| pow_in_lobe_wide(f64::from(x), f64::from(alpha)) as f32;
        let mut checked = 0u32;
        for &alpha in &alphas {
            let cutoff = zero_below(alpha);
            let mut xs = Vec::new();
            let mut x = cutoff;
            for _ in 0..200 {
                x = x.next_up();
                xs.push(x);
            }
            xs.extend((1..=400).map(|i| cutoff + (1.0 - cutoff) * i as f32 / 400.0));
            xs.extend([
                f32::from_bits(1),
                f32::MIN_POSITIVE,
                1.0f32.next_down(),
                1.0,
            ]);
            xs.retain(|&x| x > cutoff && x <= 1.0);
            for chunk in xs.chunks_exact(4) {
                let four =
                    pow_in_lobe_wide(F64x4::from_vec4(Vec4::from_slice(chunk)), f64::from(alpha))
                        .to_vec4();
                for (i, &x) in chunk.iter().enumerate() {
                    assert_eq!(four[i].to_bits(), pow(x, alpha).to_bits(), "{x}^{alpha}");
                }
            }
            for &x in &xs {
                assert_eq!(
                    lobe(x, alpha).to_bits(),
                    pow(x, alpha).to_bits(),
                    "{x}^{alpha}"
                );
                checked += 1;
            }
        }
        assert!(checked > 50_000, "{checked}");
        // Negative test: far above the domain (x > 1, where `pow` clamps
        // and saturates to +inf) the lobe's power differs, so the check
        // above can fail.
        for x in [1e12f32, 1e30] {
            assert_eq!(pow(x, 100.0), f32::INFINITY);
            assert_ne!(lobe(x, 100.0).to_bits(), pow(x, 100.0).to_bits(), "{x}");
        }
    }

    #[test]
    fn log2_table_is_consistent() {
        for (i, &(inverse_c, log2_c)) in LOG2_TABLE.iter().enumerate() {
            let lo = f64::from_bits(SQRT_HALF_BITS + ((i as u64) << 48));
            let hi = f64::from_bits(SQRT_HALF_BITS + ((i as u64 + 1) << 48));
            // 1/c lies inside the sub-interval's reciprocal range, and
            // z/c − 1 stays within ±0.04 over it.
            assert!(lo * inverse_c <= 1.0 && hi * inverse_c >= 1.0, "{i}");
            assert!((lo * inverse_c - 1.0).abs() < 0.04 && (hi * inverse_c - 1.0).abs() < 0.04);
            // −log2(1/c) to within an ulp of the platform's log2.
            let expected = -inverse_c.log2();
            assert!(
                (log2_c - expected).abs() <= f64::EPSILON * expected.abs(),
                "{i}"
            );
        }
    }

    #[test]
    fn exp2_table_is_consistent() {
        for (j, &bits) in EXP2_TABLE.iter().enumerate() {
            let value = f64::from_bits(bits + ((j as u64) << 47));
            let expected = (j as f64 / 32.0).exp2();
            assert!((value - expected).abs() <= f64::EPSILON * expected, "{j}");
        }
    }

    /// The 4-lane pow is the scalar one, lane by lane, bit for bit.
    #[test]
    fn four_lanes_equal_one_lane() {
        use core::f32::consts::FRAC_1_SQRT_2;
        let next_up = |x: f32| f32::from_bits(x.to_bits() + 1);
        let xs = [
            1e-30,
            1e-5,
            0.1,
            0.5,
            FRAC_1_SQRT_2,
            next_up(FRAC_1_SQRT_2),
            0.9,
            0.99,
            0.999_999,
            1.0,
        ];
        for alpha in [0.0, 0.5, 1.0, 7.5, 64.0, 1e4, f32::MAX] {
            for chunk in xs.windows(4) {
                let four =
                    pow_wide(F64x4::from_vec4(Vec4::from_slice(chunk)), f64::from(alpha)).to_vec4();
                for (i, &x) in chunk.iter().enumerate() {
                    assert_eq!(four[i].to_bits(), pow(x, alpha).to_bits(), "{x}^{alpha}");
                }
            }
        }
    }

    #[test]
    fn pow_special_values() {
        for x in [1e-30, 0.25, 0.5, 0.999, 1.0] {
            assert_eq!(pow(x, 0.0), 1.0);
            assert_eq!(pow(x, 1.0), x, "{x}");
        }
        for alpha in [0.0, 1.0, 7.5, 1e4, f32::MAX] {
            assert_eq!(pow(1.0, alpha), 1.0);
        }
        assert_eq!(pow(0.5, 2.0), 0.25);
        assert_eq!(pow(0.5, 149.0), f32::from_bits(1));
        assert_eq!(pow(0.5, 151.0), 0.0);
        assert_eq!(pow(0.0, 0.0), 1.0);
        assert_eq!(pow(0.0, 3.0), 0.0);
        assert_eq!(pow(f32::NAN, 3.0), f32::INFINITY);
        assert_eq!(pow(f32::INFINITY, 3.0), f32::INFINITY);
        assert_eq!(pow(1.0 - f32::EPSILON, f32::MAX), 0.0);
        assert_eq!(pow(2.0, 200.0), f32::INFINITY);
        // Monotone in α for a fixed x (a sample).
        let mut previous = 1.0;
        for i in 0..=1000 {
            let p = pow(0.99, i as f32 * 0.7);
            assert!(p <= previous);
            previous = p;
        }
    }
}
