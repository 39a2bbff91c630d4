//! Indexed triangle meshes with validated construction, weighted and
//! crease-aware vertex normals, welding and diagnostics.
//!
//! **What it is:** the geometry layer of Lucerna. A [`Mesh`] is built
//! through [`Mesh::new`], which validates (indices in range, positions
//! finite, attribute counts consistent) and returns a typed [`MeshError`];
//! after that nothing in the crate fails or panics, and no result is NaN:
//! degenerate triangles give zero face normals, vertex normals are unit
//! length or a documented fallback.
//!
//! **What it is not:** a file loader (see `lucerna-scene`), a mesh-repair or
//! remeshing library (it reports non-manifold edges, it does not fix them),
//! or a renderer. It depends on `glam` and `rayon` only.
//!
//! # Normals
//! * [`Mesh::face_normals`]: `(b − a) × (c − a)` normalised, zero for
//!   degenerate triangles.
//! * [`Mesh::vertex_normals`]: smooth normals with a [`Weighting`], same
//!   topology.
//! * [`Mesh::with_computed_normals`]: weld for connectivity, then
//!   crease-aware normals from the edge connectivity (not position
//!   buckets), splitting vertices exactly where creases and UV seams need.
//!
//! ```
//! use glam::Vec3;
//! use lucerna_mesh::{Mesh, NormalOptions};
//! // A square in z = 0 made of two triangles.
//! let mesh = Mesh::new(
//!     vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
//!     vec![[0, 1, 2], [0, 2, 3]],
//! )?;
//! let smooth = mesh.with_computed_normals(&NormalOptions::default());
//! assert!(smooth.normals().unwrap().iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
//! # Ok::<(), lucerna_mesh::MeshError>(())
//! ```
#![doc = include_str!("../ACCURACY.md")]
#![forbid(unsafe_code)]

mod crease;
mod diagnostics;
mod error;
mod mesh;
mod normals;
pub mod shapes;
mod weld;

pub use crease::NormalOptions;
pub use diagnostics::{Diagnostics, SLIVER_CORNER_DEGREES};
pub use error::{Attribute, MeshError};
pub use mesh::{Aabb, Mesh};
pub use normals::Weighting;
pub use weld::DEFAULT_WELD_TOLERANCE;
