//! The one-integer top-left test of `Edges::new` against the comparisons it
//! replaces, on random edge vectors over the whole guard-band range; the
//! tile pass's one-step bounding box against the viewport box clipped to
//! the tile.

use proptest::prelude::Rng;
use proptest::test_runner::{RngAlgorithm, TestRng};

use crate::raster::{
    TileRect, is_top_left, is_top_left_reference, pixel_bounds_in, pixel_bounds_in_broken,
};
use crate::setup::{NO_CLIP, Prim, TILE_H, TILE_W, Viewport, pixel_bounds};

/// Edge vector components: tiny (zeros and signs dominate), anywhere in
/// `(-2^30, 2^30)`, or at its ends.
fn component(rng: &mut TestRng) -> i64 {
    const LIMIT: i64 = (1 << 30) - 1;
    let r = rng.next_u64();
    let pick = |n: u64| (r >> 2) % n;
    match r & 3 {
        0 => pick(7) as i64 - 3,
        1 => pick(2 * LIMIT as u64 + 1) as i64 - LIMIT,
        2 => [LIMIT, -LIMIT, 0][pick(3) as usize],
        _ => pick((1 << 22) + 1) as i64 - (1 << 21),
    }
}

#[test]
fn top_left_key_equals_the_comparisons() {
    let mut rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[23; 32]);
    let (mut broken, mut top_left) = (0, 0);
    for _ in 0..200_000 {
        let (a, b) = (component(&mut rng), component(&mut rng));
        let reference = is_top_left_reference(a, b, false);
        assert_eq!(is_top_left(a, b), reference, "a = {a}, b = {b}");
        top_left += usize::from(reference);
        broken += usize::from(is_top_left_reference(a, b, true) != reference);
    }
    // Both outcomes are common, and the comparison catches a key whose `a`
    // weight is below the range of `b`.
    assert!(top_left > 50_000 && top_left < 150_000, "{top_left}");
    assert!(broken > 1000, "the broken key differs on only {broken}");
}

/// A random primitive: a box corner anywhere in (and around) a 1920 × 1080
/// target, vertices up to 40 px from it (sub-pixel positions), and a tile
/// of the 64-px grid near it.
fn prim_and_tile(rng: &mut TestRng, vp: &Viewport) -> (Prim, TileRect) {
    let mut coord = |range: i32| (rng.next_u32() % range as u32) as i32;
    let (cx, cy) = (coord(2100 << 8) - (90 << 8), coord(1260 << 8) - (90 << 8));
    let mut p = Prim {
        x: [0; 3],
        y: [0; 3],
        z0: 0.5,
        dzdx: 0.0,
        dzdy: 0.0,
        triangle: 0,
        flags: 0,
        clip: NO_CLIP,
    };
    for k in 0..3 {
        p.x[k] = cx + coord(40 << 8);
        p.y[k] = cy + coord(40 << 8);
    }
    let tx =
        ((cx.max(0) >> 8) as u32 / TILE_W + coord(2) as u32).min(vp.width.div_ceil(TILE_W) - 1);
    let ty =
        ((cy.max(0) >> 8) as u32 / TILE_H + coord(2) as u32).min(vp.height.div_ceil(TILE_H) - 1);
    let (x0, y0) = (tx * TILE_W, ty * TILE_H);
    let rect = TileRect {
        x0,
        y0,
        x1: (x0 + TILE_W).min(vp.width),
        y1: (y0 + TILE_H).min(vp.height),
    };
    (p, rect)
}

#[test]
fn tile_bounds_equal_the_viewport_bounds_clipped_to_the_tile() {
    let vp = Viewport::new(1920, 1080).expect("valid size");
    let mut rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[29; 32]);
    let (mut some, mut broken) = (0, 0);
    for _ in 0..100_000 {
        let (p, rect) = prim_and_tile(&mut rng, &vp);
        let reference = pixel_bounds(&p, &vp).and_then(|[x0, y0, x1, y1]| {
            let clipped = [
                x0.max(rect.x0),
                y0.max(rect.y0),
                x1.min(rect.x1 - 1),
                y1.min(rect.y1 - 1),
            ];
            (clipped[0] <= clipped[2] && clipped[1] <= clipped[3]).then_some(clipped)
        });
        assert_eq!(pixel_bounds_in(&p, &rect), reference, "{p:?} in {rect:?}");
        some += usize::from(reference.is_some());
        broken += usize::from(pixel_bounds_in_broken(&p, &rect) != reference);
    }
    assert!(some > 20_000, "only {some} boxes meet their tile");
    assert!(broken > 1000, "the broken bounds differ on only {broken}");
}
