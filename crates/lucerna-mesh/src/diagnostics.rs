//! [`Diagnostics`]: what is wrong (or unusual) about a mesh's topology.

use glam::Vec3;

use crate::mesh::{Mesh, face_cross, triangle};
use crate::weld::{DEFAULT_WELD_TOLERANCE, weld_ids};

/// A triangle with a corner of this many degrees or more is a sliver: the
/// needle and cap triangles where angle weighting of vertex normals goes
/// wrong (see the failure modes in the repository's `docs/`), counted by
/// [`Diagnostics::sliver_triangles`].
pub const SLIVER_CORNER_DEGREES: f32 = 150.0;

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
    /// Triangles that are not degenerate but have a corner of
    /// [`SLIVER_CORNER_DEGREES`] or more (see
    /// [`Mesh::largest_corner_angles`]).
    pub sliver_triangles: usize,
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

/// The widest interior angle of a triangle in degrees, computed in f64; 180
/// for a degenerate triangle (zero face normal), so the result is never NaN.
fn largest_corner_angle(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    if face_cross(a, b, c) == Vec3::ZERO {
        return 180.0;
    }
    let corner = |a: Vec3, b: Vec3, c: Vec3| {
        let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
        (b - a).angle_between(c - a).to_degrees()
    };
    corner(a, b, c).max(corner(b, c, a)).max(corner(c, a, b)) as f32
}

impl Mesh {
    /// The widest interior angle of each triangle, in degrees (computed in
    /// f64): 60 for an equilateral triangle, near 180 for a needle or cap,
    /// exactly 180 for a degenerate one.
    pub fn largest_corner_angles(&self) -> Vec<f32> {
        self.indices
            .iter()
            .map(|&t| {
                let (a, b, c) = triangle(&self.positions, t);
                largest_corner_angle(a, b, c)
            })
            .collect()
    }

    /// Counts degenerate and sliver triangles, boundary and non-manifold
    /// edges, duplicate and unused vertices.
    pub fn diagnostics(&self) -> Diagnostics {
        let mut degenerate_triangles = 0;
        let mut sliver_triangles = 0;
        for &t in &self.indices {
            let (a, b, c) = triangle(&self.positions, t);
            if face_cross(a, b, c) == Vec3::ZERO {
                degenerate_triangles += 1;
            } else if largest_corner_angle(a, b, c) >= SLIVER_CORNER_DEGREES {
                sliver_triangles += 1;
            }
        }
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
            sliver_triangles,
            boundary_edges,
            non_manifold_edges,
            duplicate_vertices,
            unused_vertices: used.iter().filter(|&&u| !u).count(),
        }
    }
}
