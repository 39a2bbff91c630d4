//! The tile pass's `f32`-lane walk of tiny primitives (`raster::tiny`)
//! against the exact `i64` walk it replaces (`raster::partial`): on random
//! primitives of every shape up to the tiny bound (slivers, long thin ones,
//! sub-pixel ones, both windings, all on random sub-pixel positions) in
//! random tiles around them, the same samples in the same order with the
//! same row depths and the same exact edge values; with the exactness bound
//! raised past `2^24` (products no longer exact in `f32`) the comparison
//! fails, and so does the tiny walk with the wrong edge rule.

use proptest::prelude::Rng;
use proptest::test_runner::{RngAlgorithm, TestRng};

use crate::raster::{
    EdgeRule, Edges, TINY_EXACT_AREA, TileRect, partial, pixel_bounds_in, tiny, tiny_absolute,
    tiny_is_exact,
};
use crate::setup::{NO_CLIP, Prim, TILE_H, TILE_W, Viewport};

type Sample = (u32, u32, u32, usize, [i64; 3]);

/// A random primitive with positive doubled area around a random point of
/// a 1920 × 1080 target (extents up to `2^max_log` sub-pixels per axis,
/// each axis on its own scale), and a random tile near it.
fn prim_and_tile(rng: &mut TestRng, vp: &Viewport, max_log: u32) -> Option<(Prim, TileRect)> {
    let mut coord = |range: u32| (rng.next_u32() % range) as i32;
    let (cx, cy) = (coord(2000 << 8) - (40 << 8), coord(1160 << 8) - (40 << 8));
    let (sx, sy) = (1 + coord(max_log) as u32, 1 + coord(max_log) as u32);
    let mut p = Prim {
        x: [0; 3],
        y: [0; 3],
        z0: 0.25,
        dzdx: 1.0e-4,
        dzdy: -3.0e-4,
        triangle: 0,
        flags: 0,
        clip: NO_CLIP,
    };
    // A quarter on a half-pixel grid: vertices and edges through pixel
    // centres, where the edge rule decides.
    let snap = if coord(4) == 0 { !127 } else { !0 };
    for k in 0..3 {
        p.x[k] = (cx + coord(1 << sx)) & snap;
        p.y[k] = (cy + coord(1 << sy)) & snap;
    }
    let area = (p.x[1] - p.x[0]) as i64 * (p.y[2] - p.y[0]) as i64
        - (p.y[1] - p.y[0]) as i64 * (p.x[2] - p.x[0]) as i64;
    if area == 0 {
        return None;
    }
    if area < 0 {
        // Setup's order: positive doubled area.
        p.x.swap(1, 2);
        p.y.swap(1, 2);
    }
    let tx = ((cx.max(0) >> 8) as u32 / TILE_W + coord(2) as u32).min(vp.tiles_x - 1);
    let ty = ((cy.max(0) >> 8) as u32 / TILE_H + coord(2) as u32).min(vp.tiles_y - 1);
    let (x0, y0) = (tx * TILE_W, ty * TILE_H);
    let rect = TileRect {
        x0,
        y0,
        x1: (x0 + TILE_W).min(vp.width),
        y1: (y0 + TILE_H).min(vp.height),
    };
    Some((p, rect))
}

/// Which walk [`compare`] checks against `partial`.
#[derive(Clone, Copy)]
enum Walk {
    /// The production `tiny`.
    Tiny,
    /// `tiny` with its lanes set up from absolute positions (broken).
    Absolute,
}

/// Over random primitives whose box in the tile has at most 64 samples (the
/// tile pass's small-box case) and that pass `tiny_is_exact(limit)`: (walks
/// that differ, walks compared, samples visited).
fn compare(walk_kind: Walk, limit: u64, rule: EdgeRule, max_log: u32) -> (usize, usize, usize) {
    let vp = Viewport::new(1920, 1080).expect("valid size");
    let mut rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[0x71; 32]);
    let (mut differ, mut compared, mut samples) = (0, 0, 0);
    for _ in 0..100_000 {
        let Some((p, rect)) = prim_and_tile(&mut rng, &vp, max_log) else {
            continue;
        };
        let Some([x0, y0, x1, y1]) = pixel_bounds_in(&p, &rect) else {
            continue;
        };
        if (x1 - x0 + 1) * (y1 - y0 + 1) > 64 || !tiny_is_exact(&p, limit) {
            continue;
        }
        let walk = |lanes: bool| {
            let mut out: Vec<Sample> = Vec::new();
            let mut record = |x: u32, y: u32, z: f32, row: usize, e: [i64; 3]| {
                out.push((x, y, z.to_bits(), row, e));
            };
            let bounds = [x0, y0, x1, y1];
            match (lanes, walk_kind) {
                (true, Walk::Tiny) => tiny(&p, bounds, &rect, rule, &mut record),
                (true, Walk::Absolute) => tiny_absolute(&p, bounds, &rect, rule, &mut record),
                (false, _) => {
                    let e = Edges::new(&p, EdgeRule::TopLeft);
                    partial(&e, bounds, &p, &rect, &mut record);
                }
            }
            out
        };
        let reference = walk(false);
        compared += 1;
        samples += reference.len();
        if walk(true) != reference {
            differ += 1;
        }
    }
    (differ, compared, samples)
}

#[test]
fn tiny_walk_visits_what_the_exact_walk_visits() {
    // Sub-pixel, up to 16 px per axis, and slivers up to 64 px long.
    let (mut compared, mut samples) = (0, 0);
    for max_log in [10, 12, 14] {
        let (d, c, n) = compare(Walk::Tiny, TINY_EXACT_AREA, EdgeRule::TopLeft, max_log);
        println!("max_log {max_log}: {d} of {c} walks differ, {n} samples");
        assert_eq!(d, 0, "max_log {max_log}");
        (compared, samples) = (compared + c, samples + n);
    }
    assert!(
        compared > 10_000 && samples > 30_000,
        "{compared} walks, {samples} samples"
    );
}

#[test]
fn the_tiny_comparison_sees_broken_lanes() {
    // Past the bound: products up to 2^31, no longer exact in `f32`.
    let (d, c, _) = compare(Walk::Tiny, 1 << 31, EdgeRule::TopLeft, 15);
    assert!(d > 10, "raised bound: {d} of {c} walks differ");
    // Lanes from absolute positions.
    let (d, c, _) = compare(Walk::Absolute, TINY_EXACT_AREA, EdgeRule::TopLeft, 12);
    assert!(d > 1000, "absolute lanes: {d} of {c} walks differ");
    // Samples on edges follow the top-left rule.
    let (d, c, _) = compare(Walk::Tiny, TINY_EXACT_AREA, EdgeRule::Inclusive, 12);
    assert!(d > 100, "inclusive rule: {d} of {c} walks differ");
}
