//! Comparing a rendered image with its golden: code differences, ꟻLIP, and the verdict rule.
//!
//! The numbers are computed once ([`Comparison::of`]) and judged separately
//! ([`Rule::judge`]), so each clause of a rule can be tested on its own.

use image::RgbImage;

/// The largest share of pixels that may differ under [`Rule::Tolerant`]: 0.1 %.
pub const TOLERANT_MAX_SHARE: f64 = 0.001;
/// The largest per-channel code difference allowed under [`Rule::Tolerant`].
pub const TOLERANT_MAX_CODE: u8 = 1;
/// The largest mean ꟻLIP allowed under [`Rule::Tolerant`].
pub const TOLERANT_MAX_MEAN_FLIP: f32 = 0.005;
/// The largest 99th-percentile ꟻLIP allowed under [`Rule::Tolerant`].
pub const TOLERANT_MAX_P99_FLIP: f32 = 0.05;

/// How a comparison is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Rule {
    /// Every byte equal (the default: our CPU path is deterministic).
    #[default]
    Exact,
    /// At most [`TOLERANT_MAX_CODE`] code on at most [`TOLERANT_MAX_SHARE`] of the
    /// pixels, mean ꟻLIP at most [`TOLERANT_MAX_MEAN_FLIP`] and p99 ꟻLIP at most
    /// [`TOLERANT_MAX_P99_FLIP`]: for goldens made by another compiler or CPU.
    Tolerant,
}

/// What differs between a golden and a rendered image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// Golden size (width, height).
    pub golden_size: (u32, u32),
    /// Rendered size (width, height).
    pub actual_size: (u32, u32),
    /// The largest absolute difference of any channel of any pixel, in 8-bit codes
    /// (255 when the sizes differ).
    pub max_code_difference: u8,
    /// Pixels with any channel different (every pixel when the sizes differ).
    pub pixels_differing: u64,
    /// Pixels compared (of the rendered image when the sizes differ).
    pub pixel_count: u64,
    /// Mean ꟻLIP over the image (0 for identical images, 1 when the sizes differ).
    pub mean_flip: f32,
    /// Weighted 99th percentile of ꟻLIP (as the ꟻLIP tool reports it).
    pub p99_flip: f32,
}

/// Why a comparison failed a rule; empty means it passed.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Judgement {
    /// One human-readable reason per violated clause.
    pub reasons: Vec<String>,
}

impl Judgement {
    /// True when no clause was violated.
    pub fn passed(&self) -> bool {
        self.reasons.is_empty()
    }
}

impl Comparison {
    /// Compares `actual` with `golden`. ꟻLIP is evaluated only where the bytes differ
    /// (its error map is exactly zero for identical inputs).
    pub fn of(golden: &RgbImage, actual: &RgbImage) -> Comparison {
        let golden_size = golden.dimensions();
        let actual_size = actual.dimensions();
        let pixel_count = u64::from(actual_size.0) * u64::from(actual_size.1);
        if golden_size != actual_size {
            return Comparison {
                golden_size,
                actual_size,
                max_code_difference: u8::MAX,
                pixels_differing: pixel_count,
                pixel_count,
                mean_flip: 1.0,
                p99_flip: 1.0,
            };
        }
        let mut max_code_difference = 0u8;
        let mut pixels_differing = 0u64;
        for (g, a) in golden.pixels().zip(actual.pixels()) {
            let d = pixel_difference(g.0, a.0);
            max_code_difference = max_code_difference.max(d);
            pixels_differing += u64::from(d > 0);
        }
        let (mean_flip, p99_flip) = if pixels_differing == 0 {
            (0.0, 0.0)
        } else {
            let map = flip_map(golden, actual);
            let mut pool = nv_flip::FlipPool::from_image(&map);
            (pool.mean(), pool.get_percentile(0.99, true))
        };
        Comparison {
            golden_size,
            actual_size,
            max_code_difference,
            pixels_differing,
            pixel_count,
            mean_flip,
            p99_flip,
        }
    }

    /// True when the two images are byte for byte the same.
    pub fn identical(&self) -> bool {
        self.golden_size == self.actual_size && self.pixels_differing == 0
    }

    /// The share of pixels that differ, in [0, 1].
    pub fn share_differing(&self) -> f64 {
        if self.pixel_count == 0 {
            0.0
        } else {
            self.pixels_differing as f64 / self.pixel_count as f64
        }
    }
}

impl Rule {
    /// Judges `comparison` by this rule.
    pub fn judge(self, comparison: &Comparison) -> Judgement {
        let mut reasons = Vec::new();
        if comparison.golden_size != comparison.actual_size {
            let (gw, gh) = comparison.golden_size;
            let (aw, ah) = comparison.actual_size;
            reasons.push(format!(
                "size {aw}x{ah} differs from the golden's {gw}x{gh}"
            ));
            return Judgement { reasons };
        }
        match self {
            Rule::Exact => {
                if comparison.pixels_differing > 0 {
                    reasons.push(format!(
                        "{} pixels differ (up to {} codes); the exact rule allows none",
                        comparison.pixels_differing, comparison.max_code_difference
                    ));
                }
            }
            Rule::Tolerant => {
                if comparison.max_code_difference > TOLERANT_MAX_CODE {
                    reasons.push(format!(
                        "a channel differs by {} codes (at most {TOLERANT_MAX_CODE} allowed)",
                        comparison.max_code_difference
                    ));
                }
                if comparison.share_differing() > TOLERANT_MAX_SHARE {
                    reasons.push(format!(
                        "{:.3} % of pixels differ (at most {:.1} % allowed)",
                        100.0 * comparison.share_differing(),
                        100.0 * TOLERANT_MAX_SHARE
                    ));
                }
                if !within(comparison.mean_flip, TOLERANT_MAX_MEAN_FLIP) {
                    reasons.push(format!(
                        "mean FLIP {:.4} (at most {TOLERANT_MAX_MEAN_FLIP} allowed)",
                        comparison.mean_flip
                    ));
                }
                if !within(comparison.p99_flip, TOLERANT_MAX_P99_FLIP) {
                    reasons.push(format!(
                        "p99 FLIP {:.4} (at most {TOLERANT_MAX_P99_FLIP} allowed)",
                        comparison.p99_flip
                    ));
                }
            }
        }
        Judgement { reasons }
    }
}

/// `value <= limit`, false for NaN (so a NaN FLIP fails).
fn within(value: f32, limit: f32) -> bool {
    value <= limit
}

/// The largest absolute channel difference of two pixels.
fn pixel_difference(a: [u8; 3], b: [u8; 3]) -> u8 {
    (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0)
}

/// The ꟻLIP error map of `actual` against `golden` (same size), values in [0, 1].
fn flip_map(golden: &RgbImage, actual: &RgbImage) -> nv_flip::FlipImageFloat {
    let (w, h) = golden.dimensions();
    let reference = nv_flip::FlipImageRgb8::with_data(w, h, golden.as_raw());
    let test = nv_flip::FlipImageRgb8::with_data(w, h, actual.as_raw());
    nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE)
}

/// The ꟻLIP heat map (magma colour map) of `actual` against `golden`, or `None`
/// when the sizes differ.
pub fn flip_heat_map(golden: &RgbImage, actual: &RgbImage) -> Option<RgbImage> {
    if golden.dimensions() != actual.dimensions() {
        return None;
    }
    let colored = flip_map(golden, actual).apply_color_lut(&nv_flip::magma_lut());
    RgbImage::from_raw(colored.width(), colored.height(), colored.to_vec())
}

/// A difference image a person can read at a glance: where the images agree, the
/// golden dimmed to a quarter of its grey level; where they differ, red for a
/// 1-code difference, ramping through orange to yellow at 64 codes or more.
/// When the sizes differ, the rendered image's area is solid red.
pub fn difference_image(golden: &RgbImage, actual: &RgbImage) -> RgbImage {
    let (w, h) = actual.dimensions();
    if golden.dimensions() != actual.dimensions() {
        return RgbImage::from_pixel(w, h, image::Rgb([255, 0, 0]));
    }
    RgbImage::from_fn(w, h, |x, y| {
        let g = golden.get_pixel(x, y).0;
        let d = pixel_difference(g, actual.get_pixel(x, y).0);
        if d == 0 {
            let grey = (u16::from(g[0]) + u16::from(g[1]) + u16::from(g[2])) / 12;
            let grey = u8::try_from(grey).unwrap_or(u8::MAX);
            image::Rgb([grey, grey, grey])
        } else {
            let ramp = (u16::from(d - 1) * 4).min(255);
            image::Rgb([255, u8::try_from(ramp).unwrap_or(u8::MAX), 0])
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth gradient with some structure, so ꟻLIP has edges to see.
    fn test_image(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            let r = (x * 255 / w.max(1)) as u8;
            let g = (y * 255 / h.max(1)) as u8;
            let b = if (x / 8 + y / 8) % 2 == 0 { 40 } else { 200 };
            image::Rgb([r, g, b])
        })
    }

    fn bump(image: &mut RgbImage, x: u32, y: u32, codes: u8) {
        let p = image.get_pixel_mut(x, y);
        p.0[0] = p.0[0].saturating_add(codes);
        if p.0[0] < codes {
            p.0[0] = codes;
        }
    }

    #[test]
    fn identical_images_pass_both_rules() {
        let a = test_image(64, 48);
        let c = Comparison::of(&a, &a.clone());
        assert!(c.identical());
        assert_eq!(c.max_code_difference, 0);
        assert_eq!(c.mean_flip, 0.0);
        assert!(Rule::Exact.judge(&c).passed());
        assert!(Rule::Tolerant.judge(&c).passed());
    }

    #[test]
    fn one_code_on_one_pixel_fails_exact_passes_tolerant() {
        let golden = test_image(64, 64);
        let mut actual = golden.clone();
        // Lower the red channel by one code at a mid-grey pixel.
        let p = actual.get_pixel_mut(32, 32);
        p.0[0] -= 1;
        let c = Comparison::of(&golden, &actual);
        assert_eq!(c.pixels_differing, 1);
        assert_eq!(c.max_code_difference, 1);
        assert!(!Rule::Exact.judge(&c).passed());
        // 1 of 4096 pixels is 0.024 %: inside the tolerant rule, and FLIP stays small.
        assert!(
            c.mean_flip > 0.0 && c.mean_flip < TOLERANT_MAX_MEAN_FLIP,
            "{c:?}"
        );
        assert!(Rule::Tolerant.judge(&c).passed(), "{c:?}");
    }

    #[test]
    fn two_codes_fail_tolerant() {
        let golden = test_image(64, 64);
        let mut actual = golden.clone();
        bump(&mut actual, 10, 10, 2);
        let j = Rule::Tolerant.judge(&Comparison::of(&golden, &actual));
        assert!(!j.passed());
        assert!(j.reasons[0].contains("2 codes"), "{j:?}");
    }

    #[test]
    fn one_code_on_too_many_pixels_fails_tolerant() {
        let golden = test_image(64, 64);
        let mut actual = golden.clone();
        // 5 of 4096 pixels = 0.12 % > 0.1 %.
        for i in 0..5 {
            bump(&mut actual, 3 + 10 * i, 7, 1);
        }
        let c = Comparison::of(&golden, &actual);
        assert_eq!(c.pixels_differing, 5);
        let j = Rule::Tolerant.judge(&c);
        assert!(!j.passed());
        assert!(j.reasons.iter().any(|r| r.contains("% of pixels")), "{j:?}");
    }

    #[test]
    fn global_one_code_shift_fails_tolerant_on_share_and_flip() {
        let golden = test_image(64, 64);
        let mut actual = golden.clone();
        for p in actual.pixels_mut() {
            for c in &mut p.0 {
                *c = c.saturating_add(1);
            }
        }
        let c = Comparison::of(&golden, &actual);
        assert_eq!(c.max_code_difference, 1);
        // The research note measured mean FLIP 0.025-0.03 for a +1 shift.
        assert!(c.mean_flip > TOLERANT_MAX_MEAN_FLIP, "{c:?}");
        let j = Rule::Tolerant.judge(&c);
        assert!(j.reasons.iter().any(|r| r.contains("mean FLIP")), "{j:?}");
    }

    #[test]
    fn flip_clauses_fail_on_their_own() {
        let base = Comparison {
            golden_size: (100, 100),
            actual_size: (100, 100),
            max_code_difference: 1,
            pixels_differing: 1,
            pixel_count: 10_000,
            mean_flip: 0.001,
            p99_flip: 0.01,
        };
        assert!(Rule::Tolerant.judge(&base).passed());
        let mean = Comparison {
            mean_flip: 0.006,
            ..base
        };
        assert_eq!(Rule::Tolerant.judge(&mean).reasons.len(), 1);
        let p99 = Comparison {
            p99_flip: 0.06,
            ..base
        };
        assert_eq!(Rule::Tolerant.judge(&p99).reasons.len(), 1);
        let nan = Comparison {
            mean_flip: f32::NAN,
            ..base
        };
        assert!(!Rule::Tolerant.judge(&nan).passed());
        // Exactly at the limits passes.
        let edge = Comparison {
            pixels_differing: 10,
            mean_flip: TOLERANT_MAX_MEAN_FLIP,
            p99_flip: TOLERANT_MAX_P99_FLIP,
            ..base
        };
        assert!(Rule::Tolerant.judge(&edge).passed());
        let over = Comparison {
            pixels_differing: 11,
            ..edge
        };
        assert!(!Rule::Tolerant.judge(&over).passed());
    }

    #[test]
    fn size_mismatch_fails_both_rules() {
        let c = Comparison::of(&test_image(32, 32), &test_image(32, 31));
        assert!(!c.identical());
        assert_eq!(c.max_code_difference, 255);
        assert!(!Rule::Exact.judge(&c).passed());
        let j = Rule::Tolerant.judge(&c);
        assert!(j.reasons[0].contains("32x31"), "{j:?}");
        assert!(flip_heat_map(&test_image(32, 32), &test_image(32, 31)).is_none());
    }

    #[test]
    fn difference_image_marks_exactly_the_differing_pixels() {
        let golden = test_image(16, 16);
        let mut actual = golden.clone();
        bump(&mut actual, 5, 6, 1);
        bump(&mut actual, 9, 2, 200);
        let diff = difference_image(&golden, &actual);
        assert_eq!(diff.get_pixel(5, 6).0, [255, 0, 0]);
        assert_eq!(diff.get_pixel(9, 2).0[..2], [255, 255]);
        let marked = diff
            .pixels()
            .filter(|p| p.0[0] == 255 && p.0[2] == 0)
            .count();
        assert_eq!(marked, 2);
        for (x, y, p) in diff.enumerate_pixels() {
            if (x, y) != (5, 6) && (x, y) != (9, 2) {
                assert!(p.0[0] <= 63 && p.0[0] == p.0[1] && p.0[1] == p.0[2]);
            }
        }
    }

    #[test]
    fn heat_map_is_black_where_identical_and_bright_where_different() {
        let golden = test_image(32, 32);
        let mut actual = golden.clone();
        for x in 0..32 {
            actual.put_pixel(x, 16, image::Rgb([255, 255, 255]));
        }
        let heat = flip_heat_map(&golden, &actual).expect("same size");
        assert_eq!(heat.dimensions(), (32, 32));
        let bright = |p: &image::Rgb<u8>| u32::from(p.0[0]) + u32::from(p.0[1]) + u32::from(p.0[2]);
        assert!(bright(heat.get_pixel(16, 16)) > bright(heat.get_pixel(16, 2)));
    }
}
