//! The 32-byte primitive records (`PackedPrim`) against the plain `Prim`s
//! setup produces: on random triangles (tiny to larger than the screen,
//! near- and guard-band-clipped, rotated to the smallest depth, both
//! windings) every record unpacks to the same primitive, field for field and
//! bit for bit, through the production `PackedSink`; a packer that does not
//! check the offset range makes that comparison fail.

use glam::Vec4;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

use crate::setup::{
    ClipInfo, PackedPrim, PackedSink, Prim, PrimSink, ProjectedVertex, SetupState, Viewport,
    project_vertex, setup_triangle, setup_triangle_into,
};
use crate::{ClipDepth, CullMode, FrontFace};

/// The fields of a primitive as integers (floats by their bits).
fn fields(p: &Prim) -> [u32; 12] {
    [
        p.x[0] as u32,
        p.x[1] as u32,
        p.x[2] as u32,
        p.y[0] as u32,
        p.y[1] as u32,
        p.y[2] as u32,
        p.z0.to_bits(),
        p.dzdx.to_bits(),
        p.dzdy.to_bits(),
        p.triangle,
        p.flags,
        p.clip,
    ]
}

/// A sink that packs with a given packer (the production one or a broken one).
struct Packing<'a> {
    packed: Vec<PackedPrim>,
    big: Vec<Prim>,
    pack: &'a dyn Fn(&Prim) -> Option<PackedPrim>,
}

impl PrimSink for Packing<'_> {
    fn push(&mut self, p: Prim) {
        match (self.pack)(&p) {
            Some(small) => self.packed.push(small),
            // The production sink, which stores it whole (every packer here
            // accepts at least what the production one does).
            None => PackedSink {
                packed: &mut self.packed,
                big: &mut self.big,
            }
            .push(p),
        }
    }
}

/// A random clip-space triangle: centre anywhere near the screen, size from
/// below a pixel to several screens, `w` and depth varied so that some
/// triangles cross the near plane and some reach beyond the guard band.
fn triangle() -> impl Strategy<Value = [Vec4; 3]> {
    let vertex = (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, 0.2f32..4.0);
    (
        (-1.3f32..1.3, -1.3f32..1.3, 0.1f32..0.9),
        -12.0f32..3.0,
        vertex.clone(),
        vertex.clone(),
        vertex,
        0u8..8,
    )
        .prop_map(|((cx, cy, cz), log_size, a, b, c, kind)| {
            let size = log_size.exp2();
            [a, b, c].map(|(x, y, z, w)| {
                // Kind 0: `w` through 0 (near clipping); kind 1: depths far
                // apart (rotation, near / far clipping); else depth
                // changes by at most 5 %.
                let w = if kind == 0 { w - 1.0 } else { w };
                let z = if kind == 1 { z } else { cz + 0.05 * z };
                let x = (cx + x * size) * w;
                let y = (cy + y * size) * w;
                Vec4::new(x, y, z * w.abs(), w)
            })
        })
}

/// Sets up random triangles into a plain list and through `pack`; returns
/// (primitives whose unpacked record differs, primitives stored compactly,
/// primitives stored whole).
fn mismatches(pack: &dyn Fn(&Prim) -> Option<PackedPrim>) -> (usize, usize, usize) {
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 3000,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[0x32; 32]),
    );
    let strategy = triangle();
    let (mut differ, mut small, mut whole) = (0, 0, 0);
    for clip_depth in [ClipDepth::NegativeOneToOne, ClipDepth::ZeroToOne] {
        for (w, h) in [(1920, 1080), (300, 7)] {
            let s = SetupState {
                viewport: Viewport::new(w, h).expect("valid size"),
                cull: CullMode::None,
                front_face: FrontFace::CounterClockwise,
                clip_depth,
            };
            let mut plain: Vec<Prim> = Vec::new();
            let mut clips: Vec<ClipInfo> = Vec::new();
            let mut packing = Packing {
                packed: Vec::new(),
                big: Vec::new(),
                pack,
            };
            let mut packing_clips: Vec<ClipInfo> = Vec::new();
            for t in 0..750u32 {
                let positions = strategy.new_tree(&mut runner).expect("strategy").current();
                let projected: Vec<ProjectedVertex> =
                    positions.iter().map(|&p| project_vertex(p, &s)).collect();
                let position = |i: u32| positions[i as usize];
                setup_triangle(
                    &s,
                    t,
                    [0, 1, 2],
                    &projected,
                    &position,
                    &mut plain,
                    &mut clips,
                );
                setup_triangle_into(
                    &s,
                    t,
                    [0, 1, 2],
                    &projected,
                    &position,
                    &mut packing,
                    &mut packing_clips,
                );
            }
            assert_eq!(plain.len(), packing.packed.len());
            whole += packing.big.len();
            small += plain.len() - packing.big.len();
            for (p, q) in plain.iter().zip(&packing.packed) {
                if fields(p) != fields(&q.unpack(&packing.big)) {
                    differ += 1;
                }
            }
        }
    }
    (differ, small, whole)
}

#[test]
fn packed_records_unpack_to_the_primitives_setup_made() {
    let (differ, small, whole) = mismatches(&PackedPrim::small);
    assert_eq!(differ, 0);
    // Both forms are exercised, the whole ones by clipping, rotation and size.
    assert!(small > 800, "{small} compact records");
    assert!(whole > 800, "{whole} whole records");
}

#[test]
fn the_record_comparison_sees_offsets_that_do_not_fit() {
    let (differ, _, _) = mismatches(&PackedPrim::small_without_range_check);
    assert!(differ > 100, "{differ} differing records");
}
