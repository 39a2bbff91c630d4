//! The one error type of the crate: what [`Mesh`](crate::Mesh) construction rejects.

use std::fmt;

use glam::{Vec2, Vec3};

/// A per-vertex attribute, named in [`MeshError::AttributeCountMismatch`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Attribute {
    /// Per-vertex normals ([`Mesh::with_normals`](crate::Mesh::with_normals)).
    Normals,
    /// Per-vertex texture coordinates ([`Mesh::with_uvs`](crate::Mesh::with_uvs)).
    Uvs,
}

impl fmt::Display for Attribute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Attribute::Normals => "normals",
            Attribute::Uvs => "texture coordinates",
        })
    }
}

/// Why a mesh or one of its attributes was rejected. Every variant names the
/// offending triangle or vertex and what is wrong with it.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// More vertices than a `u32` index can address.
    TooManyVertices {
        /// The number of vertices supplied.
        count: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Index of the triangle in the index list.
        triangle: usize,
        /// Which of its three corners (0, 1 or 2).
        corner: usize,
        /// The offending vertex index.
        index: u32,
        /// The number of vertices in the mesh.
        vertex_count: usize,
    },
    /// A position has a NaN or infinite coordinate.
    NonFinitePosition {
        /// Index of the vertex.
        vertex: usize,
        /// The offending position.
        position: Vec3,
    },
    /// A normal has a NaN or infinite component.
    NonFiniteNormal {
        /// Index of the vertex.
        vertex: usize,
        /// The offending normal.
        normal: Vec3,
    },
    /// A texture coordinate has a NaN or infinite component.
    NonFiniteUv {
        /// Index of the vertex.
        vertex: usize,
        /// The offending texture coordinate.
        uv: Vec2,
    },
    /// A per-vertex attribute does not have one entry per vertex.
    AttributeCountMismatch {
        /// Which attribute.
        attribute: Attribute,
        /// The mesh's vertex count.
        expected: usize,
        /// The number of entries supplied.
        found: usize,
    },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::TooManyVertices { count } => write!(
                f,
                "mesh has {count} vertices, more than a u32 index can address ({})",
                u32::MAX
            ),
            MeshError::IndexOutOfRange {
                triangle,
                corner,
                index,
                vertex_count,
            } => write!(
                f,
                "triangle {triangle}, corner {corner}: vertex index {index} is out of range \
                 (the mesh has {vertex_count} vertices)"
            ),
            MeshError::NonFinitePosition { vertex, position } => {
                write!(f, "vertex {vertex}: position {position} is not finite")
            }
            MeshError::NonFiniteNormal { vertex, normal } => {
                write!(f, "vertex {vertex}: normal {normal} is not finite")
            }
            MeshError::NonFiniteUv { vertex, uv } => {
                write!(f, "vertex {vertex}: texture coordinate {uv} is not finite")
            }
            MeshError::AttributeCountMismatch {
                attribute,
                expected,
                found,
            } => write!(
                f,
                "{found} {attribute} supplied for a mesh with {expected} vertices"
            ),
        }
    }
}

impl std::error::Error for MeshError {}
