//! Encoding linear colour for output: exact piecewise sRGB or linear, 8 or
//! 16 bits per channel.
//!
//! The 8-bit sRGB encoder is exact: for every `f32` input in [0, 1] it
//! returns `round(255 · srgb(c))` of the exact piecewise curve evaluated in
//! `f64` (`srgb_from_linear`). It looks the code up in a 4097-entry table
//! indexed by `floor(4096 · c)` and then steps over the (at most one)
//! decision threshold inside that bucket, the thresholds being the smallest
//! `f32` at which each code starts. Values below 0 (and NaN) encode to 0,
//! values above 1 to 255.

use std::sync::LazyLock;

use glam::{Vec3, Vec4};

/// How linear colour becomes output codes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// The exact piecewise sRGB transfer curve (IEC 61966-2-1). The default.
    #[default]
    Srgb,
    /// No transfer curve: `round(255 · c)` (what the anchors compare).
    Linear,
}

impl Encoding {
    /// Encodes one linear channel to 8 bits (clamped to [0, 1] first).
    #[inline]
    #[must_use]
    pub fn encode8(self, c: f32) -> u8 {
        match self {
            Encoding::Srgb => srgb8(c),
            Encoding::Linear => linear8(c),
        }
    }

    /// Encodes linear RGB to opaque RGBA8.
    #[inline(always)]
    #[must_use]
    pub fn encode_rgba8(self, color: Vec3) -> [u8; 4] {
        match self {
            Encoding::Srgb => [srgb8(color.x), srgb8(color.y), srgb8(color.z), 255],
            Encoding::Linear => linear_rgba8(color),
        }
    }

    /// [`encode_rgba8`](Self::encode_rgba8) for eight colours at once, given
    /// channel by channel (`rgb[c][k]` is channel `c` of colour `k`): the
    /// same codes, as two [`encode_rgba8_x4`](Self::encode_rgba8_x4) calls.
    #[inline(always)]
    #[must_use]
    pub fn encode_rgba8_x8(self, rgb: &[[f32; 8]; 3]) -> [[u8; 4]; 8] {
        let half = |h: usize| {
            let lanes = |c: usize| Vec4::from_slice(&rgb[c][h..h + 4]);
            self.encode_rgba8_x4(lanes(0), lanes(1), lanes(2))
        };
        let (lo, hi) = (half(0), half(4));
        let mut out = [[0u8; 4]; 8];
        out[..4].copy_from_slice(&lo);
        out[4..].copy_from_slice(&hi);
        out
    }

    /// [`encode_rgba8`](Self::encode_rgba8) for four colours in lanes
    /// (colour `k` is `(r[k], g[k], b[k])`): the same codes, with the transfer
    /// curve chosen once and the linear encoding four lanes per instruction.
    #[inline(always)]
    #[must_use]
    pub fn encode_rgba8_x4(self, r: Vec4, g: Vec4, b: Vec4) -> [[u8; 4]; 4] {
        match self {
            // Explicit per-lane calls: `array::map` closures do not always
            // inline.
            Encoding::Srgb => {
                let (r, g, b) = (r.to_array(), g.to_array(), b.to_array());
                let mut out = [[0u8; 4]; 4];
                for k in 0..4 {
                    out[k] = [srgb8(r[k]), srgb8(g[k]), srgb8(b[k]), 255];
                }
                out
            }
            Encoding::Linear => linear_rgba8_x4(r, g, b),
        }
    }

    /// Encodes one linear channel to 16 bits: `round(65535 · f(c))` with the
    /// exact curve in `f64`, `f` the identity for [`Encoding::Linear`].
    #[must_use]
    pub fn encode16(self, c: f32) -> u16 {
        let c = if c.is_nan() {
            0.0
        } else {
            f64::from(c).clamp(0.0, 1.0)
        };
        let v = match self {
            Encoding::Srgb => srgb_from_linear(c),
            Encoding::Linear => c,
        };
        (v * 65535.0).round() as u16
    }
}

impl std::fmt::Display for Encoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Encoding::Srgb => "srgb",
            Encoding::Linear => "linear",
        })
    }
}

/// The exact sRGB transfer function (linear → encoded), both in [0, 1].
#[must_use]
pub fn srgb_from_linear(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The exact inverse sRGB transfer function (encoded → linear).
#[must_use]
pub fn linear_from_srgb(s: f64) -> f64 {
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// The reference 8-bit sRGB code of `c`: `round(255 · srgb(c))` in `f64`.
/// Slow; [`srgb8`] returns the same value fast.
#[must_use]
pub fn srgb8_reference(c: f32) -> u8 {
    let c = if c.is_nan() {
        0.0
    } else {
        f64::from(c).clamp(0.0, 1.0)
    };
    (255.0 * srgb_from_linear(c)).round() as u8
}

/// Linear 8-bit encoding: `round(255 · c)` after clamping to [0, 1] (NaN → 0).
#[inline(always)]
#[must_use]
pub fn linear8(c: f32) -> u8 {
    // `as u8` saturates and maps NaN to 0; +0.5 then truncation rounds half up.
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// The opaque RGBA8 pixel of one linear colour, [`linear8`] per channel:
/// the three channels as lanes of one [`linear8_x4`] (the same codes, a
/// third of the instructions of three scalar conversions, each of which
/// clamps twice: once in [`linear8`], once in the saturating `as u8`).
#[inline(always)]
fn linear_rgba8(color: Vec3) -> [u8; 4] {
    let [r, g, b, _] = linear8_x4(color.extend(0.0));
    (r | (g << 8) | (b << 16) | 0xff00_0000).to_le_bytes()
}

/// Opaque RGBA8 pixels of four linear colours in lanes, [`linear8`] per
/// channel: the lanes of [`linear8_x4`] packed as `r | g << 8 | b << 16 |
/// 255 << 24` with four-lane integer operations (no byte shuffling, no
/// masks: the shifts drop the high bytes of `g` and `b`, and the alpha
/// byte covers that of `r`).
#[inline(always)]
fn linear_rgba8_x4(r: Vec4, g: Vec4, b: Vec4) -> [[u8; 4]; 4] {
    let (r, g, b) = (linear8_x4(r), linear8_x4(g), linear8_x4(b));
    let mut out = [[0u8; 4]; 4];
    for k in 0..4 {
        out[k] = (r[k] | (g[k] << 8) | (b[k] << 16) | 0xff00_0000).to_le_bytes();
    }
    out
}

/// [`linear8`] on four lanes: the same codes (NaN → 0 included), each in
/// the low byte of a `u32` lane whose bits 8..24 are 0 (the top byte is
/// not: callers shift it out or cover it).
#[inline(always)]
fn linear8_x4(c: Vec4) -> [u32; 4] {
    // `max` first: glam's `max` gives the other operand for a NaN lane (the
    // SSE2 `maxps` and the scalar `f32::max` alike), so NaN becomes 0 as in
    // `linear8` (the tests check it). The sum `c · 255 + 0.5` lies in
    // [0.5, 255.5], where truncation is `as u8`.
    let v = c.max(Vec4::ZERO).min(Vec4::ONE) * 255.0 + 0.5;
    // floor(v) without a saturating cast per lane: adding 2^23 rounds to
    // the nearest integer t (exact for 0 <= v < 2^23), which then sits in
    // the low mantissa bits of t + 2^23; where that rounded up, the
    // comparison mask (all ones, -1 as an integer) takes one off.
    const MAGIC: f32 = 8_388_608.0;
    let biased = v + MAGIC;
    // The mask's bits as lanes: a select of all-ones bits (a bitwise
    // operation in glam's SSE2 backend, folded away).
    let all_ones = Vec4::splat(f32::from_bits(u32::MAX));
    let up = Vec4::select((biased - MAGIC).cmpgt(v), all_ones, Vec4::ZERO).to_array();
    let bits = biased.to_array();
    let mut out = [0u32; 4];
    for k in 0..4 {
        out[k] = bits[k].to_bits().wrapping_add(up[k].to_bits());
    }
    out
}

const LUT_BUCKETS: usize = 4096;

struct SrgbTables {
    /// `code(k / 4096)` for k = 0..=4096.
    bucket_code: Vec<u8>,
    /// `threshold[k]` = the smallest `f32` whose code is at least `k + 1`.
    threshold: [f32; 256],
}

static SRGB: LazyLock<SrgbTables> = LazyLock::new(|| {
    let mut threshold = [f32::INFINITY; 256];
    for (k, t) in threshold.iter_mut().enumerate().take(255) {
        // Bisection over the bit patterns of non-negative floats, which are
        // ordered like the values.
        let target = k as u8 + 1;
        let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if srgb8_reference(f32::from_bits(mid)) >= target {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        *t = f32::from_bits(lo);
    }
    let bucket_code = (0..=LUT_BUCKETS)
        .map(|k| srgb8_reference(k as f32 / LUT_BUCKETS as f32))
        .collect();
    SrgbTables {
        bucket_code,
        threshold,
    }
});

/// Exact 8-bit sRGB encoding of one linear channel (see the module docs).
#[inline(always)]
#[must_use]
pub fn srgb8(c: f32) -> u8 {
    let tables = &*SRGB;
    let c = c.clamp(0.0, 1.0);
    // NaN stays NaN through clamp; `as usize` maps it to 0 and every
    // comparison below is false, so NaN encodes to 0.
    let bucket = ((c * LUT_BUCKETS as f32) as usize).min(LUT_BUCKETS);
    let code = tables.bucket_code[bucket];
    // A bucket (1/4096 wide) is narrower than the narrowest code interval
    // (1/(255·12.92) ≈ 3.0e-4 on the curve's linear toe), so at most one
    // threshold falls inside it: one branch-free comparison finishes the job.
    // The tests check every code boundary exactly.
    code + u8::from(c >= tables.threshold[code as usize])
}

/// Forces the lazily built sRGB tables (so the first frame's timing does not
/// include building them).
pub fn warm_up() {
    let _ = srgb8(0.5);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

    #[test]
    fn exact_at_every_code_boundary() {
        let tables = &*SRGB;
        for k in 0..255usize {
            let t = tables.threshold[k];
            assert_eq!(srgb8(t), k as u8 + 1, "at threshold {k}");
            assert_eq!(srgb8(t), srgb8_reference(t));
            let below = t.next_down();
            assert_eq!(srgb8(below), k as u8, "just below threshold {k}");
            assert_eq!(srgb8(below), srgb8_reference(below));
            // The threshold matches the analytic inverse to f32 precision.
            let analytic = linear_from_srgb((k as f64 + 0.5) / 255.0);
            assert!(
                (f64::from(t) - analytic).abs() <= 3e-7 * analytic + 1e-12,
                "{k}"
            );
        }
    }

    #[test]
    fn exact_on_a_dense_sweep_and_at_bucket_edges() {
        for i in 0..=1_000_000u32 {
            let c = i as f32 / 1_000_000.0;
            assert_eq!(srgb8(c), srgb8_reference(c), "{c}");
        }
        for k in 0..=LUT_BUCKETS {
            let c = k as f32 / LUT_BUCKETS as f32;
            for v in [c.next_down(), c, c.next_up()] {
                assert_eq!(srgb8(v), srgb8_reference(v), "{v}");
            }
        }
    }

    #[test]
    fn out_of_range_and_nan() {
        assert_eq!(srgb8(-1.0), 0);
        assert_eq!(srgb8(f32::NAN), 0);
        assert_eq!(srgb8(2.0), 255);
        assert_eq!(srgb8(f32::INFINITY), 255);
        assert_eq!(linear8(f32::NAN), 0);
        assert_eq!(linear8(-0.5), 0);
        assert_eq!(linear8(7.0), 255);
        assert_eq!(Encoding::Srgb.encode16(1.0), 65535);
        assert_eq!(Encoding::Linear.encode16(0.5), 32768);
    }

    #[test]
    fn known_values() {
        // 18 % grey is sRGB 118; linear 0.5 is sRGB 188.
        assert_eq!(srgb8(0.18), 118);
        assert_eq!(srgb8(0.5), 188);
        assert_eq!(linear8(0.5), 128);
        assert_eq!(linear8(1.0 / 255.0), 1);
    }

    #[test]
    fn round_trip_every_code() {
        for code in 0..=255u8 {
            let linear = linear_from_srgb(f64::from(code) / 255.0) as f32;
            assert_eq!(srgb8(linear), code);
        }
    }

    #[test]
    fn eight_and_four_lane_encoding_match_one_by_one() {
        let mut values: Vec<f32> = (0..=4096).map(|i| i as f32 / 4096.0).collect();
        values.extend([
            f32::NAN,
            -0.0,
            -1.0,
            1.5,
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.5 / 255.0,
            (0.5f32 / 255.0).next_down(),
            1.0f32.next_down(),
        ]);
        values.extend(
            SRGB.threshold
                .iter()
                .take(255)
                .flat_map(|&t| [t, t.next_down()]),
        );
        // Linear code boundaries: c · 255 + 0.5 at and around each integer.
        for k in 0..=255 {
            let c = (k as f32 - 0.5) / 255.0;
            values.extend([c.next_down().next_down(), c.next_down(), c, c.next_up()]);
            values.push(k as f32 / 255.0);
        }
        for encoding in [Encoding::Srgb, Encoding::Linear] {
            for chunk in values.chunks(8) {
                let mut rgb = [[0.25f32; 8]; 3];
                for (k, &v) in chunk.iter().enumerate() {
                    rgb[0][k] = v;
                    rgb[1][k] = 1.0 - v;
                    rgb[2][k] = v * 0.5;
                }
                let lanes = encoding.encode_rgba8_x8(&rgb);
                let quads = [0, 4].map(|h| {
                    let v = |c: usize| Vec4::from_slice(&rgb[c][h..h + 4]);
                    encoding.encode_rgba8_x4(v(0), v(1), v(2))
                });
                for k in 0..8 {
                    let one = encoding.encode_rgba8(Vec3::new(rgb[0][k], rgb[1][k], rgb[2][k]));
                    // The one-pixel encoder against the scalar one per channel.
                    let scalar = rgb.map(|c| encoding.encode8(c[k]));
                    assert_eq!(one, [scalar[0], scalar[1], scalar[2], 255], "{encoding}");
                    assert_eq!(
                        lanes[k],
                        one,
                        "{encoding} lane {k}: {:?}",
                        rgb.map(|c| c[k])
                    );
                    assert_eq!(quads[k / 4][k % 4], one, "{encoding} x4 lane {k}");
                }
            }
        }
    }

    #[test]
    fn a_truncating_encoder_is_caught() {
        // Negative test: floor instead of round disagrees with the reference
        // at most codes, so the comparisons above can fail.
        let truncating = |c: f32| (255.0 * srgb_from_linear(f64::from(c))) as u8;
        let wrong = (0..1000)
            .map(|i| i as f32 / 1000.0)
            .filter(|&c| truncating(c) != srgb8_reference(c))
            .count();
        assert!(wrong > 300);
    }

    #[test]
    fn matches_reference_on_random_floats() {
        let config = Config {
            cases: 2000,
            ..Config::default()
        };
        let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]);
        let mut runner = TestRunner::new_with_rng(config, rng);
        runner
            .run(&(0u32..=1.0f32.to_bits()), |bits| {
                let c = f32::from_bits(bits);
                prop_assert_eq!(srgb8(c), srgb8_reference(c));
                Ok(())
            })
            .unwrap();
    }
}
