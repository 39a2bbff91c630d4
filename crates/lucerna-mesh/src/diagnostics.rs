//! [`Diagnostics`]: what is wrong (or unusual) about a mesh's topology.

use crate::mesh::{Mesh, face_cross, triangle};
use crate::weld::{DEFAULT_WELD_TOLERANCE, weld_ids};

/// Counts describing a mesh's health, from [`Mesh::diagnostics`]. Edges are
/// counted on the mesh's own indices (not welded): a mesh with per-face
/// vertices shows every edge as a boundary edge and many duplicate vertices.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Diagnostics {
    /// Number of triangles.
    pub triangles: usize,
    /// Number of vertices.
    pub vertices: usize,
    /// Triangles with a zero face normal: repeated or collinear corners,
    /// zero area, or a height under `f32::EPSILON` times the longest edge.
    pub degenerate_triangles: usize,
    /// Edges used by exactly one triangle.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Vertices within the default weld tolerance ([`DEFAULT_WELD_TOLERANCE`]
    /// of the bounding-box diagonal) of an earlier vertex: what
    /// [`Mesh::welded`] would remove.
    pub duplicate_vertices: usize,
    /// Vertices no triangle refers to.
    pub unused_vertices: usize,
}

impl Mesh {
    /// Counts degenerate triangles, boundary and non-manifold edges,
    /// duplicate and unused vertices.
    pub fn diagnostics(&self) -> Diagnostics {
        let degenerate_triangles = self
            .indices
            .iter()
            .filter(|&&t| {
                let (a, b, c) = triangle(&self.positions, t);
                face_cross(a, b, c) == glam::Vec3::ZERO
            })
            .count();
        let mut edges: Vec<u64> = Vec::with_capacity(self.indices.len() * 3);
        let mut used = vec![false; self.positions.len()];
        for t in &self.indices {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                used[a as usize] = true;
                if a != b {
                    edges.push((u64::from(a.min(b)) << 32) | u64::from(a.max(b)));
                }
            }
        }
        edges.sort_unstable();
        let mut boundary_edges = 0;
        let mut non_manifold_edges = 0;
        for run in edges.chunk_by(|a, b| a == b) {
            match run.len() {
                1 => boundary_edges += 1,
                2 => {}
                _ => non_manifold_edges += 1,
            }
        }
        let duplicate_vertices = weld_ids(&self.positions, DEFAULT_WELD_TOLERANCE)
            .iter()
            .enumerate()
            .filter(|&(v, &id)| id as usize != v)
            .count();
        Diagnostics {
            triangles: self.indices.len(),
            vertices: self.positions.len(),
            degenerate_triangles,
            boundary_edges,
            non_manifold_edges,
            duplicate_vertices,
            unused_vertices: used.iter().filter(|&&u| !u).count(),
        }
    }
}
