//! Welding: merging vertices whose positions lie within a tolerance.

use glam::Vec3;

use crate::mesh::{Mesh, bounds_of};

/// The default relative weld tolerance: `1e-5` of the bounding-box diagonal.
pub const DEFAULT_WELD_TOLERANCE: f32 = 1e-5;

/// Cells of the spatial sort are at least this many tolerances wide, so that
/// only points within one tolerance of a cell face look at the neighbour.
const MIN_CELL_IN_TOLERANCES: f32 = 4.0;
/// ... and at most this many, so that a cell holds few distinct positions.
const MAX_CELL_IN_TOLERANCES: f32 = 1024.0;
/// Cell coordinates are packed into 21 bits per axis.
const CELL_BITS: u32 = 21;

/// For every vertex, the index of the vertex it welds to: the lowest-indexed
/// earlier representative within `relative_tolerance × bbox diagonal`, or
/// itself. `result[v] <= v`, and `result[result[v]] == result[v]`.
///
/// A tolerance that is zero, negative, NaN or infinite welds only exactly
/// equal positions (`-0.0` equals `0.0`).
///
/// A hash grid with cells about one typical vertex spacing wide
/// (`diagonal / √vertices`, clamped to 4…1024 tolerances): vertices are
/// visited in index order, each compares itself with the representatives
/// already in its cell, and in a neighbouring cell only when it lies within
/// one tolerance of that cell's face; new representatives join their cell.
pub(crate) fn weld_ids(positions: &[Vec3], relative_tolerance: f32) -> Vec<u32> {
    let bounds = bounds_of(positions);
    let diagonal = bounds.diagonal();
    let tolerance = relative_tolerance * diagonal;
    let spacing = diagonal / (positions.len().max(1) as f32).sqrt();
    // min/max, not clamp: clamp panics on NaN, and the tolerance may be NaN.
    let cell = spacing
        .min(tolerance * MAX_CELL_IN_TOLERANCES)
        .max(tolerance * MIN_CELL_IN_TOLERANCES)
        .max(diagonal / (1u32 << (CELL_BITS - 1)) as f32);
    let inverse_cell = cell.recip();
    let usable = tolerance > 0.0
        && tolerance.is_finite()
        && cell.is_finite()
        && inverse_cell.is_finite()
        && inverse_cell > 0.0;
    if !usable {
        return weld_exact(positions);
    }
    let limit = (1u32 << CELL_BITS) - 1;
    // Every g below is ≥ 0 (p ≥ bounds.min) and under 2²¹ (the cell is at
    // least diagonal / 2²⁰), so truncation is floor, exactly, without a
    // libm call (floorf is not an SSE2 instruction).
    let floor = |x: f32| (x as u32) as f32;
    let coordinate = |x: f32| (x as u32).min(limit);
    let table_bits = (positions.len().max(8) as u64)
        .next_power_of_two()
        .trailing_zeros();
    // Neighbouring cells along x get neighbouring slots (a soup or a grid
    // visits cells in runs along a row, so the heads it reads share cache
    // lines); y and z are scattered by odd multipliers.
    let mask = (1u64 << table_bits) - 1;
    let slot = |x: u32, y: u32, z: u32| {
        let key = u64::from(x)
            .wrapping_add(u64::from(y).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .wrapping_add(u64::from(z).wrapping_mul(0xC2B2_AE3D_27D4_EB4F));
        (key & mask) as usize
    };
    const EMPTY: u32 = u32::MAX;
    // Per hash slot the most recent representative (an index into `nodes`);
    // nodes are appended as representatives appear, so the recent ones that
    // the next vertices look for are close together in memory.
    struct Node {
        position: Vec3,
        vertex: u32,
        next: u32,
    }
    let mut head = vec![EMPTY; 1usize << table_bits];
    let mut nodes: Vec<Node> = Vec::new();
    let tolerance_squared = tolerance * tolerance;
    let margin = tolerance * inverse_cell;
    let mut ids: Vec<u32> = (0..positions.len() as u32).collect();
    for v in 0..positions.len() {
        let p = positions[v];
        let g = (p - bounds.min) * inverse_cell;
        let base = [coordinate(g.x), coordinate(g.y), coordinate(g.z)];
        let fraction = g - Vec3::new(floor(g.x), floor(g.y), floor(g.z));
        let mut steps = [[0i32; 3]; 3];
        let mut counts = [1usize; 3];
        for axis in 0..3 {
            if fraction[axis] < margin && base[axis] > 0 {
                steps[axis][counts[axis]] = -1;
                counts[axis] += 1;
            }
            if fraction[axis] > 1.0 - margin && base[axis] < limit {
                steps[axis][counts[axis]] = 1;
                counts[axis] += 1;
            }
        }
        let mut best = v as u32;
        for &dx in &steps[0][..counts[0]] {
            for &dy in &steps[1][..counts[1]] {
                for &dz in &steps[2][..counts[2]] {
                    let s = slot(
                        base[0].wrapping_add_signed(dx),
                        base[1].wrapping_add_signed(dy),
                        base[2].wrapping_add_signed(dz),
                    );
                    // Chains hold representatives of any cell hashing here;
                    // the distance test sorts them out.
                    let mut node = head[s];
                    while node != EMPTY {
                        let n = &nodes[node as usize];
                        if n.vertex < best && n.position.distance_squared(p) <= tolerance_squared {
                            best = n.vertex;
                        }
                        node = n.next;
                    }
                }
            }
        }
        ids[v] = best;
        if best == v as u32 {
            let s = slot(base[0], base[1], base[2]);
            nodes.push(Node {
                position: p,
                vertex: v as u32,
                next: head[s],
            });
            head[s] = (nodes.len() - 1) as u32;
        }
    }
    ids
}

fn canonical_bits(v: Vec3) -> [u32; 3] {
    // Adding 0.0 turns -0.0 into +0.0.
    let v = v + Vec3::ZERO;
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn weld_exact(positions: &[Vec3]) -> Vec<u32> {
    let mut sorted: Vec<([u32; 3], u32)> = positions
        .iter()
        .enumerate()
        .map(|(v, &p)| (canonical_bits(p), v as u32))
        .collect();
    sorted.sort_unstable();
    let mut ids: Vec<u32> = (0..positions.len() as u32).collect();
    for run in sorted.chunk_by(|a, b| a.0 == b.0) {
        let first = run[0].1;
        for &(_, v) in run {
            ids[v as usize] = first;
        }
    }
    ids
}

impl Mesh {
    /// Merges vertices whose positions lie within `relative_tolerance` times
    /// the bounding-box diagonal of an earlier vertex, keeping the earlier
    /// (lowest-indexed) one; the triangles are re-indexed, nothing else
    /// changes. Vertices whose normals or texture coordinates differ (as
    /// bits) are never merged, so hard edges and UV seams survive. Each
    /// merged vertex lies within the tolerance of the one it merged into
    /// (welding is greedy, not transitive). Unused vertices are kept;
    /// triangles that collapse stay in the list (and are then reported by
    /// [`Mesh::diagnostics`] as degenerate). A non-positive or non-finite
    /// tolerance merges exactly equal positions only.
    pub fn welded(&self, relative_tolerance: f32) -> Mesh {
        let by_position = weld_ids(&self.positions, relative_tolerance);
        let representative = if self.normals.is_none() && self.uvs.is_none() {
            by_position
        } else {
            split_by_attributes(self, &by_position)
        };
        // Keep representatives in their original order.
        let mut new_index = vec![u32::MAX; self.positions.len()];
        let mut positions = Vec::new();
        let mut normals = self.normals.as_ref().map(|_| Vec::new());
        let mut uvs = self.uvs.as_ref().map(|_| Vec::new());
        for v in 0..self.positions.len() {
            if representative[v] as usize == v {
                new_index[v] = positions.len() as u32;
                positions.push(self.positions[v]);
                if let (Some(out), Some(src)) = (normals.as_mut(), self.normals.as_ref()) {
                    out.push(src[v]);
                }
                if let (Some(out), Some(src)) = (uvs.as_mut(), self.uvs.as_ref()) {
                    out.push(src[v]);
                }
            }
        }
        let remap = |v: u32| new_index[representative[v as usize] as usize];
        let indices = self
            .indices
            .iter()
            .map(|&[a, b, c]| [remap(a), remap(b), remap(c)])
            .collect();
        Mesh {
            positions,
            indices,
            normals,
            uvs,
        }
    }
}

/// Within each group of position-welded vertices, only those with identical
/// attributes share a representative (the lowest index among them).
fn split_by_attributes(mesh: &Mesh, by_position: &[u32]) -> Vec<u32> {
    let attribute_bits = |v: usize| {
        let n = mesh
            .normals
            .as_ref()
            .map_or([0; 3], |normals| canonical_bits(normals[v]));
        let uv = mesh.uvs.as_ref().map_or([0; 2], |uvs| {
            let uv = uvs[v] + glam::Vec2::ZERO;
            [uv.x.to_bits(), uv.y.to_bits()]
        });
        [n[0], n[1], n[2], uv[0], uv[1]]
    };
    let mut sorted: Vec<(u32, [u32; 5], u32)> = (0..mesh.positions.len())
        .map(|v| (by_position[v], attribute_bits(v), v as u32))
        .collect();
    sorted.sort_unstable();
    let mut representative: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    for run in sorted.chunk_by(|a, b| a.0 == b.0 && a.1 == b.1) {
        let first = run[0].2;
        for &(_, _, v) in run {
            representative[v as usize] = first;
        }
    }
    representative
}
