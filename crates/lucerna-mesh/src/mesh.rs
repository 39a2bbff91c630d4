//! The [`Mesh`] type: validated construction, accessors, bounds, transforms and face normals.

use glam::{Mat3, Mat4, Vec2, Vec3};

use crate::error::{Attribute, MeshError};

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The corner with the smallest coordinates.
    pub min: Vec3,
    /// The corner with the largest coordinates.
    pub max: Vec3,
}

impl Aabb {
    /// The centre of the box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// The extent of the box along each axis (`max - min`).
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// The length of the box's diagonal, the scale that relative tolerances refer to.
    pub fn diagonal(&self) -> f32 {
        self.size().length()
    }
}

/// An indexed triangle mesh: positions, counter-clockwise triangles (front =
/// outward), and optional per-vertex normals and texture coordinates.
///
/// Built only through [`Mesh::new`], which validates; every method after that
/// is total: degenerate geometry gives zero normals (or a documented
/// fallback), never NaN and never a panic.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub(crate) positions: Vec<Vec3>,
    pub(crate) indices: Vec<[u32; 3]>,
    pub(crate) normals: Option<Vec<Vec3>>,
    pub(crate) uvs: Option<Vec<Vec2>>,
}

/// A triangle is degenerate when twice its area is at most this fraction of
/// its longest edge squared (its height is under `DEGENERATE_THINNESS` times
/// its longest edge): below that the f32 cross product is rounding noise.
pub(crate) const DEGENERATE_THINNESS: f32 = f32::EPSILON;

/// `(b - a) × (c - a)` of one triangle, or zero when the triangle is
/// degenerate (see [`DEGENERATE_THINNESS`]) or the product is not finite.
#[inline(always)]
pub(crate) fn face_cross(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let e0 = b - a;
    let e1 = c - b;
    let e2 = a - c;
    let cross = e0.cross(-e2);
    let longest = e0
        .length_squared()
        .max(e1.length_squared())
        .max(e2.length_squared());
    let threshold = DEGENERATE_THINNESS * longest;
    // NaN or overflow fails the comparison and counts as degenerate.
    if cross.length_squared() > threshold * threshold && cross.is_finite() {
        cross
    } else {
        Vec3::ZERO
    }
}

/// The three corner positions of triangle `t`.
#[inline(always)]
pub(crate) fn triangle(positions: &[Vec3], t: [u32; 3]) -> (Vec3, Vec3, Vec3) {
    (
        positions[t[0] as usize],
        positions[t[1] as usize],
        positions[t[2] as usize],
    )
}

impl Mesh {
    /// Builds a mesh from positions and counter-clockwise triangles.
    ///
    /// # Errors
    /// [`MeshError::TooManyVertices`] if there are more than `u32::MAX`
    /// positions, [`MeshError::NonFinitePosition`] for a NaN or infinite
    /// coordinate, [`MeshError::IndexOutOfRange`] for an index that names no
    /// vertex. The first problem found is reported.
    pub fn new(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Result<Mesh, MeshError> {
        if positions.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices {
                count: positions.len(),
            });
        }
        if let Some(vertex) = positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::NonFinitePosition {
                vertex,
                position: positions[vertex],
            });
        }
        let vertex_count = positions.len();
        for (triangle, t) in indices.iter().enumerate() {
            for (corner, &index) in t.iter().enumerate() {
                if index as usize >= vertex_count {
                    return Err(MeshError::IndexOutOfRange {
                        triangle,
                        corner,
                        index,
                        vertex_count,
                    });
                }
            }
        }
        Ok(Mesh {
            positions,
            indices,
            normals: None,
            uvs: None,
        })
    }

    /// Attaches per-vertex normals, normalised on the way in (a zero normal stays zero).
    ///
    /// # Errors
    /// [`MeshError::AttributeCountMismatch`] unless there is one normal per
    /// vertex, [`MeshError::NonFiniteNormal`] for a NaN or infinite component.
    pub fn with_normals(mut self, mut normals: Vec<Vec3>) -> Result<Mesh, MeshError> {
        check_count(Attribute::Normals, self.positions.len(), normals.len())?;
        if let Some(vertex) = normals.iter().position(|n| !n.is_finite()) {
            return Err(MeshError::NonFiniteNormal {
                vertex,
                normal: normals[vertex],
            });
        }
        for n in &mut normals {
            *n = robust_normalize(*n);
        }
        self.normals = Some(normals);
        Ok(self)
    }

    /// Attaches per-vertex texture coordinates.
    ///
    /// # Errors
    /// [`MeshError::AttributeCountMismatch`] unless there is one coordinate
    /// per vertex, [`MeshError::NonFiniteUv`] for a NaN or infinite component.
    pub fn with_uvs(mut self, uvs: Vec<Vec2>) -> Result<Mesh, MeshError> {
        check_count(Attribute::Uvs, self.positions.len(), uvs.len())?;
        if let Some(vertex) = uvs.iter().position(|uv| !uv.is_finite()) {
            return Err(MeshError::NonFiniteUv {
                vertex,
                uv: uvs[vertex],
            });
        }
        self.uvs = Some(uvs);
        Ok(self)
    }

    /// The same mesh without per-vertex normals.
    pub fn without_normals(mut self) -> Mesh {
        self.normals = None;
        self
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles as vertex-index triples, counter-clockwise seen from the front.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// Per-vertex unit normals (or zero), if the mesh has them.
    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    /// Per-vertex texture coordinates, if the mesh has them.
    pub fn uvs(&self) -> Option<&[Vec2]> {
        self.uvs.as_deref()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The bounding box of all positions (used or not). An empty mesh gives
    /// the degenerate box at the origin.
    pub fn bounds(&self) -> Aabb {
        bounds_of(&self.positions)
    }

    /// The mesh under an affine transform (the projective row of the matrix
    /// is ignored). Normals are transformed by the inverse transpose of the
    /// linear part (computed as the cofactor matrix, so a singular transform
    /// still gives the normals of the flattened surface) and renormalised;
    /// when the determinant is negative the winding of every triangle is
    /// flipped so that counter-clockwise stays the front. Coordinates that
    /// overflow to infinity (or a non-finite matrix) are replaced by zero,
    /// keeping the mesh's invariant that all values are finite.
    pub fn transformed(&self, world_from_object: Mat4) -> Mesh {
        let linear = Mat3::from_mat4(world_from_object);
        let determinant = linear.determinant();
        let sign = if determinant < 0.0 { -1.0 } else { 1.0 };
        // Columns of det · M⁻ᵀ; the sign keeps normals pointing the way the
        // transformed surface faces.
        let cofactor = Mat3::from_cols(
            linear.y_axis.cross(linear.z_axis),
            linear.z_axis.cross(linear.x_axis),
            linear.x_axis.cross(linear.y_axis),
        ) * sign;
        let positions = self
            .positions
            .iter()
            .map(|&p| finite_or_zero(world_from_object.transform_point3(p)))
            .collect();
        let normals = self.normals.as_ref().map(|normals| {
            normals
                .iter()
                .map(|&n| robust_normalize(finite_or_zero(cofactor * n)))
                .collect()
        });
        let indices = if determinant < 0.0 {
            self.indices.iter().map(|&[a, b, c]| [a, c, b]).collect()
        } else {
            self.indices.clone()
        };
        Mesh {
            positions,
            indices,
            normals,
            uvs: self.uvs.clone(),
        }
    }

    /// One unit normal per triangle, `(b − a) × (c − a)` normalised; zero for
    /// a degenerate triangle (zero area, repeated or collinear corners, or a
    /// height below `f32::EPSILON` times its longest edge).
    pub fn face_normals(&self) -> Vec<Vec3> {
        self.indices
            .iter()
            .map(|&t| {
                let (a, b, c) = triangle(&self.positions, t);
                robust_normalize(face_cross(a, b, c))
            })
            .collect()
    }
}

fn check_count(attribute: Attribute, expected: usize, found: usize) -> Result<(), MeshError> {
    if expected == found {
        Ok(())
    } else {
        Err(MeshError::AttributeCountMismatch {
            attribute,
            expected,
            found,
        })
    }
}

pub(crate) fn bounds_of(positions: &[Vec3]) -> Aabb {
    let Some(&first) = positions.first() else {
        return Aabb {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
        };
    };
    let (min, max) = positions
        .iter()
        .fold((first, first), |(min, max), &p| (min.min(p), max.max(p)));
    Aabb { min, max }
}

fn finite_or_zero(v: Vec3) -> Vec3 {
    Vec3::select(v.is_finite_mask(), v, Vec3::ZERO)
}

/// Normalises `v`; zero (or anything whose length is not a positive finite
/// number) gives zero. Very small and very large vectors are rescaled first,
/// so their direction is kept where a plain `normalize_or_zero` would
/// underflow or overflow.
#[inline]
pub(crate) fn robust_normalize(v: Vec3) -> Vec3 {
    let n = v.normalize_or_zero();
    if n != Vec3::ZERO || v == Vec3::ZERO || !v.is_finite() {
        return n;
    }
    let largest = v.abs().max_element();
    (v / largest).normalize_or_zero()
}
