//! The four-lane outcode of the per-vertex pass against the one-comparison-
//! at-a-time reference: the same bits on random positions, including
//! positions exactly on the planes (`x = ±w`, `z = 0`, `w = 0`) and
//! beyond the guard band.

use glam::Vec4;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

use crate::setup::{
    CLIP_OR_NONFINITE, ProjectedVertex, SetupState, Viewport, outcode_fast, outcode_reference,
    project_vertex, project_vertex_fast, project_vertex_max_min_clamp,
};
use crate::{ClipDepth, CullMode, FrontFace};

fn states() -> Vec<SetupState> {
    let mut out = Vec::new();
    for (w, h) in [(1920, 1080), (7, 300)] {
        for clip_depth in [ClipDepth::NegativeOneToOne, ClipDepth::ZeroToOne] {
            out.push(SetupState {
                viewport: Viewport::new(w, h).expect("valid size"),
                cull: CullMode::None,
                front_face: FrontFace::CounterClockwise,
                clip_depth,
            });
        }
    }
    out
}

/// A coordinate relative to `w`: random, or exactly on a plane or the
/// guard band (as the setup state computes it).
fn coordinate() -> impl Strategy<Value = (u8, f32)> {
    (0u8..8, -80.0f32..80.0)
}

fn resolve(c: (u8, f32), w: f32, guard: f32) -> f32 {
    match c.0 {
        0 => w,
        1 => -w,
        2 => guard * w,
        3 => -(guard * w),
        4 => 0.0,
        _ => c.1 * w.abs().max(1e-3),
    }
}

/// Compares `fast` with the reference on random positions; returns the number of positions
/// where the two outcodes differ.
fn mismatches(fast: fn(Vec4, &SetupState) -> u32) -> u32 {
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 2000,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[0x0c; 32]),
    );
    let mut differ = 0u32;
    let strategy = (
        coordinate(),
        coordinate(),
        coordinate(),
        prop_oneof![Just(0.0f32), Just(-1.0f32), -3.0f32..40.0],
    );
    for _ in 0..2000 {
        let (cx, cy, cz, w) = strategy.new_tree(&mut runner).expect("strategy").current();
        for s in states() {
            // Guard factors as the viewport computes them.
            let band = 2.0 * crate::GUARD_BAND_PX as f32;
            let gx = 1.0 + band / s.viewport.width as f32;
            let gy = 1.0 + band / s.viewport.height as f32;
            let p = Vec4::new(
                resolve(cx, w, gx),
                resolve(cy, w, gy),
                resolve(cz, w, 1.0),
                w,
            );
            if fast(p, &s) != outcode_reference(p, &s) {
                differ += 1;
            }
        }
    }
    differ
}

#[test]
fn four_lane_outcode_gives_the_reference_bits() {
    assert_eq!(mismatches(outcode_fast), 0);
}

/// A deliberately broken outcode: top and bottom swapped.
fn swapped_top_bottom(p: Vec4, s: &SetupState) -> u32 {
    outcode_fast(Vec4::new(p.x, -p.y, p.z, p.w), s)
}

#[test]
fn the_outcode_comparison_sees_a_swapped_plane() {
    assert!(mismatches(swapped_top_bottom) > 100);
}

/// A clip-space position for the per-vertex pass: mostly inside the guard
/// band (so that it is projected), some more than 16384 px off-centre (the
/// per-lane rounding path), exactly on the planes, far outside, with
/// `w ≤ 0`, `z = -0.0`, NaN or infinite.
fn vertex() -> impl Strategy<Value = Vec4> {
    let lane = prop_oneof![
        4 => -1.3f32..1.3,
        1 => Just(1.0f32),
        1 => Just(-1.0f32),
        1 => -80.0f32..80.0,
        // Beyond 16384 px on a 1920-px target, inside its guard band.
        1 => 17.2f32..34.0,
        1 => -34.0f32..-17.2,
    ];
    (
        (lane.clone(), lane.clone(), lane),
        prop_oneof![
            6 => 0.05f32..40.0,
            1 => Just(0.0f32),
            1 => -3.0f32..0.0,
        ],
        0u8..16,
    )
        .prop_map(|((x, y, z), w, special)| {
            let mut p = Vec4::new(x * w, y * w, z * w, w);
            match special {
                0 => p.z = -0.0,
                1 => p.z = 0.0,
                2 => p.x = f32::NAN,
                3 => p.w = f32::INFINITY,
                4 => p.y = f32::NEG_INFINITY,
                _ => {}
            }
            p
        })
}

/// Compares the four-vertex pass `fast` with [`project_vertex`] one vertex
/// at a time (every field bit for bit); returns the number of vertices that
/// differ and the number that were projected (not clipped, finite).
fn projection_mismatches(fast: fn([Vec4; 4], &SetupState) -> [ProjectedVertex; 4]) -> (u32, u32) {
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 1000,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[0x4e; 32]),
    );
    let strategy = [vertex(), vertex(), vertex(), vertex()];
    let (mut differ, mut projected) = (0, 0);
    for _ in 0..1000 {
        let p = strategy.new_tree(&mut runner).expect("strategy").current();
        for s in states() {
            let lanes = fast(p, &s);
            for (k, got) in lanes.iter().enumerate() {
                let want = project_vertex(p[k], &s);
                projected += u32::from(want.code & CLIP_OR_NONFINITE == 0);
                let same = got.x == want.x
                    && got.y == want.y
                    && got.z.to_bits() == want.z.to_bits()
                    && got.code == want.code;
                differ += u32::from(!same);
            }
        }
    }
    (differ, projected)
}

#[test]
fn four_vertex_projection_gives_the_scalar_bits() {
    let (differ, projected) = projection_mismatches(project_vertex_fast);
    assert_eq!(differ, 0);
    // Most vertices are projected, so the arithmetic is compared, not just the codes.
    assert!(projected > 4000, "{projected} of 16000 projected");
}

#[test]
fn the_projection_comparison_sees_a_clamp_that_loses_negative_zero() {
    let (differ, _) = projection_mismatches(project_vertex_max_min_clamp);
    assert!(differ > 100, "{differ}");
}
