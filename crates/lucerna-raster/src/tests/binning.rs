//! Binning from the bin words setup computes (`ChunkSink`), counted and
//! filled in runs of one tile, against the one-primitive-at-a-time binning
//! of the unpacked records it replaces: the same per-tile lists, in the same
//! order, on a dense grid (long runs, multi-tile primitives at every tile
//! border, a target whose size is not a multiple of the tile) and on random
//! perspective triangles (tiny to screen-sized, near-clipped, off-screen);
//! a fill that loses a run's cursor makes the comparison fail.

use glam::Vec4;

use super::support::{Rng, random_centre, random_vertex};
use crate::setup::{
    CHUNK, Chunk, ProjectedVertex, SetupState, Viewport, bin_chunk_reference, build_chunk,
    project_vertex, rebin_chunk,
};
use crate::{ClipDepth, CullMode, FrontFace};

/// A grid of `nx × ny` cells over the whole target (two triangles per
/// cell, row by row, as a mesh's triangles usually come), slightly
/// perturbed so that vertices do not sit on pixel centres.
fn grid(nx: u32, ny: u32, rng: &mut Rng) -> (Vec<Vec4>, Vec<[u32; 3]>) {
    let mut positions = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let x = 2.2 * i as f32 / nx as f32 - 1.1 + rng.range(-0.002, 0.002) as f32;
            let y = 2.2 * j as f32 / ny as f32 - 1.1 + rng.range(-0.002, 0.002) as f32;
            positions.push(Vec4::new(x, y, 0.5, 1.0));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let a = j * (nx + 1) + i;
            triangles.extend([[a, a + 1, a + nx + 2], [a, a + nx + 2, a + nx + 1]]);
        }
    }
    (positions, triangles)
}

/// Random perspective triangles of every size (see `tests::paths`).
fn random(count: usize, rng: &mut Rng) -> (Vec<Vec4>, Vec<[u32; 3]>) {
    let mut positions = Vec::new();
    for t in 0..count {
        let size = [0.005, 0.02, 0.1, 0.6, 3.0][t % 5];
        let centre = random_centre(rng);
        for _ in 0..3 {
            positions.push(random_vertex(rng, centre, size));
        }
    }
    let triangles = crate::sequential_triangles(positions.len());
    (positions, triangles)
}

/// Per chunk: (tiles whose list differs between the production binning,
/// or the broken one, and the reference; primitives binned).
fn compare(
    positions: &[Vec4],
    triangles: &[[u32; 3]],
    w: u32,
    h: u32,
    broken: bool,
) -> (usize, usize) {
    let s = SetupState {
        viewport: Viewport::new(w, h).expect("valid size"),
        cull: CullMode::None,
        front_face: FrontFace::CounterClockwise,
        clip_depth: ClipDepth::NegativeOneToOne,
    };
    let projected: Vec<ProjectedVertex> =
        positions.iter().map(|&p| project_vertex(p, &s)).collect();
    let position = |i: u32| positions[i as usize];
    let (mut differ, mut binned) = (0, 0);
    let mut chunk = Chunk::default();
    for (c, tris) in triangles.chunks(CHUNK).enumerate() {
        build_chunk(&mut chunk, &s, c * CHUNK, tris, &projected, &position);
        if broken {
            rebin_chunk(&mut chunk, &s.viewport, true);
        }
        let (offsets, items) = bin_chunk_reference(&chunk, &s.viewport);
        binned += items.len();
        for t in 0..s.viewport.tile_count() {
            let (a, b) = (offsets[t] as usize, offsets[t + 1] as usize);
            let (p, q) = (chunk.offsets[t] as usize, chunk.offsets[t + 1] as usize);
            if (a, b) != (p, q) || items[a..b] != chunk.items[p..q] {
                differ += 1;
            }
        }
    }
    (differ, binned)
}

#[test]
fn run_binning_gives_the_per_primitive_lists() {
    let mut rng = Rng::new(0xb1);
    let (positions, triangles) = grid(300, 170, &mut rng);
    for (w, h) in [(1000, 700), (333, 217)] {
        let (differ, binned) = compare(&positions, &triangles, w, h, false);
        assert_eq!(differ, 0, "{w}×{h}");
        assert!(binned > 50_000, "{binned}");
    }
    let (positions, triangles) = random(6000, &mut rng);
    let (differ, binned) = compare(&positions, &triangles, 1920, 1080, false);
    assert_eq!(differ, 0);
    assert!(binned > 6000, "{binned}");
}

#[test]
fn the_binning_comparison_sees_a_lost_run_cursor() {
    let mut rng = Rng::new(0xb1);
    let (positions, triangles) = grid(300, 170, &mut rng);
    let (differ, _) = compare(&positions, &triangles, 1000, 700, true);
    assert!(differ > 20, "only {differ} tiles differ");
}
